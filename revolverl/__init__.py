"""RevolveRL: end-goal-driven reward discovery by genetic programming."""

__version__ = "0.1.0"

"""The Python API behind :func:`revolverl.evolve`, :func:`revolverl.train` and :func:`revolverl.compare`.

One module per call, and :mod:`~revolverl.api.config`, the schemas of every config group.
The recipes are these calls under ``@hydra.main``; notebooks and tests call them directly.
"""

from revolverl.api.compare import CompareResult, compare
from revolverl.api.config import CompareConfig, EvolveConfig, TrainConfig, load
from revolverl.api.evolve import EvolveResult, evolve
from revolverl.api.train import TrainOutcome, train

__all__ = [
    "CompareConfig",
    "CompareResult",
    "EvolveConfig",
    "EvolveResult",
    "TrainConfig",
    "TrainOutcome",
    "compare",
    "evolve",
    "load",
    "train",
]

"""Native batched envs: the state of thousands of envs as torch tensors, on CPU or CUDA.

``taxi``, ``blackjack`` and ``cartpole`` step a simulator here by default
(``native=True`` in their task options) instead of a list of gymnasium envs:
the same dynamics (differential tests against gymnasium in
``tests/test_native_envs.py``), without a Python call per sub-env.
"""

from revolverl.envs.native.base import NativeSim
from revolverl.envs.native.blackjack import BlackjackSim, CardQueue
from revolverl.envs.native.cartpole import CartPoleSim
from revolverl.envs.native.env import NATIVE_TASKS, SIMULATORS, NativeTaskEnv, simulator_for
from revolverl.envs.native.taxi import TaxiSim, taxi_tables

__all__ = [
    "NATIVE_TASKS",
    "SIMULATORS",
    "BlackjackSim",
    "CardQueue",
    "CartPoleSim",
    "NativeSim",
    "NativeTaskEnv",
    "TaxiSim",
    "simulator_for",
    "taxi_tables",
]

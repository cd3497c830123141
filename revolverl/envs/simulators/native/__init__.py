"""Native batched simulators: the state of thousands of envs as torch tensors, on CPU or CUDA.

``taxi``, ``blackjack`` and ``cartpole`` step a simulator here by default
(``native=True`` in their task options) instead of a list of gymnasium envs:
the same dynamics (differential tests against gymnasium in
``tests/test_native_envs.py``), without a Python call per sub-env.
"""

from revolverl.envs.simulators.native.base import NativeSim
from revolverl.envs.simulators.native.blackjack import BlackjackSim, CardQueue
from revolverl.envs.simulators.native.cartpole import CartPoleSim
from revolverl.envs.simulators.native.taxi import TaxiSim, taxi_tables

__all__ = ["BlackjackSim", "CardQueue", "CartPoleSim", "NativeSim", "TaxiSim", "taxi_tables"]

"""The simulators behind the one task env, by name: what a task's ``simulator`` property names.

========== ==============================================================================
``gym``       gymnasium envs of the task, one per sub-env (any gymnasium env)
``mujoco``    MuJoCo sub-envs stepped in batch (:class:`~revolverl.envs.simulators.mujoco.MujocoSim`)
``taxi``      native Taxi-v4 on tensors (:class:`~revolverl.envs.simulators.native.TaxiSim`)
``blackjack`` native Blackjack-v1 on tensors
``cartpole``  native CartPole-v1 on tensors
========== ==============================================================================
"""

from __future__ import annotations

import torch

from revolverl.envs.simulators.base import SimStep, Simulator
from revolverl.envs.simulators.gym import GymSim
from revolverl.envs.simulators.mujoco import MujocoSim
from revolverl.envs.simulators.native import BlackjackSim, CartPoleSim, TaxiSim
from revolverl.runtime.registry import Registry
from revolverl.tasks.base import Task

SIMULATORS = Registry[type[Simulator]]("simulator")
SIMULATORS.register("gym", GymSim)
SIMULATORS.register("mujoco", MujocoSim)
SIMULATORS.register("taxi", TaxiSim)
SIMULATORS.register("blackjack", BlackjackSim)
SIMULATORS.register("cartpole", CartPoleSim)


def simulator_of(task: Task) -> type[Simulator]:
    """The simulator that steps ``task``: the one ``task.simulator`` names where it supports the task (batched
    MuJoCo reproduces the env with its ``env_kwargs``), else gymnasium's envs.

    Raises:
        ValueError: an unknown simulator name (the message lists the accepted ones).
    """
    cls = SIMULATORS.get(task.simulator)
    return cls if cls.supports(task) else GymSim


def make_simulator(task: Task, num_envs: int, seed: int, device: torch.device | str) -> Simulator:
    """The simulator of :func:`simulator_of` for ``num_envs`` envs of ``task``."""
    return simulator_of(task)(task, num_envs, seed, torch.device(device))


__all__ = ["SIMULATORS", "GymSim", "MujocoSim", "SimStep", "Simulator", "make_simulator", "simulator_of"]

"""What a simulator gives the one task env (:class:`~revolverl.envs.task_env.TaskEnv`): the interface.

A simulator holds the state of ``num_envs`` envs of one task and steps them together. The
env around it owns what every task shares (specs, partial resets, the time limit, the
feature plan, the episode statistics); the simulator computes only what is its own: the
dynamics, the policy observation, the decoded observation features, the per-step term of
the end-goal metric, the penalty terms of the original reward and the task's info features.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import torch

from revolverl.tasks.base import Task


class SimStep(NamedTuple):
    """One step of all envs of a simulator, ``[E]`` tensors on its device.

    Attributes:
        reward: the env's own reward.
        terminated: episodes that ended in a terminal state.
        truncated: episodes the simulator itself cut (None: none; the env adds its time limit).
        metric_term: per-step term of the end-goal metric M (float64).
        penalty: penalty costs inside the reward, what ``no_penalty`` adds back (float32).
        info: the task's info features after the step.
        reported: per-step terms of the task's :attr:`~revolverl.tasks.base.Task.reported` metrics
            (float64), None from a simulator that computes none.
    """

    reward: torch.Tensor
    terminated: torch.Tensor
    truncated: torch.Tensor | None
    metric_term: torch.Tensor
    penalty: torch.Tensor
    info: dict[str, torch.Tensor]
    reported: dict[str, torch.Tensor] | None = None


class Simulator:
    """The state of ``num_envs`` envs of one task.

    Args:
        task: the task.
        num_envs: envs stepped together.
        seed: the source of the initial states (how it seeds is the simulator's).
        device: where the state lives and the outputs are written.
    """

    @classmethod
    def supports(cls, task: Task) -> bool:
        """Whether it steps ``task`` as the task's gymnasium env would (else the task gets gymnasium's envs)."""
        return True

    def __init__(self, task: Task, num_envs: int, seed: int, device: torch.device):
        self.task, self.num_envs, self.device = task, num_envs, torch.device(device)

    def reset(self, mask: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """New episodes where ``mask`` (bool ``[E]``) is set, everywhere when None; the info features after it."""
        raise NotImplementedError

    def step(self, action: torch.Tensor, elapsed: torch.Tensor) -> SimStep:
        """Apply ``action`` (``[E]`` or ``[E, n_act]``); ``elapsed``: steps of each episode, this one included."""
        raise NotImplementedError

    def observation(self) -> torch.Tensor:
        """The policy observation of the current state (``task.encode``'s)."""
        raise NotImplementedError

    def decoded(self) -> Sequence[torch.Tensor]:
        """The decoded observation features of the current state, one ``[E]`` column per ``task.obs_names``."""
        raise NotImplementedError

    def action_bounds(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Low and high bounds ``[n_act]`` of a continuous action."""
        raise NotImplementedError(f"{type(self).__name__} has discrete actions only")

    def set_seed(self, seed: int) -> None:
        """Seed the initial states of the episodes to come."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what the simulator holds."""

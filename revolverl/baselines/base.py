"""What every baseline gives back.

A baseline is a reward discovery or shaping method that trains its own final
policy with the project's PPO (:class:`~revolverl.rl.ppo.PPOLearner`), on the
same task, envs, seeds and ``algo.frames`` budget as every other reward of a
comparison. Its result carries that policy's training record (curve, F_train)
and the reward it learned, so that evaluation episodes give F_post and the TAC
exactly as for an evolved program.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import torch
from tensordict import TensorDictBase

from revolverl.envs.transforms import RewardSpec
from revolverl.rl.record import TrainResult

StepReward = Callable[[TensorDictBase], torch.Tensor]


@dataclass
class BaselineResult:
    """The outcome of one baseline run on one seed.

    Attributes:
        trained: the final policy's training: its curve and F_train count the frames
            of that policy only; ``trained.model`` is the policy that is evaluated.
        reward: the learned reward when it is a program (LISR, EORP), else ``original``:
            evaluation returns are computed under it.
        step_reward: the learned reward when it is a network (ReLara, ROSA; see
            :func:`revolverl.rl.episodes.evaluate`); it takes precedence over ``reward``.
        search_frames: every environment frame the method used, the final policy's included.
        info: JSON-able details of the method (best program, Pareto front, shaping statistics).
    """

    trained: TrainResult
    reward: RewardSpec | str = "original"
    step_reward: StepReward | None = None
    search_frames: int = 0
    info: dict[str, Any] = field(default_factory=dict)

"""CartPole-v1 (gymnasium classic control), the cheap demo task."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from revolverl.tasks.base import Metric, StepBatch, Task, register
from revolverl.tasks.toy_text import native_options


@dataclass
class CartPoleTask(Task):
    """CartPole: M is the number of steps balanced."""

    native_simulator: ClassVar[str] = "cartpole"

    @property
    def obs_names(self) -> list[str]:
        return ["cart_position", "cart_velocity", "pole_angle", "pole_angular_velocity"]

    @property
    def action_names(self) -> list[str]:
        return ["action_left", "action_right"]

    @property
    def discrete_actions(self) -> int:
        return 2

    @property
    def obs_dim(self) -> int:
        return 4

    def metric_term(self, b: StepBatch) -> np.ndarray:
        return np.ones(len(b.reward))


@register("cartpole")
def cartpole(native: bool = True, **kw) -> Task:
    """CartPole-v1; ``native`` (default) steps the native simulator (``CartPoleSim``), ``False`` gymnasium envs."""
    kw.setdefault("prev_features", True)
    native_options("cartpole", native, kw)
    return CartPoleTask(
        name="cartpole",
        env_id="CartPole-v1",
        max_episode_steps=500,
        metric=Metric("sum", 1.0, "steps balanced", (0.0, None), "steps"),
        original_program="1.0",  # +1 on every step, the last one included
        **kw,
    )

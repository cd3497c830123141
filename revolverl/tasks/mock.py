"""A tiny deterministic env for plumbing tests (not a paper task).

A point on a line: ``position`` moves by the action (continuous, in [-1, 1]);
the reward is ``-|position - 1|``; the episode lasts 20 steps. M is the final
position.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from revolverl.tasks.base import Metric, StepBatch, Task, register


class MockEnv(gym.Env):
    """Point on a line, continuous action, 20 steps."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self):
        self.pos = 0.0
        self.vel = 0.0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = float(self.np_random.uniform(-0.1, 0.1))
        self.vel = 0.0
        return np.array([self.pos, self.vel]), {"x_position": self.pos}

    def step(self, action):
        self.vel = float(np.clip(action, -1, 1)[0]) * 0.1
        self.pos += self.vel
        reward = -abs(self.pos - 1.0)
        info = {"x_position": self.pos, "x_velocity": self.vel, "reward_ctrl": -0.01 * float(np.square(action).sum())}
        return np.array([self.pos, self.vel]), reward + info["reward_ctrl"], False, False, info


@dataclass
class MockTask(Task):
    """The mock env as a task: features ``position, velocity, ctrl_0, x_velocity, ctrl_cost, is_right``."""

    @property
    def obs_names(self) -> list[str]:
        return ["position", "velocity"]

    @property
    def action_names(self) -> list[str]:
        return ["ctrl_0"]

    @property
    def obs_dim(self) -> int:
        return 2

    @property
    def info_features(self) -> dict[str, type]:
        return {"x_velocity": float, "ctrl_cost": float, "is_right": bool}

    @property
    def info_keys(self) -> list[str]:
        return ["x_position", "x_velocity", "reward_ctrl"]

    def info_values(self, b: StepBatch) -> dict[str, np.ndarray]:
        return {"x_velocity": b.info["x_velocity"], "ctrl_cost": -b.info["reward_ctrl"], "is_right": b.obs[:, 0] > 0}

    def metric_term(self, b: StepBatch) -> np.ndarray:
        return b.info["x_position"] - b.info_prev["x_position"]

    def penalty(self, b: StepBatch) -> np.ndarray:
        return -b.info["reward_ctrl"]

    @property
    def has_penalty(self) -> bool:
        return True


@register("mock")
def mock(**kw) -> Task:
    return MockTask(
        name="mock", env_id=MockEnv, max_episode_steps=20, metric=Metric("sum", 1.0, "final position"), **kw
    )

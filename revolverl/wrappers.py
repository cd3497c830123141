"""Use an evolved reward outside TorchRL: a gymnasium wrapper for SB3, CleanRL and friends.

import gymnasium as gym
from stable_baselines3 import PPO
from revolverl.gp import RewardProgram
from revolverl.wrappers import EvolvedRewardWrapper

program = RewardProgram.load("best_reward.json")
env = EvolvedRewardWrapper(gym.make("Taxi-v4"), program, "taxi")
PPO("MlpPolicy", env).learn(100_000)
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

from revolverl import tasks
from revolverl.gp.program import RewardProgram
from revolverl.tasks.base import StepBatch, Task, aggregate


class EvolvedRewardWrapper(gym.Wrapper):
    """Replace a task env's reward by a reward program.

    Every step's ``info`` gets ``original_reward`` (the env's own reward); the
    step that ends an episode also gets ``episode_fitness`` (the task's end-goal
    metric M of that episode).

    Args:
        env: a gymnasium env of the task (e.g. ``gym.make("Hopper-v5")``).
        program: the reward program.
        task: the task, or its registry name.
    """

    def __init__(self, env: gym.Env, program: RewardProgram, task: Task | str):
        super().__init__(env)
        self.task = tasks.get(task) if isinstance(task, str) else task
        unknown = set(program.used_features) - set(self.task.features)
        if unknown:
            raise ValueError(f"the program uses features {sorted(unknown)} that env {self.task.name!r} lacks")
        self.program = program
        self._obs = np.zeros((1, len(self.task.obs_names)))
        self._info: dict[str, np.ndarray] = {}
        self._elapsed = np.zeros(1, dtype=np.int64)
        self._acc = 0.0

    def _read(self, info: dict) -> dict[str, np.ndarray]:
        return {k: np.array([v]) for k, v in self.task.read_info(self.env, info).items()}

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self._obs = self.task.decode([obs])
        self._info = self._read(info)
        self._elapsed[:] = 0
        self._acc = 0.0
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        prev_obs, prev_info = self._obs, self._info
        self._obs, self._info = self.task.decode([obs]), self._read(info)
        self._elapsed += 1
        act = np.asarray(action)
        act = act.reshape(1) if self.task.discrete_actions else act.reshape(1, -1)
        b = StepBatch(
            prev_obs, act, self._obs, np.array([float(reward)]), np.array([terminated]), np.array([truncated]),
            self._info, prev_info, self._elapsed,
        )  # fmt: skip
        feats = {
            k: torch.as_tensor(v) for k, v in self.task.step_features(b).items() if k in self.program.used_features
        }
        new_reward = float(self.program(feats, batch_shape=(1,))[0])
        term = float(self.task.metric_term(b)[0]) * self.task.metric.scale
        self._acc = aggregate(self.task.metric.mode, self._acc, term, int(self._elapsed[0]))
        info = dict(info)
        info["original_reward"] = float(reward)
        if terminated or truncated:
            info["episode_fitness"] = self._acc
        return obs, new_reward, terminated, truncated, info

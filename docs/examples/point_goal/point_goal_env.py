"""A small gymnasium env of our own for the own-env walkthrough: a point on a line, a sparse reward.

The point starts near 0; each action (in [-1, 1]) sets its velocity to ``0.1 * action``. Reaching
``x >= 1`` ends the episode with reward +1; every other step gives 0, so the env's own reward says
nothing until the goal is found. Importing this module registers ``PointGoal-v0`` (50 steps).
"""

import gymnasium as gym
import numpy as np


class PointGoalEnv(gym.Env):
    """A point pushed along a line; +1 on reaching x >= 1, else 0."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.v = float(self.np_random.uniform(-0.1, 0.1)), 0.0
        return np.array([self.x, self.v]), {"distance": 1.0 - self.x}

    def step(self, action):
        self.v = 0.1 * float(np.clip(action, -1.0, 1.0)[0])
        self.x += self.v
        done = self.x >= 1.0
        return np.array([self.x, self.v]), float(done), done, False, {"distance": 1.0 - self.x}


if "PointGoal-v0" not in gym.registry:
    gym.register("PointGoal-v0", entry_point=PointGoalEnv, max_episode_steps=50)

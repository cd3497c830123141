"""Use an evolved reward outside TorchRL: a gymnasium wrapper for SB3, CleanRL and friends.

The wrapped env is stepped through the task env (:class:`~revolverl.envs.task_env.TaskEnv` over
:class:`~revolverl.envs.simulators.GymSim` of that one env), so the features, the end-goal
metric and the reward are computed by the same code as in training. It takes the task env's lean
path (:meth:`TaskEnv.start`, :meth:`TaskEnv.advance`: plain tensors, no TensorDict) and calls the
program on the one step's features.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch

from revolverl import tasks
from revolverl.envs.simulators.gym import GymSim
from revolverl.envs.task_env import TaskEnv
from revolverl.envs.transforms import RewardSpec, check_reward
from revolverl.gp.program import RewardProgram
from revolverl.tasks.base import Task


class EvolvedRewardWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Replace a task env's reward by a reward program.

    Every step's ``info`` gets ``original_reward`` (the env's own reward); the step that ends
    an episode also gets ``episode_fitness`` (the task's end-goal metric M of that episode).
    The constructor's arguments are recorded (``env.spec`` re-creates the wrapper).

    Args:
        env: a gymnasium env of the task (e.g. ``gym.make("Hopper-v5")``).
        program: the reward program.
        task: the task, or its registry name.

    Examples:
        >>> import gymnasium as gym
        >>> from revolverl.gp import RewardProgram
        >>> program = RewardProgram.from_string("mul(pole_angle, -1.0)", tasks.get("cartpole").features)
        >>> env = EvolvedRewardWrapper(gym.make("CartPole-v1"), program, "cartpole")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step(1)
        >>> reward == -float(obs[2]), info["original_reward"]
        (True, 1.0)
    """

    def __init__(self, env: gym.Env, program: RewardProgram, task: Task | str):
        gym.utils.RecordConstructorArgs.__init__(self, program=program, task=task)
        gym.Wrapper.__init__(self, env)
        self.task = tasks.get(task) if isinstance(task, str) else task
        self.program = program
        self.spec_ = RewardSpec("program", program)
        check_reward(self.spec_, self.task)
        self._sim = GymSim(self.task, 1, 0, torch.device("cpu"), envs=[env])
        self.task_env = TaskEnv(self.task, 1, features=program.used_features, sim=self._sim)
        self._action_shape = self.task_env.action_spec.shape
        self._used = program.used_features  # a property that walks the tree: once
        self._dtype = self.task_env.action_spec.dtype

    def reset(self, **kwargs: Any):
        self.task_env.start(**kwargs)
        obs, _, _, _, info = self._sim.last[0]
        return obs, info

    def step(self, action):
        t = self.task_env.advance(torch.as_tensor(action, dtype=self._dtype).reshape(self._action_shape))
        obs, reward, terminated, truncated, info = self._sim.last[0]
        # a program without features needs the batch shape
        new = self.program(t.features) if self._used else self.program({}, batch_shape=(1,))
        info = dict(info)
        info["original_reward"] = float(reward)
        if terminated or truncated:
            info["episode_fitness"] = float(t.stats["episode_fitness"])
        return obs, float(new), terminated, truncated, info

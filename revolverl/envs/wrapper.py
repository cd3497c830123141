"""Use an evolved reward outside TorchRL: a gymnasium wrapper for SB3, CleanRL and friends.

The wrapped env is stepped by :class:`~revolverl.envs.simulators.GymSim` of that one env, and the
features, the end-goal metric and the reward are computed by the code the task env uses: the task's
own methods (decode, info, metric term), :class:`~revolverl.envs.features.FeaturePlan`,
:meth:`~revolverl.tasks.base.Metric.update` and the compiled program. One env's step takes their
numpy path (:meth:`GymSim.step_batch`, :meth:`RewardProgram.on_numpy`): torch's and TensorDict's
per-call costs are several times a toy env's step (``bench/bench_wrapper.py``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

from revolverl import tasks
from revolverl.envs.features import FeaturePlan
from revolverl.envs.simulators.gym import GymSim
from revolverl.envs.transforms import RewardSpec, check_reward
from revolverl.gp.program import RewardProgram
from revolverl.tasks.base import Task


class EvolvedRewardWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Replace a task env's reward by a reward program.

    Every step's ``info`` gets ``original_reward`` (the env's own reward); the step that ends
    an episode also gets ``episode_fitness`` (the task's end-goal metric M of that episode), and
    ``episode_<name>`` for each metric the task reports beside M (``task.reported``).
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
        check_reward(RewardSpec("program", program), self.task)
        self._sim = GymSim(self.task, 1, 0, torch.device("cpu"), envs=[env])
        self._plan = FeaturePlan(self.task, program.used_features)
        self._metric = self.task.metric
        # a `last` metric is the final step's term: computed on the step that ends the episode only (two ufuncs
        # a step on Taxi, a fifth of the wrapper's cost), the same value
        self._metric_each_step = self._metric.mode != "last"
        discrete = bool(self.task.discrete_actions)
        # the action's buffer, filled in place each step (casts as np.asarray would, ~0.3 us less)
        self._act = np.zeros(1, np.int64) if discrete else np.zeros((1, *env.action_space.shape), np.float32)
        self._elapsed = np.zeros(1, dtype=np.int64)
        self._fitness = np.zeros(1)
        self._reporting = self.task.reported  # the task's metrics beside M, read once (a property builds them)
        self._reported = {name: np.zeros(1) for name in self._reporting}

    def reset(self, **kwargs: Any):
        self._sim.reset_envs(None, **kwargs)
        self._elapsed, self._fitness = np.zeros(1, dtype=np.int64), np.zeros(1)
        self._reported = {name: np.zeros(1) for name in self._reporting}
        obs, _, _, _, info = self._sim.last[0]
        return obs, info

    def step(self, action):
        act = self._act
        act[...] = action
        self._elapsed[0] += 1  # in place (the step's batch is read here only), on the item: a ufunc costs ~1 us
        b = self._sim.step_batch(act, self._elapsed)
        obs, reward, terminated, truncated, info = self._sim.last[0]
        if self._metric_each_step or terminated or truncated:
            self._fitness = self._metric.update(self._fitness, self.task.metric_term(b), self._elapsed)
        if self._reported:
            terms, metrics = self.task.reported_terms(b), self._reporting
            self._reported = {k: metrics[k].update(v, terms[k], self._elapsed) for k, v in self._reported.items()}
        info_features = self.task.info_values(b) if self._plan.needs_info else {}
        features = self._plan(b.obs.T, b.obs_prev.T, act, info_features, cast=False)  # cast as the VM loads
        info = dict(info)
        info["original_reward"] = float(reward)
        if terminated or truncated:
            info["episode_fitness"] = float(self._fitness[0])
            info.update({f"episode_{k}": float(v[0]) for k, v in self._reported.items()})
        return obs, float(self.program.on_numpy(features)[0]), terminated, truncated, info

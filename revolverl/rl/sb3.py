"""stable-baselines3's DQN as a registered learner (``algo=sb3_dqn``): the independent learner of the DQN check.

SB3's ``DQN`` trains on the task's gymnasium env wrapped by
:class:`~revolverl.envs.wrapper.EvolvedRewardWrapper` (``original``: the same wrapper, trained on
the env's own reward it reports), so the reward, the features and M are computed by the task env's
code; its training episodes fill a :class:`~revolverl.rl.record.TrainResult` like every learner's, and
:class:`SB3Policy` lets :func:`revolverl.rl.evaluate` run the trained model, so the evaluation episodes
and the record are :func:`~revolverl.evaluation.scoring.score_seed`'s, as for PPO and our DQN.

stable-baselines3 is an optional dependency (the ``bench`` extra): it is imported inside the
functions that need it, so this module imports without it.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import InteractionType, TensorDictModuleBase
from tensordict.nn.probabilistic import interaction_type

from revolverl.envs.make import parse_reward
from revolverl.envs.transforms import RewardSpec
from revolverl.envs.wrapper import EvolvedRewardWrapper
from revolverl.gp.program import RewardProgram
from revolverl.rl.record import TrainResult, seed_run
from revolverl.runtime.config import check_values
from revolverl.runtime.devices import check_device
from revolverl.tasks.base import Task

# the DQN arguments train() sets itself: not left to SB3DQNConfig.settings
_OWN = ("policy", "env", "seed", "verbose", "device", "_init_setup_model")
_SPACES = (gym.spaces.Box, gym.spaces.Discrete)  # the observation spaces SB3Policy passes on
DQN_FIELDS = ("learning_rate", "target_update_interval", "exploration_fraction")  # SB3DQNConfig's DQN arguments


@dataclass
class SB3DQNConfig:
    """stable-baselines3's DQN: the schema of ``conf/algo/sb3_dqn.yaml``, for discrete-action tasks.

    SB3's ``DQN("MlpPolicy", env)`` with its defaults, but the three settings of the project's
    cross-algorithm check (learning rate 1e-4, target update every 10k steps, exploration over 10%
    of training; ``conf/algo/dqn_sb3.yaml`` gives our DQN the same). One env, on the CPU by default.

    Attributes:
        frames: environment steps of one training run (SB3's ``total_timesteps``; it collects in
            steps of ``train_freq``, 4, so a budget that is no multiple of it ends up to 3 steps later).
        learning_rate: Adam step size (SB3's default: 1e-4).
        target_update_interval: environment steps between hard target-network updates (SB3's: 10k).
        exploration_fraction: epsilon-greedy, annealed linearly over that fraction of ``frames`` (SB3's: 0.1).
        settings: other keyword arguments of SB3's ``DQN`` (``learning_starts``, ``buffer_size``,
            ``policy_kwargs``, ...), passed on as they are; the fields above and what the learner sets
            itself (``policy``, ``env``, ``seed``, ``verbose``, ``device``) are refused here.
        eval_episodes: greedy episodes of the trained policy for F_post.
        threads: torch intra-op threads (0: torch's default). SB3's 64x64 MLP on batches of 32 gains
            nothing from more; two threads on a busy 2-core machine made each gradient step about 4x slower.
        device: where SB3's networks live (checked against this machine).

    Examples:
        >>> SB3DQNConfig(frames=2000).learning_rate
        0.0001
        >>> SB3DQNConfig(exploration_fraction=1.5)
        Traceback (most recent call last):
        ...
        ValueError: algo.exploration_fraction=1.5 is invalid: must be in (0, 1]
    """

    frames: int = 500_000
    learning_rate: float = 1e-4
    target_update_interval: int = 10_000
    exploration_fraction: float = 0.1
    settings: dict[str, Any] = field(default_factory=dict)
    eval_episodes: int = 10
    threads: int = 1
    device: str = "cpu"

    def __post_init__(self):
        check_values("algo", self, {
            **{k: (getattr(self, k) > 0, "positive") for k in ("frames", "learning_rate", "target_update_interval")},
            "exploration_fraction": (0.0 < self.exploration_fraction <= 1.0, "in (0, 1]"),
            "eval_episodes": (self.eval_episodes >= 0, ">= 0"),
            "threads": (self.threads >= 0, ">= 0 (0: torch's default)"),
        })  # fmt: skip
        check_device(self.device)
        if self.settings:
            from stable_baselines3 import DQN  # optional dependency: only settings to check need it here

            accepted = sorted(set(inspect.signature(DQN).parameters) - {*_OWN, *DQN_FIELDS})
            for key in self.settings:
                if key not in accepted:
                    raise ValueError(f"algo.settings.{key} is not an argument of SB3's DQN left to settings; "
                                     f"accepted: {accepted} (and algo.{', algo.'.join(DQN_FIELDS)})")  # fmt: skip

    def check_task(self, task: Task) -> None:
        """Raise ``ValueError`` when SB3's DQN cannot train on ``task``: it needs discrete actions and a
        Box or Discrete observation space."""
        if not task.discrete_actions:
            raise ValueError(f"algo=sb3_dqn needs discrete actions; env {task.name!r} has a continuous action space")
        space = task.make_gym_env().observation_space
        if not isinstance(space, _SPACES):
            raise ValueError(f"algo=sb3_dqn needs a Box or Discrete observation space; env {task.name!r} has {space}")

    def dqn_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of SB3's ``DQN`` these settings give (but the env, seed and device)."""
        return {k: getattr(self, k) for k in DQN_FIELDS} | dict(self.settings)


class _Original(gym.Wrapper):
    """Train on the env's own reward (the wrapper's ``original_reward``), keeping its ``episode_fitness``."""

    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        return obs, info["original_reward"], terminated, truncated, info


def gym_env(task: Task, reward: RewardSpec | str) -> gym.Env:
    """The task's gymnasium env with ``reward`` (``original``, or a program: ``expr:...``, ``file:...``).

    Every step's ``info`` has ``original_reward``, and the last of an episode ``episode_fitness`` (M).

    Raises:
        ValueError: a bad spec, or a kind this env cannot give (``no_penalty``).

    Examples:
        >>> from revolverl import tasks
        >>> env = gym_env(tasks.get("taxi"), "expr:-1.0")
        >>> _ = env.reset(seed=0)
        >>> env.step(0)[1]
        -1.0
    """
    spec = parse_reward(reward, task)
    if spec.kind == "original":  # a program that reads nothing: the wrapper's info, the env's own reward
        zero = RewardProgram.from_string("0.0", task.features)
        return _Original(EvolvedRewardWrapper(task.make_gym_env(), zero, task))
    if spec.kind != "program":
        raise ValueError(f"algo=sb3_dqn cannot train on reward {spec.kind!r}; accepted: original, a reward program "
                         "(expr:<prefix expression>, file:<reward json>)")  # fmt: skip
    return EvolvedRewardWrapper(task.make_gym_env(), spec.program, task)


class SB3Policy:
    """An SB3 model as the ``model`` :func:`revolverl.rl.evaluate` takes: its :meth:`collector_policy` acts
    through ``model.predict``, greedy under TorchRL's DETERMINISTIC exploration type, sampled under RANDOM.

    A Discrete observation space gets the task env's ``[..., 1]`` state index as SB3's batch of indices;
    a Discrete action is written as the env's integer, a Box one as float32 (``predict`` clips it to the bounds).

    Examples:
        >>> from stable_baselines3 import DQN  # doctest: +SKIP
        >>> from revolverl import tasks  # doctest: +SKIP
        >>> from revolverl.rl import evaluate  # doctest: +SKIP
        >>> task = tasks.get("taxi")  # doctest: +SKIP
        >>> model = DQN("MlpPolicy", gym_env(task, "original"), device="cpu")  # doctest: +SKIP
        >>> len(evaluate(task, "original", SB3Policy(model), 2)["fitness"])  # doctest: +SKIP
        2
    """

    def __init__(self, model: Any):
        self.model = model

    def collector_policy(self) -> TensorDictModuleBase:
        """A TensorDict module writing ``action`` from ``observation``."""
        return _Act(self.model)

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The SB3 policy's parameters (what ``revolverl.train`` saves as ``policy.pt``)."""
        return self.model.policy.state_dict()


class _Act(TensorDictModuleBase):
    in_keys, out_keys = ["observation"], ["action"]

    def __init__(self, model: Any):
        super().__init__()
        self.model = model
        self.discrete_obs = isinstance(model.observation_space, gym.spaces.Discrete)
        self.discrete_actions = isinstance(model.action_space, gym.spaces.Discrete)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        batch = td.batch_size
        obs = td.get("observation").cpu().numpy()
        if self.discrete_obs:  # the env's [..., 1] index: SB3's batch of indices
            obs = obs.reshape(batch)
        deterministic = interaction_type() != InteractionType.RANDOM
        action, _ = self.model.predict(obs, deterministic=deterministic)
        if self.discrete_actions:
            td.set("action", torch.as_tensor(np.asarray(action), dtype=torch.int64).reshape(batch))
        else:
            td.set("action", torch.as_tensor(action, dtype=torch.float32).reshape(*batch, -1))
        return td


def train(
    task: Task,
    reward: RewardSpec | str,
    cfg: SB3DQNConfig,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> TrainResult:
    """Train SB3's DQN on ``task`` with ``reward``; record every finished training episode's M.

    The curve has one row per finished training episode (frames, M, original return, return).

    Raises:
        ValueError: the task (:meth:`SB3DQNConfig.check_task`) or the reward (:func:`gym_env`) does not fit.
    """
    from stable_baselines3 import DQN  # optional dependency: only this learner needs it
    from stable_baselines3.common.callbacks import BaseCallback

    cfg.check_task(task)
    seed_run(cfg.threads, seed)
    t0 = time.perf_counter()
    env = gym_env(task, reward)
    result = TrainResult()
    running = np.zeros(2)  # the episode's original and trained-on returns so far

    class Record(BaseCallback):
        def _on_step(self) -> bool:
            info, done = self.locals["infos"][0], bool(self.locals["dones"][0])
            running[:] += (info["original_reward"], float(self.locals["rewards"][0]))
            fitness = info.get("episode_fitness", np.nan)  # only on an episode's last step
            result.add(np.array([[done]]), np.array([[fitness]]), *(np.array([[x]]) for x in running), curve=False)
            if done:
                result.curve.append((result.frames, float(fitness), *map(float, running)))
                running[:] = 0.0
            return True

        def _on_rollout_end(self) -> None:
            if progress is not None:
                progress(result.frames, cfg.frames)

    model = DQN("MlpPolicy", env, seed=seed, verbose=0, device=cfg.device, **cfg.dqn_kwargs())
    model.learn(total_timesteps=cfg.frames, callback=Record())
    env.close()
    result.model = SB3Policy(model)
    result.wall_time = time.perf_counter() - t0
    return result

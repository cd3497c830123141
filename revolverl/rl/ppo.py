"""PPO on TorchRL's collector: one learner (K = 1) of the PPO core, F_train and the curve recorded on the way."""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.collectors import Collector

from revolverl.envs.make import make_env
from revolverl.envs.task_env import stagger_cuts
from revolverl.envs.transforms import RewardSpec
from revolverl.rl.core import PPOCore
from revolverl.rl.networks import DISTRIBUTIONS, BatchedActorCritic, CollectorPolicy, make_actor_critic
from revolverl.rl.record import TrainResult, episode_returns, seed_run
from revolverl.runtime.config import check_value, check_values
from revolverl.runtime.devices import check_device
from revolverl.tasks.base import Task


@dataclass
class PPOConfig:
    """PPO settings: the schema of ``conf/algo/ppo.yaml``, and the one place of their defaults.

    The paper gives only ``frames`` (1M) and ``frames_per_batch`` (2048); every other default
    is ours, marked *ours* below: SB3's PPO defaults, but for 16 sub-envs x 128 steps in place of
    1 x 2048 and the staggered starts. The policy's distribution, the constant rate and no
    observation normalisation are SB3's since issue 34: with the TanhNormal, an annealed rate and
    normalised observations (the defaults before it) our PPO trained the original reward
    significantly worse than SB3's at 200k frames on Hopper and Inverted Double Pendulum
    (``docs/results/ppo_parity/``). Tasks change some of them in ``conf/algo_env/ppo_<env>.yaml``,
    the same for every reward of the task (the discrete ones keep the annealed rate and the
    normalisation they were tuned with).

    Attributes:
        frames: environment steps of one training run (the paper's: 1M).
        frames_per_batch: frames collected per iteration, over all envs (the paper's: 2048).
        num_envs: sub-envs stepped together in one process (ours).
        num_workers: processes (TorchRL ``ParallelEnv``) when > 1 (ours).
        stagger_starts: start the training sub-envs out of phase (ours: on): every full reset cuts
            sub-env ``i`` of ``E``'s first episode to ``limit - i * limit // E`` steps, and those cut
            episodes are left out of F_train and the curve. With all 16 starting together, a task
            whose episodes run to the time limit keeps them in phase, and every batch holds one
            stretch of 16 episodes: on Swimmer at 50k frames that gave F_post -0.13 m against SB3's
            1.71 (staggered 1.73; ``docs/results/ppo_parity/``). Evaluation envs are never staggered;
            the committed results from before it pin ``false``.
        epochs, minibatch_size: optimisation passes per batch and minibatch size (ours: 10, 64).
        lr, anneal_lr: Adam learning rate, linearly annealed to 0 when ``anneal_lr`` (ours: 3e-4, off).
        gamma, lmbda: discount and GAE lambda (ours: 0.99, 0.95).
        clip_epsilon, entropy_coeff, critic_coeff, max_grad_norm: the PPO loss (ours: 0.2, 0, 0.5, 0.5).
        normalize_advantage, normalize_obs: per-minibatch advantages, and observations by running
            statistics (ours: on, off).
        normalize_reward, reward_clip: divide the trained-on rewards by a running standard deviation of
            the discounted return and clip them to ``[-reward_clip, reward_clip]``, as SB3's
            ``VecNormalize`` and gymnasium's ``NormalizeReward`` (:class:`~revolverl.rl.norm.ReturnScale`;
            ours: off, the paper's setting, and 10, SB3's). It changes what the learner sees only: F_train,
            F_post and the recorded returns stay the program's own.
        hidden, activation: the MLPs of actor and critic (ours: 64x64, tanh).
        dist: a continuous policy's distribution: ``normal`` (ours: an unsquashed diagonal Normal whose
            actions the env clips to the bounds, greedy action ``clip(loc)``: SB3's) or ``tanh_normal``
            (TorchRL's ``TanhNormal`` within the action bounds; greedy action ``tanh(loc)``). Log-std
            starts at 0.
        eval_episodes: episodes of the trained policy (deterministic) for F_post (ours: the paper's
            n is not given; its Fig. 6 evaluates 100 per seed, as ``recipes/compare.py`` does).
        threads: torch intra-op threads (1: small MLPs gain nothing from more, and several
            runs side by side would oversubscribe the cores); 0 leaves torch's default.
        device: where networks and envs live: ``cpu``, ``cuda``, ``cuda:i`` (checked against this machine).
        compile: ``auto``, ``true`` or ``false`` (ours: ``auto``): each minibatch step's loss, gradient
            and clipping as one ``torch.compile`` graph, and a population's continuous sampling as
            another, both with Inductor's decomposed tanh. On the Hopper shapes the update takes less
            than half of the eager time and the sampling a third (``bench/README.md``), for 20-24 s of
            compilation per process and shape (7-15 s from the on-disk cache); not bit-identical to
            the eager path (~1e-7). ``auto`` compiles continuous-action trainings of at least 32,768
            frames per learner, where that pays (:func:`revolverl.rl.core.compiles`); the committed
            results pin ``false``.

    Examples:
        >>> PPOConfig(compile="false").compile, PPOConfig().compile
        (False, 'auto')
        >>> PPOConfig(compile="sometimes")
        Traceback (most recent call last):
        ...
        ValueError: algo.compile='sometimes' is invalid: must be auto, true or false
    """

    frames: int = 1_000_000
    frames_per_batch: int = 2048
    num_envs: int = 16
    num_workers: int = 1
    stagger_starts: bool = True
    epochs: int = 10
    minibatch_size: int = 64
    lr: float = 3e-4
    anneal_lr: bool = False
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coeff: float = 0.0
    critic_coeff: float = 0.5
    max_grad_norm: float = 0.5
    normalize_advantage: bool = True
    normalize_obs: bool = False
    normalize_reward: bool = False
    reward_clip: float = 10.0
    hidden: tuple[int, ...] = (64, 64)
    activation: str = "tanh"
    dist: str = "normal"
    eval_episodes: int = 10
    threads: int = 1
    device: str = "cpu"
    compile: bool | str = "auto"

    def __post_init__(self):
        self.hidden = tuple(self.hidden)
        modes = {"auto": "auto", "true": True, "false": False}
        if isinstance(self.compile, str) and self.compile.lower() in modes:  # YAML and the CLI give true/false
            self.compile = modes[self.compile.lower()]
        check_value(isinstance(self.compile, bool) or self.compile == "auto", "algo.compile", self.compile,
                    "auto, true or false")  # fmt: skip
        check_value(self.dist in DISTRIBUTIONS, "algo.dist", self.dist, " or ".join(sorted(DISTRIBUTIONS)))
        positive = ("frames", "frames_per_batch", "num_envs", "num_workers", "epochs", "lr", "reward_clip")
        check_values("algo", self, {
            **{k: (getattr(self, k) > 0, "positive") for k in positive},
            "minibatch_size": (0 < self.minibatch_size <= self.frames_per_batch, "positive and <= frames_per_batch"),
            "eval_episodes": (self.eval_episodes >= 0, ">= 0"),
        })  # fmt: skip
        check_device(self.device)
        if self.frames_per_batch % (self.num_envs * self.num_workers):
            raise ValueError(
                f"algo.frames_per_batch={self.frames_per_batch} must be a multiple of "
                f"num_envs * num_workers = {self.num_envs * self.num_workers}"
            )

    def check_task(self, task: Task) -> None:
        """PPO trains on every task (discrete and continuous actions)."""


class PPOLearner:
    """One PPO learner that trains in segments: :meth:`run` continues where the last call stopped.

    The learning-rate schedule always spans ``cfg.frames``, so training in
    segments gives the same updates as one :func:`train` call. Baselines that
    evolve rewards alongside policies (LISR) or learn a shaping reward (ReLara,
    ROSA) build on this, through :attr:`reward_hook` and :meth:`state_dict`.

    Args:
        task: the task.
        reward: the reward to train on (see :func:`revolverl.envs.parse_reward`).
        cfg: PPO settings.
        seed: seeds torch, numpy and the envs.
        keep_features: keep the reward ``features`` in the collected batches (for a ``reward_hook``).

    Attributes:
        reward_hook: if set, called with each collected batch before its episodes are
            recorded and before GAE; it may rewrite ``("next", "reward")`` in place, and
            the recorded returns (``train_returns``, the curve's last column) are then
            those of the rewritten reward. The end-goal metric M is untouched.
        result: the :class:`TrainResult` filled so far.
        iteration, iterations: iterations done, and in all of ``cfg.frames``.
    """

    def __init__(
        self, task: Task, reward: RewardSpec | str, cfg: PPOConfig, seed: int = 0, keep_features: bool = False
    ):
        t0 = time.perf_counter()
        seed_run(cfg.threads, seed)
        self.cfg = cfg
        self.env = make_env(
            task, reward, cfg.num_envs, seed, cfg.num_workers, cfg.device, keep_features, cfg.stagger_starts
        )
        self.ac = make_actor_critic(
            task.obs_dim,
            self.env.action_spec,
            task.discrete_actions,
            cfg.hidden,
            cfg.activation,
            cfg.normalize_obs,
            task.obs_categories,
            cfg.dist,
        )
        self.iterations = math.ceil(cfg.frames / cfg.frames_per_batch)
        self.iteration = 0
        # the learner trains as K = 1 of the PPO core; self.ac follows it after every iteration
        self.net = BatchedActorCritic([self.ac], cfg.device)
        self.core = PPOCore(self.net, cfg)
        self.collector = Collector(
            self.env,
            CollectorPolicy(self.net),
            device=cfg.device,
            frames_per_batch=cfg.frames_per_batch,
            total_frames=-1,  # endless: run() decides how many batches to take
            auto_register_policy_transforms=False,
            trust_policy=True,  # our own policy module: skip the collector's wrapping and checks
            track_traj_ids=False,  # not read: episodes are told apart by done flags
            use_buffers=True,
        )
        self._batches = iter(self.collector)
        self.result = TrainResult(model=self.ac)
        if cfg.stagger_starts:  # the collector's first reset cut these sub-envs' first episodes
            cuts = stagger_cuts(cfg.num_workers * cfg.num_envs, task.max_episode_steps)
            self.result.skip = (cuts < task.max_episode_steps).reshape(self.env.batch_size).numpy()
        self.reward_hook: Callable[[TensorDictBase], None] | None = None
        self._running_return: torch.Tensor | None = None  # per env, under the hook's reward
        self.result.wall_time = time.perf_counter() - t0

    @property
    def done(self) -> bool:
        """Whether all of ``cfg.frames`` has been trained."""
        return self.iteration >= self.iterations

    def run(self, frames: int | None = None, progress: Callable[[int, int], None] | None = None) -> TrainResult:
        """Train ``frames`` more frames (rounded up to whole batches; default: the rest of ``cfg.frames``).

        Args:
            frames: frames to train now; never beyond ``cfg.frames`` in all.
            progress: called with (frames so far, total frames) after each iteration.
        """
        t0 = time.perf_counter()
        cfg = self.cfg
        todo = self.iterations if frames is None else math.ceil(frames / cfg.frames_per_batch)
        stop = min(self.iterations, self.iteration + todo)
        while self.iteration < stop:
            batch = next(self._batches)
            if self.reward_hook is not None:
                self.reward_hook(batch)
                self._episode_returns(batch)
            self.result.record(batch)
            self.core.learn_batch(self.iteration / self.iterations, batch)
            self.net.write_into(0, self.ac)
            self.iteration += 1
            if progress is not None:
                progress(self.result.frames, self.iterations * cfg.frames_per_batch)
        self.result.wall_time += time.perf_counter() - t0
        return self.result

    def _episode_returns(self, batch: TensorDictBase) -> None:
        # the env summed its own reward; after a hook, the return is that of the rewritten one
        reward = batch.get(("next", "reward"))
        steps = reward.shape[batch.ndim - 1]
        r = reward.reshape(1, -1, steps)
        d = batch.get(("next", "done")).reshape(r.shape)
        if self._running_return is None:
            self._running_return = torch.zeros(r.shape[:2], dtype=torch.float64, device=r.device)
        out, self._running_return = episode_returns(r, d, self._running_return)
        batch.set(("next", "episode_return"), out.reshape(reward.shape))

    def state_dict(self) -> dict[str, Any]:
        """Copies of the model's, the optimiser's and the return statistics' state (what :meth:`load_state_dict`
        takes)."""
        state = {"model": self.ac.state_dict(), "optim": self.core.moments(0), "returns": self.core.return_stats(0)}
        return copy.deepcopy(state)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Take over another learner's policy, critic, normalisation, optimiser and return statistics."""
        self.ac.load_state_dict(state["model"])
        self.net.read_from(0, self.ac)
        self.core.load_moments([copy.deepcopy(state["optim"])])
        self.core.load_return_stats([state.get("returns")])

    def checkpoint(self) -> dict[str, Any]:
        """Everything :meth:`restore` needs to go on training in another learner (or process).

        The learner's own state (model, optimiser, position in the schedule, the record so
        far, the random state), in the format of a population learner's checkpoint; not the
        envs': a restored learner starts new episodes, so the episodes running at the
        checkpoint are not counted and the run is statistically, not exactly, the one
        :meth:`run` would have gone on with.
        """
        rng = {"torch": torch.get_rng_state(), "numpy": np.random.get_state()}
        return {**self.state_dict(), "iteration": self.iteration, "result": self.result.state(), "rng": rng}

    def restore(self, checkpoint: dict[str, Any]) -> None:
        """Continue from :meth:`checkpoint` of a learner with the same task, reward and settings."""
        self.load_state_dict(checkpoint)
        self.iteration = int(checkpoint["iteration"])
        torch.set_rng_state(checkpoint["rng"]["torch"])  # action samples and minibatches go on, not over
        np.random.set_state(checkpoint["rng"]["numpy"])
        for k, v in copy.deepcopy(checkpoint["result"]).items():
            setattr(self.result, k, v)

    def close(self) -> None:
        """Shut the collector and the env down."""
        self.collector.shutdown()  # closes the env too (a second close raises for a ParallelEnv)


def train(
    task: Task,
    reward: RewardSpec | str,
    cfg: PPOConfig,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> TrainResult:
    """Train PPO on ``task`` with ``reward`` for ``cfg.frames``; record every finished episode's M.

    Args:
        task: the task.
        reward: the reward to train on (see :func:`revolverl.envs.parse_reward`).
        cfg: PPO settings.
        seed: seeds torch, the envs and the collector.
        progress: called with (frames so far, total frames) after each iteration.
    """
    learner = PPOLearner(task, reward, cfg, seed)
    try:
        return learner.run(progress=progress)
    finally:
        learner.close()

"""PPO on TorchRL: collector, GAE, ClipPPOLoss; F_train and the learning curve recorded along the way."""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from revolverl.envs.make import make_env
from revolverl.envs.transforms import RewardSpec
from revolverl.rl.loss import FusedPPOLoss
from revolverl.rl.networks import ActorCritic, RunningNorm, make_actor_critic, take_rows
from revolverl.tasks.base import Task


@dataclass
class PPOConfig:
    """PPO settings: the schema of ``conf/algo/ppo.yaml``, and the one place of their defaults.

    The paper gives only ``frames`` (1M) and ``frames_per_batch`` (2048); every other default
    is ours (CleanRL's and SB3's MuJoCo PPO settings), marked *ours* below. Tasks change some
    of them in ``conf/algo_env/ppo_<env>.yaml``, the same for every reward of the task.

    Attributes:
        frames: environment steps of one training run (the paper's: 1M).
        frames_per_batch: frames collected per iteration, over all envs (the paper's: 2048).
        num_envs: sub-envs stepped together in one process (ours).
        num_workers: processes (TorchRL ``ParallelEnv``) when > 1 (ours).
        epochs, minibatch_size: optimisation passes per batch and minibatch size (ours: 10, 64).
        lr, anneal_lr: Adam learning rate, linearly annealed to 0 when ``anneal_lr`` (ours: 3e-4, on).
        gamma, lmbda: discount and GAE lambda (ours: 0.99, 0.95).
        clip_epsilon, entropy_coeff, critic_coeff, max_grad_norm: the PPO loss (ours: 0.2, 0, 0.5, 0.5).
        normalize_advantage, normalize_obs: standard normalisations (ours: both on).
        hidden, activation: the MLPs of actor and critic (ours: 64x64, tanh).
        eval_episodes: episodes of the trained policy (deterministic) for F_post (ours: the paper's
            n is not given; its Fig. 6 evaluates 100 per seed, as ``recipes/compare.py`` does).
        threads: torch intra-op threads (1: small MLPs gain nothing from more, and several
            runs side by side would oversubscribe the cores); 0 leaves torch's default.
        loss: ``fused`` (:class:`~revolverl.rl.loss.FusedPPOLoss`, same math, less overhead)
            or ``torchrl`` (``ClipPPOLoss``).
        device: where networks and envs live: ``cpu``, ``cuda``, ``cuda:i`` (checked against this machine).
    """

    frames: int = 1_000_000
    frames_per_batch: int = 2048
    num_envs: int = 16
    num_workers: int = 1
    epochs: int = 10
    minibatch_size: int = 64
    lr: float = 3e-4
    anneal_lr: bool = True
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coeff: float = 0.0
    critic_coeff: float = 0.5
    max_grad_norm: float = 0.5
    normalize_advantage: bool = True
    normalize_obs: bool = True
    hidden: tuple[int, ...] = (64, 64)
    activation: str = "tanh"
    eval_episodes: int = 10
    loss: str = "fused"
    threads: int = 1
    device: str = "cpu"

    def __post_init__(self):
        self.hidden = tuple(self.hidden)
        checks = {
            "frames": self.frames > 0,
            "frames_per_batch": self.frames_per_batch > 0,
            "num_envs": self.num_envs > 0,
            "num_workers": self.num_workers > 0,
            "epochs": self.epochs > 0,
            "minibatch_size": 0 < self.minibatch_size <= self.frames_per_batch,
            "lr": self.lr > 0,
            "eval_episodes": self.eval_episodes >= 0,
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            k = bad[0]
            raise ValueError(
                f"algo.{k}={getattr(self, k)!r} is invalid: must be positive (minibatch <= frames_per_batch)"
            )
        if self.loss not in ("fused", "torchrl"):
            raise ValueError(f"algo.loss={self.loss!r}; accepted: ['fused', 'torchrl']")
        from revolverl.runtime.devices import check_device

        check_device(self.device)
        if self.frames_per_batch % (self.num_envs * self.num_workers):
            raise ValueError(
                f"algo.frames_per_batch={self.frames_per_batch} must be a multiple of "
                f"num_envs * num_workers = {self.num_envs * self.num_workers}"
            )

    def check_task(self, task: Task) -> None:
        """PPO trains on every task (discrete and continuous actions)."""


@dataclass
class TrainResult:
    """What one PPO run gives back.

    Attributes:
        train_fitness: M of every episode finished during training, in order.
        train_original_returns, train_returns: their original and trained-on returns.
        curve: rows (frames, mean M, mean original return, mean program return) per iteration.
        frames: frames collected; wall_time: seconds.
        model: the trained actor-critic.
    """

    train_fitness: list[float] = field(default_factory=list)
    train_original_returns: list[float] = field(default_factory=list)
    train_returns: list[float] = field(default_factory=list)
    curve: list[tuple[int, float, float, float]] = field(default_factory=list)
    frames: int = 0
    wall_time: float = 0.0
    model: ActorCritic | None = None

    def record(self, batch: TensorDictBase) -> dict[str, torch.Tensor]:
        """Count a collected batch's frames and keep its finished episodes; returns those episodes."""
        self.frames += batch.numel()
        ep = finished_episodes(batch)
        self.train_fitness += ep["fitness"].tolist()
        self.train_original_returns += ep["original_return"].tolist()
        self.train_returns += ep["return"].tolist()
        return ep

    @property
    def F_train(self) -> float:
        """Mean M over all episodes finished during training (NaN if none finished)."""
        return float(np.mean(self.train_fitness)) if self.train_fitness else float("nan")


def finished_episodes(batch: TensorDictBase) -> dict[str, torch.Tensor]:
    """M, original return and trained-on return of the episodes that end in ``batch``."""
    nxt = batch.get("next")
    done = nxt.get("done").squeeze(-1)
    return {
        "fitness": nxt.get("episode_fitness").squeeze(-1)[done],
        "original_return": nxt.get("episode_original_return").squeeze(-1)[done],
        "return": nxt.get("episode_return").squeeze(-1)[done],
    }


def seed_run(threads: int, seed: int) -> None:
    """Set torch's thread count (``threads > 0``) and seed torch and numpy for one training run."""
    if threads > 0:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)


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
        self.env = make_env(task, reward, cfg.num_envs, seed, cfg.num_workers, cfg.device, keep_features)
        self.ac = make_actor_critic(
            task.obs_dim,
            self.env.action_spec,
            task.discrete_actions,
            cfg.hidden,
            cfg.activation,
            cfg.normalize_obs,
            task.obs_categories,
        )
        self.update = PPOUpdate(self.ac, cfg)
        self.gae = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=self.ac.critic, average_gae=False)
        self.iterations = math.ceil(cfg.frames / cfg.frames_per_batch)
        self.iteration = 0
        self.collector = Collector(
            self.env,
            self.ac.collector_policy(),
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
            ep = self.result.record(batch)
            mean = [float(v.mean()) if v.numel() else float("nan") for v in ep.values()]
            self.result.curve.append((self.result.frames, *mean))
            if cfg.anneal_lr:
                self.update.set_lr(cfg.lr * (1.0 - self.iteration / self.iterations))
            with torch.no_grad():
                self.gae(batch)
            self.update(batch.reshape(-1))
            if isinstance(self.ac.norm, RunningNorm):  # after the update: one iteration sees one normalisation
                self.ac.norm.update(batch.get("observation"))
            self.iteration += 1
            if progress is not None:
                progress(self.result.frames, self.iterations * cfg.frames_per_batch)
        self.result.wall_time += time.perf_counter() - t0
        return self.result

    def _episode_returns(self, batch: TensorDictBase) -> None:
        # the env summed its own reward; after a hook, the return is that of the rewritten one
        reward = batch.get(("next", "reward")).to(torch.float64)
        done = batch.get(("next", "done"))
        steps = reward.shape[batch.ndim - 1]
        r, d = reward.reshape(-1, steps), done.reshape(-1, steps)
        if self._running_return is None:
            self._running_return = torch.zeros(r.shape[0], dtype=torch.float64, device=r.device)
        out, acc = torch.empty_like(r), self._running_return
        for t in range(steps):
            acc = acc + r[:, t]
            out[:, t] = acc
            acc = acc.masked_fill(d[:, t], 0.0)
        self._running_return = acc
        batch.set(("next", "episode_return"), out.reshape(reward.shape))

    def state_dict(self) -> dict[str, Any]:
        """Copies of the model's and the optimiser's state (what :meth:`load_state_dict` takes)."""
        return copy.deepcopy({"model": self.ac.state_dict(), "optim": self.update.optim.state_dict()})

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Take over another learner's policy, critic, normalisation and optimiser state."""
        self.ac.load_state_dict(state["model"])
        self.update.optim.load_state_dict(copy.deepcopy(state["optim"]))

    def checkpoint(self) -> dict[str, Any]:
        """Everything :meth:`restore` needs to go on training in another learner (or process).

        The learner's own state (model, optimiser, position in the schedule, the record so
        far, the random state); not the envs': a restored learner starts new episodes, so the
        episodes running at the checkpoint are not counted and the run is statistically, not
        exactly, the one :meth:`run` would have gone on with.
        """
        record = copy.deepcopy({k: v for k, v in vars(self.result).items() if k != "model"})
        rng = {"torch": torch.get_rng_state(), "numpy": np.random.get_state()}
        return {**self.state_dict(), "iteration": self.iteration, "result": record, "rng": rng}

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


class PPOUpdate:
    """Epochs of minibatch Adam steps on one batch, with the fused or the TorchRL loss.

    Called with a flat batch holding ``observation``, ``action``, ``action_log_prob``,
    ``advantage`` and ``value_target`` (the fused loss), as GAE leaves it. Shaping
    agents (ReLara, ROSA) reuse it for their own actor-critic.
    """

    def __init__(self, ac: ActorCritic, cfg: PPOConfig):
        self.cfg, self.ac = cfg, ac
        if cfg.loss == "torchrl":
            self.loss = ClipPPOLoss(
                ac.actor,
                ac.critic,
                clip_epsilon=cfg.clip_epsilon,
                entropy_bonus=cfg.entropy_coeff > 0,
                entropy_coeff=cfg.entropy_coeff,
                critic_coeff=cfg.critic_coeff,
                loss_critic_type="l2",
                normalize_advantage=cfg.normalize_advantage,
            )
            self.params = list(self.loss.parameters())
        else:
            self.loss = FusedPPOLoss(ac, cfg.clip_epsilon, cfg.entropy_coeff, cfg.critic_coeff, cfg.normalize_advantage)
            self.params = ac.parameters()
        self.optim = torch.optim.Adam(self.params, lr=cfg.lr, eps=1e-5, fused=True)

    def set_lr(self, lr: float) -> None:
        for group in self.optim.param_groups:
            group["lr"] = lr

    def step(self, terms: dict[str, torch.Tensor]) -> None:
        total = sum(v for k, v in terms.items() if k.startswith("loss_"))
        self.optim.zero_grad(set_to_none=True)
        total.backward()
        torch.nn.utils.clip_grad_norm_(self.params, self.cfg.max_grad_norm)
        self.optim.step()

    def __call__(self, data: TensorDictBase) -> None:
        cfg, n = self.cfg, data.shape[0]
        if cfg.loss == "fused":
            keys = ("observation", "action", "action_log_prob", "advantage", "value_target")
            tensors = [data.get(k) for k in keys]
            with torch.no_grad():
                tensors[0] = self.ac.norm(tensors[0])  # fixed within an iteration: normalise once
        size = min(cfg.minibatch_size, n)  # a batch smaller than a minibatch (a shaper's subset) is one
        for _ in range(cfg.epochs):
            perm = torch.randperm(n)
            for start in range(0, n - size + 1, size):
                idx = perm[start : start + size]
                if cfg.loss == "fused":
                    self.step(self.loss.on_normalized(*(take_rows(t, idx) for t in tensors)))
                else:
                    self.step(dict(self.loss(data[idx]).items()))

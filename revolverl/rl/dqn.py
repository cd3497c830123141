"""DQN on TorchRL (``DQNLoss``), for discrete-action tasks: the paper's cross-algorithm check on Taxi.

The same envs, reward transforms and episode bookkeeping as PPO (:mod:`revolverl.rl.ppo`);
a Q-network MLP, epsilon-greedy exploration annealed linearly, a uniform replay
buffer, a hard-updated target network. Defaults follow the usual DQN settings for
small discrete tasks (those of SB3's ``DQN`` where they carry over; see
:class:`DQNConfig`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from tensordict.nn import TensorDictSequential
from torch import nn
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers import RandomSampler
from torchrl.modules import MLP, EGreedyModule, QValueActor
from torchrl.objectives import DQNLoss, HardUpdate

from revolverl.envs.make import make_env
from revolverl.envs.transforms import RewardSpec
from revolverl.rl.networks import ACTIVATIONS
from revolverl.rl.norm import DenseObservation
from revolverl.rl.record import TrainResult, seed_run
from revolverl.runtime.config import check_values
from revolverl.runtime.devices import check_device
from revolverl.tasks.base import Task

CURVE_FRAMES = 2048  # frames per learning-curve row (PPO's default batch)


@dataclass
class DQNConfig:
    """DQN settings: the schema of ``conf/algo/dqn.yaml``, and the one place of their defaults.

    The paper names DQN for its cross-algorithm check on Taxi but gives none of its settings:
    every default here is ours (usual DQN settings for small discrete tasks).

    Attributes:
        frames: environment steps of one training run.
        num_envs: sub-envs stepped together.
        frames_per_batch, updates_per_batch: ``frames_per_batch`` frames (over all envs) are
            collected between rounds of ``updates_per_batch`` gradient steps (32 and 4: one gradient
            step per 8 frames).
        buffer_size, batch_size, learning_starts: replay buffer capacity, minibatch size,
            frames collected before the first update.
        lr, gamma, max_grad_norm: Adam step size, discount, gradient-norm clip.
        target_update: gradient steps between hard target-network updates.
        eps_init, eps_end, exploration_fraction: epsilon-greedy, annealed linearly over
            that fraction of ``frames``.
        double_dqn, loss_function: DQN variant and TD loss (``smooth_l1`` is the Huber loss).
        hidden, activation: the Q-network MLP.
        eval_episodes: greedy episodes of the trained policy for F_post.
        threads: torch intra-op threads (0: torch's default).
        device: where networks and envs live (checked against this machine).
    """

    frames: int = 500_000
    num_envs: int = 8
    frames_per_batch: int = 32
    updates_per_batch: int = 4  # one gradient step per 8 frames
    buffer_size: int = 100_000
    batch_size: int = 64
    learning_starts: int = 1_000
    lr: float = 1e-3
    gamma: float = 0.99
    max_grad_norm: float = 10.0
    target_update: int = 1_000
    eps_init: float = 1.0
    eps_end: float = 0.05
    exploration_fraction: float = 0.2
    double_dqn: bool = False
    loss_function: str = "smooth_l1"
    hidden: tuple[int, ...] = (64, 64)
    activation: str = "relu"
    eval_episodes: int = 10
    threads: int = 1
    device: str = "cpu"

    def __post_init__(self):
        self.hidden = tuple(self.hidden)
        positive = ("frames", "num_envs", "frames_per_batch", "updates_per_batch", "buffer_size", "batch_size")
        check_values("algo", self, {
            **{k: (getattr(self, k) > 0, "positive") for k in (*positive, "target_update", "lr", "gamma")},
            "exploration_fraction": (0.0 < self.exploration_fraction <= 1.0, "in (0, 1]"),
        })  # fmt: skip
        if self.frames_per_batch % self.num_envs:
            raise ValueError(
                f"algo.frames_per_batch={self.frames_per_batch} must be a multiple of num_envs={self.num_envs}"
            )
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"algo.activation={self.activation!r}; accepted: {sorted(ACTIVATIONS)}")
        if self.loss_function not in ("l2", "l1", "smooth_l1"):
            raise ValueError(f"algo.loss_function={self.loss_function!r}; accepted: ['l1', 'l2', 'smooth_l1']")
        check_values("algo", self, {"eval_episodes": (self.eval_episodes >= 0, ">= 0")})
        check_device(self.device)

    def check_task(self, task: Task) -> None:
        """Raise ``ValueError`` when DQN cannot train on ``task``: it needs discrete actions."""
        if not task.discrete_actions:
            raise ValueError(f"algo=dqn needs discrete actions; env {task.name!r} has a continuous action space")


class QModel(nn.Module):
    """The trained Q-network; :meth:`collector_policy` is the greedy policy (what evaluation runs)."""

    def __init__(self, actor: QValueActor):
        super().__init__()
        self.actor = actor

    def collector_policy(self) -> QValueActor:
        return self.actor


def train(
    task: Task,
    reward: RewardSpec | str,
    cfg: DQNConfig,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> TrainResult:
    """Train DQN on ``task`` with ``reward``; record every finished episode's M (as :func:`ppo.train`).

    Raises:
        ValueError: the task has a continuous action space.
    """
    cfg.check_task(task)
    seed_run(cfg.threads, seed)
    t0 = time.perf_counter()
    env = make_env(task, reward, cfg.num_envs, seed, device=cfg.device)
    net = MLP(
        in_features=task.obs_dim,
        out_features=task.discrete_actions,
        num_cells=list(cfg.hidden),
        activation_class=ACTIVATIONS[cfg.activation],
    )
    if task.obs_categories:  # an index observation: the Q-network reads its one-hot
        net = nn.Sequential(DenseObservation(task.obs_categories), net)
    actor = QValueActor(net, in_keys=["observation"], spec=env.action_spec_unbatched)
    iterations = math.ceil(cfg.frames / cfg.frames_per_batch)
    total = iterations * cfg.frames_per_batch
    explore = EGreedyModule(
        env.action_spec_unbatched,
        cfg.eps_init,
        cfg.eps_end,
        annealing_num_steps=max(1, int(cfg.exploration_fraction * total)),
    )
    loss = DQNLoss(
        actor,
        loss_function=cfg.loss_function,
        delay_value=True,
        double_dqn=cfg.double_dqn,
        action_space=env.action_spec_unbatched,
    )
    loss.make_value_estimator(gamma=cfg.gamma)
    target = HardUpdate(loss, value_network_update_interval=cfg.target_update)
    optim = torch.optim.Adam(loss.parameters(), lr=cfg.lr)
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(cfg.buffer_size), sampler=RandomSampler(), batch_size=cfg.batch_size
    )
    collector = Collector(
        env,
        TensorDictSequential(actor, explore),
        frames_per_batch=cfg.frames_per_batch,
        total_frames=total,
        auto_register_policy_transforms=False,
        trust_policy=True,
        track_traj_ids=False,
    )
    keep = ["observation", "action", ("next", "observation"), ("next", "reward"), ("next", "done"),
            ("next", "terminated")]  # fmt: skip
    result = TrainResult(model=QModel(actor))
    window: dict[str, list[float]] = {"fitness": [], "original_return": [], "return": []}
    next_point = CURVE_FRAMES
    for batch in collector:
        ep = result.record(batch, curve=False)  # one curve row per CURVE_FRAMES, below
        for k in window:
            window[k] += ep[k].tolist()
        if result.frames >= next_point or result.frames >= total:  # one curve row per CURVE_FRAMES, as PPO's
            result.curve.append((result.frames, *(float(np.mean(v)) if v else float("nan") for v in window.values())))
            window = {k: [] for k in window}
            next_point += CURVE_FRAMES
        buffer.extend(batch.reshape(-1).select(*keep))
        explore.step(batch.numel())
        if result.frames >= cfg.learning_starts:
            for _ in range(cfg.updates_per_batch):
                terms = loss(buffer.sample())
                optim.zero_grad(set_to_none=True)
                terms["loss"].backward()
                torch.nn.utils.clip_grad_norm_(loss.parameters(), cfg.max_grad_norm)
                optim.step()
                target.step()
        if progress is not None:
            progress(result.frames, total)
    collector.shutdown()
    env.close()
    result.wall_time = time.perf_counter() - t0
    return result

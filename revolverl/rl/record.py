"""The training record every learner fills: finished episodes (F_train), the learning curve, frames.

One place for the episode bookkeeping of PPO (single runs and populations), DQN and the
baselines: a batch's finished episodes are read off its ``done`` flags and the running
episode statistics the env wrote (``episode_fitness``, ``episode_original_return``,
``episode_return``, final at ``done``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase

EPISODE_KEYS = {  # a record's name of each episode statistic -> the env's key
    "fitness": "episode_fitness",
    "original_return": "episode_original_return",
    "return": "episode_return",
}
#: the statistics every evaluation episode has (a training's, and the penalty costs); any other is a reported metric
EVALUATION_KEYS = {**EPISODE_KEYS, "penalty": "episode_penalty"}


@dataclass
class TrainResult:
    """What one training run gives back.

    Attributes:
        train_fitness: M of every episode finished during training, in order.
        train_original_returns, train_returns: their original and trained-on returns.
        curve: rows (frames, mean M, mean original return, mean trained-on return) per iteration.
        frames: frames collected; wall_time: seconds.
        model: the trained policy (an :class:`~revolverl.rl.networks.ActorCritic` for PPO).
        skip: bool per sub-env (the batches' leading shape): its next finished episode is left out
            of the record, frames still counted (a staggered start cut it short,
            :class:`~revolverl.envs.task_env.TaskEnv`); cleared as each one ends. Not checkpointed.

    Examples:
        >>> import torch
        >>> res = TrainResult()
        >>> done = torch.tensor([[False, True], [False, False]])  # 2 envs x 2 steps
        >>> ep = res.add(done, torch.ones(2, 2), torch.full((2, 2), 3.0), torch.zeros(2, 2))
        >>> res.frames, res.train_fitness, res.curve
        (4, [1.0], [(4, 1.0, 3.0, 0.0)])
    """

    train_fitness: list[float] = field(default_factory=list)
    train_original_returns: list[float] = field(default_factory=list)
    train_returns: list[float] = field(default_factory=list)
    curve: list[tuple[int, float, float, float]] = field(default_factory=list)
    frames: int = 0
    wall_time: float = 0.0
    model: Any = None
    skip: np.ndarray | None = field(default=None, repr=False)

    def add(
        self, done: torch.Tensor, fitness: torch.Tensor, original: torch.Tensor, ret: torch.Tensor, curve: bool = True
    ) -> dict[str, np.ndarray]:
        """Count a batch (``[E, T]`` tensors or arrays, env-major) and keep its finished episodes.

        Args:
            done: where episodes end; fitness, original, ret: the episode statistics, final at ``done``.
            curve: also append the batch's curve row (means of its finished episodes, NaN if none).

        Returns:
            The finished episodes' ``fitness``, ``original_return`` and ``return``.
        """
        done = _host(done)
        self.frames += int(done.size)
        keep = done
        if self.skip is not None:  # each skipped sub-env's first end in this batch
            first = done & (done.cumsum(-1) == 1) & self.skip[..., None]
            self.skip = self.skip & ~done.any(-1)
            keep = done & ~first
        ep = {k: _host(v)[keep] for k, v in zip(EPISODE_KEYS, (fitness, original, ret), strict=True)}
        self.train_fitness += ep["fitness"].tolist()
        self.train_original_returns += ep["original_return"].tolist()
        self.train_returns += ep["return"].tolist()
        if curve:
            self.curve.append((self.frames, *(float(v.mean()) if v.size else float("nan") for v in ep.values())))
        return ep

    def record(self, batch: TensorDictBase, curve: bool = True) -> dict[str, np.ndarray]:
        """:meth:`add` for a collector's batch (the env's ``next`` entries)."""
        nxt = batch.get("next")
        stats = [nxt.get(key).squeeze(-1) for key in EPISODE_KEYS.values()]
        return self.add(nxt.get("done").squeeze(-1), *stats, curve=curve)

    def state(self) -> dict[str, Any]:
        """The record as plain data (no model), for checkpoints; ``TrainResult(**state)`` restores it."""
        return {
            "train_fitness": list(self.train_fitness),
            "train_original_returns": list(self.train_original_returns),
            "train_returns": list(self.train_returns),
            "curve": list(self.curve),
            "frames": self.frames,
            "wall_time": self.wall_time,
        }

    @property
    def F_train(self) -> float:
        """Mean M over all episodes finished during training (NaN if none finished)."""
        return float(np.mean(self.train_fitness)) if self.train_fitness else float("nan")


def record_population(
    results: list[TrainResult], done: torch.Tensor, fitness: torch.Tensor, original: torch.Tensor, ret: torch.Tensor
) -> None:
    """:meth:`TrainResult.add` for K learners at once, from ``[K, E, T]`` tensors (one host copy for all)."""
    host = [_host(x) for x in (done, fitness, original, ret)]
    for j, res in enumerate(results):
        res.add(*(x[j] for x in host))


def episode_returns(
    reward: torch.Tensor, done: torch.Tensor, running: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Running episode returns of ``[..., T]`` rewards (time last), final at ``done``, as float64.

    Args:
        reward, done: the steps.
        running: each env's return so far ``[...]`` (its episode began in an earlier batch).

    Returns:
        The returns ``[..., T]`` and each env's running return after the last step.
    """
    out = torch.empty(reward.shape, dtype=torch.float64, device=reward.device)
    for t in range(reward.shape[-1]):
        running = running + reward[..., t].to(torch.float64)
        out[..., t] = running
        running = running.masked_fill(done[..., t], 0.0)
    return out, running


def _host(x: torch.Tensor | np.ndarray) -> np.ndarray:
    return x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else np.asarray(x)


def seed_run(threads: int, seed: int) -> None:
    """Set torch's thread count (``threads > 0``) and seed torch and numpy for one training run."""
    if threads > 0:
        torch.set_num_threads(threads)
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)

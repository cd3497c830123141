"""The paper's fitness: F_train, F_post and F_total of a reward, per seed and over seeds.

* F_train: mean end-goal metric M over all episodes finished during training;
* F_post: mean M over ``n`` evaluation episodes of the trained policy (deterministic actions);
* F_total = F_train + F_post (``mode="total"``), or either alone for the ablation.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from revolverl.envs.transforms import RewardSpec
from revolverl.rl import PPOConfig, PPOLearner, TrainResult, algos
from revolverl.rl.evaluation import evaluate
from revolverl.tasks.base import Task

FITNESS_MODES = ("total", "post", "train")


def combine(f_train: float, f_post: float, mode: str = "total") -> float:
    """F_total (``total``), F_post (``post``) or F_train (``train``)."""
    if mode not in FITNESS_MODES:
        raise ValueError(f"fitness.mode={mode!r}; accepted: {list(FITNESS_MODES)}")
    return {"total": f_train + f_post, "post": f_post, "train": f_train}[mode]


@dataclass
class SeedResult:
    """One training seed of one reward.

    Attributes:
        seed: the training seed.
        F_train, F_post, F_total: the fitness components (F_total per ``mode``).
        train_episodes, post_episodes: episodes behind F_train and F_post.
        original_return_train, original_return_post: mean original return of those episodes.
        program_return_post: mean return under the trained-on reward of the evaluation episodes.
        post_fitness: M of each evaluation episode.
        frames, wall_time: training frames and seconds (evaluation included).
    """

    seed: int
    F_train: float
    F_post: float
    F_total: float
    train_episodes: int
    post_episodes: int
    original_return_train: float
    original_return_post: float
    program_return_post: float
    post_fitness: list[float] = field(default_factory=list)
    frames: int = 0
    wall_time: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")


def run_seed(
    task: Task,
    reward: RewardSpec | str,
    cfg: algos.AlgoConfig,
    seed: int,
    mode: str = "total",
    progress: Callable[[int, int], None] | None = None,
) -> tuple[SeedResult, TrainResult]:
    """Train on one seed, evaluate ``cfg.eval_episodes`` episodes, and compute the fitness.

    Evaluation episodes use env seeds disjoint from training (``10_000 + 1000 * seed``).
    """
    t0 = time.perf_counter()
    trained = algos.train(task, reward, cfg, seed=seed, progress=progress)
    return score_seed(task, reward, cfg, seed, trained, mode, t0), trained


def run_seed_until(
    task: Task,
    reward: RewardSpec | str,
    cfg: PPOConfig,
    seed: int,
    frames: int,
    mode: str = "total",
    resume: dict[str, Any] | None = None,
) -> tuple[SeedResult, dict[str, Any]]:
    """:func:`run_seed` for a prefix of the budget: PPO until ``frames`` of ``cfg.frames``, then evaluation.

    The learning-rate schedule is the full run's, so training on to ``cfg.frames`` later
    (``resume`` = the checkpoint returned here) gives the updates of a full run; only the
    envs restart (see :meth:`~revolverl.rl.ppo.PPOLearner.checkpoint`).

    Returns:
        The fitness at this fidelity, and the learner's checkpoint.
    """
    t0 = time.perf_counter()
    learner = PPOLearner(task, reward, cfg, seed)
    try:
        if resume is not None:
            learner.restore(resume)
        trained = learner.run(max(0, frames - learner.result.frames))
        checkpoint = learner.checkpoint()
    finally:
        learner.close()
    return score_seed(task, reward, cfg, seed, trained, mode, t0), checkpoint


def score_seed(
    task: Task, reward: RewardSpec | str, cfg: algos.AlgoConfig, seed: int, trained: TrainResult, mode: str, t0: float
) -> SeedResult:
    """Evaluate a trained policy and combine F_train and F_post into the :class:`SeedResult` of ``seed``."""
    post = evaluate(task, reward, trained.model, cfg.eval_episodes, seed=10_000 + 1000 * seed)
    f_train, f_post = trained.F_train, _mean(post["fitness"])
    # a run that finished no training episode has no F_train: score it by what it has
    f_train_or_zero = 0.0 if math.isnan(f_train) else f_train
    return SeedResult(
        seed=seed,
        F_train=f_train,
        F_post=f_post,
        F_total=combine(f_train_or_zero, f_post, mode),
        train_episodes=len(trained.train_fitness),
        post_episodes=len(post["fitness"]),
        original_return_train=_mean(trained.train_original_returns),
        original_return_post=_mean(post["original_return"]),
        program_return_post=_mean(post["return"]),
        post_fitness=post["fitness"],
        frames=trained.frames,
        wall_time=time.perf_counter() - t0,
    )


def mean_over_seeds(results: list[SeedResult]) -> dict[str, float]:
    """F_train, F_post and F_total averaged over seeds."""
    return {k: float(np.mean([getattr(r, k) for r in results])) for k in ("F_train", "F_post", "F_total")}

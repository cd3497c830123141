"""The paper's fitness, and the one path that trains a reward on a seed and scores it.

* F_train: mean end-goal metric M over all episodes finished during training;
* F_post: mean M over ``n`` evaluation episodes of the trained policy (deterministic actions);
* F_total = F_train + F_post (``mode="total"``), or either alone for the ablation.

A reward is a spec (``original``, ``no_penalty``, ``expr:...``, ``file:...``), a
:class:`~revolverl.gp.RewardProgram`, or a baseline's name (:data:`revolverl.baselines.BASELINES`):
:func:`run_seed` trains it (a baseline trains its own final policy), then :func:`score_seed`
runs the evaluation episodes and makes the :class:`~revolverl.evaluation.RunRecord`.
The population trainer's learners are scored by the same :func:`score_seed`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from revolverl.baselines import BASELINES
from revolverl.baselines import train as train_baseline
from revolverl.envs import RewardSpec, parse_reward
from revolverl.evaluation.records import RunRecord
from revolverl.evaluation.seeds import post_seed
from revolverl.gp.program import RewardProgram
from revolverl.rl import ALGOS, AlgoConfig, PPOConfig, PPOLearner, TrainResult, evaluate
from revolverl.tasks import Task

FITNESS_MODES = ("total", "post", "train")

Reward = RewardSpec | RewardProgram | str


@dataclass(frozen=True)
class Baseline:
    """A baseline method named where a reward goes (``rewards=[original, lisr]``): it learns its own reward."""

    name: str


def resolve_reward(reward: Reward, task: Task) -> RewardSpec | Baseline:
    """What ``reward`` names, checked: a baseline (:data:`revolverl.baselines.BASELINES`) or a reward spec.

    The one place that tells the two apart: a comparison's check before training, the jobs and
    :func:`run_seed` all call it.

    Raises:
        ValueError: ``reward`` is neither (the spec's error, and the baselines accepted).

    Examples:
        >>> from revolverl import tasks
        >>> task = tasks.get("taxi")
        >>> resolve_reward("lisr", task), resolve_reward("original", task).kind
        (Baseline(name='lisr'), 'original')
        >>> resolve_reward("lsir", task)
        Traceback (most recent call last):
        ...
        ValueError: unknown reward spec 'lsir'; accepted: original, no_penalty, expr:<prefix expression>, \
file:<reward json>; or a baseline: ['eorp', 'lisr', 'relara', 'rosa']
    """
    if isinstance(reward, str) and reward in BASELINES:
        return Baseline(reward)
    try:
        return parse_reward(reward, task)
    except ValueError as err:
        raise ValueError(f"{err}; or a baseline: {BASELINES.names()}") from None


def combine(f_train: float, f_post: float, mode: str = "total") -> float:
    """F_total (``total``), F_post (``post``) or F_train (``train``).

    Examples:
        >>> combine(1.0, 2.0), combine(1.0, 2.0, "post")
        (3.0, 2.0)
    """
    if mode not in FITNESS_MODES:
        raise ValueError(f"fitness.mode={mode!r}; accepted: {list(FITNESS_MODES)}")
    return {"total": f_train + f_post, "post": f_post, "train": f_train}[mode]


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else math.nan


def train_learner(task: Task, reward: Reward, cfg: AlgoConfig, **kwargs: Any) -> TrainResult:
    """Train with the learner whose config ``cfg`` is (:data:`revolverl.rl.ALGOS`)."""
    learner = next(entry for _, entry in ALGOS.items() if isinstance(cfg, entry.config))
    return learner.train(task, reward, cfg, **kwargs)


def score_seed(
    task: Task,
    reward: Reward,
    cfg: AlgoConfig,
    seed: int,
    trained: TrainResult,
    mode: str,
    t0: float,
    *,
    eval_episodes: int | None = None,
    step_reward: Callable | None = None,
    search_frames: int | None = None,
    info: Mapping[str, Any] | None = None,
    label: str | None = None,
) -> RunRecord:
    """Run the evaluation episodes of a trained policy and combine F_train and F_post into its record.

    Evaluation episodes use env seeds disjoint from training (:func:`~revolverl.evaluation.seeds.post_seed`).

    Args:
        task, reward, cfg, seed: what trained (``reward`` is also what the returns are computed under).
        trained: the training's outcome.
        mode: the fitness mode of ``F_total``.
        t0: ``time.perf_counter()`` when the training started (for ``wall_time``).
        eval_episodes: evaluation episodes (None: ``cfg.eval_episodes``).
        step_reward, search_frames, info: a baseline's learned network reward, frames and details.
        label: the reward's name in the record (default: its spec or expression).
    """
    n = cfg.eval_episodes if eval_episodes is None else eval_episodes
    post = evaluate(task, reward, trained.model, n, seed=post_seed(seed), step_reward=step_reward)
    f_train, f_post = trained.F_train, _mean(post["fitness"])
    # a run that finished no training episode has no F_train: score it by what it has
    f_train_or_zero = 0.0 if math.isnan(f_train) else f_train
    return RunRecord(
        seed=seed,
        reward=label if label is not None else str(reward),
        F_train=f_train,
        F_post=f_post,
        F_total=combine(f_train_or_zero, f_post, mode),
        train_episodes=len(trained.train_fitness),
        post_episodes=len(post["fitness"]),
        original_return_train=_mean(trained.train_original_returns),
        original_return_post=_mean(post["original_return"]),
        program_return_post=_mean(post["return"]),
        frames=trained.frames,
        search_frames=trained.frames if search_frames is None else search_frames,
        wall_time=time.perf_counter() - t0,
        train_fitness=[float(x) for x in trained.train_fitness],
        curve=[list(row) for row in trained.curve],
        episodes=post,
        info=dict(info or {}),
    )


def run_seed(
    task: Task,
    reward: Reward,
    cfg: AlgoConfig,
    seed: int,
    mode: str = "total",
    progress: Callable[[int, int], None] | None = None,
    *,
    eval_episodes: int | None = None,
    baselines: Mapping[str, Mapping[str, Any]] | None = None,
) -> tuple[RunRecord, TrainResult]:
    """Train ``reward`` on ``seed`` (a baseline: its method, its final policy), then :func:`score_seed`.

    Args:
        baselines: settings per baseline name (``baselines.<name>``) when ``reward`` names one.

    Examples:
        >>> from revolverl import tasks
        >>> from revolverl.rl import PPOConfig
        >>> cfg = PPOConfig(frames=512, frames_per_batch=256, num_envs=4, minibatch_size=128, eval_episodes=2)
        >>> record, trained = run_seed(tasks.get("mock"), "original", cfg, seed=0)
        >>> record.post_episodes, record.frames
        (2, 512)
    """
    t0 = time.perf_counter()
    resolved = resolve_reward(reward, task)
    if isinstance(resolved, Baseline):
        result = train_baseline(resolved.name, task, cfg, seed, (baselines or {}).get(resolved.name))
        record = score_seed(task, result.reward, cfg, seed, result.trained, mode, t0, eval_episodes=eval_episodes,
                            step_reward=result.step_reward, search_frames=result.search_frames, info=result.info,
                            label=resolved.name)  # fmt: skip
        return record, result.trained
    trained = train_learner(task, resolved, cfg, seed=seed, progress=progress)
    return score_seed(task, resolved, cfg, seed, trained, mode, t0, eval_episodes=eval_episodes), trained


def run_seed_until(
    task: Task,
    reward: Reward,
    cfg: PPOConfig,
    seed: int,
    frames: int,
    mode: str = "total",
    resume: dict[str, Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[RunRecord, dict[str, Any]]:
    """:func:`run_seed` for a prefix of the budget: PPO until ``frames`` of ``cfg.frames``, then evaluation.

    The learning-rate schedule is the full run's, so training on to ``cfg.frames`` later
    (``resume`` = the checkpoint returned here) gives the updates of a full run; only the
    envs restart (see :meth:`~revolverl.rl.PPOLearner.checkpoint`).

    Returns:
        The record at this fidelity, and the learner's checkpoint.
    """
    t0 = time.perf_counter()
    learner = PPOLearner(task, reward, cfg, seed)
    try:
        if resume is not None:
            learner.restore(resume)
        trained = learner.run(max(0, frames - learner.result.frames), progress)
        checkpoint = learner.checkpoint()
    finally:
        learner.close()
    return score_seed(task, reward, cfg, seed, trained, mode, t0), checkpoint


def mean_over_seeds(results: list[RunRecord]) -> dict[str, float]:
    """F_train, F_post and F_total averaged over seeds."""
    return {k: float(np.mean([getattr(r, k) for r in results])) for k in ("F_train", "F_post", "F_total")}

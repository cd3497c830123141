"""The statistics of a comparison of rewards on one task (``recipes/compare.py``), which ``comparison_tables`` formats.

Every reward trains with the same learner, envs, seeds and budget (the seeds of
:func:`revolverl.evaluation.comparison_seeds`: never those a search selected on). Each trained
policy then runs ``eval_episodes`` greedy episodes on env seeds disjoint from training; those
episodes give F_post, the TAC (return under the trained-on reward against the task score M)
and the control-cost distribution. Training episodes give the learning curves, learning speed
and stability.

The summary of a reward (see :func:`summarize`), over the :class:`~revolverl.evaluation.RunRecord`
of each seed:

* ``F_post`` and ``final_train``: mean ± t-interval over seeds of F_post and of
  the final training fitness (mean of the last 10% of frames); ``F_post_per_seed``: each seed's
  F_post (``seed`` and ``F_post``, in one order), what the seed-level tests and the book's
  cross-task aggregate (:mod:`revolverl.analysis.aggregate`) read;
* ``frames_to_threshold``: per seed, the first frame where training fitness
  reaches ``start + fraction * (final - start)`` of that seed's own curve;
* ``stability``: per seed, the variance of the episodic fitness of every training
  episode (the paper's definition: episodes, not per-iteration means);
* ``tac``: Pearson TAC over all evaluation episodes of all seeds (pooled, so it
  also ranks the policies of different seeds), and the mean of per-seed TACs;
* ``vs_reference``: the reward against the reference (the first one), on the seed as the unit of
  replication (:func:`seed_tests`): the exact permutation test over per-seed F_post (``seed_pvalue``,
  unpaired, two-sided: the verdict's test at :data:`ALPHA`), the exact sign-flip test over the
  per-seed differences on the seeds both trained on (``paired_pvalue``), the seeds won
  (``seeds_won`` of ``seeds_paired``) and the ``verdict``; beside them the permutation test of the
  evaluation episodes of all seeds pooled (``pvalue``, ``difference``: ``n_permutations`` random
  permutations), which treats one policy's near-copy greedy episodes as independent samples.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from revolverl.analysis.curves import final_performance, frames_to_threshold, stability
from revolverl.analysis.stats import (
    PERMUTATIONS,
    mean_ci,
    paired_permutation_test,
    permutation_test,
    seed_permutation_test,
    seeds_won,
)
from revolverl.analysis.tac import tac
from revolverl.rl.curves import THRESHOLD
from revolverl.rl.record import EVALUATION_KEYS

if TYPE_CHECKING:  # analysis reads records; it imports nothing that trains
    from revolverl.evaluation.records import RunRecord


def reward_label(spec: str) -> str:
    """A short name for tables and legends: a ``file:`` program by its formula (else its file name), not its path."""
    if spec.startswith("file:"):
        path = spec[len("file:") :].rstrip("/")
        try:
            infix = json.loads(Path(path).read_text())["infix"]
        except (OSError, ValueError, KeyError, TypeError):
            infix = None
        if isinstance(infix, str):
            return f"evolved: {infix}" if len(infix) <= 48 else f"evolved: {infix[:45]}..."
        parts = path.split("/")
        return "file:" + "/".join(parts[-2:]) if len(parts) > 1 else spec
    return spec


def training_curve(run: RunRecord) -> tuple[np.ndarray, np.ndarray]:
    """(frames, mean training fitness) of one run, iterations without a finished episode left out."""
    rows = np.asarray(run.curve, dtype=float).reshape(-1, 4)
    keep = np.isfinite(rows[:, 1])
    return rows[keep, 0], rows[keep, 1]


ALPHA = 0.05  # the level of the seed-level verdict


def ci_dict(values: Sequence[float]) -> dict[str, float]:
    """The mean and 95% t-interval of the finite values as the tables' JSON holds them: mean, low, high, n.

    Examples:
        >>> ci_dict([1.0, float("nan"), 3.0])["mean"], ci_dict([])["n"]
        (2.0, 0)
    """
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"mean": math.nan, "low": math.nan, "high": math.nan, "n": 0}
    ci = mean_ci(v)
    return {"mean": float(ci.mean), "low": float(ci.low), "high": float(ci.high), "n": int(v.size)}


def seed_verdict(difference: float, pvalue: float, alpha: float = ALPHA) -> str:
    """``better``, ``worse`` (two-sided ``pvalue < alpha``, by the sign of ``difference``) or ``no difference``.

    Examples:
        >>> seed_verdict(2.0, 0.008), seed_verdict(-2.0, 0.024), seed_verdict(1.0, 0.18)
        ('better', 'worse', 'no difference')
    """
    if not pvalue < alpha:
        return "no difference"
    return "better" if difference > 0 else "worse"


def seed_tests(
    seeds_a: dict[int, float], seeds_b: dict[int, float], n_permutations: int = PERMUTATIONS, seed: int = 0
) -> dict[str, Any]:
    """One reward's per-seed F_post (seed -> value) against the reference's: the seed-level statistics.

    Args:
        seeds_a: training seed -> F_post under the reward.
        seeds_b: the same under the reference.
        n_permutations: random permutations where an exact test has too many (Monte Carlo).
        seed: seed of those draws.

    Returns:
        ``seed_difference`` (difference of the means of per-seed F_post), ``seed_pvalue`` (exact
        unpaired test, :func:`~revolverl.analysis.stats.seed_permutation_test`), ``seed_exact``,
        ``paired_pvalue`` (sign flips on the seeds both have,
        :func:`~revolverl.analysis.stats.paired_permutation_test`; NaN without one), ``seeds_won``,
        ``seeds_paired`` and the ``verdict`` on ``seed_pvalue`` at :data:`ALPHA`. Without a finite
        value on either side the p-values are NaN and the verdict ``no difference``.

    Examples:
        >>> t = seed_tests({0: 5.0, 1: 6.0, 2: 7.0, 3: 8.0, 4: 9.0}, {0: 0.0, 1: 1.0, 2: 2.0, 3: 3.0, 4: 4.0})
        >>> round(t["seed_pvalue"], 4), t["paired_pvalue"], t["seeds_won"], t["verdict"]
        (0.0079, 0.0625, 5, 'better')
        >>> seed_tests({0: float("nan")}, {0: 1.0})["verdict"]
        'no difference'
    """
    a = [v for v in seeds_a.values() if math.isfinite(v)]
    b = [v for v in seeds_b.values() if math.isfinite(v)]
    common = sorted(k for k in seeds_a if k in seeds_b and math.isfinite(seeds_a[k]) and math.isfinite(seeds_b[k]))
    pa, pb = [seeds_a[k] for k in common], [seeds_b[k] for k in common]
    unpaired = seed_permutation_test(a, b, n=n_permutations, seed=seed) if a and b else None
    paired = paired_permutation_test(pa, pb, n=n_permutations, seed=seed) if common else None
    difference, pvalue = (math.nan, math.nan) if unpaired is None else (unpaired.statistic, unpaired.pvalue)
    return {
        "seed_difference": difference,
        "seed_pvalue": pvalue,
        "seed_exact": unpaired is not None and unpaired.exact,
        "paired_pvalue": math.nan if paired is None else paired.pvalue,
        "seeds_won": seeds_won(pa, pb),
        "seeds_paired": len(common),
        "verdict": seed_verdict(difference, pvalue),
    }


def _tac(returns: Sequence[float], scores: Sequence[float]) -> float:
    return tac(returns, scores) if len(returns) >= 2 else math.nan


def episodic_stability(run: RunRecord) -> float:
    """The paper's training stability of one run: the variance of the fitness of its training episodes.

    Examples:
        >>> from revolverl.evaluation import RunRecord
        >>> episodic_stability(RunRecord(seed=0, train_fitness=[0.0, 2.0, 4.0]))
        4.0
    """
    values = run.train_fitness
    if len(values) < 2:
        return math.nan
    return stability(np.arange(len(values)), values)  # window 1: every episode, in order


def summarize(
    runs: Sequence[RunRecord],
    rewards: Sequence[str],
    threshold: float = THRESHOLD,
    n_permutations: int = PERMUTATIONS,
    seed: int = 0,
) -> dict[str, dict[str, Any]]:
    """Per-reward summary of finished runs (see the module docstring); the first reward is the reference."""
    by_reward = {r: [run for run in runs if run.reward == r and run.error is None] for r in rewards}
    pooled = {r: np.concatenate([np.asarray(x.post_fitness, float) for x in rs] or [np.zeros(0)])
              for r, rs in by_reward.items()}  # fmt: skip
    reference = rewards[0]
    out: dict[str, dict[str, Any]] = {}
    for r, rs in by_reward.items():
        speeds, stab, finals, seed_tacs = [], [], [], []
        returns, scores, penalties = [], [], []
        for run in rs:
            frames, values = training_curve(run)
            if frames.size >= 2:
                speeds.append(frames_to_threshold(frames, values, fraction=threshold))
                finals.append(final_performance(frames, values))
            stab.append(episodic_stability(run))
            ep = run.episodes
            seed_tacs.append(_tac(ep.get("return", []), ep.get("fitness", [])))
            returns += ep.get("return", [])
            scores += ep.get("fitness", [])
            penalties += ep.get("penalty", [])
        per_seed = {run.seed: run.F_post for run in rs}
        vs = None
        if r != reference and pooled[r].size and pooled[reference].size:
            test = permutation_test(pooled[r], pooled[reference], n=n_permutations, seed=seed)
            vs = {"difference": test.statistic, "pvalue": test.pvalue}
            vs |= seed_tests(per_seed, {run.seed: run.F_post for run in by_reward[reference]}, n_permutations, seed)
        failed = [run for run in runs if run.reward == r and run.error is not None]
        out[r] = {
            "label": reward_label(r),
            "seeds": len(rs),
            "failed": len(failed),
            "F_post": ci_dict([run.F_post for run in rs]),
            "F_post_per_seed": {"seed": sorted(per_seed), "F_post": [per_seed[k] for k in sorted(per_seed)]},
            "F_train": ci_dict([run.F_train for run in rs]),
            "final_train": ci_dict(finals),
            "frames_to_threshold": ci_dict([s for s in speeds if math.isfinite(s)]),
            "threshold_reached": sum(math.isfinite(s) for s in speeds),
            "stability": ci_dict(stab),
            "tac": _tac(returns, scores),
            "tac_per_seed": ci_dict(seed_tacs),
            "penalty": ci_dict(penalties),
            "frames": ci_dict([float(run.frames) for run in rs]),
            "search_frames": ci_dict([float(run.search_frames or run.frames) for run in rs]),
            "vs_reference": vs,
        }
    reported = _reported_names(runs)
    for r, rs in by_reward.items() if reported else ():
        ref = by_reward[reference] if r != reference else None
        out[r]["reported"] = {name: _reported_summary(name, rs, ref, n_permutations, seed) for name in reported}
    return out


def _reported_names(runs: Sequence[RunRecord]) -> list[str]:
    return sorted({k for run in runs for k in run.episodes if k not in EVALUATION_KEYS})


def _reported_summary(
    name: str, runs: Sequence[RunRecord], reference: Sequence[RunRecord] | None, n_permutations: int, seed: int
) -> dict[str, Any]:
    """A reported metric's per-seed means of the evaluation episodes, and their seed-level tests against the
    reference's (None for the reference itself): the verdict rests on seeds, as F_post's does."""

    def per_seed(rs: Sequence[RunRecord]) -> dict[int, float]:
        return {x.seed: float(np.mean(x.episodes[name])) for x in rs if x.episodes.get(name)}

    mine = per_seed(runs)
    return {
        "mean": ci_dict(list(mine.values())),
        "per_seed": {"seed": sorted(mine), "value": [mine[k] for k in sorted(mine)]},
        "vs_reference": None if reference is None else seed_tests(mine, per_seed(reference), n_permutations, seed),
    }

"""Significance and uncertainty: permutation tests over episodes and over seeds, and confidence intervals.

The paper compares episodic fitness under an evolved reward with that under the
original reward by a permutation test with 10^5 permutations (Sec. VI-D):
:func:`permutation_test` (any two samples; the permutations are drawn in chunks as rows of one
array, so there is no Python loop per permutation and memory stays bounded whatever ``n`` is).
Pooling every evaluation episode of every seed overstates the evidence, since one policy's greedy
episodes are near copies: the seed is the unit of replication. The book's verdicts rest on the
tests over per-seed means: :func:`seed_permutation_test` (unpaired, exact: every split of the seeds
enumerated) and :func:`paired_permutation_test` (rewards trained on the same seeds: exact sign
flips of the per-seed differences), with :func:`seeds_won` beside them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as _sps

__all__ = [
    "ConfidenceInterval",
    "PermutationResult",
    "bootstrap_ci",
    "mean_ci",
    "paired_permutation_test",
    "permutation_test",
    "seed_permutation_test",
    "seeds_won",
]

# elements of one chunk of permutations (rows x pooled size): 2^22 float64 = 32 MiB
PERMUTATIONS = 100_000  # the default permutations of a test (the paper's: 10^5; compare's ``permutations``)
_CHUNK_ELEMENTS = 1 << 22
# permutation_test draws value counts instead of shuffling where the sample has at most 1/4 as many distinct values
_DISTINCT_SHARE = 4


@dataclass(frozen=True)
class PermutationResult:
    """Outcome of a permutation test (:func:`permutation_test` and the seed-level tests).

    Attributes:
        statistic: the observed difference of means, ``mean(a) - mean(b)`` (paired: the mean difference).
        pvalue: two-sided p-value. Monte Carlo: ``(count + 1) / (n_permutations + 1)`` where ``count``
            is the number of random permutations whose ``|difference|`` is at least the observed one.
            Exact: ``count / n_permutations`` over every permutation, the observed one included.
        n_permutations: random permutations drawn, or (exact) every permutation enumerated.
        count: permutations at least as extreme as the observation.
        exact: whether every permutation was enumerated.
    """

    statistic: float
    pvalue: float
    n_permutations: int
    count: int
    exact: bool = False


@dataclass(frozen=True)
class ConfidenceInterval:
    """A point estimate with its interval; floats for 1-D input, arrays for N-D input.

    Attributes:
        mean: the estimate (sample mean).
        low: lower bound.
        high: upper bound.
        n: number of values the estimate used (per position for N-D input).
        confidence: the interval's confidence level.
    """

    mean: float | np.ndarray
    low: float | np.ndarray
    high: float | np.ndarray
    n: int | np.ndarray
    confidence: float


def _sample(values: ArrayLike, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64).ravel()
    if arr.size == 0:
        raise ValueError(f"{name} is empty; a permutation test needs at least one value per sample")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name} has a non-finite value {float(arr[bad[0]])} at index {int(bad[0])}")
    return arr


def _tie_threshold(observed: float, centred: np.ndarray) -> float:
    # |statistic| >= threshold counts as extreme: a permutation that ties with the observation is not
    # lost to float rounding; 1e-9 of the data's scale
    return observed - 1e-9 * max(float(np.abs(centred).max(initial=0.0)), observed)


def _check_confidence(confidence: float) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")


def permutation_test(
    a: ArrayLike,
    b: ArrayLike,
    n: int = PERMUTATIONS,
    seed: int | np.random.Generator | None = None,
) -> PermutationResult:
    """Two-sided two-sample permutation test of the difference of means.

    Under the null hypothesis the labels "a" and "b" are exchangeable, so the pooled values are
    shuffled ``n`` times and the difference of means recomputed for each shuffle.

    The p-value uses the ``(count + 1) / (n + 1)`` convention: the observed labelling counts as one
    of the permutations, so the p-value is never 0 (the smallest is ``1 / (n + 1)``) and the test stays
    valid (its false-positive rate is at most the level) with a finite number of random permutations.
    A permutation counts when ``|mean diff| >= |observed|`` up to a tolerance of 1e-9 times the data's
    scale, so permutations that tie with the observation (common with integer returns) are not lost
    to float rounding. Where the pooled sample has few distinct values (at most a quarter of its size:
    integer scores), each permutation's first part is drawn as its count of each value (multivariate
    hypergeometric), which has the same distribution as shuffling and costs O(distinct values).

    Args:
        a: first sample (e.g. per-episode fitness under the evolved reward); flattened.
        b: second sample (e.g. under the original reward); flattened.
        n: number of random permutations.
        seed: seed or ``numpy.random.Generator``; the same seed gives the same p-value.

    Returns:
        A :class:`PermutationResult` with ``statistic = mean(a) - mean(b)`` and the two-sided ``pvalue``.

    Raises:
        ValueError: if a sample is empty or has a non-finite value, or ``n < 1``.
    """
    x = _sample(a, "a")
    y = _sample(b, "b")
    if int(n) != n or n < 1:
        raise ValueError(f"n (number of permutations) must be an integer >= 1, got {n!r}")
    n = int(n)
    rng = np.random.default_rng(seed)
    observed = float(x.mean() - y.mean())
    # centre the pooled sample: the statistic is shift-invariant and smaller sums lose less to rounding
    pooled = np.concatenate([x, y])
    pooled -= pooled.mean()
    na, total_size = x.size, pooled.size
    nb = total_size - na
    total = pooled.sum()

    def diff_of_means(sum_a: np.ndarray | float) -> np.ndarray | float:
        # mean_a - mean_b from the sum of the "a" part alone: one reduction per permutation
        return sum_a / na - (total - sum_a) / nb

    # count ties with the observation up to rounding (integer-valued returns tie often)
    threshold = _tie_threshold(abs(float(diff_of_means(pooled[:na].sum()))), pooled)
    values, counts = np.unique(pooled, return_counts=True)
    # few distinct values (integer scores: Taxi's steps, Blackjack's -1/0/1): the "a" part of a random
    # permutation holds a multivariate hypergeometric number of each value, drawn in O(distinct) instead
    # of shuffling every element: the same distribution of sums, far cheaper for thousands of episodes
    by_counts = values.size * _DISTINCT_SHARE <= total_size
    rows = max(1, _CHUNK_ELEMENTS // (values.size if by_counts else total_size))
    count = 0
    done = 0
    while done < n:
        k = min(rows, n - done)
        if by_counts:
            sum_a = rng.multivariate_hypergeometric(counts, na, size=k, method="marginals") @ values
        else:
            sum_a = rng.permuted(np.broadcast_to(pooled, (k, total_size)), axis=1)[:, :na].sum(axis=1)
        count += int(np.count_nonzero(np.abs(diff_of_means(sum_a)) >= threshold))
        done += k
    return PermutationResult(statistic=observed, pvalue=(count + 1) / (n + 1), n_permutations=n, count=count)


def seed_permutation_test(
    a: ArrayLike,
    b: ArrayLike,
    n: int = PERMUTATIONS,
    seed: int | np.random.Generator | None = None,
    max_exact: int = 200_000,
) -> PermutationResult:
    """Exact two-sided permutation test of the difference of means of two small samples (per-seed means).

    The seed is the unit of replication: ``a`` and ``b`` hold one value per training seed (its
    F_post), and every split of the pooled values into groups of ``len(a)`` and ``len(b)`` is
    enumerated, so the p-value is exact: ``count / C(len(a) + len(b), len(a))``, ``count`` the
    splits whose ``|mean diff|`` is at least the observed one (the observed split among them). 5
    seeds against 5 give 252 splits, so the smallest p is 2/252 ≈ 0.0079; 10 against 10 give
    184,756. Where there are more than ``max_exact`` splits, :func:`permutation_test` draws ``n``
    random permutations instead. Ties count as in :func:`permutation_test`.

    Args:
        a: one value per seed (e.g. F_post of each seed under the evolved reward).
        b: one value per seed under the reference reward.
        n: random permutations where the test is not exact.
        seed: seed or ``numpy.random.Generator`` of the Monte Carlo fallback.
        max_exact: the most splits enumerated.

    Returns:
        A :class:`PermutationResult`: ``statistic = mean(a) - mean(b)``; ``exact`` says whether the
        splits were enumerated.

    Raises:
        ValueError: if a sample is empty or has a non-finite value.

    Examples:
        >>> r = seed_permutation_test([5.0, 6, 7, 8, 9], [0.0, 1, 2, 3, 4])
        >>> r.exact, r.n_permutations, r.count, round(r.pvalue, 4), r.statistic
        (True, 252, 2, 0.0079, 5.0)
        >>> round(seed_permutation_test([1.0, 3, 5], [2.0, 4]).pvalue, 3)
        1.0
    """
    x, y = _sample(a, "a"), _sample(b, "b")
    splits = math.comb(x.size + y.size, x.size)
    if splits > max_exact:
        return permutation_test(x, y, n=n, seed=seed)
    pooled = np.concatenate([x, y])
    pooled -= pooled.mean()  # the statistic is shift-invariant; centred sums lose less to rounding
    na, nb, total = x.size, y.size, pooled.sum()
    # every split's "a" part, one row each: at most max_exact x (len(a)) indices
    rows = np.fromiter(itertools.combinations(range(pooled.size), na), dtype=np.dtype((np.intp, na)), count=splits)
    sum_a = pooled[rows].sum(axis=1)
    diffs = np.abs(sum_a / na - (total - sum_a) / nb)
    threshold = _tie_threshold(abs(float(pooled[:na].sum() / na - (total - pooled[:na].sum()) / nb)), pooled)
    count = int(np.count_nonzero(diffs >= threshold))
    return PermutationResult(float(x.mean() - y.mean()), count / splits, splits, count, exact=True)


def paired_permutation_test(
    a: ArrayLike,
    b: ArrayLike,
    n: int = PERMUTATIONS,
    seed: int | np.random.Generator | None = None,
    max_exact: int = 1 << 17,
) -> PermutationResult:
    """Two-sided sign-flip permutation test of the mean per-seed difference of two rewards on the same seeds.

    ``a[i]`` and ``b[i]`` were trained on the same seed. Under the null hypothesis the labels of each
    pair are exchangeable, so every difference ``a[i] - b[i]`` may flip its sign: all ``2^len(a)``
    sign patterns are enumerated (exact: ``count / 2^len(a)``, the observed pattern among them)
    when there are at most ``max_exact``, else ``n`` random patterns are drawn
    (``(count + 1) / (n + 1)``). With 5 pairs there are 32 patterns, so the smallest p is
    2/32 = 0.0625: 5 paired seeds cannot reach p < 0.05 whatever the data.

    Args:
        a: one value per seed under one reward.
        b: the value of the same seeds, in the same order, under the reference.
        n: random sign patterns where the test is not exact.
        seed: seed or ``numpy.random.Generator`` of the Monte Carlo case.
        max_exact: the most sign patterns enumerated.

    Returns:
        A :class:`PermutationResult` with ``statistic = mean(a - b)``.

    Raises:
        ValueError: if the samples are empty, differ in length or hold a non-finite value.

    Examples:
        >>> r = paired_permutation_test([2.0, 3, 4, 5, 6], [1.0, 1, 1, 1, 1])
        >>> r.exact, r.n_permutations, r.count, r.pvalue, r.statistic
        (True, 32, 2, 0.0625, 3.0)
    """
    x, y = _sample(a, "a"), _sample(b, "b")
    if x.size != y.size:
        raise ValueError(f"a paired test needs samples of one length, got {x.size} and {y.size}")
    d = x - y
    observed = float(d.mean())
    threshold = _tie_threshold(abs(float(d.sum())), d)  # on the sum: the mean's denominator is constant
    patterns = 1 << d.size if d.size < 63 else math.inf
    if patterns <= max_exact:
        bits = (np.arange(patterns, dtype=np.int64)[:, None] >> np.arange(d.size)) & 1
        count = int(np.count_nonzero(np.abs((1 - 2 * bits) @ d) >= threshold))
        return PermutationResult(observed, count / patterns, int(patterns), count, exact=True)
    if int(n) != n or n < 1:
        raise ValueError(f"n (number of sign patterns) must be an integer >= 1, got {n!r}")
    rng = np.random.default_rng(seed)
    rows = max(1, _CHUNK_ELEMENTS // d.size)
    count = done = 0
    while done < n:
        k = min(rows, int(n) - done)
        signs = rng.integers(0, 2, size=(k, d.size)) * 2 - 1
        count += int(np.count_nonzero(np.abs(signs @ d) >= threshold))
        done += k
    return PermutationResult(observed, (count + 1) / (int(n) + 1), int(n), count)


def seeds_won(a: ArrayLike, b: ArrayLike) -> int:
    """How many seeds ``a`` beats ``b`` on: ``a[i] > b[i]`` for values of the same seeds, in the same order.

    Examples:
        >>> seeds_won([3.0, 1.0, 2.0], [2.0, 1.0, 5.0])
        1
    """
    x, y = np.asarray(a, dtype=np.float64).ravel(), np.asarray(b, dtype=np.float64).ravel()
    if x.size != y.size:
        raise ValueError(f"seeds_won needs values of the same seeds, got {x.size} and {y.size}")
    return int(np.count_nonzero(x > y))


def mean_ci(values: ArrayLike, confidence: float = 0.95, axis: int = 0) -> ConfidenceInterval:
    """Student-t confidence interval of the mean along ``axis`` (e.g. over seeds).

    ``mean +- t_{(1+confidence)/2, n-1} * s / sqrt(n)`` with ``s`` the sample standard deviation
    (``ddof=1``). NaN entries are left out, so curves of seeds with different lengths can be
    averaged: ``n`` counts the finite values at each position. With ``n == 1`` the bounds are
    ``nan`` (no spread to estimate); with ``n == 0`` everything is ``nan``.

    Args:
        values: array of values; ``axis`` runs over the replicates (seeds).
        confidence: confidence level in (0, 1).
        axis: the replicate axis.

    Returns:
        A :class:`ConfidenceInterval`; floats for 1-D input, arrays (the other axes) otherwise.

    Raises:
        ValueError: on a confidence outside (0, 1) or an infinite value.
    """
    _check_confidence(confidence)
    arr = np.asarray(values, dtype=np.float64)
    if np.isinf(arr).any():
        raise ValueError("values contain an infinite value; a mean CI needs finite values (NaN is skipped)")
    arr = np.moveaxis(np.atleast_1d(arr), axis, 0)
    finite = ~np.isnan(arr)
    cnt = finite.sum(axis=0)
    safe = np.where(finite, arr, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = safe.sum(axis=0) / cnt
        dev = np.where(finite, arr - mean, 0.0)
        sd = np.sqrt((dev**2).sum(axis=0) / (cnt - 1))
        t = _sps.t.ppf(0.5 + confidence / 2.0, np.maximum(cnt - 1, 1))
        half = np.where(cnt >= 2, t * sd / np.sqrt(cnt), np.nan)
    mean = np.where(cnt >= 1, mean, np.nan)
    low, high = mean - half, mean + half
    if mean.ndim == 0:
        return ConfidenceInterval(float(mean), float(low), float(high), int(cnt), confidence)
    return ConfidenceInterval(mean, low, high, cnt, confidence)


def bootstrap_ci(
    values: ArrayLike,
    confidence: float = 0.95,
    n_resamples: int = 10_000,
    seed: int | np.random.Generator | None = None,
) -> ConfidenceInterval:
    """Percentile-bootstrap confidence interval of the mean of a 1-D sample.

    Useful when a handful of seeds is far from normal (e.g. some seeds fail to learn at all), where
    the t-interval of :func:`mean_ci` is symmetric by construction. Resampling is vectorised in
    bounded chunks. NaN values are dropped first.

    Args:
        values: the sample (flattened).
        confidence: confidence level in (0, 1).
        n_resamples: bootstrap resamples.
        seed: seed or ``numpy.random.Generator``.

    Returns:
        A :class:`ConfidenceInterval` with float fields; bounds are ``nan`` for fewer than 2 values.

    Raises:
        ValueError: on a confidence outside (0, 1), ``n_resamples < 1`` or an infinite value.
    """
    _check_confidence(confidence)
    if int(n_resamples) != n_resamples or n_resamples < 1:
        raise ValueError(f"n_resamples must be an integer >= 1, got {n_resamples!r}")
    arr = np.asarray(values, dtype=np.float64).ravel()
    if np.isinf(arr).any():
        raise ValueError("values contain an infinite value; a bootstrap CI needs finite values (NaN is skipped)")
    arr = arr[~np.isnan(arr)]
    if arr.size == 0:
        return ConfidenceInterval(math.nan, math.nan, math.nan, 0, confidence)
    mean = float(arr.mean())
    if arr.size < 2:
        return ConfidenceInterval(mean, math.nan, math.nan, int(arr.size), confidence)
    rng = np.random.default_rng(seed)
    rows = max(1, _CHUNK_ELEMENTS // arr.size)
    means = np.empty(int(n_resamples))
    for start in range(0, int(n_resamples), rows):
        k = min(rows, int(n_resamples) - start)
        means[start : start + k] = arr[rng.integers(0, arr.size, size=(k, arr.size))].mean(axis=1)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha])
    return ConfidenceInterval(mean, float(low), float(high), int(arr.size), confidence)

"""Task Alignment Coefficient (TAC): how well returns under a reward track the task's own score.

The paper (Sec. V-D, Table II) defines TAC as the Pearson correlation between the
cumulative returns ``r_i`` that N evaluation episodes earn under a reward and the
proxy task scores ``y_i`` of the same episodes (forward distance, success, ...):
``TAC = corr(r, y)``. The original definition (Muslimani et al.) ranks trajectories,
so Kendall's tau-b is offered too. Both are computed here without scipy so the
tests can check them against scipy as an independent reference.

Degenerate input follows one rule: a correlation with a constant vector is
undefined, so it is ``nan`` (no warning); input that cannot be correlated at all
(different lengths, fewer than 2 episodes, non-finite values, not 1-D) raises
``ValueError`` naming the bad value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["TAC_METHODS", "tac", "tac_by_reward"]

TAC_METHODS = ("pearson", "kendall")


def _as_episode_vector(values: ArrayLike, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D (one value per episode), got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name} has a non-finite value {float(arr[bad[0]])} at episode {int(bad[0])}")
    return arr


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    xm = x - x.mean()
    ym = y - y.mean()
    nx = np.linalg.norm(xm)
    ny = np.linalg.norm(ym)
    # exact-constant check on the raw data: centring a constant can leave rounding residue
    if np.ptp(x) == 0.0 or np.ptp(y) == 0.0 or nx == 0.0 or ny == 0.0:
        return math.nan
    # normalise before the dot product so large returns cannot overflow; clip the rounding past +-1
    return float(np.clip(np.dot(xm / nx, ym / ny), -1.0, 1.0))


def _tied_pairs(codes: np.ndarray) -> int:
    """Pairs that share a value: sum over tie groups of t(t-1)/2."""
    counts = np.unique(codes, return_counts=True)[1].astype(np.int64)
    return int((counts * (counts - 1) // 2).sum())


def _strict_inversions(ranks: np.ndarray) -> int:
    """Pairs ``i < j`` with ``ranks[i] > ranks[j]`` (equal ranks are not inversions), in O(n log^2 n).

    For such a pair, the highest bit where the two ranks differ is 1 in ``ranks[i]`` and 0 in
    ``ranks[j]``, and the bits above it agree. So per bit ``b`` we count, within each group of
    equal ``ranks >> (b + 1)``, the ones (bit ``b`` set) that come before each zero. A stable
    sort keeps positions in order inside a group, and a cumulative sum does the counting.
    """
    total = 0
    n_bits = max(int(ranks.max()).bit_length(), 1) if ranks.size else 0
    for b in range(n_bits):
        prefix = ranks >> (b + 1)
        order = np.argsort(prefix, kind="stable")
        grp = prefix[order]
        bit = (ranks[order] >> b) & 1
        ones_before = np.cumsum(bit) - bit  # ones strictly before each element, over the whole array
        new_group = np.r_[True, grp[1:] != grp[:-1]]
        group_id = np.cumsum(new_group) - 1
        # at a group's first element the count covers earlier groups only: subtract that base
        in_group = ones_before - ones_before[np.flatnonzero(new_group)][group_id]
        total += int(in_group[bit == 0].sum())
    return total


def _kendall_tau_b(x: np.ndarray, y: np.ndarray) -> float:
    n = x.size
    rx = np.unique(x, return_inverse=True)[1].astype(np.int64)
    ry = np.unique(y, return_inverse=True)[1].astype(np.int64)
    n0 = n * (n - 1) // 2
    n1 = _tied_pairs(rx)
    n2 = _tied_pairs(ry)
    if n0 in (n1, n2):  # one vector is constant: tau-b's denominator is 0
        return math.nan
    n3 = _tied_pairs(rx * (int(ry.max()) + 1) + ry)  # pairs tied in both
    # sorted by (x, y), a pair tied in x is never a y-inversion, so inversions of y are the discordant pairs
    order = np.lexsort((ry, rx))
    discordant = _strict_inversions(ry[order])
    concordant = (n0 - n1 - n2 + n3) - discordant
    tau = (concordant - discordant) / math.sqrt(float(n0 - n1) * float(n0 - n2))
    return float(min(1.0, max(-1.0, tau)))


def tac(
    program_returns: ArrayLike,
    task_scores: ArrayLike,
    method: Literal["pearson", "kendall"] = "pearson",
) -> float:
    """Task Alignment Coefficient between a reward's episode returns and the task scores.

    Args:
        program_returns: cumulative return of each evaluation episode under the reward, shape ``(N,)``.
        task_scores: the task's proxy score (end-goal metric) of the same episodes, shape ``(N,)``.
        method: ``"pearson"`` (the paper's TAC, Sec. V-D) or ``"kendall"`` (Kendall's tau-b,
            the rank-based original TAC definition; ties are handled by the tau-b correction).

    Returns:
        The coefficient in ``[-1, 1]``; ``nan`` when either vector is constant (e.g. a reward that
        pays every episode the same), since a correlation with a constant is undefined.

    Raises:
        ValueError: on an unknown method, vectors of different lengths, fewer than 2 episodes,
            non-1-D input, or a non-finite value (the message names it and its episode).
    """
    if method not in TAC_METHODS:
        raise ValueError(f"unknown TAC method {method!r}; accepted: {', '.join(TAC_METHODS)}")
    r = _as_episode_vector(program_returns, "program_returns")
    y = _as_episode_vector(task_scores, "task_scores")
    if r.size != y.size:
        raise ValueError(f"program_returns has {r.size} episodes but task_scores has {y.size}; they must match")
    if r.size < 2:
        raise ValueError(f"TAC needs at least 2 episodes, got {r.size}")
    return _pearson(r, y) if method == "pearson" else _kendall_tau_b(r, y)


def tac_by_reward(
    episodes_by_reward: Mapping[str, tuple[ArrayLike, ArrayLike]],
    method: Literal["pearson", "kendall"] = "pearson",
) -> dict[str, float]:
    """TAC of each reward, in the mapping's order.

    Args:
        episodes_by_reward: reward name -> ``(program_returns, task_scores)`` over its evaluation episodes.
        method: see :func:`tac`.

    Returns:
        Reward name -> TAC (``nan`` where a vector is constant).

    Raises:
        ValueError: as :func:`tac`, with the reward's name prefixed to the message.
    """
    out: dict[str, float] = {}
    for name, pair in episodes_by_reward.items():
        try:
            returns, scores = pair
            out[name] = tac(returns, scores, method=method)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"reward {name!r}: {exc}") from exc
    return out

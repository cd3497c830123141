"""Learning-curve metrics over seeds: alignment on a common frame grid and confidence bands.

A curve is a pair ``(frames, values)``: the training frame count at which each episode finished
and that episode's fitness. The metrics of one curve (final performance, learning speed,
stability: the paper's Sec. V-D) are :mod:`revolverl.rl.curves`', re-exported here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from revolverl.analysis.stats import mean_ci
from revolverl.rl.curves import (
    check_curve,
    final_performance,
    frames_to_threshold,
    moving_average,
    stability,
)

__all__ = [
    "CurveBand",
    "align_curves",
    "curve_band",
    "final_performance",
    "frames_to_threshold",
    "moving_average",
    "stability",
]

Curve = tuple[ArrayLike, ArrayLike]


@dataclass(frozen=True)
class CurveBand:
    """Mean and confidence band of several seeds' curves on one frame grid.

    Attributes:
        frames: the common grid, shape ``(P,)``.
        mean: mean over seeds at each grid point.
        low: lower CI bound (Student t over seeds).
        high: upper CI bound.
        n_seeds: seeds with a value at each grid point.
        confidence: the band's confidence level.
    """

    frames: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n_seeds: np.ndarray
    confidence: float


def align_curves(
    curves: Sequence[Curve],
    grid: ArrayLike | None = None,
    n_points: int = 200,
) -> tuple[np.ndarray, np.ndarray]:
    """Put several seeds' curves on one frame grid by linear interpolation.

    Points that share a frame count (several envs finishing in one collector batch) are averaged
    first. No extrapolation: a grid point outside a seed's recorded frames is ``nan`` for that seed.

    Args:
        curves: one ``(frames, values)`` pair per seed.
        grid: frame grid to use; by default ``n_points`` evenly spaced frames over the range every
            seed covers (from the latest first frame to the earliest last frame), so no value is ``nan``.
        n_points: grid size when ``grid`` is None.

    Returns:
        ``(grid, values)`` with ``values`` of shape ``(n_seeds, len(grid))``.

    Raises:
        ValueError: on no curves, a malformed curve (named by its index), or seeds whose frame ranges
            do not overlap when the grid is chosen here.
    """
    if len(curves) == 0:
        raise ValueError("align_curves needs at least one curve")
    parsed = []
    for i, pair in enumerate(curves):
        f, v = check_curve(*pair, name=f"curve {i}")
        uf, inv = np.unique(f, return_inverse=True)
        parsed.append((uf, np.bincount(inv, weights=v) / np.bincount(inv)))
    if grid is None:
        if int(n_points) != n_points or n_points < 1:
            raise ValueError(f"n_points must be an integer >= 1, got {n_points!r}")
        start = max(f[0] for f, _ in parsed)
        stop = min(f[-1] for f, _ in parsed)
        if start > stop:
            raise ValueError(f"the seeds' frame ranges do not overlap (latest start {start:g} > earliest end {stop:g})")
        g = np.linspace(start, stop, int(n_points))
    else:
        g = np.asarray(grid, dtype=np.float64)
        if g.ndim != 1 or g.size == 0:
            raise ValueError(f"grid must be a non-empty 1-D array, got shape {g.shape}")
    out = np.empty((len(parsed), g.size))
    for i, (f, v) in enumerate(parsed):
        out[i] = np.interp(g, f, v, left=np.nan, right=np.nan)
    return g, out


def curve_band(
    curves: Sequence[Curve],
    confidence: float = 0.95,
    grid: ArrayLike | None = None,
    n_points: int = 200,
    smooth: int = 1,
) -> CurveBand:
    """Mean over seeds with a Student-t confidence band, on a common frame grid.

    Args:
        curves: one ``(frames, values)`` pair per seed.
        confidence: band confidence level.
        grid: frame grid (see :func:`align_curves`).
        n_points: grid size when ``grid`` is None.
        smooth: trailing moving-average window applied to each seed's episodes before alignment
            (1 = none); episodic fitness is noisy and a band over raw episodes mostly shows that noise.

    Returns:
        A :class:`CurveBand`; with one seed the band bounds are ``nan``.
    """
    if smooth != 1:
        curves = [(f, moving_average(v, smooth)) for f, v in curves]
    g, vals = align_curves(curves, grid=grid, n_points=n_points)
    ci = mean_ci(vals, confidence=confidence, axis=0)
    return CurveBand(g, np.asarray(ci.mean), np.asarray(ci.low), np.asarray(ci.high), np.asarray(ci.n), confidence)

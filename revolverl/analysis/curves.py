"""Learning-curve metrics over seeds: alignment on a common frame grid, CI bands, speed, final level, stability.

A curve is a pair ``(frames, values)``: the training frame count at which each
episode finished and that episode's fitness (the task's end-goal metric). The
paper's metrics (Sec. V-D) map onto this module as:

- final performance: mean episodic fitness "after convergence", here the mean over
  the last ``window`` fraction of the training frames (default the last 10%);
- learning speed: frames until the curve first reaches ``fraction`` (default 90%)
  of the way from its initial level to its final level;
- training stability: variance of episodic fitness during training, over the last
  ``window`` fraction of the frames (default the whole curve, as in the paper).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from revolverl.analysis.stats import mean_ci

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


def _curve(frames: ArrayLike, values: ArrayLike, name: str = "curve") -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(frames, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if f.ndim != 1 or v.ndim != 1:
        raise ValueError(f"{name}: frames and values must be 1-D, got shapes {f.shape} and {v.shape}")
    if f.size != v.size:
        raise ValueError(f"{name}: {f.size} frames but {v.size} values; they must match")
    if f.size == 0:
        raise ValueError(f"{name} is empty")
    for arr, what in ((f, "frames"), (v, "values")):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"{name}: {what} has a non-finite value {float(arr[bad[0]])} at index {int(bad[0])}")
    drops = np.flatnonzero(np.diff(f) < 0)
    if drops.size:
        i = int(drops[0])
        raise ValueError(f"{name}: frames must not decrease, but frames[{i}]={f[i]:g} > frames[{i + 1}]={f[i + 1]:g}")
    return f, v


def _window_mask(f: np.ndarray, window: float, last: bool = True) -> np.ndarray:
    """Points in the last (or first) ``window`` fraction of the frame span; never empty."""
    if not 0.0 < window <= 1.0:
        raise ValueError(f"window must be a fraction in (0, 1], got {window!r}")
    span = f[-1] - f[0]
    if last:
        return f >= f[-1] - window * span
    return f <= f[0] + window * span


def moving_average(values: ArrayLike, window: int) -> np.ndarray:
    """Trailing moving average; the first ``window - 1`` points average what exists so far.

    Args:
        values: 1-D values.
        window: points per average (1 returns a copy).

    Returns:
        Array of the same length as ``values``.

    Raises:
        ValueError: if ``window < 1``.
    """
    if int(window) != window or window < 1:
        raise ValueError(f"window must be an integer >= 1, got {window!r}")
    v = np.asarray(values, dtype=np.float64)
    c = np.cumsum(np.r_[0.0, v])
    idx = np.arange(1, v.size + 1)
    lo = np.maximum(idx - int(window), 0)
    return (c[idx] - c[lo]) / (idx - lo)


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
        f, v = _curve(*pair, name=f"curve {i}")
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


def final_performance(frames: ArrayLike, values: ArrayLike, window: float = 0.1) -> float:
    """Mean episodic fitness over the last ``window`` fraction of the training frames.

    The window is a fraction of the frame span, not of the episode count: early training has many
    short episodes, so "the last 10% of episodes" would be a much later and shorter stretch of
    training than "the last 10% of frames". The last episode is always included.

    Args:
        frames: frame count at each episode's end, non-decreasing.
        values: the episodes' fitness.
        window: fraction in (0, 1]; 1 averages the whole curve.

    Returns:
        The mean fitness in the window.
    """
    f, v = _curve(frames, values)
    return float(v[_window_mask(f, window)].mean())


def frames_to_threshold(
    frames: ArrayLike,
    values: ArrayLike,
    fraction: float = 0.9,
    final: float | None = None,
    start: float | None = None,
    window: float = 0.1,
) -> float:
    """Learning speed: frames until the curve first reaches ``fraction`` of its improvement.

    The threshold is ``start + fraction * (final - start)``. Measuring from the initial level rather
    than from 0 keeps the rule meaningful for negative fitness (Taxi) and for tasks where a random
    policy already scores well (CartPole); pass ``start=0`` for the literal ``fraction * final``.
    When ``final < start`` (a curve that should go down), "reaching" means going at or below it.

    Values are used as given: one lucky early episode can cross the threshold, so pass a smoothed
    curve (:func:`moving_average`) or the seed mean of a :class:`CurveBand` for a robust speed.

    Args:
        frames: frame count at each point, non-decreasing.
        values: fitness at each point.
        fraction: fraction of the way from ``start`` to ``final``.
        final: target level; default :func:`final_performance` of this curve over ``window``. Pass one
            common target (e.g. the best reward's final level) to compare rewards on one threshold.
        start: initial level; default the mean over the first ``window`` fraction of the frames.
        window: frame fraction used for the default ``final`` and ``start``.

    Returns:
        The first frame count whose value meets the threshold; ``frames[0]`` if ``final == start``;
        ``math.inf`` if the curve never reaches it (only possible with an external ``final`` or
        ``fraction > 1``): "not within this training budget".
    """
    f, v = _curve(frames, values)
    if not math.isfinite(fraction):
        raise ValueError(f"fraction must be finite, got {fraction!r}")
    lo = float(v[_window_mask(f, window, last=False)].mean()) if start is None else float(start)
    hi = float(v[_window_mask(f, window)].mean()) if final is None else float(final)
    threshold = lo + fraction * (hi - lo)
    reached = v >= threshold if hi >= lo else v <= threshold
    hits = np.flatnonzero(reached)
    return float(f[hits[0]]) if hits.size else math.inf


def stability(frames: ArrayLike, values: ArrayLike, window: float = 1.0, ddof: int = 1) -> float:
    """Training stability: variance of episodic fitness over the last ``window`` fraction of the frames.

    The default ``window=1`` is the paper's "variance of episodic fitness throughout training". That
    includes the learning trend itself (a curve that climbs far has a large variance); to measure
    the noise around a converged level instead, use a late window such as ``window=0.2``.
    Lower is more stable.

    Args:
        frames: frame count at each episode's end, non-decreasing.
        values: the episodes' fitness.
        window: fraction of the frame span in (0, 1], counted back from the end.
        ddof: delta degrees of freedom of the variance (1: unbiased sample variance).

    Returns:
        The variance; ``nan`` when the window holds ``ddof`` points or fewer.
    """
    f, v = _curve(frames, values)
    w = v[_window_mask(f, window)]
    if w.size <= ddof:
        return math.nan
    return float(np.var(w, ddof=ddof))

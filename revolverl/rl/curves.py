"""The statistics of one training curve: final level, learning speed, stability, a moving average.

A curve is a pair ``(frames, values)``: the training frame count at which each episode finished
and that episode's fitness (the task's end-goal metric). The paper's metrics (Sec. V-D):

- final performance: mean episodic fitness "after convergence", here the mean over
  the last ``window`` fraction of the training frames (default the last 10%);
- learning speed: frames until the curve first reaches ``fraction`` (default 90%)
  of the way from its initial level to its final level;
- training stability: variance of episodic fitness during training, over the last
  ``window`` fraction of the frames (default the whole curve, as in the paper).

They live with the learners because a learner-level method needs them while it trains (EORP
scores its reward weights by them); :mod:`revolverl.analysis.curves` adds what runs over seeds.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

THRESHOLD = 0.9  # the default learning-speed fraction (compare's ``threshold``): of the way to the final fitness

__all__ = ["check_curve", "final_performance", "frames_to_threshold", "moving_average", "stability", "window_mask"]


def check_curve(frames: ArrayLike, values: ArrayLike, name: str = "curve") -> tuple[np.ndarray, np.ndarray]:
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


def window_mask(f: np.ndarray, window: float, last: bool = True) -> np.ndarray:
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
    f, v = check_curve(frames, values)
    return float(v[window_mask(f, window)].mean())


def frames_to_threshold(
    frames: ArrayLike,
    values: ArrayLike,
    fraction: float = THRESHOLD,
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
    f, v = check_curve(frames, values)
    if not math.isfinite(fraction):
        raise ValueError(f"fraction must be finite, got {fraction!r}")
    lo = float(v[window_mask(f, window, last=False)].mean()) if start is None else float(start)
    hi = float(v[window_mask(f, window)].mean()) if final is None else float(final)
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
    f, v = check_curve(frames, values)
    w = v[window_mask(f, window)]
    if w.size <= ddof:
        return math.nan
    return float(np.var(w, ddof=ddof))

"""PNG figures for comparisons: learning curves, control-cost violins, TAC bars (GP progress: ``gp_plots``).

Figures are built with matplotlib's object API on the Agg canvas (``matplotlib.figure.Figure``),
never through ``pyplot``: nothing opens a window, no global backend is switched (a notebook
importing this keeps its own), and no figure lingers in pyplot's registry. Files are written
atomically (temp file + rename), like every other run output.

Each ``plot_*`` returns the path it wrote; with ``return_fig=True`` it returns ``(path, figure)``
so callers (and tests) can inspect the axes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from numpy.typing import ArrayLike

from revolverl.analysis.curves import Curve, curve_band
from revolverl.analysis.stats import mean_ci

__all__ = [
    "plot_curve_panels",
    "plot_learning_curves",
    "plot_tac",
    "plot_violins",
]

PlotResult = Path | tuple[Path, Figure]


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A constrained-layout figure on the Agg canvas (no pyplot state, safe in workers).

    Examples:
        >>> new_figure((4.0, 3.0)).get_size_inches().tolist()
        [4.0, 3.0]
    """
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int, return_fig: bool) -> PlotResult:
    """Write ``fig`` atomically (temp file, then rename) in the format of ``path``'s suffix.

    Returns:
        ``path`` as a ``Path``, or ``(path, fig)`` with ``return_fig``.

    Examples:
        >>> import tempfile
        >>> save_figure(new_figure((2.0, 2.0)), Path(tempfile.mkdtemp()) / "a.png", 50, False).name
        'a.png'
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fmt = out.suffix.lstrip(".").lower() or "png"
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    try:
        fig.savefig(tmp, format=fmt, dpi=dpi)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return (out, fig) if return_fig else out


def colors_for(n: int) -> list[Any]:
    """``n`` distinguishable colours: tab10 while it lasts, then a continuous map."""
    if n <= 10:
        return [f"C{i}" for i in range(n)]
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(i / max(n - 1, 1)) for i in range(n)]


def _ticks(ax: Any, positions: Any, names: Sequence[str]) -> None:
    """x tick labels, slanted when long enough to run into each other."""
    if max(map(len, names), default=0) > 12:
        ax.set_xticks(positions, names, rotation=25, ha="right", fontsize="small")
    else:
        ax.set_xticks(positions, names)


def _non_empty(mapping: Mapping[str, Any], what: str) -> None:
    if len(mapping) == 0:
        raise ValueError(f"{what} is empty: nothing to plot")


Bounds = tuple[float | None, float | None] | None


def draw_curves(
    ax: Any,
    curves_by_reward: Mapping[str, Sequence[Curve]],
    confidence: float,
    n_points: int,
    smooth: int,
    bounds: Bounds,
    level: float | None,
    colors: Sequence[Any] | None = None,
    bands: bool = True,
) -> None:
    """On ``ax``: each reward's mean curve over seeds and, with ``bands``, its confidence band (a t-band
    clipped to ``bounds``); a line at ``level``; the legend. ``colors``: one per reward (default tab10)."""
    low_b, high_b = bounds if bounds is not None else (None, None)
    colors = colors_for(len(curves_by_reward)) if colors is None else colors
    for color, (name, curves) in zip(colors, curves_by_reward.items(), strict=True):
        band = curve_band(curves, confidence=confidence, n_points=n_points, smooth=smooth)
        ax.plot(band.frames, band.mean, color=color, label=f"{name} (n={len(curves)})", linewidth=1.5 if bands else 1)
        if bands and np.isfinite(band.low).any():  # a t-band can leave the metric's range: clip it to the range
            lo = np.clip(band.low, low_b, high_b) if bounds is not None else band.low
            hi = np.clip(band.high, low_b, high_b) if bounds is not None else band.high
            ax.fill_between(band.frames, lo, hi, color=color, alpha=0.25, linewidth=0)
    if level is not None:  # the target level stays in view even where no curve comes near it
        ax.axhline(level, color="black", linestyle=":", linewidth=1.0, label=f"level {level:g}")
        lo, hi = ax.get_ylim()
        pad = 0.05 * max(hi - lo, abs(level), 1e-9)
        ax.set_ylim(min(lo, level - pad), max(hi, level + pad))
    if bounds is not None:  # the axis shows the metric's range where the data reach it
        lo, hi = ax.get_ylim()
        lo, hi = max(lo, low_b) if low_b is not None else lo, min(hi, high_b) if high_b is not None else hi
        pad = 0.02 * (hi - lo)  # a line at the bound stays visible off the frame
        ax.set_ylim(lo - pad if low_b is not None else lo, hi + pad if high_b is not None else hi)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def plot_learning_curves(
    curves_by_reward: Mapping[str, Sequence[Curve]],
    path: str | os.PathLike[str],
    *,
    confidence: float = 0.95,
    n_points: int = 200,
    smooth: int = 1,
    title: str = "Learning curves",
    xlabel: str = "training frames",
    ylabel: str = "episodic fitness",
    bounds: Bounds = None,
    level: float | None = None,
    figsize: tuple[float, float] = (7.0, 4.5),
    dpi: int = 120,
    return_fig: bool = False,
) -> PlotResult:
    """Mean over seeds with a confidence band, one line per reward.

    Args:
        curves_by_reward: reward name -> one ``(frames, values)`` curve per seed.
        path: PNG file to write.
        confidence: band level (Student t over seeds); one seed draws the mean only.
        n_points: grid points per curve (see :func:`revolverl.analysis.curves.align_curves`).
        smooth: trailing moving-average window over each seed's episodes (1 = raw).
        title: figure title.
        xlabel: x-axis label.
        ylabel: y-axis label.
        bounds: the metric's range ``(low, high)`` (either None: unbounded); bands are clipped to it.
        level: draw a horizontal line at this value (a target level), or None.
        figsize: figure size in inches.
        dpi: resolution.
        return_fig: also return the figure.

    Returns:
        The path written, or ``(path, figure)`` with ``return_fig``.
    """
    return plot_curve_panels({title: curves_by_reward}, path, confidence=confidence, n_points=n_points,
                             smooth=smooth, xlabel=xlabel, ylabel=ylabel, bounds=bounds, level=level,
                             figsize=figsize, dpi=dpi, return_fig=return_fig)  # fmt: skip


def plot_curve_panels(
    panels: Mapping[str, Mapping[str, Sequence[Curve]]],
    path: str | os.PathLike[str],
    *,
    confidence: float = 0.95,
    n_points: int = 200,
    smooth: int = 1,
    xlabel: str = "training frames",
    ylabel: str = "episodic fitness",
    bounds: Bounds = None,
    level: float | None = None,
    figsize: tuple[float, float] | None = None,
    dpi: int = 120,
    return_fig: bool = False,
) -> PlotResult:
    """Learning curves in side-by-side panels (e.g. one per learner), each as :func:`plot_learning_curves`.

    Args:
        panels: panel title -> (reward name -> one ``(frames, values)`` curve per seed).
        path: PNG file to write.
        confidence: band level (Student t over seeds).
        n_points: grid points per curve.
        smooth: trailing moving-average window over each seed's points (1 = raw).
        xlabel: x-axis label of every panel.
        ylabel: y-axis label of the first panel.
        bounds: the metric's range; bands are clipped to it.
        level: a horizontal line at this value in every panel, or None.
        figsize: figure size in inches (default 7 x 4.5 per panel).
        dpi: resolution.
        return_fig: also return the figure.

    Returns:
        The path written, or ``(path, figure)`` with ``return_fig``.

    Examples:
        >>> import tempfile, pathlib
        >>> curve = ([0, 1, 2], [0.0, 1.0, 2.0])
        >>> out = plot_curve_panels({"PPO": {"-1": [curve, curve]}, "DQN": {"-1": [curve]}},
        ...                         pathlib.Path(tempfile.mkdtemp()) / "p.png", bounds=(0, None))
        >>> out.name
        'p.png'
    """
    _non_empty(panels, "panels")
    fig = new_figure(figsize or (7.0 * len(panels), 4.5))
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (title, curves) in zip(axes, panels.items(), strict=True):
        _non_empty(curves, f"panel {title!r}")
        draw_curves(ax, curves, confidence, n_points, smooth, bounds, level)
        ax.set_xlabel(xlabel)
        ax.set_title(f"{title} (mean ± {confidence:.0%} CI)")
    axes[0].set_ylabel(ylabel)
    return save_figure(fig, path, dpi, return_fig)


def plot_violins(
    values_by_reward: Mapping[str, ArrayLike],
    path: str | os.PathLike[str],
    *,
    ylabel: str = "episode control cost",
    xlabel: str = "reward",
    title: str = "Control cost per episode",
    figsize: tuple[float, float] = (6.0, 4.5),
    dpi: int = 120,
    legend: bool = True,
    return_fig: bool = False,
) -> PlotResult:
    """One violin (with median) per reward, e.g. the per-episode control cost of the trained policies.

    A reward whose values are all equal (or that has a single episode) has no density to draw; it is
    shown as a median marker only. NaN values are dropped.

    Args:
        values_by_reward: reward name -> per-episode values (all seeds' evaluation episodes pooled).
        path: PNG file to write.
        ylabel: y-axis label.
        xlabel: x-axis label.
        title: figure title.
        figsize: figure size in inches.
        dpi: resolution.
        legend: draw a legend; without one, each tick label gets its episode count (a legend can
            cover the tall violins of many rewards).
        return_fig: also return the figure.

    Returns:
        The path written, or ``(path, figure)`` with ``return_fig``.

    Raises:
        ValueError: if the mapping is empty or a reward has no finite value (named).
    """
    _non_empty(values_by_reward, "values_by_reward")
    data = []
    for name, vals in values_by_reward.items():
        arr = np.asarray(vals, dtype=np.float64).ravel()
        arr = arr[np.isfinite(arr)]
        if arr.size == 0:
            raise ValueError(f"reward {name!r} has no finite values to plot")
        data.append(arr)
    colors = colors_for(len(data))
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    pos = np.arange(1, len(data) + 1)
    spread = [i for i, arr in enumerate(data) if np.ptp(arr) > 0]
    if spread:
        parts = ax.violinplot([data[i] for i in spread], positions=pos[spread], showmedians=True, showextrema=True)
        for i, body in zip(spread, parts["bodies"], strict=True):
            body.set_facecolor(colors[i])
            body.set_edgecolor("black")
            body.set_alpha(0.6)
        for key in ("cmedians", "cmins", "cmaxes", "cbars"):
            parts[key].set_color("black")
    for i, arr in enumerate(data):
        if i not in spread:
            ax.plot([pos[i]], [np.median(arr)], marker="_", markersize=30, color=colors[i])
    names = list(values_by_reward)
    counted = [f"{n} (n={a.size})" for n, a in zip(names, data, strict=True)]
    _ticks(ax, pos, names if legend else counted)
    ax.set_xlim(0.4, len(data) + 0.6)  # median-only markers do not widen the limits by themselves
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    if legend:
        handles = [Patch(facecolor=c, edgecolor="black", label=lb) for c, lb in zip(colors, counted, strict=True)]
        ax.legend(handles=handles, loc="best")
    return save_figure(fig, path, dpi, return_fig)


def plot_tac(
    tac_by_reward: Mapping[str, float | Sequence[float]],
    path: str | os.PathLike[str],
    *,
    title: str = "Task Alignment Coefficient",
    xlabel: str = "reward",
    ylabel: str = "TAC",
    confidence: float = 0.95,
    legend: bool = True,
    figsize: tuple[float, float] = (6.0, 4.5),
    dpi: int = 120,
    return_fig: bool = False,
) -> PlotResult:
    """Bar chart of TAC per reward, value written on each bar.

    A reward maps to one TAC, or to one TAC per seed; then the bar is the mean with a Student-t error
    bar (clipped to [-1, 1]) and the seeds as dots. A ``nan`` TAC (constant returns) gets no bar and the label "n/a".

    Args:
        tac_by_reward: reward name -> TAC, or a sequence of per-seed TACs.
        path: PNG file to write.
        title: figure title.
        xlabel: x-axis label.
        ylabel: y-axis label.
        confidence: error-bar level for per-seed TACs.
        legend: draw a legend (the tick labels name the bars too).
        figsize: figure size in inches.
        dpi: resolution.
        return_fig: also return the figure.

    Returns:
        The path written, or ``(path, figure)`` with ``return_fig``.
    """
    _non_empty(tac_by_reward, "tac_by_reward")
    names = list(tac_by_reward)
    colors = colors_for(len(names))
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    for i, (name, value) in enumerate(tac_by_reward.items()):
        seeds = np.atleast_1d(np.asarray(value, dtype=np.float64))
        ci = mean_ci(seeds, confidence=confidence)
        height = float(ci.mean)
        err = None
        low, high = max(float(ci.low), -1.0), min(float(ci.high), 1.0)  # a t-interval can leave TAC's range
        if seeds.size > 1 and math.isfinite(low):
            err = [[height - low], [high - height]]
        shown = height if math.isfinite(height) else 0.0
        ax.bar(i, shown, color=colors[i], yerr=err, capsize=4, edgecolor="black", label=name)
        if seeds.size > 1:
            ax.plot(np.full(seeds.size, i), seeds, "k.", alpha=0.6)
        text = f"{height:.3f}" if math.isfinite(height) else "n/a"
        # label beyond the error bar and the seed dots, on the side the bar points to
        ends = [shown, *seeds[np.isfinite(seeds)]]
        if err is not None:
            ends += [low, high]
        anchor, offset = (max(ends), 3) if shown >= 0 else (min(ends), -12)
        ax.annotate(text, (i, anchor), xytext=(0, offset), textcoords="offset points", ha="center")
    _ticks(ax, range(len(names)), names)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_ylim(-1.15, 1.15)  # room for the value labels at +-1
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    if legend:
        ax.legend(loc="best")
    return save_figure(fig, path, dpi, return_fig)

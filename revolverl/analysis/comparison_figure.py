"""The learning-curve figure of a comparison: the evolved reward against the original, then the rest.

One row per learner, three panels each:

1. the question the comparison answers: the evolved reward's and the original's mean training curves
   over seeds, each with its confidence band;
2. the other rewards (``no_penalty``, the baselines) as thin mean lines without bands, the original's
   mean dashed beside them for reference, on the first panel's y axis;
3. each reward's final F_post (the greedy policy's M) on every seed as a point, its mean as a bar, on
   an axis of its own: the verdict rests on these.

Seven overlapping bands on one axis (the figure before) hid the answer; here the two curves it is
about have the panel to themselves.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

from revolverl.analysis.curves import Curve, curve_band
from revolverl.analysis.plots import Bounds, PlotResult, colors_for, draw_curves, new_figure, save_figure
from revolverl.analysis.summary import training_curve
from revolverl.evaluation.records import RunRecord

__all__ = ["ComparisonRow", "comparison_row", "episode_values", "plot_comparison"]

#: the reward specs of the main panel: the original and evolved programs (the others: no_penalty, baselines)
MAIN_PREFIXES = ("expr:", "file:")


class ComparisonRow(NamedTuple):
    """One learner's curves and final scores, by reward label.

    Attributes:
        main: the evolved reward(s) and the original, with bands (one curve per seed each).
        others: the other rewards, as means only.
        finals: every reward's final F_post per seed (main and others, in that order).
        reference: the label of the original reward in ``main`` (drawn dashed among the others), or None.
    """

    main: Mapping[str, Sequence[Curve]]
    others: Mapping[str, Sequence[Curve]]
    finals: Mapping[str, Sequence[float]]
    reference: str | None = None


def comparison_row(rewards: Sequence[str], runs: Sequence[RunRecord], labels: Mapping[str, str]) -> ComparisonRow:
    """A comparison's :class:`ComparisonRow`: ``original`` and the programs in the main panel, the rest beside.

    Args:
        rewards: the comparison's reward specs, in order.
        runs: its trainings (``reward`` set; failed ones, and curves of under 2 points, are left out).
        labels: reward spec -> the label to show (default: the spec).
    """
    main, others, finals = {}, {}, {}
    for r in map(str, rewards):
        ok = [x for x in runs if x.reward == r and x.error is None]
        curves = [c for c in map(training_curve, ok) if c[0].size >= 2]
        name = labels.get(r, r)
        if curves:
            (main if r == "original" or r.startswith(MAIN_PREFIXES) else others)[name] = curves
        if ok:
            finals[name] = [x.F_post for x in ok]
    return ComparisonRow(main, others, finals, labels.get("original", "original") if "original" in rewards else None)


def episode_values(runs: Sequence[RunRecord], labels: Mapping[str, str], key: str) -> dict[str, list[float]]:
    """Each reward's evaluation-episode values of ``key`` (e.g. ``penalty``), its seeds pooled, by its label.

    Args:
        runs: a comparison's trainings (failed ones left out).
        labels: reward spec -> label, in the order wanted.
        key: an episode statistic of the records (``RunRecord.episodes``).
    """
    return {
        label: [v for x in runs if x.reward == r and x.error is None for v in x.episodes.get(key, [])]
        for r, label in labels.items()
    }


def plot_comparison(
    rows: Mapping[str, ComparisonRow],
    path: str | os.PathLike[str],
    *,
    confidence: float = 0.95,
    n_points: int = 200,
    smooth: int = 1,
    bounds: Bounds = None,
    ylabel: str = "training fitness M",
    final_ylabel: str = "F_post",
    dpi: int = 120,
    return_fig: bool = False,
) -> PlotResult:
    """Curves and per-seed finals of each learner's comparison (the module's three panels per row).

    Args:
        rows: row title (the env and the learner) -> its :class:`ComparisonRow`.
        path: PNG file to write.
        confidence: band level (Student t over seeds).
        n_points: grid points per curve.
        smooth: trailing moving-average window over each seed's episodes (1 = raw).
        bounds: the metric's range; bands are clipped to it.
        ylabel: y-axis label of the curves.
        final_ylabel: y-axis label of the per-seed finals (on their right).
        dpi: resolution.
        return_fig: also return the figure.

    Returns:
        The path written, or ``(path, figure)`` with ``return_fig``.

    Raises:
        ValueError: no rows, or a row without main curves.

    Examples:
        >>> import tempfile, pathlib
        >>> c = ([0, 1, 2], [0.0, 1.0, 2.0])
        >>> row = ComparisonRow({"original": [c, c], "evolved": [c]}, {"lisr": [c]},
        ...                     {"original": [1.0, 2.0], "evolved": [3.0], "lisr": [0.5]}, "original")
        >>> path, fig = plot_comparison({"ant: PPO": row}, pathlib.Path(tempfile.mkdtemp()) / "c.png",
        ...                             return_fig=True)
        >>> path.name, len(fig.axes)
        ('c.png', 3)
        >>> len(plot_comparison({"ant": row._replace(others={})}, path, return_fig=True)[1].axes)  # no middle
        2
    """
    if not rows:
        raise ValueError("rows is empty: nothing to plot")
    wide = any(row.others for row in rows.values())  # no other rewards anywhere: no middle column
    fig = new_figure((15.0 if wide else 10.0, 4.6 * len(rows)))
    grid = fig.add_gridspec(len(rows), 3 if wide else 2, width_ratios=(3.0, 3.0, 1.6) if wide else (3.0, 1.6))
    for i, (title, row) in enumerate(rows.items()):
        if not row.main:
            raise ValueError(f"row {title!r} has no main curves: nothing to compare")
        labels = list(dict.fromkeys([*row.main, *row.others, *row.finals]))
        color = dict(zip(labels, colors_for(len(labels)), strict=True))
        ax_main = fig.add_subplot(grid[i, 0])
        ax_other = fig.add_subplot(grid[i, 1], sharey=ax_main) if wide else None
        ax_final = fig.add_subplot(grid[i, -1])  # greedy F_post: a range of its own
        draw_curves(ax_main, row.main, confidence, n_points, smooth, bounds, None, [color[k] for k in row.main])
        ax_main.set_title(f"{title}: evolved and original (mean ± {confidence:.0%} CI)")
        ax_main.set_ylabel(ylabel)
        if ax_other is not None and row.others:
            draw_curves(ax_other, row.others, confidence, n_points, smooth, bounds, None,
                        [color[k] for k in row.others], bands=False)  # fmt: skip
            if row.reference in row.main:
                ref = curve_band(row.main[row.reference], confidence=confidence, n_points=n_points, smooth=smooth)
                ax_other.plot(ref.frames, ref.mean, color="black", linestyle="--", linewidth=1,
                              label=f"{row.reference} (as left)")  # fmt: skip
                ax_other.legend(loc="best", fontsize="small")
            ax_other.set_title("other rewards (means, no bands)")
            ax_other.set_xlabel("training frames")
        elif ax_other is not None:
            ax_other.set_axis_off()
        ax_main.set_xlabel("training frames")
        _finals(ax_final, row.finals, color, final_ylabel)
    return save_figure(fig, path, dpi, return_fig)


def _finals(ax, finals: Mapping[str, Sequence[float]], color: Mapping[str, object], ylabel: str) -> None:
    """Each reward's per-seed final F_post as points (spread sideways to stay apart), the mean as a bar."""
    names = list(finals)
    for x, name in enumerate(names):
        values = np.asarray(finals[name], dtype=np.float64)
        values = values[np.isfinite(values)]
        if values.size == 0:
            continue
        offsets = np.linspace(-0.18, 0.18, values.size) if values.size > 1 else np.zeros(1)
        ax.scatter(x + offsets, values, s=18, color=color[name], edgecolor="black", linewidth=0.4, zorder=3)
        ax.hlines(values.mean(), x - 0.3, x + 0.3, color="black", linewidth=1.5, zorder=4)
    # the full names are in the curves' legends: long ones are cut here, where they would squeeze the figure
    short = [n if len(n) <= 24 else n[:22] + "..." for n in names]
    ax.set_xticks(range(len(names)), short, rotation=35, ha="right", fontsize="small")
    ax.set_xlim(-0.6, len(names) - 0.4)
    ax.set_title("final F_post per seed (bar: mean)")
    ax.grid(axis="y", alpha=0.3)
    ax.yaxis.tick_right()
    ax.yaxis.set_label_position("right")
    ax.set_ylabel(ylabel)

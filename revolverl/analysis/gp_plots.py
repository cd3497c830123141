"""PNG figures of an evolve run's progress: fitness and program size per generation.

Drawn as every figure of :mod:`revolverl.analysis.plots` is (matplotlib's object API, atomic writes);
each ``plot_*`` returns the path it wrote, or ``(path, figure)`` with ``return_fig=True``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, is_dataclass
from typing import Any

import numpy as np

from revolverl.analysis.plots import PlotResult, new_figure, save_figure

__all__ = ["plot_generations", "plot_tree_sizes"]


def _logbook_columns(rows: Iterable[Mapping[str, Any] | Any], keys: Sequence[str]) -> dict[str, np.ndarray]:
    """Columns of logbook rows (dicts or dataclass instances such as ``GenerationStats``)."""
    table = [asdict(r) if is_dataclass(r) and not isinstance(r, type) else dict(r) for r in rows]
    if not table:
        raise ValueError("logbook_rows is empty: nothing to plot")
    for i, row in enumerate(table):
        missing = [k for k in keys if k not in row]
        if missing:
            raise ValueError(f"logbook row {i} lacks {', '.join(missing)}; rows need {', '.join(keys)}")
    return {k: np.array([float(row[k]) for row in table]) for k in keys}


def plot_generations(
    logbook_rows: Iterable[Mapping[str, Any] | Any],
    path: str | os.PathLike[str],
    *,
    title: str = "Fitness per generation",
    ylabel: str = "fitness (F_total)",
    figsize: tuple[float, float] = (7.0, 4.5),
    dpi: int = 120,
    return_fig: bool = False,
) -> PlotResult:
    """GP progress: best and mean fitness per generation, with a mean ± std band of the population.

    Args:
        logbook_rows: logbook rows with ``gen``, ``best``, ``mean``, ``std`` (``logbook.csv`` rows as dicts,
            or ``GenerationStats`` instances).
        path: PNG file to write.
        title: figure title.
        ylabel: y-axis label.
        figsize: figure size in inches.
        dpi: resolution.
        return_fig: also return the figure.

    Returns:
        The path written, or ``(path, figure)`` with ``return_fig``.

    Raises:
        ValueError: if there are no rows or a row lacks a needed column (named).
    """
    col = _logbook_columns(logbook_rows, ("gen", "best", "mean", "std"))
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    gen = col["gen"]
    (best,) = ax.plot(gen, col["best"], color="C3", marker=".", label="best")
    (mean,) = ax.plot(gen, col["mean"], color="C0", marker=".", label="population mean")
    spread = ax.fill_between(gen, col["mean"] - col["std"], col["mean"] + col["std"], color="C0", alpha=0.2)
    spread.set_label("mean ± std")
    ax.set_xlabel("generation")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(handles=[best, mean, spread], loc="best")
    return save_figure(fig, path, dpi, return_fig)


def plot_tree_sizes(
    logbook_rows: Iterable[Mapping[str, Any] | Any],
    path: str | os.PathLike[str],
    *,
    title: str = "Program size per generation",
    figsize: tuple[float, float] = (7.0, 4.5),
    dpi: int = 120,
    return_fig: bool = False,
) -> PlotResult:
    """Mean and largest program (tree node count) per generation: shows bloat or its absence.

    Args:
        logbook_rows: logbook rows with ``gen``, ``size_mean``, ``size_max``.
        path: PNG file to write.
        title: figure title.
        figsize: figure size in inches.
        dpi: resolution.
        return_fig: also return the figure.

    Returns:
        The path written, or ``(path, figure)`` with ``return_fig``.

    Raises:
        ValueError: if there are no rows or a row lacks a needed column (named).
    """
    col = _logbook_columns(logbook_rows, ("gen", "size_mean", "size_max"))
    fig = new_figure(figsize)
    ax = fig.add_subplot()
    ax.plot(col["gen"], col["size_mean"], color="C0", marker=".", label="mean size")
    ax.plot(col["gen"], col["size_max"], color="C1", marker=".", linestyle="--", label="max size")
    ax.set_xlabel("generation")
    ax.set_ylabel("tree size (nodes)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    return save_figure(fig, path, dpi, return_fig)

"""An ablation's arms by their validated outcome: per arm, each GP seed's chosen program beside the original.

The question an arm answers is what the search hands back under it, so the figure draws that figure
per GP seed (the seed is the unit of replication; three seeds give no useful band): the chosen
program's F_post on the validation seeds, and the original reward's on the same seeds under the same
arm, joined by a line. The data is :func:`revolverl.analysis.chosen.arms_validation`'s.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from revolverl.analysis.plots import colors_for, new_figure, save_figure


def plot_arms(
    data: dict[str, Any],
    path: str | os.PathLike[str],
    title: str,
    ylabel: str = "F_post on the validation seeds",
    dpi: int = 120,
) -> Path:
    """The arms' validated outcomes (:func:`~revolverl.analysis.chosen.arms_validation`'s ``data``) as a PNG.

    Examples:
        >>> import tempfile, pathlib
        >>> arm = {"gp_seeds": [0, 1], "validation_F_post": [1.0, 1.2], "original_F_post": [1.1, 1.1]}
        >>> plot_arms({"reference": "a", "arms": {"a": arm, "b": arm}}, pathlib.Path(tempfile.mkdtemp()) / "x.png",
        ...           "mock").name
        'x.png'
    """
    arms = data["arms"]
    seeds = sorted({s for a in arms.values() for s in a["gp_seeds"]})
    color = dict(zip(seeds, colors_for(len(seeds)), strict=True))
    fig = new_figure((max(6.0, 1.8 + 1.9 * len(arms)), 4.5))
    ax = fig.subplots()
    for x, a in enumerate(arms.values()):
        offsets = np.linspace(-0.18, 0.18, len(a["gp_seeds"])) if len(a["gp_seeds"]) > 1 else [0.0]
        for dx, s, chosen, orig in zip(offsets, a["gp_seeds"], a["validation_F_post"], a["original_F_post"],
                                       strict=True):  # fmt: skip
            ax.plot([x + dx, x + dx], [orig, chosen], color=color[s], lw=1, alpha=0.6)
            ax.scatter([x + dx], [chosen], color=color[s], s=40, zorder=3, label=f"GP seed {s}" if x == 0 else None)
            ax.scatter([x + dx], [orig], facecolors="none", edgecolors=color[s], s=40, zorder=3)
        ax.hlines(np.mean(a["validation_F_post"]), x - 0.3, x + 0.3, color="k", lw=2)
    ax.set_xticks(range(len(arms)), list(arms))
    ax.set_xlim(-0.6, len(arms) - 0.4)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title}\nfilled: the chosen program; hollow: the original reward; bar: the arm's mean",
                 fontsize="small")  # fmt: skip
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return save_figure(fig, path, dpi, False)

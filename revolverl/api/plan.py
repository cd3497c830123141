"""What an evolve run will cost, said before it starts: its plan in frames, a time estimate, how to stop and resume.

The estimate comes from the task's measured training rate (``env.rates``: frames per second per
worker, for population jobs and for single runs, measured on the 2-core dev machine and stated in
``conf/env/<task>.yaml``), never from a probe run, which would pay a cold compile. A task without
a measured rate gets no estimate; the frames bar that follows shows this machine's own rate.
"""

from __future__ import annotations

import math
import os

from revolverl.api.config import EvolveConfig
from revolverl.evaluation import Fidelity


def halving_share(fidelity: Fidelity) -> float:
    """The share of the full budget a new program trains on average: 1 for ``full``; with successive halving,
    every program the lowest rung and the best ``1/eta`` of each rung the next one (resumed).

    Examples:
        >>> halving_share(Fidelity()), halving_share(Fidelity("halving", eta=4, rungs=2))
        (1.0, 0.4375)
    """
    share, done = 0.0, 0.0
    for r, fraction in enumerate(fidelity.fractions):
        share += (fraction - done) * float(fidelity.eta) ** -r
        done = fraction
    return share


def _frames(n: float) -> str:
    return f"{n:,.0f}" if n < 1e7 else f"{n:.3g}"


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.0f} days"


def plan_lines(cfg: EvolveConfig, task: str, learners: int, done: int = -1) -> list[str]:
    """The lines printed before a search: the plan (programs x seeds x frames, frames in all), the estimate
    (per generation and in all, from ``cfg.env.rates``) and how to stop and resume.

    Args:
        cfg: the evolve config.
        task: the task's name.
        learners: learners per job (``evaluator.batch`` resolved; above 1, population jobs).
        done: the last generation a resumed run completed (-1: a new run).

    Examples:
        >>> from revolverl.api.config import load
        >>> cfg = load(EvolveConfig, {"env": {"name": "taxi", "rates": {"population": 38000, "single": 10800}},
        ...     "gp": {"pop": 24, "generations": 6, "fidelity": {"kind": "halving"}}, "fitness": {"seeds": 1},
        ...     "algo": {"frames": 200000}, "evaluator": {"workers": 2}})
        >>> plan, estimate, stop = plan_lines(cfg, "taxi", 12)
        >>> plan[plan.index("at most"):plan.index(";")]
        'at most 1.47e+07 frames'
        >>> estimate[:58]
        'estimate: about 28 s per generation (24 new programs), 3 m'
    """
    gp, seeds, frames = cfg.gp, cfg.fitness.seeds, int(cfg.algo.frames)
    share = halving_share(gp.fidelity)
    per_gen = gp.pop * seeds * frames * share
    gens = gp.generations - done  # generation 0 and the later ones still to run
    halving = f" (successive halving: {share:.0%} of that on average)" if gp.fidelity.kind != "full" else ""
    plural = "s" if seeds > 1 else ""
    line = (f"plan: {task}, {gp.pop} programs x {seeds} seed{plural} x {frames:,} frames a generation{halving}, "
            f"generations {done + 1}-{gp.generations} (only new programs train): at most "
            f"{_frames(per_gen * gens)} frames")  # fmt: skip
    sel = cfg.select
    if sel.top_k > 0:
        vframes = sel.frames or frames
        vs = "s" if sel.seeds > 1 else ""
        line += (f"; then validation: {sel.top_k} programs and the original reward x {sel.seeds} seed{vs} x "
                 f"{vframes:,} frames ({_frames((sel.top_k + 1) * sel.seeds * vframes)})")  # fmt: skip
    out = [line]
    kind = "population" if learners > 1 else "single"
    rate = cfg.env.rates.get(kind)
    workers = cfg.evaluator.workers or os.cpu_count() or 1  # the backend's own default
    if rate:
        jobs = math.ceil(gp.pop * seeds / learners)
        per = per_gen / (float(rate) * min(workers, jobs))
        where = "in population jobs" if kind == "population" else "in single runs"
        out.append(f"estimate: about {_duration(per)} per generation ({gp.pop} new programs), "
                   f"{_duration(per * gens)} in all, from {task}'s measured {float(rate):,.0f} frames/s per worker "
                   f"{where} ({workers} workers; the 2-core dev machine's rate: this machine's is on the frames "
                   "bar)")  # fmt: skip
    else:
        out.append(f"estimate: none: {task} has no measured rate (env.rates); the frames bar shows this machine's")
    out.append("stop: Ctrl-C or kill it at any time; to continue, run the same command with resume=<its run "
               "directory> (every finished training is kept)")  # fmt: skip
    return out

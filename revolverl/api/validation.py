"""Validated selection after a search: the hall of fame's top programs and the original reward on validation seeds.

The trainings go through an :class:`~revolverl.evaluation.Evaluator` of their own, with the
search's settings but the validation seeds (:func:`~revolverl.evaluation.validation_seeds`), the
full budget (or ``select.frames``) and its own journal, ``validation.jsonl``: each result is
journaled as it ends and cached per (program key, budget) over those seeds and per (original,
seed), so a run killed during validation and resumed trains only what had not finished.
Programs train as population jobs where ``evaluator.batch`` allows (``auto`` for PPO); the original reward as
single-seed runs. The statistics and the choice are :mod:`revolverl.analysis.selection`'s.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

from revolverl.analysis.selection import Candidate, Validation, validation_of
from revolverl.api.config import EvolveConfig
from revolverl.evaluation import EvalSpec, Evaluator, Fidelity, RunRecord, validation_seeds
from revolverl.gp.program import RewardProgram
from revolverl.runtime import Backend, write_json

JOURNAL = "validation.jsonl"


def _figure(record: RunRecord, metric: str) -> float:
    if record.error is not None:
        return math.nan
    return float(record.F_post if metric == "post" else record.F_total)


def validate(
    cfg: EvolveConfig,
    spec: EvalSpec,
    candidates: list[tuple[RewardProgram, float]],
    out: Path,
    backend: Backend,
    learners: int = 1,
) -> Validation:
    """Train ``candidates`` (program, search fitness) and the original reward on the validation seeds; choose.

    Args:
        cfg: the evolve config (its ``select`` and ``seed``).
        spec: the search's evaluation settings (task, learner, fitness mode).
        candidates: the distinct programs to validate, in hall-of-fame order, with their search fitness.
        out: the run directory (``validation.jsonl`` and ``validation.json`` go there).
        backend: the search's backend (kept open: the caller closes it).
        learners: learners per job (``evaluator.batch`` resolved: above 1, population jobs).

    Returns:
        The :class:`~revolverl.analysis.selection.Validation` (also written to ``validation.json``).
    """
    sel = cfg.select
    seeds = validation_seeds(cfg.seed, sel.seeds)
    algo = {**spec.algo, "frames": sel.frames} if sel.frames is not None else dict(spec.algo)
    vspec = dataclasses.replace(spec, seeds=seeds, algo=algo, fidelity=Fidelity())
    evaluator = Evaluator(vspec, backend, journal=out / JOURNAL, batch=learners)
    start = time.perf_counter()
    programs = [p for p, _ in candidates]
    results = evaluator.evaluate(programs)
    originals = evaluator.runs(["original"], seeds)
    original = {r.seed: _figure(r.seeds[0], sel.metric) if r.seeds else math.nan for r in originals}
    rows = []
    for (program, fitness), result in zip(candidates, results, strict=True):
        simple = program.simplified()
        figures = {s: math.nan for s in seeds} | {r.seed: _figure(r, sel.metric) for r in result.seeds}
        rows.append(Candidate(program.key, str(program), program.to_infix(), simple.to_infix(), len(simple),
                              float(fitness), figures))  # fmt: skip
    validation = validation_of(rows, original, seeds, sel.metric, int(algo["frames"]))
    validation.trained_frames = sum(r.frames for r in [*results, *originals])
    validation.wall_time = time.perf_counter() - start  # this call's: a resumed validation's remaining part
    write_json(out / "validation.json", validation.to_dict())
    return validation

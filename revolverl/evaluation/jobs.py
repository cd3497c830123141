"""The jobs an :class:`~revolverl.evaluation.Evaluator` sends to its backend (they run in workers).

* :func:`evaluate_expression`: one program on every seed of the run (one after the other);
* :func:`evaluate_batch`: several programs, all their (program, seed) learners in one population training;
* :func:`evaluate_run`: one reward (a spec or a baseline) on one seed.

Each trains through :func:`~revolverl.evaluation.scoring.run_seed` (or the population trainer)
and scores through :func:`~revolverl.evaluation.scoring.score_seed`: the one path.
"""

from __future__ import annotations

import math
import time
import traceback
from typing import Any

from revolverl.evaluation.records import EvalResult, RunRecord
from revolverl.evaluation.scoring import run_seed, run_seed_until, score_seed
from revolverl.evaluation.spec import EvalSpec
from revolverl.gp.program import RewardProgram
from revolverl.rl import algo_config, train_population, train_population_until
from revolverl.runtime import progress as _progress


def _add_seed(out: EvalResult, res: RunRecord, detail: bool) -> float:
    """Add one seed's record to ``out`` (per-episode details only with ``detail``); return its F_total."""
    out.seeds.append(res if detail else RunRecord.from_dict(res.to_dict(detail=False)))
    out.frames += res.frames
    return res.F_total


def _mean_fitness(values: list[float]) -> float:
    fitness = sum(values) / len(values)
    if not math.isfinite(fitness):
        raise FloatingPointError(f"non-finite fitness {fitness} from per-seed values {values}")
    return fitness


def evaluate_expression(
    spec: EvalSpec, expression: str, fraction: float = 1.0, resume: list[dict[str, Any]] | None = None
) -> EvalResult:
    """Train on every seed of ``spec`` with the program ``expression`` and score it (runs in workers).

    Args:
        spec: what every evaluation shares.
        expression: the program.
        fraction: of ``algo.frames`` to train (successive halving's lower rungs); below 1,
            or with ``resume``, the result carries the learners' ``checkpoints``.
        resume: the ``checkpoints`` of this program's previous rung, one per seed.
    """
    t0 = time.perf_counter()
    _progress.activate(spec.progress)
    task = spec.make_task()
    program = RewardProgram.from_string(expression, task.features)
    out = EvalResult(key=program.key, expression=expression, fitness=spec.worst, fidelity=fraction)
    try:
        cfg = algo_config(spec.algo)
        values = []
        partial = fraction < 1.0 or resume is not None
        if partial:
            out.checkpoints = []
        for i, seed in enumerate(spec.seeds):
            if partial:
                until = math.ceil(fraction * cfg.frames)
                ck = resume[i] if resume else None
                start = ck["result"]["frames"] if ck else 0
                res, ck = run_seed_until(task, program, cfg, seed, until, spec.mode, ck, _progress.callback(start))
                out.checkpoints.append(ck)
            else:
                res, _ = run_seed(task, program, cfg, seed, mode=spec.mode, progress=_progress.callback())
            values.append(_add_seed(out, res, spec.detail))
        out.fitness = _mean_fitness(values)
    except Exception as err:  # a failed training scores `worst`; the run goes on
        out.error = f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}"
        out.fitness, out.checkpoints = spec.worst, None
    _progress.finish()
    out.wall_time = time.perf_counter() - t0
    return out


def evaluate_batch(
    spec: EvalSpec, expressions: list[str], fraction: float = 1.0, resume: list[list[dict[str, Any]]] | None = None
) -> list[EvalResult]:
    """Score several programs with one population training of all their (program, seed) learners.

    The population trainer (:func:`revolverl.rl.train_population`) trains the
    learners together, networks batched, on one env; each is then scored as a single run
    (F_train, F_post on its own evaluation episodes). A learner's figures are statistically
    those of a single run, not bit for bit: the learners share one random stream.

    Args:
        spec: what every evaluation shares.
        expressions: the programs.
        fraction: of ``algo.frames`` to train (successive halving's lower rungs); below 1,
            or with ``resume``, each result carries its learners' ``checkpoints``.
        resume: per program, the ``checkpoints`` of its previous rung (one per seed).
    """
    t0 = time.perf_counter()
    _progress.activate(spec.progress)  # the population trainer reports its frames (all learners)
    task = spec.make_task()
    programs = [RewardProgram.from_string(e, task.features) for e in expressions]
    outs = [EvalResult(key=p.key, expression=e, fitness=spec.worst, fidelity=fraction)
            for p, e in zip(programs, expressions, strict=True)]  # fmt: skip
    n = len(spec.seeds)
    try:
        cfg = algo_config(spec.algo)
        pairs = [(p, seed) for p in programs for seed in spec.seeds]
        learners = ([p for p, _ in pairs], cfg, [seed for _, seed in pairs])
        if fraction < 1.0 or resume is not None:
            flat = None if resume is None else [ck for cks in resume for ck in cks]
            trained, cks = train_population_until(task, *learners, math.ceil(fraction * cfg.frames), flat)
            for i, out in enumerate(outs):
                out.checkpoints = cks[i * n : (i + 1) * n]
        else:
            trained = train_population(task, *learners)
        for i, out in enumerate(outs):
            values = []
            for j, seed in enumerate(spec.seeds):
                tr = trained[i * n + j]
                res = score_seed(task, programs[i], cfg, seed, tr, spec.mode, time.perf_counter() - tr.wall_time)
                values.append(_add_seed(out, res, spec.detail))
            try:
                out.fitness = _mean_fitness(values)
            except FloatingPointError as err:  # this program scores `worst`; the others of the job stand
                out.error = f"FloatingPointError: {err}"
                out.checkpoints = None
    except Exception as err:  # the population failed: every program of it scores `worst`
        for out in outs:
            out.error = f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}"
            out.fitness, out.checkpoints = spec.worst, None
    _progress.finish()
    wall = (time.perf_counter() - t0) / len(outs)
    for out in outs:
        out.wall_time = wall
    return outs


def evaluate_run(spec: EvalSpec, reward: str, seed: int) -> EvalResult:
    """Train ``reward`` (a spec or a baseline's name) on ``seed`` alone and score it (runs in workers).

    The job of a comparison and of the original reward's reference beside a search; its
    result's ``fitness`` is the run's F_total under ``spec.mode``, its ``seed`` the one seed.
    """
    t0 = time.perf_counter()
    _progress.activate(spec.progress)
    out = EvalResult(key=reward, expression=reward, fitness=spec.worst, seed=seed)
    try:
        task = spec.make_task()
        cfg = algo_config(spec.algo)
        res, _ = run_seed(task, reward, cfg, seed, spec.mode, _progress.callback(), eval_episodes=spec.eval_episodes,
                          baselines=spec.baselines)  # fmt: skip
        res.reward = reward
        out.fitness = _mean_fitness([_add_seed(out, res, spec.detail)])
    except Exception as err:  # one failed training must not lose the others
        out.error = f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}"
        out.fitness = spec.worst
        if not out.seeds:
            out.seeds = [RunRecord(seed=seed, reward=reward, error=out.error)]
        out.seeds[0].error = out.error
    _progress.finish()
    out.wall_time = time.perf_counter() - t0
    return out

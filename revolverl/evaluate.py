"""The ``Evaluator``: fitness of reward programs, cached by canonical key, journaled, on a backend.

Every evaluation is a full PPO training per seed. The evaluator

* skips programs whose canonical :attr:`RewardProgram.key` it has already scored
  (in this run, or in the journal of the run it resumes),
* appends one JSON line per result to ``evaluations.jsonl`` (program, key,
  per-seed F_train/F_post, frames, wall time, error) as soon as it is known,
  so a crash loses only the evaluations in flight,
* runs them on ``serial`` (this process), ``processes`` (a pool of worker
  processes, one per core by default) or ``ray`` (an existing cluster at
  ``address``, or a local Ray it starts itself), one CPU per training.

A training that fails or yields non-finite fitness scores ``worst`` and keeps its error.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from revolverl.backends import BACKENDS, Backend, JobFailed
from revolverl.gp.program import RewardProgram
from revolverl.journal import append_jsonl, read_jsonl

__all__ = [
    "BACKENDS",
    "FIDELITIES",
    "EvalResult",
    "EvalSpec",
    "Evaluator",
    "Fidelity",
    "evaluate_batch",
    "evaluate_expression",
    "read_journal",
]


@dataclass
class EvalResult:
    """The fitness of one program (one line of the journal)."""

    key: str
    expression: str
    fitness: float
    seeds: list[dict[str, Any]] = field(default_factory=list)
    frames: int = 0
    wall_time: float = 0.0
    error: str | None = None
    fidelity: float = 1.0
    measured_fitness: float | None = None
    checkpoints: list[dict[str, Any]] | None = field(default=None, repr=False, compare=False)

    def to_json(self) -> str:
        """One journal line (the learners' ``checkpoints`` stay in memory)."""
        data = asdict(self)
        data.pop("checkpoints")
        return json.dumps(data, default=_json_float)


def _json_float(x: Any) -> Any:
    return float(x)


FIDELITIES = ("full", "halving")


@dataclass
class Fidelity:
    """How much of the budget each new program trains on (``gp.fidelity``, ``gp.halving_*``).

    ``full`` (the paper): every program trains ``algo.frames`` on every seed.
    ``halving``: successive halving over the new programs of a generation. All train
    ``eta**-(rungs-1)`` of the budget; the best ``1/eta`` of them (at least one) go on,
    resumed, to ``eta`` times that, and so on until the survivors have the full budget.
    Each result says its ``fidelity`` (the fraction of ``algo.frames`` behind it).

    Attributes:
        kind: ``full`` or ``halving``.
        eta: the factor between rungs (budget up, programs down).
        rungs: budget levels, the full one included.
    """

    kind: str = "full"
    eta: int = 4
    rungs: int = 2

    def __post_init__(self):
        if self.kind not in FIDELITIES:
            raise ValueError(f"gp.fidelity={self.kind!r}; accepted: {list(FIDELITIES)}")
        if self.eta < 2:
            raise ValueError(f"gp.halving_eta={self.eta!r} is invalid: must be an integer >= 2")
        if self.rungs < 1:
            raise ValueError(f"gp.halving_rungs={self.rungs!r} is invalid: must be an integer >= 1")

    @property
    def fractions(self) -> list[float]:
        """The budget fraction of each rung, the last one 1."""
        if self.kind == "full":
            return [1.0]
        return [float(self.eta) ** (r - self.rungs + 1) for r in range(self.rungs)]


@dataclass
class EvalSpec:
    """What every evaluation of a run shares (picklable, sent to workers)."""

    task: str
    task_options: dict[str, Any]
    algo: dict[str, Any]
    seeds: list[int]
    mode: str = "total"
    worst: float = -1e9
    fidelity: Fidelity = field(default_factory=Fidelity)


def _add_seed(out: EvalResult, res: Any) -> float:
    """Add one seed's :class:`~revolverl.fitness.SeedResult` to ``out``; return its F_total."""
    d = res.to_dict()
    d.pop("post_fitness", None)  # per-episode values: too long for the journal
    out.seeds.append(d)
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
    from revolverl import tasks
    from revolverl.fitness import run_seed, run_seed_until
    from revolverl.rl import algo_config

    t0 = time.perf_counter()
    task = tasks.get(spec.task, **spec.task_options)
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
                res, ck = run_seed_until(task, program, cfg, seed, until, spec.mode, resume[i] if resume else None)
                out.checkpoints.append(ck)
            else:
                res, _ = run_seed(task, program, cfg, seed, mode=spec.mode)
            values.append(_add_seed(out, res))
        out.fitness = _mean_fitness(values)
    except Exception as err:  # a failed training scores `worst`; the run goes on
        out.error = f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}"
        out.fitness, out.checkpoints = spec.worst, None
    out.wall_time = time.perf_counter() - t0
    return out


def evaluate_batch(
    spec: EvalSpec, expressions: list[str], fraction: float = 1.0, resume: list[list[dict[str, Any]]] | None = None
) -> list[EvalResult]:
    """Score several programs with one population training of all their (program, seed) learners.

    The population trainer (:func:`revolverl.rl.population.train_population`) trains the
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
    from revolverl import tasks
    from revolverl.fitness import score_seed
    from revolverl.rl import algo_config
    from revolverl.rl.population import train_population, train_population_until

    t0 = time.perf_counter()
    task = tasks.get(spec.task, **spec.task_options)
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
                values.append(_add_seed(out, res))
            try:
                out.fitness = _mean_fitness(values)
            except FloatingPointError as err:  # this program scores `worst`; the others of the job stand
                out.error = f"FloatingPointError: {err}"
                out.checkpoints = None
    except Exception as err:  # the population failed: every program of it scores `worst`
        for out in outs:
            out.error = f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}"
            out.fitness, out.checkpoints = spec.worst, None
    wall = (time.perf_counter() - t0) / len(outs)
    for out in outs:
        out.wall_time = wall
    return outs


class Evaluator:
    """Scores reward programs with caching and a journal.

    Args:
        spec: task, PPO settings, seeds and fitness mode shared by every evaluation.
        backend: a :class:`~revolverl.backends.Backend`, or its kind: ``serial``, ``processes`` or ``ray``.
        workers: processes for ``processes``, CPUs of a local Ray (default: one per core).
        address: a Ray cluster to connect to (``ray`` only; None starts a local one).
        journal: path of ``evaluations.jsonl`` (None: no journal).
        evaluate_fn: the function scoring one expression (tests substitute a cheap one).
        batch: learners per job (``evaluator.batch``): above 1, the new programs go to the
            workers in groups of at most ``max(1, batch // len(seeds))`` (as even as can be,
            a multiple of the workers in number: :func:`_groups`), each group one population
            training (:func:`evaluate_batch`; PPO only).
    """

    def __init__(
        self,
        spec: EvalSpec,
        backend: str | Backend = "processes",
        workers: int | None = None,
        journal: Path | None = None,
        evaluate_fn: Callable[[EvalSpec, str], EvalResult] = evaluate_expression,
        address: str | None = None,
        batch: int = 1,
    ):
        if batch < 1:
            raise ValueError(f"evaluator.batch={batch!r} is invalid: must be an integer >= 1")
        self.spec, self.evaluate_fn, self.batch = spec, evaluate_fn, batch
        self.backend = backend if isinstance(backend, Backend) else Backend(backend, workers, address)
        self.journal = Path(journal) if journal is not None else None
        self.cache: dict[str, EvalResult] = {}
        self.hits = 0
        if self.journal is not None and self.journal.exists():
            for result in read_journal(self.journal):
                self.cache[result.key] = result

    def evaluate(self, programs: Iterable[RewardProgram]) -> list[EvalResult]:
        """Results for ``programs``, in order; each canonical key is trained at most once."""
        programs = list(programs)
        keys = [p.key for p in programs]
        todo: dict[str, str] = {}
        for p, k in zip(programs, keys, strict=True):
            if k in self.cache or k in todo:
                self.hits += 1
            else:
                todo[k] = str(p)
        alive = list(todo.items())
        fractions = self.spec.fidelity.fractions
        reached: dict[str, int] = {}
        for rung, fraction in enumerate(fractions):
            if rung > 0:  # successive halving: the best 1/eta of the last rung go on, resumed
                ranked = sorted(alive, key=lambda item: -self.cache[item[0]].fitness)
                ok = [item for item in ranked if self.cache[item[0]].checkpoints is not None]
                alive = ok[: max(1, math.ceil(len(ok) / self.spec.fidelity.eta))]
            for result in self._run(alive, fraction if len(fractions) > 1 else 1.0):
                self._record(result)
                reached[result.key] = rung
        if len(fractions) > 1:
            self._rank_below_survivors(reached, len(fractions))
        for k in todo:  # free the learners' states (only this call's programs have any)
            self.cache[k].checkpoints = None
        return [self.cache[k] for k in keys]

    def _record(self, result: EvalResult) -> None:
        self.cache[result.key] = result
        if self.journal is not None:
            append_jsonl(self.journal, result.to_json())

    def _rank_below_survivors(self, reached: dict[str, int], rungs: int) -> None:
        """A program dropped at a rung scores at most the lowest score of those that went on.

        Scores at a low budget are not on the full budget's scale (Taxi's F_train is 0
        before the first episode ends, for one), so a program stopped early could
        otherwise outrank every fully trained one. Capped results are journaled again,
        with the figure they measured as ``measured_fitness``.
        """
        floor = math.inf
        for rung in reversed(range(rungs)):
            here = [k for k, r in reached.items() if r == rung]
            for k in here:
                result = self.cache[k]
                if result.fitness > floor:
                    self._record(dataclasses.replace(result, fitness=floor, measured_fitness=result.fitness))
            ok = [self.cache[k].fitness for k in here if self.cache[k].error is None]
            if ok:  # a failed training (scored `worst`) sets no floor
                floor = min(floor, *ok)

    def _resume(self, todo: list[tuple[str, str]]) -> dict[str, Any] | None:
        """The programs' checkpoints by key on successive halving's upper rungs (their last rung's); None on a first."""
        if not any(k in self.cache for k, _ in todo):
            return None
        return {k: self.cache[k].checkpoints for k, _ in todo}

    def _run(self, todo: list[tuple[str, str]], fraction: float = 1.0) -> Iterable[EvalResult]:
        if self.batch > 1:
            yield from self._run_batched(todo, fraction)
            return
        resume = self._resume(todo)
        if fraction == 1.0 and resume is None:
            calls = [(self.spec, expression) for _, expression in todo]
        else:
            calls = [(self.spec, e, fraction, None if resume is None else resume[k]) for k, e in todo]
        for i, result in self.backend.map_unordered(self.evaluate_fn, calls):
            if isinstance(result, JobFailed):  # the worker died, hung or raised: the worst fitness
                result = EvalResult(todo[i][0], todo[i][1], self.spec.worst, error=result.error, fidelity=fraction)
            yield result

    def _run_batched(self, todo: list[tuple[str, str]], fraction: float = 1.0) -> Iterable[EvalResult]:
        groups = _groups(todo, max(1, self.batch // len(self.spec.seeds)), self.backend.workers)
        resume = self._resume(todo)
        calls = [
            (self.spec, [e for _, e in g], fraction, None if resume is None else [resume[k] for k, _ in g])
            for g in groups
        ]
        for i, results in self.backend.map_unordered(evaluate_batch, calls):
            if isinstance(results, JobFailed):  # the worker died, hung or raised: the worst fitness for all
                results = [
                    EvalResult(k, e, self.spec.worst, error=results.error, fidelity=fraction) for k, e in groups[i]
                ]
            yield from results

    def close(self) -> None:
        """Shut the backend's workers down."""
        self.backend.close()


def _groups(todo: list, size: int, workers: int) -> list[list]:
    """``todo`` in jobs of at most ``size``, as even as can be, their count a multiple of ``workers`` (up to one each).

    A population job's time grows with its learners, so 20 programs at ``size`` 12 on 2
    workers go as 10 + 10 (not 12 + 8), 25 as 7 + 6 + 6 + 6 and 5 survivors of a halving rung
    as 3 + 2 (not 5 on one worker).
    """
    if not todo:
        return []
    jobs = min(len(todo), workers * math.ceil(math.ceil(len(todo) / size) / workers))  # a multiple of the workers
    each, extra = divmod(len(todo), jobs)
    cuts = [0]
    for j in range(jobs):
        cuts.append(cuts[-1] + each + (j < extra))
    return [todo[a:b] for a, b in itertools.pairwise(cuts)]


def read_journal(path: Path) -> list[EvalResult]:
    """Results in a journal; a truncated last line (a killed write) is dropped and cut off the file."""
    out = []
    for i, record in enumerate(read_jsonl(path)):
        try:
            out.append(EvalResult(**record))
        except TypeError as err:
            raise ValueError(f"journal {str(path)!r} record {i + 1} is not an evaluation: {err}") from None
    return out

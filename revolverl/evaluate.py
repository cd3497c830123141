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

__all__ = ["BACKENDS", "EvalResult", "EvalSpec", "Evaluator", "evaluate_expression", "read_journal"]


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

    def to_json(self) -> str:
        return json.dumps(asdict(self), default=_json_float)


def _json_float(x: Any) -> Any:
    return float(x)


@dataclass
class EvalSpec:
    """What every evaluation of a run shares (picklable, sent to workers)."""

    task: str
    task_options: dict[str, Any]
    algo: dict[str, Any]
    seeds: list[int]
    mode: str = "total"
    worst: float = -1e9


def evaluate_expression(spec: EvalSpec, expression: str) -> EvalResult:
    """Train on every seed of ``spec`` with the program ``expression`` and score it (runs in workers)."""
    from revolverl import tasks
    from revolverl.fitness import run_seed
    from revolverl.rl import algo_config

    t0 = time.perf_counter()
    task = tasks.get(spec.task, **spec.task_options)
    program = RewardProgram.from_string(expression, task.features)
    out = EvalResult(key=program.key, expression=expression, fitness=spec.worst)
    try:
        cfg = algo_config(spec.algo)
        values = []
        for seed in spec.seeds:
            res, _ = run_seed(task, program, cfg, seed, mode=spec.mode)
            d = res.to_dict()
            d.pop("post_fitness", None)
            out.seeds.append(d)
            out.frames += res.frames
            values.append(res.F_total)
        fitness = sum(values) / len(values)
        if not math.isfinite(fitness):
            raise FloatingPointError(f"non-finite fitness {fitness} from per-seed values {values}")
        out.fitness = fitness
    except Exception as err:  # a failed training scores `worst`; the run goes on
        out.error = f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}"
        out.fitness = spec.worst
    out.wall_time = time.perf_counter() - t0
    return out


class Evaluator:
    """Scores reward programs with caching and a journal.

    Args:
        spec: task, PPO settings, seeds and fitness mode shared by every evaluation.
        backend: a :class:`~revolverl.backends.Backend`, or its kind: ``serial``, ``processes`` or ``ray``.
        workers: processes for ``processes``, CPUs of a local Ray (default: one per core).
        address: a Ray cluster to connect to (``ray`` only; None starts a local one).
        journal: path of ``evaluations.jsonl`` (None: no journal).
        evaluate_fn: the function scoring one expression (tests substitute a cheap one).
    """

    def __init__(
        self,
        spec: EvalSpec,
        backend: str | Backend = "processes",
        workers: int | None = None,
        journal: Path | None = None,
        evaluate_fn: Callable[[EvalSpec, str], EvalResult] = evaluate_expression,
        address: str | None = None,
    ):
        self.spec, self.evaluate_fn = spec, evaluate_fn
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
        for result in self._run(list(todo.items())):
            self.cache[result.key] = result
            if self.journal is not None:
                append_jsonl(self.journal, result.to_json())
        return [self.cache[k] for k in keys]

    def _run(self, todo: list[tuple[str, str]]) -> Iterable[EvalResult]:
        calls = [(self.spec, expression) for _, expression in todo]
        for i, result in self.backend.map_unordered(self.evaluate_fn, calls):
            if isinstance(result, JobFailed):  # the worker died, hung or raised: the worst fitness
                result = EvalResult(todo[i][0], todo[i][1], self.spec.worst, error=result.error)
            yield result

    def close(self) -> None:
        """Shut the backend's workers down."""
        self.backend.close()


def read_journal(path: Path) -> list[EvalResult]:
    """Results in a journal; a truncated last line (a killed write) is dropped and cut off the file."""
    out = []
    for i, record in enumerate(read_jsonl(path)):
        try:
            out.append(EvalResult(**record))
        except TypeError as err:
            raise ValueError(f"journal {str(path)!r} record {i + 1} is not an evaluation: {err}") from None
    return out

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
import multiprocessing as mp
import os
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from revolverl.gp.program import RewardProgram

BACKENDS = ("serial", "processes", "ray")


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
    from revolverl.rl import PPOConfig

    t0 = time.perf_counter()
    task = tasks.get(spec.task, **spec.task_options)
    program = RewardProgram.from_string(expression, task.features)
    out = EvalResult(key=program.key, expression=expression, fitness=spec.worst)
    try:
        cfg = PPOConfig(**spec.algo)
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


def _ray_evaluate(spec: EvalSpec, expression: str, fn: Callable[[EvalSpec, str], EvalResult]) -> EvalResult:
    import torch

    torch.set_num_threads(1)
    return fn(spec, expression)


def _exit_with_parent(parent: int) -> None:
    # a pool worker outlives a killed parent and would finish its training for nothing
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(threads: int, parent: int) -> None:
    import threading

    import torch

    torch.set_num_threads(threads)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


class Evaluator:
    """Scores reward programs with caching and a journal.

    Args:
        spec: task, PPO settings, seeds and fitness mode shared by every evaluation.
        backend: ``serial``, ``processes`` or ``ray``.
        workers: processes for ``processes``, CPUs of a local Ray (default: one per core).
        address: a Ray cluster to connect to (``ray`` only; None starts a local one).
        journal: path of ``evaluations.jsonl`` (None: no journal).
        evaluate_fn: the function scoring one expression (tests substitute a cheap one).
    """

    def __init__(
        self,
        spec: EvalSpec,
        backend: str = "processes",
        workers: int | None = None,
        journal: Path | None = None,
        evaluate_fn: Callable[[EvalSpec, str], EvalResult] = evaluate_expression,
        address: str | None = None,
    ):
        if backend not in BACKENDS:
            raise ValueError(f"unknown evaluator {backend!r}; accepted: {list(BACKENDS)}")
        self.spec, self.backend, self.evaluate_fn, self.address = spec, backend, evaluate_fn, address
        self.workers = workers or os.cpu_count() or 1
        self.journal = Path(journal) if journal is not None else None
        self.cache: dict[str, EvalResult] = {}
        self.hits = 0
        self._pool: ProcessPoolExecutor | None = None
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
        for result in self._run(list(todo.values())):
            self.cache[result.key] = result
            if self.journal is not None:
                with self.journal.open("a", encoding="utf-8") as fh:
                    fh.write(result.to_json() + "\n")
                    fh.flush()
                    os.fsync(fh.fileno())
        return [self.cache[k] for k in keys]

    def _run(self, expressions: list[str]) -> Iterable[EvalResult]:
        if self.backend == "serial":
            for expr in expressions:
                yield self.evaluate_fn(self.spec, expr)
            return
        if self.backend == "ray":
            yield from self._run_ray(expressions)
            return
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                self.workers, mp_context=mp.get_context("spawn"), initializer=_worker_init, initargs=(1, os.getpid())
            )
        futures = [self._pool.submit(self.evaluate_fn, self.spec, e) for e in expressions]
        # results in completion order: each is journaled as soon as it is known
        for fut in as_completed(futures):
            yield fut.result()

    def _run_ray(self, expressions: list[str]) -> Iterable[EvalResult]:
        import ray

        if not ray.is_initialized():
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
            self._owns_ray = not self.address
        task = ray.remote(num_cpus=1)(_ray_evaluate)
        spec_ref = ray.put(self.spec)
        pending = [task.remote(spec_ref, e, self.evaluate_fn) for e in expressions]
        while pending:  # results in completion order, journaled as they come
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])

    def close(self) -> None:
        """Shut the worker pool (or the local Ray this evaluator started) down."""
        if getattr(self, "_owns_ray", False):
            import ray

            ray.shutdown()
            self._owns_ray = False
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None


def read_journal(path: Path) -> list[EvalResult]:
    """Results in a journal; a truncated last line (a killed write) is skipped."""
    out = []
    lines = path.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            out.append(EvalResult(**json.loads(line)))
        except (json.JSONDecodeError, TypeError) as err:
            if i == len(lines) - 1:
                break  # an interrupted append
            raise ValueError(f"journal {str(path)!r} line {i + 1} is corrupt: {err}") from None
    return out

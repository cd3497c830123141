"""The ``Evaluator``: one cache + journal + backend for every training of a run (evolve, compare, references).

Every evaluation is a full training per seed. The evaluator

* skips what it has already trained: a program by its canonical :attr:`RewardProgram.key`
  and the budget fraction trained (successive halving's rungs), a single-seed run by (reward,
  seed) (:attr:`~revolverl.evaluation.EvalResult.cache_key`), in this run or in the journal
  of the run it resumes, and refuses a journal trained with other settings (its
  ``<journal>.settings.json``: :meth:`EvalSpec.settings`), whose results would mix with the new ones;
* appends one :class:`~revolverl.evaluation.EvalResult` line per result to its journal as soon
  as it is known, with the generation that asked for it, so a crash loses only the trainings
  in flight;
* runs them on a :class:`~revolverl.runtime.Backend` (``serial``, ``processes``, ``ray``), one
  CPU per training: one job per program (all seeds), per group of programs (``batch``: one
  population training), or per (reward, seed) (:meth:`Evaluator.runs`: compare, baselines,
  the original reward beside a search).

A training that fails or yields non-finite fitness scores ``worst`` and keeps its error.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from revolverl.evaluation.halving import Halving, verdict
from revolverl.evaluation.jobs import evaluate_batch, evaluate_expression, evaluate_run
from revolverl.evaluation.records import EvalResult, RunRecord, cache_key, read_journal
from revolverl.evaluation.spec import EvalSpec
from revolverl.gp.program import RewardProgram
from revolverl.runtime.backends import Backend, JobFailed
from revolverl.runtime.config import check_value
from revolverl.runtime.files import write_json
from revolverl.runtime.journal import append_jsonl

__all__ = ["Evaluator"]


class Evaluator:
    """Scores rewards with one cache, one journal and one backend.

    Args:
        spec: task, learner settings, seeds and fitness mode shared by every evaluation.
        backend: a :class:`~revolverl.runtime.Backend`, or its kind: ``serial``, ``processes`` or ``ray``.
        workers: processes for ``processes``, CPUs of a local Ray (default: one per core).
        address: a Ray cluster to connect to (``ray`` only; None starts a local one).
        journal: path of the journal (None: no journal); results already in it are not trained again.
            Its settings go beside it (``runs.jsonl`` -> ``runs.settings.json``).
        evaluate_fn: the function scoring one expression (tests substitute a cheap one).
        batch: learners per job (``evaluator.batch``): above 1, the new programs go to the
            workers in groups of at most ``max(1, batch // len(seeds))`` (as even as can be,
            a multiple of the workers in number: :func:`_groups`), each group one population
            training (:func:`evaluate_batch`; PPO only).
        run_fn: the function of a single-seed job (:meth:`runs`; tests substitute a cheap one).

    Examples:
        >>> from revolverl import tasks
        >>> spec = EvalSpec("mock", {}, {"name": "ppo", "frames": 512, "frames_per_batch": 256, "num_envs": 4,
        ...                 "minibatch_size": 128, "eval_episodes": 2}, seeds=[0])
        >>> ev = Evaluator(spec, "serial")
        >>> program = RewardProgram.from_string("x_velocity", tasks.get("mock").features)
        >>> [r.error for r in ev.evaluate([program, program], gen=0)], ev.hits
        ([None, None], 1)
        >>> [(r.key, r.seed) for r in ev.runs(["original"], [500])]
        [('original', 500)]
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
        run_fn: Callable[[EvalSpec, str, int], EvalResult] = evaluate_run,
    ):
        check_value(batch >= 1, "evaluator.batch", batch, "an integer >= 1")
        self.spec, self.evaluate_fn, self.run_fn, self.batch = spec, evaluate_fn, run_fn, batch
        self.backend = backend if isinstance(backend, Backend) else Backend(backend, workers, address)
        self.journal = Path(journal) if journal is not None else None
        self.cache: dict[str, EvalResult] = {}
        self.hits = 0
        self._gen: int | None = None
        if self.journal is not None and self.journal.exists():
            for result in read_journal(self.journal):
                self.cache[result.cache_key] = result
        if self.journal is not None:
            self._check_settings()

    def _check_settings(self) -> None:
        """Refuse a journal trained with other settings; record this run's beside it.

        A cache key names the reward, the seed of a single-seed run and the budget fraction, not the
        learner or the task, so new results would mix with old ones of another budget. The seeds may
        change where every result names its own (compare adding seeds), not where a program's result
        is over the spec's seeds (an evolve's).

        Raises:
            ValueError: naming each changed setting, its old and new value.
        """
        path = self.journal.with_name(f"{self.journal.stem}.settings.json")
        now = self.spec.settings()
        if self.cache and path.is_file():
            before = json.loads(path.read_text())
            over_seeds = any(r.seed is None for r in self.cache.values())
            changed = [
                f"{name}{'.' + k if k else ''}: {old!r} -> {new!r}"
                for name in now
                if name != "seeds" or over_seeds
                for k, old, new in _differences(before.get(name), now[name])
            ]
            if changed:
                raise ValueError(
                    f"journal {str(self.journal)!r} was trained with other settings ({'; '.join(changed)}): "
                    "resume with the same settings, or write to another folder"
                )
        write_json(path, now)

    def programs(self) -> dict[str, EvalResult]:
        """The final result of each program over all the run's seeds, by key (single-seed runs and the
        lower rungs of a halving left out; a program whose halving a crash cut short too)."""
        rungs: dict[str, list[EvalResult]] = {}
        for result in self.cache.values():
            if result.seed is None:
                rungs.setdefault(result.key, []).append(result)
        return {k: v for k, rs in rungs.items() if (v := verdict(rs)) is not None}

    def _lookup(self, key: str, fraction: float) -> EvalResult | None:
        return self.cache.get(cache_key(key, fidelity=fraction))

    def _verdict(self, key: str) -> EvalResult | None:
        return verdict(r for f in self.spec.fidelity.fractions if (r := self._lookup(key, f)) is not None)

    def evaluate(self, programs: Iterable[RewardProgram], gen: int | None = None) -> list[EvalResult]:
        """Results for ``programs`` over ``spec.seeds``, in order; each canonical key is trained at most once.

        A program whose successive halving a crash cut short goes through it again, its rungs
        already in the journal kept.

        Args:
            programs: the programs.
            gen: the generation asking (written on each new journal line).
        """
        self._gen = gen
        programs = list(programs)
        keys = [p.key for p in programs]
        todo: dict[str, str] = {}
        for p, k in zip(programs, keys, strict=True):
            if k in todo or self._verdict(k) is not None:
                self.hits += 1
            else:
                todo[k] = str(p)
        Halving(self.spec.fidelity).run(list(todo.items()), self._run, self._lookup, self._record)
        for k in todo:  # free the learners' states (only this call's programs have any)
            for f in self.spec.fidelity.fractions:
                if (result := self._lookup(k, f)) is not None:
                    result.checkpoints = None
        return [self._verdict(k) for k in keys]

    def runs(
        self,
        rewards: Sequence[str],
        seeds: Sequence[int],
        gen: int | None = None,
        detail: bool | None = None,
        on_result: Callable[[EvalResult], None] | None = None,
    ) -> list[EvalResult]:
        """One full-budget training per (reward, seed), in parallel on the backend, each journaled as it ends.

        Args:
            rewards: reward specs (``original``, ``expr:...``, ``file:...``) or baseline names.
            seeds: the training seeds of every reward.
            gen: the generation asking, if any.
            detail: keep the runs' per-episode details (None: ``spec.detail``).
            on_result: called with each new result as it is journaled (a progress bar).

        Returns:
            The results, reward by reward and seed by seed; those already in the cache (this
            run's or the resumed journal's) are not trained again.
        """
        self._gen = gen
        wanted = [(r, s) for r in rewards for s in seeds]
        spec = self.spec if detail is None else dataclasses.replace(self.spec, detail=detail)
        calls = [(spec, r, s) for r, s in wanted if cache_key(r, s) not in self.cache]
        self.hits += len(wanted) - len(calls)
        for i, result in self.backend.map_unordered(self.run_fn, calls):
            if isinstance(result, JobFailed):  # the worker died or hung on every attempt
                _, r, s = calls[i]
                result = EvalResult(r, r, self.spec.worst, error=result.error, seed=s,
                                    seeds=[RunRecord(seed=s, reward=r, error=result.error)])  # fmt: skip
            self._record(result, spec.detail)
            if on_result is not None:
                on_result(result)
        return [self.cache[cache_key(r, s)] for r, s in wanted]

    def _record(self, result: EvalResult, detail: bool | None = None) -> None:
        if result.gen is None:
            result.gen = self._gen
        self.cache[result.cache_key] = result
        if self.journal is not None:
            append_jsonl(self.journal, result.to_json(detail=self.spec.detail if detail is None else detail))

    def _checkpoints(self, todo: list[tuple[str, str]], previous: float | None) -> dict[str, Any]:
        """The learners' checkpoints of each program's ``previous`` rung, where it has them (in memory only)."""
        if previous is None:
            return {}
        return {k: r.checkpoints for k, _ in todo if (r := self._lookup(k, previous)) and r.checkpoints is not None}

    def _run(
        self, todo: list[tuple[str, str]], fraction: float = 1.0, previous: float | None = None
    ) -> Iterable[EvalResult]:
        resume = self._checkpoints(todo, previous)
        if self.batch > 1:
            yield from self._run_batched(todo, fraction, resume)
            return
        calls = [(self.spec, e) if fraction == 1.0 and k not in resume else (self.spec, e, fraction, resume.get(k))
                 for k, e in todo]  # fmt: skip
        for i, result in self.backend.map_unordered(self.evaluate_fn, calls):
            if isinstance(result, JobFailed):  # the worker died, hung or raised: the worst fitness
                result = EvalResult(todo[i][0], todo[i][1], self.spec.worst, error=result.error, fidelity=fraction)
            yield result

    def _run_batched(
        self, todo: list[tuple[str, str]], fraction: float, resume: dict[str, Any]
    ) -> Iterable[EvalResult]:
        # a population job resumes all its learners or none: programs with checkpoints and without go apart
        size = max(1, self.batch // len(self.spec.seeds))
        parts = ([j for j in todo if j[0] in resume], [j for j in todo if j[0] not in resume])
        groups = [g for part in parts for g in _groups(part, size, self.backend.workers)]
        calls = [(self.spec, [e for _, e in g], fraction, [resume[k] for k, _ in g] if g[0][0] in resume else None)
                 for g in groups]  # fmt: skip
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


def _differences(old: Any, new: Any) -> list[tuple[str, Any, Any]]:
    """``(key, old, new)`` for each key of two dicts whose values differ (``""`` for two unequal non-dicts)."""
    if isinstance(old, dict) and isinstance(new, dict):
        return [(k, old.get(k), new.get(k)) for k in sorted(old.keys() | new.keys()) if old.get(k) != new.get(k)]
    return [] if old == new else [("", old, new)]

"""Successive halving: a scheduler over the evaluator's jobs, rung by rung (``gp.fidelity.kind=halving``).

The scheduler decides which programs train at which fraction of the budget; the evaluator
trains them (its cache, journal and backend) and hands each result back. With ``full``
fidelity (the paper's) there is one rung, the whole budget, and nothing to decide.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping

from revolverl.evaluation.records import EvalResult
from revolverl.evaluation.spec import Fidelity

Job = tuple[str, str]  # (program key, expression)


class Halving:
    """Rungs of a :class:`~revolverl.evaluation.Fidelity` over the new programs of a generation.

    All train the lowest rung's fraction; the best ``1/eta`` of them (at least one, of those
    with a learner's checkpoint) go on, resumed, to the next; the survivors of the last rung
    have the full budget. A program dropped at a rung then scores at most the lowest score of
    those that went on (:meth:`_rank_below_survivors`).

    Args:
        fidelity: the rungs (``fractions``) and ``eta``.
    """

    def __init__(self, fidelity: Fidelity):
        self.fidelity = fidelity

    def run(
        self,
        jobs: list[Job],
        train: Callable[[list[Job], float], Iterable[EvalResult]],
        results: Mapping[str, EvalResult],
        record: Callable[[EvalResult], None],
    ) -> None:
        """Schedule ``jobs``: ``train(jobs, fraction)`` yields results, ``record`` keeps each in ``results``."""
        fractions = self.fidelity.fractions
        alive, reached = list(jobs), {}
        for rung, fraction in enumerate(fractions):
            if rung > 0:  # the best 1/eta of the last rung go on, resumed
                ranked = sorted(alive, key=lambda job: -results[job[0]].fitness)
                ok = [job for job in ranked if results[job[0]].checkpoints is not None]
                alive = ok[: max(1, math.ceil(len(ok) / self.fidelity.eta))]
            for result in train(alive, fraction if len(fractions) > 1 else 1.0):
                record(result)
                reached[result.key] = rung
        if len(fractions) > 1:
            self._rank_below_survivors(reached, len(fractions), results, record)

    @staticmethod
    def _rank_below_survivors(
        reached: dict[str, int], rungs: int, results: Mapping[str, EvalResult], record: Callable[[EvalResult], None]
    ) -> None:
        """A program dropped at a rung scores at most the lowest score of those that went on.

        Scores at a low budget are not on the full budget's scale (Taxi's F_train is 0
        before the first episode ends, for one), so a program stopped early could
        otherwise outrank every fully trained one. Capped results are recorded again,
        with the figure they measured as ``measured_fitness``.
        """
        floor = math.inf
        for rung in reversed(range(rungs)):
            here = [k for k, r in reached.items() if r == rung]
            for k in here:
                result = results[k]
                if result.fitness > floor:
                    record(dataclasses.replace(result, fitness=floor, measured_fitness=result.fitness))
            ok = [results[k].fitness for k in here if results[k].error is None]
            if ok:  # a failed training (scored `worst`) sets no floor
                floor = min(floor, *ok)

"""What every evaluation of a run shares: the :class:`EvalSpec` sent to workers, and the :class:`Fidelity`."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

from revolverl import tasks
from revolverl.runtime.config import check_values

FIDELITIES = ("full", "halving")
RUN_ONLY = ("threads", "device", "compile")  # learner keys that say how a training runs, not what it trains
FITNESS_MODE = "total"  # the default fitness mode: F_train + F_post (the paper's); ``fitness.mode`` reads it
WORST_FITNESS = -1e9  # the default fitness of a failed training (ours); ``fitness.worst`` reads it


@dataclass
class Fidelity:
    """How much of the budget each new program trains on: the ``gp.fidelity`` group (``kind``, ``eta``, ``rungs``).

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

    kind: str = "full"  # full (the paper) | halving (ours)
    eta: int = 4  # halving: the best 1/eta of a rung go on, with eta times the budget (ours)
    rungs: int = 2  # halving: budget levels; the lowest is eta**-(rungs-1) of algo.frames (ours: a 1/9
    # rung is too short for Taxi's quick 200k frames, bench/README.md)

    def __post_init__(self):
        if self.kind not in FIDELITIES:
            raise ValueError(f"gp.fidelity.kind={self.kind!r}; accepted: {list(FIDELITIES)}")
        check_values("gp.fidelity", self, {"eta": (self.eta >= 2, "an integer >= 2"),
                                           "rungs": (self.rungs >= 1, "an integer >= 1")})  # fmt: skip

    @property
    def fractions(self) -> list[float]:
        """The budget fraction of each rung, the last one 1."""
        if self.kind == "full":
            return [1.0]
        return [float(self.eta) ** (r - self.rungs + 1) for r in range(self.rungs)]


@dataclass
class EvalSpec:
    """What every evaluation of a run shares (picklable, sent to workers).

    Attributes:
        task, task_options: the task and its factory options.
        algo: the learner's settings (:func:`revolverl.rl.algo_dict`).
        seeds: the training seeds of every program (evolve).
        mode: the fitness mode.
        worst: the fitness of a failed training.
        fidelity: successive halving's settings.
        eval_episodes: evaluation episodes per training (None: ``algo.eval_episodes``).
        baselines: settings per baseline name, for jobs that train one.
        detail: keep each run's per-episode details (curves, episodes) in results and journal.
        task_object: the task itself, sent to workers, which may not make it by name (one defined in
            config or registered at run time); None: ``tasks.get(task, **task_options)``.
        progress: a folder the jobs report their frames to (:mod:`revolverl.runtime.progress`); None: none.
    """

    task: str
    task_options: dict[str, Any]
    algo: dict[str, Any]
    seeds: list[int]
    mode: str = FITNESS_MODE
    worst: float = WORST_FITNESS
    fidelity: Fidelity = field(default_factory=Fidelity)
    eval_episodes: int | None = None
    baselines: dict[str, dict[str, Any]] = field(default_factory=dict)
    detail: bool = False
    task_object: Any = None
    progress: str | None = None

    def settings(self) -> dict[str, Any]:
        """What decides a result, as plain JSON data: every field but the learner's :data:`RUN_ONLY` keys,
        ``detail``, ``progress`` and ``task_object`` (the journal's resume check,
        :class:`~revolverl.evaluation.Evaluator`).

        Examples:
            >>> spec = EvalSpec("mock", {}, {"name": "ppo", "frames": 512, "threads": 2}, seeds=[0])
            >>> spec.settings()["algo"], spec.settings()["fidelity"]["kind"]
            ({'name': 'ppo', 'frames': 512}, 'full')
        """
        data = {
            "task": self.task,
            "task_options": self.task_options,
            "algo": {k: v for k, v in self.algo.items() if k not in RUN_ONLY},
            "seeds": list(self.seeds),
            "mode": self.mode,
            "worst": self.worst,
            "fidelity": asdict(self.fidelity),
            "eval_episodes": self.eval_episodes,
            "baselines": self.baselines,
        }
        return json.loads(json.dumps(data, default=str))  # tuples as lists: the form it is saved in

    def make_task(self) -> Any:
        """The :class:`~revolverl.tasks.Task` of the evaluations (what every job trains on)."""
        if self.task_object is not None:
            return self.task_object
        return tasks.get(self.task, **self.task_options)

"""The paper's generational GP over reward programs, with checkpoint and resume.

Generational loop with elitism (the best ``elitism`` programs pass unchanged),
tournament selection, one-point subtree crossover with probability ``cxpb`` on
pairs and subtree mutation with probability ``mutpb`` (DEAP's ``varAnd``), and
half-and-half initialisation. After every generation the state (population,
hall of fame, logbook, RNG state) is written atomically to ``checkpoint.json``;
programs are stored as expressions, so a checkpoint is data, never code.
"""

from __future__ import annotations

import json
import math
import os
import random
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from deap import algorithms, tools

from revolverl.gp.operators import GPConfig, Individual, make_toolbox
from revolverl.gp.parse import parse
from revolverl.gp.primitives import Features, make_pset
from revolverl.gp.program import RewardProgram
from revolverl.runtime.config import check_values
from revolverl.runtime.files import atomic_write_text

CHECKPOINT_FORMAT = "revolverl.checkpoint"
CHECKPOINT_VERSION = 1


@dataclass
class EvolutionConfig:
    """GP settings (``conf/gp``); defaults are the paper's.

    Attributes:
        pop: population size.
        generations: generations after the initial one.
        cxpb, mutpb: crossover and mutation probabilities.
        tournament: tournament size.
        elitism: best programs copied unchanged into the next generation.
        hof_size: programs kept in the hall of fame.
        shape: tree-shape settings (heights, static limit, constant range).
    """

    pop: int = 50
    generations: int = 100
    cxpb: float = 0.8
    mutpb: float = 0.1
    tournament: int = 5
    elitism: int = 1
    hof_size: int = 10
    shape: GPConfig = field(default_factory=GPConfig)

    def __post_init__(self):
        check_values("gp", self, {
            "pop": (self.pop >= 2, "an integer >= 2"),
            "generations": (self.generations >= 0, "an integer >= 0"),
            "cxpb": (0.0 <= self.cxpb <= 1.0, "in [0, 1]"),
            "mutpb": (0.0 <= self.mutpb <= 1.0, "in [0, 1]"),
            "tournament": (self.tournament >= 1, "an integer >= 1"),
            "elitism": (0 <= self.elitism < self.pop, "in [0, pop)"),
            "hof_size": (self.hof_size >= 1, "an integer >= 1"),
        })  # fmt: skip


def previous_checkpoint(path: Path) -> Path:
    """Where :meth:`Evolution.save` keeps the checkpoint it replaced (``checkpoint.prev.json``)."""
    return path.with_name(f"{path.stem}.prev{path.suffix}")


@dataclass
class GenerationStats:
    """One row of the logbook.

    ``best_F_train`` and ``best_F_post`` are those of the generation's best program, ``mean_F_*``
    the population's means (programs without a figure left out), whatever fitness mode selects:
    the F_train ablation (the paper's Fig. 4) is drawn from them. NaN where the scorer gives none.
    """

    gen: int
    best: float
    mean: float
    std: float
    size_mean: float
    size_max: int
    unique: int
    evaluated: int
    cache_hits: int
    frames: int
    best_F_train: float = math.nan
    best_F_post: float = math.nan
    mean_F_train: float = math.nan
    mean_F_post: float = math.nan


def _parts(value: Any) -> tuple[float, tuple[float, float]]:
    """A score's fitness and its (F_train, F_post): a float, or an object with ``fitness`` (and ``F_*``)."""
    if isinstance(value, int | float):
        return float(value), (math.nan, math.nan)
    return float(value.fitness), (float(getattr(value, "F_train", math.nan)), float(getattr(value, "F_post", math.nan)))


def _nanmean(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


class Evolution:
    """The GP state of one run: population, hall of fame, logbook; step by step.

    Args:
        features: the task's feature schema.
        cfg: GP settings.
        score: maps a list of programs to their fitness values (the evaluator), each a float or an
            object with ``fitness``, ``F_train`` and ``F_post`` (an :class:`~revolverl.evaluation.EvalResult`;
            the logbook then also has the components).
        seed: seeds the GP's random module.
    """

    def __init__(
        self,
        features: Features,
        cfg: EvolutionConfig,
        score: Callable[[list[RewardProgram]], list[Any]],
        seed: int = 0,
    ):
        self.features, self.cfg, self.score = features, cfg, score
        self.pset = make_pset(features, cfg.shape.const_range)
        self.toolbox = make_toolbox(self.pset, cfg.shape)
        self.toolbox.register("select", tools.selTournament, tournsize=cfg.tournament)
        self.hof = tools.HallOfFame(cfg.hof_size, similar=self._same_program)
        self.logbook: list[GenerationStats] = []
        self.population: list[Individual] = []
        self.gen = -1  # last completed generation
        self.rng = random.Random(seed)
        self.extra: dict[str, Any] = {}

    def _same_program(self, a: Individual, b: Individual) -> bool:
        # the hall of fame keeps one entry per canonical program (add(a, b) and add(b, a) are one)
        return RewardProgram(a, self.features).key == RewardProgram(b, self.features).key

    # ----- the loop -----
    def _with_rng(self, fn, *args):
        # DEAP draws from the global `random`; swap our generator in so that runs are reproducible
        state = random.getstate()
        random.setstate(self.rng.getstate())
        try:
            return fn(*args)
        finally:
            self.rng.setstate(random.getstate())
            random.setstate(state)

    def _evaluate(self, individuals: list[Individual]) -> int:
        invalid = [ind for ind in individuals if not ind.fitness.valid]
        if invalid:
            values = self.score([RewardProgram(ind, self.features) for ind in invalid])
            for ind, v in zip(invalid, values, strict=True):
                fitness, ind.parts = _parts(v)
                ind.fitness.values = (fitness,)
        return len(invalid)

    def initialise(self, seeds: list[RewardProgram] | None = None) -> None:
        """Generation 0: half-and-half trees (after any ``seeds`` programs), evaluated."""
        seeded = [Individual(parse(str(p), self.pset)) for p in (seeds or [])][: self.cfg.pop]
        self.population = seeded + self._with_rng(self.toolbox.population, self.cfg.pop - len(seeded))
        n = self._evaluate(self.population)
        self._record(n)

    def step(self) -> GenerationStats:
        """One generation: elitism + tournament + variation, then evaluation."""
        cfg = self.cfg

        def breed():
            elite = [self.toolbox.clone(ind) for ind in tools.selBest(self.population, cfg.elitism)]
            chosen = self.toolbox.select(self.population, cfg.pop - cfg.elitism)
            offspring = algorithms.varAnd([self.toolbox.clone(i) for i in chosen], self.toolbox, cfg.cxpb, cfg.mutpb)
            return elite + offspring

        self.population = self._with_rng(breed)
        n = self._evaluate(self.population)
        return self._record(n)

    def _record(self, evaluated: int) -> GenerationStats:
        self.gen += 1
        self.hof.update(self.population)
        fits = np.array([ind.fitness.values[0] for ind in self.population])
        sizes = [len(ind) for ind in self.population]
        keys = {RewardProgram(ind, self.features).key for ind in self.population}
        parts = [getattr(ind, "parts", (math.nan, math.nan)) for ind in self.population]
        best = int(fits.argmax())
        stats = GenerationStats(
            gen=self.gen,
            best=float(fits.max()),
            mean=float(fits.mean()),
            std=float(fits.std()),
            size_mean=float(np.mean(sizes)),
            size_max=int(max(sizes)),
            unique=len(keys),
            evaluated=evaluated,
            cache_hits=int(self.extra.get("cache_hits", 0)),
            frames=int(self.extra.get("frames", 0)),
            best_F_train=parts[best][0],
            best_F_post=parts[best][1],
            mean_F_train=_nanmean([p[0] for p in parts]),
            mean_F_post=_nanmean([p[1] for p in parts]),
        )
        self.logbook.append(stats)
        return stats

    @property
    def done(self) -> bool:
        return self.gen >= self.cfg.generations

    def best(self) -> tuple[RewardProgram, float]:
        """The best program found and its fitness."""
        ind = self.hof[0]
        return RewardProgram(ind, self.features), float(ind.fitness.values[0])

    # ----- checkpoint -----
    def state(self, meta: dict[str, Any]) -> dict[str, Any]:
        def enc(inds):
            return [{"expression": str(i), "fitness": list(i.fitness.values),
                     "parts": list(getattr(i, "parts", (math.nan, math.nan)))} for i in inds]  # fmt: skip

        version, internal, gauss = self.rng.getstate()
        return {
            "format": CHECKPOINT_FORMAT,
            "version": CHECKPOINT_VERSION,
            "meta": meta,
            "features": {k: t.__name__ for k, t in self.features.items()},
            "gen": self.gen,
            "population": enc(self.population),
            "hall_of_fame": enc(self.hof),
            "logbook": [asdict(s) for s in self.logbook],
            "rng": [version, list(internal), gauss],
        }

    def save(self, path: Path, meta: dict[str, Any]) -> None:
        """Write the checkpoint atomically; the one it replaces is kept as :func:`previous_checkpoint`."""
        path = Path(path)
        text = json.dumps(self.state(meta)) + "\n"
        if path.exists():
            os.replace(path, previous_checkpoint(path))
        atomic_write_text(path, text)

    def load(self, path: Path, meta: dict[str, Any]) -> None:
        """Restore from a checkpoint of the same task and format.

        A checkpoint that is missing or unreadable (a disk that lost its last write, a
        kill between the two renames of :meth:`save`) falls back, with a warning, to the
        previous generation's (:func:`previous_checkpoint`); the evaluator's journal still
        holds the trainings done since, so none is repeated.

        Raises:
            ValueError: neither is readable, another format version, or another task.
        """
        path, prev = Path(path), previous_checkpoint(Path(path))
        try:
            return self._load(path, meta)
        except ValueError as err:
            if "is from" in str(err) or "format version" in str(err) or not prev.exists():
                raise
            warnings.warn(f"{err}; resuming from the previous checkpoint {str(prev)!r}", stacklevel=2)
        self._load(prev, meta)

    def _load(self, path: Path, meta: dict[str, Any]) -> None:
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ValueError(f"checkpoint {str(path)!r} does not exist") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ValueError(f"checkpoint {str(path)!r} is corrupt: {err}") from None
        if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"{str(path)!r} is not a RevolveRL checkpoint")
        if data.get("version") != CHECKPOINT_VERSION:
            raise ValueError(
                f"checkpoint {str(path)!r} has format version {data.get('version')!r}; "
                f"this RevolveRL reads version {CHECKPOINT_VERSION}"
            )
        for key in ("task", "seed"):  # the seed also fixes the training seeds of the journal
            if data["meta"].get(key) != meta.get(key):
                raise ValueError(
                    f"checkpoint {str(path)!r} is from {key} {data['meta'].get(key)!r}, not {meta.get(key)!r}"
                )

        def dec(items):
            out = []
            for it in items:
                ind = Individual(parse(it["expression"], self.pset))
                ind.fitness.values = tuple(it["fitness"])
                ind.parts = tuple(it.get("parts", (math.nan, math.nan)))
                out.append(ind)
            return out

        self.population = dec(data["population"])
        self.hof = tools.HallOfFame(self.cfg.hof_size, similar=self._same_program)
        # restore the order exactly (update() would re-sort ties): items best first, keys ascending
        self.hof.items = dec(data["hall_of_fame"])
        self.hof.keys = [ind.fitness for ind in reversed(self.hof.items)]
        self.logbook = [GenerationStats(**row) for row in data["logbook"]]
        self.gen = int(data["gen"])
        version, internal, gauss = data["rng"]
        self.rng.setstate((version, tuple(internal), gauss))

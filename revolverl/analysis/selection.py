"""Validated selection's statistics: each candidate's advantage over the original reward, the choice, the verdict.

After a search, the top programs of the hall of fame and the task's original reward train again
on validation seeds (:func:`~revolverl.evaluation.validation_seeds`, never searched on). For each
candidate the advantage is its per-seed figure minus the original's on the same seed (paired),
summarised by its mean and 95% t-interval over seeds. The choice (:func:`choose`) is the highest
mean advantage; a candidate within one standard error of that mean counts as tied with it, and a
tie goes to the program with the fewest nodes after simplification, then to the higher mean. The
verdict (:func:`verdict`) reads the chosen program's interval: above 0, below 0, or across it.

Everything here is plain data in, plain data out: :class:`Validation` is what
``validation.json`` and ``best_reward.json`` hold, and what :class:`~revolverl.api.EvolveResult` carries.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from revolverl.analysis.stats import mean_ci

__all__ = ["VERDICTS", "Candidate", "Validation", "advantage_text", "choose", "validation_of", "verdict"]

# the three verdicts, by the chosen program's 95% interval of the advantage over the original reward
VERDICTS = {
    "better": "better than the original reward on validation seeds",
    "worse": "worse: at this budget the original reward is better",
    "tie": "not distinguishable from the original reward",
}


@dataclass
class Candidate:
    """One validated program: its forms, its search fitness and its per-seed advantage over the original.

    Attributes:
        key: canonical key; expression: prefix expression (raw); infix: raw infix form.
        simplified: infix form after simplification; nodes: its node count (the tie rule's size).
        search_fitness: the fitness it was selected on in the search.
        figures: per validation seed, the candidate's figure (``select.metric``; NaN: failed).
        advantage: per seed where both trained, the figure minus the original's.
        mean, low, high: the advantage's mean and 95% t-interval over those seeds (NaN bounds with one seed).
        se: the standard error of ``mean`` (NaN with one seed).
    """

    key: str
    expression: str
    infix: str
    simplified: str
    nodes: int
    search_fitness: float
    figures: dict[int, float]
    advantage: list[float] = field(default_factory=list)
    mean: float = math.nan
    low: float = math.nan
    high: float = math.nan
    se: float = math.nan

    def summarise(self, original: dict[int, float]) -> Candidate:
        """Fill ``advantage``, ``mean``, ``low``, ``high`` and ``se`` from the original's per-seed figures."""
        both = [s for s in sorted(self.figures) if math.isfinite(self.figures[s])]
        paired = [s for s in both if math.isfinite(original.get(s, math.nan))]
        self.advantage = [float(self.figures[s] - original[s]) for s in paired]
        if self.advantage:
            ci = mean_ci(self.advantage)
            self.mean, self.low, self.high = float(ci.mean), float(ci.low), float(ci.high)
            n = len(self.advantage)
            self.se = float(np.std(self.advantage, ddof=1) / math.sqrt(n)) if n >= 2 else math.nan
        return self


def choose(candidates: list[Candidate]) -> int:
    """The index of the chosen candidate: the highest mean advantage, ties to the fewest nodes, then the higher mean.

    A candidate is tied with the leader when its mean advantage is within one standard error of the
    leader's mean (the leader's SE; with one seed there is no SE and no tie). Candidates without a
    paired seed (every training failed) are never chosen unless all are such.

    Raises:
        ValueError: no candidates.

    Examples:
        >>> def c(mean, se, nodes):
        ...     return Candidate("k", "e", "i", "s", nodes, 0.0, {}, mean=mean, se=se)
        >>> choose([c(2.0, 0.5, 9), c(1.6, 0.9, 3), c(1.0, 0.1, 1)])  # 1.6 is within 0.5 of 2.0; 1.0 is not
        1
        >>> choose([c(2.0, 0.5, 9), c(1.6, 0.9, 9)])  # tied and as small: the higher mean
        0
    """
    if not candidates:
        raise ValueError("no candidates to choose from: select.top_k must be >= 1")
    finite = [i for i, c in enumerate(candidates) if math.isfinite(c.mean)]
    if not finite:
        return 0
    lead = max(finite, key=lambda i: candidates[i].mean)
    band = candidates[lead].se if math.isfinite(candidates[lead].se) else 0.0
    tied = [i for i in finite if candidates[i].mean >= candidates[lead].mean - band]
    return min(tied, key=lambda i: (candidates[i].nodes, -candidates[i].mean, i))


def verdict(low: float, high: float) -> str:
    """``better``, ``worse`` or ``tie`` (:data:`VERDICTS`) for an advantage's interval ``[low, high]``.

    Examples:
        >>> verdict(0.2, 1.5), verdict(-3.0, -0.1), verdict(-1.0, 2.0), verdict(math.nan, math.nan)
        ('better', 'worse', 'tie', 'tie')
    """
    if math.isfinite(low) and low > 0:
        return "better"
    if math.isfinite(high) and high < 0:
        return "worse"
    return "tie"


@dataclass
class Validation:
    """The validation of one evolve run: what ``validation.json`` holds.

    Attributes:
        seeds: the validation seeds; metric: the per-seed figure (``post``: F_post; ``fitness``: the
            search's fitness mode); frames: frames per training.
        original: the original reward's figure per seed.
        candidates: the validated programs, in hall-of-fame order.
        chosen: the index of the chosen program in ``candidates``.
        verdict: ``better``, ``worse`` or ``tie`` (:data:`VERDICTS`).
        trained_frames: frames of all the validation's trainings (those a resumed run found cached included).
        wall_time: seconds of the call that finished the validation.
    """

    seeds: list[int]
    metric: str
    frames: int
    original: dict[int, float]
    candidates: list[Candidate]
    chosen: int
    verdict: str
    trained_frames: int = 0
    wall_time: float = 0.0

    @property
    def best(self) -> Candidate:
        """The chosen candidate."""
        return self.candidates[self.chosen]

    @property
    def says(self) -> str:
        """The verdict in words."""
        return VERDICTS[self.verdict]

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (seeds as string keys, as JSON has them)."""
        data = asdict(self)
        data["original"] = {str(s): v for s, v in self.original.items()}
        for c in data["candidates"]:
            c["figures"] = {str(s): v for s, v in c["figures"].items()}
        return data | {"verdict_text": self.says}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Validation:
        """The validation of :meth:`to_dict`'s data."""
        data = {k: v for k, v in data.items() if k != "verdict_text"}
        cands = [Candidate(**{**c, "figures": {int(s): v for s, v in c["figures"].items()}})
                 for c in data["candidates"]]  # fmt: skip
        return cls(**{**data, "original": {int(s): v for s, v in data["original"].items()}, "candidates": cands})

    def table(self) -> list[str]:
        """The validation table in markdown: one row per candidate, the chosen one marked."""
        what = "F_post" if self.metric == "post" else "fitness"
        orig = [self.original[s] for s in self.seeds if math.isfinite(self.original.get(s, math.nan))]
        lines = [
            f"Validation: each candidate and the original reward trained on seeds {self.seeds} "
            f"({self.frames:,} frames each); advantage = candidate's {what} minus the original's, paired by seed, "
            f"mean [95% t-interval]. The original reward's {what}: {np.mean(orig) if orig else math.nan:.4g}.",
            "",
            "| | reward (simplified) | nodes | search fitness | validation " + what + " | advantage | seeds ahead |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for i, c in enumerate(self.candidates):
            figs = [v for v in c.figures.values() if math.isfinite(v)]
            ahead = sum(a > 0 for a in c.advantage)
            mark = "**chosen**" if i == self.chosen else str(i + 1)
            lines.append(
                f"| {mark} | `{c.simplified}` | {c.nodes} | {c.search_fitness:.4g} | "
                f"{np.mean(figs) if figs else math.nan:.4g} | {advantage_text(c)} | {ahead}/{len(c.advantage)} |"
            )
        return lines


def advantage_text(c: Candidate) -> str:
    """``+mean [low, high]`` of a candidate's advantage (the mean alone without an interval).

    Examples:
        >>> advantage_text(Candidate("k", "e", "i", "s", 1, 0.0, {}, mean=0.5, low=-0.25, high=1.25))
        '+0.5 [-0.25, 1.25]'
    """
    if not math.isfinite(c.mean):
        return "n/a"
    if not (math.isfinite(c.low) and math.isfinite(c.high)):
        return f"{c.mean:+.4g}"
    return f"{c.mean:+.4g} [{c.low:.4g}, {c.high:.4g}]"


def validation_of(
    candidates: list[Candidate], original: dict[int, float], seeds: list[int], metric: str, frames: int
) -> Validation:
    """Summarise each candidate against ``original``, choose one, and give the verdict.

    Examples:
        >>> seeds = [250, 251, 252]
        >>> def c(figs, nodes):
        ...     return Candidate("k", "e", "i", "s", nodes, 1.0, dict(zip(seeds, figs)))
        >>> v = validation_of([c([2.0, 2.2, 1.9], 5), c([1.0, 1.1, 0.9], 1)], dict(zip(seeds, [1.0, 1.0, 1.0])),
        ...                   seeds, "post", 1000)
        >>> v.chosen, v.verdict, round(v.best.mean, 3)
        (0, 'better', 1.033)
    """
    for c in candidates:
        c.summarise(original)
    chosen = choose(candidates)
    best = candidates[chosen]
    return Validation(list(seeds), metric, frames, dict(original), candidates, chosen, verdict(best.low, best.high))

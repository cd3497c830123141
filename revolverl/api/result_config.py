"""The schemas of the results book's configs: a result (``conf/result/<name>.yaml``), ``reproduce`` and ``report``.

As every other group, each is a dataclass whose defaults Hydra's store holds
(:func:`revolverl.api.config.group_defaults`), so a typo in a result's keys is refused when the
result is planned, with the key and what is accepted, not an hour into the run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from revolverl.evaluation import FITNESS_MODES
from revolverl.runtime.config import check_value

EVOLVED = ("best", "all")


@dataclass
class StageConfig:
    """One comparison stage of a result (``compare``, ``dqn``, ``sb3_dqn``): a ``recipes/compare.py`` run.

    Attributes:
        overrides: its command-line overrides (``seeds=5``, ``algo=dqn_sb3``, ...), after ``env=<env>``.
        rewards: the rewards it compares; the evolved programs join them.
    """

    overrides: list[str] = field(default_factory=list)
    rewards: list[str] = field(default_factory=lambda: ["original"])


@dataclass
class AblationConfig:
    """An ablation of a result: evolves per arm and GP seed, each arm the shared evolve with its own overrides.

    The F_train ablation's arms are its fitness modes (``modes``: arm ``total`` is ``fitness.mode=total``);
    ``arms`` names any other levers (``seeded: [gp.seed_programs=[original]]``) and then replaces
    ``modes``. The first arm is the reference of the arms' validation table.

    Attributes:
        modes: the fitness modes compared (``total``, ``post``, ``train``), where ``arms`` is empty.
        arms: arm name -> its overrides, after ``evolve``'s (``{}``: the arms are ``modes``).
        gp_seeds: the GP seeds of each arm.
        level: the F_post the ablation's "generations to reach" counts to (null: no such table).
        evolve: the evolves' overrides, after ``env=<env>``.
    """

    modes: list[str] = field(default_factory=lambda: ["total", "post"])
    arms: dict[str, list[str]] = field(default_factory=dict)
    gp_seeds: list[int] = field(default_factory=lambda: [0])
    level: float | None = None
    evolve: list[str] = field(default_factory=list)

    def __post_init__(self):
        bad = [m for m in self.modes if m not in FITNESS_MODES]
        check_value(not bad, "result.ablation.modes", list(self.modes), f"fitness modes among {list(FITNESS_MODES)}")
        names = [a for a in self.arms if not a.replace("_", "").isalnum()]
        check_value(not names, "result.ablation.arms", list(self.arms), "names of letters, digits and _ (folders)")

    def arm_overrides(self) -> dict[str, list[str]]:
        """Arm name -> its overrides: ``arms``, else one arm per fitness mode."""
        return {k: list(v) for k, v in self.arms.items()} or {m: [f"fitness.mode={m}"] for m in self.modes}


@dataclass
class ResultConfig:
    """The ``result`` group: one result of the book, its stages and its budgets (``conf/result/<name>.yaml``).

    Attributes:
        name: the result's name (its folder ``docs/results/<name>``).
        env: the task every stage trains on (``env=`` of each stage).
        budget: our budget, in words (the book's table prints it).
        paper_budget: the paper's budget, in words.
        gp_seeds: the GP seeds of the evolves.
        evolve: the evolves' overrides, after ``env=<env>``.
        evolved: ``best`` (the best program over the GP seeds joins the comparisons) or ``all`` (each seed's).
        evolved_from: another result whose evolves give the evolved programs (``taxi_dqn``: ``taxi``), or null.
        labels: short names of fixed rewards in tables and legends (``"expr:-1.0": -1 per step``).
        compare: the PPO comparison, or null.
        dqn: the comparison with our DQN, or null.
        sb3_dqn: the comparison with stable-baselines3's DQN (``algo=sb3_dqn``), or null.
        ablation: the F_train ablation, or null.
    """

    name: str = "taxi"
    env: str = "taxi"
    budget: str = ""
    paper_budget: str = ""
    gp_seeds: list[int] = field(default_factory=list)
    evolve: list[str] = field(default_factory=list)
    evolved: str = "best"
    evolved_from: str | None = None
    labels: dict[str, str] = field(default_factory=dict)
    compare: StageConfig | None = None
    dqn: StageConfig | None = None
    sb3_dqn: StageConfig | None = None
    ablation: AblationConfig | None = None

    def __post_init__(self):
        check_value(self.evolved in EVOLVED, "result.evolved", self.evolved, f"one of {list(EVOLVED)}")


@dataclass
class SB3Extra:
    """``extra.sb3_dqn``: SB3's DQN stage alone, after ``extra.compare`` (null: unchanged).

    Attributes:
        frames: its ``algo.frames``.
        seeds: its ``seeds``.
        eval_episodes: its ``eval_episodes``.
    """

    frames: int | None = None
    seeds: int | None = None
    eval_episodes: int | None = None


@dataclass
class ExtraConfig:
    """``extra``: overrides appended to every stage of their kind (a smaller budget, a smoke test).

    Attributes:
        evolve: appended to every evolve (``"extra.evolve=['gp.pop=4']"``).
        compare: appended to every comparison (``compare``, ``dqn``, ``sb3_dqn``).
        sb3_dqn: SB3's DQN stage alone (:class:`SB3Extra`).
    """

    evolve: list[str] = field(default_factory=list)
    compare: list[str] = field(default_factory=list)
    sb3_dqn: SB3Extra = field(default_factory=SB3Extra)


@dataclass
class ReproduceConfig:
    """``recipes/reproduce.py``: one result of the book.

    Attributes:
        result: the result (``result=<name>``, :class:`ResultConfig`).
        out: the small text runs, tables and figures (committed), ``docs/results/<name>``.
        work: the stages' full run folders (journals; a killed run resumes from here).
        progress: print progress.
        extra: overrides appended to the stages (:class:`ExtraConfig`).
    """

    result: ResultConfig = field(default_factory=ResultConfig)
    out: str = "docs/results/${result.name}"
    work: str = "outputs/reproduce/${result.name}"
    progress: bool = True
    extra: ExtraConfig = field(default_factory=ExtraConfig)


@dataclass
class ReportConfig:
    """``recipes/report.py``: the report of an evolve run, or Table II over comparison runs.

    Attributes:
        run: the evolve run directory (``logbook.csv``, ``hall_of_fame.json``, ``evaluations.jsonl``).
        out: where ``report.md`` and the figures go (null: the run directory).
        top: programs of the hall of fame in the report.
        compare: comparison run directories instead of ``run``: writes ``table2.md`` (TAC per task and method).
    """

    run: str | None = None
    out: str | None = None
    top: int = 10
    compare: list[str] = field(default_factory=list)


BOOK_SCHEMAS = (ReproduceConfig, ReportConfig)  # the results book's recipes (the config reference lists them)

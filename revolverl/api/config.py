"""The config schemas: one dataclass per group of ``conf/``, and one per recipe holding its groups.

``conf/<group>/*.yaml`` only pick values; the fields, their types, their defaults and their
documentation are here (and, for ``algo``, in :class:`~revolverl.rl.PPOConfig` /
:class:`~revolverl.rl.DQNConfig`; for ``gp``, in :class:`~revolverl.gp.evolution.EvolutionConfig`,
:class:`~revolverl.gp.GPConfig` and :class:`~revolverl.evaluation.Fidelity`). Plain data (a Hydra
config, a dict) becomes a typed config through :func:`load`, which refuses unknown keys and wrong
types in every group by the one mechanism of :func:`revolverl.runtime.config.structured`.
Settings the paper gives are marked *paper*; the others are ours.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from omegaconf import DictConfig, OmegaConf

from revolverl import baselines
from revolverl.analysis.stats import PERMUTATIONS
from revolverl.api.result_config import ReportConfig, ReproduceConfig
from revolverl.evaluation import FITNESS_MODES, Fidelity
from revolverl.evaluation.seeds import SEARCH, VALIDATION
from revolverl.evaluation.spec import FITNESS_MODE, WORST_FITNESS
from revolverl.gp.evolution import EvolutionConfig
from revolverl.rl import ALGOS, PPOConfig, algo_config
from revolverl.rl.algos import algo_name
from revolverl.rl.curves import THRESHOLD
from revolverl.runtime.backends import BACKENDS
from revolverl.runtime.config import check_value, check_values, plain_data, structured
from revolverl.runtime.tracking import MODES
from revolverl.tasks.custom import TaskSpec

C = TypeVar("C")


@dataclass
class EnvConfig:
    """The ``env`` group: the task and its options (``conf/env/<name>.yaml``).

    Attributes:
        name: the task's registry name (:func:`revolverl.tasks.names`), or the name of the task ``task`` defines.
        options: the task factory's options (e.g. ``native``, ``batched_physics``).
        quick_frames: ``algo.frames`` under ``experiment=quick`` (ours).
        rates: the task's measured training rate in frames per second per worker, ``population`` (population
            jobs) and ``single`` (single runs), on the 2-core dev machine: an evolve's time estimate
            (:mod:`revolverl.api.plan`); empty: no estimate.
        task: a task defined in config alone (:class:`~revolverl.tasks.TaskSpec`: any gymnasium env,
            its features and its end goal); null: the registered task ``name``.
    """

    name: str = "taxi"
    options: dict[str, Any] = field(default_factory=dict)
    quick_frames: int = 100_000
    rates: dict[str, float] = field(default_factory=dict)
    task: TaskSpec | None = None


@dataclass
class GPGroup(EvolutionConfig):
    """The ``gp`` group: evolution (the paper's settings), ``shape`` (trees, ours) and ``fidelity`` (ours).

    The evolution fields are :class:`~revolverl.gp.evolution.EvolutionConfig`'s (pop 50, 100
    generations, cxpb 0.8, mutpb 0.1, tournament 5, elitism 1: the paper's; ``hof_size`` ours);
    ``shape`` is :class:`~revolverl.gp.GPConfig` (the paper gives no heights or constant range);
    ``fidelity`` is :class:`~revolverl.evaluation.Fidelity` (``full`` is the paper's protocol).

    Attributes:
        seed_programs: programs put into generation 0 before the random trees (ours; the paper starts
            from random trees only, the default ``[]``): each a prefix expression over the task's
            features, a reward file (``best_reward.json``; ``file:`` and ``expr:`` prefixes are accepted
            too), or ``original``, the task's own reward as a program (:attr:`Task.original_program
            <revolverl.tasks.Task.original_program>`). At most ``pop``; a resumed run keeps its population.
    """

    fidelity: Fidelity = field(default_factory=Fidelity)
    seed_programs: list[str] = field(default_factory=list)

    def __post_init__(self):
        super().__post_init__()
        n = len(self.seed_programs)
        check_value(n <= self.pop, "gp.seed_programs", self.seed_programs, f"at most gp.pop={self.pop} programs")

    def evolution(self) -> EvolutionConfig:
        """The :class:`EvolutionConfig` part (what :class:`~revolverl.gp.evolution.Evolution` takes)."""
        names = [f.name for f in dataclasses.fields(EvolutionConfig)]
        return EvolutionConfig(**{n: getattr(self, n) for n in names})


@dataclass
class FitnessConfig:
    """The ``fitness`` group: how a program's trainings make its fitness.

    Attributes:
        mode: ``total`` (F_train + F_post, the paper's), ``post`` or ``train`` (its ablation).
        seeds: training seeds per program (the paper's: 10); at most 250
            (:mod:`revolverl.evaluation.seeds`).
        worst: fitness of a program whose training fails or is non-finite (ours).
    """

    mode: str = FITNESS_MODE
    seeds: int = 10
    worst: float = WORST_FITNESS

    def __post_init__(self):
        if self.mode not in FITNESS_MODES:
            raise ValueError(f"fitness.mode={self.mode!r}; accepted: {list(FITNESS_MODES)}")
        check_value(1 <= self.seeds <= SEARCH, "fitness.seeds", self.seeds, f"an integer in [1, {SEARCH}]")


SELECT_METRICS = ("post", "fitness")
# learners per population job under evaluator.batch=auto: the largest population bench/README.md measured
# (K = 16, run as 2 x 8 on an evolve's 2 workers: 9.3-12.8x SB3 on Hopper, 13.4x on HalfCheetah), the jobs
# spread as evenly as can be over the workers (Evaluator); one job of more learners was not measured faster
AUTO_LEARNERS = 16


@dataclass
class SelectConfig:
    """The ``select`` group: which program an evolve hands back (validated selection; ours).

    After the last generation the ``top_k`` distinct programs of the hall of fame and the task's
    original reward train again on ``seeds`` validation seeds (:func:`~revolverl.evaluation.validation_seeds`,
    never searched on); the program with the highest mean advantage over the original, paired by
    seed, is handed back, a tie (within one standard error) going to the smallest simplified program,
    with a verdict (:mod:`revolverl.analysis.selection`).

    Attributes:
        top_k: hall-of-fame programs validated; 0: no validation, the highest search fitness is handed
            back (the choice before validation; with ``compare_original`` as it was).
        seeds: validation seeds per program and for the original reward; at most 250.
        frames: frames per validation training (null: ``algo.frames``, the full budget).
        metric: the per-seed figure compared: ``post`` (F_post, the trained policy's end-goal metric, what
            a comparison reports) or ``fitness`` (the search's own fitness, ``fitness.mode``).
    """

    top_k: int = 4
    seeds: int = 3
    frames: int | None = None
    metric: str = "post"

    def __post_init__(self):
        check_values("select", self, {
            "top_k": (self.top_k >= 0, "an integer >= 0 (0: no validation)"),
            "seeds": (1 <= self.seeds <= VALIDATION, f"an integer in [1, {VALIDATION}]"),
            "frames": (self.frames is None or self.frames >= 1, "an integer >= 1, or null (algo.frames)"),
        })  # fmt: skip
        if self.metric not in SELECT_METRICS:
            raise ValueError(f"select.metric={self.metric!r}; accepted: {list(SELECT_METRICS)}")


@dataclass
class EvaluatorConfig:
    """The ``evaluator`` group: where trainings run (``conf/evaluator/<backend>.yaml``; all ours).

    Attributes:
        backend: ``serial`` (this process), ``processes`` (a worker pool) or ``ray``.
        workers: processes for ``processes``, CPUs of a local Ray (null: one per core).
        address: a Ray cluster (``ray://host:10001`` or ``auto``; null: a local Ray).
        retries: further attempts for a training whose worker died or that timed out.
        timeout: seconds one training may run before its worker is stopped (null: no limit).
        batch: learners trained together in one population job (PPO): at most
            ``batch // fitness.seeds`` programs a job; 1: one program a job (single runs); ``auto``:
            :data:`AUTO_LEARNERS` for PPO, single runs for a learner without population jobs (DQN).
    """

    backend: str = "processes"
    workers: int | None = None
    address: str | None = None
    retries: int = 2
    timeout: float | None = None
    batch: Any = "auto"  # auto | an integer >= 1 (Any: OmegaConf 2.3 has no int-or-str type)

    def __post_init__(self):
        BACKENDS.get(self.backend)  # an unknown kind: one error listing the accepted ones
        if isinstance(self.batch, str) and self.batch.strip().isdigit():
            self.batch = int(self.batch)
        whole = isinstance(self.batch, int) and not isinstance(self.batch, bool)
        check_value(self.batch == "auto" or (whole and self.batch >= 1), "evaluator.batch", self.batch,
                    "auto or an integer >= 1")  # fmt: skip

    def learners(self, algo: Any) -> int:
        """Learners per evaluation job for ``algo``: ``batch``, or what ``auto`` resolves to.

        ``auto`` is :data:`AUTO_LEARNERS` for PPO (population jobs, as even as can be over the
        workers: :class:`~revolverl.evaluation.Evaluator`) and 1 for a learner without population
        jobs, which it says once.

        Raises:
            ValueError: an integer above 1 with a learner that has no population jobs.

        Examples:
            >>> from revolverl.rl import DQNConfig, PPOConfig
            >>> EvaluatorConfig().learners(PPOConfig()), EvaluatorConfig(batch=12).learners(PPOConfig())
            (16, 12)
        """
        population = isinstance(algo, PPOConfig)
        if self.batch == "auto":
            if not population:
                warnings.warn(f"evaluator.batch=auto: algo={algo_name(algo)} has no population jobs; every program "
                              "trains as single runs", stacklevel=2)  # fmt: skip
            return AUTO_LEARNERS if population else 1
        if self.batch > 1 and not population:
            raise ValueError(f"evaluator.batch={self.batch} trains PPO populations; it needs algo=ppo")
        return self.batch


@dataclass
class LoggerConfig:
    """The ``logger`` group: wandb beside the plain files (``conf/logger/wandb.yaml``).

    Attributes:
        mode: ``offline`` (nothing leaves the machine), ``online`` or ``disabled``.
        project, group, tags: wandb run metadata.
    """

    mode: str = "offline"
    project: str = "revolverl"
    group: str | None = None
    tags: list[str] = field(default_factory=list)

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"logger.mode={self.mode!r}; accepted: {list(MODES)}")


@dataclass
class EvolveConfig:
    """``recipes/evolve.py``'s config (``conf/config.yaml``): the GP search.

    Attributes:
        seed: drives the GP, and the training seeds (:func:`~revolverl.evaluation.search_seeds`).
        resume: a run directory to continue (null: a new run).
        compare_original: with ``select.top_k=0`` only: after the search, train the best program and the
            original reward again on the search's seeds (validation, on by default, does this on
            validation seeds instead, so it supersedes this key).
    """

    env: EnvConfig = field(default_factory=EnvConfig)
    algo: Any = field(default_factory=lambda: {"name": "ppo"})
    gp: GPGroup = field(default_factory=GPGroup)
    fitness: FitnessConfig = field(default_factory=FitnessConfig)
    evaluator: EvaluatorConfig = field(default_factory=EvaluatorConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    select: SelectConfig = field(default_factory=SelectConfig)
    seed: int = 0
    resume: str | None = None
    compare_original: bool = False


@dataclass
class CompareConfig:
    """``recipes/compare.py``'s config (``conf/compare.yaml``): rewards trained on the same seeds.

    Attributes:
        rewards: each ``original``, ``no_penalty``, ``expr:<prefix expression>``, ``file:<reward json>``
            or a baseline's name; the first is the reference.
        seeds: training seeds per reward (the paper: 10 to 50), those of
            :func:`~revolverl.evaluation.comparison_seeds`: disjoint from every search's.
        seed: picks the block of seeds.
        eval_episodes: greedy episodes per trained policy (F_post, TAC, control costs; the paper's Fig. 6: 100).
        threshold: learning speed: frames to reach this fraction of the way to the final fitness (ours).
        permutations: of the permutation test (the paper's: 10^5).
        resume: a compare run directory: trainings already in its journal are kept.
        baselines: settings per baseline (``conf/baselines/default.yaml``).
    """

    env: EnvConfig = field(default_factory=EnvConfig)
    algo: Any = field(default_factory=lambda: {"name": "ppo"})
    evaluator: EvaluatorConfig = field(default_factory=EvaluatorConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    baselines: dict[str, Any] = field(default_factory=dict)
    rewards: list[str] = field(default_factory=lambda: ["original"])
    seeds: int = 3
    seed: int = 0
    eval_episodes: int = 100
    threshold: float = THRESHOLD
    permutations: int = PERMUTATIONS
    resume: str | None = None

    def __post_init__(self):
        check_values("", self, {
            "seeds": (self.seeds >= 1, "an integer >= 1"),
            "eval_episodes": (self.eval_episodes >= 2, "an integer >= 2"),
            "permutations": (self.permutations >= 1, "an integer >= 1"),
            "threshold": (0.0 < self.threshold <= 1.0, "in (0, 1]"),
        })  # fmt: skip


@dataclass
class TrainConfig:
    """``recipes/train.py``'s config (``conf/train.yaml``): one training with one reward.

    Attributes:
        reward: ``original``, ``no_penalty``, ``expr:<prefix expression>`` or ``file:<reward json>``.
        seed: the training seed.
    """

    env: EnvConfig = field(default_factory=EnvConfig)
    algo: Any = field(default_factory=lambda: {"name": "ppo"})
    reward: str = "original"
    seed: int = 0


SCHEMAS = (EvolveConfig, CompareConfig, TrainConfig)


def load(schema: type[C], data: Mapping[str, Any] | DictConfig | C | None = None, **overrides: Any) -> C:
    """A typed recipe config from plain data: every group checked, ``algo`` made its learner's config.

    A top-level key of another recipe's schema (a shared ``experiment`` file sets ``gp`` for
    evolve and train alike) is ignored; any other unknown key is refused.

    Args:
        schema: :class:`EvolveConfig`, :class:`CompareConfig` or :class:`TrainConfig`.
        data: the config (a Hydra ``DictConfig``, a nested dict, or already a ``schema``).
        overrides: top-level keys to set on top of ``data``.

    Raises:
        ValueError: an unknown key, a wrong type or an invalid value, named in one line.

    Examples:
        >>> cfg = load(TrainConfig, {"env": {"name": "mock"}, "algo": {"frames": "2048"}})
        >>> cfg.algo.frames, type(cfg.algo).__name__
        (2048, 'PPOConfig')
        >>> load(TrainConfig, {"algo": {"frames": "many"}})
        Traceback (most recent call last):
        ...
        ValueError: algo.frames='many' is invalid: must be an integer
    """
    if isinstance(data, schema):
        return dataclasses.replace(data, **overrides) if overrides else data
    if isinstance(data, DictConfig):
        data = OmegaConf.to_container(data, resolve=True)
    data = {**dict(data or {}), **overrides}
    own = {f.name for f in dataclasses.fields(schema)}
    others = {f.name for s in SCHEMAS for f in dataclasses.fields(s)} - own
    data = {k: v for k, v in data.items() if k not in others}
    algo = data.pop("algo", None) or {}
    cfg = structured(schema, data, "")
    cfg.algo = algo if not isinstance(algo, Mapping) else algo_config(algo)
    return cfg


def group_defaults() -> dict[tuple[str, str], dict[str, Any]]:
    """The defaults of every group as plain data, by (group, name): what ``conf/`` extends.

    ``("algo", "ppo_schema")`` and ``("algo", "dqn_schema")`` (one per registered learner),
    ``("gp", "schema")``, ``("fitness", "schema")``, ``("evaluator", "schema")``,
    ``("logger", "schema")``, ``("select", "schema")``, ``("baselines", "schema")``, and the top-level
    keys of each recipe, ``(None, "<recipe>_schema")`` (``reproduce`` and ``report`` too:
    :mod:`revolverl.api.result_config`). A recipe's node also holds the ``env`` group's
    defaults (:class:`EnvConfig`): the ``conf/env/`` files are global-package files, so they list
    no schema of their own, and a key they leave out (e.g. ``quick_frames``) still has its default
    when ``experiment=quick`` interpolates it.
    """
    out: dict[tuple[str, str], dict[str, Any]] = {}
    for name, learner in ALGOS.items():
        out[("algo", f"{name}_schema")] = {"name": name, **plain_data(learner.config())}
    for group, schema in (("gp", GPGroup), ("fitness", FitnessConfig), ("evaluator", EvaluatorConfig),
                          ("logger", LoggerConfig), ("select", SelectConfig)):  # fmt: skip
        out[(group, "schema")] = plain_data(schema())
    out[("baselines", "schema")] = baselines.defaults()
    groups = {"algo", "gp", "fitness", "evaluator", "logger", "baselines", "select"}
    for recipe, schema in (("evolve", EvolveConfig), ("compare", CompareConfig), ("train", TrainConfig)):
        top = plain_data(schema())
        out[(None, f"{recipe}_schema")] = {k: v for k, v in top.items() if k not in groups}
    # the book's recipes; the result group is checked by revolverl.api.reproduce.plan (result.yaml records
    # what the result's own file says, so no defaults are merged into it here)
    out[(None, "reproduce_schema")] = {k: v for k, v in plain_data(ReproduceConfig()).items() if k != "result"}
    out[(None, "report_schema")] = plain_data(ReportConfig())
    return out

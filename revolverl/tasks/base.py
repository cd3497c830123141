"""The ``Task`` abstraction: one environment, its named features, end-goal metric and original reward.

A task turns a batch of raw gymnasium transitions (s, a, s', info) into:

* the policy's observation (float32),
* named reward features, each ``float`` or ``bool`` (what reward programs read),
* the per-step term of the end-goal metric M, aggregated per episode by
  the task env (:class:`revolverl.envs.TaskEnv`: ``sum``, ``mean`` or ``last``, times ``scale``),
* the penalty terms that the ``no_penalty`` variant of the original reward removes.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from revolverl.runtime.registry import Registry

METRIC_MODES = ("sum", "mean", "last")


@dataclass(slots=True)  # slots: built on every step, one env's included (~0.3 us less)
class StepBatch:
    """One batched transition, as numpy arrays with a leading env dim ``E``.

    Attributes:
        obs_prev: decoded observation features of s, ``[E, n_obs]``.
        action: actions, ``[E, n_act]`` (continuous) or ``[E]`` (discrete).
        obs: decoded observation features of s', ``[E, n_obs]``.
        reward: the env's own reward, ``[E]``.
        terminated: ``[E]`` bool.
        truncated: ``[E]`` bool.
        info: info values after the step, ``{key: [E]}``.
        info_prev: info values before the step (from reset or the previous step).
        elapsed: steps taken in the episode, this one included, ``[E]``.
    """

    obs_prev: np.ndarray
    action: np.ndarray
    obs: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    info: dict[str, np.ndarray]
    info_prev: dict[str, np.ndarray]
    elapsed: np.ndarray


def aggregate(mode: str, prev, value, count):
    """One step of an episode statistic: ``sum``, running ``mean`` (``count`` steps so far, this one
    included) or ``last``. Works on floats and tensors alike."""
    if mode == "sum":
        return prev + value
    if mode == "mean":
        return prev + (value - prev) / count
    return value


@dataclass
class Metric:
    """How the per-step metric terms of an episode make M: ``scale * agg(terms)``."""

    mode: str = "sum"
    scale: float = 1.0
    description: str = ""
    # the range M can take, (low, high), either None where unbounded: plots clip confidence bands to it
    bounds: tuple[float | None, float | None] = (None, None)
    unit: str = ""  # M's unit as the figures' axes give it ("m", "steps"); "" for a pure number

    def __post_init__(self):
        if self.mode not in METRIC_MODES:
            raise ValueError(f"metric mode {self.mode!r}; accepted: {list(METRIC_MODES)}")

    def axis(self, label: str) -> str:
        """An axis label for a quantity measured in M's unit: ``label (unit)``, or ``label`` without one.

        Examples:
            >>> Metric("sum", unit="m").axis("best F_post so far")
            'best F_post so far (m)'
        """
        return f"{label} ({self.unit})" if self.unit else label

    def update(self, prev: Any, term: Any, count: Any) -> Any:
        """M after one more step: ``prev`` updated by the step's metric ``term``, ``count`` steps so far, this
        one included. On floats, numpy arrays and tensors alike (the task env's and the wrapper's)."""
        return aggregate(self.mode, prev, term if self.scale == 1.0 else term * self.scale, count)


@dataclass
class Task:
    """An environment of the paper, with what RevolveRL needs to know about it.

    Subclasses fill in the observation decoding, info reading and metric terms;
    the base class assembles the feature mapping from them.

    Attributes:
        name: registry name (``conf/env/<name>.yaml``).
        env_id: gymnasium id, or a callable returning a gymnasium env.
        max_episode_steps: the time limit the task is trained and scored with.
        metric: how the end-goal metric M is aggregated.
        env_kwargs: keyword arguments of ``gym.make``.
        prev_features: also expose the observation features of s as ``prev_<name>``.
        options: task-specific switches (e.g. ``contact_forces`` for the large derived blocks).
        original_program: the env's own reward as a reward program over the features (prefix form), where
            they can state it, else ``""``: what ``gp.seed_programs=[original]`` puts into generation 0.
    """

    name: str
    env_id: str | Callable[..., gym.Env]
    max_episode_steps: int
    metric: Metric
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    prev_features: bool = False
    options: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    original_program: str = ""

    # ----- environment -----
    def make_gym_env(self, **kwargs: Any) -> gym.Env:
        """One gymnasium env of this task, with its time limit."""
        kw = {**self.env_kwargs, **kwargs}
        if callable(self.env_id):
            env = self.env_id(**kw)
            return gym.wrappers.TimeLimit(env, self.max_episode_steps)
        # the passive env checker costs ~0.08 ms on every step; these envs are gymnasium's own
        return gym.make(self.env_id, max_episode_steps=self.max_episode_steps, disable_env_checker=True, **kw)

    #: the native simulator of the task's env, if it has one (``taxi``, ``blackjack``, ``cartpole``)
    native_simulator: ClassVar[str] = ""

    @property
    def simulator(self) -> str:
        """The name, in :data:`revolverl.envs.simulators.SIMULATORS`, of what steps this task's envs: its
        ``native_simulator`` with option ``native``, else ``gym`` (gymnasium envs, one per sub-env)."""
        return self.native_simulator if self.native_simulator and self.options.get("native", False) else "gym"

    # ----- what subclasses define -----
    @property
    def obs_names(self) -> list[str]:
        """Names of the decoded observation features (columns of :meth:`decode`)."""
        raise NotImplementedError

    @property
    def bool_obs(self) -> frozenset[str]:
        """Decoded observation features that are bools."""
        return frozenset()

    @property
    def action_names(self) -> list[str]:
        """Names of the action features (``ctrl_i`` for continuous, ``action_<name>`` for discrete)."""
        raise NotImplementedError

    @property
    def info_features(self) -> dict[str, type]:
        """Env-computed quantities a reward may use, as produced by :meth:`info_values`."""
        return {}

    @property
    def info_keys(self) -> list[str]:
        """Info entries (plus ``read_extra`` values) the env must collect every step."""
        return []

    @property
    def discrete_actions(self) -> int:
        """Number of discrete actions, or 0 for a continuous action space."""
        return 0

    @property
    def obs_dim(self) -> int:
        """Size of the policy observation (of its one-hot, for an index observation)."""
        raise NotImplementedError

    @property
    def obs_categories(self) -> int:
        """``n > 0``: the policy observation is a state index (int64 ``[E, 1]``) into ``n = obs_dim``
        states, which networks read as its one-hot (:func:`revolverl.rl.networks.make_actor_critic`);
        0: a float32 vector ``[E, obs_dim]``."""
        return 0

    def encode(self, raw: list) -> np.ndarray:
        """Raw gymnasium observations of E envs to the policy input ``[E, obs_dim]`` (``[E, 1]`` indices if
        :attr:`obs_categories`)."""
        return np.asarray(raw, dtype=np.float32).reshape(len(raw), -1)

    def decode(self, raw: list) -> np.ndarray:
        """Raw gymnasium observations of E envs to the decoded features ``[E, n_obs]`` (float64)."""
        return np.asarray(raw, dtype=np.float64).reshape(len(raw), -1)[:, : len(self.obs_names)]

    def read_extra(self, env: gym.Env) -> dict[str, float]:
        """Values read off the env itself after a step (a hook for quantities not in ``info``)."""
        return {}

    def read_info(self, env: gym.Env, info: dict) -> dict[str, float]:
        """The :attr:`info_keys` of one env after a reset or step (0.0 where absent, e.g. at reset)."""
        extra = self.read_extra(env)
        return {k: float(info.get(k, extra.get(k, 0.0))) for k in self.info_keys}

    def info_values(self, b: StepBatch) -> dict[str, np.ndarray]:
        """The :attr:`info_features` for a batch."""
        return {}

    @property
    def reported(self) -> dict[str, Metric]:
        """Metrics reported beside M, by name (none by default), e.g. a distance where M is pass or fail.

        Each is tracked per episode as ``episode_<name>``, kept for every evaluation episode, and tabled
        and tested at seed level beside F_post, never used as the fitness. Their per-step terms come from
        :meth:`reported_terms`, aggregated as their :class:`Metric` says.
        """
        return {}

    def reported_terms(self, b: StepBatch) -> dict[str, np.ndarray]:
        """Per-step terms of the :attr:`reported` metrics, ``[E]`` each."""
        return {}

    def metric_term(self, b: StepBatch) -> np.ndarray:
        """Per-step term of M, ``[E]``."""
        raise NotImplementedError

    def penalty(self, b: StepBatch) -> np.ndarray:
        """Penalty costs (>= 0) inside the original reward that ``no_penalty`` adds back, ``[E]``."""
        return np.zeros(len(b.reward))

    @property
    def has_penalty(self) -> bool:
        """Whether the original reward has penalty terms (``no_penalty`` differs from ``original``)."""
        return False

    # ----- assembled from the above -----
    @property
    def features(self) -> dict[str, type]:
        """Feature schema, name to ``float``/``bool``: what ``make_pset`` and ``RewardProgram`` take (computed
        on tensors by :class:`revolverl.envs.FeaturePlan`)."""
        out: dict[str, type] = {}
        for name in self.obs_names:
            out[name] = bool if name in self.bool_obs else float
        if self.prev_features:
            for name in self.obs_names:
                out[f"prev_{name}"] = bool if name in self.bool_obs else float
        for name in self.action_names:
            out[name] = bool if self.discrete_actions else float
        out.update(self.info_features)
        return out


TASKS: Registry[Callable[..., Task]] = Registry("env")  # task factories by name

#: The entry-point group of tasks in other packages: ``name = "pkg.module:obj"``, ``obj`` a :class:`Task`
#: or a factory returning one (``[project.entry-points."revolverl.tasks"]`` in the package's pyproject).
ENTRY_POINTS = "revolverl.tasks"
_entry_points_loaded = False


def register(name: str | Task) -> Callable:
    """Register a task: ``@register(name)`` decorates a task factory; ``register(task)`` adds a :class:`Task`.

    A registered task works with every recipe and the API by its name (``env.name``); options of
    :func:`get` go into its ``options``.

    Raises:
        ValueError: the name is taken.

    Examples:
        >>> import dataclasses
        >>> task = dataclasses.replace(get("mock"), name="my_mock")
        >>> register(task) is task, get("my_mock").features == task.features
        (True, True)
    """
    if isinstance(name, Task):
        task = name
        TASKS.register(task.name, lambda **options: _with_options(task, options))
        return task
    return TASKS.register(name)


def unregister(name: str) -> None:
    """Remove the task registered under ``name`` (to register a changed one under the same name).

    Raises:
        ValueError: unknown name (the message lists the accepted ones).

    Examples:
        >>> import dataclasses
        >>> task = register(dataclasses.replace(get("mock"), name="scratch_mock"))
        >>> unregister("scratch_mock")
        >>> "scratch_mock" in names()
        False
    """
    _load_entry_points()
    TASKS.unregister(name)


def _with_options(task: Task, options: dict[str, Any]) -> Task:
    return dataclasses.replace(task, options={**task.options, **options}) if options else task


def _load_entry_points() -> None:
    """Register the tasks of the :data:`ENTRY_POINTS` group once (what they name is imported then)."""
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINTS):
        if ep.name in TASKS:
            continue
        try:
            obj = ep.load()
        except Exception as err:
            raise ValueError(f"entry point {ENTRY_POINTS}:{ep.name} = {ep.value!r} cannot be loaded: "
                             f"{type(err).__name__}: {err}") from None  # fmt: skip
        if ep.name in TASKS:  # the module registered it itself
            continue
        if isinstance(obj, Task):
            register(dataclasses.replace(obj, name=ep.name))
        elif callable(obj):
            TASKS.register(ep.name, obj)
        else:
            raise ValueError(f"entry point {ENTRY_POINTS}:{ep.name} = {ep.value!r} is a {type(obj).__name__}; "
                             "accepted: a Task, or a factory returning one")  # fmt: skip


def get(name: str, **options: Any) -> Task:
    """The task registered under ``name``; ``options`` go to its factory.

    Raises:
        ValueError: unknown name (the message lists the accepted ones).
    """
    _load_entry_points()
    return TASKS.get(name)(**options)


def names() -> list[str]:
    """Registered task names (those of the entry points included), sorted."""
    _load_entry_points()
    return TASKS.names()

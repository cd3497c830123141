"""A task defined entirely in config: any gymnasium env, its features and its end goal, from one YAML file.

``conf/env/<name>.yaml`` (or a file on Hydra's search path, e.g. ``--config-dir my_conf``) describes
the task under ``env.task``; :class:`TaskSpec` is its schema, checked by the one schema mechanism of
:func:`revolverl.runtime.config.structured` like every other group. :func:`from_spec` then builds a
:class:`ConfigTask`: it imports ``module`` (so a user's package can register its env), makes the env
once to read its spaces, names the features, and parses the end-goal expression with the reward
language's own parser (:func:`revolverl.gp.parse.parse`; never ``eval``). Every mistake is one
``ValueError`` naming its key.

Features:

* observation: the names given in ``observations``, one per value of a ``Box`` observation (flattened),
  else ``obs_0``, ``obs_1``, ...; a ``Discrete`` observation is one index feature (``state`` unless
  named), which the networks read as its one-hot, as for Taxi;
* ``prev_<name>`` of each observation feature with ``prev_features``;
* actions: ``ctrl_<i>`` for a ``Box`` action, ``action_<i>`` (bools) for a ``Discrete`` one;
* the ``info`` keys, floats (0.0 where a step's info lacks them, e.g. at a reset).

The end goal M: ``expression`` (a per-step program over the features, aggregated over the episode
by ``sum``, ``mean`` or ``last``, times ``scale``), ``success`` (1 when the episode terminated before
the time limit) or ``original_return`` (the env's own return).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from revolverl.gp.program import RewardProgram
from revolverl.runtime.config import check_value, structured
from revolverl.tasks.base import METRIC_MODES, Metric, StepBatch, Task

METRIC_KINDS = ("expression", "success", "original_return")


@dataclass
class MetricSpec:
    """The ``env.task.metric`` group: the end-goal metric M of a config-defined task.

    Attributes:
        kind: ``expression``, ``success`` (1 if the episode terminated before the time limit, else 0)
            or ``original_return`` (the env's own return).
        expression: for ``expression``: a program in the reward language (prefix syntax,
            e.g. ``mul(-1.0, ctrl_0)``) over the task's features, computed every step.
        aggregate: how the steps' values make the episode's: ``sum``, ``mean`` or ``last``.
        scale: M is ``scale`` times the aggregate.
        description: what M means, in words (shown in reports).
        low, high: the range M can take (None: unbounded); plots clip confidence bands to it.
        unit: M's unit as the figures' axes give it (``m``, ``steps``); empty for a pure number.
    """

    kind: str = "expression"
    expression: str | None = None
    aggregate: str = "sum"
    scale: float = 1.0
    description: str = ""
    low: float | None = None
    high: float | None = None
    unit: str = ""

    def __post_init__(self):
        if self.kind not in METRIC_KINDS:
            raise ValueError(f"env.task.metric.kind={self.kind!r}; accepted: {list(METRIC_KINDS)}")
        if self.aggregate not in METRIC_MODES:
            raise ValueError(f"env.task.metric.aggregate={self.aggregate!r}; accepted: {list(METRIC_MODES)}")


@dataclass
class TaskSpec:
    """The ``env.task`` group: a task described in config alone (all ours).

    Attributes:
        gym_id: the gymnasium id of the env (``gym.make``).
        module: a Python module imported first (one that registers ``gym_id``, or a task); null: none.
        env_kwargs: keyword arguments of ``gym.make``.
        max_episode_steps: the time limit (null: the env's registered one).
        observations: names of the observation's values, in order (null: ``obs_0``, ``obs_1``, ...;
            ``state`` for a ``Discrete`` observation).
        info: ``info`` keys exposed as float features.
        prev_features: also expose each observation feature of s as ``prev_<name>``.
        metric: the end-goal metric M (:class:`MetricSpec`).
        penalty: the penalty terms inside the env's own reward, as one program in the reward language
            over the features, its value a cost (>= 0) per step, e.g. ``mul(0.1, mul(ctrl_0, ctrl_0))``
            for a control cost; the ``no_penalty`` reward is the env's reward plus it. Null: none
            (``no_penalty`` is refused).
    """

    gym_id: str = ""
    module: str | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    max_episode_steps: int | None = None
    observations: list[str] | None = None
    info: list[str] = field(default_factory=list)
    prev_features: bool = False
    metric: MetricSpec = field(default_factory=MetricSpec)
    penalty: str | None = None

    def __post_init__(self):
        if not self.gym_id:
            raise ValueError("env.task.gym_id is missing: the gymnasium id of the env, e.g. gym_id: MyEnv-v0")
        steps = self.max_episode_steps
        check_value(steps is None or steps >= 1, "env.task.max_episode_steps", steps, ">= 1")


@dataclass
class ConfigTask(Task):
    """A task built from a :class:`TaskSpec` (:func:`from_spec`); everything is read off the spec and spaces.

    Attributes:
        spec: the task's description.
        layout: what :func:`from_spec` read off the env's spaces: ``obs`` (names), ``categories``
            (states of a ``Discrete`` observation, else 0), ``obs_dim``, ``actions`` (names),
            ``discrete`` (actions of a ``Discrete`` action space, else 0).
    """

    spec: TaskSpec = field(default_factory=lambda: TaskSpec(gym_id="?"))
    layout: dict[str, Any] = field(default_factory=dict)

    def make_gym_env(self, **kwargs: Any) -> gym.Env:
        import_module(self.spec.module)  # in a worker too: the module registers the env
        return super().make_gym_env(**kwargs)

    @property
    def obs_names(self) -> list[str]:
        return list(self.layout["obs"])

    @property
    def action_names(self) -> list[str]:
        return list(self.layout["actions"])

    @property
    def discrete_actions(self) -> int:
        return int(self.layout["discrete"])

    @property
    def obs_dim(self) -> int:
        return int(self.layout["obs_dim"])

    @property
    def obs_categories(self) -> int:
        return int(self.layout["categories"])

    def encode(self, raw: list) -> np.ndarray:
        if self.obs_categories:
            return np.asarray(raw, dtype=np.int64).reshape(len(raw), 1)
        return np.asarray(raw, dtype=np.float32).reshape(len(raw), -1)

    @property
    def info_features(self) -> dict[str, type]:
        return {k: float for k in self.spec.info}

    @property
    def info_keys(self) -> list[str]:
        return list(self.spec.info)

    def info_values(self, b: StepBatch) -> dict[str, np.ndarray]:
        return {k: b.info[k] for k in self.spec.info}

    def metric_term(self, b: StepBatch) -> np.ndarray:
        kind = self.spec.metric.kind
        if kind == "success":
            return (b.terminated & ~b.truncated).astype(np.float64)
        if kind == "original_return":
            return np.asarray(b.reward, dtype=np.float64)
        return self._run("metric", self.spec.metric.expression, b)

    def penalty(self, b: StepBatch) -> np.ndarray:
        return self._run("penalty", self.spec.penalty, b) if self.spec.penalty else np.zeros(len(b.reward))

    @property
    def has_penalty(self) -> bool:
        return bool(self.spec.penalty)

    def _run(self, key: str, expression: str, b: StepBatch) -> np.ndarray:
        # the spec's program `key` on a transition batch; parsed once per process (a worker's copy
        # parses its own)
        programs = self.__dict__.setdefault("_programs", {})
        if key not in programs:
            programs[key] = RewardProgram.from_string(expression, self.features)
        out = programs[key](self.step_features(b), dtype=torch.float64)
        return out.numpy().astype(np.float64).reshape(len(b.reward))

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "_programs"}

    def step_features(self, b: StepBatch) -> dict[str, torch.Tensor]:
        """Every feature of a numpy transition batch, as ``[E]`` tensors (what the metric expression reads)."""
        out: dict[str, Any] = {}
        for j, name in enumerate(self.obs_names):
            out[name] = b.obs[:, j]
            if self.prev_features:
                out[f"prev_{name}"] = b.obs_prev[:, j]
        action = np.asarray(b.action)
        for k, name in enumerate(self.action_names):
            out[name] = action.reshape(len(action)) == k if self.discrete_actions else action[:, k]
        out.update(self.info_values(b))
        return {k: torch.as_tensor(np.asarray(v)) for k, v in out.items()}


def import_module(name: str | None, key: str = "env.task.module") -> None:
    """Import ``name`` (a user's module registering envs or tasks); nothing for None.

    Raises:
        ValueError: the module cannot be imported (naming ``key``).
    """
    if not name:
        return
    try:
        importlib.import_module(name)
    except Exception as err:
        raise ValueError(f"{key}={name!r} cannot be imported: {type(err).__name__}: {err}") from None


def _observation_layout(space: gym.Space, names: list[str] | None, gym_id: str) -> tuple[list[str], int, int]:
    """(feature names, states of an index observation or 0, policy input size) of an observation space."""
    if isinstance(space, gym.spaces.Discrete):
        names = names if names is not None else ["state"]
        if len(names) != 1:
            raise ValueError(f"env.task.observations={names} names {len(names)} features, but the observation of "
                             f"{gym_id!r} is one state index (Discrete({space.n})): give one name")  # fmt: skip
        return list(names), int(space.n), int(space.n)
    if not isinstance(space, gym.spaces.Box):
        raise ValueError(f"env.task.gym_id={gym_id!r} has a {type(space).__name__} observation; accepted: "
                         "Box or Discrete (flatten it with a gymnasium wrapper in your module)")  # fmt: skip
    size = int(np.prod(space.shape))
    names = names if names is not None else [f"obs_{i}" for i in range(size)]
    if len(names) != size:
        raise ValueError(f"env.task.observations={names} names {len(names)} features, but the observation of "
                         f"{gym_id!r} has {size} values (Box of shape {tuple(space.shape)})")  # fmt: skip
    return list(names), 0, size


def _action_layout(space: gym.Space, gym_id: str) -> tuple[list[str], int]:
    if isinstance(space, gym.spaces.Discrete):
        return [f"action_{i}" for i in range(int(space.n))], int(space.n)
    if isinstance(space, gym.spaces.Box) and len(space.shape) == 1:
        return [f"ctrl_{i}" for i in range(space.shape[0])], 0
    raise ValueError(f"env.task.gym_id={gym_id!r} has a {type(space).__name__} action space of shape "
                     f"{getattr(space, 'shape', None)}; accepted: Discrete or a 1-D Box")  # fmt: skip


def from_spec(name: str, spec: TaskSpec | Mapping[str, Any], **options: Any) -> ConfigTask:
    """The task ``name`` described by ``spec`` (the ``env.task`` group), checked against its env.

    Args:
        name: the task's name (``env.name``).
        spec: its description, a :class:`TaskSpec` or plain data of that shape.
        options: the task's ``options`` (``env.options``), kept on the task.

    Raises:
        ValueError: one message naming the bad key: a wrong type or unknown key, a module that cannot be
            imported, an unknown gym id, observation names that do not match the observation, duplicate
            feature names, or a metric expression that does not parse over the features.

    Examples:
        >>> task = from_spec("car", {"gym_id": "MountainCarContinuous-v0", "observations": ["position", "velocity"],
        ...     "metric": {"expression": "1.0", "scale": -1.0}})
        >>> list(task.features), task.max_episode_steps, task.metric.mode
        (['position', 'velocity', 'ctrl_0'], 999, 'sum')
        >>> from_spec("car", {"gym_id": "MountainCarContinuous-v0", "observations": ["x"]})
        Traceback (most recent call last):
        ...
        ValueError: env.task.observations=['x'] names 1 features, but the observation of ... has 2 values (Box ...)
    """
    if not isinstance(spec, TaskSpec):
        spec = structured(TaskSpec, spec, "env.task")
    import_module(spec.module)
    try:
        env = gym.make(spec.gym_id, disable_env_checker=True, **spec.env_kwargs)
    except gym.error.Error as err:
        raise ValueError(f"env.task.gym_id={spec.gym_id!r}: {str(err).splitlines()[0]}") from None
    except Exception as err:
        raise ValueError(f"env.task.env_kwargs={spec.env_kwargs!r}: gym.make({spec.gym_id!r}) failed: "
                         f"{type(err).__name__}: {err}") from None  # fmt: skip
    try:
        limit = spec.max_episode_steps or (env.spec.max_episode_steps if env.spec else None)
        obs, categories, obs_dim = _observation_layout(env.observation_space, spec.observations, spec.gym_id)
        actions, discrete = _action_layout(env.action_space, spec.gym_id)
    finally:
        env.close()
    if not limit:
        raise ValueError(f"env.task.max_episode_steps is missing: {spec.gym_id!r} registers no time limit")
    names = obs + ([f"prev_{n}" for n in obs] if spec.prev_features else []) + actions + list(spec.info)
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"env.task: feature names {twice} appear twice (observations, prev_, actions and info "
                         "must name different features)")  # fmt: skip
    m = spec.metric
    if m.kind == "expression" and not (m.expression or "").strip():
        raise ValueError("env.task.metric.expression is missing: metric.kind=expression needs a program over the "
                         "features, e.g. expression: 'mul(-1.0, ctrl_0)'")  # fmt: skip
    task = ConfigTask(
        name=name,
        env_id=spec.gym_id,
        max_episode_steps=int(limit),
        metric=Metric(m.aggregate, float(m.scale), m.description or m.expression or m.kind, (m.low, m.high), m.unit),
        env_kwargs=dict(spec.env_kwargs),
        prev_features=spec.prev_features,
        options=dict(options),
        spec=spec,
        layout={"obs": obs, "categories": categories, "obs_dim": obs_dim, "actions": actions, "discrete": discrete},
    )
    checked = {"metric.expression": m.expression if m.kind == "expression" else None, "penalty": spec.penalty}
    for key, text in checked.items():
        if not text:
            continue
        try:
            RewardProgram.from_string(text, task.features)
        except ValueError as err:
            raise ValueError(f"env.task.{key}={text!r}: {err}") from None
    return task


def load(path: str, name: str | None = None) -> ConfigTask:
    """The task of a YAML file shaped as ``conf/env/<name>.yaml`` (for the gymnasium wrapper, notebooks).

    Args:
        path: the file; its ``env.task`` (or top-level ``task``) group describes the task.
        name: the task's name (default: the file's ``env.name``, else the file's stem).

    Raises:
        ValueError: a bad file, or any mistake :func:`from_spec` refuses.
    """
    from pathlib import Path

    from omegaconf import OmegaConf

    try:
        data = OmegaConf.to_container(OmegaConf.load(path), resolve=True)
    except Exception as err:
        raise ValueError(f"{path!r} is not a readable YAML file: {err}") from None
    env = data.get("env", data) if isinstance(data, dict) else {}
    if not isinstance(env, dict) or "task" not in env:
        raise ValueError(f"{path!r} has no env.task group: the task's description (gym_id, observations, metric, ...)")
    return from_spec(name or env.get("name") or Path(path).stem, env["task"], **(env.get("options") or {}))


__all__ = ["METRIC_KINDS", "ConfigTask", "MetricSpec", "TaskSpec", "from_spec", "import_module", "load"]

"""The paper's baselines on the same PPO pipeline: LISR, EORP, ReLara and ROSA.

Each module holds a ``Config`` dataclass (its method's settings, the published
defaults where the papers state them: the schema of ``baselines.<name>``) and
``train(task, algo, seed, cfg) -> BaselineResult``. ``revolverl.compare`` runs them by
name in ``rewards=[...]``. :data:`BASELINES` is their registry (module names, imported
when first used).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

from revolverl.baselines.base import BaselineResult, StepReward
from revolverl.rl import PPOConfig
from revolverl.runtime.config import plain_data, structured
from revolverl.runtime.registry import Registry
from revolverl.tasks import Task

BASELINES: Registry[str] = Registry("baseline")  # name -> the module holding its Config and train
for _name in ("lisr", "eorp", "relara", "rosa"):
    BASELINES.register(_name, f"revolverl.baselines.{_name}")

__all__ = ["BASELINES", "BaselineResult", "StepReward", "check", "config", "defaults", "train"]


def _module(name: str):
    return importlib.import_module(BASELINES.get(name))


def config(name: str, options: Mapping[str, Any] | None = None) -> Any:
    """The settings of baseline ``name`` from plain data (the one config check: unknown keys, types, values).

    Raises:
        ValueError: unknown baseline, key, type or value (named in the message).
    """
    return structured(_module(name).Config, options, f"baselines.{name}")


def defaults() -> dict[str, dict[str, Any]]:
    """Every baseline's default settings as plain data (what ``conf/baselines/default.yaml`` extends)."""
    return {n: plain_data(_module(n).Config()) for n in BASELINES}


def check(name: str, algo: Any, options: Mapping[str, Any] | None = None) -> Any:
    """The settings of baseline ``name`` for a run with learner ``algo``, checked before any training.

    Raises:
        ValueError: unknown baseline, bad options, or a learner other than PPO (the baselines build on it).
    """
    if not isinstance(algo, PPOConfig):
        raise ValueError(f"baseline {name!r} trains with PPO; got {type(algo).__name__}: run it with algo=ppo")
    return config(name, options)


def train(
    name: str, task: Task, algo: PPOConfig, seed: int = 0, options: Mapping[str, Any] | None = None
) -> BaselineResult:
    """Run baseline ``name`` on ``task``: its final policy trains with ``algo`` for ``algo.frames`` frames.

    Raises:
        ValueError: unknown baseline, bad options, or a learner other than PPO.
    """
    return _module(name).train(task, algo, seed, check(name, algo, options))

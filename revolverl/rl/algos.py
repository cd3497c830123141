"""The policy learners by name (``algo=ppo|dqn|sb3_dqn``): one registry and configs from plain data.

Each config class says what it supports (``check_task``), as BenchMARL's configs do, so
no caller checks the task itself; this module imports the learners, and they do not import it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

from revolverl.rl import dqn, ppo, sb3
from revolverl.runtime.config import plain_data, structured
from revolverl.runtime.registry import Registry

AlgoConfig = ppo.PPOConfig | dqn.DQNConfig | sb3.SB3DQNConfig


class Learner(NamedTuple):
    """A registered learner: its config class (the ``algo`` group's schema) and its ``train``."""

    config: type
    train: Callable[..., ppo.TrainResult]


ALGOS: Registry[Learner] = Registry("algo")
ALGOS.register("ppo", Learner(ppo.PPOConfig, ppo.train))
ALGOS.register("dqn", Learner(dqn.DQNConfig, dqn.train))
ALGOS.register("sb3_dqn", Learner(sb3.SB3DQNConfig, sb3.train))


def algo_config(data: Mapping[str, Any]) -> AlgoConfig:
    """The config of ``data["name"]`` (default ``ppo``) from the other keys of ``data``.

    Keys and types are checked by the one config mechanism (:func:`revolverl.runtime.config.structured`).

    Raises:
        ValueError: unknown algorithm, unknown keys, wrong types or invalid values (named in the message).
    """
    data = dict(data)
    name = data.pop("name", "ppo")
    return structured(ALGOS.get(name).config, data, "algo")


def algo_name(cfg: AlgoConfig) -> str:
    """The registry name of a config's algorithm."""
    return next(name for name, learner in ALGOS.items() if isinstance(cfg, learner.config))


def algo_dict(cfg: AlgoConfig) -> dict[str, Any]:
    """Plain data that :func:`algo_config` turns back into ``cfg`` (journals, metrics files, workers)."""
    return {"name": algo_name(cfg), **plain_data(cfg)}

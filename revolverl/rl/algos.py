"""The policy learners by name (``algo=ppo|dqn``): configs from plain data, and one ``train`` entry."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict
from typing import Any

from revolverl.envs.transforms import RewardSpec
from revolverl.rl import dqn, ppo
from revolverl.tasks.base import Task

AlgoConfig = ppo.PPOConfig | dqn.DQNConfig
ALGOS: dict[str, type] = {"ppo": ppo.PPOConfig, "dqn": dqn.DQNConfig}
_TRAIN = {ppo.PPOConfig: ppo.train, dqn.DQNConfig: dqn.train}


def algo_config(data: Mapping[str, Any]) -> AlgoConfig:
    """The config of ``data["name"]`` (default ``ppo``) from the other keys of ``data``.

    Raises:
        ValueError: unknown algorithm, unknown keys, or invalid values (named in the message).
    """
    data = dict(data)
    name = data.pop("name", "ppo")
    if name not in ALGOS:
        raise ValueError(f"unknown algo {name!r}; accepted: {sorted(ALGOS)}")
    cls = ALGOS[name]
    unknown = sorted(set(data) - set(cls.__dataclass_fields__))
    if unknown:
        raise ValueError(f"unknown algo keys {unknown} for algo={name}; accepted: {sorted(cls.__dataclass_fields__)}")
    return cls(**data)


def algo_name(cfg: AlgoConfig) -> str:
    """The registry name of a config's algorithm."""
    return next(name for name, cls in ALGOS.items() if isinstance(cfg, cls))


def algo_dict(cfg: AlgoConfig) -> dict[str, Any]:
    """Plain data that :func:`algo_config` turns back into ``cfg`` (journals, metrics files, workers)."""
    d = asdict(cfg)
    d["hidden"] = list(cfg.hidden)
    return {"name": algo_name(cfg), **d}


def check_task(cfg: AlgoConfig, task: Task) -> None:
    """Raise ``ValueError`` when the learner of ``cfg`` cannot train on ``task`` (before any training starts)."""
    if isinstance(cfg, dqn.DQNConfig) and not task.discrete_actions:
        raise ValueError(f"algo=dqn needs discrete actions; env {task.name!r} has a continuous action space")


def train(
    task: Task,
    reward: RewardSpec | str,
    cfg: AlgoConfig,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> ppo.TrainResult:
    """Train with the learner of ``cfg`` (see :func:`revolverl.rl.ppo.train`)."""
    return _TRAIN[type(cfg)](task, reward, cfg, seed=seed, progress=progress)

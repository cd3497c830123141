"""Shared pieces of the recipes: typed objects from the Hydra config, clean errors, output files."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from revolverl import tasks
from revolverl.runtime.backends import Backend
from revolverl.runtime.files import write_csv, write_json
from revolverl.rl import AlgoConfig, algo_config
from revolverl.rl.algos import check_task
from revolverl.tasks.base import Task


class UserError(Exception):
    """A mistake in the command line or an input file: printed as one line, exit code 2."""


def run_cleanly(fn: Callable[[], Any]) -> Any:
    """Call ``fn``; a ``ValueError``/``UserError`` becomes one ``error:`` line and exit code 2."""
    try:
        return fn()
    except (ValueError, UserError) as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


def make_task(cfg: DictConfig) -> Task:
    options = cfg.env.get("options")
    options = OmegaConf.to_container(options, resolve=True) if options else {}
    return tasks.get(cfg.env.name, **options)


def make_algo(cfg: DictConfig, task: Task) -> AlgoConfig:
    """The learner's config (``algo=ppo|dqn``) from ``cfg.algo``, checked against ``task``.

    Raises:
        UserError: unknown algorithm, keys or values, or a learner that cannot train on the task.
    """
    try:
        algo = algo_config(OmegaConf.to_container(cfg.algo, resolve=True))
        check_task(algo, task)
    except ValueError as err:
        raise UserError(str(err)) from None
    return algo


def make_backend(cfg: DictConfig) -> Backend:
    """The evaluator backend of ``cfg.evaluator`` (kind, workers, address, retries, timeout)."""
    e = cfg.evaluator
    try:
        return Backend(str(e.backend), e.get("workers"), e.get("address"), int(e.get("retries", 2)), e.get("timeout"))
    except ValueError as err:
        raise UserError(str(err)) from None


def write_curve(path: Path, rows: list[tuple]) -> None:
    write_csv(path, ["frames", "mean_fitness", "mean_original_return", "mean_program_return"], rows)

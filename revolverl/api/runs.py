"""What every API call shares: the task of a config, its run directory, its saved config, its tracker."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from revolverl import tasks
from revolverl.api.config import EnvConfig, EvaluatorConfig, LoggerConfig
from revolverl.rl import algo_dict
from revolverl.runtime import Backend, Tracker
from revolverl.runtime.config import plain_data
from revolverl.runtime.files import atomic_write_text
from revolverl.tasks import Task


def task_of(env: EnvConfig) -> Task:
    """The task of ``env``: the registered one of its name, or its ``task`` group's when it defines one.

    Raises:
        ValueError: an unknown task, a config-defined one named after a registered task, or any mistake in it.
    """
    if env.task is None:
        return tasks.get(env.name, **env.options)
    if env.name in tasks.names():
        raise ValueError(f"env.name={env.name!r} is a registered task; a task defined in env.task needs a name "
                         "of its own")  # fmt: skip
    return tasks.from_spec(env.name, env.task, **env.options)


def make_task(env: EnvConfig, algo: Any) -> Task:
    """:func:`task_of` ``env``, checked against the learner (before any training starts).

    Raises:
        ValueError: as :func:`task_of`, or a task the learner cannot train (e.g. DQN on continuous actions).
    """
    task = task_of(env)
    algo.check_task(task)
    return task


def make_backend(e: EvaluatorConfig) -> Backend:
    """The backend of the ``evaluator`` group."""
    return Backend(e.backend, e.workers, e.address, e.retries, e.timeout)


def plain(cfg: Any) -> dict[str, Any]:
    """A loaded config as plain data (what ``config.yaml`` holds, and what loads back into it)."""
    data = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
    return plain_data({**data, "algo": algo_dict(cfg.algo)})


def save_config(run_dir: Path, cfg: Any) -> None:
    """``config.yaml`` of a run, atomically."""
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(OmegaConf.create(plain(cfg))))


def run_dir(out: str | Path | None, resume: str | None, marker: str | tuple[str, ...], what: str) -> Path:
    """The directory a run writes: ``resume`` when set (it must hold ``marker``, or one of them), else ``out``.

    Raises:
        ValueError: no directory given, or a ``resume`` that is not a run of this kind.
    """
    if resume:
        path = Path(resume).expanduser()
        markers = [marker] if isinstance(marker, str) else marker
        if not any((path / m).is_file() for m in markers):
            raise ValueError(f"resume={resume!r} is not a {what}: it has no {markers[0]}")
        return path
    if out is None:
        raise ValueError("out= is required: the run directory to write (or resume= a run to continue)")
    path = Path(out).expanduser()
    path.mkdir(parents=True, exist_ok=True)
    return path


def tracker(logger: LoggerConfig, out: Path, cfg: Any, name: str) -> Tracker:
    """The wandb tracker of a run (offline unless ``logger.mode=online``)."""
    return Tracker(logger.mode, out, plain(cfg), project=logger.project, name=name, group=logger.group,
                   tags=list(logger.tags))  # fmt: skip

"""Build the TorchRL env of a task with its reward, metric and return tracking."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import torch
from torchrl.envs import ParallelEnv, TransformedEnv

from revolverl.envs.task_env import TaskEnv
from revolverl.envs.transforms import EvolvedReward, RewardSpec
from revolverl.gp.program import RewardProgram
from revolverl.tasks.base import Task

REWARD_SPEC_HELP = "original, no_penalty, expr:<prefix expression>, file:<reward json>"


def parse_reward(spec: str | RewardSpec | RewardProgram, task: Task) -> RewardSpec:
    """Turn a reward spec (``original``, ``no_penalty``, ``expr:...``, ``file:...``) into a :class:`RewardSpec`.

    Raises:
        ValueError: unknown spec, bad expression, or a missing/corrupt file.
    """
    if isinstance(spec, RewardSpec):
        return spec
    if isinstance(spec, RewardProgram):
        return RewardSpec("program", spec)
    if not isinstance(spec, str):
        raise ValueError(f"unknown reward spec {spec!r}; accepted: {REWARD_SPEC_HELP}")
    if spec == "original":
        return RewardSpec(spec)
    if spec == "no_penalty":
        if not task.has_penalty:
            raise ValueError(
                f"reward 'no_penalty' is not defined for env {task.name!r}: its reward has no penalty terms"
            )
        return RewardSpec(spec)
    if spec.startswith("expr:"):
        return RewardSpec("program", RewardProgram.from_string(spec[len("expr:") :], task.features))
    if spec.startswith("file:"):
        program = RewardProgram.load(Path(spec[len("file:") :]).expanduser())
        return RewardSpec("program", program)
    raise ValueError(f"unknown reward spec {spec!r}; accepted: {REWARD_SPEC_HELP}")


def make_env(
    task: Task,
    reward: str | RewardSpec | RewardProgram = "original",
    num_envs: int = 1,
    seed: int = 0,
    num_workers: int = 1,
    device: str | torch.device = "cpu",
    keep_features: bool = False,
    stagger: bool = False,
) -> TransformedEnv:
    """The training/evaluation env of a task.

    Args:
        task: the task.
        reward: the reward to train on (see :func:`parse_reward`).
        num_envs: sub-envs per process, stepped as one batch.
        seed: base seed (worker ``w`` uses ``seed + w * num_envs``).
        num_workers: processes (a TorchRL ``ParallelEnv`` when > 1).
        device: device of the output tensors.
        keep_features: keep the named reward ``features`` in the output (dropped by default).
        stagger: stagger the starts of all ``num_workers * num_envs`` sub-envs (training envs; see
            :class:`TaskEnv`'s ``stagger``).

    Returns:
        A ``TransformedEnv`` of the task's :class:`TaskEnv` that writes ``reward`` (the chosen reward),
        ``original_reward``, ``episode_fitness`` (M), ``episode_return``, ``episode_original_return``
        and ``episode_penalty``.
    """
    spec = parse_reward(reward, task)
    # the env writes only the features something reads
    if keep_features:
        features = None
    else:
        features = spec.program.used_features if spec.program is not None else []
    period = num_workers * num_envs
    if num_workers > 1:
        # ParallelEnv refuses an empty ``features`` spec: workers then write one feature, which EvolvedReward drops
        worker_features = list(task.features)[:1] if features == [] else features
        factories = [
            partial(TaskEnv, task, num_envs, seed + w * num_envs, "cpu", worker_features,
                    stagger=(w * num_envs, period) if stagger else None)
            for w in range(num_workers)
        ]  # fmt: skip
        base = ParallelEnv(num_workers, factories, device=device)
    else:
        base = TaskEnv(task, num_envs, seed, device, features, stagger=(0, period) if stagger else None)
    return TransformedEnv(base, EvolvedReward(spec, task, keep_features))

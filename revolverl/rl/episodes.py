"""Evaluation episodes of a trained policy, greedy by default: F_post, the returns behind the TAC, the penalty costs."""

from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase
from torchrl.envs import ExplorationType, set_exploration_type

from revolverl.envs.make import make_env
from revolverl.envs.transforms import RewardSpec
from revolverl.rl.networks import ActorCritic
from revolverl.rl.record import EVALUATION_KEYS
from revolverl.tasks.base import Task


@torch.no_grad()
def evaluate(
    task: Task,
    reward: RewardSpec | str,
    model: ActorCritic,
    episodes: int,
    seed: int = 10_000,
    num_envs: int = 8,
    deterministic: bool = True,
    step_reward: Callable[[TensorDictBase], torch.Tensor] | None = None,
) -> dict[str, list[float]]:
    """Run ``episodes`` episodes of the trained ``model`` (deterministic actions by default).

    Args:
        step_reward: a learned reward that is not a program (e.g. a shaping network):
            called with each step's TensorDict (``observation``, ``action``, the ``next``
            entries with ``features``, ``original_reward`` and ``done``), it returns the
            reward ``[num_envs]`` of that step, whose episode sums are then the ``return``.

    Returns:
        ``fitness`` (M), ``original_return``, ``return`` (under ``reward``, or ``step_reward``)
        and ``penalty`` (the penalty costs of the original reward, e.g. MuJoCo's control
        cost) of each episode, and each metric the task reports beside M (``task.reported``) by its name.
    """
    keys = {**EVALUATION_KEYS, **{n: f"episode_{n}" for n in task.reported}}
    out: dict[str, list[float]] = {name: [] for name in keys}
    if episodes == 0:
        return out
    num_envs = min(num_envs, episodes)
    env = make_env(task, reward, num_envs=num_envs, seed=seed, keep_features=step_reward is not None)
    learned = torch.zeros(num_envs, dtype=torch.float64)
    # each env contributes its first episodes only, so that the set does not favour short episodes
    quota = torch.full((num_envs,), episodes // num_envs, dtype=torch.long)
    quota[: episodes % num_envs] += 1
    counts = torch.zeros(num_envs, dtype=torch.long)
    mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    policy = model.collector_policy()
    with set_exploration_type(mode):
        td = env.reset()
        while bool((counts < quota).any()):
            td = policy(td)
            td, td_next = env.step_and_maybe_reset(td)
            nxt = td.get("next")
            done = nxt.get("done").squeeze(-1) & (counts < quota)
            if step_reward is not None:
                learned += step_reward(td).reshape(num_envs).to(torch.float64)
                nxt.set("episode_return", learned.clone().unsqueeze(-1))
                learned[nxt.get("done").squeeze(-1)] = 0.0
            for name, key in keys.items():
                value = nxt.get(key, None)  # no episode_penalty where the reward has no penalty terms: 0
                out[name] += [0.0] * int(done.sum()) if value is None else value.squeeze(-1)[done].tolist()
            counts += nxt.get("done").squeeze(-1).long()
            td = td_next
    env.close()
    return out

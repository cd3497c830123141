"""The reward transform: the evolved reward (or the original, or the original without its penalties).

``EvolvedReward`` replaces the env's reward with a :class:`RewardProgram` computed on the
batched ``features``, keeping the env's own reward as ``original_reward``, and sums it over
each episode as ``episode_return``; with K reward specs, spec ``k`` rewards the ``k``-th of K
equal slices of the batch (a population's env). The env itself keeps the end-goal metric and
the original return (:class:`~revolverl.envs.task_env.TaskEnv`). Put it before any
observation normalisation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform

from revolverl.gp.program import RewardProgram
from revolverl.tasks.base import Task

REWARD_KINDS = ("original", "no_penalty", "program")


@dataclass
class RewardSpec:
    """Which reward a policy trains on: ``original``, ``no_penalty`` or a ``program``."""

    kind: str
    program: RewardProgram | None = None

    def __post_init__(self):
        if self.kind not in REWARD_KINDS:
            raise ValueError(f"reward kind {self.kind!r}; accepted: {list(REWARD_KINDS)}")
        if (self.kind == "program") != (self.program is not None):
            raise ValueError("a 'program' reward needs a RewardProgram, and only it")

    def __str__(self) -> str:
        return str(self.program) if self.program is not None else self.kind


def check_reward(spec: RewardSpec, task: Task) -> None:
    """Raise ``ValueError`` when ``spec`` cannot reward ``task`` (a missing penalty or an unknown feature)."""
    if spec.kind == "no_penalty" and not task.has_penalty:
        raise ValueError(f"reward 'no_penalty' is not defined for env {task.name!r}: its reward has no penalty terms")
    if spec.program is not None:
        unknown = set(spec.program.used_features) - set(task.features)
        if unknown:
            raise ValueError(f"the reward program uses features {sorted(unknown)} that env {task.name!r} lacks")


def rewards(
    specs: list[RewardSpec], original: torch.Tensor, penalty: torch.Tensor | None, features: Mapping[str, torch.Tensor]
) -> torch.Tensor:
    """The trained-on rewards ``[K, ...]`` of K specs, spec ``k`` on row ``k`` of ``[K, ...]`` tensors.

    One program call per spec on its whole slice (a step of a population's env, or a batch of steps).

    Args:
        specs: the K rewards.
        original, penalty: the env's reward and its penalty terms (None where it has none), float32 ``[K, ...]``.
        features: the reward features ``[K, ...]`` (those the programs read).
    """
    out = []
    for k, spec in enumerate(specs):
        r = original[k]
        if spec.kind == "no_penalty":
            r = r + penalty[k]
        elif spec.kind == "program":
            values = {n: features[n][k] for n in spec.program.used_features}
            r = spec.program(values, batch_shape=r.shape).to(r.device, torch.float32)
        out.append(r)
    return torch.stack(out)


class EvolvedReward(Transform):
    """Write ``reward`` (float32 ``[*B, 1]``) from reward specs; keep the env's as ``original_reward``.

    Also writes ``episode_return``, the running sum of the written reward over each episode
    (final at ``done``). The ``features`` are dropped from the output once the reward is
    computed, unless ``keep_features``: rollouts then carry only what learning and analysis
    read (about half of a step's cost on CPU is TensorDict traffic).

    Args:
        reward: the reward to train on, or one per slice: K specs reward K equal slices of the
            env's batch (a population's env of K x E sub-envs).
        task: the task (for the feature check and ``no_penalty``).
        keep_features: keep the ``features`` entry in the env's output.

    Examples:
        >>> from revolverl import tasks
        >>> from revolverl.envs import TaskEnv, parse_reward
        >>> from torchrl.envs import TransformedEnv
        >>> task = tasks.get("cartpole")
        >>> spec = parse_reward("expr:mul(pole_angle, 2.0)", task)
        >>> env = TransformedEnv(TaskEnv(task, 2, features=["pole_angle"]), EvolvedReward(spec, task))
        >>> td = env.rollout(3)
        >>> sorted(k for k in td["next"].keys() if "return" in k or "reward" in k)
        ['episode_original_return', 'episode_return', 'original_reward', 'reward']
    """

    def __init__(self, reward: RewardSpec | list[RewardSpec], task: Task, keep_features: bool = False):
        super().__init__(in_keys=[], out_keys=[])
        self.keep_features = keep_features
        self.specs = list(reward) if isinstance(reward, list | tuple) else [reward]
        for spec in self.specs:
            check_reward(spec, task)
        self.reward = self.specs[0]

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        shape = (*tensordict_reset.batch_size, 1)
        tensordict_reset.set("original_reward", torch.zeros(shape, device=tensordict_reset.device))
        zero = torch.zeros(shape, dtype=torch.float64, device=tensordict_reset.device)
        old = tensordict.get("episode_return", None) if tensordict is not None else None
        reset = tensordict.get("_reset", None) if tensordict is not None else None
        ret = zero if old is None or reset is None else torch.where(reset.reshape(shape), zero, old)
        tensordict_reset.set("episode_return", ret)
        if not self.keep_features:
            del tensordict_reset["features"]
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        original = next_tensordict.get("reward")
        next_tensordict.set("original_reward", original)
        k, shape = len(self.specs), original.shape
        if any(s.kind != "original" for s in self.specs):
            feats = next_tensordict.get("features")
            names = {n for s in self.specs if s.program is not None for n in s.program.used_features}
            per_slice = {n: feats.get(n).reshape(k, -1) for n in names}
            penalty = next_tensordict.get("reward_penalty", None)  # where the reward has penalty terms
            penalty = None if penalty is None else penalty.reshape(k, -1)
            r = rewards(self.specs, original.reshape(k, -1), penalty, per_slice)
            next_tensordict.set("reward", r.reshape(shape))
        prev = tensordict.get("episode_return", None)
        value = next_tensordict.get("reward").to(torch.float64)
        next_tensordict.set("episode_return", value if prev is None else prev + value)
        if not self.keep_features:
            del next_tensordict["features"]
        return next_tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        shape, dev = (*observation_spec.shape, 1), observation_spec.device
        observation_spec["original_reward"] = Unbounded(shape, dtype=torch.float32, device=dev)
        observation_spec["episode_return"] = Unbounded(shape, dtype=torch.float64, device=dev)
        if not self.keep_features:
            del observation_spec["features"]
        return observation_spec

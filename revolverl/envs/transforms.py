"""TorchRL transforms: the evolved reward and the per-episode end-goal metric.

``EvolvedReward`` replaces the env's reward with a :class:`RewardProgram`
computed on the batched ``features`` (or with the original reward, or the
original without its penalty terms), keeping the env's own reward as
``original_reward``. ``EpisodeStat`` accumulates a per-step value over each
episode (``sum``, ``mean`` or ``last``); ``EpisodeFitness`` is the one for the
end-goal metric M. Put these before any observation normalisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform

from revolverl.gp.program import RewardProgram
from revolverl.tasks.base import METRIC_MODES, Metric, Task, aggregate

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


class EvolvedReward(Transform):
    """Write ``reward`` (float32 ``[*B, 1]``) from a reward spec; keep the env's as ``original_reward``.

    The ``features`` are dropped from the output once the reward is computed,
    unless ``keep_features``: rollouts then carry only what learning and
    analysis read (about half of a step's cost on CPU is TensorDict traffic).

    Args:
        reward: the reward to train on.
        task: the task (for the feature check and ``no_penalty``).
        keep_features: keep the ``features`` entry in the env's output.
    """

    def __init__(self, reward: RewardSpec, task: Task, keep_features: bool = False):
        super().__init__(in_keys=[], out_keys=[])
        self.keep_features = keep_features
        if reward.kind == "no_penalty" and not task.has_penalty:
            raise ValueError(
                f"reward 'no_penalty' is not defined for env {task.name!r}: its reward has no penalty terms"
            )
        if reward.program is not None:
            unknown = set(reward.program.features) - set(task.features)
            if unknown:
                raise ValueError(f"the reward program uses features {sorted(unknown)} that env {task.name!r} lacks")
        self.reward = reward

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        tensordict_reset.set("original_reward", torch.zeros(*tensordict_reset.batch_size, 1))
        if not self.keep_features:
            del tensordict_reset["features"]
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        original = next_tensordict.get("reward")
        next_tensordict.set("original_reward", original)
        if self.reward.kind == "no_penalty":
            next_tensordict.set("reward", original + next_tensordict.get("reward_penalty"))
        elif self.reward.kind == "program":
            feats = next_tensordict.get("features")
            prog = self.reward.program
            values = {k: feats.get(k) for k in prog.used_features}
            r = prog(values, batch_shape=next_tensordict.batch_size)
            next_tensordict.set("reward", r.unsqueeze(-1).to(original.device))
        if not self.keep_features:
            del next_tensordict["features"]
        return next_tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec["original_reward"] = Unbounded(
            (*observation_spec.shape, 1), dtype=torch.float32, device=observation_spec.device
        )
        if not self.keep_features:
            del observation_spec["features"]
        return observation_spec


class EpisodeStat(Transform):
    """Accumulate ``in_key`` over each episode into ``out_key`` (the running value; final at ``done``).

    ``out_key`` is the state itself (``sum``: running sum, ``last``: last value,
    ``mean``: running mean with a step count kept in ``_<out_key>_count``), so
    the rollout carries one extra entry per statistic.

    Args:
        in_key: per-step value ``[*B, 1]``.
        out_key: where the episode value is written (float64).
        mode: ``sum``, ``mean`` or ``last``.
        scale: factor applied to each step's value.
    """

    def __init__(self, in_key: str, out_key: str, mode: str = "sum", scale: float = 1.0):
        if mode not in METRIC_MODES:
            raise ValueError(f"mode {mode!r}; accepted: {list(METRIC_MODES)}")
        super().__init__(in_keys=[in_key], out_keys=[out_key])
        self.mode, self.scale = mode, scale
        self._state = [out_key] + ([f"_{out_key}_count"] if mode == "mean" else [])

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        shape = (*tensordict_reset.batch_size, 1)
        reset = tensordict.get("_reset", None) if tensordict is not None else None
        for key in self._state:
            old = tensordict.get(key, None) if tensordict is not None else None
            zero = torch.zeros(shape, dtype=torch.float64, device=tensordict_reset.device)
            if old is None or reset is None:
                tensordict_reset.set(key, zero)
            else:
                tensordict_reset.set(key, torch.where(reset.reshape(shape), zero, old))
        return tensordict_reset

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        value = next_tensordict.get(self.in_keys[0]).to(torch.float64)
        if self.scale != 1.0:
            value = value * self.scale
        out_key = self.out_keys[0]
        prev = tensordict.get(out_key, None)
        if prev is None:
            prev = torch.zeros_like(value)
        count = None
        if self.mode == "mean":
            count = tensordict.get(self._state[1], torch.zeros_like(value)) + 1
            next_tensordict.set(self._state[1], count)
        next_tensordict.set(out_key, aggregate(self.mode, prev, value, count))
        return next_tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        shape = (*observation_spec.shape, 1)
        for key in self._state:
            observation_spec[key] = Unbounded(shape, dtype=torch.float64, device=observation_spec.device)
        return observation_spec


class EpisodeFitness(EpisodeStat):
    """The end-goal metric M of each episode, as ``episode_fitness`` (see :class:`revolverl.tasks.Metric`)."""

    def __init__(self, metric: Metric):
        super().__init__("metric_term", "episode_fitness", metric.mode, metric.scale)

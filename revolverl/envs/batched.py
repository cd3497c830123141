"""``TaskEnv``: several gymnasium envs of one task stepped together as one batched TorchRL env.

Resets are explicit (TorchRL's ``_reset`` mask), so there is no fake reset
step at episode ends (the trap of gymnasium's NEXT_STEP autoreset), and the
env can read what the task needs off every sub-env: info entries, reset info
(the initial x position of forward tasks), and properties such as
``is_healthy``. Besides the policy ``observation`` it writes the task's named
reward ``features`` (of s, a, s'), the per-step ``metric_term`` of the
end-goal metric and the ``reward_penalty`` that ``no_penalty`` adds back.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from revolverl.tasks.base import StepBatch, Task


def feature_spec(task: Task, batch: tuple[int, ...], names: list[str] | None = None) -> Composite:
    """Spec of the ``features`` entry (all of the task's, or ``names``): float32 or bool, one value per env."""
    schema = task.features
    specs = {
        name: Categorical(2, shape=batch, dtype=torch.bool) if schema[name] is bool else Unbounded(batch)
        for name in (schema if names is None else names)
    }
    return Composite(specs, shape=batch)


def check_env_args(task: Task, num_envs: int, features: list[str] | None) -> list[str]:
    """Validate a batched env's arguments; the feature names it writes.

    Raises:
        ValueError: ``num_envs < 1`` or a feature the task does not have (named, with the accepted ones).
    """
    if num_envs < 1:
        raise ValueError(f"num_envs={num_envs}: need at least 1")
    unknown = sorted(set(features or ()) - set(task.features))
    if unknown:
        raise ValueError(f"features {unknown} are not features of env {task.name!r}; accepted: {list(task.features)}")
    return list(task.features) if features is None else list(features)


def output_specs(
    task: Task, batch: tuple[int, ...], feature_names: list[str]
) -> tuple[Composite, Unbounded, Composite]:
    """Observation, reward and done specs every batched task env shares (the action spec is the env's)."""
    if task.obs_categories:  # a state index, read as its one-hot by the networks
        obs = Categorical(task.obs_categories, (*batch, 1), dtype=torch.int64)
    else:
        obs = Unbounded((*batch, task.obs_dim), dtype=torch.float32)
    observation = Composite(
        observation=obs,
        features=feature_spec(task, batch, feature_names),
        metric_term=Unbounded((*batch, 1), dtype=torch.float64),
        reward_penalty=Unbounded((*batch, 1), dtype=torch.float32),
        shape=batch,
    )
    done = Composite(
        done=Categorical(2, (*batch, 1), dtype=torch.bool),
        terminated=Categorical(2, (*batch, 1), dtype=torch.bool),
        truncated=Categorical(2, (*batch, 1), dtype=torch.bool),
        shape=batch,
    )
    return observation, Unbounded((*batch, 1), dtype=torch.float32), done


class TaskEnv(EnvBase):
    """``num_envs`` gymnasium envs of ``task`` in this process, batch size ``[num_envs]``.

    Args:
        task: the task.
        num_envs: sub-envs stepped together.
        seed: sub-env ``i`` is seeded with ``seed + i`` at its first reset.
        device: device of the output tensors.
        features: the features to write (default: all of the task's); a reward program
            needs only the ones it reads.
    """

    def __init__(
        self,
        task: Task,
        num_envs: int = 1,
        seed: int = 0,
        device: str | torch.device = "cpu",
        features: list[str] | None = None,
    ):
        self.feature_names = check_env_args(task, num_envs, features)
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.task = task
        self.num_envs = num_envs
        self.envs = [task.make_gym_env() for _ in range(num_envs)]
        self._seed = seed
        self._needs_seed = np.ones(num_envs, dtype=bool)
        self._raw = [None] * num_envs
        n_obs = len(task.obs_names)
        self._obs = np.zeros((num_envs, n_obs))
        self._info = {k: np.zeros(num_envs) for k in task.info_keys}
        self._elapsed = np.zeros(num_envs, dtype=np.int64)
        self._make_specs()

    def _make_specs(self) -> None:
        e = (self.num_envs,)
        task = self.task
        self.observation_spec, self.reward_spec, self.done_spec = output_specs(task, e, self.feature_names)
        if task.discrete_actions:
            self.action_spec = Categorical(task.discrete_actions, shape=e, dtype=torch.int64)
        else:
            space = self.envs[0].action_space
            low = torch.as_tensor(space.low, dtype=torch.float32).expand(*e, -1)
            high = torch.as_tensor(space.high, dtype=torch.float32).expand(*e, -1)
            self.action_spec = Bounded(low, high, shape=(*e, space.shape[0]), dtype=torch.float32)

    def _set_seed(self, seed: int | None) -> None:
        self._seed = 0 if seed is None else int(seed)
        self._needs_seed[:] = True

    def _read_info(self, i: int, info: dict) -> None:
        for k, v in self.task.read_info(self.envs[i], info).items():
            self._info[k][i] = v

    def _output(self, b: StepBatch, reward, terminated, truncated) -> TensorDictBase:
        task, e = self.task, self.batch_size
        values = task.step_features(b)
        feats = {}
        for k in self.feature_names:
            v = values[k]
            feats[k] = torch.as_tensor(v, dtype=torch.bool if v.dtype == bool else torch.float32)
        out = TensorDict(
            {
                "observation": torch.from_numpy(task.encode(self._raw)),
                "features": TensorDict(feats, batch_size=e),
                "metric_term": torch.as_tensor(task.metric_term(b), dtype=torch.float64).unsqueeze(-1),
                "reward_penalty": torch.as_tensor(task.penalty(b), dtype=torch.float32).unsqueeze(-1),
                "reward": torch.as_tensor(reward, dtype=torch.float32).unsqueeze(-1),
                "done": torch.as_tensor(terminated | truncated).unsqueeze(-1),
                "terminated": torch.as_tensor(terminated).unsqueeze(-1),
                "truncated": torch.as_tensor(truncated).unsqueeze(-1),
            },
            batch_size=e,
        )
        return out.to(self.device) if self.device != torch.device("cpu") else out

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict:
            mask = tensordict.get("_reset").reshape(self.num_envs).cpu().numpy()
        idx = range(self.num_envs) if mask is None else np.flatnonzero(mask)
        for i in idx:
            seed = self._seed + i if self._needs_seed[i] else None
            self._needs_seed[i] = False
            raw, info = self.envs[i].reset(seed=seed)
            self._raw[i] = raw
            self._read_info(i, info)
            self._elapsed[i] = 0
        self._obs = self.task.decode(self._raw)
        n = self.num_envs
        zeros = np.zeros(n)
        action = (
            np.zeros(n, dtype=np.int64) if self.task.discrete_actions else np.zeros((n, self.action_spec.shape[-1]))
        )
        b = StepBatch(self._obs, action, self._obs, zeros, zeros > 0, zeros > 0, self._info, self._info, self._elapsed)
        out = self._output(b, zeros, zeros > 0, zeros > 0)
        out["metric_term"].zero_()
        out["reward_penalty"].zero_()
        return out.exclude("reward")

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action").detach().cpu().numpy()
        n = self.num_envs
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        info_prev = {k: v.copy() for k, v in self._info.items()}
        obs_prev = self._obs
        for i, env in enumerate(self.envs):
            raw, r, te, tr, info = env.step(action[i])
            self._raw[i] = raw
            rewards[i], terminated[i], truncated[i] = r, te, tr
            self._read_info(i, info)
        self._elapsed += 1
        self._obs = self.task.decode(self._raw)
        b = StepBatch(obs_prev, action, self._obs, rewards, terminated, truncated, self._info, info_prev, self._elapsed)
        return self._output(b, rewards, terminated, truncated)

    def close(self, *, raise_if_closed: bool = True) -> None:
        for env in self.envs:
            env.close()
        super().close(raise_if_closed=raise_if_closed)

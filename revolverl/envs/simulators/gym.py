"""``GymSim``: gymnasium envs of a task, one per sub-env, stepped one by one (any gymnasium env).

Resets are explicit, so there is no fake reset step at episode ends (the trap of gymnasium's
NEXT_STEP autoreset), and the task reads what it needs off every sub-env: info entries, reset
info (the initial x position of forward tasks) and properties such as ``is_healthy``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import gymnasium as gym
import numpy as np
import torch

from revolverl.envs.simulators.base import SimStep, Simulator
from revolverl.tasks.base import StepBatch, Task


class GymSim(Simulator):
    """``num_envs`` gymnasium envs of ``task`` (``task.make_gym_env()``), or the given ``envs``.

    Args:
        task: the task.
        num_envs: sub-envs.
        seed: sub-env ``i`` is seeded with ``seed + i`` at its first reset.
        device: where the outputs are written.
        envs: gymnasium envs of the task to step instead of new ones (the gymnasium wrapper's).

    Attributes:
        envs: the gymnasium envs.
        last: each sub-env's last ``(observation, reward, terminated, truncated, info)`` as gymnasium
            returned it (after a reset: ``(observation, 0.0, False, False, info)``).
    """

    def __init__(self, task: Task, num_envs: int, seed: int, device: torch.device, envs: list[gym.Env] | None = None):
        super().__init__(task, num_envs, seed, device)
        self.envs = envs if envs is not None else [task.make_gym_env() for _ in range(num_envs)]
        self._seed = seed
        self._needs_seed = np.ones(num_envs, dtype=bool)
        self._raw: list = [None] * num_envs
        self._obs = np.zeros((num_envs, len(task.obs_names)))
        self._info = {k: np.zeros(num_envs) for k in task.info_keys}
        self._spare = {k: np.zeros(num_envs) for k in task.info_keys}  # the next step's info (double-buffered)
        self.last: list[tuple] = [None] * num_envs
        # a state-index observation decodes by a row of the task's own decode of every state, computed
        # once: the same values, without decode's array arithmetic on every step (Taxi: ~15 us a step)
        n = task.obs_categories
        self._table = task.decode(list(range(n))) if n else None

    def set_seed(self, seed: int) -> None:
        self._seed = int(seed)
        self._needs_seed[:] = True

    def _read_info(self, i: int, info: dict) -> None:
        if not self._info:  # a task without info keys (Taxi): nothing to read, ~0.4 us a step of one env
            return
        for k, v in self.task.read_info(self.envs[i], info).items():
            self._info[k][i] = v

    def reset(self, mask: torch.Tensor | None = None, **kwargs) -> dict[str, torch.Tensor]:
        """As :meth:`Simulator.reset`; ``kwargs`` go to each ``env.reset`` (a ``seed`` there replaces this one's)."""
        self.reset_envs(None if mask is None else np.flatnonzero(mask.cpu().numpy()), **kwargs)
        n, no = self.num_envs, np.zeros(self.num_envs, dtype=bool)
        action = np.zeros(n, dtype=np.int64) if self.task.discrete_actions else np.zeros((n, self._act_dim()))
        # at a reset s and s' are the same state, the action is 0 and the info is the reset's
        b = StepBatch(self._obs, action, self._obs, np.zeros(n), no, no, self._info, self._info, np.zeros(n, int))
        return self._tensors(self.task.info_values(b))

    def reset_envs(self, idx: Iterable[int] | None = None, **kwargs) -> None:
        """Reset the gymnasium envs ``idx`` (all when None): their observations, info and :attr:`last`, no tensors."""
        for i in range(self.num_envs) if idx is None else idx:
            seed = self._seed + i if self._needs_seed[i] else None
            self._needs_seed[i] = False
            raw, info = self.envs[i].reset(**{"seed": seed, **kwargs})
            self._raw[i] = raw
            self.last[i] = (raw, 0.0, False, False, info)
            self._read_info(i, info)
        self._obs = self._decode()

    def _act_dim(self) -> int:
        return self.envs[0].action_space.shape[0]

    def _decode(self) -> np.ndarray:
        if self._table is None:
            return self.task.decode(self._raw)
        rows = self._table.take(self._raw, axis=0)  # [E, n_obs]; [E, 1, n_obs] where the indices are 1-d arrays
        return rows if rows.ndim == 2 else rows.reshape(self.num_envs, -1)

    def step(self, action: torch.Tensor, elapsed: torch.Tensor) -> SimStep:
        return self.sim_step(self.step_batch(action.detach().cpu().numpy(), elapsed.cpu().numpy()))

    def step_batch(self, act: np.ndarray, elapsed: np.ndarray) -> StepBatch:
        """Step every gymnasium env: the numpy transition batch, before any tensor is made.

        Args:
            act: the actions, ``[E]`` (discrete) or ``[E, n_act]``.
            elapsed: the steps of each episode, this one included, ``[E]``.
        """
        n = self.num_envs
        rewards, terminated, truncated = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        # s's info is the last step's buffer; s' fills the other, whose every key of every env this step writes
        info_prev, obs_prev = self._info, self._obs
        self._info, self._spare = self._spare, info_prev
        for i, env in enumerate(self.envs):
            out = env.step(act[i])
            self.last[i] = out
            self._raw[i], rewards[i], terminated[i], truncated[i] = out[:4]
            self._read_info(i, out[4])
        self._obs = self._decode()
        return StepBatch(obs_prev, act, self._obs, rewards, terminated, truncated, self._info, info_prev, elapsed)

    def sim_step(self, b: StepBatch) -> SimStep:
        """The :class:`SimStep` of a numpy transition batch: the task's metric, penalty and info features."""
        task, dev = self.task, self.device
        return SimStep(
            torch.as_tensor(b.reward, dtype=torch.float32, device=dev),
            torch.as_tensor(b.terminated, device=dev),
            torch.as_tensor(b.truncated, device=dev),
            torch.as_tensor(task.metric_term(b), dtype=torch.float64, device=dev),
            torch.as_tensor(task.penalty(b), dtype=torch.float32, device=dev),
            self._tensors(task.info_values(b)),
            {k: torch.as_tensor(v, dtype=torch.float64, device=dev) for k, v in task.reported_terms(b).items()},
        )

    def _tensors(self, values: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
        return {k: torch.as_tensor(v, device=self.device) for k, v in values.items()}

    def observation(self) -> torch.Tensor:
        return torch.from_numpy(self.task.encode(self._raw)).to(self.device)

    def decoded(self) -> Sequence[torch.Tensor]:
        return torch.from_numpy(self._obs).to(self.device).T  # column j is row j of the transpose

    def action_bounds(self) -> tuple[torch.Tensor, torch.Tensor]:
        space = self.envs[0].action_space
        return torch.as_tensor(space.low, dtype=torch.float32), torch.as_tensor(space.high, dtype=torch.float32)

    def close(self) -> None:
        for env in self.envs:
            env.close()

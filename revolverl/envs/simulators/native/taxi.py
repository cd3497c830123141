"""Taxi-v4 as a batched table lookup: gymnasium's own transition table, read once."""

from __future__ import annotations

import functools

import numpy as np
import torch

from revolverl.envs.simulators.native.base import NativeSim, env_options
from revolverl.tasks.base import Task

N_STATES, N_ACTIONS = 500, 6


@functools.lru_cache(maxsize=1)
def taxi_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gymnasium's deterministic Taxi dynamics as arrays.

    Returns:
        ``next_state`` (int64 ``[500, 6]``), ``reward`` (float32 ``[500, 6]``), ``terminated``
        (bool ``[500, 6]``) read off ``TaxiEnv().P``, and the cumulative initial-state
        distribution (float64 ``[500]``) that gymnasium's ``categorical_sample`` searches.
    """
    from gymnasium.envs.toy_text.taxi import TaxiEnv

    env = TaxiEnv()
    nxt = np.zeros((N_STATES, N_ACTIONS), dtype=np.int64)
    rew = np.zeros((N_STATES, N_ACTIONS), dtype=np.float32)
    term = np.zeros((N_STATES, N_ACTIONS), dtype=bool)
    for s in range(N_STATES):
        for a in range(N_ACTIONS):
            (prob, s2, r, t), *rest = env.P[s][a]
            assert prob == 1.0 and not rest, "the default Taxi-v4 is deterministic"
            nxt[s, a], rew[s, a], term[s, a] = s2, r, t
    return nxt, rew, term, np.cumsum(env.initial_state_distrib)


class TaxiSim(NativeSim):
    """Taxi-v4 (default options): state is the gymnasium state index, int64 ``[E]`` in ``self.s``."""

    def __init__(self, task: Task, num_envs: int, seed: int, device: torch.device):
        super().__init__(task, num_envs, seed, device)
        if env_options(task):
            raise ValueError(f"env {task.name!r}: the native simulator reproduces {task.env_id}'s default options only")
        nxt, rew, term, cdf = taxi_tables()
        # flat tables indexed by s * 6 + a: one gather per quantity per step
        self.next_table = torch.as_tensor(nxt.reshape(-1), device=self.device)
        self.reward_table = torch.as_tensor(rew.reshape(-1), device=self.device)
        self.terminated_table = torch.as_tensor(term.reshape(-1), device=self.device)
        self.initial_cdf = torch.as_tensor(cdf, device=self.device)
        # gymnasium's initial distribution is uniform over its support (300 states): then a uniform
        # index into the support is the same distribution, and far cheaper than a search per env
        probs = np.diff(cdf, prepend=0.0)
        support = np.flatnonzero(probs > 0)
        uniform = np.allclose(probs[support], 1.0 / len(support), rtol=1e-9, atol=0.0)
        self.initial_support = torch.as_tensor(support, device=self.device) if uniform else None
        # decoded features of every state, [5, 500]: one gather per step instead of integer divisions
        s = np.arange(N_STATES)
        row, col, passenger, dest = s // 100, s // 20 % 5, s // 4 % 5, s % 4
        table = np.stack([row, col, passenger, dest, passenger == 4]).astype(np.float32)
        self.decode_table = torch.as_tensor(table, device=self.device)
        self.s = torch.zeros(num_envs, dtype=torch.int64, device=self.device)
        self._n_actions = torch.tensor(N_ACTIONS, dtype=torch.int64, device=self.device)

    def draw(self, mask: torch.Tensor | None) -> None:
        if self.initial_support is not None:
            k = torch.randint(len(self.initial_support), (self.num_envs,), generator=self.generator, device=self.device)
            new = self.initial_support.index_select(0, k)
        else:  # gymnasium's categorical_sample: the first state whose cumulative probability exceeds u
            u = self._uniform(self.num_envs)
            new = torch.searchsorted(self.initial_cdf, u, right=True).clamp_(max=N_STATES - 1)
        self.s = self._where(mask, new, self.s)

    def transition(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        # index_select, not indexing: the same gather without the Python indexing path (~8% of the env's step)
        idx = torch.addcmul(action, self.s, self._n_actions)  # s * 6 + a
        self.s = self.next_table.index_select(0, idx)
        return self.reward_table.index_select(0, idx), self.terminated_table.index_select(0, idx)

    def observation(self) -> torch.Tensor:
        return self.s.unsqueeze(1)  # the state index; networks read it as its one-hot

    def decoded(self) -> list[torch.Tensor]:
        # gymnasium's encoding: ((taxi_row * 5 + taxi_col) * 5 + passenger_loc) * 4 + destination;
        # selecting columns of the [5, 500] table gives each feature as a contiguous row
        return list(self.decode_table.index_select(1, self.s).unbind(0))

    def metric_term(self, reward: torch.Tensor, terminated: torch.Tensor, elapsed: torch.Tensor) -> torch.Tensor:
        # Taxi terminates only on a delivery: M is the steps left then
        left = (self.task.max_episode_steps - elapsed).to(torch.float64)
        return torch.where(terminated, left, 0.0)

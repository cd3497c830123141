"""The parity bench's experiments (``bench/bench_parity.py``): patches of the library in this process only.

None of them is a library option: each changes one setting the library does not expose (the policy's
distribution, its log-std start, a squashed policy's greedy action), inside a ``with`` block, and
restores it after. ``tests/test_parity.py`` checks each.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
from torchrl.modules import TanhNormal

from revolverl.envs.task_env import TaskEnv
from revolverl.rl import networks, ppo

__all__ = ["clipped_loc_greedy", "log_std_start", "normal_policy"]


class _ClippedNormal(torch.distributions.Independent):
    """EXPERIMENT: SB3's continuous policy: an unsquashed diagonal Normal; the env clips its actions."""

    def __init__(self, loc: torch.Tensor, scale: torch.Tensor):
        super().__init__(torch.distributions.Normal(loc, scale, validate_args=False), 1, validate_args=False)

    @property
    def deterministic_sample(self) -> torch.Tensor:
        return self.base_dist.loc  # the mean; the env clips it (SB3: predict(deterministic=True) clips)


@contextlib.contextmanager
def normal_policy() -> Iterator[None]:
    """EXPERIMENT: our PPO with an unsquashed Normal policy and env-side clipping, in this process only."""
    dist0, sample0, step0 = networks.action_dist, networks.BatchedActorCritic.sample, TaskEnv._step

    def action_dist(discrete, out, scale, low, high):
        return dist0(discrete, out, scale, low, high) if discrete else _ClippedNormal(out, scale)

    def sample(self, obs, noise=None):
        if self.discrete:
            return sample0(self, obs, noise)
        dist = self.dist(self.norm(obs))
        normal = dist.base_dist
        action = (torch.randn_like(normal.loc) if noise is None else noise) * normal.scale + normal.loc
        return action, dist.log_prob(action)

    def step(self, tensordict):  # the stored action stays unclipped; the simulator gets it clipped
        space = self.action_spec.space
        tensordict = tensordict.clone(False)
        tensordict.set("action", tensordict.get("action").clamp(space.low, space.high))
        return step0(self, tensordict)

    networks.action_dist, networks.BatchedActorCritic.sample, TaskEnv._step = action_dist, sample, step
    try:
        yield
    finally:
        networks.action_dist, networks.BatchedActorCritic.sample, TaskEnv._step = dist0, sample0, step0


@contextlib.contextmanager
def log_std_start(value: float) -> Iterator[None]:
    """EXPERIMENT: the policy's state-independent log-std starts at ``value`` (ours: 0)."""
    make0 = ppo.make_actor_critic

    def make(*args, **kwargs):
        ac = make0(*args, **kwargs)
        if not ac.discrete:
            with torch.no_grad():
                ac.policy_body[1].state_independent_scale.fill_(value)
        return ac

    ppo.make_actor_critic = make
    try:
        yield
    finally:
        ppo.make_actor_critic = make0


@contextlib.contextmanager
def clipped_loc_greedy() -> Iterator[None]:
    """For evaluation: a TanhNormal policy's greedy action ``clip(loc)`` (affinely to the bounds), not ``tanh(loc)``."""

    class ClipGreedy(TanhNormal):
        @property
        def deterministic_sample(self) -> torch.Tensor:
            m = self.root_dist.mean.clamp(-1.0, 1.0)
            return self.low + (m + 1.0) * (self.high - self.low) / 2

    dist0 = networks.action_dist

    def action_dist(discrete, out, scale, low, high):
        return dist0(discrete, out, scale, low, high) if discrete else ClipGreedy(out, scale, low=low, high=high)

    networks.action_dist = action_dist
    try:
        yield
    finally:
        networks.action_dist = dist0

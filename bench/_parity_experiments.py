"""The parity bench's experiments (``bench/bench_parity.py``): patches of the library in this process only.

None of them is a library option: each changes one setting the library does not expose (the policy's
log-std start, a squashed policy's greedy action), inside a ``with`` block, and restores it after.
``tests/test_parity.py`` checks each. (The unsquashed Normal policy was one, until it became
``algo.dist=normal``.)
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
from torchrl.modules import TanhNormal

from revolverl.rl import networks, ppo

__all__ = ["clipped_loc_greedy", "log_std_start"]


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

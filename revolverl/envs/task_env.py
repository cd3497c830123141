"""``TaskEnv``: the one TorchRL env of a task, over a pluggable simulator.

The env owns what every task shares: the specs, explicit partial resets (TorchRL's ``_reset``
mask), the time limit, the feature plan and the episode statistics. The simulator behind it
(:data:`revolverl.envs.simulators.SIMULATORS`, named by ``task.simulator``) steps the envs:
gymnasium envs one by one, batched MuJoCo physics, or a native Taxi, Blackjack or CartPole.
Besides the policy ``observation`` the env writes the task's named reward ``features`` (of s, a,
s') and each episode's running statistics: ``episode_fitness`` (the end-goal metric M) and
``episode_original_return`` (final at ``done``). Where the task's reward has penalty terms
(``task.has_penalty``) it also writes ``reward_penalty`` (what ``no_penalty`` adds back) and
``episode_penalty``; elsewhere they would be zeros on every step, and each entry costs on every
step (TorchRL copies and merges it). Each metric the task reports beside M (``task.reported``)
gets its ``episode_<name>``.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from revolverl.envs.features import FeaturePlan
from revolverl.envs.simulators import make_simulator
from revolverl.envs.simulators.base import Simulator
from revolverl.tasks.base import Task

STATS = ("episode_fitness", "episode_original_return", "episode_penalty")


class Transition(NamedTuple):
    """One step (or reset) of every sub-env of a :class:`TaskEnv`, as plain ``[E]`` tensors, no TensorDict.

    Attributes:
        reward: the env's own reward (float32; zeros at a reset).
        terminated: episodes that ended in a terminal state.
        truncated: episodes cut by the time limit or the simulator.
        penalty: the penalty terms inside ``reward`` (float32), what ``no_penalty`` adds back.
        features: the reward features the env computes (float32 or bool).
        stats: the episode statistics after the step (float64; ``episode_fitness`` is M so far).
    """

    reward: torch.Tensor
    terminated: torch.Tensor
    truncated: torch.Tensor
    penalty: torch.Tensor
    features: dict[str, torch.Tensor]
    stats: dict[str, torch.Tensor]


class _Episodes:
    """The running episodes' state, a plain object: an env is an ``nn.Module``, whose ``__setattr__``
    (with TorchRL's over it) cost ~5% of a native Taxi step when the step set attributes on the env."""

    __slots__ = ("cut", "elapsed", "info", "stats")

    def __init__(self, elapsed: torch.Tensor, stats: dict[str, torch.Tensor]):
        self.elapsed, self.stats, self.info = elapsed, stats, {}
        self.cut: torch.Tensor | None = None  # where staggered episodes are truncated early, else the limit


def stagger_cuts(num_envs: int, limit: int, offset: int = 0, period: int | None = None) -> torch.Tensor:
    """The steps each sub-env's first episode runs when the starts are staggered: ``limit - phase``, int64 ``[E]``.

    Sub-env ``i`` has phase ``((offset + i) % period) * limit // period`` (``period`` defaults to
    ``num_envs``), so ``period`` sub-envs that start together end their first episodes evenly spread
    over one time limit, and stay out of phase. Sub-env 0 (phase 0) runs a whole episode.

    Examples:
        >>> stagger_cuts(4, 1000).tolist(), stagger_cuts(4, 1000, period=2).tolist()
        ([1000, 750, 500, 250], [1000, 500, 1000, 500])
    """
    period = num_envs if period is None else period
    if period < 1:
        raise ValueError(f"stagger period={period}: need at least 1")
    phase = (torch.arange(num_envs) + offset) % period * limit // period
    return limit - phase


class TaskEnv(EnvBase):
    """``num_envs`` envs of ``task`` in this process, batch size ``[num_envs]``.

    Args:
        task: the task.
        num_envs: sub-envs stepped together.
        seed: the simulator's seed (gymnasium sub-env ``i`` is seeded with ``seed + i``).
        device: where the outputs are written (and a native simulator's state lives).
        features: the features to write (default: all of the task's); a reward program needs
            only the ones it reads.
        sim: the simulator to step (default: the one ``task.simulator`` names).
        stagger: ``(offset, period)`` to stagger the starts, for training: every full reset cuts the
            episodes it begins at :func:`stagger_cuts` ``(num_envs, limit, offset, period)`` steps
            (truncated there), so the sub-envs' episodes are out of phase. Without it (None, for
            evaluation), all sub-envs reset together and, on a task whose episodes run to the time
            limit (Swimmer, HalfCheetah), end together forever: every batch then holds the same
            stretch of all the episodes (``docs/results/ppo_parity/``).

    Attributes:
        sim: the simulator; its state may be set directly (tests do, to start from given states).

    Examples:
        >>> from revolverl import tasks
        >>> env = TaskEnv(tasks.get("cartpole"), num_envs=3, features=["pole_angle"])
        >>> td = env.rollout(5)
        >>> td["next", "features", "pole_angle"].shape, td["next", "episode_fitness"].dtype
        (torch.Size([3, 5]), torch.float64)
    """

    def __init__(
        self,
        task: Task,
        num_envs: int = 1,
        seed: int = 0,
        device: str | torch.device = "cpu",
        features: list[str] | None = None,
        sim: Simulator | None = None,
        stagger: tuple[int, int] | None = None,
    ):
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs}: need at least 1")
        self.plan = FeaturePlan(task, features)
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.task, self.num_envs = task, num_envs
        self.sim = sim if sim is not None else make_simulator(task, num_envs, seed, self.device)
        if self.sim.device != self.device:
            raise ValueError(f"simulator on {self.sim.device}, env on {self.device}: they must be the same device")
        self.limit = task.max_episode_steps
        self._cuts = None if stagger is None else stagger_cuts(num_envs, self.limit, *stagger).to(self.device)
        zero = torch.zeros(num_envs, dtype=torch.float64, device=self.device)
        self._has_penalty = task.has_penalty
        stats = {k: zero.clone() for k in (STATS if self._has_penalty else STATS[:2])}
        self._reported = {f"episode_{name}": (name, m) for name, m in task.reported.items()}
        stats |= {k: zero.clone() for k in self._reported}
        self._ep = _Episodes(torch.zeros(num_envs, dtype=torch.int64, device=self.device), stats)
        self._make_specs()
        self._metric = task.metric
        # a CPU env checks for finished episodes for free; elsewhere reset with a mask every step (no sync)
        self._sync_free = self.device.type == "cpu"

    def _make_specs(self) -> None:
        e, task = (self.num_envs,), self.task
        if task.obs_categories:  # a state index, read as its one-hot by the networks
            obs = Categorical(task.obs_categories, (*e, 1), dtype=torch.int64)
        else:
            obs = Unbounded((*e, task.obs_dim), dtype=torch.float32)
        schema = task.features
        feats = {
            n: Categorical(2, shape=e, dtype=torch.bool) if schema[n] is bool else Unbounded(e) for n in self.plan.names
        }
        stats = {k: Unbounded((*e, 1), dtype=torch.float64) for k in self._ep.stats}
        if self._has_penalty:
            stats["reward_penalty"] = Unbounded((*e, 1), dtype=torch.float32)
        self.observation_spec = Composite(observation=obs, features=Composite(feats, shape=e), **stats, shape=e)
        self.reward_spec = Unbounded((*e, 1), dtype=torch.float32)
        flags = {k: Categorical(2, (*e, 1), dtype=torch.bool) for k in ("done", "terminated", "truncated")}
        self.done_spec = Composite(**flags, shape=e)
        if task.discrete_actions:
            self.action_spec = Categorical(task.discrete_actions, shape=e, dtype=torch.int64)
        else:
            low, high = self.sim.action_bounds()
            shape = (*e, low.shape[0])
            self.action_spec = Bounded(low.expand(shape), high.expand(shape), shape=shape, dtype=torch.float32)
        # continuous actions are clipped to the bounds, as SB3 and gymnasium's ClipAction do for an
        # unsquashed policy (algo.dist=normal); a TanhNormal's actions are inside them already
        self._bounds = None if task.discrete_actions else (low.to(self.device), high.to(self.device))

    @property
    def staggered(self) -> torch.Tensor:
        """The sub-envs whose first episode after a full reset is cut short, bool ``[E]`` (none unstaggered)."""
        if self._cuts is None:
            return torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        return self._cuts < self.limit

    @property
    def elapsed(self) -> torch.Tensor:
        """The steps of each sub-env's running episode, int64 ``[E]`` (the time limit's count)."""
        return self._ep.elapsed

    def _set_seed(self, seed: int | None) -> None:
        self.sim.set_seed(0 if seed is None else int(seed))

    def start(self, mask: torch.Tensor | None = None, **options) -> Transition:
        """New episodes where ``mask`` (bool ``[E]``) is set, everywhere when None, without TensorDicts.

        What ``reset`` does, as plain tensors: the features of the first states (s = s', action 0),
        the statistics set to 0. ``options`` go to the simulator (gymnasium's reset options).

        Examples:
            >>> from revolverl import tasks
            >>> env = TaskEnv(tasks.get("taxi"), num_envs=2, features=["taxi_row"])
            >>> first = env.start()
            >>> first.features["taxi_row"].shape, first.stats["episode_fitness"].tolist()
            (torch.Size([2]), [0.0, 0.0])
        """
        ep = self._ep
        ep.info = self.sim.reset(mask, **options)
        if mask is None:
            ep.elapsed = torch.zeros_like(ep.elapsed)
            ep.stats = {k: torch.zeros_like(v) for k, v in ep.stats.items()}
            ep.cut = self._cuts
        else:
            if ep.cut is not None:  # a new episode runs to the limit
                ep.cut = ep.cut.masked_fill(mask, self.limit)
            ep.elapsed = ep.elapsed.masked_fill(mask, 0)
            ep.stats = {k: v.masked_fill(mask, 0.0) for k, v in ep.stats.items()}
        n, dev = self.num_envs, self.device
        zero, no = torch.zeros(n, device=dev), torch.zeros(n, dtype=torch.bool, device=dev)
        act = torch.zeros(self.action_spec.shape, dtype=self.action_spec.dtype, device=dev)  # features read action 0
        return Transition(zero, no, no, zero, self._features(None, act), {**ep.stats})

    def advance(self, action: torch.Tensor) -> Transition:
        """One step of every sub-env, without TensorDicts: what ``step`` computes, as plain tensors.

        The time limit, the simulator's step, the reward features and the episode statistics;
        finished sub-envs are not reset (:meth:`start` them). Continuous actions are clipped to the
        action bounds first: the simulator and the reward features see the clipped action.

        Examples:
            >>> from revolverl import tasks
            >>> env = TaskEnv(tasks.get("taxi"), num_envs=2, features=["action_pickup"])
            >>> _ = env.start()
            >>> t = env.advance(torch.tensor([4, 0]))  # pickup where there is no passenger: -10
            >>> t.reward.tolist(), t.features["action_pickup"].tolist()
            ([-10.0, -1.0], [True, False])
        """
        ep = self._ep
        if self._bounds is not None:
            action = action.clamp(*self._bounds)
        prev = self.sim.decoded() if self.plan.needs_prev else None
        ep.elapsed = elapsed = ep.elapsed + 1
        step = self.sim.step(action, elapsed)
        ep.info = step.info
        # gymnasium's TimeLimit: truncated once the limit is reached, terminated or not
        truncated = elapsed >= (self.limit if ep.cut is None else ep.cut)
        if step.truncated is not None:
            truncated = truncated | step.truncated
        st = ep.stats
        # the .to is a no-op for every simulator here (float64 already)
        st["episode_fitness"] = self._metric.update(st["episode_fitness"], step.metric_term.to(torch.float64), elapsed)
        reward = step.reward  # float32 [E] on the env's device, as every simulator gives it
        st["episode_original_return"] = st["episode_original_return"] + reward
        if self._has_penalty:
            st["episode_penalty"] = st["episode_penalty"] + step.penalty
        for key, (name, metric) in self._reported.items():
            if step.reported is None or name not in step.reported:
                raise ValueError(f"the {type(self.sim).__name__} simulator of env {self.task.name!r} computes no "
                                 f"term of its reported metric {name!r}; simulators that do: GymSim")  # fmt: skip
            st[key] = metric.update(st[key], step.reported[name], elapsed)
        feats = self._features(prev, action)
        return Transition(reward, step.terminated, truncated, step.penalty, feats, {**st})

    def _features(self, prev, action: torch.Tensor) -> dict[str, torch.Tensor]:
        cur = self.sim.decoded() if self.plan.needs_obs or (prev is None and self.plan.needs_prev) else None
        return self.plan(cur, cur if prev is None else prev, action, self._ep.info)  # at a reset, s = s'

    def _output(self, t: Transition, done: torch.Tensor, reward: bool) -> TensorDict:
        e, dev = self.batch_size, self.device
        out = {
            "observation": self.sim.observation(),
            "features": TensorDict._new_unsafe(t.features, batch_size=e, device=dev),
            **{k: v.unsqueeze(-1) for k, v in t.stats.items()},
            "done": done.unsqueeze(-1),
            "terminated": t.terminated.unsqueeze(-1),
            "truncated": t.truncated.unsqueeze(-1),
        }
        if self._has_penalty:
            out["reward_penalty"] = t.penalty.unsqueeze(-1)
        if reward:
            out["reward"] = t.reward.unsqueeze(-1)
        # every entry is made here, [E, ...] on the env's device (the simulator's, checked at init): skip
        # TensorDict's per-entry validation (~30 us a step each), as TorchRL's own GymLikeEnv does
        return TensorDict._new_unsafe(out, batch_size=e, device=dev)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict:
            mask = tensordict.get("_reset").reshape(self.num_envs).to(self.device)
        t = self.start(mask, **kwargs)  # kwargs: gymnasium's reset options (the wrapper's)
        return self._output(t, t.terminated, reward=False)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        t = self.advance(tensordict.get("action").to(self.device))
        return self._output(t, t.terminated | t.truncated, reward=True)

    def step_and_reset(self, action: torch.Tensor) -> tuple[TensorDict, torch.Tensor]:
        """The lean step (the population's): :meth:`_step` of all sub-envs, then :meth:`_reset` of the
        finished ones, without TorchRL's per-step wrapping (~3 ms a step on CPU).

        Returns:
            The step's output (as ``next`` of a TorchRL step, before any reset) and the observations
            to act on next (the first of a new episode where one ended).
        """
        out = self._step(TensorDict({"action": action}, batch_size=self.batch_size, device=self.device))
        done = out.get("done").reshape(self.num_envs)
        obs = out.get("observation")
        if not self._sync_free or bool(done.any()):
            mask = TensorDict({"_reset": done.unsqueeze(-1)}, batch_size=self.batch_size, device=self.device)
            first = self._reset(mask)
            obs = torch.where(done.reshape(-1, *[1] * (obs.ndim - 1)), first.get("observation"), obs)
        return out, obs

    def close(self, *, raise_if_closed: bool = True) -> None:
        self.sim.close()
        super().close(raise_if_closed=raise_if_closed)

"""Population PPO: K independent learners, one (program, seed) each, trained together in one process.

A single PPO run on a small MLP spends most of its time in Python overhead (module
calls, TensorDict traffic, one optimiser step per minibatch), not arithmetic. Here K
learners share that overhead: their networks and update are the PPO core's
(:mod:`revolverl.rl.core`, of which a single run is K = 1); one batched env of ``K * num_envs`` sub-envs is stepped
once per step, learner ``k`` acting on (and rewarded by its own program on) the slice
``[k * num_envs, (k + 1) * num_envs)``. The initial weights are those of single runs
(made by ``make_actor_critic`` after seeding with the learner's seed).

What is not per learner: the randomness (one torch stream for all actions and
permutations, one env seed for all sub-envs), so a learner's run is a run of the same
distribution as a single one, not the same bits. A population of one is a single run, bit for
bit: its stream goes on from the learner's initialisation, as :class:`~revolverl.rl.PPOLearner`'s.

Successive halving trains a prefix of the budget (:func:`train_population_until`) and
goes on later from each learner's checkpoint, in whatever population its survivors form.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from revolverl.envs.make import env_class, parse_reward
from revolverl.envs.transforms import RewardSpec
from revolverl.gp.program import RewardProgram
from revolverl.rl.core import PPOCore
from revolverl.rl.networks import ActorCritic, BatchedActorCritic, make_actor_critic
from revolverl.rl.ppo import PPOConfig
from revolverl.rl.record import TrainResult, episode_returns, record_population
from revolverl.tasks.base import Task, aggregate

__all__ = ["BatchedActorCritic", "PopulationEnv", "init_learners", "train_population", "train_population_until"]


def _reward_spec(program: RewardSpec | str | RewardProgram, task: Task) -> RewardSpec:
    spec = parse_reward(program, task)
    if spec.program is not None:
        unknown = set(spec.program.features) - set(task.features)
        if unknown:
            raise ValueError(f"the reward program uses features {sorted(unknown)} that env {task.name!r} lacks")
    return spec


class PopulationEnv:
    """The shared env: the task's batched env stepped through its ``_step``/``_reset``, without TorchRL's wrapping.

    ``EnvBase.step_and_maybe_reset`` with the episode transforms costs ~3 ms a step on CPU, four
    times the simulator's own step; this keeps what the transforms compute (M as
    :class:`~revolverl.envs.transforms.EpisodeFitness`, the original return as ``EpisodeStat``, with
    :func:`~revolverl.tasks.base.aggregate`) on plain tensors, and resets finished sub-envs in place.

    Args:
        task: the task (:func:`~revolverl.envs.make.env_class` picks the env).
        num_envs: all sub-envs (K learners times ``cfg.num_envs``).
        seed: the env seed.
        device: where the tensors live.
        features: the reward features to write (those the programs read).
    """

    def __init__(self, task: Task, num_envs: int, seed: int, device: str | torch.device, features: list[str]):
        self.base = env_class(task)(task, num_envs=num_envs, seed=seed, device=device, features=features)
        self.n, self.device, self.metric = num_envs, self.base.device, task.metric
        self.action_spec = self.base.action_spec
        # a CPU env checks for finished episodes for free; elsewhere reset with a mask every step (no sync)
        self._sync_free = self.device.type == "cpu"

    def reset(self) -> torch.Tensor:
        """Reset every sub-env; returns the observations ``[n, D]``."""
        zero = torch.zeros(self.n, dtype=torch.float64, device=self.device)
        self.fitness, self.original, self.count = zero, zero.clone(), zero.clone()
        return self.base._reset(None).get("observation")

    def step(self, action: torch.Tensor) -> dict[str, torch.Tensor]:
        """One step of all sub-envs; finished ones are reset, their next first observation in ``obs``.

        Returns:
            ``next_obs`` (the step's, before any reset), ``obs`` (to act on next), ``reward`` and
            ``penalty`` (float32 ``[n]``), ``done``, ``terminated`` (bool ``[n]``), ``fitness`` and
            ``original_return`` (float64 ``[n]``, final at ``done``) and ``features`` (a TensorDict).
        """
        out = self.base._step(TensorDict({"action": action}, batch_size=[self.n], device=self.device))
        done = out.get("done").reshape(self.n)
        m = self.metric
        value = out.get("metric_term").reshape(self.n).to(torch.float64) * m.scale
        self.count = self.count + 1
        self.fitness = aggregate(m.mode, self.fitness, value, self.count)
        reward = out.get("reward").reshape(self.n).to(torch.float32)
        self.original = self.original + reward.to(torch.float64)
        step = {
            "next_obs": out.get("observation"),
            "reward": reward,
            "penalty": out.get("reward_penalty").reshape(self.n),
            "done": done,
            "terminated": out.get("terminated").reshape(self.n),
            "fitness": self.fitness,
            "original_return": self.original,
            "features": out.get("features", None),
        }
        obs = step["next_obs"]
        if not self._sync_free or bool(done.any()):
            first = self.base._reset(
                TensorDict({"_reset": done.unsqueeze(-1)}, batch_size=[self.n], device=self.device)
            )
            obs = torch.where(done.unsqueeze(-1), first.get("observation"), obs)
            self.fitness, self.original, self.count = (
                x.masked_fill(done, 0.0) for x in (self.fitness, self.original, self.count)
            )
        step["obs"] = obs
        return step

    def close(self) -> None:
        self.base.close()


def _combined_seed(seeds: list[int]) -> int:
    return int(np.random.SeedSequence([s % 2**32 for s in seeds]).generate_state(1)[0])


def init_learners(task: Task, action_spec, cfg: PPOConfig, seeds: list[int]) -> list[ActorCritic]:
    """One actor-critic per seed, with the initial weights of a single :func:`~revolverl.rl.ppo.train` run.

    Args:
        action_spec: one learner's action spec (``num_envs`` sub-envs), as its single-run env has.
    """
    acs = []
    for s in seeds:  # as PPOLearner: seed torch, then make_actor_critic (building the env draws nothing)
        torch.manual_seed(s)
        acs.append(
            make_actor_critic(
                task.obs_dim,
                action_spec,
                task.discrete_actions,
                cfg.hidden,
                cfg.activation,
                cfg.normalize_obs,
                task.obs_categories,
            )
        )
    return acs


def train_population(
    task: Task, programs: list[RewardSpec | str | RewardProgram], cfg: PPOConfig, seeds: list[int]
) -> list[TrainResult]:
    """Train K = ``len(programs)`` PPO learners together, learner ``k`` on ``programs[k]`` with ``seeds[k]``.

    Each result is what :func:`revolverl.rl.ppo.train` gives for one learner (frames, training
    episodes, curve, ``model`` a CPU :class:`ActorCritic`), so :func:`revolverl.fitness.score_seed`
    scores it as a single run. ``wall_time`` is the population's time divided by K.

    Args:
        task: the task (native or gymnasium-backed).
        programs: the K rewards (``original``, ``no_penalty``, ``expr:...``, specs or programs).
        cfg: PPO settings of every learner (``num_envs`` sub-envs each; ``num_workers`` must be 1;
            ``loss`` is not read: the update is always the fused loss's math).
        seeds: the K seeds: learner ``k``'s initial weights are those of a single run with ``seeds[k]``.

    Raises:
        ValueError: ``programs`` and ``seeds`` differ in length or are empty, a bad reward, or
            ``cfg.num_workers > 1``.
    """
    return _train(task, programs, cfg, seeds, None, None)[0]


def train_population_until(
    task: Task,
    programs: list[RewardSpec | str | RewardProgram],
    cfg: PPOConfig,
    seeds: list[int],
    frames: int,
    resume: list[dict[str, Any]] | None = None,
) -> tuple[list[TrainResult], list[dict[str, Any]]]:
    """:func:`train_population` until ``frames`` of ``cfg.frames`` per learner; also each learner's checkpoint.

    As :func:`revolverl.fitness.run_seed_until` for a single run: the learning-rate schedule is
    the full budget's, and going on from the checkpoints (``resume``) gives the updates of a full
    run; the envs restart, so episodes running at a checkpoint are lost. A learner's checkpoint
    does not depend on the others of its population: survivors go on in any grouping.

    Args:
        frames: train until this many frames per learner (rounded up to whole batches, at most
            ``cfg.frames``).
        resume: one checkpoint per learner from an earlier call (same task and settings, the
            learner's own program and seed), all at the same iteration; None: from scratch.

    Raises:
        ValueError: as :func:`train_population`, or ``resume`` of another length or mixed iterations.
    """
    return _train(task, programs, cfg, seeds, frames, resume)


def _train(
    task: Task,
    programs: list[RewardSpec | str | RewardProgram],
    cfg: PPOConfig,
    seeds: list[int],
    until: int | None,
    resume: list[dict[str, Any]] | None,
) -> tuple[list[TrainResult], list[dict[str, Any]]]:
    t0 = time.perf_counter()
    if not programs or len(programs) != len(seeds):
        raise ValueError(f"need as many programs as seeds (>0); got {len(programs)} programs, {len(seeds)} seeds")
    if cfg.num_workers != 1:
        raise ValueError(f"algo.num_workers={cfg.num_workers}: the population trainer steps one process")
    start = _resume_iteration(resume, len(programs))
    if cfg.threads > 0:
        torch.set_num_threads(cfg.threads)
    specs = [_reward_spec(p, task) for p in programs]
    k, e, dev = len(specs), cfg.num_envs, torch.device(cfg.device)
    used = sorted({f for s in specs if s.program is not None for f in s.program.used_features})
    # a resumed population restarts its envs and draws on from a stream of its own
    stream = _combined_seed(seeds) if start == 0 else _combined_seed([*seeds, start])
    env = PopulationEnv(task, k * e, seeds[0] if start == 0 else stream % 2**31, dev, used)
    acs = init_learners(task, env.action_spec[:e], cfg, seeds)
    for ac, ck in zip(acs, resume or [], strict=False):
        ac.load_state_dict(ck["model"])
    net = BatchedActorCritic(acs, dev)
    steps, iterations = cfg.frames_per_batch // e, math.ceil(cfg.frames / cfg.frames_per_batch)
    core = PPOCore(net, cfg)
    if resume:
        core.load_moments([ck["optim"] for ck in resume])
    if k > 1 or start > 0:  # one learner from scratch goes on from its initialisation, as a single run
        torch.manual_seed(stream)
    results = (
        [TrainResult(**copy.deepcopy(ck["result"])) for ck in resume] if resume else [TrainResult() for _ in specs]
    )
    stop = iterations if until is None else min(iterations, math.ceil(until / cfg.frames_per_batch))
    running = torch.zeros(k, e, dtype=torch.float64, device=dev)  # program return of each sub-env's episode
    obs = env.reset()
    for it in range(start, stop):
        batch, obs = _rollout(env, net, obs, k, steps, used)
        # each learner's reward, from its own program on its own slice (one call per learner per batch)
        rewards = []
        for j, spec in enumerate(specs):
            r = batch["reward"][j]
            if spec.kind == "no_penalty":
                r = r + batch["penalty"][j]
            elif spec.kind == "program":
                vals = {n: batch["features"][n][j] for n in spec.program.used_features}
                r = spec.program(vals, batch_shape=(e, steps)).to(dev, torch.float32)
            rewards.append(r)
        reward, done = torch.stack(rewards), batch["done"]  # [K, E, T]
        ret, running = episode_returns(reward, done, running)
        record_population(results, done, batch["fitness"], batch["original_return"], ret)
        core.learn(it / iterations, batch["obs"], batch["action"], batch["log_prob"], batch["next_obs"], reward, done,
                   batch["terminated"])  # fmt: skip
    env.close()
    wall = (time.perf_counter() - t0) / k
    checkpoints = []
    for j, res in enumerate(results):
        res.model = net.write_into(j, acs[j])
        res.wall_time += wall
        if until is not None:
            checkpoints.append({"model": copy.deepcopy(res.model.state_dict()), "optim": core.moments(j),
                                "iteration": max(start, stop), "result": res.state()})  # fmt: skip
    return results, checkpoints


def _resume_iteration(resume: list[dict[str, Any]] | None, k: int) -> int:
    """The iteration all ``resume`` checkpoints stand at (0 without any)."""
    if resume is None:
        return 0
    if len(resume) != k:
        raise ValueError(f"resume has {len(resume)} checkpoints for {k} learners; need one per learner")
    its = sorted({int(ck["iteration"]) for ck in resume})
    if len(its) != 1:
        raise ValueError(f"resume checkpoints stand at iterations {its}; a population goes on from one")
    return its[0]


@torch.no_grad()
def _rollout(
    env: PopulationEnv, net: BatchedActorCritic, obs: torch.Tensor, k: int, steps: int, features: list[str]
) -> tuple[dict, torch.Tensor]:
    """``steps`` steps of all sub-envs; returns the batch as ``[K, E, T, ...]`` tensors and the next observations."""
    e = env.n // k
    keys = ("next_obs", "reward", "penalty", "done", "terminated", "fitness", "original_return")
    rec: dict[str, list[torch.Tensor]] = {n: [] for n in ("obs", "action", "log_prob", *keys)}
    feats: dict[str, list[torch.Tensor]] = {n: [] for n in features}
    for _ in range(steps):
        dist = net.dist(net.norm(obs.reshape(k, e, -1)))
        action = dist.sample()
        rec["obs"].append(obs)
        rec["action"].append(action.reshape(env.n, *action.shape[2:]))
        rec["log_prob"].append(dist.log_prob(action).reshape(env.n))
        out = env.step(rec["action"][-1])
        for key in keys:
            rec[key].append(out[key])
        for n in features:
            feats[n].append(out["features"].get(n))
        obs = out["obs"]

    def stacked(xs: list[torch.Tensor]) -> torch.Tensor:  # [T, K*E, ...] -> [K, E, T, ...] (a collector's layout)
        return torch.stack(xs).reshape(steps, k, e, *xs[0].shape[1:]).movedim(0, 2)

    batch = {key: stacked(v) for key, v in rec.items()}
    batch["features"] = {n: stacked(v) for n, v in feats.items()}
    return batch, obs

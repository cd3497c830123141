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

from revolverl.envs.make import parse_reward
from revolverl.envs.task_env import TaskEnv
from revolverl.envs.transforms import RewardSpec, check_reward, rewards
from revolverl.gp.program import RewardProgram
from revolverl.rl.core import PPOCore
from revolverl.rl.networks import ActorCritic, BatchedActorCritic, make_actor_critic
from revolverl.rl.ppo import PPOConfig
from revolverl.rl.record import EPISODE_KEYS, TrainResult, episode_returns, record_population
from revolverl.runtime import progress
from revolverl.tasks.base import Task

__all__ = ["init_learners", "train_population", "train_population_until"]


def _reward_spec(program: RewardSpec | str | RewardProgram, task: Task) -> RewardSpec:
    spec = parse_reward(program, task)
    check_reward(spec, task)
    return spec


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
                cfg.dist,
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
        cfg: PPO settings of every learner (``num_envs`` sub-envs each; ``num_workers`` must be 1).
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
    stagger = (0, e) if cfg.stagger_starts else None  # each learner's e sub-envs, as a single run's
    env = TaskEnv(task, k * e, seeds[0] if start == 0 else stream % 2**31, dev, used, stagger=stagger)
    acs = init_learners(task, env.action_spec[:e], cfg, seeds)
    for ac, ck in zip(acs, resume or [], strict=False):
        ac.load_state_dict(ck["model"])
    net = BatchedActorCritic(acs, dev)
    steps, iterations = cfg.frames_per_batch // e, math.ceil(cfg.frames / cfg.frames_per_batch)
    core = PPOCore(net, cfg)
    if resume:
        core.load_moments([ck["optim"] for ck in resume])
        core.load_return_stats([ck.get("returns") for ck in resume])
    if k > 1 or start > 0:  # one learner from scratch goes on from its initialisation, as a single run
        torch.manual_seed(stream)
    results = (
        [TrainResult(**copy.deepcopy(ck["result"])) for ck in resume] if resume else [TrainResult() for _ in specs]
    )
    stop = iterations if until is None else min(iterations, math.ceil(until / cfg.frames_per_batch))
    running = torch.zeros(k, e, dtype=torch.float64, device=dev)  # program return of each sub-env's episode
    obs = env.reset().get("observation")
    for j, res in enumerate(results):  # the first episodes the reset cut short are not recorded
        res.skip = env.staggered[j * e : (j + 1) * e].cpu().numpy()
    for it in range(start, stop):
        batch, obs = _rollout(env, core, obs, k, steps, used)
        # each learner's reward, from its own program on its own slice (one call per learner per batch)
        reward = rewards(specs, batch["reward"], batch.get("penalty"), batch["features"])  # [K, E, T]
        done = batch["done"]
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
                                "returns": core.return_stats(j), "iteration": max(start, stop),
                                "result": res.state()})  # fmt: skip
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
    env: TaskEnv, core: PPOCore, obs: torch.Tensor, k: int, steps: int, features: list[str]
) -> tuple[dict, torch.Tensor]:
    """``steps`` lean steps of all sub-envs; the batch as ``[K, E, T, ...]`` tensors, and the next observations."""
    n = env.num_envs
    e = n // k
    keys = {"reward": "reward", "done": "done", "terminated": "terminated"}
    keys.update({name: EPISODE_KEYS[name] for name in ("fitness", "original_return")})  # the return: episode_returns
    if env.task.has_penalty:
        keys["penalty"] = "reward_penalty"
    rec: dict[str, list[torch.Tensor]] = {m: [] for m in ("obs", "action", "log_prob", "next_obs", *keys)}
    feats: dict[str, list[torch.Tensor]] = {f: [] for f in features}
    for _ in range(steps):
        action, log_prob = core.act(obs.reshape(k, e, -1))
        rec["obs"].append(obs)
        rec["action"].append(action.reshape(n, *action.shape[2:]))
        rec["log_prob"].append(log_prob.reshape(n))
        out, next_obs = env.step_and_reset(rec["action"][-1])
        rec["next_obs"].append(out.get("observation"))
        for mine, theirs in keys.items():
            rec[mine].append(out.get(theirs).reshape(n))
        out_feats = out.get("features")
        for f in features:
            feats[f].append(out_feats.get(f))
        obs = next_obs
        progress.report(n)  # each step's frames: a run waiting on this job sees them (runtime.progress) before
        # the first update's compilation, which on a big population takes longer than its first rollout

    def stacked(xs: list[torch.Tensor]) -> torch.Tensor:  # [T, K*E, ...] -> [K, E, T, ...] (a collector's layout)
        return torch.stack(xs).reshape(steps, k, e, *xs[0].shape[1:]).movedim(0, 2)

    batch = {key: stacked(v) for key, v in rec.items()}
    batch["features"] = {f: stacked(v) for f, v in feats.items()}
    return batch, obs

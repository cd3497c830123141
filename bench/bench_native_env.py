"""Steps per second of the native batched Taxi env against gymnasium's Taxi-v4.

The peer is a plain loop stepping gymnasium Taxi-v4 envs (with the task's
200-step time limit) with random actions, resetting each one when it ends.
Ours steps 4,096 Taxi envs as one batch, measured two ways:

* the TorchRL env path: ``TaskEnv.step_and_maybe_reset`` with random
  actions, as a collector drives it: the output TensorDict, the observation
  (the state index, which the policy reads as its one-hot) and TorchRL's
  partial-reset merge included;
* the raw simulator: ``TaxiSim.transition`` plus the time limit and the resets of
  the envs that ended, no observation and no TensorDict.

One torch thread (the peer is single-threaded); best of ``--repeats``
interleaved rounds. Prints both speed-ups last.

    python bench/bench_native_env.py [--batch 4096] [--steps 100] [--peer-steps 20000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from revolverl import tasks
from revolverl.envs import TaskEnv


def peer(steps: int, num_envs: int) -> float:
    """Steps/s of gymnasium Taxi-v4 envs stepped one by one in a loop (random actions, reset on done)."""
    task = tasks.get("taxi", native=False)
    envs = [task.make_gym_env() for _ in range(num_envs)]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    actions = np.random.default_rng(0).integers(0, 6, size=(steps // num_envs, num_envs)).tolist()
    t0 = time.perf_counter()
    for row in actions:
        for env, a in zip(envs, row, strict=True):
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
    return len(actions) * num_envs / (time.perf_counter() - t0)


def env_path(env: TaskEnv, steps: int) -> float:
    """Steps/s through TorchRL's ``step_and_maybe_reset`` on the native env."""
    n = env.num_envs
    actions = torch.randint(0, 6, (steps, n), generator=torch.Generator().manual_seed(0))
    td = env.reset()
    t0 = time.perf_counter()
    for a in actions:
        td["action"] = a
        _, td = env.step_and_maybe_reset(td)
    return steps * n / (time.perf_counter() - t0)


def raw_sim(env: TaskEnv, steps: int) -> float:
    """Steps/s of the simulator alone: transitions, the 200-step limit and partial resets."""
    sim, n, limit = env.sim, env.num_envs, env.task.max_episode_steps
    actions = torch.randint(0, 6, (steps, n), generator=torch.Generator().manual_seed(0))
    sim.reset()
    elapsed = torch.zeros(n, dtype=torch.int64)
    t0 = time.perf_counter()
    for a in actions:
        _, terminated = sim.transition(a)
        elapsed += 1
        done = terminated | (elapsed >= limit)
        sim.reset(done)
        elapsed.masked_fill_(done, 0)
    return steps * n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=4096, help="native envs stepped together")
    ap.add_argument("--steps", type=int, default=100, help="batched steps per native measurement")
    ap.add_argument("--peer-steps", type=int, default=20_000, help="gymnasium steps per peer measurement")
    ap.add_argument("--peer-envs", type=int, default=16, help="gymnasium envs the peer loop cycles through")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(1)
    env = TaskEnv(tasks.get("taxi"), num_envs=args.batch, seed=0, features=[])
    env_path(env, 5), raw_sim(env, 5)  # warm-up
    best = {"peer": 0.0, "env": 0.0, "sim": 0.0}
    for _ in range(args.repeats):  # interleaved: a slow phase of the machine hits all three alike
        best["peer"] = max(best["peer"], peer(args.peer_steps, args.peer_envs))
        best["env"] = max(best["env"], env_path(env, args.steps))
        best["sim"] = max(best["sim"], raw_sim(env, args.steps))
    n = args.batch
    print(f"gymnasium Taxi-v4, {args.peer_envs} envs stepped in a loop:       {best['peer']:>12,.0f} steps/s")
    print(f"native, TorchRL step_and_maybe_reset, batch {n}: {best['env']:>12,.0f} steps/s"
          f" ({n / best['env'] * 1e3:.2f} ms per batched step)")  # fmt: skip
    print(f"native, raw TaxiSim step + resets, batch {n}:    {best['sim']:>12,.0f} steps/s"
          f" ({n / best['sim'] * 1e3:.3f} ms per batched step)")  # fmt: skip
    print(f"speed-up, TorchRL env path (index obs, TensorDict, reset merge): {best['env'] / best['peer']:.1f}x")
    print(f"speed-up, raw simulator (transitions, time limit, resets):        {best['sim'] / best['peer']:.1f}x")


if __name__ == "__main__":
    main()

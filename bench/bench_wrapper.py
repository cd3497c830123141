"""``EvolvedRewardWrapper.step`` against the raw gymnasium env it wraps, one env, in the same run.

Each task's gymnasium env (``task.make_gym_env()``: the registered wrappers and time limit) is
stepped with the same random actions, resetting where an episode ends, once raw and once inside
the wrapper with a reward program over a few of the task's features (the previous state's where the
task has them). One torch thread; the best of ``--repeats`` interleaved rounds of ``--steps`` steps.
Prints the microseconds per step of both and their ratio (targets: Taxi <= 2x, Hopper <= 1.2x).

    python bench/bench_wrapper.py [--tasks taxi,hopper] [--steps 3000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch

from revolverl import tasks
from revolverl.envs.wrapper import EvolvedRewardWrapper
from revolverl.gp import RewardProgram

PROGRAMS = {
    "taxi": "if_float(passenger_in_taxi, sub(taxi_row, prev_taxi_row), -1.0)",
    "hopper": "add(x_velocity, mul(ctrl_cost, -1.0))",
    "cartpole": "if_float(action_left, pole_angle, 0.5)",
}
TARGETS = {"taxi": 2.0, "hopper": 1.2}


def per_step(env: gym.Env, actions: list) -> float:
    """Microseconds per ``env.step`` over ``actions``, with a reset (not timed) where an episode ends."""
    env.reset(seed=0)
    clock, spent = time.perf_counter, 0.0
    for a in actions:
        t0 = clock()
        _, _, terminated, truncated, _ = env.step(a)
        spent += clock() - t0
        if terminated or truncated:
            env.reset()
    return spent / len(actions) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="taxi,hopper", help=f"comma-separated, of {sorted(PROGRAMS)}")
    ap.add_argument("--steps", type=int, default=3000, help="steps per timed round")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved rounds (the best is kept)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    for name in args.tasks.split(","):
        task = tasks.get(name)
        raw = task.make_gym_env()
        wrapped = EvolvedRewardWrapper(
            task.make_gym_env(), RewardProgram.from_string(PROGRAMS[name], task.features), task
        )
        raw.action_space.seed(0)
        actions = [raw.action_space.sample() for _ in range(args.steps)]
        per_step(raw, actions[:200]), per_step(wrapped, actions[:200])  # warm-up: the program's kernel, caches
        best = {"raw": np.inf, "wrapped": np.inf}
        for _ in range(args.repeats):  # interleaved: a slow phase of the machine hits both alike
            best["raw"] = min(best["raw"], per_step(raw, actions))
            best["wrapped"] = min(best["wrapped"], per_step(wrapped, actions))
        ratio = best["wrapped"] / best["raw"]
        target = f" (target <= {TARGETS[name]}x)" if name in TARGETS else ""
        print(f"{task.env_id}: raw {best['raw']:7.1f} us per step, wrapped {best['wrapped']:7.1f} us, "
              f"ratio {ratio:.2f}x{target}")  # fmt: skip


if __name__ == "__main__":
    main()

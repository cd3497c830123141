"""Cost of the evolved reward on a batched MuJoCo env: the reward transform against the env step.

Steps Hopper-v5 as one TorchRL env of ``--batch`` sub-envs with random actions,
(a) with the original reward (the env writes no reward features, the transform
copies the reward) and (b) with an evolved reward program (the env writes the
features the program reads; the transform evaluates it on the batch), and
prints the time per batched step of both and the overhead of (b) over (a) last
(target: at most 5%).

    python bench/bench_transform.py [--batch 64] [--steps 300] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import torch

from revolverl import tasks
from revolverl.envs import make_env

# a 21-node program over Hopper's features, like those evolve finds
PROGRAM = (
    "expr:if_float(is_healthy, add(mul(x_velocity, 1.25), sub(mul(-0.1, ctrl_cost), div(rooty, add(rootz, 2.0)))),"
    " mul(-1.0, add(ctrl_0, ctrl_1)))"
)


def time_steps(env, steps: int) -> float:
    td = env.reset()
    spec = env.action_spec
    for _ in range(10):  # warm-up: compile, caches
        td = env.step_and_maybe_reset(td.set("action", spec.rand()))[1]
    t0 = time.perf_counter()
    for _ in range(steps):
        td = env.step_and_maybe_reset(td.set("action", spec.rand()))[1]
    return (time.perf_counter() - t0) / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    torch.set_num_threads(1)
    task = tasks.get("hopper")
    envs = {"original": make_env(task, "original", num_envs=args.batch), "program": make_env(task, PROGRAM, args.batch)}
    best = {k: float("inf") for k in envs}
    for _ in range(args.repeats):  # interleaved, best of each: the least disturbed measurement
        for k, env in envs.items():
            best[k] = min(best[k], time_steps(env, args.steps))
    for env in envs.values():
        env.close()
    program = envs["program"].transform[0].reward.program
    print(f"Hopper-v5, batch {args.batch}, {args.steps} steps, best of {args.repeats}, one thread")
    print(f"program ({len(program.tree)} nodes, reads {len(program.used_features)} features): {program.to_infix()}")
    print(f"step with the original reward: {best['original'] * 1e3:8.3f} ms")
    print(f"step with the evolved reward:  {best['program'] * 1e3:8.3f} ms")
    print(f"reward-transform overhead: {100 * (best['program'] / best['original'] - 1):.2f}% of step time")


if __name__ == "__main__":
    main()

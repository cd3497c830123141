"""The population's lean env step against TorchRL's own stepping of the same env, per batched step.

The population trainer steps one task env of K x E sub-envs (``TaskEnv``). Two ways to step it:

* lean: ``TaskEnv.step_and_reset`` (the env's ``_step``, then ``_reset`` of the finished
  sub-envs), the rewards computed once per batch by ``EvolvedReward``'s function;
* TorchRL: ``step_and_maybe_reset`` of the ``TransformedEnv`` with the ``EvolvedReward``
  transform over K programs (spec checks, the ``next`` TensorDict, the partial-reset merge,
  the transform's per-step reward).

Random actions, one torch thread, best of ``--repeats`` interleaved rounds. Prints the
cost of each per batched step and the ratio last.

    python bench/bench_env_step.py [--task hopper] [--k 16] [--num-envs 16] [--steps 200]
"""

from __future__ import annotations

import argparse
import time

import torch


def main() -> None:
    from torchrl.envs import TransformedEnv

    from revolverl import tasks
    from revolverl.envs import EvolvedReward, TaskEnv, parse_reward

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="hopper")
    ap.add_argument("--k", type=int, default=16, help="learners (programs)")
    ap.add_argument("--num-envs", type=int, default=16, help="sub-envs per learner")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(1)
    task = tasks.get(args.task)
    feature = next(f for f, t in task.features.items() if t is float)
    specs = [parse_reward(f"expr:mul({feature}, {k + 1}.0)", task) for k in range(args.k)]
    n = args.k * args.num_envs
    lean_env = TaskEnv(task, n, seed=0, features=[feature])
    torchrl_env = TransformedEnv(TaskEnv(task, n, seed=0, features=[feature]), EvolvedReward(specs, task))
    actions = [lean_env.action_spec.rand() for _ in range(args.steps)]

    def lean() -> float:
        lean_env.reset()
        t0 = time.perf_counter()
        for a in actions:
            lean_env.step_and_reset(a)
        return (time.perf_counter() - t0) / args.steps

    def torchrl() -> float:
        td = torchrl_env.reset()
        t0 = time.perf_counter()
        for a in actions:
            td.set("action", a)
            _, td = torchrl_env.step_and_maybe_reset(td)
        return (time.perf_counter() - t0) / args.steps

    best = {"lean": float("inf"), "torchrl": float("inf")}
    for _ in range(args.repeats):
        best["lean"] = min(best["lean"], lean())
        best["torchrl"] = min(best["torchrl"], torchrl())
    print(f"{args.task}: {args.k} programs x {args.num_envs} sub-envs = {n}, simulator {task.simulator!r}")
    print(f"lean step (TaskEnv.step_and_reset):           {best['lean'] * 1e3:7.2f} ms per batched step")
    print(f"TorchRL step_and_maybe_reset + EvolvedReward:  {best['torchrl'] * 1e3:7.2f} ms per batched step")
    print(f"ratio (TorchRL / lean): {best['torchrl'] / best['lean']:.2f}x")
    lean_env.close()
    torchrl_env.close()


if __name__ == "__main__":
    main()

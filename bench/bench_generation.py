"""One Taxi generation: population jobs on the native env against per-program runs on gymnasium envs.

A generation of ``--programs`` random reward programs (the GP's half-and-half trees over
Taxi's features, seed 0), each trained on ``--seeds`` seeds for ``--frames`` frames with
the project's Taxi PPO settings (``conf/algo_env/ppo_taxi.yaml``: 64 envs, lr 1e-3) and
scored by F_train + F_post, through the evaluator:

* peer: ``evaluator.batch=1`` (one training per job, the paper's way) on gymnasium Taxi-v4
  (``native=False``), the ``processes`` backend with ``--workers`` workers;
* ours: ``evaluator.batch=<programs x seeds>`` over the same workers (one population job
  per worker) on the native batched Taxi env, on ``--device`` (``algo.device``; the peer stays
  on the CPU, where per-program gymnasium runs belong).

Prints both wall times and the speed-up last (the issue's target: at least 20x at 16
programs x 2 seeds x 200k frames, which takes the peer about an hour on 2 cores; smaller
``--frames`` give a quicker estimate).

    python bench/bench_generation.py [--programs 16] [--seeds 2] [--frames 200000] [--workers 2] [--device cuda]
"""

from __future__ import annotations

import argparse
import math
import random
import time

from revolverl import tasks
from revolverl.evaluation import EvalSpec, Evaluator
from revolverl.gp import make_pset, make_toolbox
from revolverl.gp.operators import GPConfig
from revolverl.gp.program import RewardProgram

TAXI_PPO = {"name": "ppo", "num_envs": 64, "frames_per_batch": 2048, "minibatch_size": 256, "epochs": 4,
            "lr": 1e-3, "entropy_coeff": 0.01, "eval_episodes": 10}  # fmt: skip


def programs(n: int) -> list[RewardProgram]:
    """``n`` distinct random programs, as the GP's half-and-half initial population draws them (seed 0)."""
    features = tasks.get("taxi").features
    toolbox = make_toolbox(make_pset(features), GPConfig())
    random.seed(0)
    out: dict[str, RewardProgram] = {}
    while len(out) < n:
        p = RewardProgram(toolbox.individual(), features)
        out.setdefault(p.key, p)
    return list(out.values())


def generation(
    progs: list[RewardProgram], native: bool, batch: int, args: argparse.Namespace, device: str = "cpu"
) -> tuple[float, list]:
    algo = {**TAXI_PPO, "frames": args.frames, "device": device}
    spec = EvalSpec(task="taxi", task_options={"native": native}, algo=algo, seeds=list(range(args.seeds)))
    evaluator = Evaluator(spec, "processes", workers=args.workers, batch=batch)
    t0 = time.perf_counter()
    try:
        results = evaluator.evaluate(progs)
    finally:
        evaluator.close()
    return time.perf_counter() - t0, results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--programs", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--frames", type=int, default=200_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--device", default="cpu", help="algo.device of the population jobs (e.g. cuda)")
    args = ap.parse_args()
    progs = programs(args.programs)
    learners = len(progs) * args.seeds
    batch = math.ceil(learners / args.workers)  # one population job per worker
    print(f"taxi: {len(progs)} programs x {args.seeds} seeds x {args.frames} frames, {args.workers} workers, "
          f"population jobs on {args.device}")  # fmt: skip
    peer, peer_results = generation(progs, native=False, batch=1, args=args)
    failed = sum(r.error is not None for r in peer_results)
    print(f"per-program runs, gymnasium Taxi-v4: {peer:8.1f} s  (failed: {failed})")
    ours, our_results = generation(progs, native=True, batch=batch, args=args, device=args.device)
    failed = sum(r.error is not None for r in our_results)
    print(f"population jobs (batch {batch}), native, {args.device}:  {ours:8.1f} s  (failed: {failed})")
    best = max(r.fitness for r in our_results), max(r.fitness for r in peer_results)
    print(f"best fitness: population {best[0]:.2f}, per-program {best[1]:.2f}")
    print(f"speed-up (per-program / population wall time): {peer / ours:.2f}x  (target >= 20x)")


if __name__ == "__main__":
    main()

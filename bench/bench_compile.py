"""Per-sample speed of a compiled reward program against DEAP's ``gp.compile``.

For random trees over a mixed float/bool schema, evaluates a batch of 4,096
samples (a) with ``RewardProgram`` (one vectorised pass per batch: the Numba register
machine, the CPU default, and for information the torch-ops path) and
(b) with the Python function DEAP's ``gp.compile`` builds, called sample by
sample (the peer). Prints both per-sample times and the speed-up last.

    python bench/bench_compile.py [--trees 50] [--batch 4096]
"""

from __future__ import annotations

import argparse
import random
import time

import numpy as np
import torch
from deap import gp

from revolverl.gp import RewardProgram, make_pset, make_toolbox
from revolverl.gp.operators import GPConfig

FEATURES = {"x_velocity": float, "ctrl_0": float, "ctrl_1": float, "z_torso": float, "is_healthy": bool}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", type=int, default=50)
    ap.add_argument("--batch", type=int, default=4096)
    ap.add_argument("--peer-samples", type=int, default=1024, help="samples the scalar peer evaluates per tree")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    torch.set_num_threads(1)
    random.seed(0)
    pset = make_pset(FEATURES)
    tb = make_toolbox(pset, GPConfig(min_height=2, max_height=6))
    trees = [tb.individual() for _ in range(args.trees)]
    rng = np.random.default_rng(0)
    # float32 features, as TorchRL rollouts carry them
    raw = {
        k: (rng.random(args.batch) < 0.5 if t is bool else rng.normal(size=args.batch).astype(np.float32))
        for k, t in FEATURES.items()
    }
    batch = {k: torch.as_tensor(v) for k, v in raw.items()}
    programs = [RewardProgram(t, FEATURES) for t in trees]
    for p in programs:  # compile once, as in training
        p(batch)

    def run_ours(backend: str = "auto") -> float:
        t0 = time.perf_counter()
        for p in programs:
            p(batch, backend=backend)
        return (time.perf_counter() - t0) / (len(programs) * args.batch)

    names = list(FEATURES)
    columns = [raw[k][: args.peer_samples].tolist() for k in names]
    rows = list(zip(*columns, strict=True))
    peer_fns = [gp.compile(tree, pset) for tree in trees]

    def run_peer() -> float:
        t0 = time.perf_counter()
        for fn in peer_fns:
            for row in rows:
                fn(*row)
        return (time.perf_counter() - t0) / (len(trees) * len(rows))

    # interleaved repeats, best of each: the least disturbed measurement of both
    ours, ours_torch, peer = float("inf"), float("inf"), float("inf")
    for p in programs:
        p(batch, backend="torch")
    for _ in range(args.repeats):
        ours = min(ours, run_ours())
        ours_torch = min(ours_torch, run_ours("torch"))
        peer = min(peer, run_peer())

    sizes = [len(t) for t in trees]
    print(
        f"trees: {len(trees)} (mean size {np.mean(sizes):.1f} nodes), batch {args.batch}, "
        f"one thread, best of {args.repeats}"
    )
    print(f"DEAP gp.compile, sample by sample: {peer * 1e9:10.1f} ns/sample")
    print(f"RewardProgram, torch ops (eager):  {ours_torch * 1e9:10.1f} ns/sample  ({peer / ours_torch:.1f}x)")
    print(f"RewardProgram, CPU default (Numba): {ours * 1e9:9.1f} ns/sample")
    print(f"speed-up (peer / ours): {peer / ours:.1f}x")


if __name__ == "__main__":
    main()

"""Successive halving against full evaluation on a quick Taxi evolve: compute used, final best fitness.

For each GP seed, two evolve runs of the same GP (population, generations, seed) on Taxi
with the native env and PPO, by default the README's main job (`gp.pop=24
gp.generations=6`, 200k frames, population jobs of ``evaluator.batch=12``):
``gp.fidelity.kind=full`` (the paper: every new program trains ``algo.frames``) and
``gp.fidelity.kind=halving`` (eta 4 and 2 rungs, the config default: every new program trains
1/4 of the budget, the best quarter go on, resumed, to the full budget; Taxi with 64 envs
finishes no episode in its first 12,800 frames, so a lowest rung of 1/9 is too short for
it). Compute is the environment frames of all trainings (the
logbook's ``frames``, which counts every frame once, resumed trainings included); the
final best fitness is the best F_total of the last generation (a program dropped at a
lower rung scores at most the lowest of those that went on, so the best is a
full-budget figure, or ties one).

    python bench/bench_halving.py [--seeds 0 1 2 3] [--pop 24] [--generations 6] [--frames 200000]
                                  [--batch 12] [--workers 2] [--eta 4] [--rungs 2]

One GP seed is one search: the two runs' searches part after generation 0 (different
scores steer the GP to different programs), so the verdict is over seeds. Prints each
seed's pair, then the mean final best fitness of both (the target: halving's equal or
better) and, last, the compute ratio (all halving frames / all full frames; the target
is <= 0.5).
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def evolve(out: Path, fidelity: str, args: argparse.Namespace, seed: int) -> dict:
    """Run recipes/evolve.py; return its frames, final best fitness, wall time and the best's fidelity."""
    cmd = [sys.executable, str(ROOT / "recipes/evolve.py"), "env=taxi", "experiment=quick", f"gp.pop={args.pop}",
           f"gp.generations={args.generations}", f"algo.frames={args.frames}", f"gp.fidelity.kind={fidelity}",
           f"gp.fidelity.eta={args.eta}", f"gp.fidelity.rungs={args.rungs}", f"evaluator.batch={args.batch}",
           f"seed={seed}", f"evaluator.workers={args.workers}", "compare_original=false", "logger.mode=disabled",
           f"hydra.run.dir={out}"]  # fmt: skip
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    with (out / "logbook.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    best = json.loads((out / "hall_of_fame.json").read_text())["programs"][0]
    with (out / "evaluations.jsonl").open() as fh:  # the best's last (full-budget) evaluation
        record = [r for r in map(json.loads, fh) if r["key"] == best["key"]][-1]
    f_post = sum(s["F_post"] for s in record["seeds"]) / len(record["seeds"])
    return {"frames": int(float(rows[-1]["frames"])), "best": float(rows[-1]["best"]), "wall": wall,
            "best_fidelity": best["fidelity"], "expression": best["expression"], "f_post": f_post,
            "per_gen": [round(float(r["best"]), 2) for r in rows]}  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3], help="GP seeds (evolve's seed=)")
    p.add_argument("--pop", type=int, default=24)
    p.add_argument("--generations", type=int, default=6)
    p.add_argument("--frames", type=int, default=200_000)
    p.add_argument("--batch", type=int, default=12, help="evaluator.batch (1: one training per job)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--eta", type=int, default=4, help="gp.fidelity.eta")
    p.add_argument("--rungs", type=int, default=2, help="gp.fidelity.rungs")
    args = p.parse_args()
    runs: dict[str, list[dict]] = {"full": [], "halving": []}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            for fidelity, out in runs.items():
                r = evolve(Path(tmp) / f"{fidelity}{seed}", fidelity, args, seed)
                out.append(r)
                print(f"seed {seed} {fidelity:<7}: {r['frames']:>11,} frames  best {r['best']:8.2f}  "
                      f"(F_post {r['f_post']:.1f})  per generation {r['per_gen']}  {r['wall']:.0f} s  "
                      f"(best: {r['expression']}, fidelity {r['best_fidelity']})", flush=True)  # fmt: skip
    full, half = (statistics.mean(r["best"] for r in runs[k]) for k in ("full", "halving"))
    wins = sum(h["best"] >= f["best"] for h, f in zip(runs["halving"], runs["full"], strict=True))
    delivers = {k: sum(r["f_post"] > 0 for r in v) for k, v in runs.items()}
    print(f"best program's F_post > 0 (Taxi: it delivers): halving on {delivers['halving']}, full on "
          f"{delivers['full']} of {len(args.seeds)} seeds")  # fmt: skip
    verdict = "equal or better" if half >= full else "lower"
    print(f"final best fitness, mean of {len(args.seeds)} GP seeds: halving {half:.2f} vs full {full:.2f} "
          f"({verdict}; halving equal or better on {wins} of {len(args.seeds)} seeds)")  # fmt: skip
    frames = {k: sum(r["frames"] for r in v) for k, v in runs.items()}
    per_seed = ", ".join(f"{h['frames'] / f['frames']:.3f}" for h, f in zip(runs["halving"], runs["full"], strict=True))
    print(f"compute ratio (halving / full frames): {frames['halving'] / frames['full']:.3f}x  "
          f"(per seed {per_seed}; target <= 0.5x)")  # fmt: skip


if __name__ == "__main__":
    main()

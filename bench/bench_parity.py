"""PPO parity: our PPO against Stable-Baselines3's PPO on a task's original reward, scored the same way.

Each (variant, seed) trains one policy on the task's original reward for ``--frames`` frames, then
scores it with RevolveRL's own evaluation (:func:`revolverl.rl.evaluate`: the task env, the env seeds
:func:`revolverl.evaluation.seeds.post_seed`, the task's end-goal metric M; for the MuJoCo forward
tasks the distance forward, m). SB3's trained policy is evaluated through the same function, by an
adapter that acts with ``model.predict``: both learners' F_post come from one piece of code.

Per run: F_post (greedy, ``--episodes`` episodes), F_post with sampled actions, F_train (mean M of the
episodes finished in training), the learning curve, the final policy std; for a tanh-squashed policy
also F_post with the action ``clip(loc)`` (the deterministic action of an unsquashed Normal, as SB3's)
in place of ``tanh(loc)``. Records go to ``<out>/runs/<variant>/seed<seed>.json`` (a finished one is
skipped, so a killed run resumes); ``<out>/summary.json`` and ``<out>/summary.md`` hold the table:
per seed, mean, and the seed-level test against ``sb3`` (an exact two-sided permutation test of
the difference of the per-seed F_post means, unpaired: :func:`revolverl.analysis.stats.seed_permutation_test`).

Variants (``--variants``, comma-separated; ``--list`` prints them):

* ``sb3``: SB3's ``PPO("MlpPolicy", env)`` with its defaults (1 env, n_steps 2048, minibatch 64, 10
  epochs, lr 3e-4 constant, gamma 0.99, lambda 0.95, clip 0.2, no observation normalisation, an
  unsquashed Normal, log-std 0, clipped actions, greedy = the clipped mean), trained on the task's
  gymnasium env through :func:`revolverl.rl.sb3.gym_env` (its reward is the env's own); evaluated through
  :class:`revolverl.rl.sb3.SB3Policy`.
* ``ours``: ``PPOConfig()``'s defaults at the record's commit (``settings`` of each record); the others
  change settings of it, named.
* ``*normal*``: ``algo.dist=normal``: an unsquashed Normal policy, its actions clipped to the bounds by
  the env (stored unclipped, as SB3 and CleanRL do), the greedy action its mean. Records made before it
  was a library option (``settings.dist``: ``normal (experiment)``) patched the same computation in;
  the option equals that patch bit for bit (Hopper, 6,144 frames, ``docs/results/ppo_parity/README.md``).
* ``*tanh*``: ``algo.dist=tanh_normal``; ``*anneal*``/``*no_anneal*``: ``algo.anneal_lr`` on/off.
* ``*logstd<v>*``: EXPERIMENT: the policy's log-std starts at ``v`` (ours: 0).
* ``ours_in_phase``: all training sub-envs start together (``stagger_starts=False``, the learner before
  the fix; the Swimmer diagnosis in ``docs/results/ppo_parity/README.md`` called it ``ours``, and the
  fix's experiment, now the default, ``ours_desync``).

    python bench/bench_parity.py --task swimmer --frames 50000 --seeds 700-704 \
        --variants sb3,ours,ours_1env --out docs/results/ppo_parity/swimmer_50k
    python bench/bench_parity.py --out docs/results/ppo_parity/swimmer_50k --summary   # the table only

One training at a time, one torch thread; run it under ``nice`` on a shared machine.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from _parity_experiments import clipped_loc_greedy, log_std_start  # bench/ is the script's folder

from revolverl.analysis.stats import seed_permutation_test

# one variant: PPOConfig overrides (``algo``) and an experiment's patch (``log_std``). _OLD: the learner's
# defaults before issue 34 changed them, the screens' and the first tables' ``ours``; each screen variant
# changes settings of it, named explicitly, so that a name keeps its meaning when the defaults move
_OLD = {"dist": "tanh_normal", "anneal_lr": True, "normalize_obs": True}
VARIANTS: dict[str, dict[str, Any]] = {
    "sb3": {"learner": "sb3"},
    "ours": {},
    "ours_tanh_anneal": {"algo": _OLD},
    "ours_1env": {"algo": {**_OLD, "num_envs": 1}},
    "ours_2env": {"algo": {**_OLD, "num_envs": 2}},
    "ours_4env": {"algo": {**_OLD, "num_envs": 4}},
    "ours_8env": {"algo": {**_OLD, "num_envs": 8}},
    "ours_no_norm": {"algo": {**_OLD, "normalize_obs": False}},
    "ours_no_anneal": {"algo": {**_OLD, "anneal_lr": False}},
    "ours_normal": {"algo": {**_OLD, "dist": "normal"}},
    "ours_logstd-0.5": {"algo": _OLD, "log_std": -0.5},
    "ours_logstd0.5": {"algo": _OLD, "log_std": 0.5},
    "ours_normal_1env": {"algo": {**_OLD, "dist": "normal", "num_envs": 1}},
    "ours_normal_no_norm_no_anneal": {"algo": {"dist": "normal", "normalize_obs": False, "anneal_lr": False}},
    "ours_normal_no_anneal": {"algo": {"dist": "normal", "anneal_lr": False, "normalize_obs": True}},
    "ours_in_phase": {"algo": {**_OLD, "stagger_starts": False}},
    "ours_1env_no_norm": {"algo": {**_OLD, "num_envs": 1, "normalize_obs": False}},
    "ours_sb3like": {"algo": {"dist": "normal", "num_envs": 1, "normalize_obs": False, "anneal_lr": False}},
}


@dataclass
class Record:
    """One training's outcome (``runs/<variant>/seed<seed>.json``)."""

    variant: str
    seed: int
    task: str
    frames: int
    F_post: float
    F_post_sampled: float
    F_train: float
    F_post_clip: float | None = None  # tanh-squashed policies: the greedy action clip(loc)
    final_std: list[float] | None = None
    wall_time: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict)
    post_fitness: list[float] = field(default_factory=list)
    post_fitness_sampled: list[float] = field(default_factory=list)
    post_fitness_clip: list[float] | None = None
    curve: list[list[float]] = field(default_factory=list)  # [frames, mean M of the episodes that ended]


# --------------------------------------------------------------------------------------------- learners


def source() -> dict[str, str]:
    """Where ``revolverl`` was imported from, and its commit (``PARITY_COMMIT``: a snapshot's, e.g. from
    ``git archive``, put first on ``PYTHONPATH`` so that a tree others edit cannot change a run)."""
    import revolverl

    return {"revolverl": str(Path(revolverl.__file__).parent), "commit": os.environ.get("PARITY_COMMIT", "")}


def train_ours(task_name: str, variant: dict[str, Any], seed: int, frames: int, episodes: int) -> Record:
    """Our PPO (``PPOConfig`` defaults with the variant's overrides and patches), scored by RevolveRL."""
    from revolverl import tasks
    from revolverl.evaluation.scoring import score_seed, train_learner
    from revolverl.evaluation.seeds import post_seed
    from revolverl.rl import PPOConfig, evaluate

    task = tasks.get(task_name)
    # eager, as every committed result (algo.compile changes the floats by ~1e-7, so a seed's whole run)
    cfg = PPOConfig(frames=frames, eval_episodes=episodes, **{"compile": False, **variant.get("algo", {})})
    normal = cfg.dist == "normal"
    with contextlib.ExitStack() as stack:
        if "log_std" in variant:
            stack.enter_context(log_std_start(float(variant["log_std"])))
        t0 = time.perf_counter()
        # run_seed's two steps (the same calls), so that an experiment can patch the training alone
        trained = train_learner(task, "original", cfg, seed=seed)
        record = score_seed(task, "original", cfg, seed, trained, "total", t0)  # F_post: greedy, as every result
        wall = time.perf_counter() - t0
        sampled = evaluate(task, "original", trained.model, episodes, seed=post_seed(seed), deterministic=False)
        clip = None
        if not normal and not task.discrete_actions:
            with clipped_loc_greedy():
                clip = evaluate(task, "original", trained.model, episodes, seed=post_seed(seed))["fitness"]
    scale = None if task.discrete_actions else trained.model.policy_body[1].state_independent_scale
    std = None if scale is None else scale.detach().exp().tolist()
    return Record(
        variant="", seed=seed, task=task_name, frames=record.frames, F_post=record.F_post,
        F_post_sampled=float(np.mean(sampled["fitness"])), F_train=record.F_train,
        F_post_clip=None if clip is None else float(np.mean(clip)), final_std=std, wall_time=wall,
        settings={**{k: v for k, v in vars(cfg).items() if k != "hidden"}, "hidden": list(cfg.hidden),
                  "log_std_init": float(variant.get("log_std", 0.0)),
                  **source()},
        post_fitness=[float(x) for x in record.episodes["fitness"]],
        post_fitness_sampled=[float(x) for x in sampled["fitness"]], post_fitness_clip=clip,
        curve=[[float(row[0]), float(row[1])] for row in record.curve],
    )  # fmt: skip


def train_sb3(task_name: str, seed: int, frames: int, episodes: int, threads: int = 1) -> Record:
    """SB3's PPO with its defaults on the task's original reward, scored by RevolveRL's evaluation."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from revolverl import tasks
    from revolverl.evaluation.seeds import post_seed
    from revolverl.rl import evaluate
    from revolverl.rl.sb3 import SB3Policy, gym_env

    torch.set_num_threads(threads)
    task = tasks.get(task_name)
    ended: list[tuple[int, float]] = []

    class Episodes(BaseCallback):  # F_train and the curve: M of every training episode, as ours records it
        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
                if done:
                    ended.append((self.num_timesteps, float(info["episode_fitness"])))
            return True

    t0 = time.perf_counter()
    model = PPO("MlpPolicy", gym_env(task, "original"), seed=seed, device="cpu", verbose=0)
    model.learn(total_timesteps=frames, callback=Episodes())
    wall = time.perf_counter() - t0
    policy = SB3Policy(model)
    greedy = evaluate(task, "original", policy, episodes, seed=post_seed(seed))["fitness"]
    sampled = evaluate(task, "original", policy, episodes, seed=post_seed(seed), deterministic=False)["fitness"]
    batch = model.n_steps * model.n_envs  # the curve's rows per rollout, as ours: mean M of the episodes ended in it
    curve = []
    for i in range(math.ceil(model.num_timesteps / batch)):
        got = [m for f, m in ended if i * batch < f <= (i + 1) * batch]
        curve.append([float(min((i + 1) * batch, model.num_timesteps)), float(np.mean(got)) if got else math.nan])
    std = model.policy.log_std.detach().exp().tolist() if hasattr(model.policy, "log_std") else None
    return Record(
        variant="sb3", seed=seed, task=task_name, frames=int(model.num_timesteps), F_post=float(np.mean(greedy)),
        F_post_sampled=float(np.mean(sampled)), F_train=float(np.mean([m for _, m in ended])) if ended else math.nan,
        final_std=std, wall_time=wall,
        settings={"learner": "stable_baselines3.PPO defaults", "n_envs": model.n_envs, "n_steps": model.n_steps,
                  "batch_size": model.batch_size, "n_epochs": model.n_epochs, "learning_rate": 3e-4,
                  "gamma": model.gamma, "gae_lambda": model.gae_lambda, "ent_coef": model.ent_coef,
                  "vf_coef": model.vf_coef, "max_grad_norm": model.max_grad_norm, "threads": threads, **source()},
        post_fitness=[float(x) for x in greedy], post_fitness_sampled=[float(x) for x in sampled], curve=curve,
    )  # fmt: skip


# --------------------------------------------------------------------------------------------- the table


def load_runs(out: Path) -> dict[str, list[dict[str, Any]]]:
    """Every record under ``out/runs``, by variant, in seed order."""
    runs: dict[str, list[dict[str, Any]]] = {}
    for path in sorted((out / "runs").glob("*/seed*.json")):
        rec = json.loads(path.read_text())
        runs.setdefault(rec["variant"], []).append(rec)
    for recs in runs.values():
        recs.sort(key=lambda r: r["seed"])
    return runs


def _fmt(x: float | None) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f}"


def summarize(out: Path, reference: str = "sb3", baseline: str = "ours") -> dict[str, Any]:
    """``summary.json`` and ``summary.md``: per variant its per-seed F_post, mean and p against ``reference``
    (and against ``baseline``: what a variant changes in our default learner)."""
    runs = load_runs(out)
    ref = [r["F_post"] for r in runs.get(reference, [])]
    base = [r["F_post"] for r in runs.get(baseline, [])]
    rows = {}

    def p(post: list[float], other: list[float]) -> float:
        return seed_permutation_test(post, other).pvalue

    for name in sorted(runs, key=lambda n: (n != reference, list(VARIANTS).index(n) if n in VARIANTS else 99, n)):
        recs = runs[name]
        post = [r["F_post"] for r in recs]

        def mean(key: str, recs=recs) -> float | None:
            vals = [r[key] for r in recs if r.get(key) is not None]
            return float(np.mean(vals)) if vals else None

        rows[name] = {
            "seeds": [r["seed"] for r in recs], "F_post": post, "F_post_mean": float(np.mean(post)),
            "F_post_sd": float(np.std(post, ddof=1)) if len(post) > 1 else math.nan,
            "p_vs_" + reference: p(post, ref) if ref and name != reference else None,
            "p_vs_" + baseline: p(post, base) if base and name not in (reference, baseline) else None,
            "F_post_sampled_mean": mean("F_post_sampled"), "F_post_clip_mean": mean("F_post_clip"),
            "F_post_clip": [r.get("F_post_clip") for r in recs], "F_train_mean": mean("F_train"),
            "final_std_mean": float(np.mean([np.mean(r["final_std"]) for r in recs if r.get("final_std")]))
            if any(r.get("final_std") for r in recs) else None,
            "wall_time_mean": mean("wall_time"),
        }  # fmt: skip
    task = next(iter(runs.values()))[0]["task"] if runs else ""
    frames = next(iter(runs.values()))[0]["frames"] if runs else 0
    summary = {"task": task, "frames": frames, "reference": reference, "variants": rows}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    lines = [
        f"# PPO parity: {task}, {frames} frames, original reward",
        "",
        "F_post: mean end-goal metric over the greedy evaluation episodes of each seed (RevolveRL's",
        f"`evaluate`, the same code for both learners). p: exact two-sided permutation test of the per-seed F_post "
        f"means against `{reference}` (and `{baseline}`), unpaired. Sampled: the same episodes with sampled actions; "
        "clip(loc): a tanh-squashed policy's greedy action taken as clip(loc) instead of tanh(loc). Written by "
        "`bench/bench_parity.py`.",
        "",
        f"| variant | F_post per seed | mean | sd | p vs {reference} | p vs {baseline} | sampled | clip(loc) | F_train "
        "| final std |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in rows.items():
        per_seed = ", ".join(f"{s}: {v:.2f}" for s, v in zip(r["seeds"], r["F_post"], strict=True))
        p, q = r["p_vs_" + reference], r["p_vs_" + baseline]
        lines.append(
            f"| `{name}` | {per_seed} | {r['F_post_mean']:.2f} | {_fmt(r['F_post_sd'])} | "
            f"{'' if p is None else f'{p:.3g}'} | {'' if q is None else f'{q:.3g}'} | "
            f"{_fmt(r['F_post_sampled_mean'])} | {_fmt(r['F_post_clip_mean'])} | "
            f"{_fmt(r['F_train_mean'])} | {_fmt(r['final_std_mean'])} |"
        )
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    return summary


def plot_curves(out: Path, variants: list[str] | None = None) -> Path:
    """``<out>/curves.png``: each variant's training curve (mean M of the episodes ended per batch), mean over seeds."""
    from revolverl.analysis.plots import plot_learning_curves

    runs = load_runs(out)
    curves = {}
    for name in variants or list(runs):
        rows = [np.asarray(r["curve"], dtype=np.float64).reshape(-1, 2) for r in runs.get(name, [])]
        rows = [c[np.isfinite(c[:, 1])] for c in rows]
        if rows and all(len(c) for c in rows):
            curves[name] = [(c[:, 0], c[:, 1]) for c in rows]
    first = next(iter(runs.values()))[0]
    return plot_learning_curves(curves, out / "curves.png", title=f"{first['task']}, original reward",
                                ylabel="F_train: mean M of the episodes ended per batch")  # fmt: skip


def parse_seeds(text: str) -> list[int]:
    """``700-704`` or ``700,702``.

    Examples:
        >>> parse_seeds("700-702"), parse_seeds("1,5")
        ([700, 701, 702], [1, 5])
    """
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def parity_table(root: Path, reference: str = "sb3", ours: str | list[str] = "ours", min_seeds: int = 5) -> Path:
    """``<root>/table.md``: per task folder under ``root`` (its ``summary.json``), each of ``ours`` against SB3.

    The verdict reads the seed-level p (exact permutation test of per-seed F_post, unpaired): ``worse``
    or ``better`` where p < 0.05, else ``not distinguishable``. A task with fewer than ``min_seeds``
    seeds of either learner (a run not finished) gets no verdict, only its seed counts.
    """
    learners = [ours] if isinstance(ours, str) else list(ours)
    rows = []
    for path in sorted(root.glob("*/summary.json")):
        summary = json.loads(path.read_text())
        v = summary["variants"]
        for name in learners:
            if reference not in v or name not in v:
                continue
            a, b = v[name], v[reference]
            head = f"| {summary['task']} | {summary['frames']:,} | `{name}` | {len(b['F_post'])} / {len(a['F_post'])} |"
            if min(len(a["F_post"]), len(b["F_post"])) < min_seeds:
                rows.append(f"{head} not finished: fewer than {min_seeds} seeds | | | | |")
                continue
            p = a[f"p_vs_{reference}"]  # summarize computed it: the seed-level test of these F_post
            diff = a["F_post_mean"] - b["F_post_mean"]
            verdict = "not distinguishable" if p >= 0.05 else ("worse" if diff < 0 else "better")
            means = f"{b['F_post_mean']:.3g} ± {b['F_post_sd']:.2g} | {a['F_post_mean']:.3g} ± {a['F_post_sd']:.2g}"
            rows.append(f"{head} {means} | {diff:+.3g} | {p:.3g} | {verdict} |")
    lines = [
        f"# PPO parity: {', '.join(f'`{n}`' for n in learners)} against `{reference}` on the original reward",
        "",
        "F_post: mean end-goal metric M of 10 greedy episodes per seed (RevolveRL's `evaluate` for both), mean ± sd"
        " over seeds. p: exact two-sided permutation test of the per-seed F_post means (the seed is the unit)."
        " Written by `bench/bench_parity.py --table`.",
        "",
        f"| task | frames | learner | seeds ({reference} / learner) | {reference} | learner | learner - {reference} "
        "| p (seeds) | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        *rows,
    ]
    out = root / "table.md"
    out.write_text("\n".join(lines) + "\n")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="swimmer")
    ap.add_argument("--frames", type=int, default=50_000)
    ap.add_argument("--seeds", default="700-704")
    ap.add_argument("--episodes", type=int, default=10, help="greedy evaluation episodes per seed")
    ap.add_argument("--variants", default="sb3,ours")
    ap.add_argument("--out", type=Path, default=Path("docs/results/ppo_parity/swimmer_50k"))
    ap.add_argument("--summary", action="store_true", help="only rewrite the summary from the records")
    ap.add_argument("--list", action="store_true", help="print the variants and exit")
    ap.add_argument("--plot", default="", help="comma-separated variants for curves.png (default: none drawn)")
    ap.add_argument("--table", type=Path, help="only write <TABLE>/table.md from its task folders' summaries")
    ap.add_argument("--ours", default="ours", help="--table: the comma-separated variants set against sb3")
    args = ap.parse_args()
    if args.table:
        print(parity_table(args.table, ours=[v for v in args.ours.split(",") if v]).read_text())
        return
    if args.list:
        for name, v in VARIANTS.items():
            print(f"{name:32s} {v}")
        return
    torch.set_num_threads(1)
    names = [v for v in args.variants.split(",") if v]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        ap.error(f"unknown variants {unknown}; accepted: {list(VARIANTS)}")
    if not args.summary:
        for seed in parse_seeds(args.seeds):  # seed-major: a stopped run has every variant on the first seeds
            for name in names:
                path = args.out / "runs" / name / f"seed{seed}.json"
                if path.exists():
                    continue
                variant = VARIANTS[name]
                if variant.get("learner") == "sb3":
                    rec = train_sb3(args.task, seed, args.frames, args.episodes)
                else:
                    rec = train_ours(args.task, variant, seed, args.frames, args.episodes)
                rec.variant = name
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(vars(rec), indent=1) + "\n")
                tmp.replace(path)
                scores = f"sampled {rec.F_post_sampled:.3f}, clip {_fmt(rec.F_post_clip)}, F_train {rec.F_train:.3f}"
                print(f"{name} seed {seed}: F_post {rec.F_post:.3f} ({scores}) {rec.wall_time:.0f} s", flush=True)
                summarize(args.out)
    if (args.out / "runs").exists():
        summarize(args.out)
        if args.plot:
            print(f"-> {plot_curves(args.out, [v for v in args.plot.split(',') if v])}")
    print((args.out / "summary.md").read_text() if (args.out / "summary.md").exists() else "no runs yet")


if __name__ == "__main__":
    main()

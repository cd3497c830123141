"""``revolverl.compare``: rewards trained on the same seeds, then the paper's statistics, tables and plots."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from revolverl import baselines
from revolverl.analysis import (
    comparison_row,
    episode_values,
    markdown,
    plot_comparison,
    plot_learning_curves,
    plot_tac,
    plot_violins,
    reward_label,
    summarize,
)
from revolverl.api.config import CompareConfig, load
from revolverl.api.runs import make_backend, make_task, run_dir, save_config, tracker
from revolverl.evaluation import EvalSpec, Evaluator, RunRecord, cache_key, comparison_seeds
from revolverl.evaluation.scoring import Baseline, resolve_reward
from revolverl.rl import algo_dict
from revolverl.runtime import RunLock, atomic_write_text, write_json
from revolverl.tasks import Task

JOURNAL = "runs.jsonl"


@dataclass
class CompareResult:
    """What a comparison gives back (and wrote to ``run_dir``).

    Attributes:
        run_dir: the run directory.
        seeds: the training seeds of every reward.
        summary: per reward, the statistics of :func:`revolverl.analysis.summarize`.
        runs: every training's record (failed ones with their ``error``).
        markdown: the tables of ``comparison.md``.
    """

    run_dir: Path
    seeds: list[int]
    summary: dict[str, dict[str, Any]]
    runs: list[RunRecord] = field(repr=False)
    markdown: str = field(repr=False, default="")


def reward_specs(rewards: list[str], task: Task) -> list[str]:
    """The rewards to compare, checked (and ``file:`` paths made absolute) before any training."""
    if not rewards:
        raise ValueError("rewards=[] is empty: give at least one, e.g. rewards=[original,'expr:-1.0']")
    out = []
    for r in map(str, rewards):
        if r.startswith("file:"):
            r = "file:" + str(Path(r[len("file:") :]).expanduser().resolve())
        resolve_reward(r, task)  # raises a clear ValueError for a bad spec, expression or file
        out.append(r)
    duplicates = sorted({r for r in out if out.count(r) > 1})
    if duplicates:
        raise ValueError(f"rewards lists {duplicates} more than once")
    return out


def compare(
    config: CompareConfig | Mapping[str, Any] | None = None, out: str | Path | None = None, progress: bool = True
) -> CompareResult:
    """Compare rewards on one task (see :func:`revolverl.compare`)."""
    cfg = load(CompareConfig, config)
    task = make_task(cfg.env, cfg.algo)
    rewards = reward_specs(list(cfg.rewards), task)
    out = run_dir(out, cfg.resume, JOURNAL, "compare run")
    settings = dict(cfg.baselines)
    used = [r for r in rewards if isinstance(resolve_reward(r, task), Baseline)]
    for name in used:  # a bad learner or bad settings fail here, before any training
        baselines.check(name, cfg.algo, settings.get(name))
    seeds = comparison_seeds(cfg.seed, cfg.seeds)
    spec = EvalSpec(task=task.name, task_options=dict(cfg.env.options), task_object=task, algo=algo_dict(cfg.algo),
                    seeds=seeds, eval_episodes=cfg.eval_episodes,
                    baselines={n: dict(settings.get(n) or {}) for n in sorted({*settings, *used})},
                    detail=True)  # fmt: skip
    with RunLock(out):  # the evaluator refuses a resumed journal trained with other settings
        return _compare(cfg, task, rewards, spec, out, progress)


def _compare(cfg: CompareConfig, task: Task, rewards: list[str], spec: EvalSpec, out: Path, progress: bool):
    evaluator = Evaluator(spec, make_backend(cfg.evaluator), journal=out / JOURNAL)
    if not cfg.resume:
        save_config(out, cfg)
    track = tracker(cfg.logger, out, cfg, f"compare-{task.name}")

    # ----- train every (reward, seed), journaled as each finishes -----
    kept = sum(cache_key(r, s) in evaluator.cache for r in rewards for s in spec.seeds)  # a resumed run's
    with tqdm(total=len(rewards) * len(spec.seeds), initial=kept, desc=f"compare {task.name}", unit="run",
              disable=not progress) as bar:  # fmt: skip

        def done(result: Any) -> None:
            bar.update(1)
            bar.set_postfix(reward=reward_label(result.key)[:24], F_post=f"{result.F_post:.4g}")

        try:
            results = evaluator.runs(rewards, spec.seeds, on_result=done)
        finally:
            evaluator.close()
    runs = [r.seeds[0] for r in results]
    for r, run in zip(results, runs, strict=True):
        run.reward, run.error = r.key, r.error

    # ----- statistics, tables, plots -----
    summary = summarize(runs, rewards, cfg.threshold, cfg.permutations, cfg.seed)
    write_json(out / "comparison.json", {"env": task.name, "algo": spec.algo, "seeds": spec.seeds,
                                         "reference": rewards[0], "rewards": summary})  # fmt: skip
    text = markdown(summary, task.name, spec.algo["name"], len(spec.seeds), cfg.threshold)
    atomic_write_text(out / "comparison.md", text)
    _plots(out, task, rewards, runs, summary)
    track.summary({f"{s['label']}/F_post": s["F_post"]["mean"] for s in summary.values()})
    track.summary({f"{s['label']}/TAC": s["tac"] for s in summary.values() if math.isfinite(s["tac"])})
    track.finish()
    failed = [r for r in runs if r.error is not None]
    if len(failed) == len(runs):
        raise ValueError(f"every training failed; the first error: {failed[0].error.splitlines()[0]}")
    return CompareResult(out, list(spec.seeds), summary, runs, text)


def _plots(out: Path, task: Task, rewards: list[str], runs: list[RunRecord], summary: dict) -> None:
    labels = {r: reward_label(r) for r in rewards}
    ok = [r for r in runs if r.error is None]
    row, axis = comparison_row(rewards, runs, labels), task.metric.axis
    if row.main:  # the rewards against the original; without either (baselines only), curves on one axis
        plot_comparison({task.name: row}, out / "learning_curves.png", bounds=task.metric.bounds,
                        ylabel=axis("training fitness M"), final_ylabel=axis("F_post"))  # fmt: skip
    elif row.others:
        plot_learning_curves(row.others, out / "learning_curves.png", title=f"{task.name}: training fitness",
                             bounds=task.metric.bounds, ylabel=axis("episodic fitness"))  # fmt: skip
    plot_tac({s["label"]: s["tac"] for s in summary.values()}, out / "tac.png", title=f"{task.name}: TAC per reward")
    costs = episode_values(ok, labels, "penalty")
    if task.has_penalty and any(costs.values()):
        plot_violins({k: v for k, v in costs.items() if v}, out / "control_cost.png",
                     title=f"{task.name}: penalty cost per evaluation episode")  # fmt: skip

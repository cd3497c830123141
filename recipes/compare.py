"""Compare rewards on one task: every reward trains on the same seeds, then the paper's statistics.

    python recipes/compare.py env=taxi "rewards=[original,'expr:-1.0']" seeds=10
    python recipes/compare.py env=hopper "rewards=[original,no_penalty,file:outputs/.../best_reward.json]"
    python recipes/compare.py env=taxi algo=dqn "rewards=[original,'expr:-1.0']"
    python recipes/compare.py env=hopper "rewards=[original,lisr,eorp,relara,rosa,file:<run>/best_reward.json]"

Writes to the run directory: ``runs.jsonl`` (every training as it finishes: curve,
evaluation episodes, error), ``comparison.json`` (per-reward statistics),
``comparison.md`` (the tables, the TAC also in the layout of the paper's Table II)
and the plots ``learning_curves.png``, ``tac.png`` and, for tasks whose original
reward has penalty terms, ``control_cost.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import hydra
from _common import UserError, make_algo, make_backend, make_task, run_cleanly, write_json
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from revolverl import baselines
from revolverl.analysis import plot_learning_curves, plot_tac, plot_violins
from revolverl.runtime.backends import JobFailed
from revolverl.compare import CompareSpec, empty_run, markdown, reward_label, run_reward, summarize, training_curve
from revolverl.envs import parse_reward
from revolverl.runtime.files import atomic_write_text
from revolverl.runtime.journal import append_jsonl, read_jsonl
from revolverl.rl import PPOConfig, algo_config, algo_dict
from revolverl.runtime.tracking import Tracker


def reward_specs(cfg: DictConfig, task) -> list[str]:
    """The rewards to compare, checked (and ``file:`` paths made absolute) before any training."""
    rewards = cfg.rewards
    if isinstance(rewards, str):
        rewards = [rewards]
    rewards = [str(r) for r in rewards]
    if not rewards:
        raise UserError("rewards=[] is empty: give at least one, e.g. rewards=[original,'expr:-1.0']")
    out = []
    for r in rewards:
        if r.startswith("file:"):
            r = "file:" + str(Path(r[len("file:") :]).expanduser().resolve())
        if r not in baselines.BASELINES:
            try:
                parse_reward(r, task)  # raises a clear ValueError for a bad spec, expression or file
            except ValueError as err:
                raise UserError(f"{err}; or a baseline: {list(baselines.BASELINES)}") from None
        out.append(r)
    duplicates = sorted({r for r in out if out.count(r) > 1})
    if duplicates:
        raise UserError(f"rewards lists {duplicates} more than once")
    return out


def _baseline_settings(cfg: DictConfig) -> dict:
    return OmegaConf.to_container(cfg.baselines, resolve=True) if cfg.get("baselines") else {}


def compare_main(cfg: DictConfig) -> None:
    # ----- config -> typed objects -----
    task = make_task(cfg)
    algo = make_algo(cfg, task)
    rewards = reward_specs(cfg, task)
    for key, low in (("seeds", 1), ("eval_episodes", 2), ("permutations", 1)):
        if int(cfg[key]) < low:
            raise UserError(f"{key}={cfg[key]} is invalid: must be an integer >= {low}")
    if not 0.0 < float(cfg.threshold) <= 1.0:
        raise UserError(f"threshold={cfg.threshold} is invalid: must be in (0, 1]")
    out = Path(HydraConfig.get().runtime.output_dir)
    if cfg.resume:
        out = Path(str(cfg.resume)).expanduser()
        if not (out / "runs.jsonl").is_file():
            raise UserError(f"resume={str(cfg.resume)!r} is not a compare run: it has no runs.jsonl")
        before = OmegaConf.load(out / "config.yaml") if (out / "config.yaml").is_file() else None
        if before is not None and (
            before.env.name != task.name
            or algo_config(before.algo) != algo
            or OmegaConf.to_container(before.get("baselines") or {}, resolve=True) != _baseline_settings(cfg)
        ):
            raise UserError(
                f"resume={str(cfg.resume)!r} trained with other env, algo or baselines settings; resume with the same"
            )
    seeds = [int(cfg.seed) + i for i in range(int(cfg.seeds))]
    options = OmegaConf.to_container(cfg.env.options, resolve=True) if cfg.env.get("options") else {}
    settings = _baseline_settings(cfg)
    used = [r for r in rewards if r in baselines.BASELINES]
    if used and not isinstance(algo, PPOConfig):
        raise UserError(f"the baselines {used} train with PPO; run them with algo=ppo")
    for name in used:  # bad settings fail here, before any training
        baselines.config(name, settings.get(name))
    spec = CompareSpec(task.name, options, algo_dict(algo), int(cfg.eval_episodes),
                       {name: settings.get(name) or {} for name in used})  # fmt: skip
    journal = out / "runs.jsonl"
    try:
        runs = [r for r in read_jsonl(journal) if r["reward"] in rewards and r["seed"] in seeds]
    except ValueError as err:
        raise UserError(str(err)) from None
    done = {(r["reward"], r["seed"]) for r in runs}
    calls = [(spec, r, s) for r in rewards for s in seeds if (r, s) not in done]
    if not cfg.resume:
        OmegaConf.save(cfg, out / "config.yaml", resolve=True)
    tracker = Tracker(str(cfg.logger.mode), out, OmegaConf.to_container(cfg, resolve=True),
                      project=str(cfg.logger.project), name=f"compare-{task.name}", group=cfg.logger.group,
                      tags=list(cfg.logger.tags))  # fmt: skip

    # ----- train every (reward, seed), journaled as each finishes -----
    backend = make_backend(cfg)
    try:
        with tqdm(total=len(calls), desc=f"compare {task.name}", unit="run") as bar:
            for i, run in backend.map_unordered(run_reward, calls):
                if isinstance(run, JobFailed):  # the worker died or hung on every attempt
                    run = empty_run(calls[i][1], calls[i][2], run.error)
                append_jsonl(journal, run)
                runs.append(run)
                bar.update(1)
                bar.set_postfix(reward=reward_label(run["reward"])[:24], F_post=f"{run['F_post']:.4g}")
    finally:
        backend.close()

    # ----- statistics, tables, plots -----
    summary = summarize(runs, rewards, float(cfg.threshold), int(cfg.permutations), int(cfg.seed))
    write_json(out / "comparison.json", {"env": task.name, "algo": algo_dict(algo), "seeds": seeds,
                                         "reference": rewards[0], "rewards": summary})  # fmt: skip
    atomic_write_text(out / "comparison.md", markdown(summary, task.name, spec.algo["name"], len(seeds),
                                                      float(cfg.threshold)))  # fmt: skip
    labels = {r: reward_label(r) for r in rewards}
    ok = [r for r in runs if r["error"] is None]
    curves = {labels[r]: [training_curve(x) for x in ok if x["reward"] == r] for r in rewards}
    curves = {k: [c for c in v if c[0].size >= 2] for k, v in curves.items()}
    if any(curves.values()):
        plot_learning_curves({k: v for k, v in curves.items() if v}, out / "learning_curves.png",
                             title=f"{task.name}: training fitness")  # fmt: skip
    plot_tac({s["label"]: s["tac"] for s in summary.values()}, out / "tac.png", title=f"{task.name}: TAC per reward")
    costs = {labels[r]: [c for x in ok if x["reward"] == r for c in x["episodes"]["penalty"]] for r in rewards}
    if task.has_penalty and any(costs.values()):
        plot_violins({k: v for k, v in costs.items() if v}, out / "control_cost.png",
                     title=f"{task.name}: penalty cost per evaluation episode")  # fmt: skip
    tracker.summary({f"{s['label']}/F_post": s["F_post"]["mean"] for s in summary.values()})
    tracker.summary({f"{s['label']}/TAC": s["tac"] for s in summary.values() if math.isfinite(s["tac"])})
    tracker.finish()
    print((out / "comparison.md").read_text())
    print(f"-> {out}")
    failed = [r for r in runs if r["error"] is not None]
    if len(failed) == len(runs):
        raise UserError(f"every training failed; the first error: {failed[0]['error'].splitlines()[0]}")


@hydra.main(version_base=None, config_path="../conf", config_name="compare")
def main(cfg: DictConfig) -> None:
    run_cleanly(lambda: compare_main(cfg))


if __name__ == "__main__":
    main()

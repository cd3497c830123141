"""Evolve reward programs for a task by genetic programming, scored by the end goal.

    python recipes/evolve.py env=taxi experiment=quick
    python recipes/evolve.py env=ant gp.pop=50
    python recipes/evolve.py -m env=taxi,blackjack seed=0,1
    python recipes/evolve.py env=taxi resume=outputs/evolve/taxi/<run>

Writes to the run directory: ``evaluations.jsonl`` (every training result, as
it finishes), ``checkpoint.json`` (after every generation), ``logbook.csv``,
``best_reward.json``, ``hall_of_fame.json`` and ``summary.md``. With
``compare_original=true`` (set by ``experiment=quick``) the task's original reward
then trains with the same settings and seeds, and ``summary.md`` and
``original_reward.json`` put its fitness beside the best program's.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import hydra
from _common import UserError, make_algo, make_backend, make_task, run_cleanly, write_csv, write_json
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from revolverl.evaluate import EvalSpec, Evaluator, Fidelity
from revolverl.fitness import combine, run_seed
from revolverl.gp.evolution import Evolution, EvolutionConfig
from revolverl.gp.operators import GPConfig
from revolverl.gp.program import RewardProgram
from revolverl.runtime.files import atomic_write_text
from revolverl.rl import PPOConfig, algo_dict
from revolverl.runtime.tracking import Tracker

SHAPE_KEYS = ("min_height", "max_height", "mut_min_height", "mut_max_height", "max_tree_height", "const_range")


def make_gp(cfg: DictConfig) -> tuple[EvolutionConfig, Fidelity]:
    gp = OmegaConf.to_container(cfg.gp, resolve=True)
    fidelity = Fidelity(gp.pop("fidelity", "full"), int(gp.pop("halving_eta", 4)), int(gp.pop("halving_rungs", 2)))
    shape = {k: gp.pop(k) for k in SHAPE_KEYS if k in gp}
    if "const_range" in shape:
        shape["const_range"] = tuple(shape["const_range"])
    unknown = sorted(set(gp) - set(EvolutionConfig.__dataclass_fields__))
    if unknown:
        raise UserError(
            f"unknown gp keys {unknown}; accepted: {sorted([*EvolutionConfig.__dataclass_fields__, *SHAPE_KEYS])}"
        )
    return EvolutionConfig(**gp, shape=GPConfig(**shape)), fidelity


def original_reference(task, algo, spec: EvalSpec) -> dict:
    """The original reward trained with the search's settings and seeds: its mean fitness components."""
    runs = [run_seed(task, "original", algo, seed, mode=spec.mode)[0] for seed in spec.seeds]
    out = {k: sum(getattr(r, k) for r in runs) / len(runs) for k in ("F_total", "F_train", "F_post")}
    post = [m for r in runs for m in r.post_fitness]
    return out | {"post_episodes": len(post), "post_episodes_scoring": sum(m > 0 for m in post)}


def reference_lines(best: RewardProgram, result, reference: dict) -> list[str]:
    """``summary.md``'s comparison of the best program with the original reward (means over seeds)."""

    def mean(key: str) -> float:
        return sum(s[key] for s in result.seeds) / len(result.seeds)

    rows = [("best evolved", mean("F_total"), mean("F_train"), mean("F_post"), f"`{best.to_infix()}`")]
    rows.append(("original reward", reference["F_total"], reference["F_train"], reference["F_post"], "the task's own"))
    lines = ["", "## Against the original reward (same PPO settings and seeds)", ""]
    lines += ["| reward | F_total | F_train | F_post | |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {name} | {a:.4g} | {b:.4g} | {c:.4g} | {d} |" for name, a, b, c, d in rows]
    n, k = reference["post_episodes"], reference["post_episodes_scoring"]
    lines += ["", f"The original reward's policy scored M > 0 in {k} of {n} evaluation episodes."]
    return lines


def write_outputs(out: Path, evo: Evolution, task_name: str, results: dict, reference: dict | None = None) -> None:
    rows = [asdict(s) for s in evo.logbook]
    write_csv(out / "logbook.csv", list(rows[0]), [list(r.values()) for r in rows])
    best, fitness = evo.best()
    best.save(out / "best_reward.json", fitness=fitness, task=task_name, run=str(out), generation=evo.gen)
    programs = [(RewardProgram(ind, evo.features), ind.fitness.values[0]) for ind in evo.hof]
    hof = [{"expression": str(p), "infix": p.to_infix(), "key": p.key, "fitness": f,
            "fidelity": results[p.key].fidelity if p.key in results else None} for p, f in programs]  # fmt: skip
    write_json(out / "hall_of_fame.json", {"task": task_name, "programs": hof})
    lines = [f"# Evolved rewards for `{task_name}`", "", f"Generations completed: {evo.gen}", ""]
    lines += ["| rank | fitness | reward (infix) | simplified |", "| --- | --- | --- | --- |"]
    for i, (p, f) in enumerate(programs):
        lines.append(f"| {i + 1} | {f:.4g} | `{p.to_infix()}` | `{p.simplified().to_infix()}` |")
    if reference is not None and best.key in results and results[best.key].seeds:
        lines += reference_lines(best, results[best.key], reference)
    atomic_write_text(out / "summary.md", "\n".join(lines) + "\n")


def evolve_main(cfg: DictConfig) -> None:
    # ----- config -> typed objects -----
    task = make_task(cfg)
    algo = make_algo(cfg, task)
    gp, fidelity = make_gp(cfg)
    if fidelity.kind != "full" and not isinstance(algo, PPOConfig):
        raise UserError(f"gp.fidelity={fidelity.kind} resumes PPO learners; it needs algo=ppo")
    seeds = int(cfg.fitness.seeds)
    if seeds < 1:
        raise UserError(f"fitness.seeds={seeds} is invalid: must be an integer >= 1")
    out = Path(HydraConfig.get().runtime.output_dir)
    if cfg.resume:
        out = Path(str(cfg.resume)).expanduser()
        if not any((out / name).is_file() for name in ("checkpoint.json", "checkpoint.prev.json")):
            raise UserError(f"resume={str(cfg.resume)!r} is not a run directory: it has no checkpoint.json")
    meta = {"task": task.name, "seed": int(cfg.seed)}
    spec = EvalSpec(
        task=task.name,
        task_options=OmegaConf.to_container(cfg.env.options, resolve=True) if cfg.env.get("options") else {},
        algo=algo_dict(algo),
        seeds=[int(cfg.seed) * 1000 + i for i in range(seeds)],
        mode=str(cfg.fitness.mode),
        worst=float(cfg.fitness.worst),
        fidelity=fidelity,
    )
    combine(0.0, 0.0, spec.mode)  # validates fitness.mode before any training
    batch = int(cfg.evaluator.get("batch", 1))
    if batch > 1 and not isinstance(algo, PPOConfig):
        raise UserError(f"evaluator.batch={batch} trains PPO populations; it needs algo=ppo")
    evaluator = Evaluator(spec, make_backend(cfg), journal=out / "evaluations.jsonl", batch=batch)

    def score(programs):
        results = evaluator.evaluate(programs)
        evo.extra["cache_hits"] = evaluator.hits
        evo.extra["frames"] = sum(r.frames for r in evaluator.cache.values())
        return [r.fitness for r in results]

    evo = Evolution(task.features, gp, score, seed=int(cfg.seed))
    if not cfg.resume:  # a resumed run keeps the config it started with
        OmegaConf.save(cfg, out / "config.yaml", resolve=True)
    tracker = Tracker(
        str(cfg.logger.mode),
        out,
        OmegaConf.to_container(cfg, resolve=True),
        project=str(cfg.logger.project),
        name=f"evolve-{task.name}-seed{cfg.seed}",
        group=cfg.logger.group,
        tags=list(cfg.logger.tags),
    )

    def log(stats) -> None:
        tracker.log({f"gen/{k}": v for k, v in asdict(stats).items()}, step=stats.gen)

    # ----- evolve -----
    try:
        if cfg.resume:
            evo.load(out / "checkpoint.json", meta)
        else:
            evo.initialise()
            evo.save(out / "checkpoint.json", meta)
            log(evo.logbook[-1])
        bar = tqdm(total=gp.generations, initial=evo.gen, desc=f"evolve {task.name}", unit="gen")
        while not evo.done:
            stats = evo.step()
            evo.save(out / "checkpoint.json", meta)
            log(stats)
            write_outputs(out, evo, task.name, evaluator.cache)
            bar.update(1)
            bar.set_postfix(best=f"{stats.best:.4g}", mean=f"{stats.mean:.4g}", hits=stats.cache_hits)
        bar.close()
    finally:
        evaluator.close()
    reference = None
    if cfg.compare_original:
        reference = original_reference(task, algo, spec)
        write_json(out / "original_reward.json", reference)
    write_outputs(out, evo, task.name, evaluator.cache, reference)
    best, fitness = evo.best()
    tracker.summary({"best_fitness": fitness, "best_reward": best.to_infix(), "generations": evo.gen})
    tracker.finish()
    print(f"best reward for {task.name}: {best.to_infix()}  (fitness {fitness:.4g}) -> {out}")
    if reference is not None:
        res = evaluator.cache.get(best.key)
        post = sum(s["F_post"] for s in res.seeds) / len(res.seeds) if res is not None and res.seeds else float("nan")
        print(f"F_post (end-goal metric after training): best evolved {post:.4g}, original reward "
              f"{reference['F_post']:.4g} (M > 0 in {reference['post_episodes_scoring']} of "
              f"{reference['post_episodes']} evaluation episodes)")  # fmt: skip


@hydra.main(version_base=None, config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    run_cleanly(lambda: evolve_main(cfg))


if __name__ == "__main__":
    main()

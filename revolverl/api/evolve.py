"""``revolverl.evolve``: the GP search of a config, its outputs, and the original reward beside it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from revolverl.analysis.selection import Validation, advantage_text
from revolverl.analysis.stats import mean_ci
from revolverl.api.config import EvolveConfig, load
from revolverl.api.plan import plan_lines
from revolverl.api.runs import make_backend, make_task, run_dir, save_config, tracker
from revolverl.api.validation import validate
from revolverl.envs.make import parse_reward
from revolverl.envs.transforms import RewardSpec, check_reward
from revolverl.evaluation import EvalResult, EvalSpec, Evaluator, search_seeds
from revolverl.gp.evolution import Evolution, GenerationStats
from revolverl.gp.program import RewardProgram
from revolverl.rl import PPOConfig, algo_dict
from revolverl.runtime import RunLock, atomic_write_text, write_csv, write_json
from revolverl.runtime.progress import Watcher
from revolverl.tasks.base import Task

CHECKPOINTS = ("checkpoint.json", "checkpoint.prev.json")
PROGRESS = "progress"  # the folder the workers report their frames to (revolverl.runtime.progress)


@dataclass
class EvolveResult:
    """What an evolve run gives back (and wrote to ``run_dir``).

    Attributes:
        run_dir: the run directory.
        best: the program handed back: validation's choice (``select.top_k > 0``), else the highest
            search fitness; fitness: its search fitness.
        generations: generations completed after the initial one.
        logbook: one row per generation (fitness, sizes, F_train and F_post of best and mean).
        results: every program's search result, by canonical key.
        validation: the validation table, the choice and the verdict
            (:class:`~revolverl.analysis.selection.Validation`); None with ``select.top_k=0``.
        reference: with ``select.top_k=0`` and ``compare_original``: the original reward's mean figures
            on the search's seeds, with the best program's retrained on them under ``best``.
    """

    run_dir: Path
    best: RewardProgram
    fitness: float
    generations: int
    logbook: list[GenerationStats]
    results: dict[str, EvalResult] = field(repr=False)
    reference: dict[str, Any] | None = None
    validation: Validation | None = None

    def lines(self, task: str) -> list[str]:
        """The lines a recipe prints at the end: the reward (simplified), its search fitness and, validated, the
        advantage over the original reward and the verdict (first when the original is better)."""
        simple = self.best.simplified().to_infix()
        out = [f"reward for {task}: {simple}  (search fitness {self.fitness:.4g}) -> {self.run_dir}"]
        v = self.validation
        if v is not None:
            what = "F_post" if v.metric == "post" else "fitness"
            figs = [x for x in v.best.figures.values() if math.isfinite(x)]
            orig = [x for x in v.original.values() if math.isfinite(x)]
            search = self.logbook[-1].frames if self.logbook else 0
            share = v.trained_frames / max(1, v.trained_frames + search)
            out.append(f"validation on seeds {v.seeds} ({v.frames:,} frames each): {what} {_mean(figs)} against "
                       f"the original reward's {_mean(orig)}; advantage {advantage_text(v.best)} (mean [95% "
                       f"t-interval], paired by seed; chosen of {len(v.candidates)}); {v.trained_frames:,} frames, "
                       f"{share:.0%} of the run's, {v.wall_time:.0f} s")  # fmt: skip
            out.append(f"verdict: {v.says}")
            if v.verdict == "worse":  # say it first: the reward handed back is not the one to use
                out.insert(0, f"verdict: {v.says} (the original reward's {what} is higher on the validation seeds)")
        if self.reference is not None:
            ref = self.reference
            best = ref.get("best", {})
            out.append(f"F_post (end-goal metric after training; mean [95% t-interval] over "
                       f"{ref['post_episodes']} evaluation episodes of seeds {ref.get('seeds', [])}): "
                       f"best evolved {interval(best)}, original reward {interval(ref)} (original: M > "
                       f"{ref.get('floor', 0):g} in {ref['post_episodes_scoring']} of {ref['post_episodes']} "
                       f"episodes)")  # fmt: skip
        return out


def _mean(values: list[float]) -> str:
    return f"{sum(values) / len(values):.4g}" if values else "n/a"


def interval(figures: dict[str, Any]) -> str:
    """``mean [low, high]`` of a figure's F_post (just the mean without an interval, ``n/a`` without one).

    Examples:
        >>> interval({"F_post": 0.7, "F_post_low": 0.5, "F_post_high": 0.9})
        '0.7 [0.5, 0.9]'
    """
    if "F_post" not in figures:
        return "n/a"
    low, high = figures.get("F_post_low", math.nan), figures.get("F_post_high", math.nan)
    if not (math.isfinite(low) and math.isfinite(high)):
        return f"{figures['F_post']:.4g}"
    return f"{figures['F_post']:.4g} [{low:.4g}, {high:.4g}]"


def scoring_floor(bounds: tuple[float | None, float | None]) -> float:
    """What M must beat for an episode to count as scoring: 0, or the lower bound of a metric that is never
    positive (MountainCar's minus-steps, whose -999 means the flag was never reached).

    Examples:
        >>> scoring_floor((0, None)), scoring_floor((-1, 1)), scoring_floor((-999, 0)), scoring_floor((None, 0))
        (0.0, 0.0, -999.0, -inf)
    """
    low, high = bounds
    if high is not None and high <= 0:
        return -math.inf if low is None else float(low)
    return 0.0


def reference_of(runs: list[EvalResult], floor: float = 0.0) -> dict[str, Any]:
    """Mean fitness components of single-seed runs, and F_post's t-interval over their evaluation episodes.

    ``post_episodes_scoring`` counts the episodes whose M is above ``floor`` (:func:`scoring_floor`).

    Examples:
        >>> from revolverl.evaluation import RunRecord
        >>> runs = [EvalResult("original", "original", m, seed=s, seeds=[RunRecord(seed=s, F_train=0.0,
        ...     F_post=m, F_total=m, episodes={"fitness": [m - 1, m + 1]})]) for s, m in ((0, 1.0), (1, 3.0))]
        >>> ref = reference_of(runs)
        >>> ref["F_post"], ref["post_episodes"], ref["seeds"], round(ref["F_post_high"] - ref["F_post"], 3)
        (2.0, 4, [0, 1], 2.598)
    """
    records = [r for run in runs for r in run.seeds]
    out: dict[str, Any] = {k: sum(getattr(r, k) for r in records) / len(records)
                           for k in ("F_total", "F_train", "F_post")}  # fmt: skip
    post = [m for r in records for m in r.post_fitness]
    if len(post) >= 2:
        ci = mean_ci(post)
        out |= {"F_post_low": float(ci.low), "F_post_high": float(ci.high)}
    return out | {"post_episodes": len(post), "post_episodes_scoring": sum(m > floor for m in post),
                  "floor": floor, "seeds": sorted({r.seed for r in records})}  # fmt: skip


def _reference_lines(best: RewardProgram, result: EvalResult, reference: dict) -> list[str]:
    keys = ("F_total", "F_train", "F_post")
    mean = [sum(getattr(s, k) for s in result.seeds) / len(result.seeds) for k in keys]
    rows = [("best evolved", *mean, f"`{best.to_infix()}`"),
            ("original reward", *(reference[k] for k in keys), "the task's own")]  # fmt: skip
    lines = ["", "## Against the original reward (same settings and seeds)", ""]
    lines += ["| reward | F_total | F_train | F_post | |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {name} | {a:.4g} | {b:.4g} | {c:.4g} | {d} |" for name, a, b, c, d in rows]
    n, k = reference["post_episodes"], reference["post_episodes_scoring"]
    floor = reference.get("floor", 0)
    lines += ["", f"The original reward's policy scored M > {floor:g} in {k} of {n} evaluation episodes."]
    if "best" in reference:
        lines += ["", f"F_post, mean [95% t-interval] over the {n} evaluation episodes of seeds "
                  f"{reference.get('seeds', [])} (the best program retrained on them at the full budget): "
                  f"best evolved {interval(reference['best'])}, original reward {interval(reference)}."]  # fmt: skip
    return lines


def write_outputs(
    out: Path, evo: Evolution, task: Task, results: dict, reference: dict | None = None,
    validation: Validation | None = None,
) -> None:  # fmt: skip
    """``logbook.csv``, ``best_reward.json``, ``hall_of_fame.json`` and ``summary.md`` of the state so far.

    ``best_reward.json`` is validation's choice when there is one (with the verdict, the validation
    table and its seeds in its metadata), else the hall of fame's best.
    """
    rows = [asdict(s) for s in evo.logbook]
    write_csv(out / "logbook.csv", list(rows[0]), [list(r.values()) for r in rows])
    best, fitness = chosen(evo, validation)
    extra = {}
    if validation is not None:
        extra = {"simplified": best.simplified().to_infix(), "verdict": validation.verdict,
                 "verdict_text": validation.says, "validation": validation.to_dict()}  # fmt: skip
    best.save(out / "best_reward.json", fitness=fitness, task=task.name, run=str(out), generation=evo.gen, **extra)
    programs = [(RewardProgram(ind, evo.features), ind.fitness.values[0]) for ind in evo.hof]
    hof = [{"expression": str(p), "infix": p.to_infix(), "key": p.key, "fitness": f,
            "fidelity": results[p.key].fidelity if p.key in results else None} for p, f in programs]  # fmt: skip
    write_json(out / "hall_of_fame.json", {"task": task.name, "unit": task.metric.unit, "programs": hof})
    lines = [f"# Evolved rewards for `{task.name}`", "", f"Generations completed: {evo.gen}", ""]
    if validation is not None:
        lines += [f"Handed back: `{best.simplified().to_infix()}` (search fitness {fitness:.4g}; advantage over "
                  f"the original reward {advantage_text(validation.best)}).", "",
                  f"**Verdict: {validation.says}.**", ""]  # fmt: skip
    lines += ["| rank | fitness | reward (simplified) | raw |", "| --- | --- | --- | --- |"]
    for i, (p, f) in enumerate(programs):
        lines.append(f"| {i + 1} | {f:.4g} | `{p.simplified().to_infix()}` | `{p.to_infix()}` |")
    if validation is not None:
        lines += ["", "## Validation", "", *validation.table()]
    if reference is not None and best.key in results and results[best.key].seeds:
        lines += _reference_lines(best, results[best.key], reference)
    atomic_write_text(out / "summary.md", "\n".join(lines) + "\n")


SEED_PROGRAM_HELP = "a prefix expression over the task's features, a reward file (.json), or original"


def seed_program(entry: str, task: Task) -> RewardProgram:
    """The program an entry of ``gp.seed_programs`` names: an expression, a reward file or ``original``.

    ``original`` is the task's own reward as a program (:attr:`Task.original_program`); ``expr:`` and
    ``file:`` prefixes are read as in :func:`parse_reward`; a name ending in ``.json``, or of an existing
    file, is a reward file; anything else is parsed as an expression.

    Raises:
        ValueError: the entry, why it names no program of the task, and the accepted forms.

    Examples:
        >>> from revolverl import tasks
        >>> seed_program("original", tasks.get("hopper")).to_infix()
        '(x_velocity + healthy_reward) - ctrl_cost'
        >>> seed_program("mul(x_velocity, 2.0)", tasks.get("hopper")).used_features
        ['x_velocity']
    """
    try:
        if entry == "original":
            if not task.original_program:
                raise ValueError(f"env {task.name!r} has no original program (its features cannot state its reward)")
            program = RewardProgram.from_string(task.original_program, task.features)
        elif entry.startswith(("expr:", "file:")):
            program = parse_reward(entry, task).program
        elif entry.endswith(".json") or Path(entry).expanduser().is_file():
            program = RewardProgram.load(Path(entry).expanduser())
        else:
            program = RewardProgram.from_string(entry, task.features)
        check_reward(RewardSpec("program", program), task)
    except ValueError as err:
        raise ValueError(f"gp.seed_programs entry {entry!r}: {err}; accepted: {SEED_PROGRAM_HELP}") from None
    return program


def chosen(evo: Evolution, validation: Validation | None) -> tuple[RewardProgram, float]:
    """The program an evolve hands back and its search fitness: validation's choice, else the hall of fame's best."""
    if validation is None:
        return evo.best()
    c = validation.best
    return RewardProgram.from_string(c.expression, evo.features), c.search_fitness


def evolve(
    config: EvolveConfig | Mapping[str, Any] | None = None, out: str | Path | None = None, progress: bool = True
) -> EvolveResult:
    """Evolve reward programs for a task (see :func:`revolverl.evolve`)."""
    cfg = load(EvolveConfig, config)
    algo = cfg.algo
    task = make_task(cfg.env, algo)
    if cfg.gp.fidelity.kind != "full" and not isinstance(algo, PPOConfig):
        raise ValueError(f"gp.fidelity.kind={cfg.gp.fidelity.kind} resumes PPO learners; it needs algo=ppo")
    learners = cfg.evaluator.learners(algo)  # evaluator.batch (auto: population jobs for PPO)
    seeds = [seed_program(entry, task) for entry in cfg.gp.seed_programs]  # checked before anything trains
    out = run_dir(out, cfg.resume, CHECKPOINTS, "run directory")
    spec = EvalSpec(task=task.name, task_options=dict(cfg.env.options), task_object=task, algo=algo_dict(algo),
                    seeds=search_seeds(cfg.seed, cfg.fitness.seeds), mode=cfg.fitness.mode,
                    worst=cfg.fitness.worst, fidelity=cfg.gp.fidelity, progress=str(out / PROGRESS))  # fmt: skip
    with RunLock(out):
        return _search(cfg, task, spec, out, progress, learners, seeds)


def _search(
    cfg: EvolveConfig, task: Any, spec: EvalSpec, out: Path, progress: bool, learners: int, seeds: list[RewardProgram]
) -> EvolveResult:  # fmt: skip
    meta = {"task": task.name, "seed": cfg.seed}
    backend = make_backend(cfg.evaluator)  # one worker pool for the search and the validation
    evaluator = Evaluator(spec, backend, journal=out / "evaluations.jsonl", batch=learners)

    def score(programs: list[RewardProgram]) -> list[EvalResult]:
        results = evaluator.evaluate(programs, gen=evo.gen + 1)
        evo.extra["cache_hits"] = evaluator.hits
        evo.extra["frames"] = sum(r.frames for r in evaluator.programs().values())
        return results

    evo = Evolution(task.features, cfg.gp.evolution(), score, seed=cfg.seed)
    frames = None
    try:
        if cfg.resume:
            evo.load(out / CHECKPOINTS[0], meta)
        else:  # a resumed run keeps the config it started with
            save_config(out, cfg)
        if progress:  # what the run will cost, then the frames the workers report as they train
            print("\n".join(plan_lines(cfg, task.name, learners, evo.gen)), flush=True)
        frames = Watcher(out / PROGRESS, desc=f"frames {task.name}", disable=not progress)
        track = tracker(cfg.logger, out, cfg, f"evolve-{task.name}-seed{cfg.seed}")

        def log(stats: GenerationStats) -> None:
            track.log({f"gen/{k}": v for k, v in asdict(stats).items()}, step=stats.gen)

        # generation 0 counts too: it trains the whole initial population, the longest of all
        bar = tqdm(total=cfg.gp.generations + 1, initial=evo.gen + 1, desc=f"evolve {task.name}", unit="gen",
                   disable=not progress, position=0)  # fmt: skip
        if not cfg.resume:
            evo.initialise(seeds)  # gp.seed_programs first, then random trees
            evo.save(out / CHECKPOINTS[0], meta)
            log(evo.logbook[-1])
            bar.update(1)
        while not evo.done:
            stats = evo.step()
            evo.save(out / CHECKPOINTS[0], meta)
            log(stats)
            write_outputs(out, evo, task, evaluator.programs())
            bar.update(1)
            bar.set_postfix(best=f"{stats.best:.4g}", mean=f"{stats.mean:.4g}", hits=stats.cache_hits)
        bar.close()
        reference, validation = None, None
        if cfg.select.top_k > 0:  # the hall of fame's top programs and the original on validation seeds
            candidates = [(RewardProgram(ind, evo.features), float(ind.fitness.values[0]))
                          for ind in evo.hof[: cfg.select.top_k]]  # fmt: skip
            if progress:
                tqdm.write(f"validating {len(candidates)} programs and the original reward on {cfg.select.seeds} "
                           "validation seeds")  # fmt: skip
            validation = validate(cfg, spec, candidates, out, backend, learners)
        elif cfg.compare_original:  # the original reward on the search's seeds, in parallel, journaled
            best = evo.best()[0]
            runs = evaluator.runs(["original", f"expr:{best}"], spec.seeds, detail=True)
            floor = scoring_floor(task.metric.bounds)
            reference = reference_of(runs[: len(spec.seeds)], floor)
            reference["best"] = reference_of(runs[len(spec.seeds) :], floor)  # per-episode detail: an interval
            write_json(out / "original_reward.json", reference)
    finally:
        backend.close()
        if frames is not None:
            frames.close()
    results = evaluator.programs()
    write_outputs(out, evo, task, results, reference, validation)
    best, fitness = chosen(evo, validation)
    summary = {"best_fitness": fitness, "best_reward": best.to_infix(), "generations": evo.gen}
    if validation is not None:
        summary |= {"verdict": validation.verdict, "validation_advantage": validation.best.mean}
    track.summary(summary)
    track.finish()
    return EvolveResult(out, best, fitness, evo.gen, list(evo.logbook), results, reference, validation)

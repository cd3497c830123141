"""``reproduce``: one result of the results book: its evolves, comparisons and ablation, then its tables and figures.

A :class:`ResultPlan` holds the plain configs of every stage (``recipes/reproduce.py`` composes
them from ``conf/result/<name>.yaml``). Each stage runs in its own folder under ``work`` (large
journals stay there, and a stage killed half-way resumes from it); only small text files go to
``out`` (``docs/results/<name>/``), from which :mod:`revolverl.analysis.book` derives the tables
and figures. Stages:

1. ``evolves``: one evolve per GP seed; the best program over the seeds (by its validation
   advantage over the original reward, or by its search fitness where a seed has no validation:
   :func:`best_seed`) joins every comparison as ``expr:<its expression>`` (``evolved: all``: every seed's);
2. ``compare`` (PPO), ``dqn`` (our DQN) and ``sb3_dqn`` (stable-baselines3's DQN through
   :class:`~revolverl.envs.wrapper.EvolvedRewardWrapper`, ``algo=sb3_dqn``): the rewards on the
   comparison seeds, each a :func:`revolverl.compare`;
3. ``ablation``: evolves per arm and GP seed: the F_train ablation's fitness modes, or named levers
   (seeding the search, reward scale), compared by their validated outcome.
"""

from __future__ import annotations

import copy
import gzip
import json
import math
import shutil
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra import compose
from omegaconf import DictConfig, OmegaConf

from revolverl.analysis.aggregate import aggregate_book
from revolverl.analysis.book import COMPARISONS, JOURNAL, result_figures, table2_book, write_tables
from revolverl.analysis.chosen import selection_book
from revolverl.api.compare import compare
from revolverl.api.config import CompareConfig, EnvConfig, EvolveConfig, load
from revolverl.api.evolve import CHECKPOINTS, evolve
from revolverl.api.result_config import ReproduceConfig
from revolverl.api.runs import plain, task_of
from revolverl.runtime.config import structured
from revolverl.runtime.files import atomic_write_text, write_json
from revolverl.tasks.base import Task

EVOLVE_FILES = (
    "logbook.csv",
    "best_reward.json",
    "hall_of_fame.json",
    "summary.md",
    "config.yaml",
    "original_reward.json",
    "validation.json",
    "evaluations.settings.json",
    "validation.settings.json",
)
EVOLVE_JOURNALS = ("evaluations.jsonl", "validation.jsonl")  # gzipped into ``out``: every training's record
IGNORED = ("resume", "evaluator", "logger")  # where and how a stage ran, not what it trained
COMPARE_IGNORED = ("rewards", "seeds", "permutations", "threshold")  # a comparison may grow; statistics only


@dataclass
class ResultPlan:
    """Every stage of one result, as plain configs.

    Attributes:
        name: the result's name (``conf/result/<name>.yaml``).
        out: where the small text runs, tables and figures go (``docs/results/<name>``).
        work: where the stages run (their full journals).
        meta: what ``result.yaml`` records (command, budgets, ablation level, ...).
        evolves: GP seed -> the evolve config (``revolverl.evolve``'s).
        compare, dqn, sb3_dqn: ``revolverl.compare`` configs (their ``rewards`` get the evolved programs),
            or None: PPO, our DQN, stable-baselines3's DQN
            (:data:`revolverl.analysis.book.COMPARISONS`).
        ablation: arm (a fitness mode, or a named lever) -> GP seed -> the evolve config.
        evolved: ``best`` (the best program over GP seeds) or ``all`` (each seed's) in the comparisons.
        labels: short names of fixed rewards (``expr:-1.0`` -> ``-1 per step``).
        task: the task the result trains on (its metrics' ranges and units, for the figures).
        evolved_from: another result's folder whose evolves give the evolved programs (instead of
            ``evolves``: ``taxi_dqn`` compares the programs of ``taxi``).
    """

    name: str
    out: Path
    work: Path
    meta: dict[str, Any] = field(default_factory=dict)
    evolves: dict[int, dict[str, Any]] = field(default_factory=dict)
    compare: dict[str, Any] | None = None
    dqn: dict[str, Any] | None = None
    sb3_dqn: dict[str, Any] | None = None
    ablation: dict[str, dict[int, dict[str, Any]]] = field(default_factory=dict)
    evolved: str = "best"
    labels: dict[str, str] = field(default_factory=dict)
    task: Task | None = None
    evolved_from: Path | None = None


SB3_EXTRA = {"frames": "algo.frames", "seeds": "seeds", "eval_episodes": "eval_episodes"}  # extra.sb3_dqn's keys


def stage(recipe: str, overrides: list[str], **top: Any) -> dict[str, Any]:
    """The plain config ``recipes/<recipe>.py`` would run with these overrides (no tracking).

    Composed by Hydra's compose API, so inside Hydra's context: ``recipes/reproduce.py``, or
    ``hydra.initialize_config_dir`` over ``conf/``.
    """
    cfg = OmegaConf.to_container(compose(config_name=recipe, overrides=[*overrides, "logger.mode=disabled"]),
                                 resolve=True)  # fmt: skip
    return {**cfg, **top}


def plan(config: DictConfig, command: str = "") -> ResultPlan:
    """Every stage of the result ``config.result`` (the composed ``reproduce`` config), as plain configs.

    The result's keys are checked against :class:`~revolverl.api.result_config.ReproduceConfig`
    first (an unknown key or a wrong type is one clear error), then each stage is composed as its
    recipe composes it (:func:`stage`): ``env=<env>``, the stage's overrides, then ``extra``'s.

    Args:
        config: the ``reproduce`` config (``result``, ``out``, ``work``, ``extra``), inside Hydra's context.
        command: the command line that asked for it, recorded in ``result.yaml``.

    Raises:
        ValueError: a bad key or value of the result, or of a stage's config.
    """
    cfg = structured(ReproduceConfig, config, "")
    r, extra = cfg.result, cfg.extra
    env = [f"env={r.env}"]
    meta = OmegaConf.to_container(config.result, resolve=True) | {"command": command}  # the result's own keys
    p = ResultPlan(r.name, Path(cfg.out), Path(cfg.work), meta=meta, evolved=r.evolved, labels=dict(r.labels),
                   evolved_from=Path(cfg.out).parent / r.evolved_from if r.evolved_from else None)  # fmt: skip
    p.evolves = {int(s): stage("config", [*env, *r.evolve, *extra.evolve, f"seed={s}"]) for s in r.gp_seeds}
    for name in COMPARISONS:
        st = getattr(r, name)
        if st is not None:
            over = [*env, *st.overrides, *extra.compare]
            if name == "sb3_dqn":  # extra.sb3_dqn.<key>: SB3's DQN alone, after extra.compare
                over += [f"{SB3_EXTRA[k]}={v}" for k, v in vars(extra.sb3_dqn).items() if v is not None]
            setattr(p, name, stage("compare", over, rewards=list(st.rewards)))
    if r.ablation is not None:
        a = r.ablation
        base = [*env, *a.evolve, *extra.evolve]
        p.ablation = {
            arm: {int(s): stage("config", [*base, *over, f"seed={s}"]) for s in a.gp_seeds}
            for arm, over in a.arm_overrides().items()
        }
    p.task = _task(p)
    bounds = tuple(p.task.metric.bounds) if p.task else (None, None)
    p.meta["bounds"] = None if bounds == (None, None) else list(bounds)  # the aggregate normalises by them
    return p


def _task(p: ResultPlan) -> Task | None:
    """The task the plan trains on; None for a plan without stages."""
    stages = [*p.evolves.values(), *(getattr(p, n) for n in COMPARISONS)]
    stages += [c for arm in p.ablation.values() for c in arm.values()]
    first = next((c for c in stages if c is not None), None)
    return None if first is None else task_of(structured(EnvConfig, first.get("env"), "env"))


def _copy(src: Path, dst: Path, names: tuple[str, ...]) -> None:
    dst.mkdir(parents=True, exist_ok=True)
    for n in names:
        if (src / n).is_file():
            shutil.copyfile(src / n, dst / n)


def _evolve_stage(cfg: dict[str, Any], work: Path, out: Path, progress: bool) -> dict[str, Any]:
    """One evolve (resumed when its folder holds a checkpoint, skipped when finished, here or in ``out``); its best
    program.

    An evolve that finished elsewhere (its files committed under ``out``, ``work`` empty on this machine)
    is not trained again: its record comes from ``out``'s ``best_reward.json``, once ``out``'s
    ``config.yaml`` is checked against ``cfg`` (:func:`_check_committed`).
    """
    done = work / "done.json"
    if not done.is_file() and (out / "best_reward.json").is_file():
        _check_committed(out, cfg, EvolveConfig)
        work.mkdir(parents=True, exist_ok=True)
        write_json(done, _best_of(out))
    if not done.is_file():
        cfg = copy.deepcopy(cfg)
        if (work / CHECKPOINTS[0]).is_file():
            cfg["resume"] = str(work)
        result = evolve(cfg, out=work, progress=progress)
        record = {"expression": str(result.best), "infix": result.best.to_infix(), "fitness": result.fitness}
        if result.validation is not None:
            record |= {"advantage": result.validation.best.mean, "verdict": result.validation.verdict}
        write_json(done, record)
    _copy(work, out, EVOLVE_FILES)
    for name in EVOLVE_JOURNALS:
        if (work / name).is_file():
            _gzip(work / name, out / f"{name}.gz")
    return json.loads(done.read_text())


def _check_committed(out: Path, cfg: dict[str, Any], schema: type, ignored: tuple[str, ...] = ()) -> None:
    """Refuse a stage's committed files (``out``) made with other settings than ``cfg``.

    Both configs load through the schema, so a key added since the files were made takes its default
    on both sides; ``resume``, ``evaluator`` and ``logger`` (where and how it ran) and ``ignored`` are not
    compared.

    Raises:
        ValueError: naming each differing key, its committed and its planned value.
    """
    path = out / "config.yaml"
    before = plain(load(schema, OmegaConf.load(path))) if path.is_file() else {}
    now = plain(load(schema, cfg))
    changed = [
        f"{k}: {a!r} -> {b!r}"
        for k, a, b in _flat_differences(before, now)
        if k.split(".")[0] not in (*IGNORED, *ignored)
    ]
    if changed:
        raise ValueError(
            f"{str(out)!r} holds a finished stage made with other settings ({'; '.join(changed[:6])}"
            f"{'; ...' if len(changed) > 6 else ''}): remove that folder to train it again, or give another out="
        )


def _flat_differences(a: Any, b: Any, prefix: str = "") -> list[tuple[str, Any, Any]]:
    """``(dotted key, a's value, b's value)`` for every leaf where two nested dicts differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(a.keys() | b.keys()) for d in _flat_differences(a.get(k), b.get(k), f"{prefix}{k}.")]
    return [] if a == b else [(prefix.rstrip("."), a, b)]


def _compare_stage(cfg: dict[str, Any], work: Path, out: Path, progress: bool) -> None:
    """One comparison, resumed from ``work``'s journal, or from ``out``'s committed one when ``work`` has none."""
    cfg = copy.deepcopy(cfg)
    if not (work / "runs.jsonl").is_file() and (out / JOURNAL).is_file():  # finished or stopped elsewhere
        _check_committed(out, cfg, CompareConfig, COMPARE_IGNORED)
        work.mkdir(parents=True, exist_ok=True)
        (work / "runs.jsonl").write_bytes(gzip.decompress((out / JOURNAL).read_bytes()))
        _copy(out, work, ("config.yaml", "runs.settings.json"))
    if (work / "runs.jsonl").is_file():
        cfg["resume"] = str(work)
    try:
        compare(cfg, out=work, progress=progress)
    finally:  # a stopped comparison leaves what it trained in ``out`` too, to commit and resume elsewhere
        if (work / "runs.jsonl").is_file():
            _copy_comparison(work, out)


def _gzip(src: Path, dst: Path) -> None:
    """``src`` gzipped into ``dst`` without a timestamp (the same runs, the same bytes)."""
    dst.write_bytes(gzip.compress(src.read_bytes(), compresslevel=9, mtime=0))


def _copy_comparison(work: Path, out: Path) -> None:
    """A comparison's settings and its journal so far, gzipped (:func:`_gzip`).

    Blackjack's 60 trainings of ~68k episodes keep every training episode's fitness (the stability
    column): 25 MB as text, 1.6 MB compressed.
    """
    _copy(work, out, ("config.yaml", "runs.settings.json"))
    _gzip(work / "runs.jsonl", out / JOURNAL)
    (out / "runs.jsonl").unlink(missing_ok=True)  # an older book's uncompressed copy


def _label(seed: int, best: dict[str, Any], evolved: str) -> str:
    formula = best["infix"] if len(best["infix"]) <= 48 else best["infix"][:45] + "..."
    return f"evolved: {formula}" if evolved == "best" else f"evolved (GP seed {seed}): {formula}"


def reproduce(plan: ResultPlan, progress: bool = True) -> list[Path]:
    """Run every stage of ``plan`` (each resumable), then write the result's tables and figures; their paths.

    Args:
        plan: the stages (see :class:`ResultPlan`).
        progress: show progress bars.

    Returns:
        ``tables.md``, ``tables.json``, ``tables.csv``, the PNGs, ``docs/results/table2.md``, where a result is
        validated ``docs/results/selection.md`` (the chosen programs from search to fresh seeds) and, where the
        book compares an evolved reward with the original, ``docs/results/aggregate.md`` and ``.png``.

    Raises:
        ValueError: a bad stage config (from :func:`revolverl.evolve` / :func:`revolverl.compare`).

    Examples:
        >>> import tempfile, pathlib
        >>> tmp = pathlib.Path(tempfile.mkdtemp())
        >>> fast = {"frames": 512, "frames_per_batch": 256, "num_envs": 4, "minibatch_size": 128}
        >>> common = {"env": {"name": "mock"}, "evaluator": {"backend": "serial"}, "logger": {"mode": "disabled"},
        ...           "algo": fast}
        >>> plan = ResultPlan("mock", tmp / "results" / "mock", tmp / "work",
        ...     evolves={0: {**common, "gp": {"pop": 4, "generations": 1}, "fitness": {"seeds": 1}}},
        ...     compare={**common, "rewards": ["original"], "seeds": 2, "eval_episodes": 2, "permutations": 10})
        >>> [p.name for p in reproduce(plan, progress=False)][:3]
        ['tables.md', 'tables.json', 'tables.csv']
    """
    out = plan.out
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "result.yaml", OmegaConf.to_yaml(OmegaConf.create({"name": plan.name, **plan.meta})))
    bests = {
        s: _evolve_stage(c, plan.work / "evolve" / f"seed{s}", out / "evolve" / f"seed{s}", progress)
        for s, c in sorted(plan.evolves.items())
    }
    if plan.evolved_from is not None:
        bests |= _bests_of(Path(plan.evolved_from))
    chosen = dict(bests)
    if plan.evolved == "best" and bests:
        top = best_seed(bests)
        chosen = {top: bests[top]}
    evolved = {f"expr:{b['expression']}": _label(s, b, plan.evolved) for s, b in chosen.items()}
    labels = {**plan.labels, **evolved}
    write_json(out / "labels.json", labels)
    for name in COMPARISONS:
        cfg = getattr(plan, name)
        if cfg is not None:
            cfg = {**cfg, "rewards": _with_evolved(cfg.get("rewards", ["original"]), evolved)}
            _compare_stage(cfg, plan.work / name, out / name, progress)
    # seed by seed, each seed's arms in the config's order (the first arm is the reference): a run stopped
    # half-way leaves whole pairs, which the paired seed-level test can use
    for s in sorted({s for seeds in plan.ablation.values() for s in seeds}):
        for mode, seeds in plan.ablation.items():
            if s in seeds:
                stage = Path("ablation", mode, f"seed{s}")
                _evolve_stage(seeds[s], plan.work / stage, out / stage, progress)
    write_tables(out)
    figures = result_figures(out, plan.task)
    book = [table2_book(out.parent), *filter(None, [selection_book(out.parent)])]
    try:  # the aggregate across the book's tasks needs rliable (the dev extra)
        if aggregate_book(out.parent) is not None:
            book += [out.parent / "aggregate.md", out.parent / "aggregate.png"]
    except ImportError as err:
        warnings.warn(f"docs/results/aggregate.* not rewritten: {err} (pip install rliable)", stacklevel=2)
    return [out / "tables.md", out / "tables.json", out / "tables.csv", *figures, *book]


def best_seed(bests: dict[int, dict[str, Any]]) -> int:
    """The GP seed whose program joins the comparison: the highest validation advantage over the original
    reward when every seed has one (``select.top_k > 0``), else the highest search fitness.

    Search fitnesses of different GP seeds are each the best of many noisy trainings; the validation
    advantage is measured afresh, on seeds none of them was selected on.

    Examples:
        >>> best_seed({0: {"fitness": 4.9, "advantage": -3.1}, 2: {"fitness": 4.6, "advantage": 1.2}})
        2
        >>> best_seed({0: {"fitness": 4.9}, 2: {"fitness": 4.6, "advantage": 1.2}})
        0
    """
    validated = all(math.isfinite(b.get("advantage", math.nan)) for b in bests.values())
    return max(bests, key=lambda s: bests[s]["advantage"] if validated else bests[s]["fitness"])


def _best_of(folder: Path) -> dict[str, Any]:
    """An evolve folder's best program (``best_reward.json``): expression, infix, search fitness and, validated,
    its advantage over the original reward and the verdict (what :func:`_evolve_stage` records)."""
    data = json.loads((folder / "best_reward.json").read_text())
    meta = data["metadata"]
    found = {"expression": data["expression"], "infix": data["infix"], "fitness": float(meta["fitness"])}
    if "validation" in meta:  # the chosen program's advantage over the original reward
        validation = meta["validation"]
        found |= {"advantage": validation["candidates"][validation["chosen"]]["mean"], "verdict": meta["verdict"]}
    return found


def _bests_of(result: Path) -> dict[int, dict[str, Any]]:
    """The best program of each GP seed of a result folder (``evolve/seed<s>/``, :func:`_best_of`).

    Raises:
        ValueError: the folder has no evolve run (run that result first).
    """
    found = {int(p.parent.name[4:]): _best_of(p.parent) for p in sorted(result.glob("evolve/seed*/best_reward.json"))}
    if not found:
        raise ValueError(
            f"evolved_from={str(result)!r} has no evolve/seed*/best_reward.json: reproduce that result first"
        )
    return found


def _with_evolved(rewards: list[str], evolved: dict[str, str]) -> list[str]:
    """The comparison's rewards with the evolved programs after the first (the reference)."""
    rewards = [str(r) for r in rewards]
    extra = [r for r in evolved if r not in rewards]
    return rewards[:1] + extra + rewards[1:]

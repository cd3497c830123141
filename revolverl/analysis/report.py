"""Reports from the files a run wrote: an evolve run's ``report.md`` and figures, Table II of compare runs."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from omegaconf import OmegaConf

from revolverl.analysis.comparison_tables import table2
from revolverl.analysis.gp_plots import plot_generations, plot_tree_sizes
from revolverl.evaluation.records import read_journal
from revolverl.gp.program import RewardProgram
from revolverl.runtime.config import check_value
from revolverl.runtime.files import atomic_write_text
from revolverl.tasks.base import Metric


def _load(run: Path) -> tuple[list[dict], dict, dict]:
    logbook, hof = run / "logbook.csv", run / "hall_of_fame.json"
    if not logbook.is_file() or not hof.is_file():
        raise ValueError(
            f"run={str(run)!r} is not an evolve run with a finished generation: no logbook.csv/hall_of_fame.json"
        )
    with logbook.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{logbook} has no generations")
    try:
        fame = json.loads(hof.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{hof} is not valid JSON: {err}") from None
    results = read_journal(run / "evaluations.jsonl") if (run / "evaluations.jsonl").exists() else []
    journal = {r.key: r for r in results if r.seed is None}  # programs (not the original reward's runs)
    return rows, fame, journal


def _seed_figures(result) -> str:
    if result is None or not result.seeds:
        return "—"
    post = [s.F_post for s in result.seeds]
    train = [s.F_train for s in result.seeds]
    mean = lambda v: sum(v) / len(v)  # noqa: E731
    return f"{mean(train):.4g} / {mean(post):.4g} ({len(post)} seeds)"


def table2_report(compare: list[str | Path], out: str | Path | None = None) -> Path:
    """``table2.md``: the TAC per environment and method of compare runs (the paper's Table II); its path.

    Raises:
        ValueError: a folder that is not a finished compare run, or two runs on one environment.
    """
    rows: dict[str, dict] = {}
    for folder in [Path(str(d)).expanduser() for d in compare]:
        path = folder / "comparison.json"
        if not path.is_file():
            raise ValueError(f"compare entry {str(folder)!r} is not a finished compare run: it has no comparison.json")
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"{path} is not valid JSON: {err}") from None
        if data["env"] in rows:
            raise ValueError(f"compare lists two runs on env {data['env']!r}; give one run per environment")
        rows[data["env"]] = data["rewards"]
    out = Path(out).expanduser() if out else Path(".")
    out.mkdir(parents=True, exist_ok=True)
    text = "# Task Alignment Coefficient per environment and method (the layout of the paper's Table II)\n\n"
    text += "Pooled TAC over each run's evaluation episodes; the highest of a row in bold. Runs:\n\n"
    text += "".join(f"- `{d}`\n" for d in compare) + "\n" + table2(rows)
    atomic_write_text(out / "table2.md", text)
    return out / "table2.md"


def evolve_report(run: str | Path, out: str | Path | None = None, top: int = 10) -> Path:
    """``report.md`` and its figures for the evolve run ``run`` (into ``out``, default the run); its path.

    Reads only the files the run wrote (``logbook.csv``, ``hall_of_fame.json``, ``evaluations.jsonl``,
    ``config.yaml``).

    Raises:
        ValueError: ``run`` is not an evolve run with a finished generation, or ``top`` < 1.
    """
    run = Path(run).expanduser()
    out = Path(out).expanduser() if out else run
    check_value(top >= 1, "top", top, "an integer >= 1")
    rows, fame, journal = _load(run)
    out.mkdir(parents=True, exist_ok=True)
    task = fame.get("task", "?")
    ylabel = Metric(unit=fame.get("unit", "")).axis("fitness (F_total)")  # runs before the unit was kept: none
    fig_fit = plot_generations(rows, out / "fitness_per_generation.png", title=f"{task}: fitness per generation",
                               ylabel=ylabel)  # fmt: skip
    fig_size = plot_tree_sizes(rows, out / "tree_size_per_generation.png", title=f"{task}: program size per generation")

    config = run / "config.yaml"
    settings = ""
    if config.is_file():
        c = OmegaConf.load(config)
        settings = (
            f"population {c.gp['pop']}, {c.gp.generations} generations planned, {c.fitness.seeds} seed(s) per "
            f"program, {c.algo.frames} frames per training ({c.algo.name}), fitness mode `{c.fitness.mode}`"
        )
    last = rows[-1]
    lines = [f"# Evolve run on `{task}`", "", f"Run: `{run}`", ""]
    if settings:
        lines += [f"Settings: {settings}.", ""]
    lines += [
        f"Generations completed: {last['gen']}; programs trained: {len(journal)}; cache hits: {last['cache_hits']}; "
        f"frames: {int(float(last['frames'])):,}.",
        "",
        f"![fitness per generation]({fig_fit.name})",
        "",
        f"![program size per generation]({fig_size.name})",
        "",
        "## Per generation",
        "",
        "| gen | best | mean | std | mean size | max size | unique | cache hits |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['gen']} | {float(r['best']):.4g} | {float(r['mean']):.4g} | {float(r['std']):.3g} "
            f"| {float(r['size_mean']):.1f} | {r['size_max']} | {r['unique']} | {r['cache_hits']} |"
        )
    lines += ["", "## Best programs", "", "| rank | fitness | F_train / F_post | reward | simplified | LaTeX |",
              "| --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    features = None
    best = run / "best_reward.json"
    if best.is_file():
        features = RewardProgram.load(best).features
    for i, entry in enumerate(fame.get("programs", [])[:top]):
        simplified, latex = "—", "—"
        if features is not None:
            p = RewardProgram.from_string(entry["expression"], features)
            s = p.simplified()
            simplified, latex = f"`{s.to_infix()}`", f"${s.to_latex()}$"
        fit = entry["fitness"]
        fit = f"{fit:.4g}" if isinstance(fit, float) and math.isfinite(fit) else str(fit)
        lines.append(f"| {i + 1} | {fit} | {_seed_figures(journal.get(entry['key']))} | `{entry['infix']}` "
                     f"| {simplified} | {latex} |")  # fmt: skip
    atomic_write_text(out / "report.md", "\n".join(lines) + "\n")
    return out / "report.md"

"""The results book: a result folder's tables and figures, recomputed from the runs it holds.

A result folder (``docs/results/<result>/``, written by ``recipes/reproduce.py``) holds only small
text runs: ``evolve/seed<s>/`` (each GP seed's ``logbook.csv``, ``best_reward.json``, ...),
``ablation/<mode>/seed<s>/logbook.csv`` (the F_train ablation), and one folder per comparison
(``compare/``, ``dqn/``, ``sb3_dqn/``) with its journal (``runs.jsonl.gz``) and ``config.yaml``. Everything
else is derived here, from those files alone, so a test can regenerate it and compare:
``tables.md`` and ``tables.json`` (:func:`result_tables`), the PNGs (:func:`result_figures`) and,
over every result, ``docs/results/table2.md`` beside the paper's values (:func:`table2_book`).
Rewards are named by ``labels.json`` (a short name or formula per reward key), never by a path.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from revolverl.analysis.ablation import ablation_lines, ablation_summary
from revolverl.analysis.arms_figure import plot_arms
from revolverl.analysis.chosen import (
    arms_lines,
    arms_validation,
    chosen_lines,
    evolve_rows,
    logbook,
    seed_dirs,
    short,
)
from revolverl.analysis.comparison_figure import comparison_row, episode_values, plot_comparison
from revolverl.analysis.comparison_tables import markdown, table2
from revolverl.analysis.plots import plot_curve_panels, plot_tac, plot_violins
from revolverl.analysis.stats import PERMUTATIONS
from revolverl.analysis.summary import summarize
from revolverl.evaluation.records import RunRecord, read_journal
from revolverl.rl.curves import THRESHOLD
from revolverl.runtime.files import atomic_write_text, write_json
from revolverl.tasks.base import Metric, Task

JOURNAL = "runs.jsonl.gz"  # a comparison's journal in the book: compressed, byte-stable (api.reproduce)
COMPARISONS = {"compare": "PPO", "dqn": "DQN (ours)", "sb3_dqn": "DQN (stable-baselines3)"}

# the paper's Table II (TAC): RevolveRL, PPO (orig. reward), ReLara, ROSA, LISR, EORP
PAPER_TABLE2 = {
    "ant": (0.8927, 0.7224, 0.7745, 0.7412, 0.7163, 0.7342),
    "inverted_pendulum": (0.9321, 0.8351, 0.8923, 0.8886, 0.8425, 0.7603),
    "half_cheetah": (0.7865, 0.7032, 0.7214, 0.7583, 0.6801, 0.7407),
    "hopper": (0.8849, 0.7208, 0.7989, 0.7748, 0.2157, 0.1061),
    "humanoid": (0.6504, 0.6153, 0.6706, 0.4445, 0.3473, 0.6202),
    "inverted_double_pendulum": (0.8392, 0.7014, 0.8567, 0.8712, 0.6691, 0.1184),
    "humanoid_standup": (0.5186, 0.2789, 0.4484, 0.3731, 0.3324, 0.1189),
    "swimmer": (0.7841, 0.3308, 0.7278, 0.6809, 0.4198, 0.3735),
    "bipedal_walker": (0.9532, 0.8157, 0.9031, 0.8752, 0.7582, 0.6881),
    "taxi": (0.9615, 0.0421, 0.9256, 0.9404, 0.9314, 0.7552),
    "blackjack": (0.8691, 0.7102, 0.8220, 0.7963, 0.7336, 0.6937),
}
PAPER_COLUMNS = ("RevolveRL", "PPO (orig. reward)", "ReLara", "ROSA", "LISR", "EORP")


def labels_of(folder: Path) -> dict[str, str]:
    """Reward key -> short name (``labels.json`` of a result folder; empty without one)."""
    path = folder / "labels.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def journal_of(folder: Path) -> Path:
    """A comparison folder's journal: the book's compressed copy (:data:`JOURNAL`), else the run's ``runs.jsonl``."""
    return folder / JOURNAL if (folder / JOURNAL).is_file() else folder / "runs.jsonl"


def comparison_runs(folder: Path) -> tuple[dict[str, Any], list[RunRecord]]:
    """A comparison folder's settings (its ``config.yaml``) and every training's record (:func:`journal_of`)."""
    cfg = OmegaConf.to_container(OmegaConf.load(folder / "config.yaml"), resolve=True)
    latest = {r.cache_key: r for r in read_journal(journal_of(folder))}  # a resumed run: the last line wins
    runs = []
    for r in latest.values():
        run = r.seeds[0]
        run.reward, run.error = r.key, r.error
        runs.append(run)
    return cfg, runs


def _summary(cfg: dict[str, Any], runs: list[RunRecord], labels: dict[str, str] | None) -> dict[str, dict[str, Any]]:
    # summarize() of a comparison folder's runs (comparison_runs), with its own settings and labels
    rewards = [str(r) for r in cfg["rewards"]]
    summary = summarize(
        runs,
        rewards,
        float(cfg.get("threshold", THRESHOLD)),
        int(cfg.get("permutations", PERMUTATIONS)),
        int(cfg.get("seed", 0)),
    )
    for key, s in summary.items():
        s["label"] = (labels or {}).get(key, s["label"])
    return summary


def for_table2(summary: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The summary keyed for Table II: only the evolved programs count as RevolveRL (``expr:-1.0`` by its label)."""
    return {
        k if not k.startswith(("expr:", "file:")) or s["label"].startswith("evolved") else s["label"]: s
        for k, s in summary.items()
    }


def result_tables(folder: str | Path) -> tuple[str, dict[str, Any]]:
    """The tables of a result folder, as ``tables.md``'s text and ``tables.json``'s data, from its runs alone.

    Raises:
        ValueError: a folder without any evolve run, comparison or ablation.
    """
    folder = Path(folder)
    meta = OmegaConf.to_container(OmegaConf.load(folder / "result.yaml")) if (folder / "result.yaml").is_file() else {}
    labels = labels_of(folder)
    data: dict[str, Any] = {"result": meta.get("name", folder.name), "env": meta.get("env")}
    lines = [f"# Result `{data['result']}`", ""]
    if meta:
        lines += [
            f"Command: `{meta.get('command', '')}`",
            "",
            f"Budget (ours): {meta.get('budget', '')}",
            "",
            f"Budget (paper): {meta.get('paper_budget', '')}",
            "",
        ]
    if (folder / "evolve").is_dir():
        rows = evolve_rows(folder / "evolve")
        data["evolve"] = rows
        lines += [
            "## Evolve, per GP seed",
            "",
            "| GP seed | best program | fitness | F_post of the best | generations | frames |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        lines += [
            f"| {r['seed']} | `{short(r['infix'])}` | {r['fitness']:.4g} | {r['best_F_post']:.4g} "
            f"| {r['generations']} | {r['frames']:,} |"
            for r in rows
        ]
        lines.append("")
    for name, learner in COMPARISONS.items():
        if not journal_of(folder / name).is_file():
            continue
        cfg, runs = comparison_runs(folder / name)  # one read of the journal: Blackjack's holds ~700k episodes
        summary = _summary(cfg, runs, labels)
        data[name] = {
            "learner": learner,
            "seeds": int(cfg["seeds"]),
            "eval_episodes": int(cfg["eval_episodes"]),
            "frames": cfg["algo"].get("frames"),
            "rewards": summary,
        }
        text = markdown(
            for_table2(summary), str(cfg["env"]["name"]), learner, int(cfg["seeds"]), float(cfg.get("threshold", 0.9))
        )
        title = f"## {learner}: {cfg['algo'].get('frames')} frames, {cfg['eval_episodes']} evaluation episodes per seed"
        lines += [title, "", *text.splitlines()[2:], ""]
    if "evolve" in data:
        lines += chosen_lines(data["evolve"], data.get("compare", {}).get("rewards"))
    if (folder / "ablation").is_dir():
        spec = meta.get("ablation", {})
        level = spec.get("level")
        if level is not None:
            level = float(level)
            abl = ablation_summary(folder / "ablation", level)
            data["ablation"] = {"level": level, "modes": abl}
            lines += ablation_lines(level, abl)
        arms = arms_validation(folder / "ablation", list(spec.get("arms") or spec.get("modes") or []))
        if arms is not None:
            data["arms"] = arms
            lines += arms_lines(arms)
    if len(data) == 2:
        raise ValueError(f"{folder} holds no evolve run, comparison or ablation")
    return "\n".join(lines).rstrip("\n") + "\n", data


def write_tables(folder: str | Path) -> dict[str, Any]:
    """Write ``tables.md``, ``tables.json`` and ``tables.csv`` (one row per comparison and reward); the data."""
    folder = Path(folder)
    text, data = result_tables(folder)
    atomic_write_text(folder / "tables.md", text)
    write_json(folder / "tables.json", data)
    rows = [
        [
            name,
            s["label"],
            s["seeds"],
            s["F_post"]["mean"],
            s["F_post"]["low"],
            s["F_post"]["high"],
            s["tac"],
            *(
                ("", "", "", "", "")
                if vs is None
                else (vs["seed_pvalue"], vs["paired_pvalue"], vs["seeds_won"], vs["verdict"], vs["pvalue"])
            ),
        ]
        for name in COMPARISONS
        if name in data
        for s in data[name]["rewards"].values()
        for vs in [s["vs_reference"]]
    ]
    head = ["comparison", "reward", "seeds", "F_post", "F_post_low", "F_post_high", "TAC"]
    head += ["p_seeds", "p_paired_seeds", "seeds_won", "verdict", "p_pooled_episodes"]
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows([head, *rows])  # quotes a label with a comma
    atomic_write_text(folder / "tables.csv", out.getvalue())
    return data


def result_figures(folder: str | Path, task: Task | None = None) -> list[Path]:
    """The PNGs of a result folder (learning curves per learner in panels, TAC, penalty violins, ablation).

    ``task`` is the task the result trained on: its metric's bounds clip the bands, and its metrics' units
    label the axes (none without it).
    """
    folder = Path(folder)
    metric, reported_metrics = (task.metric, task.reported) if task is not None else (Metric(), {})
    bounds = metric.bounds
    labels, data = labels_of(folder), json.loads((folder / "tables.json").read_text())
    loaded = {n: comparison_runs(folder / n) for n in COMPARISONS if n in data}
    env = data.get("env") or data["result"]
    written = []
    # one row per learner: the evolved reward against the original, the rest beside, the finals per seed
    rows = {f"{env}: {COMPARISONS[n]}": comparison_row(c["rewards"], runs, labels) for n, (c, runs) in loaded.items()}
    rows = {k: v for k, v in rows.items() if v.main}
    if rows:
        ylabel = metric.axis("training fitness M") + ", smoothed over 5 episodes"
        written.append(plot_comparison(rows, folder / "learning_curves.png", bounds=bounds, smooth=5, ylabel=ylabel,
                                       final_ylabel=metric.axis("F_post")))  # fmt: skip
    if "compare" in data:
        tacs = {s["label"]: s["tac"] for s in data["compare"]["rewards"].values()}
        written.append(
            plot_tac(
                tacs,
                folder / "tac.png",
                title=f"{env}: TAC per reward (pooled evaluation episodes)",
                legend=False,
                figsize=(max(6.0, 1.3 * len(tacs)), 4.5),
            )
        )
        _, runs = loaded["compare"]
        rewards = data["compare"]["rewards"]
        labels = {r: s["label"] for r, s in rewards.items()}
        costs = {k: v for k, v in episode_values(runs, labels, "penalty").items() if v and np.ptp(v) > 0}
        # the penalty costs, and each metric the task reports beside M (e.g. Bipedal Walker's hull_distance)
        reported = sorted({name for s in rewards.values() for name in s.get("reported", {})})
        violins = {"control_cost": ("episode control cost", "penalty cost", costs)} if costs else {}
        for name in reported:
            axis = reported_metrics.get(name, Metric()).axis(f"episode {name}")
            violins[name] = (axis, name, episode_values(runs, labels, name))
        for stem, (ylabel, what, values) in violins.items():
            written.append(
                plot_violins(
                    values,
                    folder / f"{stem}.png",
                    ylabel=ylabel,
                    figsize=(max(6.0, 1.3 * len(values)), 4.5),
                    title=f"{env}: {what} per evaluation episode",
                    legend=False,  # the tick labels name each violin; a legend covered the tallest
                )
            )
    if "arms" in data:  # what each arm's search hands back, per GP seed
        ylabel = metric.axis("F_post on the validation seeds")
        written.append(plot_arms(data["arms"], folder / "arms.png", f"{env}: the arms' validated outcome", ylabel))
    if "ablation" in data:  # the F_train ablation: the search's progress per mode, best F_post so far
        curves = {}
        for arm in data["ablation"]["modes"]:
            seeds = []
            for d in seed_dirs(folder / "ablation" / arm):
                book = logbook(d / "logbook.csv")
                post = np.fmax.accumulate(np.array([float(r["best_F_post"]) for r in book]))
                seeds.append((np.array([float(r["gen"]) for r in book]), np.nan_to_num(post, nan=0.0)))
            curves[f"fitness.mode={arm}"] = seeds
        written.append(
            plot_curve_panels(
                {f"{env}: F_train ablation": curves},
                folder / "ablation.png",
                bounds=bounds,
                xlabel="generation",
                ylabel=metric.axis("best F_post so far"),
                level=data["ablation"]["level"],
            )
        )
    return written


def _beside_paper(table: list[str], envs: list[str]) -> list[str]:
    """Our Table II rows, each followed by the paper's row of that environment (in our column order)."""
    columns = [c.strip() for c in table[0].strip("|").split("|")][1:]
    out = table[:2]
    for env, row in zip(envs, table[2:], strict=True):
        name = row.split("|")[1].strip()
        out.append(row.replace(f"| {name} |", f"| {name} (ours) |", 1))
        paper = dict(zip(PAPER_COLUMNS, PAPER_TABLE2.get(env, ()), strict=False))
        cells = [f"{paper[c]:.4f}" if c in paper else "—" for c in columns]
        out.append(f"| {name} (paper) | " + " | ".join(cells) + " |")
    return out


def table2_book(root: str | Path) -> Path:
    """``<root>/table2.md``: our TAC per environment and method (each result's ``tables.json``) beside the paper's."""
    root = Path(root)
    rows, used = {}, []
    for path in sorted(root.glob("*/tables.json")):
        data = json.loads(path.read_text())
        if "compare" in data and data.get("env") and data["env"] not in rows:
            rows[data["env"]] = for_table2(data["compare"]["rewards"])
            used.append((data["env"], path.parent.name, data["compare"]["seeds"], data["compare"]["frames"]))
    lines = [
        "# Table II: Task Alignment Coefficient per environment and method",
        "",
        "Ours: pooled TAC over every evaluation episode of every training seed of the result's PPO comparison",
        "(`<result>/tables.json`); the highest of a row in bold. The paper's values are below.",
        "",
    ]
    if rows:
        lines += [
            f"- {env}: `{name}/`, {seeds} seeds, {frames} frames per training" for env, name, seeds, frames in used
        ]
        lines += ["", "Each of our rows is followed by the paper's (its columns; — where it has none).", ""]
        lines += [*_beside_paper(table2(rows).rstrip("\n").splitlines(), list(rows)), ""]
    else:
        lines += ["No result with a comparison is committed yet.", ""]
    lines += [
        "## The paper's Table II",
        "",
        "| Environment | " + " | ".join(PAPER_COLUMNS) + " |",
        "| --- |" + " --- |" * len(PAPER_COLUMNS),
    ]
    for env, values in PAPER_TABLE2.items():
        lines.append(f"| {env} | " + " | ".join(f"{v:.4f}" for v in values) + " |")
    atomic_write_text(root / "table2.md", "\n".join(lines) + "\n")
    return root / "table2.md"

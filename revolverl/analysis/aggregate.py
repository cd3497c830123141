"""The results book across tasks: probability of improvement and IQM of normalised scores (rliable).

Agarwal et al., "Deep RL at the Edge of the Statistical Precipice" (NeurIPS 2021) ask for
aggregates over tasks with interval estimates from a stratified bootstrap, not means of a few
seeds. Over the book's tasks (one PPO comparison per environment, the result folder
:func:`revolverl.analysis.book.table2_book` uses, read from its ``tables.json``):

* **Probability of improvement** of the evolved reward over the original, per task:
  ``P(X > Y)`` for a random seed of each (the Mann-Whitney U over ``n_x n_y``, ties half), by
  ``rliable.metrics.probability_of_improvement``; averaged over the tasks, each task weighing the
  same. Its interval: a stratified bootstrap that resamples each reward's seeds within each task,
  independently (rliable's ``StratifiedIndependentBootstrap`` scheme).
* **IQM** (interquartile mean, ``rliable.metrics.aggregate_iqm``) of each method's per-seed F_post,
  normalised per task: by the metric's bounds where it has both (the task's ``Metric.bounds``, which
  ``result.yaml`` records: Blackjack [-1, 1], Inverted Pendulum and Inverted Double Pendulum [0, 1]), otherwise min-max
  over every reward's per-seed F_post in that task's comparison (0 the worst seed of any reward,
  1 the best). Its interval: a stratified bootstrap resampling each task's seeds.
* **Different seed counts** (Blackjack 10, the others 5): every seed a task has is used. The
  probability of improvement is computed per task and then averaged, so each task counts once
  whatever its seeds; the IQM pools every (task, seed) score, so a task counts by its seeds
  (Blackjack's 10 of 45). The bootstrap resamples within each task at that task's own count.

rliable's own bootstrap classes need one array of ``(runs, tasks)``, so the same number of runs per
task, and draw from numpy's global random state; the bootstrap here is theirs per task, ragged,
from one seeded ``numpy.random.Generator``: the same ``seed`` and ``reps`` give the same file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from revolverl.analysis.comparison_tables import TABLE2_ENVS, table2_column
from revolverl.analysis.plots import new_figure, save_figure
from revolverl.runtime.files import atomic_write_text, write_json

REPS = 2000  # bootstrap replicates of the book's aggregate: intervals to about +-0.01, seconds to compute
SEED = 0
EVOLVED, ORIGINAL = "RevolveRL", "PPO (orig. reward)"  # the Table II names of the two rewards compared


def _rliable_metrics():
    # rliable is an optional dependency (the dev extra): only the book's aggregate needs it
    from rliable import metrics

    return metrics


def task_scores(folder: str | Path) -> dict[str, Any]:
    """One result folder's per-seed F_post per method (Table II names), the bounds and how they normalise.

    Returns:
        ``env``, ``result``, ``bounds`` (of ``result.yaml``; None where it has none), ``normalised_by``
        (``bounds`` or ``min-max``), ``low`` and ``high`` (the range mapped to [0, 1]), ``scores``
        (method -> per-seed F_post) and ``normalised`` (the same mapped by low and high).

    Examples:
        >>> import tempfile
        >>> d = Path(tempfile.mkdtemp())
        >>> per_seed = lambda *v: {"seed": list(range(len(v))), "F_post": list(v)}
        >>> _ = (d / "tables.json").write_text(json.dumps({"env": "x", "compare": {"rewards": {
        ...     "original": {"label": "original", "F_post_per_seed": per_seed(1.0, 3.0)},
        ...     "expr:a": {"label": "evolved: a", "F_post_per_seed": per_seed(2.0, 5.0)}}}}))
        >>> s = task_scores(d)
        >>> s["normalised_by"], s["low"], s["high"], s["normalised"]["RevolveRL"].tolist()
        ('min-max', 1.0, 5.0, [0.25, 1.0])
    """
    folder = Path(folder)
    data = json.loads((folder / "tables.json").read_text())
    meta = OmegaConf.to_container(OmegaConf.load(folder / "result.yaml")) if (folder / "result.yaml").is_file() else {}
    rewards = data["compare"]["rewards"]
    programs = sum(s["label"].startswith("evolved") for s in rewards.values())
    scores = {}
    for key, s in rewards.items():
        program = key.startswith(("expr:", "file:")) and s["label"].startswith("evolved")
        name = table2_column(key, programs) if program or not key.startswith(("expr:", "file:")) else s["label"]
        scores[name] = np.asarray(s["F_post_per_seed"]["F_post"], dtype=float)
    bounds = meta.get("bounds")
    if bounds is not None and None not in bounds:
        low, high, how = float(bounds[0]), float(bounds[1]), "bounds"
    else:
        every = np.concatenate(list(scores.values()))
        low, high, how = float(every.min()), float(every.max()), "min-max"
    span = high - low if high > low else 1.0
    return {
        "env": data["env"],
        "result": folder.name,
        "bounds": bounds,
        "normalised_by": how,
        "low": low,
        "high": high,
        "scores": scores,
        "normalised": {m: (v - low) / span for m, v in scores.items()},
    }


def book_tasks(root: str | Path) -> list[dict[str, Any]]:
    """:func:`task_scores` of each environment's first result with a PPO comparison (as ``table2.md``).

    A comparison without both one evolved program and the original reward is left out.
    """
    seen, out = set(), []
    for path in sorted(Path(root).glob("*/tables.json")):
        data = json.loads(path.read_text())
        if "compare" in data and data.get("env") and data["env"] not in seen:
            seen.add(data["env"])
            scores = task_scores(path.parent)
            if EVOLVED in scores["scores"] and ORIGINAL in scores["scores"]:
                out.append(scores)
    return out


def _interval(replicates: np.ndarray, confidence: float) -> list[float]:
    alpha = (1.0 - confidence) / 2.0
    return [float(x) for x in np.quantile(replicates, [alpha, 1.0 - alpha])]


def _resample(values: np.ndarray, reps: int, rng: np.random.Generator) -> np.ndarray:
    # [reps, n]: each row the seeds of one bootstrap replicate, drawn with replacement within the task
    return values[rng.integers(0, values.size, size=(reps, values.size))]


def aggregate(
    tasks: list[dict[str, Any]], reps: int = REPS, seed: int = SEED, confidence: float = 0.95
) -> dict[str, Any]:
    """Probability of improvement (evolved over original) per task and averaged, and each method's IQM.

    Args:
        tasks: :func:`task_scores` per task.
        reps: bootstrap replicates.
        seed: seed of the bootstrap's ``numpy.random.Generator``.
        confidence: the intervals' level.

    Returns:
        ``probability_of_improvement``: per env ``{"value", "interval", "seeds"}`` and ``average``;
        ``iqm``: per method present in every task ``{"value", "interval"}``; the settings.

    Examples:
        >>> a = {"env": "a", "scores": {"RevolveRL": np.array([2.0, 3]), "PPO (orig. reward)": np.array([0.0, 1])}}
        >>> a["normalised"] = {m: v / 3 for m, v in a["scores"].items()}
        >>> out = aggregate([a], reps=100)
        >>> out["probability_of_improvement"]["a"]["value"], out["iqm"]["RevolveRL"]["value"]
        (1.0, 0.8333333333333333)
    """
    metrics = _rliable_metrics()
    rng = np.random.default_rng(seed)

    def poi(x: np.ndarray, y: np.ndarray) -> float:
        return float(metrics.probability_of_improvement(x[:, None], y[:, None]))

    per_task, replicates = {}, []
    for t in tasks:
        x, y = t["scores"][EVOLVED], t["scores"][ORIGINAL]
        xs, ys = _resample(x, reps, rng), _resample(y, reps, rng)
        boot = np.array([poi(a, b) for a, b in zip(xs, ys, strict=True)])
        replicates.append(boot)
        per_task[t["env"]] = {"value": poi(x, y), "interval": _interval(boot, confidence), "seeds": [x.size, y.size]}
    average = np.mean(replicates, axis=0)  # replicate r of the average: the mean of every task's replicate r
    per_task["average"] = {
        "value": float(np.mean([v["value"] for v in per_task.values()])),
        "interval": _interval(average, confidence),
        "seeds": [sum(v["seeds"][0] for v in per_task.values()), sum(v["seeds"][1] for v in per_task.values())],
    }
    common = [m for m in tasks[0]["normalised"] if all(m in t["normalised"] for t in tasks)]
    iqm = {}
    for m in common:
        pooled = np.concatenate([t["normalised"][m] for t in tasks])
        boot = np.concatenate([_resample(t["normalised"][m], reps, rng) for t in tasks], axis=1)
        values = np.array([metrics.aggregate_iqm(row) for row in boot])
        iqm[m] = {"value": float(metrics.aggregate_iqm(pooled)), "interval": _interval(values, confidence)}
    return {
        "reps": reps,
        "seed": seed,
        "confidence": confidence,
        "probability_of_improvement": per_task,
        "iqm": iqm,
        "tasks": {
            t["env"]: {k: t.get(k) for k in ("result", "bounds", "normalised_by", "low", "high")}
            | {"seeds": {m: int(v.size) for m, v in t["scores"].items()}}
            for t in tasks
        },
    }


def plot_aggregate(agg: dict[str, Any], path: str | Path, dpi: int = 150) -> Path:
    """The book's aggregate figure: probability of improvement per task and averaged (left), IQM per method (right).

    Examples:
        >>> import tempfile
        >>> agg = {"probability_of_improvement": {"taxi": {"value": 1.0, "interval": [1.0, 1.0], "seeds": [5, 5]},
        ...        "average": {"value": 1.0, "interval": [1.0, 1.0], "seeds": [5, 5]}},
        ...        "iqm": {"RevolveRL": {"value": 0.9, "interval": [0.8, 1.0]}}, "confidence": 0.95, "reps": 10}
        >>> plot_aggregate(agg, Path(tempfile.mkdtemp()) / "a.png").name
        'a.png'
    """
    fig = new_figure((13.0, 5.5))
    left, right = fig.subplots(1, 2, width_ratios=[1.1, 1.0])
    level = f"{agg['confidence']:.0%}"
    poi = agg["probability_of_improvement"]
    names = [e for e in poi if e != "average"]
    labels = [f"{TABLE2_ENVS.get(e, e.replace('_', ' ').title())} ({poi[e]['seeds'][0]} seeds)" for e in names]
    ys = np.arange(len(names))[::-1] + 1.0

    def bars(ax: Any, y: np.ndarray, cells: list[dict[str, Any]], **kw: Any) -> None:
        v = np.array([c["value"] for c in cells])
        lo, hi = np.array([c["interval"][0] for c in cells]), np.array([c["interval"][1] for c in cells])
        ax.errorbar(v, y, xerr=[v - lo, hi - v], linestyle="none", capsize=4, **{"marker": "o", **kw})

    bars(left, ys, [poi[e] for e in names], color="C0", label=f"per task, {level} stratified-bootstrap interval")
    bars(left, np.array([0.0]), [poi["average"]], color="C3", marker="D", label=f"average over {len(names)} tasks")
    left.axvline(0.5, color="grey", linestyle="--", linewidth=1, label="0.5: no better than a coin flip")
    left.axhline(0.5, color="black", linewidth=0.5)
    left.set_yticks([*ys, 0.0], [*labels, "average"])
    left.set_xlim(-0.02, 1.02)
    left.set_xlabel("P(evolved reward's F_post > original reward's), random seed of each")
    left.set_title("Probability of improvement, evolved over original (PPO)")
    iqm = agg["iqm"]
    methods = list(iqm)
    ym = np.arange(len(methods))[::-1].astype(float)
    bars(right, ym, [iqm[m] for m in methods], color="C2", label=f"IQM, {level} stratified-bootstrap interval")
    right.set_yticks(ym, methods)
    right.set_xlim(-0.02, 1.02)
    right.set_xlabel("IQM of normalised per-seed F_post (0 = task's low, 1 = high)")
    right.set_title(f"IQM per method, every seed of {len(names)} tasks")
    handles = [h for ax in (left, right) for h in ax.get_legend_handles_labels()[0]]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize="small")
    return save_figure(fig, path, dpi, False)


def aggregate_book(root: str | Path, reps: int = REPS, seed: int = SEED) -> dict[str, Any] | None:
    """Write ``<root>/aggregate.json``, ``aggregate.md`` and ``aggregate.png`` from the book's ``tables.json``.

    Returns:
        The :func:`aggregate`, or None (nothing written) where no result compares an evolved program
        with the original reward.
    """
    root = Path(root)
    tasks = book_tasks(root)
    if not tasks:
        return None
    agg = aggregate(tasks, reps=reps, seed=seed)
    write_json(root / "aggregate.json", agg)
    plot_aggregate(agg, root / "aggregate.png")
    atomic_write_text(root / "aggregate.md", aggregate_markdown(agg))
    return agg


def aggregate_markdown(agg: dict[str, Any]) -> str:
    """``aggregate.md``: the two tables of :func:`aggregate` and how they were made."""
    level = f"{agg['confidence']:.0%}"
    poi, iqm = agg["probability_of_improvement"], agg["iqm"]

    def cell(c: dict[str, Any]) -> str:
        return f"{c['value']:.3f} [{c['interval'][0]:.3f}, {c['interval'][1]:.3f}]"

    lines = [
        "# Across tasks: probability of improvement and IQM (rliable)",
        "",
        f"Stratified bootstrap, {agg['reps']} replicates, seed {agg['seed']}; [{level} interval]. Written by",
        "`revolverl.analysis.aggregate.aggregate_book` from each result's `tables.json` (method in its module",
        "docstring): each task's seeds are resampled within the task, each reward's independently.",
        "",
        "## P(evolved reward > original reward), PPO",
        "",
        "| task | seeds (evolved, original) | probability of improvement |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {e} | {c['seeds'][0]}, {c['seeds'][1]} | {cell(c)} |" for e, c in poi.items() if e != "average"]
    lines += [f"| **average over tasks** (each task once) | | **{cell(poi['average'])}** |", ""]
    lines += [
        "## IQM of per-seed F_post, normalised per task",
        "",
        "Every (task, seed) score pooled: a task counts by its seeds (Blackjack 10, the others 5).",
        "",
        "| method | IQM |",
        "| --- | --- |",
    ]
    lines += [f"| {m} | {cell(c)} |" for m, c in iqm.items()]
    lines += ["", "Normalisation per task (to [0, 1]):", ""]
    for e, t in agg["tasks"].items():
        how = "the metric's bounds" if t["normalised_by"] == "bounds" else "min-max over every reward's seeds"
        lines.append(f"- {e} (`{t['result']}/`): {how}, [{t['low']:.4g}, {t['high']:.4g}]")
    return "\n".join(lines) + "\n"

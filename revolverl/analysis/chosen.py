"""The book's evolve tables: each GP seed's search, and the chosen program's figure from search to fresh seeds.

A program picked as the best of many noisy trainings looks better in the search than it is. The
book follows the one program a result hands back through three figures, each measured afresh:

1. its F_post in the search (the training it was selected on: ``evaluations.jsonl.gz``);
2. its advantage over the original reward on the validation seeds, with the verdict
   (``validation.json``, :mod:`revolverl.analysis.selection`);
3. its F_post on the comparison's fresh seeds against the original's, with the seed-level p
   (the comparison's summary).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from revolverl.analysis.selection import Validation
from revolverl.analysis.stats import paired_permutation_test
from revolverl.analysis.summary import ci_dict
from revolverl.evaluation.records import read_journal
from revolverl.runtime.files import atomic_write_text


def seed_dirs(folder: Path) -> list[Path]:
    """An evolve folder's ``seed<s>/`` runs with a logbook, by GP seed."""
    return sorted((d for d in folder.glob("seed*") if (d / "logbook.csv").is_file()), key=lambda d: int(d.name[4:]))


def logbook(path: Path) -> list[dict[str, Any]]:
    """A ``logbook.csv``'s rows, as strings."""
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def search_post(run: Path, key: str) -> float:
    """A program's F_post in the search that selected it: its result at the highest fidelity in the run's journal
    (``evaluations.jsonl.gz``); NaN without the journal (results committed before 2026-12-24)."""
    journal = run / "evaluations.jsonl.gz"
    results = [r for r in read_journal(journal) if r.key == key and r.seed is None] if journal.is_file() else []
    return float(max(results, key=lambda r: r.fidelity).F_post) if results else math.nan


def evolve_rows(folder: Path) -> list[dict[str, Any]]:
    """One row per GP seed (``evolve/seed<s>/``): the program handed back, its fitness, the generations run and,
    where the seed was validated, the chosen program's three figures (:func:`validation_row`)."""
    rows = []
    for d in seed_dirs(folder):
        best = json.loads((d / "best_reward.json").read_text())
        book = logbook(d / "logbook.csv")
        row = {
            "seed": int(d.name[4:]),
            "infix": best["infix"],
            "expression": best["expression"],
            "fitness": float(best["metadata"]["fitness"]),
            "generations": int(book[-1]["gen"]),
            "best_F_post": float(book[-1]["best_F_post"]),
            "frames": int(float(book[-1]["frames"])),
        }
        if "validation" in best["metadata"]:
            row["validation"] = validation_row(d, Validation.from_dict(best["metadata"]["validation"]))
        rows.append(row)
    return rows


def validation_row(run: Path, v: Validation) -> dict[str, Any]:
    """The chosen program of one validated evolve: its simplified form, search F_post, validation figures and
    verdict."""
    c = v.best
    figs = [x for x in c.figures.values() if math.isfinite(x)]
    orig = [v.original[s] for s in v.seeds if math.isfinite(v.original.get(s, math.nan))]
    return {
        "simplified": c.simplified,
        "key": c.key,
        "search_fitness": c.search_fitness,
        "search_F_post": search_post(run, c.key),
        "metric": v.metric,
        "seeds": list(v.seeds),
        "frames": v.frames,
        "figure": float(np.mean(figs)) if figs else math.nan,
        "original": float(np.mean(orig)) if orig else math.nan,
        "advantage": {"mean": c.mean, "low": c.low, "high": c.high},
        "seeds_ahead": int(sum(a > 0 for a in c.advantage)),
        "verdict": v.verdict,
        "candidates": len(v.candidates),
    }


def _num(x: float) -> str:
    return f"{x:.4g}" if math.isfinite(x) else "n/a"


def chosen_lines(rows: list[dict[str, Any]], summary: dict[str, dict[str, Any]] | None) -> list[str]:
    """``tables.md``'s section on the validated seeds: the chosen program's figure from search to fresh seeds.

    Args:
        rows: :func:`evolve_rows`.
        summary: the PPO comparison's summary by reward key (``expr:<expression>``), or None.
    """
    validated = [r for r in rows if "validation" in r]
    if not validated:
        return []
    lines = [
        "## The chosen program, from search to fresh seeds",
        "",
        "Each GP seed hands back the program validation chose. Its F_post in the search (the training it was",
        "selected on), its advantage over the original reward on the validation seeds (mean [95% t-interval],",
        "paired by seed) with the verdict, and, for the program the comparison trained, its F_post on the",
        "comparison's fresh seeds against the original's with the seed-level p.",
        "",
        "| GP seed | chosen program (simplified) | search F_post | validation: program / original | advantage "
        "| verdict | fresh seeds: program / original | p (seeds) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    ref = next(iter(summary.values())) if summary else None  # the comparison's reference: the original
    for r in validated:
        v, a = r["validation"], r["validation"]["advantage"]
        ci = f"{a['mean']:+.4g} [{_num(a['low'])}, {_num(a['high'])}]" if math.isfinite(a["mean"]) else "n/a"
        fresh, p = "not compared", ""
        s = (summary or {}).get(f"expr:{r['expression']}")
        if s is not None and ref is not None:
            fresh = f"{_num(s['F_post']['mean'])} / {_num(ref['F_post']['mean'])}"
            p = f"{s['vs_reference']['seed_pvalue']:.3g} ({s['vs_reference']['verdict']})"
        lines.append(
            f"| {r['seed']} | `{v['simplified']}` | {_num(v['search_F_post'])} | {_num(v['figure'])} / "
            f"{_num(v['original'])} | {ci} | {v['verdict']} ({v['seeds_ahead']}/{len(v['seeds'])} seeds ahead) "
            f"| {fresh} | {p} |"
        )
    return [*lines, ""]


def arms_validation(folder: Path, order: list[str]) -> dict[str, Any] | None:
    """An ablation's arms (``ablation/<arm>/seed<s>/``) by their validated outcome; None where no seed was validated.

    Per arm: each GP seed's chosen program, its F_post on the validation seeds, the original reward's there and the
    advantage, the verdicts; and against the first arm (``order``'s first present, the reference) the exact
    sign-flip test of the chosen programs' validation F_post paired by GP seed (arms share generation 0's random
    trees, as the F_train ablation's modes do: :mod:`revolverl.analysis.ablation`), with the GP seeds ahead.
    """
    names = [a for a in order if (folder / a).is_dir()]
    names += sorted(d.name for d in folder.iterdir() if d.is_dir() and d.name not in names)
    arms = {a: [r for r in evolve_rows(folder / a) if "validation" in r] for a in names}
    arms = {a: rows for a, rows in arms.items() if rows}
    if not arms:
        return None
    ref = next(iter(arms))
    ref_post = {r["seed"]: r["validation"]["figure"] for r in arms[ref]}
    out = {}
    for a, rows in arms.items():
        post = [r["validation"]["figure"] for r in rows]
        entry = {
            "gp_seeds": [r["seed"] for r in rows],
            "programs": [r["validation"]["simplified"] for r in rows],
            "search_F_post": [r["validation"]["search_F_post"] for r in rows],
            "validation_F_post": post,
            "original_F_post": [r["validation"]["original"] for r in rows],
            "advantage": [r["validation"]["advantage"]["mean"] for r in rows],
            "verdicts": [r["validation"]["verdict"] for r in rows],
            "validation_F_post_ci": ci_dict(post),
        }
        paired = [(r["validation"]["figure"], ref_post[r["seed"]]) for r in rows if r["seed"] in ref_post]
        paired = [(x, y) for x, y in paired if math.isfinite(x + y)]
        if a != ref and paired:
            test = paired_permutation_test([x for x, _ in paired], [y for _, y in paired])
            ahead = sum(x > y for x, y in paired)
            entry["vs_reference"] = {"difference": float(test.statistic), "seed_pvalue": float(test.pvalue),
                                     "seeds_ahead": ahead, "seeds_paired": len(paired)}  # fmt: skip
        out[a] = entry
    return {"reference": ref, "arms": out}


def arms_lines(data: dict[str, Any]) -> list[str]:
    """``tables.md``'s section on an ablation's arms (:func:`arms_validation`)."""
    ref = data["reference"]
    lines = [
        "## Arms, by their validated outcome",
        "",
        "Per arm and GP seed, the chosen program's F_post on the validation seeds (`validation F_post`, what the",
        "search hands back), the original reward's under the same arm, and the verdict. Against the reference arm",
        f"(`{ref}`): the mean per-GP-seed difference of the chosen programs' validation F_post and its exact",
        "sign-flip test, paired by GP seed (the arms share generation 0; n pairs cannot go below 2/2^n).",
        "",
        "| arm | GP seeds | chosen programs (simplified) | search F_post | validation F_post | original | "
        "advantage | verdicts | vs reference: difference, p (seeds), seeds ahead |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for a, e in data["arms"].items():
        vs = e.get("vs_reference")
        against = (
            "reference"
            if vs is None
            else f"{vs['difference']:+.4g}, p = {vs['seed_pvalue']:.3g}, {vs['seeds_ahead']}/{vs['seeds_paired']}"
        )
        programs = "; ".join(f"`{short(p, 60)}`" for p in e["programs"])
        lines.append(
            f"| `{a}` | {', '.join(map(str, e['gp_seeds']))} | {programs} | {_nums(e['search_F_post'])} "
            f"| {_nums(e['validation_F_post'])} (mean {_num(e['validation_F_post_ci']['mean'])}) "
            f"| {_nums(e['original_F_post'])} | {_nums(e['advantage'], '+.3g')} | {', '.join(e['verdicts'])} "
            f"| {against} |"
        )
    return [*lines, ""]


def _nums(xs: list[float], spec: str = ".3g") -> str:
    return ", ".join(format(x, spec) if math.isfinite(x) else "n/a" for x in xs)


def short(text: str, n: int = 100) -> str:
    """``text`` cut to ``n`` characters, ``...`` marking the cut (a program's form in a table cell)."""
    return text if len(text) <= n else text[: n - 3] + "..."


def selection_rows(root: Path) -> list[dict[str, Any]]:
    """Per result with validated evolves and a PPO comparison (``<root>/*/tables.json``): the program the
    comparison trained and its three figures (:func:`evolve_rows`, the comparison's summary)."""
    rows = []
    for path in sorted(root.glob("*/tables.json")):
        data = json.loads(path.read_text())
        rewards = data.get("compare", {}).get("rewards", {})
        ref = next(iter(rewards.values()), None)  # the comparison's reference: the original
        for r in data.get("evolve", []):
            s = rewards.get(f"expr:{r['expression']}")
            if "validation" not in r or s is None:
                continue
            v = r["validation"]
            rows.append({"result": path.parent.name, "env": data["env"], "gp_seed": r["seed"],
                         "program": v["simplified"], "search_F_post": v["search_F_post"],
                         "advantage": v["advantage"], "verdict": v["verdict"],
                         "fresh_seeds": ref["F_post_per_seed"]["seed"],
                         "F_post": s["F_post"]["mean"], "original_F_post": ref["F_post"]["mean"],
                         "seed_pvalue": s["vs_reference"]["seed_pvalue"],
                         "fresh_verdict": s["vs_reference"]["verdict"]})  # fmt: skip
    return rows


def selection_book(root: str | Path) -> Path | None:
    """``<root>/selection.md``: per validated result, the chosen program from search to fresh seeds
    (:func:`selection_rows`); None (nothing written) where no result is validated yet."""
    root = Path(root)
    rows = selection_rows(root)
    if not rows:
        return None
    lines = [
        "# The chosen program of each validated result, from search to fresh seeds",
        "",
        "Per result: the program the comparison trained (the GP seed's with the highest validation advantage),",
        "its F_post in the search that selected it, its advantage over the original reward on the validation",
        "seeds (mean [95% t-interval]) with the verdict the search printed, and its F_post on the comparison's",
        "fresh seeds against the original's, with the seed-level exact permutation p and its verdict (α = 0.05).",
        "Written by `revolverl.analysis.chosen.selection_book` from the results' `tables.json`.",
        "",
        "| result | chosen program (simplified) | search F_post | validation advantage | validation verdict "
        "| fresh seeds | F_post: program / original | p (seeds) | verdict |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        a, seeds = r["advantage"], r["fresh_seeds"]
        ci = f"{a['mean']:+.3g} [{_num(a['low'])}, {_num(a['high'])}]"
        lines.append(
            f"| `{r['result']}` (GP seed {r['gp_seed']}) | `{short(r['program'], 80)}` | {_num(r['search_F_post'])} "
            f"| {ci} | {r['verdict']} | {min(seeds)}-{max(seeds)} | {_num(r['F_post'])} / {_num(r['original_F_post'])} "
            f"| {r['seed_pvalue']:.3g} | {r['fresh_verdict']} |"
        )
    atomic_write_text(root / "selection.md", "\n".join(lines) + "\n")
    return root / "selection.md"

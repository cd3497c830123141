"""The F_train ablation's tables: per fitness mode, the generations the search takes to reach a level of F_post
and the best F_post of its run, and each mode against the search without F_train, paired by GP seed.

The arms of one GP seed share generation 0 (the same seed draws the same random programs), so the seed is
the unit of replication and the arms are compared pair by pair: exact sign-flip tests over the GP seeds
(:func:`~revolverl.analysis.stats.paired_permutation_test`), which cannot go below ``2 / 2^n`` on ``n``
seeds. A seed that never reached the level counts as reaching it one generation after its last: a
censored value, so the test stays exact, and the difference understates the saving of a mode whose
reference arm never reached the level (and overstates it the other way round). F_post is each generation's
best program's by the mode's own fitness (the logbook's ``best_F_post``): under ``total`` the program ranked
first by F_train + F_post, which need not hold the population's highest F_post.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from revolverl.analysis.chosen import logbook, seed_dirs
from revolverl.analysis.comparison_tables import fmt_ci
from revolverl.analysis.stats import paired_permutation_test
from revolverl.analysis.summary import ci_dict

REFERENCE_MODE = "post"  # the search without F_train: what the paper's "with F_train" is measured against


def generations_to_level(logbook: list[dict[str, Any]], level: float, column: str = "best_F_post") -> float:
    """The first generation whose best-so-far ``column`` reaches ``level``; ``inf`` if none does.

    Examples:
        >>> rows = [{"gen": 0, "best_F_post": 1.0}, {"gen": 1, "best_F_post": 5.0}, {"gen": 2, "best_F_post": 3.0}]
        >>> generations_to_level(rows, 4.0), generations_to_level(rows, 9.0)
        (1.0, inf)
    """
    best = -math.inf
    for row in logbook:
        value = float(row[column])
        best = max(best, value) if math.isfinite(value) else best
        if best >= level:
            return float(row["gen"])
    return math.inf


def _paired(mode: dict[str, Any], ref: dict[str, Any]) -> dict[str, Any] | None:
    at = {s: i for i, s in enumerate(ref["gp_seeds"])}
    pairs = [(i, at[s]) for i, s in enumerate(mode["gp_seeds"]) if s in at]
    pairs = [(i, j) for i, j in pairs if math.isfinite(mode["final_per_seed"][i] + ref["final_per_seed"][j])]
    if not pairs:
        return None

    def coded(arm: dict[str, Any], i: int) -> float:  # never reached: one generation after the last
        g = arm["generations_per_seed"][i]
        return g if math.isfinite(g) else arm["last_generation"][i] + 1.0

    gens = paired_permutation_test([coded(mode, i) for i, _ in pairs], [coded(ref, j) for _, j in pairs])
    a, b = [mode["final_per_seed"][i] for i, _ in pairs], [ref["final_per_seed"][j] for _, j in pairs]
    final = paired_permutation_test(a, b)
    return {
        "seeds_paired": len(pairs),
        "generations": {"difference": gens.statistic, "pvalue": gens.pvalue},
        "final_F_post": {"difference": final.statistic, "pvalue": final.pvalue},
        "seeds_ahead": sum(x > y for x, y in zip(a, b, strict=True)),
    }


def ablation_summary(folder: Path, level: float) -> dict[str, dict[str, Any]]:
    """Per fitness mode (``ablation/<mode>/``): generations to reach ``level`` of F_post, the best F_post of the
    run, and (``vs_reference``) the paired tests against :data:`REFERENCE_MODE` where both were run."""
    out = {}
    for mode in sorted(d.name for d in folder.iterdir() if d.is_dir()):
        dirs = seed_dirs(folder / mode)
        books = [logbook(d / "logbook.csv") for d in dirs]
        gens = [generations_to_level(b, level) for b in books]
        final = [
            max((float(r["best_F_post"]) for r in b if math.isfinite(float(r["best_F_post"]))), default=math.nan)
            for b in books
        ]
        out[mode] = {
            "seeds": len(books),
            "gp_seeds": [int(d.name[4:]) for d in dirs],
            "reached": sum(math.isfinite(g) for g in gens),
            "generations": ci_dict(gens),
            "generations_per_seed": gens,
            "last_generation": [float(b[-1]["gen"]) if b else math.nan for b in books],
            "final_F_post": ci_dict(final),
            "final_per_seed": final,
        }
    if REFERENCE_MODE in out:
        for mode, arm in out.items():
            if mode != REFERENCE_MODE:
                arm["vs_reference"] = _paired(arm, out[REFERENCE_MODE])
    return out


def _gens(g: float) -> str:
    return "never" if math.isinf(g) else f"{g:g}"


def ablation_lines(level: float, modes: dict[str, dict[str, Any]]) -> list[str]:
    """The markdown of :func:`ablation_summary`: per mode, then per GP seed, then the paired tests."""
    seeds = sorted({s for a in modes.values() for s in a["gp_seeds"]})
    lines = [
        f"## F_train ablation: generations until the best F_post so far reaches {level:g}",
        "",
        "F_post is that of each generation's best program by the mode's own fitness (the logbook's `best_F_post`):",
        "what the search would hand back, not the population's highest F_post. Mean [95% t-interval] over the GP",
        "seeds that reach the level; the best F_post of the run over every GP seed.",
        "",
        "| fitness.mode | GP seeds | reached | generations to level | best F_post of the run |",
        "| --- | --- | --- | --- | --- |",
        *(
            f"| `{m}` | {a['seeds']} | {a['reached']} | {fmt_ci(a['generations'], interval=True)} "
            f"| {fmt_ci(a['final_F_post'], interval=True)} |"
            for m, a in modes.items()
        ),
        "",
        "Per GP seed: generations to the level, and the best F_post of the run.",
        "",
        "| fitness.mode | " + " | ".join(f"seed {s}" for s in seeds) + " |",
        "| --- |" + " --- |" * len(seeds),
    ]
    for m, a in modes.items():
        at = dict(zip(a["gp_seeds"], zip(a["generations_per_seed"], a["final_per_seed"], strict=True), strict=True))
        cells = [f"{_gens(at[s][0])}, {at[s][1]:.4g}" if s in at else "" for s in seeds]
        lines.append(f"| `{m}` | " + " | ".join(cells) + " |")
    tests = {m: a["vs_reference"] for m, a in modes.items() if a.get("vs_reference")}
    if tests:
        lines += [
            "",
            f"Against `{REFERENCE_MODE}` (no F_train), paired by GP seed (the arms share generation 0): Δ is the mean",
            "per-seed difference, p the exact two-sided sign-flip test over the GP seeds (n pairs cannot go below",
            "2/2^n); a seed that never reached the level counts as reaching it one generation after its last.",
            "",
            "| fitness.mode | GP seeds paired | Δ generations to level | p | Δ best F_post | p | seeds ahead |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        lines += [
            f"| `{m}` | {t['seeds_paired']} | {t['generations']['difference']:+.3g} | {t['generations']['pvalue']:.3g} "
            f"| {t['final_F_post']['difference']:+.4g} | {t['final_F_post']['pvalue']:.3g} "
            f"| {t['seeds_ahead']}/{t['seeds_paired']} |"
            for m, t in tests.items()
        ]
    return [*lines, ""]

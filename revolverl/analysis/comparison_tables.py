"""The markdown of a comparison of rewards (``comparison.md``) and the paper's Table II layout of TAC.

They format what :func:`revolverl.analysis.summary.summarize` computed: the per-reward table, each reward
against the reference on the seed as the unit of replication, the metrics a task reports beside M, and TAC
per environment and method in Table II's columns.
"""

from __future__ import annotations

import math
from typing import Any

from revolverl.analysis.summary import ALPHA, reward_label


def fmt_ci(ci: dict[str, float], digits: int = 4, interval: bool = False) -> str:
    """A :func:`ci_dict` for a table: ``mean ± half-width`` (``interval``: ``mean [low, high]``), ``n/a`` if empty.

    Examples:
        >>> from revolverl.analysis.summary import ci_dict
        >>> ci = ci_dict([1.0, 2.0, 3.0])
        >>> fmt_ci(ci), fmt_ci(ci, interval=True), fmt_ci(ci_dict([2.5]))
        ('2 ± 2.5', '2 [-0.4841, 4.484]', '2.5')
    """
    if not ci["n"]:
        return "n/a"
    if ci["n"] == 1 or not math.isfinite(ci["low"]):
        return f"{ci['mean']:.{digits}g}"
    if interval:
        return f"{ci['mean']:.{digits}g} [{ci['low']:.{digits}g}, {ci['high']:.{digits}g}]"
    return f"{ci['mean']:.{digits}g} ± {(ci['high'] - ci['low']) / 2:.2g}"


def _p(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.2g}"


def vs_reference_rows(summary: dict[str, dict[str, Any]]) -> list[str]:
    """The markdown rows (head included) of each reward against the reference: seed-level tests, verdict, pooled p."""
    lines = [
        "| reward | Δ F_post (seed means) | p (seeds, exact) | p (paired seeds) | seeds won "
        f"| verdict (seed-level, α = {ALPHA:g}) | p (pooled episodes) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for s in summary.values():
        vs = s["vs_reference"]
        if vs is None:
            continue
        exact = "" if vs["seed_exact"] or not math.isfinite(vs["seed_pvalue"]) else " (Monte Carlo)"
        lines.append(
            f"| `{s['label']}` | {vs['seed_difference']:+.4g} | {_p(vs['seed_pvalue'])}{exact} "
            f"| {_p(vs['paired_pvalue'])} | {vs['seeds_won']}/{vs['seeds_paired']} | {vs['verdict']} "
            f"| {_p(vs['pvalue'])} |"
        )
    return lines


def reported_rows(summary: dict[str, dict[str, Any]]) -> list[str]:
    """The markdown section of the metrics the task reports beside M (none: no lines), seed-level as F_post's."""
    reference = next(iter(summary.values()))
    lines: list[str] = []
    for name in reference.get("reported", {}):
        lines += [
            "",
            f"Reported beside M: `{name}`, the mean over a seed's evaluation episodes, then over seeds (± the",
            f"half-width of the 95% t-interval); against `{reference['label']}` by the exact permutation test over",
            "the per-seed means, as for F_post.",
            "",
            f"| reward | {name} | Δ (seed means) | p (seeds, exact) | seeds won "
            f"| verdict (seed-level, α = {ALPHA:g}) |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for s in summary.values():
            rep = s["reported"][name]
            vs = rep["vs_reference"]
            tail = "| | | | |" if vs is None else (
                f"| {vs['seed_difference']:+.4g} | {_p(vs['seed_pvalue'])} | {vs['seeds_won']}/{vs['seeds_paired']} "
                f"| {vs['verdict']} |"
            )  # fmt: skip
            lines.append(f"| `{s['label']}` | {fmt_ci(rep['mean'])} {tail}")
    return lines


def markdown(summary: dict[str, dict[str, Any]], env: str, algo: str, seeds: int, threshold: float) -> str:
    """The tables of ``comparison.md``."""
    reference = next(iter(summary))
    lines = [
        f"# Reward comparison on `{env}`",
        "",
        f"{algo} on {seeds} seeds per reward; ± is the half-width of the 95% t-interval over seeds.",
        f"Speed: frames until training fitness first reaches {threshold:.0%} of the way from its start to its",
        "final level (seeds that reach it).",
        "",
        "| reward | F_post | F_train | final training fitness | frames to threshold (reached) "
        "| stability (var. of episodic fitness) | TAC (pooled) | TAC per seed |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for s in summary.values():
        tac_pooled = "n/a" if not math.isfinite(s["tac"]) else f"{s['tac']:.3f}"
        lines.append(
            f"| `{s['label']}` | {fmt_ci(s['F_post'])} | {fmt_ci(s['F_train'])} | {fmt_ci(s['final_train'])} "
            f"| {fmt_ci(s['frames_to_threshold'], 3)} ({s['threshold_reached']}/{s['seeds']}) "
            f"| {fmt_ci(s['stability'], 3)} | {tac_pooled} | {fmt_ci(s['tac_per_seed'], 3)} |"
        )
    if any(s["vs_reference"] for s in summary.values()):
        floor = f"{seeds} pairs cannot go below {2 / 2 ** int(seeds):.3g}"  # the sign-flip test's smallest p
        lines += [
            "",
            f"Against `{summary[reference]['label']}`, the seed the unit of replication: Δ is the difference of the",
            "means of per-seed F_post; p (seeds) the exact two-sided permutation test over per-seed F_post (every",
            "split of the seeds; the verdict's test); p (paired seeds) the exact sign-flip test over the per-seed",
            f"differences on the seeds both trained on ({floor}); seeds won: seeds where the",
            "reward's F_post is higher. p (pooled episodes): every evaluation episode of every seed as one sample,",
            "random permutations; one policy's greedy episodes are near copies, so it overstates the evidence.",
            "",
            *vs_reference_rows(summary),
        ]
    lines += reported_rows(summary)
    failed = {s["label"]: s["failed"] for s in summary.values() if s["failed"]}
    if failed:
        lines += ["", f"Failed trainings (see comparison.json): {failed}"]
    lines += ["", "## TAC in the layout of the paper's Table II", "",
              "Pooled TAC over all evaluation episodes: the correlation of each episode's return under the reward",
              "the policy trained on (a baseline's learned reward) with its end-goal score M. Higher is better.", "",
              table2({env: summary}).rstrip("\n")]  # fmt: skip
    searched = [
        s for s in summary.values() if s["search_frames"]["n"] and s["search_frames"]["mean"] > s["frames"]["mean"]
    ]
    if searched:
        lines += ["", "Environment frames per seed: the final policy's training, and all the method used:", ""]
        lines += [f"- `{s['label']}`: {s['frames']['mean']:.4g} of {s['search_frames']['mean']:.4g}" for s in searched]
    return "\n".join(lines) + "\n"


# the paper's Table II: its method columns in its order, and its names of the environments
TABLE2_METHODS = {"original": "PPO (orig. reward)", "relara": "ReLara", "rosa": "ROSA", "lisr": "LISR", "eorp": "EORP"}
TABLE2_ENVS = {"half_cheetah": "HalfCheetah", "humanoid": "Humanoid Walking", "blackjack": "BlackJack"}


def table2_column(reward: str, programs: int = 1) -> str:
    """The Table II column of a reward: ``RevolveRL`` for an evolved program, the method's name otherwise."""
    if reward.startswith(("file:", "expr:")):
        return "RevolveRL" if programs == 1 else f"RevolveRL ({reward_label(reward)})"
    return TABLE2_METHODS.get(reward, reward_label(reward))


def table2(rows: dict[str, dict[str, dict[str, Any]]]) -> str:
    """TAC per environment (rows) and method (columns) in the layout of the paper's Table II.

    Args:
        rows: per env name, the :func:`summarize` output of its comparison.

    Returns:
        A markdown table: the paper's columns first (RevolveRL, PPO, ReLara, ROSA, LISR,
        EORP; those some row has), then any other reward; the highest TAC of a row in bold.
    """

    def columns(summary: dict[str, dict[str, Any]]) -> dict[str, float]:
        n = sum(r.startswith(("file:", "expr:")) for r in summary)
        return {table2_column(r, n): s["tac"] for r, s in summary.items()}

    per_env = {env: columns(summary) for env, summary in rows.items()}
    seen = list(dict.fromkeys(c for cols in per_env.values() for c in cols))
    paper = [c for c in seen if c.startswith("RevolveRL")] + [c for c in TABLE2_METHODS.values() if c in seen]
    order = paper + [c for c in seen if c not in paper]
    lines = ["| Environment | " + " | ".join(order) + " |", "| --- |" + " --- |" * len(order)]
    for env, cols in per_env.items():
        finite = [v for v in cols.values() if math.isfinite(v)]
        best = max(finite) if finite else math.nan
        cells = []
        for c in order:
            v = cols.get(c, math.nan)
            text = "n/a" if not math.isfinite(v) else f"{v:.4f}"
            cells.append(f"**{text}**" if math.isfinite(v) and v == best else text)
        name = TABLE2_ENVS.get(env, env.replace("_", " ").title())
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"

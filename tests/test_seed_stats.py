"""Seed-level statistics (the book's verdict test) against scipy, the summary's columns, the cross-task aggregate."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats as sps

from revolverl.analysis.aggregate import aggregate, plot_aggregate, task_scores
from revolverl.analysis.comparison_tables import fmt_ci, markdown
from revolverl.analysis.stats import paired_permutation_test, seed_permutation_test, seeds_won
from revolverl.analysis.summary import seed_tests, seed_verdict, summarize
from revolverl.evaluation.records import RunRecord


def _abs_diff(x, y, axis):
    return np.abs(np.mean(x, axis=axis) - np.mean(y, axis=axis))


def scipy_unpaired(x, y) -> float:
    """scipy's exact test of |mean(x) - mean(y)| (our two-sided convention for any group sizes)."""
    return sps.permutation_test(
        (x, y), _abs_diff, permutation_type="independent", alternative="greater", n_resamples=np.inf, vectorized=True
    ).pvalue


def scipy_paired(x, y) -> float:
    return sps.permutation_test(
        (x, y),
        lambda a, b, axis: np.mean(a - b, axis=axis),
        permutation_type="samples",
        n_resamples=np.inf,
        vectorized=True,
    ).pvalue


@pytest.mark.parametrize("sizes", [(5, 5), (10, 10), (4, 6), (3, 7), (2, 2)])
@pytest.mark.parametrize("kind", ["normal", "ties"])
def test_seed_test_equals_scipy_exact(sizes, kind):
    rng = np.random.default_rng(sum(sizes) + len(kind))
    na, nb = sizes
    if kind == "normal":
        x, y = rng.normal(0.8, 1.0, na), rng.normal(0.0, 1.0, nb)
    else:  # integer scores tie often: the tie tolerance must count them as scipy does
        x, y = rng.integers(0, 3, na).astype(float), rng.integers(0, 3, nb).astype(float)
    r = seed_permutation_test(x, y)
    assert r.exact and r.n_permutations == math.comb(na + nb, na)
    assert r.pvalue == pytest.approx(scipy_unpaired(x, y), abs=1e-12)
    assert r.statistic == pytest.approx(x.mean() - y.mean())
    if na == nb:  # the null is symmetric: scipy's default two-sided p (2 x the smaller tail) is the same
        default = sps.permutation_test(
            (x, y), lambda a, b, axis: np.mean(a, axis=axis) - np.mean(b, axis=axis), n_resamples=np.inf
        ).pvalue
        assert r.pvalue == pytest.approx(default, abs=1e-12)


def test_seed_test_smallest_p_of_5_against_5_and_the_issue_cases():
    # the issue's floor: 5 seeds against 5 cannot give less than 2/252
    assert seed_permutation_test([10.0, 11, 12, 13, 14], [0.0, 1, 2, 3, 4]).pvalue == pytest.approx(2 / 252)
    assert seed_permutation_test([0.0, 1, 2, 3, 4], [10.0, 11, 12, 13, 14]).statistic == -10.0
    # the Ant comparison's per-seed F_post (docs/results.md, claim 7): evolved against original, p = 0.024
    evolved, original = [-0.09, -2.27, 1.43, 1.58, -1.26], [3.66, -0.02, 4.98, 4.75, 5.19]
    r = seed_permutation_test(evolved, original)
    assert r.count == 6 and r.pvalue == pytest.approx(6 / 252)
    assert seed_verdict(r.statistic, r.pvalue) == "worse"


def test_seed_test_monte_carlo_beyond_max_exact():
    rng = np.random.default_rng(3)
    x, y = rng.normal(0.7, 1.0, 8), rng.normal(0.0, 1.0, 8)
    exact = seed_permutation_test(x, y)
    mc = seed_permutation_test(x, y, n=100_000, seed=1, max_exact=100)
    assert exact.exact and not mc.exact and mc.n_permutations == 100_000
    sd = math.sqrt(exact.pvalue * (1 - exact.pvalue) / 100_000)
    assert abs(mc.pvalue - exact.pvalue) < 5 * sd + 1e-5
    assert mc.pvalue == seed_permutation_test(x, y, n=100_000, seed=1, max_exact=100).pvalue


@pytest.mark.parametrize("m", [3, 5, 8, 10])
def test_paired_test_equals_scipy_exact(m):
    rng = np.random.default_rng(m)
    x = rng.normal(0.5, 1.0, m)
    y = x - rng.normal(0.6, 1.0, m)
    y[0] = x[0]  # a zero difference: its sign flip changes nothing
    r = paired_permutation_test(x, y)
    assert r.exact and r.n_permutations == 2**m
    assert r.pvalue == pytest.approx(scipy_paired(x, y), abs=1e-12)
    assert r.statistic == pytest.approx(np.mean(x - y))


def test_paired_test_floor_monte_carlo_and_validation():
    # 5 pairs: 32 sign patterns, so the smallest p is 2/32 whatever the data
    assert paired_permutation_test([5.0, 6, 7, 8, 9], [0.0, 0, 0, 0, 0]).pvalue == 0.0625
    rng = np.random.default_rng(0)
    x, y = rng.normal(0.4, 1.0, 12), rng.normal(0.0, 1.0, 12)
    exact = paired_permutation_test(x, y)
    mc = paired_permutation_test(x, y, n=100_000, seed=2, max_exact=16)
    assert not mc.exact and abs(mc.pvalue - exact.pvalue) < 5 * math.sqrt(exact.pvalue / 100_000) + 1e-5
    with pytest.raises(ValueError, match="one length"):
        paired_permutation_test([1.0, 2.0], [1.0])


def test_seeds_won_and_seed_tests_pair_by_seed():
    assert seeds_won([3.0, 1.0, 2.0, 7.0], [2.0, 1.0, 5.0, 6.0]) == 2
    a = {500: 2.0, 501: 3.0, 502: 4.0, 503: 1.0, 504: 9.0}
    b = {501: 1.0, 500: 3.0, 502: 0.0, 503: 0.5}  # seed 504 failed for b; the dict order differs
    t = seed_tests(a, b)
    assert t["seeds_paired"] == 4 and t["seeds_won"] == 3  # 501, 502, 503; 500 lost
    assert t["seed_pvalue"] == pytest.approx(scipy_unpaired(list(a.values()), list(b.values())), abs=1e-12)
    assert t["paired_pvalue"] == pytest.approx(scipy_paired([2.0, 3.0, 4.0, 1.0], [3.0, 1.0, 0.0, 0.5]), abs=1e-12)
    assert t["seed_difference"] == pytest.approx(np.mean(list(a.values())) - np.mean(list(b.values())))


@pytest.mark.parametrize(
    ("shift", "expected"), [(10.0, "better"), (-10.0, "worse"), (0.1, "no difference")], ids=["better", "worse", "tie"]
)
def test_summary_verdict_rests_on_the_seed_test(shift, expected):
    # each seed's 20 greedy episodes are near copies: the pooled test sees 100 vs 100 samples and is
    # confident whenever the means differ; the seed-level test sees 5 vs 5
    rng = np.random.default_rng(7)
    runs = []
    for reward, offset in (("original", 0.0), ("expr:x", shift)):
        for seed in range(500, 505):
            level = float(rng.normal(0.0, 1.0)) + offset
            episodes = (level + rng.normal(0.0, 1e-3, 20)).tolist()
            ep = {"fitness": episodes, "return": episodes}
            runs.append(RunRecord(seed=seed, reward=reward, F_post=float(np.mean(episodes)), episodes=ep))
    summary = summarize(runs, ["original", "expr:x"], n_permutations=2000)
    vs = summary["expr:x"]["vs_reference"]
    assert vs["verdict"] == expected and vs["seed_exact"] and vs["seeds_paired"] == 5
    x = [r.F_post for r in runs if r.reward == "expr:x"]
    y = [r.F_post for r in runs if r.reward == "original"]
    assert vs["seed_pvalue"] == pytest.approx(scipy_unpaired(x, y), abs=1e-12)
    assert vs["seeds_won"] == sum(a > b for a, b in zip(x, y, strict=True))
    assert summary["expr:x"]["F_post_per_seed"] == {"seed": list(range(500, 505)), "F_post": x}
    if expected == "no difference":
        assert vs["seed_pvalue"] > 0.05 and vs["pvalue"] < vs["seed_pvalue"]
    text = markdown(summary, "mock", "PPO", 5, 0.9)
    row = next(line for line in text.splitlines() if line.startswith("| `expr:x` |") and "/5 |" in line)
    assert f"| {vs['seeds_won']}/5 | {expected} |" in row and "p (pooled episodes)" in text


def test_a_reported_metric_is_tabled_and_tested_at_seed_level():
    # a metric the task reports beside M (Bipedal Walker's hull distance): per-seed means of the evaluation
    # episodes, the seed-level test against the reference, a table beside F_post's; absent without one
    runs = []
    for reward, offset in (("original", 0.0), ("expr:x", 3.0)):
        for seed in range(500, 505):
            ep = {"fitness": [-1.0, -1.0], "return": [0.0, 1.0], "hull_distance": [offset + seed - 500, offset + 0.5]}
            runs.append(RunRecord(seed=seed, reward=reward, F_post=-1.0, episodes=ep))
    summary = summarize(runs, ["original", "expr:x"], n_permutations=2000)
    rep = summary["expr:x"]["reported"]["hull_distance"]
    x = [3.0 + (k + 0.5) / 2 for k in range(5)]
    y = [(k + 0.5) / 2 for k in range(5)]
    assert rep["per_seed"] == {"seed": list(range(500, 505)), "value": x}
    assert rep["mean"]["mean"] == pytest.approx(np.mean(x))
    vs = rep["vs_reference"]
    assert vs["seed_pvalue"] == pytest.approx(scipy_unpaired(x, y), abs=1e-12) and vs["verdict"] == "better"
    assert summary["original"]["reported"]["hull_distance"]["vs_reference"] is None
    assert summary["expr:x"]["vs_reference"]["verdict"] == "no difference"  # M itself cannot tell them apart
    text = markdown(summary, "bipedal_walker", "PPO", 5, 0.9)
    assert "Reported beside M: `hull_distance`" in text
    assert f"| `expr:x` | {fmt_ci(rep['mean'])} | +3 | {vs['seed_pvalue']:.2g} | 5/5 | better |" in text
    bare = [RunRecord(seed=r.seed, reward=r.reward, F_post=r.F_post, episodes={"fitness": [-1.0]}) for r in runs]
    plain = summarize(bare, ["original", "expr:x"])
    assert "reported" not in plain["original"]
    assert "Reported beside M" not in markdown(plain, "mock", "PPO", 5, 0.9)


def _task(env, evolved, original, others=None):
    scores = {"RevolveRL": np.asarray(evolved, float), "PPO (orig. reward)": np.asarray(original, float)}
    scores |= {k: np.asarray(v, float) for k, v in (others or {}).items()}
    every = np.concatenate(list(scores.values()))
    low, high = every.min(), every.max()
    return {"env": env, "scores": scores, "normalised": {m: (v - low) / (high - low) for m, v in scores.items()}}


def test_aggregate_probability_of_improvement_by_hand():
    pytest.importorskip("rliable")
    # task a: evolved wins every pair (P = 1); task b, 10 seeds against 10: 60 of 100 pairs won, 10 ties
    b_x = np.array([1.0, 2, 3, 4, 5, 6, 7, 8, 9, 10])
    b_y = np.array([0.5, 2, 2.5, 4.5, 4.9, 6.5, 6.9, 8.5, 9.5, 11])
    by_hand = (np.sum(b_x[:, None] > b_y[None, :]) + 0.5 * np.sum(b_x[:, None] == b_y[None, :])) / 100
    tasks = [_task("a", [5.0, 6, 7, 8, 9], [0.0, 1, 2, 3, 4]), _task("b", b_x, b_y)]
    out = aggregate(tasks, reps=500, seed=0)
    poi = out["probability_of_improvement"]
    assert poi["a"]["value"] == 1.0 and poi["a"]["interval"] == [1.0, 1.0]
    assert poi["b"]["value"] == pytest.approx(by_hand) and poi["b"]["seeds"] == [10, 10]
    assert poi["average"]["value"] == pytest.approx((1.0 + by_hand) / 2)  # each task once, not by seeds
    lo, hi = poi["b"]["interval"]
    assert 0.0 <= lo < by_hand < hi <= 1.0
    # the IQM pools every (task, seed): 15 normalised scores of the evolved reward
    pooled = np.concatenate([t["normalised"]["RevolveRL"] for t in tasks])
    assert out["iqm"]["RevolveRL"]["value"] == pytest.approx(sps.trim_mean(pooled, 0.25))
    assert aggregate(tasks, reps=500, seed=0) == out  # seeded: the book regenerates identically
    assert aggregate(tasks, reps=500, seed=1)["probability_of_improvement"]["b"]["interval"] != poi["b"]["interval"]


def test_task_scores_normalise_by_bounds_or_min_max(tmp_path):
    rewards = {
        "original": {"label": "original", "F_post_per_seed": {"seed": [0, 1], "F_post": [-0.2, 0.0]}},
        "expr:a": {"label": "evolved: a", "F_post_per_seed": {"seed": [0, 1], "F_post": [0.5, 0.1]}},
        "expr:-1.0": {"label": "-1 per step", "F_post_per_seed": {"seed": [0, 1], "F_post": [0.2, 0.3]}},
        "relara": {"label": "relara", "F_post_per_seed": {"seed": [0, 1], "F_post": [0.0, 0.4]}},
    }
    (tmp_path / "tables.json").write_text(json.dumps({"env": "t", "compare": {"rewards": rewards}}))
    s = task_scores(tmp_path)
    assert sorted(s["scores"]) == ["-1 per step", "PPO (orig. reward)", "ReLara", "RevolveRL"]
    assert (s["normalised_by"], s["low"], s["high"]) == ("min-max", -0.2, 0.5)
    assert s["normalised"]["RevolveRL"].tolist() == pytest.approx([1.0, 3 / 7])
    (tmp_path / "result.yaml").write_text("bounds: [-1, 1]\n")
    s = task_scores(tmp_path)
    assert (s["normalised_by"], s["low"], s["high"]) == ("bounds", -1.0, 1.0)
    assert s["normalised"]["PPO (orig. reward)"].tolist() == pytest.approx([0.4, 0.5])
    (tmp_path / "result.yaml").write_text("bounds: [0, null]\n")  # one bound only: min-max
    assert task_scores(tmp_path)["normalised_by"] == "min-max"


def test_aggregate_book_skips_results_without_both_rewards(tmp_path):
    pytest.importorskip("rliable")
    from revolverl.analysis.aggregate import aggregate_book, book_tasks

    def result(name, env, rewards):
        (tmp_path / name).mkdir()
        per_seed = {"seed": [0, 1, 2], "F_post": [1.0, 2.0, 3.0]}
        data = {"env": env, "compare": {"rewards": {k: {"label": v, "F_post_per_seed": per_seed} for k, v in rewards}}}
        (tmp_path / name / "tables.json").write_text(json.dumps(data))

    result("a", "taxi", [("original", "original"), ("relara", "relara")])  # no evolved program
    assert book_tasks(tmp_path) == [] and aggregate_book(tmp_path) is None
    assert not (tmp_path / "aggregate.json").exists()
    result("b", "hopper", [("original", "original"), ("expr:x", "evolved: x")])
    result("c", "hopper", [("original", "original"), ("expr:y", "evolved: y")])  # the env's first result counts
    out = aggregate_book(tmp_path, reps=20)
    assert list(out["tasks"]) == ["hopper"] and out["tasks"]["hopper"]["result"] == "b"
    assert out["probability_of_improvement"]["hopper"]["value"] == 0.5  # equal scores: rliable's tie
    assert {p.name for p in tmp_path.glob("aggregate.*")} == {"aggregate.json", "aggregate.md", "aggregate.png"}


def test_plot_aggregate_writes_a_png(tmp_path):
    pytest.importorskip("rliable")
    from matplotlib.image import imread

    out = aggregate([_task("taxi", [5.0, 6, 7], [0.0, 1, 2]), _task("hopper", [1.0, 2, 3], [1.5, 2.5, 0.5])], reps=50)
    path = plot_aggregate(out, tmp_path / "agg.png")
    h, w = imread(path).shape[:2]
    assert (w, h) == (1950, 825)

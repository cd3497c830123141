"""revolverl.analysis: TAC against scipy, the permutation test against exact enumeration and scipy,
confidence intervals, learning-curve metrics on constructed curves, and the PNG plots."""

import itertools
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread
from scipy import stats as sps

from revolverl.analysis import (
    align_curves,
    bootstrap_ci,
    curve_band,
    final_performance,
    frames_to_threshold,
    mean_ci,
    moving_average,
    permutation_test,
    plot_generations,
    plot_learning_curves,
    plot_tac,
    plot_tree_sizes,
    plot_violins,
    stability,
    tac,
    tac_by_reward,
)
from revolverl.analysis import stats as stats_mod

# ---------------------------------------------------------------- TAC


def _data(kind: str, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    if kind == "continuous":
        x = rng.normal(size=n)
        return x, 0.6 * x + rng.normal(size=n)
    if kind == "ties":  # integer returns and scores, many ties in both and jointly
        x = rng.integers(0, 4, size=n).astype(float)
        return x, x + rng.integers(0, 3, size=n)
    x = rng.integers(-2, 3, size=n).astype(float)  # ties in x only
    return x, rng.normal(size=n) - x


@pytest.mark.parametrize("kind", ["continuous", "ties", "ties_x"])
@pytest.mark.parametrize("n", [2, 3, 17, 200, 3000])
def test_tac_equals_scipy(kind, n):
    rng = np.random.default_rng(n * 7 + len(kind))
    for _ in range(3):
        x, y = _data(kind, n, rng)
        if np.ptp(x) == 0 or np.ptp(y) == 0:
            continue  # constant draws are covered by test_tac_constant_is_nan
        assert tac(x, y) == pytest.approx(sps.pearsonr(x, y).statistic, abs=1e-12)
        assert tac(x, y, method="kendall") == pytest.approx(sps.kendalltau(x, y, variant="b").statistic, abs=1e-12)


def test_tac_pearson_vs_kendall_semantics():
    x = np.linspace(0.1, 5.0, 50)
    y = np.exp(x)  # monotone, not linear: ranks agree perfectly, values do not lie on a line
    assert tac(x, y, method="kendall") == pytest.approx(1.0)
    assert 0.5 < tac(x, y) < 0.95
    assert tac(x, -y, method="kendall") == pytest.approx(-1.0)
    # Pearson TAC ignores affine rescaling of the reward and flips sign with it
    rng = np.random.default_rng(0)
    r, s = rng.normal(size=40), rng.normal(size=40)
    assert tac(1e6 * r + 3.0, s) == pytest.approx(tac(r, s), abs=1e-12)
    assert tac(-2.0 * r, s) == pytest.approx(-tac(r, s), abs=1e-12)


@pytest.mark.parametrize("method", ["pearson", "kendall"])
def test_tac_constant_is_nan(method):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # documented as nan without a warning
        assert math.isnan(tac(np.full(10, -1.0), np.arange(10.0), method=method))
        assert math.isnan(tac(np.arange(10.0), np.full(10, 3.0), method=method))


def test_tac_bad_input_names_the_value():
    with pytest.raises(ValueError, match="5 episodes but task_scores has 4"):
        tac(np.arange(5.0), np.arange(4.0))
    with pytest.raises(ValueError, match="at least 2 episodes, got 1"):
        tac([1.0], [2.0])
    with pytest.raises(ValueError, match=r"task_scores has a non-finite value nan at episode 2"):
        tac([1.0, 2.0, 3.0], [1.0, 2.0, np.nan])
    with pytest.raises(ValueError, match="unknown TAC method 'spearman'; accepted: pearson, kendall"):
        tac([1.0, 2.0], [1.0, 2.0], method="spearman")
    with pytest.raises(ValueError, match=r"program_returns must be 1-D.*\(2, 2\)"):
        tac(np.ones((2, 2)), np.ones(4))


def test_tac_by_reward():
    rng = np.random.default_rng(1)
    y = rng.normal(size=30)
    data = {"original": (y + rng.normal(size=30), y), "evolved": (2 * y + 0.1 * rng.normal(size=30), y)}
    out = tac_by_reward(data, method="kendall")
    assert list(out) == ["original", "evolved"]
    assert out["evolved"] == pytest.approx(tac(*data["evolved"], method="kendall"))
    assert out["evolved"] > out["original"]
    with pytest.raises(ValueError, match="reward 'bad': program_returns has 3 episodes"):
        tac_by_reward({"bad": ([1.0, 2.0, 3.0], [1.0, 2.0])})


# ---------------------------------------------------------------- permutation test


def _exact_two_sided_p(a: np.ndarray, b: np.ndarray) -> float:
    """Exact p over every split of the pooled sample (plain loop, independent of the library)."""
    pooled = np.concatenate([a, b])
    obs = abs(a.mean() - b.mean())
    hits = total = 0
    for idx in itertools.combinations(range(pooled.size), a.size):
        mask = np.zeros(pooled.size, bool)
        mask[list(idx)] = True
        total += 1
        hits += abs(pooled[mask].mean() - pooled[~mask].mean()) >= obs - 1e-9
    return hits / total


def _mc_tolerance(p: float, n: int, sigmas: float = 4.0, samples: int = 1) -> float:
    # binomial standard error of a Monte Carlo p-value (summed over independent estimates), plus the +1 offset
    return sigmas * math.sqrt(samples * p * (1 - p) / n) + samples / (n + 1)


def test_permutation_matches_exact_enumeration_with_ties():
    # integer values: many splits tie with the observation exactly, which a rounding slip would miss
    a = np.array([3.0, 5.0, 4.0, 6.0, 5.0])
    b = np.array([2.0, 4.0, 3.0, 5.0, 3.0, 4.0])
    p_exact = _exact_two_sided_p(a, b)
    assert 0.05 < p_exact < 0.5
    n = 20_000
    res = permutation_test(a, b, n=n, seed=0)
    assert res.statistic == pytest.approx(a.mean() - b.mean())
    assert res.pvalue == (res.count + 1) / (n + 1)
    assert abs(res.pvalue - p_exact) <= _mc_tolerance(p_exact, n)


def test_permutation_chunking_keeps_the_answer(monkeypatch):
    a = np.array([1.2, 0.4, 2.2, 1.9, 0.8])
    b = np.array([0.1, -0.4, 0.9, 0.3, 1.1, -0.2])
    p_exact = _exact_two_sided_p(a, b)
    monkeypatch.setattr(stats_mod, "_CHUNK_ELEMENTS", 64)  # 5 permutations per chunk, last chunk partial
    n = 10_001
    res = permutation_test(a, b, n=n, seed=3)
    assert res.n_permutations == n
    assert abs(res.pvalue - p_exact) <= _mc_tolerance(p_exact, n)


def test_permutation_by_value_counts_matches_exact_enumeration(monkeypatch):
    # the same integer case as above, through the value-count draws (forced: 5 distinct values of 11)
    a = np.array([3.0, 5.0, 4.0, 6.0, 5.0])
    b = np.array([2.0, 4.0, 3.0, 5.0, 3.0, 4.0])
    p_exact = _exact_two_sided_p(a, b)
    monkeypatch.setattr(stats_mod, "_DISTINCT_SHARE", 1)
    n = 20_000
    res = permutation_test(a, b, n=n, seed=0)
    assert res == permutation_test(a, b, n=n, seed=0)
    assert abs(res.pvalue - p_exact) <= _mc_tolerance(p_exact, n)


def test_permutation_by_value_counts_agrees_with_shuffling(monkeypatch):
    # Blackjack-like scores (-1/0/1 per hand, thousands of hands): value counts by default, shuffling forced
    rng = np.random.default_rng(4)
    a = rng.choice([-1.0, 0.0, 1.0], 3000, p=[0.47, 0.09, 0.44])
    b = rng.choice([-1.0, 0.0, 1.0], 3000, p=[0.49, 0.09, 0.42])
    n = 5_000
    counts = permutation_test(a, b, n=n, seed=1)
    monkeypatch.setattr(stats_mod, "_DISTINCT_SHARE", 10**9)
    shuffled = permutation_test(a, b, n=n, seed=2)
    p = 0.5 * (counts.pvalue + shuffled.pvalue)
    assert 0.005 < p < 0.5, (counts, shuffled)  # a regime where the comparison is informative
    assert abs(counts.pvalue - shuffled.pvalue) <= _mc_tolerance(p, n, samples=2)
    assert counts.statistic == shuffled.statistic == pytest.approx(a.mean() - b.mean())


def test_permutation_agrees_with_scipy():
    rng = np.random.default_rng(5)
    a, b = rng.normal(0.45, 1.0, 30), rng.normal(0.0, 1.0, 40)
    n = 20_000
    ours = permutation_test(a, b, n=n, seed=1)
    ref = sps.permutation_test(
        (a, b),
        lambda x, y, axis: np.abs(x.mean(axis=axis) - y.mean(axis=axis)),
        permutation_type="independent",
        vectorized=True,
        n_resamples=n,
        alternative="greater",
        random_state=2,
    )
    p = 0.5 * (ours.pvalue + ref.pvalue)
    assert 0.005 < p < 0.5  # a regime where the comparison is informative
    assert abs(ours.pvalue - ref.pvalue) <= _mc_tolerance(p, n, samples=2)


def test_permutation_uniform_under_null_and_small_under_shift():
    rng = np.random.default_rng(11)
    pvals = np.array(
        [permutation_test(rng.normal(size=10), rng.normal(size=12), n=999, seed=i).pvalue for i in range(300)]
    )
    assert sps.kstest(pvals, "uniform").pvalue > 0.01
    assert abs(np.mean(pvals <= 0.05) - 0.05) <= 3 * math.sqrt(0.05 * 0.95 / pvals.size)
    shifted = permutation_test(rng.normal(2.0, 1.0, 20), rng.normal(0.0, 1.0, 20), n=10_000, seed=0)
    assert shifted.count == 0 and shifted.pvalue == pytest.approx(1 / 10_001)
    assert shifted.statistic > 1.0


def test_permutation_reproducible_and_validated():
    a, b = [1.0, 2.0, 3.5], [0.5, 1.0, 1.5, 2.0]
    assert permutation_test(a, b, n=500, seed=7) == permutation_test(a, b, n=500, seed=7)
    assert permutation_test([2.0, 2.0], [2.0, 2.0, 2.0], n=100, seed=0).pvalue == 1.0
    with pytest.raises(ValueError, match="b is empty"):
        permutation_test([1.0], [])
    with pytest.raises(ValueError, match=r"a has a non-finite value inf at index 1"):
        permutation_test([1.0, np.inf], [1.0])
    with pytest.raises(ValueError, match=r"n \(number of permutations\) must be an integer >= 1, got 0"):
        permutation_test([1.0], [2.0], n=0)


# ---------------------------------------------------------------- confidence intervals


def test_mean_ci_matches_scipy_t_interval():
    rng = np.random.default_rng(2)
    x = rng.normal(3.0, 2.0, size=8)
    ci = mean_ci(x, confidence=0.9)
    lo, hi = sps.t.interval(0.9, x.size - 1, loc=x.mean(), scale=sps.sem(x))
    assert (ci.mean, ci.low, ci.high, ci.n) == (pytest.approx(x.mean()), pytest.approx(lo), pytest.approx(hi), 8)
    grid = rng.normal(size=(5, 4))  # 5 seeds x 4 points
    ci2 = mean_ci(grid)
    lo2, hi2 = sps.t.interval(0.95, 4, loc=grid.mean(0), scale=sps.sem(grid, axis=0))
    np.testing.assert_allclose(ci2.low, lo2)
    np.testing.assert_allclose(ci2.high, hi2)
    np.testing.assert_allclose(mean_ci(grid.T, axis=1).high, hi2)


def test_mean_ci_skips_nan_and_degenerate_counts():
    vals = np.array([[1.0, 5.0, np.nan], [2.0, np.nan, np.nan], [4.0, np.nan, np.nan]])
    ci = mean_ci(vals)
    np.testing.assert_array_equal(ci.n, [3, 1, 0])
    lo, hi = sps.t.interval(0.95, 2, loc=7 / 3, scale=sps.sem([1.0, 2.0, 4.0]))
    assert (ci.low[0], ci.high[0]) == (pytest.approx(lo), pytest.approx(hi))
    assert ci.mean[1] == 5.0 and math.isnan(ci.low[1]) and math.isnan(ci.high[1])
    assert math.isnan(ci.mean[2])
    with pytest.raises(ValueError, match=r"confidence must be in \(0, 1\), got 95"):
        mean_ci([1.0, 2.0], confidence=95)


def test_bootstrap_ci_close_to_t_interval_for_normal_data():
    x = np.random.default_rng(4).normal(10.0, 3.0, size=200)
    boot = bootstrap_ci(x, n_resamples=4000, seed=0)
    t = mean_ci(x)
    assert boot.low < boot.mean < boot.high
    assert boot.high - boot.low == pytest.approx(t.high - t.low, rel=0.15)
    assert bootstrap_ci(x, n_resamples=500, seed=1) == bootstrap_ci(x, n_resamples=500, seed=1)
    assert math.isnan(bootstrap_ci([3.0]).low)


# ---------------------------------------------------------------- learning curves

FRAMES = np.arange(0, 2001, 10, dtype=float)
RAMP = np.minimum(FRAMES / 10.0, 100.0)  # 0 -> 100 by frame 1000, then a plateau


def test_frames_to_threshold_on_constructed_curves():
    # start=0: the literal "90% of final": 90 is first reached at frame 900
    assert frames_to_threshold(FRAMES, RAMP, fraction=0.9, start=0.0) == 900.0
    # default start = mean of the first 10% of frames (frames 0..200 -> 10): threshold 10 + 0.9 * 90 = 91
    assert frames_to_threshold(FRAMES, RAMP) == 910.0
    assert frames_to_threshold(FRAMES, RAMP, fraction=0.5, start=0.0) == 500.0
    # a common external target the curve never reaches: not within the budget
    assert frames_to_threshold(FRAMES, RAMP, final=200.0, start=0.0) == math.inf
    # a curve that should go down (a cost): reaching means going at or below
    assert frames_to_threshold(FRAMES, 100.0 - RAMP, start=100.0) == 900.0
    # no improvement at all: reached at once
    assert frames_to_threshold(FRAMES, np.full(FRAMES.size, 7.0)) == 0.0
    # one lucky early episode crosses the raw threshold; a moving average removes it
    spiky = RAMP.copy()
    spiky[5] = 150.0
    assert frames_to_threshold(FRAMES, spiky, start=0.0) == 50.0
    assert frames_to_threshold(FRAMES, moving_average(spiky, 10), start=0.0) > 900.0


def test_final_performance_and_stability():
    f = np.arange(0, 101, dtype=float)
    assert final_performance(f, f) == pytest.approx(95.0)  # frames >= 90: mean of 90..100
    assert final_performance(f, f, window=1.0) == pytest.approx(50.0)
    # the window counts frames, not episodes: 90 short episodes early, 10 long ones late
    frames = np.r_[np.arange(1, 91), np.arange(100, 1001, 100)].astype(float)
    vals = np.r_[np.zeros(90), np.full(10, 10.0)]
    assert final_performance(frames, vals, window=0.1) == 10.0
    assert stability(f, f) == pytest.approx(np.var(f, ddof=1))
    assert stability(f, f, window=0.5) == pytest.approx(np.var(f[50:], ddof=1))
    plateau = np.r_[np.linspace(0, 100, 50), np.full(51, 100.0)]
    assert stability(f, plateau, window=0.5) == 0.0 < stability(f, plateau)
    assert math.isnan(stability([5.0], [1.0]))
    with pytest.raises(ValueError, match=r"frames must not decrease, but frames\[1\]=5 > frames\[2\]=3"):
        stability([1.0, 5.0, 3.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match=r"window must be a fraction in \(0, 1\], got 0"):
        final_performance(f, f, window=0)


def test_align_curves_interpolates_and_averages_duplicates():
    s1 = (np.array([0.0, 100.0, 200.0, 300.0]), np.array([0.0, 1.0, 2.0, 3.0]))  # y = f / 100
    s2 = (np.array([50.0, 50.0, 250.0]), np.array([1.0, 3.0, 6.0]))  # duplicate frame averaged to 2: y = 1 + f / 50
    grid, vals = align_curves([s1, s2], n_points=5)
    np.testing.assert_allclose(grid, np.linspace(50, 250, 5))
    np.testing.assert_allclose(vals[0], grid / 100)
    np.testing.assert_allclose(vals[1], 1 + grid / 50)
    _, outside = align_curves([s1, s2], grid=[0.0, 300.0])
    np.testing.assert_array_equal(np.isnan(outside), [[False, False], [True, True]])
    with pytest.raises(ValueError, match="frame ranges do not overlap"):
        align_curves([([0.0, 1.0], [0.0, 0.0]), ([2.0, 3.0], [0.0, 0.0])])
    with pytest.raises(ValueError, match="curve 1: 2 frames but 3 values"):
        align_curves([s1, ([0.0, 1.0], [0.0, 1.0, 2.0])])


def test_curve_band_is_t_interval_over_seeds():
    slopes = [1.0, 2.0, 4.0]
    seeds = [(FRAMES, k * FRAMES) for k in slopes]
    band = curve_band(seeds, n_points=11)
    lo, hi = sps.t.interval(0.95, 2, loc=np.mean(slopes), scale=sps.sem(slopes))
    np.testing.assert_allclose(band.mean, np.mean(slopes) * band.frames)
    np.testing.assert_allclose(band.low[1:] / band.frames[1:], lo)
    np.testing.assert_allclose(band.high[1:] / band.frames[1:], hi)
    np.testing.assert_array_equal(band.n_seeds, 3)


# ---------------------------------------------------------------- plots


def _check_png(path: Path, fig, xlabel: str, ylabel: str, legend: list[str]) -> None:
    assert path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert img[..., :3].std() > 0.02  # not a blank canvas
    ax = fig.axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == (xlabel, ylabel)
    assert ax.get_title()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == legend


def test_plot_learning_curves(tmp_path):
    rng = np.random.default_rng(0)
    curves = {
        "original": [(FRAMES, RAMP * 0.5 + rng.normal(0, 5, FRAMES.size)) for _ in range(3)],
        "evolved": [(FRAMES, RAMP + rng.normal(0, 5, FRAMES.size)) for _ in range(3)],
        "single": [(FRAMES, RAMP * 0.8)],  # one seed: mean line, no band
    }
    out, fig = plot_learning_curves(curves, tmp_path / "sub" / "curves.png", smooth=5, return_fig=True)
    _check_png(out, fig, "training frames", "episodic fitness", ["original (n=3)", "evolved (n=3)", "single (n=1)"])
    assert len(fig.axes[0].collections) == 2  # bands only where there are >= 2 seeds
    assert not list(tmp_path.joinpath("sub").glob(".*tmp"))  # atomic write left no temp file


def test_comparison_figure_puts_the_question_first_and_the_seeds_beside(tmp_path):
    """The evolved reward and the original with bands; the rest as thin lines; each seed's F_post as a point."""
    from revolverl.analysis import comparison_row, plot_comparison
    from revolverl.evaluation import RunRecord

    rng = np.random.default_rng(3)
    runs = []
    for reward, gain in (("original", 0.5), ("expr:x_velocity", 1.0), ("no_penalty", 0.7), ("lisr", 0.2)):
        for seed in range(3):
            values = gain * RAMP + rng.normal(0, 2, FRAMES.size)
            curve = [(int(f), float(m), 0.0, 0.0) for f, m in zip(FRAMES, values, strict=True)]
            runs.append(RunRecord(seed=seed, reward=reward, F_post=gain * 100 + seed, curve=curve))
    runs.append(RunRecord(seed=9, reward="lisr", error="boom"))  # a failed training is left out
    labels = {"expr:x_velocity": "evolved: x_velocity"}
    row = comparison_row(["original", "expr:x_velocity", "no_penalty", "lisr"], runs, labels)
    assert list(row.main) == ["original", "evolved: x_velocity"] and list(row.others) == ["no_penalty", "lisr"]
    assert row.finals["lisr"] == [20.0, 21.0, 22.0] and row.reference == "original"
    out, fig = plot_comparison({"hopper: PPO": row}, tmp_path / "c.png", final_ylabel="F_post (m)", return_fig=True)
    main, other, finals = fig.axes
    assert finals.get_ylabel() == "F_post (m)" and finals.yaxis.get_label_position() == "right"
    _check_png(out, fig, "training frames", "training fitness M", ["original (n=3)", "evolved: x_velocity (n=3)"])
    assert len(main.collections) == 2  # a band for each of the two
    assert len(other.collections) == 0 and len(other.get_lines()) == 3  # two means and the original's, no band
    from matplotlib.collections import PathCollection

    points = [c for c in finals.collections if isinstance(c, PathCollection)]  # the scatters, not the mean bars
    assert [len(c.get_offsets()) for c in points] == [3, 3, 3, 3]
    assert sorted(points[3].get_offsets()[:, 1].tolist()) == [20.0, 21.0, 22.0]
    assert [t.get_text() for t in finals.get_xticklabels()] == ["original", "evolved: x_velocity", "no_penalty", "lisr"]
    long = row._replace(finals={"evolved: " + "x" * 30: [1.0]})
    _, fig = plot_comparison({"hopper": long}, tmp_path / "long.png", return_fig=True)
    assert [t.get_text() for t in fig.axes[-1].get_xticklabels()] == ["evolved: " + "x" * 13 + "..."]
    with pytest.raises(ValueError, match="rows is empty"):
        plot_comparison({}, tmp_path / "none.png")


def test_plot_violins_tac_and_paths(tmp_path):
    rng = np.random.default_rng(1)
    costs = {"original": rng.gamma(2.0, 1.0, 300), "evolved": rng.gamma(3.0, 0.5, 300), "no_ctrl": np.zeros(5)}
    out, fig = plot_violins(costs, tmp_path / "violins.png", ylabel="control cost", return_fig=True)
    _check_png(out, fig, "reward", "control cost", ["original (n=300)", "evolved (n=300)", "no_ctrl (n=5)"])
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["original", "evolved", "no_ctrl"]
    _, fig = plot_violins(costs, tmp_path / "bare.png", legend=False, return_fig=True)  # the counts move to the ticks
    assert fig.axes[0].get_legend() is None
    ticks = ["original (n=300)", "evolved (n=300)", "no_ctrl (n=5)"]
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ticks

    tacs = {"original": 0.04, "evolved": [0.95, 0.97, 0.93], "constant": math.nan}
    out, fig = plot_tac(tacs, tmp_path / "tac.png", return_fig=True)
    _check_png(out, fig, "reward", "TAC", ["original", "evolved", "constant"])
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts == ["0.040", "0.950", "n/a"]
    # without return_fig: just the path
    assert plot_tac({"a": 0.5}, tmp_path / "tac2.png") == tmp_path / "tac2.png"
    with pytest.raises(ValueError, match="reward 'empty' has no finite values"):
        plot_violins({"empty": [np.nan]}, tmp_path / "v.png")


@dataclass
class _Row:  # the shape of revolverl.gp.evolution.GenerationStats
    gen: int
    best: float
    mean: float
    std: float
    size_mean: float
    size_max: int


def test_plot_generations_and_tree_sizes(tmp_path):
    rows = [_Row(g, 10.0 + g, 5.0 + g / 2, 2.0, 5.0 + g, 9 + 2 * g) for g in range(1, 11)]
    out, fig = plot_generations(rows, tmp_path / "gens.png", return_fig=True)
    _check_png(out, fig, "generation", "fitness (F_total)", ["best", "population mean", "mean ± std"])
    # logbook.csv read back with csv.DictReader: strings
    csv_rows = [{k: str(v) for k, v in vars(r).items()} for r in rows]
    out, fig = plot_tree_sizes(csv_rows, tmp_path / "sizes.png", return_fig=True)
    _check_png(out, fig, "generation", "tree size (nodes)", ["mean size", "max size"])
    np.testing.assert_allclose(fig.axes[0].lines[1].get_ydata(), [r.size_max for r in rows])
    with pytest.raises(ValueError, match="logbook row 0 lacks size_max"):
        plot_tree_sizes([{"gen": 1, "size_mean": 3.0}], tmp_path / "x.png")
    with pytest.raises(ValueError, match="logbook_rows is empty"):
        plot_generations([], tmp_path / "x.png")

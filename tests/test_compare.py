"""Comparisons (``revolverl.compare``, the recipe) and reports: every file they promise, on real envs, tiny budgets."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _recipes import ROOT, compose_config
from matplotlib.image import imread

import revolverl
from revolverl.evaluation import comparison_seeds, read_journal, search_seeds


def _recipe(name, out, *args, timeout=600):
    cmd = [sys.executable, str(ROOT / "recipes" / f"{name}.py"), *args]
    if name != "report":
        cmd += ["logger.mode=disabled", f"hydra.run.dir={out}"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def _non_blank(path: Path) -> bool:
    img = imread(path)
    return img.ndim == 3 and img.shape[0] > 100 and float(img[..., :3].std()) > 0.02


@pytest.mark.parametrize(
    "env, extra, penalty",
    [
        ("cartpole", ["algo.frames=2048"], False),
        ("taxi", ["algo.num_envs=8", "algo.frames=4096", "algo.frames_per_batch=512"], False),
        (
            "hopper",
            ["algo.frames=2048", "algo.frames_per_batch=512", "eval_episodes=4"],
            True,
        ),  # MuJoCo: control-cost violins
    ],
)
def test_compare_writes_every_file(tmp_path, env, extra, penalty):
    args = [f"env={env}", "rewards=[original,'expr:-1.0']", "seeds=2", "eval_episodes=8", "evaluator=serial",
            "permutations=2000", "logger.mode=disabled", *extra]  # fmt: skip
    cfg = compose_config("compare", args)
    result = revolverl.compare(cfg, out=tmp_path, progress=False)
    journal = read_journal(tmp_path / "runs.jsonl")
    seeds = comparison_seeds(0, 2)
    assert seeds == [500, 501] and result.seeds == seeds
    assert sorted((r.key, r.seed) for r in journal) == sorted((r, s) for r in ("original", "expr:-1.0") for s in seeds)
    episodes = 4 if env == "hopper" else 8
    runs = [r.seeds[0] for r in journal]
    assert all(r.error is None and len(r.post_fitness) == episodes and r.train_fitness for r in runs)
    data = json.loads((tmp_path / "comparison.json").read_text())
    assert data["env"] == env and data["reference"] == "original" and data["seeds"] == seeds
    ours, ref = data["rewards"]["expr:-1.0"], data["rewards"]["original"]
    assert ref["vs_reference"] is None and 0 < ours["vs_reference"]["pvalue"] <= 1
    want = np.mean([r.F_post for r in runs if r.reward == "original"])
    assert ref["F_post"]["n"] == 2 and ref["F_post"]["mean"] == pytest.approx(want)
    assert ref["F_post"]["low"] <= ref["F_post"]["mean"] <= ref["F_post"]["high"]
    # stability: the variance of the fitness of every training episode, as the paper defines it
    want = np.mean([np.var(r.train_fitness, ddof=1) for r in runs if r.reward == "original"])
    assert ref["stability"]["mean"] == pytest.approx(want)
    for s in (ours, ref):
        assert s["tac"] != s["tac"] or -1.0 <= s["tac"] <= 1.0  # nan (constant returns) or a correlation
    md = (tmp_path / "comparison.md").read_text()
    assert "| `original` |" in md and "| `expr:-1.0` |" in md and "TAC (pooled)" in md
    pngs = ["learning_curves.png", "tac.png"] + (["control_cost.png"] if penalty else [])
    for name in pngs:
        assert _non_blank(tmp_path / name), name
    assert (tmp_path / "control_cost.png").exists() == penalty


COMPARE = ["env=mock", "seeds=1", "eval_episodes=4", "evaluator=serial", "permutations=100", "algo.frames=1024",
           "algo.frames_per_batch=512", "logger.mode=disabled"]  # fmt: skip


def test_compare_resume_keeps_finished_trainings_and_bad_input(tmp_path):
    first = _recipe("compare", tmp_path, "rewards=[original]", *COMPARE)
    assert first.returncode == 0, first.stderr[-2000:]
    before = (tmp_path / "runs.jsonl").read_text()
    resumed = _recipe("compare", tmp_path / "unused", f"resume={tmp_path}", "rewards=[original,'expr:velocity']",
                      *COMPARE)  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    lines = (tmp_path / "runs.jsonl").read_text().splitlines()
    assert (tmp_path / "runs.jsonl").read_text().startswith(before) and len(lines) == 2  # only the new reward trained
    assert "expr:velocity" in json.loads((tmp_path / "comparison.json").read_text())["rewards"]
    for bad, message in [
        (["rewards=[original,bogus]"], "unknown reward spec 'bogus'; accepted: original, no_penalty"),
        (["rewards=['expr:add(velocity)']"], "add"),
        (["algo=dqn"], "algo=dqn needs discrete actions"),
        ([f"resume={tmp_path}", "algo.frames=2048"], "trained with other settings (algo.frames: 1024 -> 2048)"),
    ]:
        with pytest.raises(ValueError, match=re.escape(message)):
            revolverl.compare(compose_config("compare", [*COMPARE, *bad]), out=tmp_path / "bad", progress=False)
    assert (tmp_path / "runs.jsonl").read_text().splitlines() == lines  # nothing written over


def test_compare_killed_and_resumed_retrains_nothing_that_finished(tmp_path):
    """SIGKILL a compare run once two of its trainings are journaled; the resumed run trains only the others."""
    rewards = "rewards=[original,'expr:velocity','expr:-1.0']"
    args = [rewards, *COMPARE, "seeds=2", "algo.frames=4096"]
    cmd = [sys.executable, str(ROOT / "recipes/compare.py"), *args, f"hydra.run.dir={tmp_path}"]
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = tmp_path / "runs.jsonl"
    deadline = time.time() + 300
    while time.time() < deadline and p.poll() is None:
        if journal.exists() and len(journal.read_text().splitlines()) >= 2:
            break
        time.sleep(0.1)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    done = [(r.key, r.seed) for r in read_journal(journal)]
    assert 2 <= len(done) < 6, done  # killed with trainings still to go
    result = revolverl.compare(compose_config("compare", [*args, f"resume={tmp_path}"]), out=None, progress=False)
    after = [(r.key, r.seed) for r in read_journal(journal)]
    assert after[: len(done)] == done and len(after) == len(set(after)) == 6  # each (reward, seed) trained once
    assert {r.reward for r in result.runs} == {"original", "expr:velocity", "expr:-1.0"} and len(result.runs) == 6


def test_compare_seeds_are_disjoint_from_every_evolve_training_seed():
    """A program is never compared on a seed it was selected on: compare's default seeds avoid every search's."""
    for seed in range(5):  # any evolve seed, with as many training seeds as it may ask for
        searched = set(search_seeds(seed, 250))
        for other in range(5):  # any compare seed, with the paper's 50 seeds
            assert searched.isdisjoint(comparison_seeds(other, 50)), (seed, other)
    evolve = compose_config("evolve", ["env=mock", "fitness.seeds=10"])
    compare = compose_config("compare", ["env=mock", "seeds=50"])
    assert set(search_seeds(evolve.seed, evolve.fitness.seeds)).isdisjoint(comparison_seeds(compare.seed, 50))
    with pytest.raises(ValueError, match=r"fitness.seeds=251 is invalid: must be an integer in \[1, 250\]"):
        search_seeds(0, 251)

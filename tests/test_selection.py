"""Validated selection: seed ranges, the choice and its tie rule, the verdicts, the evolve path, kill and resume."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import revolverl
from revolverl.analysis.selection import Candidate, Validation, choose, validation_of
from revolverl.api.reproduce import best_seed
from revolverl.evaluation import comparison_seeds, read_journal, search_seeds, validation_seeds
from revolverl.evaluation.seeds import HALF, SEARCH, VALIDATION
from revolverl.gp import RewardProgram

ROOT = Path(__file__).parents[1]
SEEDS = [250, 251, 252]
TINY = {"env": {"name": "mock"}, "gp": {"pop": 4, "generations": 1}, "fitness": {"seeds": 1},
        "algo": {"frames": 512, "frames_per_batch": 256, "num_envs": 4, "minibatch_size": 128, "eval_episodes": 2},
        "evaluator": {"backend": "serial"}, "logger": {"mode": "disabled"}}  # fmt: skip


def cand(figures, nodes=3, key="k"):
    return Candidate(key, "e", "i", "s", nodes, 0.0, dict(zip(SEEDS, figures, strict=True)))


def test_the_three_seed_ranges_are_disjoint_for_any_two_top_level_seeds():
    ranges = {s: (set(search_seeds(s, SEARCH)), set(validation_seeds(s, VALIDATION)), set(comparison_seeds(s, HALF)))
              for s in range(6)}  # fmt: skip
    for a in ranges:
        for b in ranges:
            for i, x in enumerate(ranges[a]):
                for j, y in enumerate(ranges[b]):
                    if (a, i) != (b, j):
                        assert x.isdisjoint(y), (a, i, b, j)
    assert validation_seeds(0, 3) == SEEDS and search_seeds(1, 10)[-1] == 1009  # committed seeds unchanged
    with pytest.raises(ValueError, match=r"select.seeds=251 is invalid: must be an integer in \[1, 250\]"):
        validation_seeds(0, 251)
    with pytest.raises(ValueError, match=r"fitness.seeds=251 is invalid: must be an integer in \[1, 250\]"):
        revolverl.api.load(revolverl.api.EvolveConfig, {"fitness": {"seeds": 251}})


@pytest.mark.parametrize(
    ("figures", "expected"),
    [
        ([3.0, 3.2, 2.9], "better"),  # ahead on every seed by about 2: the interval lies above 0
        ([-1.0, -0.8, -1.1], "worse"),  # behind on every seed by about 2
        ([2.0, 0.1, 0.9], "tie"),  # +1, -0.9, -0.1: across 0
    ],
)
def test_each_verdict_comes_out_of_a_constructed_case(figures, expected):
    v = validation_of([cand(figures)], dict(zip(SEEDS, [1.0, 1.0, 1.0], strict=True)), SEEDS, "post", 100)
    assert v.verdict == expected
    assert v.best.advantage == pytest.approx([f - 1.0 for f in figures])
    assert (v.best.low > 0) == (expected == "better") and (v.best.high < 0) == (expected == "worse")


def test_the_tie_rule_prefers_the_smaller_program_within_one_standard_error():
    original = dict(zip(SEEDS, [0.0, 0.0, 0.0], strict=True))
    big = cand([2.0, 3.0, 4.0], nodes=9, key="big")  # mean 3, SE 1/sqrt(3) = 0.577
    small = cand([2.5, 2.5, 2.6], nodes=3, key="small")  # mean 2.53: within 0.577 of 3
    tiny_far = cand([1.0, 1.0, 1.1], nodes=1, key="far")  # mean 1.03: not tied
    v = validation_of([big, small, tiny_far], original, SEEDS, "post", 100)
    assert v.best.key == "small" and v.candidates[0].se == pytest.approx(1 / math.sqrt(3))
    # as small as each other: the higher mean wins; outside the band: the leader wins whatever its size
    v = validation_of([cand([2.0, 3.0, 4.0], 3, "a"), cand([2.5, 2.5, 2.6], 3, "b")], original, SEEDS, "post", 1)
    assert v.best.key == "a"
    v = validation_of([cand([5.0, 5.1, 4.9], 9, "lead"), cand([1.0, 1.0, 1.1], 1, "small")], original, SEEDS,
                      "post", 1)  # fmt: skip
    assert v.best.key == "lead"
    # one seed has no standard error, hence no tie: the higher mean, however large the program
    one = [Candidate("a", "e", "i", "s", 9, 0.0, {}, mean=2.0), Candidate("b", "e", "i", "s", 1, 0.0, {}, mean=1.99)]
    assert choose(one) == 0
    # a candidate whose every training failed is never chosen over one that trained
    v = validation_of([cand([math.nan] * 3, 1, "failed"), cand([-9.0, -9.0, -9.0], 9, "poor")], original, SEEDS,
                      "post", 1)  # fmt: skip
    assert v.best.key == "poor" and v.verdict == "worse"


def test_validation_round_trips_through_json():
    v = validation_of([cand([3.0, 3.2, 2.9]), cand([1.0, math.nan, 2.0])], dict.fromkeys(SEEDS, 1.0), SEEDS, "post", 10)
    back = Validation.from_dict(json.loads(json.dumps(v.to_dict())))
    assert json.dumps(back.to_dict()) == json.dumps(v.to_dict())
    assert back.table() == v.table() and back.candidates[1].advantage == [0.0, 1.0] and back.best.key == v.best.key


def test_reproduce_chooses_across_gp_seeds_by_validation():
    # the Ant case: seed 0 has the highest search fitness and loses to the original; seed 2's program wins
    bests = {0: {"fitness": 4.91, "advantage": -6.3}, 1: {"fitness": 4.64, "advantage": -2.0},
             2: {"fitness": 4.70, "advantage": 0.8}}  # fmt: skip
    assert best_seed(bests) == 2
    assert best_seed({s: {"fitness": b["fitness"]} for s, b in bests.items()}) == 0  # unvalidated: search fitness


def test_evolve_validates_by_default_and_top_k_0_gives_the_search_choice(tmp_path):
    validated = revolverl.evolve({**TINY, "select": {"top_k": 2, "seeds": 2}}, out=tmp_path / "v", progress=False)
    plain = revolverl.evolve({**TINY, "select": {"top_k": 0}}, out=tmp_path / "p", progress=False)
    # the search itself is the same either way; top_k=0 hands back its highest search fitness
    assert [r.key for r in read_journal(tmp_path / "v" / "evaluations.jsonl")] == [
        r.key for r in read_journal(tmp_path / "p" / "evaluations.jsonl")
    ]
    hof = json.loads((tmp_path / "p" / "hall_of_fame.json").read_text())["programs"]
    assert plain.validation is None and plain.best.key == hof[0]["key"] and plain.fitness == hof[0]["fitness"]
    assert RewardProgram.load(tmp_path / "p" / "best_reward.json").key == hof[0]["key"]
    v = validated.validation
    assert v is not None and len(v.candidates) == 2 and v.seeds == [250, 251] and validated.best.key == v.best.key
    assert [c.key for c in v.candidates] == [p["key"] for p in hof[:2]]
    saved = RewardProgram.load(tmp_path / "v" / "best_reward.json")
    assert saved.key == v.best.key and saved.metadata["verdict"] == v.verdict
    assert saved.metadata["validation"]["seeds"] == [250, 251]
    runs = read_journal(tmp_path / "v" / "validation.jsonl")
    assert sorted((r.key, r.seed) for r in runs if r.seed is not None) == [("original", 250), ("original", 251)]
    assert {r.key for r in runs if r.seed is None} == {c.key for c in v.candidates}
    assert v.trained_frames == 2 * 2 * 512 + 2 * 512
    lines = validated.lines("mock")
    assert lines[0].startswith(f"reward for mock: {validated.best.simplified().to_infix()}  (search fitness")
    assert any(line.startswith("verdict: ") for line in lines)
    summary = (tmp_path / "v" / "summary.md").read_text()
    assert "## Validation" in summary and f"**Verdict: {v.says}.**" in summary


def test_validation_killed_by_sigkill_and_resumed_retrains_nothing(tmp_path):
    args = ["env=mock", "experiment=quick", "evaluator=serial", "gp.pop=4", "gp.generations=1", "algo.frames=2048",
            "algo.frames_per_batch=512", "logger.mode=disabled", "select.top_k=3", "select.seeds=2"]  # fmt: skip
    cmd = [sys.executable, "recipes/evolve.py", *args, f"hydra.run.dir={tmp_path}"]
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = tmp_path / "validation.jsonl"
    deadline = time.time() + 300
    while time.time() < deadline and p.poll() is None:
        if journal.exists() and len(journal.read_text().splitlines()) >= 1:
            break
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    before = [(r.key, r.seed) for r in read_journal(journal)]
    assert 1 <= len(before) < 5, before  # killed with validation trainings still to go (3 programs + 2 originals)
    resumed = [sys.executable, "recipes/evolve.py", *args, f"resume={tmp_path}", f"hydra.run.dir={tmp_path / 'h'}"]
    proc = subprocess.run(resumed, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    after = [(r.key, r.seed) for r in read_journal(journal)]
    assert after[: len(before)] == before and len(after) == len(set(after)) == 5  # each trained once
    assert "verdict: " in proc.stdout
    # a second resume finds everything cached: nothing more is journaled
    proc = subprocess.run(resumed, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and [(r.key, r.seed) for r in read_journal(journal)] == after


def test_committed_results_pin_the_search_choice_or_validate():
    # a result either keeps the choice before validation (select.top_k=0, with the learner before issue 34
    # pinned: the results not re-run, so their committed runs still regenerate) or validates every evolve
    # (the re-run protocol of issue 35, on the default learner). A search-only ablation (generations to a
    # level, no comparison) chooses nothing, so it validates nothing on either learner
    from _recipes import ROOT as REPO
    from _recipes import result_plan

    kinds, search_only = {}, []
    for name in sorted(p.stem for p in (REPO / "conf" / "result").glob("*.yaml")):
        p, cfg = result_plan(name)
        configs = [*p.evolves.values(), *(c for seeds in p.ablation.values() for c in seeds.values())]
        if not configs:
            continue
        validated = {c["select"]["top_k"] > 0 for c in configs}
        assert len(validated) == 1, name
        pinned = {c["algo"]["stagger_starts"] is False for c in configs}  # +learner=pre_parity
        kinds[name] = configs[0]["select"]["top_k"]
        if validated == {False} and pinned == {False}:
            assert not p.evolves and not p.compare and cfg.result.ablation.get("level") is not None, name
            search_only.append(name)
            continue
        assert pinned == {not validated.pop()}, name
    assert kinds["hopper"] == kinds["swimmer"] == kinds["ant"] == 4 and kinds["taxi"] == 0
    assert search_only == ["ablation_ant", "ablation_humanoid"]

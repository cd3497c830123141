"""The Python API (``revolverl.evolve`` and co.), run-directory locks, journal generations, the logbook's columns."""

import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from _recipes import ROOT, compose_config, run_cleanly, without_times

import revolverl
from revolverl.evaluation import read_journal
from revolverl.gp import RewardProgram
from revolverl.runtime import RunDirBusy, RunLock

# select.top_k=0: the search's own choice, and (experiment=quick's compare_original) the original reward and the
# best program retrained on the search's seeds; validated selection has its tests in test_selection.py
TINY = ["env=mock", "experiment=quick", "evaluator=serial", "gp.pop=4", "gp.generations=2", "algo.frames=1024",
        "algo.frames_per_batch=512", "logger.mode=disabled", "select.top_k=0"]  # fmt: skip


def _journal(run: Path) -> list[dict]:
    return [without_times(json.loads(line)) for line in (run / "evaluations.jsonl").read_text().splitlines()]


def _recipe(*args: str, wait: bool = True):
    cmd = [sys.executable, str(ROOT / "recipes/evolve.py"), *args]
    if wait:
        return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)
    return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def test_evolve_in_process_gives_the_recipe_journal(tmp_path):
    """``revolverl.evolve`` with the recipe's config and seed writes the recipe's journal and logbook."""
    proc = _recipe(*TINY, "seed=3", f"hydra.run.dir={tmp_path / 'recipe'}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = revolverl.evolve(compose_config("evolve", [*TINY, "seed=3"]), out=tmp_path / "api", progress=False)
    assert _journal(tmp_path / "api") == _journal(tmp_path / "recipe")
    assert (tmp_path / "api" / "logbook.csv").read_text() == (tmp_path / "recipe" / "logbook.csv").read_text()
    assert result.best == RewardProgram.load(tmp_path / "recipe" / "best_reward.json")
    # typed results: the logbook rows and the reference are those of the files
    assert result.generations == 2 and [s.gen for s in result.logbook] == [0, 1, 2]
    assert result.reference == json.loads((tmp_path / "recipe" / "original_reward.json").read_text())
    # every journal line carries its generation: programs the generation that first asked for them,
    # the original reward's reference runs (experiment=quick) none
    lines = read_journal(tmp_path / "api" / "evaluations.jsonl")
    programs = [r for r in lines if r.seed is None]
    assert [r.gen for r in programs] == sorted(r.gen for r in programs) and {r.gen for r in programs} <= {0, 1, 2}
    assert programs[0].gen == 0 and sum(r.gen == 0 for r in programs) == len({r.key for r in programs if r.gen == 0})
    reference = [r for r in lines if r.seed is not None]
    # and the best program retrained on the same seeds with per-episode detail (its F_post interval)
    assert [(r.key, r.gen) for r in reference] == [("original", None), (f"expr:{result.best}", None)]
    assert all(r.seeds[0].post_fitness for r in reference) and "F_post_low" in result.reference["best"]


@pytest.mark.parametrize("mode", ["total", "post", "train"])
def test_logbook_has_f_train_and_f_post_under_every_fitness_mode(tmp_path, mode):
    cfg = compose_config("evolve", [*TINY, f"fitness.mode={mode}", "compare_original=false"])
    revolverl.evolve(cfg, out=tmp_path, progress=False)
    with (tmp_path / "logbook.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3
    for row in rows:
        best, f_train, f_post = (float(row[k]) for k in ("best", "best_F_train", "best_F_post"))
        assert all(math.isfinite(float(row[k])) for k in ("best_F_train", "best_F_post", "mean_F_train", "mean_F_post"))
        # the best program's fitness is the mode's combination of its components (one seed: exactly)
        assert best == pytest.approx({"total": f_train + f_post, "post": f_post, "train": f_train}[mode])


def _wait_for_lock(run: Path, proc: subprocess.Popen, timeout: float = 300) -> None:
    """Until ``proc`` holds the run directory's lock (its pid in the lock file, the lock taken)."""
    deadline = time.time() + timeout
    lock = run / ".revolverl.lock"
    while time.time() < deadline and proc.poll() is None:
        if lock.exists() and lock.read_text().strip() == str(proc.pid):
            return
        time.sleep(0.05)
    raise AssertionError(f"the first run never took the lock (exit {proc.poll()}): {proc.stderr.read()[-2000:]}")


@pytest.fixture
def finished(tmp_path):
    """A finished one-generation evolve run at 4096 frames, to be resumed for more generations."""
    base = tmp_path / "base"
    revolverl.evolve(compose_config("evolve", [*TINY, "gp.generations=1", "algo.frames=4096",
                                               "compare_original=false"]), out=base, progress=False)  # fmt: skip
    return base


def test_two_resumes_of_one_run_directory_the_second_stops(tmp_path, finished, capsys):
    # long enough (3 more generations of 4 programs x 4096 frames) that the first still runs when the
    # second tries: with 1024 frames it could finish first on a fast machine, and the second then ran
    more = [*TINY, "gp.generations=4", "algo.frames=4096", "compare_original=false"]  # the budget it started with
    alone, contended = tmp_path / "alone", tmp_path / "contended"
    shutil.copytree(finished, alone)
    shutil.copytree(finished, contended)
    revolverl.evolve(compose_config("evolve", [*more, f"resume={alone}"]), progress=False)  # undisturbed

    first = _recipe(*more, f"resume={contended}", f"hydra.run.dir={tmp_path / 'hydra1'}", wait=False)
    _wait_for_lock(contended, first)
    with pytest.raises(SystemExit) as stop:  # the second: as the recipe would, one error line
        run_cleanly(lambda: revolverl.evolve(compose_config("evolve", [*more, f"resume={contended}"]), progress=False))
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("error: ") == 1, err
    assert f"run directory '{contended}' is in use by another process (pid {first.pid})" in err
    assert first.poll() is None  # it stopped while the first was still running
    assert first.wait(timeout=600) == 0, first.stderr.read()[-2000:]
    assert _journal(contended) == _journal(alone)  # the first finished as if alone
    assert (contended / "logbook.csv").read_text() == (alone / "logbook.csv").read_text()


def test_a_killed_process_leaves_no_lock_behind(tmp_path, finished):
    more = [*TINY, "gp.generations=3", "algo.frames=4096", "compare_original=false"]
    killed = _recipe(*more, f"resume={finished}", f"hydra.run.dir={tmp_path / 'hydra'}", wait=False)
    _wait_for_lock(finished, killed)
    os.kill(killed.pid, signal.SIGKILL)
    killed.wait()
    assert (finished / ".revolverl.lock").read_text().strip() == str(killed.pid)  # the file stays, the lock does not
    result = revolverl.evolve(compose_config("evolve", [*more, f"resume={finished}"]), progress=False)
    assert result.generations == 3
    keys = [r.key for r in read_journal(finished / "evaluations.jsonl")]
    assert len(keys) == len(set(keys))  # nothing trained twice across the kill


def test_run_lock_is_exclusive_and_released(tmp_path):
    with RunLock(tmp_path), pytest.raises(RunDirBusy, match=r"is in use by another process \(pid \d+\)"):
        RunLock(tmp_path).acquire()
    with RunLock(tmp_path):  # released on exit: taken again
        pass


def test_train_and_compare_in_process(tmp_path):
    outcome = revolverl.train(compose_config("train", ["env=mock", "experiment=quick", "reward='expr:x_velocity'"]),
                              out=tmp_path / "train", progress=False)  # fmt: skip
    metrics = json.loads((tmp_path / "train" / "metrics.json").read_text())
    assert metrics["F_total"] == pytest.approx(outcome.record.F_total) and outcome.record.frames == 4096
    assert outcome.record.F_total == pytest.approx(outcome.record.F_train + outcome.record.F_post)
    with pytest.raises(ValueError, match=r"^algo.frames='lots' is invalid: must be an integer$"):
        revolverl.train({"env": {"name": "mock"}, "algo": {"frames": "lots"}})
    with pytest.raises(ValueError, match=r"^unknown key gp.popsize; accepted: \["):
        revolverl.evolve({"env": {"name": "mock"}, "gp": {"popsize": 3}}, out=tmp_path / "never")
    assert not (tmp_path / "never" / "evaluations.jsonl").exists()


def test_journal_lines_round_trip_and_old_compare_lines_still_read(tmp_path):
    from revolverl.evaluation import EvalResult, RunRecord
    from revolverl.runtime import append_jsonl

    run = RunRecord(
        seed=3, reward="expr:x", F_train=1.0, F_post=2.0, train_fitness=[1.0, 2.0], episodes={"fitness": [2.0]}
    )
    result = EvalResult("k", "expr:x", 3.0, seeds=[run], gen=2, seed=3)
    line = result.to_json(detail=True)
    assert EvalResult(**json.loads(line)).to_json(detail=True) == line  # (NaN fields: compared as text)
    short = EvalResult(**json.loads(result.to_json()))  # evolve's lines leave the per-episode details out
    assert short.seeds[0].train_fitness == [] and short.seeds[0].F_post == 2.0 and short.gen == 2
    old = {"reward": "original", "seed": 0, "F_train": 1.5, "F_post": 2.5, "curve": [[512, 1.5, 0.0, 0.0]],
           "episodes": {"fitness": [2.5]}, "frames": 512, "search_frames": 512, "info": {}, "wall_time": 1.0,
           "error": None}  # fmt: skip
    append_jsonl(tmp_path / "runs.jsonl", old)  # a compare journal from before the one format
    (back,) = read_journal(tmp_path / "runs.jsonl")
    assert (back.key, back.seed, back.cache_key) == ("original", 0, "original@seed=0")
    assert back.seeds[0].F_post == 2.5 and back.seeds[0].post_fitness == [2.5]

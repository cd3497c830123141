"""The GP loop, the evaluator (cache, journal, backends) and the evolve recipe."""

import dataclasses
import importlib
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import ClassVar

import pytest
import torch
from _recipes import compose_config, run_cleanly, without_times
from matplotlib.image import imread

from revolverl import tasks
from revolverl.evaluation import EvalResult, EvalSpec, Evaluator, evaluate_expression, read_journal
from revolverl.gp import RewardProgram
from revolverl.gp.evolution import Evolution, EvolutionConfig

ROOT = Path(__file__).parents[1]
F = {"x": float, "y": float, "flag": bool}
X, Y = torch.linspace(-2, 2, 64), torch.linspace(1, 3, 64)


def regression_score(programs):
    """Cheap stand-in for training: fit x*y + 1."""
    return [-float(((p({"x": X, "y": Y, "flag": X > 0}) - (X * Y + 1)) ** 2).mean()) for p in programs]


def run(gens, seed=3, path=None, pop=40):
    evo = Evolution(F, EvolutionConfig(pop=pop, generations=gens), regression_score, seed=seed)
    evo.initialise()
    while not evo.done:
        evo.step()
        if path is not None:
            evo.save(path, {"task": "toy"})
    return evo


def test_gp_improves_and_is_reproducible():
    a, b, c = run(12), run(12), run(12, seed=4)
    best = [s.best for s in a.logbook]
    assert best == sorted(best)  # elitism: the best never gets worse
    assert best[-1] > best[0] and best[-1] > -1e-3  # finds x*y + 1 (or equivalent)
    assert [s.best for s in b.logbook] == best and str(b.best()[0]) == str(a.best()[0])
    assert [s.mean for s in c.logbook] != [s.mean for s in a.logbook]
    assert all(s.size_max <= 17 * 10 for s in a.logbook)
    keys = [RewardProgram(ind, F).key for ind in a.hof]
    assert len(keys) == len(set(keys))  # one hall-of-fame entry per canonical program


def test_checkpoint_resume_continues_exactly(tmp_path):
    full = run(10)
    run(4, path=tmp_path / "ck.json")
    resumed = Evolution(F, EvolutionConfig(pop=40, generations=10), regression_score, seed=123)
    resumed.load(tmp_path / "ck.json", {"task": "toy"})
    assert resumed.gen == 4
    while not resumed.done:
        resumed.step()
    assert [s.best for s in resumed.logbook] == [s.best for s in full.logbook]
    assert [s.mean for s in resumed.logbook] == [s.mean for s in full.logbook]
    assert str(resumed.best()[0]) == str(full.best()[0])


@pytest.mark.parametrize(
    "content, meta, message",
    [
        ("{half written", {"task": "toy"}, "is corrupt"),
        (json.dumps({"format": "other"}), {"task": "toy"}, "not a RevolveRL checkpoint"),
        (json.dumps({"format": "revolverl.checkpoint", "version": 7}), {"task": "toy"}, "format version 7"),
        (None, {"task": "taxi"}, "is from task 'toy', not 'taxi'"),
        (None, {"task": "toy", "seed": 5}, "is from seed None, not 5"),
    ],
)
def test_bad_checkpoints(tmp_path, content, meta, message):
    path = tmp_path / "ck.json"
    if content is None:
        run(1, path=path)
    else:
        path.write_text(content)
    evo = Evolution(F, EvolutionConfig(pop=40, generations=3), regression_score)
    with pytest.raises(ValueError, match=message):
        evo.load(path, meta)


@pytest.mark.parametrize(
    "kwargs, message",
    [({"pop": 0}, "gp.pop=0"), ({"cxpb": 1.5}, "gp.cxpb=1.5"), ({"elitism": 60}, "gp.elitism=60")],
)
def test_bad_gp_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EvolutionConfig(**kwargs)


class CountingEval:
    """A fake trainer that counts calls (fitness = program size)."""

    calls: ClassVar[list[str]] = []

    @staticmethod
    def fn(spec, expression):
        CountingEval.calls.append(expression)
        program = RewardProgram.from_string(expression, F)
        return EvalResult(key=program.key, expression=expression, fitness=float(len(program)), frames=10)


def test_cache_trains_each_canonical_program_once_and_journal_resumes(tmp_path):
    CountingEval.calls = []
    journal = tmp_path / "evaluations.jsonl"
    spec = EvalSpec(task="toy", task_options={}, algo={}, seeds=[0])
    ev = Evaluator(spec, "serial", journal=journal, evaluate_fn=CountingEval.fn)
    duplicates = ["add(x, y)", "add(y, x)", "mul(x, 1.0)", "x", "add(x, y)", "sub(x, y)"]
    results = ev.evaluate([RewardProgram.from_string(t, F) for t in duplicates])
    assert len(CountingEval.calls) == 3  # {x+y, x, x-y}
    assert ev.hits == 3
    assert [r.fitness for r in results][:2] == [3.0, 3.0]
    assert len(read_journal(journal)) == 3
    # a new evaluator on the same journal (a resumed run) trains nothing again
    ev2 = Evaluator(spec, "serial", journal=journal, evaluate_fn=CountingEval.fn)
    ev2.evaluate([RewardProgram.from_string("add(y, x)", F)])
    assert len(CountingEval.calls) == 3 and ev2.hits == 1


def test_journal_trained_with_other_settings_is_refused_and_kept(tmp_path):
    """A cache key names the program, not the budget: a resume with another budget would mix the two."""
    CountingEval.calls = []
    journal = tmp_path / "evaluations.jsonl"
    spec = EvalSpec(task="toy", task_options={}, algo={"frames": 100, "threads": 1}, seeds=[0, 1])
    Evaluator(spec, "serial", journal=journal, evaluate_fn=CountingEval.fn).evaluate(
        [RewardProgram.from_string("x", F)]
    )
    before = journal.read_text(), (tmp_path / "evaluations.settings.json").read_text()
    for change, message in [
        ({"algo": {"frames": 200, "threads": 1}}, "algo.frames: 100 -> 200"),
        ({"seeds": [0, 2]}, "seeds: [0, 1] -> [0, 2]"),  # a program's result is over the spec's seeds
        ({"eval_episodes": 5}, "eval_episodes: None -> 5"),
        ({"task": "mock"}, "task: 'toy' -> 'mock'"),
    ]:
        with pytest.raises(ValueError, match=re.escape(message) + ".*resume with the same settings"):
            Evaluator(dataclasses.replace(spec, **change), "serial", journal=journal, evaluate_fn=CountingEval.fn)
    assert (journal.read_text(), (tmp_path / "evaluations.settings.json").read_text()) == before
    # how a training runs may change: torch's threads, the device
    again = Evaluator(dataclasses.replace(spec, algo={"frames": 100, "threads": 2, "device": "cuda"}), "serial",
                      journal=journal, evaluate_fn=CountingEval.fn)  # fmt: skip
    assert again.evaluate([RewardProgram.from_string("x", F)])[0].fitness == 1.0 and len(CountingEval.calls) == 1
    # single-seed runs name their own seed: a comparison may add seeds
    runs = tmp_path / "runs.jsonl"
    Evaluator(spec, "serial", journal=runs, run_fn=_one_run).runs(["original"], [500])
    more = Evaluator(dataclasses.replace(spec, seeds=[500, 501]), "serial", journal=runs, run_fn=_one_run)
    assert [r.seed for r in more.runs(["original"], [500, 501])] == [500, 501] and len(read_journal(runs)) == 2


def _one_run(spec, reward, seed):
    return EvalResult(reward, reward, float(seed), frames=1, seed=seed)


def test_population_seeded_with_duplicates_trains_each_program_once(tmp_path):
    CountingEval.calls = []
    spec = EvalSpec(task="toy", task_options={}, algo={}, seeds=[0])
    ev = Evaluator(spec, "serial", journal=tmp_path / "evaluations.jsonl", evaluate_fn=CountingEval.fn)
    seeds = [RewardProgram.from_string(t, F) for t in ["add(x, y)", "add(y, x)", "add(x, y)", "mul(y, 1.0)", "y"]]
    evo = Evolution(F, EvolutionConfig(pop=5, generations=0), lambda ps: [r.fitness for r in ev.evaluate(ps)])
    evo.initialise(seeds=seeds)
    assert len(evo.population) == 5
    assert len(CountingEval.calls) == 2 and ev.hits == 3  # x+y and y, each trained once
    assert len(read_journal(tmp_path / "evaluations.jsonl")) == 2


MOCK_ALGO = {"frames": 1024, "frames_per_batch": 512, "num_envs": 4, "minibatch_size": 256, "epochs": 1,
             "eval_episodes": 2}  # fmt: skip


def test_failed_training_scores_worst_with_its_error():
    spec = EvalSpec(task="mock", task_options={}, algo={**MOCK_ALGO, "activation": "bogus"}, seeds=[0], worst=-123.0)
    result = evaluate_expression(spec, "x_velocity")
    assert result.fitness == -123.0 and "algo.activation='bogus'" in result.error


def test_serial_and_process_backends_agree():
    spec = EvalSpec(task="mock", task_options={}, algo=MOCK_ALGO, seeds=[0, 1])
    features = tasks.get("mock").features
    programs = [RewardProgram.from_string(t, features) for t in ("x_velocity", "mul(-1.0, ctrl_cost)", "position")]
    serial = Evaluator(spec, "serial").evaluate(programs)
    procs = Evaluator(spec, "processes", workers=2)
    try:
        parallel = procs.evaluate(programs)
    finally:
        procs.close()
    assert [r.key for r in serial] == [r.key for r in parallel]
    assert [r.fitness for r in serial] == [r.fitness for r in parallel]
    assert all(r.error is None and len(r.seeds) == 2 for r in serial)


def _evolve(tmp_path, *args, wait=True):
    tiny = [
        "gp.pop=6",
        "gp.generations=3",
        "algo.frames=1024",
        "algo.frames_per_batch=512",
        "logger.mode=disabled",
        "select.top_k=2",
        "select.seeds=2",
    ]
    flags = [a for a in args if a.startswith("-")]
    args = [a for a in args if not a.startswith("-")]
    cmd = [
        sys.executable,
        "recipes/evolve.py",
        *flags,
        "env=mock",
        "experiment=quick",
        "evaluator=serial",
        *tiny,
        *args,
    ]
    if not any(a.startswith("hydra.run.dir") for a in args):
        cmd.append(f"hydra.run.dir={tmp_path}")
    if wait:
        return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)
    return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _timeless_journal(run_dir):
    return [without_times(json.loads(x)) for x in (run_dir / "evaluations.jsonl").read_text().splitlines()]


def _journal_keys(run_dir):
    return [r.key for r in read_journal(run_dir / "evaluations.jsonl")]


@pytest.fixture(scope="module")
def evolve_run(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """One tiny evolve through the recipe (``_evolve``'s defaults), shared by the tests that only read it."""
    run = tmp_path_factory.mktemp("evolve") / "full"
    return run, _evolve(run)


# the tests of the module fixture run on one xdist worker (scripts/test.sh: --dist loadgroup), which builds it once
shares_the_run = pytest.mark.xdist_group("evolve_run")


@shares_the_run
def test_evolve_recipe_outputs_and_sigkill_resume(evolve_run, tmp_path):
    full, proc = evolve_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name in ("evaluations.jsonl", "checkpoint.json", "logbook.csv", "best_reward.json", "hall_of_fame.json",
                 "summary.md"):  # fmt: skip
        assert (full / name).is_file(), name
    best = RewardProgram.load(full / "best_reward.json")
    assert best.metadata["task"] == "mock" and "fitness" in best.metadata
    # validated selection (on by default) checks the top programs against the original reward on fresh seeds
    validation = json.loads((full / "validation.json").read_text())
    assert validation["seeds"] == [250, 251] and len(validation["candidates"]) == 2
    assert all(math.isfinite(v) for v in validation["original"].values())
    assert "## Validation" in (full / "summary.md").read_text()
    assert proc.stdout.splitlines()[-1].startswith("verdict: ")
    assert len(_journal_keys(full)) == len(set(_journal_keys(full)))
    # kill the same run once its first generation is checkpointed, then resume it
    killed = tmp_path / "killed"
    p = _evolve(killed, wait=False)
    deadline = time.time() + 300
    while time.time() < deadline:
        ck = killed / "checkpoint.json"
        if ck.exists() and json.loads(ck.read_text())["gen"] >= 1:
            break
        time.sleep(0.2)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    before = _journal_keys(killed)
    proc = _evolve(killed, f"resume={killed}", f"hydra.run.dir={tmp_path / 'resume_hydra'}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    after = _journal_keys(killed)
    assert after[: len(before)] == before and len(after) == len(set(after))  # nothing computed twice
    assert RewardProgram.load(killed / "best_reward.json") == best
    assert set(after) == set(_journal_keys(full))


def test_evolve_tracks_to_an_offline_wandb_run(tmp_path):
    proc = _evolve(tmp_path, "gp.generations=1", "logger.mode=offline")
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = list((tmp_path / "wandb").glob("offline-run-*"))
    assert len(runs) == 1 and list(runs[0].glob("*.wandb"))


def test_evolve_multirun(tmp_path):
    proc = _evolve(tmp_path, "-m", "seed=0,1", "gp.generations=1", f"hydra.sweep.dir={tmp_path}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = sorted(p.parent for p in tmp_path.glob("*/best_reward.json"))
    assert [p.name for p in runs] == ["0_mock_seed0", "1_mock_seed1"]
    assert _timeless_journal(runs[0]) != _timeless_journal(runs[1])  # the recipe's seed reaches the search


def test_ray_and_serial_give_the_same_journal(tmp_path):
    pytest.importorskip("ray")
    spec = EvalSpec(task="mock", task_options={}, algo=MOCK_ALGO, seeds=[0])
    features = tasks.get("mock").features
    programs = [RewardProgram.from_string(t, features) for t in ("x_velocity", "mul(-1.0, ctrl_cost)", "velocity")]
    serial = Evaluator(spec, "serial", journal=tmp_path / "serial.jsonl")
    serial.evaluate(programs)
    ray_ev = Evaluator(spec, "ray", workers=2, journal=tmp_path / "ray.jsonl")
    try:
        ray_ev.evaluate(programs)
    finally:
        ray_ev.close()

    def table(path):
        return sorted((r.key, r.expression, r.fitness, r.frames, r.error) for r in read_journal(path))

    assert table(tmp_path / "serial.jsonl") == table(tmp_path / "ray.jsonl")


def test_pool_workers_exit_when_the_evolve_process_is_killed(tmp_path):
    import psutil

    p = _evolve(tmp_path, "evaluator=processes", "evaluator.workers=2", "gp.generations=5", wait=False)
    deadline = time.time() + 120
    children = []
    while time.time() < deadline and len(children) < 2:
        children = psutil.Process(p.pid).children(recursive=True)
        time.sleep(0.5)
    assert len(children) >= 2, "the pool did not start"
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    _, alive = psutil.wait_procs(children, timeout=15)
    assert not alive, [c.pid for c in alive]


@shares_the_run
def test_same_config_and_seed_give_an_identical_journal(evolve_run, tmp_path):
    # that the seed matters is checked by test_evolve_multirun (seed=0,1 give different journals)
    runs = [evolve_run[0], tmp_path / "again"]
    proc = _evolve(runs[1])
    assert proc.returncode == 0, proc.stderr[-2000:]
    a, b = (_timeless_journal(r) for r in runs)
    assert a == b  # every program, key, per-seed figure and frame count, in the same order
    assert (runs[0] / "logbook.csv").read_text() == (runs[1] / "logbook.csv").read_text()


@shares_the_run
def test_report_on_an_evolve_run(evolve_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(evolve_run[0], run)  # the report writes into the run's folder
    report = [sys.executable, str(ROOT / "recipes/report.py"), f"run={run}"]
    proc = subprocess.run(report, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    md = (run / "report.md").read_text()
    best = json.loads((run / "best_reward.json").read_text())
    assert f"`{best['infix']}`" in md and "$" in md and "| 3 |" in md  # the best formula, LaTeX, generation 3
    for name in ("fitness_per_generation.png", "tree_size_per_generation.png"):
        img = imread(run / name)
        assert img.ndim == 3 and img.shape[0] > 100 and float(img[..., :3].std()) > 0.02  # drawn, not blank
    # bad input, in this process through the recipe's own function and run_cleanly: one line, exit 2
    recipe = importlib.import_module("report")
    for args, message in (([f"run={tmp_path / 'nothing'}"], "is not an evolve run"), ([], "run= is required")):
        with pytest.raises(SystemExit) as exit_:
            run_cleanly(lambda args=args: recipe.report(compose_config("report", args)))
        assert exit_.value.code == 2 and message in capsys.readouterr().err


@shares_the_run
def test_the_report_gives_fitness_in_the_metrics_unit(evolve_run, tmp_path, monkeypatch):
    """The hall of fame keeps M's unit, and the report's fitness axis names it (none for older runs)."""
    from revolverl.analysis import report

    run = tmp_path / "run"
    shutil.copytree(evolve_run[0], run)
    fame_path = run / "hall_of_fame.json"
    fame = json.loads(fame_path.read_text())
    assert fame["task"] == "mock" and fame["unit"] == tasks.get("mock").metric.unit
    drawn, plot = [], report.plot_generations
    monkeypatch.setattr(report, "plot_generations", lambda *a, **k: drawn.append(k["ylabel"]) or plot(*a, **k))
    fame_path.write_text(json.dumps({**fame, "unit": "m"}))
    report.evolve_report(run, tmp_path / "report")
    fame_path.write_text(json.dumps({k: v for k, v in fame.items() if k != "unit"}))  # a run from before the unit
    report.evolve_report(run, tmp_path / "report")
    assert drawn == ["fitness (F_total) (m)", "fitness (F_total)"]


def test_successive_halving_promotes_the_best_and_resumes_them(tmp_path):
    """gp.fidelity=halving: all new programs train 1/4 of the budget, the best half resume to the full one."""
    from revolverl.evaluation import Fidelity

    algo = {**MOCK_ALGO, "frames": 2048, "frames_per_batch": 256}
    spec = EvalSpec(task="mock", task_options={}, algo=algo, seeds=[0], fidelity=Fidelity("halving", eta=2, rungs=3))
    assert spec.fidelity.fractions == [0.25, 0.5, 1.0]
    features = tasks.get("mock").features
    texts = ("x_velocity", "mul(-1.0, x_velocity)", "position", "mul(-1.0, ctrl_cost)")
    programs = [RewardProgram.from_string(t, features) for t in texts]
    journal = tmp_path / "evaluations.jsonl"
    results = Evaluator(spec, "serial", journal=journal).evaluate(programs)
    lines = read_journal(journal)
    assert [r.fidelity for r in lines[:7]] == [0.25] * 4 + [0.5] * 2 + [1.0]  # 4 programs, then 2, then 1
    # then the three dropped programs decided, capped so that one dropped early never outranks one that went on
    assert len(lines) == 10 and {r.key for r in lines[7:]} == {r.key for r in lines[:4]} - {lines[6].key}
    assert all(r.measured_fitness is not None and r.fitness <= r.measured_fitness for r in lines[7:])
    assert any(r.fitness < r.measured_fitness for r in lines[7:])
    for r in results:
        above = [x.fitness for x in results if x.fidelity > r.fidelity]
        assert not above or r.fitness <= min(above)
    low = {r.key: r.fitness for r in lines[:4]}
    promoted = sorted(low, key=lambda k: -low[k])[:2]
    assert {r.key for r in lines[4:6]} == set(promoted)
    mid = {r.key: r.fitness for r in lines[4:6]}
    assert lines[6].key == max(mid, key=mid.get)
    by_key = {r.key: r for r in results}
    full = by_key[lines[6].key]
    assert full.fidelity == 1.0 and full.frames == 2048 and full.error is None and full.checkpoints is None
    assert sorted(r.frames for r in results) == [512, 512, 1024, 2048]  # compute: 5/16 of full evaluation
    # resumed, not restarted: F_train counts the episodes of every rung (envs restart: episodes cut at a rung are lost)
    episodes = [r.seeds[0].train_episodes for r in lines if r.key == full.key]
    plain = evaluate_expression(EvalSpec(task="mock", task_options={}, algo=algo, seeds=[0]), full.expression)
    assert episodes[0] < episodes[1] < episodes[2] <= plain.seeds[0].train_episodes
    assert episodes[2] >= plain.seeds[0].train_episodes - 2 * 4  # at most one cut episode per env and rung


def test_batched_evaluation_scores_groups_with_the_population_trainer(tmp_path):
    """evaluator.batch=K: programs go to the workers in population trainings of K learners, scored as single runs."""
    spec = EvalSpec(task="cartpole", task_options={}, algo={**MOCK_ALGO, "frames": 2048}, seeds=[0, 1])
    features = tasks.get("cartpole").features
    texts = ("1.0", "0.0", "pole_angle", "mul(-1.0, pole_angle)", "cart_position")
    programs = [RewardProgram.from_string(t, features) for t in texts]
    journal = tmp_path / "evaluations.jsonl"
    evaluator = Evaluator(spec, "processes", workers=2, journal=journal, batch=4)  # 2 programs x 2 seeds per job
    try:
        results = evaluator.evaluate(programs)
    finally:
        evaluator.close()
    assert [r.key for r in results] == [p.key for p in programs]
    assert all(r.error is None and len(r.seeds) == 2 and r.frames == 2 * 2048 for r in results), results
    assert len(read_journal(journal)) == 5
    for r in results:  # each learner scored as a single run: F_total = F_train + F_post, fitness their mean
        assert all(s.post_episodes == 2 and s.F_total == pytest.approx(s.F_train + s.F_post)
                   for s in r.seeds)  # fmt: skip
        assert r.fitness == pytest.approx(sum(s.F_total for s in r.seeds) / 2)
    with pytest.raises(ValueError, match=r"evaluator\.batch=0 is invalid"):
        Evaluator(spec, "serial", batch=0)


@pytest.mark.parametrize(
    ("n", "size", "workers", "sizes"),
    [(24, 12, 2, [12, 12]), (20, 12, 2, [10, 10]), (5, 12, 2, [3, 2]), (25, 12, 2, [7, 6, 6, 6]),
     (1, 12, 2, [1]), (0, 12, 2, []), (3, 12, 8, [1, 1, 1]), (7, 2, 1, [2, 2, 2, 1])],
)  # fmt: skip
def test_population_jobs_are_even_and_fill_the_workers(n, size, workers, sizes):
    from revolverl.evaluation.evaluator import _groups

    groups = _groups(list(range(n)), size, workers)
    assert [len(g) for g in groups] == sizes
    assert [x for g in groups for x in g] == list(range(n))  # every program once, in order


def test_halving_with_population_jobs_resumes_survivors_across_jobs(tmp_path):
    """gp.fidelity=halving with evaluator.batch: rungs are population jobs; survivors of two jobs go on in one."""
    from revolverl.evaluation import Fidelity

    algo = {**MOCK_ALGO, "frames": 2048, "frames_per_batch": 256}
    halving = Fidelity("halving", eta=2, rungs=2)
    spec = EvalSpec(task="cartpole", task_options={}, algo=algo, seeds=[0], fidelity=halving)
    features = tasks.get("cartpole").features
    texts = ("1.0", "0.0", "pole_angle", "mul(-1.0, pole_angle)")
    programs = [RewardProgram.from_string(t, features) for t in texts]
    journal = tmp_path / "evaluations.jsonl"
    evaluator = Evaluator(spec, "processes", workers=2, journal=journal, batch=2)  # 2 programs per job
    try:
        results = evaluator.evaluate(programs)
    finally:
        evaluator.close()
    lines = read_journal(journal)
    assert [r.fidelity for r in lines[:6]] == [0.5] * 4 + [1.0] * 2 and all(r.error is None for r in lines)
    low = {r.key: r.fitness for r in lines[:4]}
    assert {r.key for r in lines[4:6]} == set(sorted(low, key=lambda k: -low[k])[:2])
    assert sorted(r.frames for r in results) == [1024, 1024, 2048, 2048]  # compute: 3/4 of full evaluation
    assert all(r.checkpoints is None for r in results)  # freed once the generation is scored
    for top in lines[4:6]:  # resumed, not restarted: the full-budget record extends the half-budget one
        half = next(r for r in lines[:4] if r.key == top.key)
        assert top.seeds[0].train_episodes > half.seeds[0].train_episodes
    for r in results:
        above = [x.fitness for x in results if x.fidelity > r.fidelity]
        assert not above or r.fitness <= min(above)


def test_halving_resumed_after_a_crash_between_rungs_trains_only_what_is_missing(tmp_path):
    """The cache is keyed by fidelity: a journal cut after the first rung keeps that rung's results, the
    programs go through halving again and only the upper rungs train; the decisions equal an undisturbed run's."""
    from revolverl.evaluation import Fidelity

    features = tasks.get("mock").features
    values = {"x_velocity": 3.0, "position": 2.0, "ctrl_cost": 1.0, "mul(-1.0, x_velocity)": 0.0}
    trained = []

    def fake(spec, expression, fraction=1.0, resume=None):
        trained.append((expression, fraction, resume is not None))
        return EvalResult(RewardProgram.from_string(expression, features).key, expression,
                          values[expression] * (1 + fraction), fidelity=fraction, checkpoints=[{}])  # fmt: skip

    spec = EvalSpec(task="mock", task_options={}, algo={}, seeds=[0], fidelity=Fidelity("halving", 2, 2))
    programs = [RewardProgram.from_string(t, features) for t in values]
    whole = tmp_path / "whole.jsonl"
    want = Evaluator(spec, "serial", journal=whole, evaluate_fn=fake).evaluate(programs)
    assert trained == [(e, 0.5, False) for e in values] + [("x_velocity", 1.0, True), ("position", 1.0, True)]
    lines = whole.read_text().splitlines()
    assert len(lines) == 4 + 2 + 2  # the first rung, the second, the two dropped programs decided
    cut = tmp_path / "cut.jsonl"
    cut.write_text("\n".join(lines[:4]) + "\n")  # killed after the first rung
    trained.clear()
    evaluator = Evaluator(spec, "serial", journal=cut, evaluate_fn=fake)
    assert evaluator.programs() == {}  # nothing is decided yet
    got = evaluator.evaluate(programs)
    # the survivors restart from scratch (checkpoints live in memory only); nothing else trains
    assert trained == [("x_velocity", 1.0, False), ("position", 1.0, False)]
    assert [(r.key, r.fitness, r.fidelity) for r in got] == [(r.key, r.fitness, r.fidelity) for r in want]
    assert {k: r.fitness for k, r in evaluator.programs().items()} == {r.key: r.fitness for r in want}
    trained.clear()
    again = Evaluator(spec, "serial", journal=cut, evaluate_fn=fake)
    assert [r.fitness for r in again.evaluate(programs)] == [r.fitness for r in want] and trained == []
    assert again.hits == len(programs)


def test_halving_a_failed_survivor_sets_no_floor():
    """A program that fails at the full budget scores `worst`; the programs dropped earlier keep their own figures."""
    from revolverl.evaluation import Fidelity

    features = tasks.get("mock").features

    def fake(spec, expression, fraction=1.0, resume=None):
        value = {"x_velocity": 3.0, "position": 2.0, "ctrl_cost": 1.0}[expression]
        failed = fraction == 1.0 and expression == "x_velocity"
        return EvalResult(RewardProgram.from_string(expression, features).key, expression,
                          spec.worst if failed else value, error="boom" if failed else None, fidelity=fraction,
                          checkpoints=None if failed else [{}])  # fmt: skip

    spec = EvalSpec(task="mock", task_options={}, algo={}, seeds=[0], worst=-1e9, fidelity=Fidelity("halving", 3, 2))
    results = Evaluator(spec, "serial", evaluate_fn=fake).evaluate(
        [RewardProgram.from_string(t, features) for t in ("x_velocity", "position", "ctrl_cost")]
    )
    assert [r.fitness for r in results] == [-1e9, 2.0, 1.0] and results[0].error == "boom"


def test_evaluator_batch_auto_forms_population_jobs_for_ppo_and_single_runs_for_dqn(tmp_path, monkeypatch):
    """The default evaluator.batch=auto: PPO programs go out as population jobs, DQN's as single runs (said once)."""
    import warnings

    import revolverl
    from revolverl.evaluation import evaluator as ev

    learners = []
    batch = ev.evaluate_batch

    def spy(spec, expressions, *args):
        learners.append(len(expressions) * len(spec.seeds))
        return batch(spec, expressions, *args)

    monkeypatch.setattr(ev, "evaluate_batch", spy)
    base = {"gp": {"pop": 4, "generations": 0}, "fitness": {"seeds": 2}, "select": {"top_k": 0},
            "evaluator": {"backend": "serial"}, "logger": {"mode": "disabled"}}  # fmt: skip
    revolverl.evolve({**base, "env": {"name": "mock"}, "algo": MOCK_ALGO}, out=tmp_path / "ppo", progress=False)
    programs = read_journal(tmp_path / "ppo" / "evaluations.jsonl")
    assert learners and sum(learners) == 2 * len(programs) and max(learners) <= 16  # AUTO_LEARNERS a job
    learners.clear()
    dqn = {
        **base,
        "env": {"name": "taxi", "options": {"native": True}},
        "algo": {"name": "dqn", "frames": 512, "learning_starts": 128, "buffer_size": 512, "eval_episodes": 1},
    }
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        revolverl.evolve(dqn, out=tmp_path / "dqn", progress=False)
    said = [w for w in caught if "evaluator.batch=auto: algo=dqn has no population jobs" in str(w.message)]
    assert len(said) == 1 and learners == []  # said once; no population job
    assert all(r.error is None and len(r.seeds) == 2 for r in read_journal(tmp_path / "dqn" / "evaluations.jsonl"))


def test_a_long_run_says_its_plan_and_estimate_and_shows_frames_within_the_first_generation(tmp_path):
    """The recipe prints the plan (frames in all), the estimate (the task's measured rate) and how to resume before
    training; the frames bar moves during generation 0, reported by the workers."""
    args = ["env=taxi", "experiment=quick", "gp.pop=4", "gp.generations=1", "algo.frames=8192", "select.top_k=0",
            "evaluator=processes", "evaluator.workers=2", "logger.mode=disabled",
            f"hydra.run.dir={tmp_path}"]  # fmt: skip
    proc = subprocess.run([sys.executable, "recipes/evolve.py", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout.splitlines()
    assert out[0].startswith("plan: taxi, 4 programs x 1 seed x 8,192 frames a generation")
    assert "at most 65,536 frames" in out[0]
    assert out[1].startswith("estimate: about ") and "taxi's measured 38,000 frames/s per worker" in out[1]
    assert out[2].startswith("stop: ") and "resume=" in out[2]
    # the frames bar: the workers' reports, before generation 0 is done (the generation bar still at 0/2)
    bars = proc.stderr.replace("\r", "\n").splitlines()
    first_frames = next(i for i, b in enumerate(bars) if re.match(r"frames taxi: [1-9][\d.]*k?frame", b))
    first_gen = next(i for i, b in enumerate(bars) if b.startswith("evolve taxi:") and "1/2" in b)
    assert first_frames < first_gen
    reported = sum(json.loads(p.read_text())["frames"] for p in (tmp_path / "progress").glob("*.json"))
    assert reported == sum(r.frames for r in read_journal(tmp_path / "evaluations.jsonl"))  # every frame trained


def test_a_multirun_through_the_submitit_launcher(tmp_path):
    """hydra/launcher=submitit_local: the SLURM launcher's submitit path (pickled jobs, one process each) on this
    machine; each job's run directory holds its journal and its best reward."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    args = ["-m", "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=20", "seed=0,1", "gp.generations=1",
            "select.top_k=1", "select.seeds=1", f"hydra.sweep.dir={tmp_path}"]  # fmt: skip
    proc = _evolve(tmp_path, *args)
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = sorted(p.parent for p in tmp_path.glob("*/best_reward.json"))
    assert [p.name for p in runs] == ["0_mock_seed0", "1_mock_seed1"]
    for run in runs:
        assert read_journal(run / "evaluations.jsonl") and RewardProgram.load(run / "best_reward.json").key
        assert json.loads((run / "validation.json").read_text())["seeds"] == [250 + 1000 * int(run.name[-1])]
    assert list(tmp_path.glob(".submitit/*/*_log.out"))  # submitit ran the jobs, not Hydra's basic launcher


def test_seed_programs_enter_generation_0_and_bad_entries_fail_before_training(tmp_path):
    """gp.seed_programs: an expression, a reward file and an expr: entry are the first programs of generation 0;
    an entry that names no program of the task fails at once with the accepted forms, and nothing trains."""
    import revolverl

    task = tasks.get("mock")
    saved = RewardProgram.from_string("mul(velocity, 2.0)", task.features).save(tmp_path / "r.json")
    seeds = ["add(position, velocity)", str(saved), "expr:sub(x_velocity, ctrl_0)"]
    base = {"env": {"name": "mock"}, "algo": MOCK_ALGO, "fitness": {"seeds": 1}, "select": {"top_k": 0},
            "evaluator": {"backend": "serial"}, "logger": {"mode": "disabled"}}  # fmt: skip
    out = tmp_path / "run"
    revolverl.evolve({**base, "gp": {"pop": 4, "generations": 0, "seed_programs": seeds}}, out=out, progress=False)
    population = json.loads((out / "checkpoint.json").read_text())["population"]
    want = [str(RewardProgram.from_string(e.removeprefix("expr:"), task.features)) for e in seeds[::2]]
    assert [p["expression"] for p in population[:3]] == [want[0], "mul(velocity, 2.0)", want[1]]
    assert len(population) == 4
    assert {r.expression for r in read_journal(out / "evaluations.jsonl")} >= {want[0], want[1]}
    bad_entries = [("original", "env 'mock' has no original program"), ("add(position, speed)", "speed"),
                   (str(tmp_path / "no.json"), "does not exist")]  # fmt: skip
    for entry, message in bad_entries:
        bad = tmp_path / f"bad{len(message)}"
        with pytest.raises(ValueError, match=rf"gp.seed_programs entry .*{re.escape(message)}.*; accepted: a prefix"):
            revolverl.evolve({**base, "gp": {"pop": 4, "generations": 0, "seed_programs": [entry]}}, out=bad,
                             progress=False)  # fmt: skip
        assert not (bad / "evaluations.jsonl").exists()
    with pytest.raises(ValueError, match=r"gp.seed_programs=\[.*\] is invalid: must be at most gp.pop=2 programs"):
        revolverl.evolve({**base, "gp": {"pop": 2, "seed_programs": seeds}}, out=tmp_path / "many", progress=False)

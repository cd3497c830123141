"""Fault injection: dying and hanging workers (processes and Ray), truncated journals, broken checkpoints."""

import json
import os
import signal
import time
import warnings
from pathlib import Path

import pytest

from revolverl.evaluation import EvalResult, EvalSpec, Evaluator, read_journal
from revolverl.gp import RewardProgram
from revolverl.gp.evolution import Evolution, EvolutionConfig, previous_checkpoint
from revolverl.runtime import Backend, JobFailed, append_jsonl, read_jsonl

F = {"x": float, "y": float}


HANG_S = 600  # a hung call sleeps this long: a run that waited for it would take longer


def flaky(marker: str, value: int, mode: str) -> int:
    """Dies (``kill``) or hangs (``hang``) on the first attempt of each marker, succeeds on the next."""
    path = Path(marker)
    first = not path.exists()
    path.write_text("seen")
    if first and mode == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    if first and mode == "hang":
        time.sleep(HANG_S)
    if mode == "always-kill":
        os.kill(os.getpid(), signal.SIGKILL)
    if mode == "raise":
        raise RuntimeError(f"bad value {value}")
    return value * 10


def _collect(backend, calls):
    return dict(backend.map_unordered(flaky, calls))


@pytest.mark.parametrize("kind", ["processes", pytest.param("ray", marks=pytest.mark.slow)])
def test_dead_and_hung_workers_are_retried_then_recorded(tmp_path, kind):
    if kind == "ray":
        ray = pytest.importorskip("ray")
        # Ray's workers import this test module by name: give them its folder
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
                 runtime_env={"env_vars": {"PYTHONPATH": str(Path(__file__).parent)}})  # fmt: skip
    backend = Backend(kind, workers=2, retries=1, timeout=8.0)
    calls = [
        (str(tmp_path / "a"), 1, "kill"),  # dies once, then succeeds
        (str(tmp_path / "b"), 2, "hang"),  # hangs once past the timeout, then succeeds
        (str(tmp_path / "c"), 3, "ok"),
        (str(tmp_path / "d"), 4, "always-kill"),  # dies on both attempts: recorded as failed
        (str(tmp_path / "e"), 5, "raise"),  # the function's own error: not retried
    ]
    if kind == "ray":  # every dead Ray worker costs a slow restart: the two retried cases only
        calls = calls[:2]
    try:
        t0 = time.monotonic()
        got = _collect(backend, calls)
        elapsed = time.monotonic() - t0
    finally:
        backend.close()
        if kind == "ray":
            ray.shutdown()
    assert got[0] == 10 and got[1] == 20
    if kind == "processes":
        assert got[2] == 30
        assert isinstance(got[3], JobFailed) and got[3].attempts == 2 and "worker died" in got[3].error
        assert isinstance(got[4], JobFailed) and got[4].attempts == 1 and "RuntimeError: bad value 5" in got[4].error
    # the hung call was stopped (timeout 8 s), not waited for; Ray's worker restarts took 325 s on 2 busy cores
    assert elapsed < HANG_S


def test_backend_bad_settings():
    with pytest.raises(ValueError, match=r"evaluator.retries=-1 is invalid"):
        Backend("processes", retries=-1)
    with pytest.raises(ValueError, match=r"evaluator.timeout=0 is invalid"):
        Backend("processes", timeout=0)
    with pytest.raises(ValueError, match=r"unknown evaluator 'slurm'; accepted: \['processes', 'ray', 'serial'\]"):
        Backend("slurm")


def kill_on_x(spec: EvalSpec, expression: str) -> EvalResult:
    """An evaluation whose worker dies for programs reading ``x``."""
    program = RewardProgram.from_string(expression, F)
    if "x" in program.used_features:
        os.kill(os.getpid(), signal.SIGKILL)
    return EvalResult(program.key, expression, fitness=float(len(expression)))


def test_generation_completes_when_a_worker_dies(tmp_path):
    journal = tmp_path / "evaluations.jsonl"
    spec = EvalSpec(task="toy", task_options={}, algo={}, seeds=[0], worst=-7.0)
    ev = Evaluator(spec, Backend("processes", workers=2, retries=1), journal=journal, evaluate_fn=kill_on_x)
    programs = [RewardProgram.from_string(e, F) for e in ("add(x, 1.0)", "mul(y, 2.0)", "y")]
    try:
        results = ev.evaluate(programs)
    finally:
        ev.close()
    assert [r.fitness for r in results] == [-7.0, len("mul(y, 2.0)"), 1.0]
    assert "worker died" in results[0].error and results[0].key == programs[0].key
    assert {r.key for r in read_journal(journal)} == {p.key for p in programs}  # failures are journaled too


def test_truncated_journal_line_is_cut_and_appends_stay_valid(tmp_path):
    journal = tmp_path / "evaluations.jsonl"
    good = EvalResult("k1", "x", 1.0)
    append_jsonl(journal, good.to_json())
    with journal.open("a") as fh:
        fh.write('{"key": "k2", "expression": "y", "fitn')  # a write the SIGKILL interrupted
    spec = EvalSpec(task="toy", task_options={}, algo={}, seeds=[0])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ev = Evaluator(spec, "serial", journal=journal, evaluate_fn=kill_on_x)
    assert any("truncated last line" in str(w.message) for w in caught)
    assert list(ev.cache) == ["k1"]
    assert journal.read_text() == good.to_json() + "\n"  # cut back to the last complete record
    append_jsonl(journal, EvalResult("k3", "y", 2.0).to_json())
    assert [r["key"] for r in read_jsonl(journal)] == ["k1", "k3"]
    journal.write_text('{"key": 1\n' + good.to_json() + "\n")
    with pytest.raises(ValueError, match="line 1 is corrupt"):
        read_jsonl(journal)


def score(programs):
    return [-abs(len(str(p)) - 12.0) for p in programs]


def test_broken_checkpoint_falls_back_to_the_previous_generation(tmp_path):
    path, meta = tmp_path / "checkpoint.json", {"task": "toy", "seed": 1}
    full = Evolution(F, EvolutionConfig(pop=12, generations=4), score, seed=1)
    full.initialise()
    while not full.done:
        full.step()
    evo = Evolution(F, EvolutionConfig(pop=12, generations=4), score, seed=1)
    evo.initialise()
    for _ in range(3):
        evo.step()
        evo.save(path, meta)
    assert json.loads(previous_checkpoint(path).read_text())["gen"] == 2
    path.write_text(path.read_text()[:100])  # half-written (a disk that lost the end of the write)
    resumed = Evolution(F, EvolutionConfig(pop=12, generations=4), score, seed=1)
    with pytest.warns(UserWarning, match="resuming from the previous checkpoint"):
        resumed.load(path, meta)
    assert resumed.gen == 2
    while not resumed.done:
        resumed.step()
    assert str(resumed.best()[0]) == str(full.best()[0]) and resumed.best()[1] == full.best()[1]
    path.write_text("{}")
    previous_checkpoint(path).unlink()
    with pytest.raises(ValueError, match="is not a RevolveRL checkpoint"):
        resumed.load(path, meta)

"""Bad input, one table: each case stops with one clear message and leaves earlier outputs intact.

Where our own checks refuse (every config group's schema, reward specs, files, run directories),
the case runs in this process: the config is composed by Hydra's compose API, exactly as the recipe
composes it, and goes through the recipe's own ``run_cleanly`` around the API call. Only the cases
Hydra itself refuses (an unknown group option, an override of a key no group has) start the recipe.
"""

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from _recipes import ROOT, compose_config, run_cleanly

import revolverl

TINY_EVOLVE = ["env=mock", "gp.pop=4", "gp.generations=1", "algo.frames=512", "algo.frames_per_batch=512",
               "fitness.seeds=1", "evaluator=serial", "logger.mode=disabled"]  # fmt: skip
MCC = ["env=mountain_car_continuous"]  # a task defined in config alone
API = {"evolve": revolverl.evolve, "train": revolverl.train, "compare": revolverl.compare}


def _in_process(recipe: str, out: Path, args: list[str]) -> None:
    run_cleanly(lambda: API[recipe](compose_config(recipe, args), out=out, progress=False))


def _run(recipe: str, out: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(ROOT / "recipes" / f"{recipe}.py"), *args, f"hydra.run.dir={out}"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT)


def _snapshot(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.rglob("*")
            if p.is_file() and ".hydra" not in p.parts and p.name != ".revolverl.lock"}  # fmt: skip


@pytest.fixture(scope="module")
def earlier(tmp_path_factory):
    """A finished evolve run, variants of its checkpoint, and reward files: the outputs bad input must not touch."""
    base = tmp_path_factory.mktemp("earlier")
    run = base / "run"
    revolverl.evolve(compose_config("evolve", TINY_EVOLVE), out=run, progress=False)
    other_version = base / "other_version"
    shutil.copytree(run, other_version)
    ck = json.loads((other_version / "checkpoint.json").read_text())
    ck["version"] = 99
    (other_version / "checkpoint.json").write_text(json.dumps(ck))
    (other_version / "checkpoint.prev.json").unlink(missing_ok=True)
    (base / "corrupt.json").write_text('{"format": "revolverl-reward", "expr')
    (base / "not_a_reward.json").write_text('{"hello": 1}')
    return base


NO_CUDA = pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
CASES = [
    # (recipe, arguments, the message); {earlier} is the folder of the fixture. Rewards and files:
    ("train", ["env=mock", "reward='expr:add(x_velocity, nope)'"], "token 'nope' at position 16"),
    ("train", ["env=mock", "reward='expr:foo(x_velocity)'"], "unknown name; accepted: primitives ['add'"),
    ("train", ["env=mock", "reward='expr:add(x_velocity'"], "expected ',': token 'end of input'"),
    ("train", ["env=mock", "reward='expr:add(is_right, 1.0)'"], "feature is_right is bool but a float is needed"),
    ("train", ["env=mock", "reward=bogus"], "unknown reward spec 'bogus'; accepted: original, no_penalty"),
    ("train", ["env=cartpole", "reward=no_penalty"], "not defined for env 'cartpole'"),
    ("train", ["env=mock", "reward=file:/no/such.json"], "does not exist"),
    ("train", ["env=mock", "reward=file:{earlier}/corrupt.json"], "corrupt.json' is not valid JSON"),
    ("train", ["env=mock", "reward=file:{earlier}/not_a_reward.json"], "is not a RevolveRL reward program"),
    # values each group's dataclass refuses
    ("train", ["env=mock", "algo.frames=-1"], "algo.frames=-1 is invalid"),
    ("train", ["env=mock", "algo.lr=0"], "algo.lr=0.0 is invalid"),
    ("evolve", ["gp.pop=0"], "gp.pop=0 is invalid"),
    ("evolve", ["fitness.seeds=0"], "fitness.seeds=0 is invalid"),
    ("evolve", ["algo.frames=-5"], "algo.frames=-5 is invalid"),
    ("evolve", ["fitness.mode=both"], "fitness.mode='both'"),
    ("evolve", ["gp.fidelity.kind=bogus"], "gp.fidelity.kind='bogus'; accepted: ['full', 'halving']"),
    (
        "evolve",
        ["gp.fidelity.kind=halving", "gp.fidelity.eta=1"],
        "gp.fidelity.eta=1 is invalid: must be an integer >= 2",
    ),
    ("evolve", ["gp.fidelity=halving"], "gp.fidelity='halving' is invalid: a group of ['kind', 'eta', 'rungs']"),
    ("evolve", ["evaluator.batch=0"], "evaluator.batch=0 is invalid: must be auto or an integer >= 1"),
    ("evolve", ["evaluator.timeout=-1"], "evaluator.timeout=-1.0 is invalid"),
    ("evolve", ["logger.mode=loud"], "logger.mode='loud'; accepted: ['offline', 'online', 'disabled']"),
    ("compare", ["env=mock", "seeds=0"], "seeds=0 is invalid: must be an integer >= 1"),
    # a wrong type, one row per group: the schema names the key and the type it accepts
    ("evolve", ["gp.pop=abc"], "gp.pop='abc' is invalid: must be an integer"),
    ("evolve", ["gp.shape.max_height=tall"], "gp.shape.max_height='tall' is invalid: must be an integer"),
    ("evolve", ["algo.frames=many"], "algo.frames='many' is invalid: must be an integer"),
    ("train", ["env=mock", "algo.frames=many"], "algo.frames='many' is invalid: must be an integer"),
    ("evolve", ["fitness.worst=low"], "fitness.worst='low' is invalid: must be a number"),
    ("evolve", ["evaluator.retries=twice"], "evaluator.retries='twice' is invalid: must be an integer"),
    ("evolve", ["logger.project=[a,b]"], "logger.project"),
    ("evolve", ["env.quick_frames=lots"], "env.quick_frames='lots' is invalid: must be an integer"),
    ("evolve", ["seed=first"], "seed='first' is invalid: must be an integer"),
    ("compare", ["env=mock", "threshold=high"], "threshold='high' is invalid: must be a number"),
    # an unknown key, one row per group (added with +: Hydra refuses a plain override of a key it does not know)
    ("evolve", ["+gp.popsize=8"], "unknown key gp.popsize; accepted: ['cxpb', 'elitism', 'fidelity', 'generations'"),
    ("evolve", ["+gp.shape.depth=3"], "unknown key gp.shape.depth; accepted: ['const_range', 'max_height'"),
    ("evolve", ["+algo.lr_decay=1"], "unknown key algo.lr_decay; accepted: ['activation', 'anneal_lr'"),
    ("evolve", ["+fitness.runs=3"], "unknown key fitness.runs; accepted: ['mode', 'seeds', 'worst']"),
    ("evolve", ["+evaluator.cpus=3"], "unknown key evaluator.cpus; accepted: ['address', 'backend', 'batch'"),
    ("evolve", ["+logger.entity=me"], "unknown key logger.entity; accepted: ['group', 'mode', 'project', 'tags']"),
    ("evolve", ["+env.render=1"], "unknown key env.render; accepted: ['name', 'options', 'quick_frames', 'rates', "),
    (
        "train",
        ["env=taxi", "algo=dqn", "+algo.bogus=1"],
        "unknown key algo.bogus; accepted: ['activation', 'batch_size'",
    ),
    # a task defined in config (conf/env/mountain_car_continuous.yaml): each mistake names its key
    ("train", [*MCC, "env.task.module=no_such_module"], "env.task.module='no_such_module' cannot be imported"),
    ("train", [*MCC, "env.task.gym_id=NoSuchEnv-v0"], "env.task.gym_id='NoSuchEnv-v0': Environment `NoSuchEnv`"),
    ("train", [*MCC, "env.task.gym_id=''"], "env.task.gym_id is missing"),
    (
        "train",
        [*MCC, "env.task.observations=[a,b,c]"],
        "env.task.observations=['a', 'b', 'c'] names 3 features, "
        "but the observation of 'MountainCarContinuous-v0' has 2",
    ),
    (
        "train",
        [*MCC, "env.task.metric.expression='add(speed, 1.0)'"],
        "env.task.metric.expression='add(speed, 1.0)': unknown name; accepted: primitives",
    ),
    (
        "train",
        [*MCC, "env.task.metric.expression='if_float(position, 1.0, 0.0)'"],
        "env.task.metric.expression='if_float(position, 1.0, 0.0)': fea",
    ),
    ("train", [*MCC, "env.task.metric.expression=null"], "env.task.metric.expression is missing"),
    ("train", [*MCC, "env.task.metric.kind=fastest"], "env.task.metric.kind='fastest'; accepted: ['expression'"),
    ("train", [*MCC, "env.task.metric.aggregate=max"], "env.task.metric.aggregate='max'; accepted: ['sum'"),
    ("train", [*MCC, "env.task.max_episode_steps=long"], "env.task.max_episode_steps='long' is invalid: must be an"),
    ("train", [*MCC, "env.task.prev_features=maybe"], "env.task.prev_features='maybe' is invalid: must be true/false"),
    ("train", [*MCC, "env.task.metric.scale=big"], "env.task.metric.scale='big' is invalid: must be a number"),
    ("train", [*MCC, "+env.task.obs=[a]"], "unknown key env.task.obs; accepted: ['env_kwargs', 'gym_id', 'info'"),
    ("train", [*MCC, "env.task.info=[position]"], "env.task: feature names ['position'] appear twice"),
    (
        "train",
        [*MCC, "+env.task.env_kwargs.frob=1"],
        "env.task.env_kwargs={'frob': 1}: gym.make('MountainCarContinuous-v0') failed",
    ),
    ("train", [*MCC, "env.name=taxi"], "env.name='taxi' is a registered task; a task defined in env.task needs"),
    # a device this machine does not have
    pytest.param(
        "train",
        ["env=taxi", "algo.device=cuda"],
        "algo.device='cuda' is not a device of this machine; accepted: ['cpu'",
        marks=NO_CUDA,
    ),
    # run directories
    ("evolve", ["resume=/no/such/run"], "is not a run directory"),
    ("evolve", ["resume={earlier}/run", "env=cartpole"], "was trained with other settings (task: 'mock' -> 'cartpole'"),
    ("evolve", ["resume={earlier}/other_version"], "has format version 99; this RevolveRL reads version 1"),
]


def _id(case) -> str:
    values = case.values if hasattr(case, "values") else case
    return f"{values[0]} " + " ".join(values[1])


@pytest.mark.xdist_group("earlier")  # on one xdist worker, which builds the module fixture once
@pytest.mark.parametrize("recipe, args, message", CASES, ids=[_id(c) for c in CASES])
def test_bad_input_one_clear_message_nothing_lost(earlier, tmp_path, capsys, recipe, args, message):
    before = _snapshot(earlier)
    args = [a.replace("{earlier}", str(earlier)) for a in args]
    if recipe == "evolve":
        args = [*TINY_EVOLVE, *args]
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as stop:
        _in_process(recipe, out, args)
    err = capsys.readouterr().err
    assert stop.value.code == 2, err
    assert message in err, err
    assert err.count("error: ") == 1 and len(err.strip().splitlines()) == 1, err  # one line, no traceback
    assert _snapshot(earlier) == before  # earlier outputs intact
    assert not (out / "metrics.json").exists() and not (out / "evaluations.jsonl").exists()


HYDRA_CASES = [
    # refused by Hydra while composing, before any of our code: its own message, exit code 1
    ("train", ["env=bogus"], "Could not find 'env/bogus'"),
    ("train", ["env=mock", "algo.bogus=1"], "Could not override 'algo.bogus'"),
    ("evolve", [*TINY_EVOLVE, "evaluator=bogus"], "Could not find 'evaluator/bogus'"),
]


@pytest.mark.parametrize("recipe, args, message", HYDRA_CASES, ids=[" ".join(c[1][-1:]) for c in HYDRA_CASES])
def test_bad_input_hydra_refuses(tmp_path, recipe, args, message):
    proc = _run(recipe, tmp_path / "out", *args)
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert message in proc.stderr, proc.stderr[-2000:]


def test_a_bad_type_through_the_recipe_is_one_line(tmp_path):
    """The one subprocess of our own errors: the recipe's exit code and stderr as a user meets them."""
    proc = _run("evolve", tmp_path / "out", *TINY_EVOLVE, "gp.pop=abc")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert proc.stderr.strip().splitlines()[-1] == "error: gp.pop='abc' is invalid: must be an integer"

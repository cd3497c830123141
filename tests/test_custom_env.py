"""Your own environment: a gymnasium env the package does not know, described in one YAML file or registered.

This module defines two small envs and registers them with gymnasium under ids of its own
(``RevolveTestReach-v0``: a point pushed towards 1, continuous action; ``RevolveTestChain-v0``: a
chain of 6 states, a Discrete observation). The recipe test describes Reach only in a YAML file of
a temporary folder, read through ``--config-dir``, with ``module: test_custom_env`` (this module)
imported first in the recipe's process and in its workers.
"""

import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from revolverl.tasks import Metric, Task

HERE = Path(__file__).resolve().parent
REACH, CHAIN = "RevolveTestReach-v0", "RevolveTestChain-v0"


class ReachEnv(gym.Env):
    """A point on a line pushed by the action; terminates on reaching 1 (success), reward ``-|1 - x|``."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.v = float(self.np_random.uniform(-0.1, 0.1)), 0.0
        return np.array([self.x, self.v]), {"distance": 1.0 - self.x}

    def step(self, action):
        self.v = 0.2 * float(np.clip(action, -1, 1)[0])
        self.x += self.v
        done = self.x >= 1.0
        return np.array([self.x, self.v]), -abs(1.0 - self.x), done, False, {"distance": 1.0 - self.x}


class ChainEnv(gym.Env):
    """States 0..5, actions left/right; terminates at state 5 (reward 1)."""

    observation_space = gym.spaces.Discrete(6)
    action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.s = 0
        return self.s, {}

    def step(self, action):
        self.s = max(0, min(5, self.s + (1 if int(action) == 1 else -1)))
        return self.s, float(self.s == 5), self.s == 5, False, {}


for _id, _entry in ((REACH, ReachEnv), (CHAIN, ChainEnv)):
    if _id not in gym.registry:
        gym.register(_id, entry_point=_entry, max_episode_steps=30)

REACH_YAML = f"""# @package _global_
env:
  name: reach
  quick_frames: 512
  task:
    gym_id: {REACH}
    module: test_custom_env
    max_episode_steps: 20
    observations: [x, v]
    info: [distance]
    prev_features: true
    metric:
      kind: expression
      expression: "sub(0.0, distance)"
      aggregate: last
      scale: 1.0
"""
TINY_ALGO = {"frames": 512, "frames_per_batch": 256, "num_envs": 4, "minibatch_size": 128, "eval_episodes": 2}
TINY = [f"algo.{k}={v}" for k, v in TINY_ALGO.items()]


def _env(name, **task):
    return {"name": name, "task": {"gym_id": REACH, "module": "test_custom_env", "max_episode_steps": 20,
                                   "observations": ["x", "v"], "info": ["distance"], **task}}  # fmt: skip


def test_evolve_recipe_on_an_env_described_only_in_a_yaml_file(tmp_path):
    conf = tmp_path / "my_conf" / "env"
    conf.mkdir(parents=True)
    (conf / "reach.yaml").write_text(REACH_YAML)
    run = tmp_path / "run"
    cmd = [sys.executable, str(HERE.parent / "recipes" / "evolve.py"), "--config-dir", str(tmp_path / "my_conf"),
           "env=reach", "experiment=quick", "gp.pop=4", "gp.generations=1", *TINY, "evaluator=processes",
           "evaluator.workers=1", "logger.mode=disabled", f"hydra.run.dir={run}"]  # fmt: skip
    path = os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=HERE.parent,
                          env={**os.environ, "PYTHONPATH": path})  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "reward for reach:" in proc.stdout and "verdict: " in proc.stdout  # validated selection's verdict
    for name in ("evaluations.jsonl", "checkpoint.json", "logbook.csv", "best_reward.json", "hall_of_fame.json",
                 "summary.md", "validation.json", "config.yaml"):  # fmt: skip
        assert (run / name).is_file(), name
    best = json.loads((run / "best_reward.json").read_text())
    assert best["metadata"]["task"] == "reach" and set(best["features"]) >= {"x", "prev_x", "ctrl_0", "distance"}
    assert '"error": null' in (run / "evaluations.jsonl").read_text()
    assert "## Validation" in (run / "summary.md").read_text()

    # report, and the evolved reward exported through the gymnasium wrapper (the task from the same file)
    from revolverl import tasks
    from revolverl.analysis.report import evolve_report
    from revolverl.envs.wrapper import EvolvedRewardWrapper
    from revolverl.gp import RewardProgram

    assert Path(evolve_report(str(run), str(tmp_path / "report"), 3)).is_file()
    task = tasks.load(str(conf / "reach.yaml"))
    program = RewardProgram.load(run / "best_reward.json")
    env = EvolvedRewardWrapper(gym.make(REACH, max_episode_steps=20), program, task)
    env.reset(seed=0)
    for _ in range(20):
        _, reward, terminated, truncated, info = env.step(np.ones(1, dtype=np.float32))
        assert np.isfinite(reward) and "original_reward" in info
        if terminated or truncated:
            break
    assert terminated and info["episode_fitness"] == pytest.approx(-info["distance"])


@dataclass
class ReachTask(Task):
    """Reach as a Task subclass of a user's own (the Python route): M is 1 when the point reached 1."""

    @property
    def obs_names(self):
        return ["x", "v"]

    @property
    def action_names(self):
        return ["ctrl_0"]

    @property
    def obs_dim(self):
        return 2

    def metric_term(self, b):
        return b.terminated.astype(np.float64)


def _reach_task(name):
    return ReachTask(name=name, env_id=REACH, max_episode_steps=20, metric=Metric("last", 1.0, "reached"))


def test_python_route_register_and_the_api_with_halving_and_population_jobs(tmp_path):
    import revolverl
    from revolverl import tasks

    task = tasks.register(_reach_task("reach_py"))
    assert tasks.get("reach_py") is task and "reach_py" in tasks.names()
    cfg = {"env": {"name": "reach_py"}, "gp": {"pop": 4, "generations": 1, "fidelity": {"kind": "halving",
           "eta": 2, "rungs": 2}}, "fitness": {"seeds": 1}, "algo": TINY_ALGO, "logger": {"mode": "disabled"},
           "evaluator": {"backend": "processes", "workers": 1, "batch": 4},
           "select": {"top_k": 2, "seeds": 2}}  # fmt: skip
    result = revolverl.evolve(cfg, out=tmp_path / "run", progress=False)
    # validation trains its two programs as one population job (batch 4 // 2 seeds) beside the original's runs
    assert result.generations == 1 and result.validation is not None and len(result.validation.candidates) == 2
    assert all(math.isfinite(f) for c in result.validation.candidates for f in c.figures.values())
    assert all(r.error is None for r in result.results.values()), [r.error for r in result.results.values()]
    with pytest.raises(ValueError, match="'reach_py' is registered twice"):
        tasks.register(_reach_task("reach_py"))
    tasks.unregister("reach_py")  # a changed task goes in under the same name once the old one is out
    changed = tasks.register(_reach_task("reach_py"))
    assert tasks.get("reach_py") is changed is not task
    tasks.unregister("reach_py")
    assert "reach_py" not in tasks.names()
    with pytest.raises(ValueError, match=r"unknown env 'reach_py'; accepted: \["):
        tasks.unregister("reach_py")


def test_compare_with_the_baselines_on_a_config_task(tmp_path):
    import revolverl

    result = revolverl.compare({"env": _env("reach_cmp", metric={"kind": "success"}, prev_features=True),
                                "rewards": ["original", "expr:sub(0.0, distance)", "eorp", "lisr", "relara", "rosa"],
                                "seeds": 1, "eval_episodes": 2, "permutations": 10, "algo": TINY_ALGO,
                                "evaluator": {"backend": "serial"}, "logger": {"mode": "disabled"}},
                               out=tmp_path / "cmp", progress=False)  # fmt: skip
    assert sorted(result.summary) == sorted(["original", "expr:sub(0.0, distance)", "eorp", "lisr", "relara", "rosa"])
    assert (tmp_path / "cmp" / "runs.jsonl").is_file()


def test_a_discrete_observation_is_an_index_feature_read_one_hot(tmp_path):
    import revolverl
    from revolverl import tasks

    env = {"name": "chain", "task": {"gym_id": CHAIN, "module": "test_custom_env",
           "metric": {"kind": "original_return"}}}  # fmt: skip
    task = tasks.from_spec("chain", env["task"])
    assert (task.obs_names, task.obs_categories, task.action_names) == (["state"], 6, ["action_0", "action_1"])
    assert task.features == {"state": float, "action_0": bool, "action_1": bool}
    outcome = revolverl.train({"env": env, "reward": "expr:state", "algo": TINY_ALGO}, out=tmp_path, progress=False)
    assert outcome.record.frames == 512 and (tmp_path / "metrics.json").is_file()


def test_the_metric_kinds(tmp_path):
    from revolverl.tasks import StepBatch, from_spec

    b = StepBatch(np.zeros((2, 2)), np.array([[0.5], [-1.0]]), np.array([[1.0, 0.2], [0.3, 0.0]]),
                  np.array([3.0, -1.0]), np.array([True, False]), np.array([False, True]),
                  {"distance": np.array([0.0, 0.7])}, {"distance": np.ones(2)}, np.array([5, 20]))  # fmt: skip
    expr = from_spec("r", _env("r", metric={"expression": "mul(ctrl_0, distance)"})["task"])
    assert expr.metric_term(b).tolist() == pytest.approx([0.0, -0.7])
    assert from_spec("r", _env("r", metric={"kind": "success"})["task"]).metric_term(b).tolist() == [1.0, 0.0]
    assert from_spec("r", _env("r", metric={"kind": "original_return"})["task"]).metric_term(b).tolist() == [3.0, -1.0]
    # the range and the unit reach the task's Metric (the figures' bands and axes)
    ranged = from_spec("r", _env("r", metric={"kind": "success", "low": 0.0, "high": 1.0, "unit": "successes"})["task"])
    assert ranged.metric.bounds == (0.0, 1.0) and ranged.metric.axis("F_post") == "F_post (successes)"
    assert expr.metric.unit == "" and expr.metric.axis("F_post") == "F_post"


def test_a_config_task_penalty_makes_no_penalty_its_reward_plus_the_cost():
    """env.task.penalty on gymnasium's MountainCarContinuous: its reward charges 0.1 * action^2 per step."""
    from revolverl.envs import make_env
    from revolverl.tasks import from_spec, load

    task = load(str(HERE.parent / "conf" / "env" / "mountain_car_continuous.yaml"))
    assert task.has_penalty and task.spec.penalty == "mul(0.1, mul(ctrl_0, ctrl_0))"
    td = make_env(task, "no_penalty", num_envs=3, seed=0).rollout(50)
    action, nxt = td["action"][..., 0], td["next"]
    torch.testing.assert_close(nxt["reward"].squeeze(-1), nxt["original_reward"].squeeze(-1) + 0.1 * action**2)
    assert float(nxt["reward_penalty"].sum()) > 0  # a random policy pays a control cost
    assert not from_spec("r", _env("r", metric={"kind": "success"})["task"]).has_penalty
    with pytest.raises(ValueError, match=r"env\.task\.penalty='mul\(0\.1, speed\)': unknown name"):
        from_spec("r", _env("r", metric={"kind": "success"}, penalty="mul(0.1, speed)")["task"])


def test_an_entry_point_registers_a_task(monkeypatch):
    import importlib.metadata

    from revolverl import tasks
    from revolverl.tasks import base

    ep = importlib.metadata.EntryPoint("reach_ep", "test_custom_env:entry_point_task", tasks.ENTRY_POINTS)
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group: [ep] if group == tasks.ENTRY_POINTS else [])
    monkeypatch.setattr(base, "_entry_points_loaded", False)
    assert "reach_ep" in tasks.names() and tasks.get("reach_ep").name == "reach_ep"
    broken = importlib.metadata.EntryPoint("broken", "no_such_package.tasks:task", tasks.ENTRY_POINTS)
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group: [broken])
    monkeypatch.setattr(base, "_entry_points_loaded", False)
    with pytest.raises(ValueError, match=r"entry point revolverl\.tasks:broken = 'no_such_package\.tasks:task' cannot"):
        tasks.get("broken")


def entry_point_task(**options):
    """What an entry point names: a factory of a task (here Reach, described as config data)."""
    from revolverl.tasks import from_spec

    return from_spec("reach_ep", _env("reach_ep", metric={"kind": "success"})["task"], **options)

"""The baselines on the comparison pipeline: registry, settings, the Table II layout, learning, and the recipe."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from _recipes import compose_config, run_cleanly
from omegaconf import OmegaConf

import revolverl
from revolverl import baselines, tasks
from revolverl.analysis import table2, table2_column
from revolverl.envs import make_env
from revolverl.evaluation import read_journal
from revolverl.rl import PPOConfig, evaluate
from revolverl.rl.networks import make_actor_critic

ROOT = Path(__file__).resolve().parents[1]


def _summary(**tacs):
    return {reward: {"tac": tac} for reward, tac in tacs.items()}


def test_table2_layout_orders_columns_as_the_paper_and_bolds_the_best():
    rows = {
        "hopper": {"original": {"tac": 0.72}, "file:/x/best_reward.json": {"tac": 0.88}, "lisr": {"tac": 0.21},
                   "eorp": {"tac": math.nan}, "relara": {"tac": 0.80}, "rosa": {"tac": 0.77}},
        "half_cheetah": {"original": {"tac": 0.70}, "rosa": {"tac": 0.76}, "no_penalty": {"tac": 0.9}},
    }  # fmt: skip
    lines = table2(rows).splitlines()
    assert lines[0] == ("| Environment | RevolveRL | PPO (orig. reward) | ReLara | ROSA | LISR | EORP | no_penalty |")
    assert lines[2] == "| Hopper | **0.8800** | 0.7200 | 0.8000 | 0.7700 | 0.2100 | n/a | n/a |"
    assert lines[3] == "| HalfCheetah | n/a | 0.7000 | n/a | 0.7600 | n/a | n/a | **0.9000** |"
    # several programs in one comparison: one RevolveRL column each, told apart by file
    assert table2_column("file:/a/run1/best_reward.json", programs=2) == "RevolveRL (file:run1/best_reward.json)"
    assert table2_column("expr:-1.0") == "RevolveRL" and table2_column("relara") == "ReLara"


def test_registry_and_settings_errors():
    assert baselines.BASELINES.names() == ["eorp", "lisr", "relara", "rosa"]
    with pytest.raises(ValueError, match=r"unknown baseline 'bogus'; accepted: \['eorp', 'lisr', 'relara', 'rosa'\]"):
        baselines.config("bogus")
    for name in baselines.BASELINES:
        cfg = baselines.config(name)  # the published defaults construct
        with pytest.raises(ValueError, match=rf"unknown key baselines\.{name}\.bogus; accepted: \["):
            baselines.config(name, {"bogus": 1})
        assert type(cfg).__module__ == f"revolverl.baselines.{name}"
    # the compare recipe's baselines group has every key with the module's default (Hydra overrides need the keys)
    conf = OmegaConf.to_container(compose_config("compare", ["env=mock"]).baselines)
    assert sorted(conf) == sorted(baselines.BASELINES)
    for name in baselines.BASELINES:
        assert baselines.config(name, conf[name]) == baselines.config(name), name


# --- each baseline's final policy improves on the untrained one, on CartPole and on MuJoCo InvertedPendulum ---
_SMALL = {"frames": 24_576, "frames_per_batch": 1024, "num_envs": 8, "minibatch_size": 256, "epochs": 10,
          "lr": 1e-3, "gamma": 0.98, "lmbda": 0.8, "eval_episodes": 0}  # fmt: skip
# CartPole keeps the annealed rate and observation normalisation, as conf/algo_env/ppo_cartpole.yaml pins them;
# the pendulum takes the library's continuous-control defaults
CARTPOLE = {**_SMALL, "anneal_lr": True, "normalize_obs": True}
PENDULUM = {**_SMALL, "gamma": 0.99, "lmbda": 0.95}
PENDULUM_FAST = {**PENDULUM, "frames": 12_288, "frames_per_batch": 512, "minibatch_size": 128, "lr": 3e-3,
                 "gamma": 0.98, "lmbda": 0.8}  # fmt: skip
EORP_SMALL = {"population": 2, "offspring": 2, "generations": 1, "scale_frames": 512, "sigma": 0.1}
LISR_SMALL = {"pop": 3, "segment": 2048, "inherit_policy": False}
# (baseline, task, PPO settings of the final policy, the baseline's settings); small budgets, measured to learn.
# Each baseline learns one task in the default suite, alternating discrete and continuous actions; its other task
# is a slow check (`-m slow`), to keep CI in budget (each baseline's own module runs both tasks end to end)
SECOND = pytest.mark.slow
LEARNING = [
    # LISR at this budget is a lottery over its random initial trees (seeds 0-2 improved 3/3 on CartPole, 1/3 on
    # InvertedPendulum, where plain PPO learns on all three); seed 0 is one that learns on both
    ("lisr", "cartpole", CARTPOLE, LISR_SMALL),
    pytest.param("lisr", "inverted_pendulum", PENDULUM_FAST, LISR_SMALL, marks=SECOND),
    pytest.param("eorp", "cartpole", CARTPOLE,
                 {**EORP_SMALL, "candidate_frames": 2048, "features": ["pole_angle", "pole_angular_velocity"]},
                 marks=SECOND),
    ("eorp", "inverted_pendulum", PENDULUM_FAST,
     {**EORP_SMALL, "candidate_frames": 1024, "features": ["hinge", "hinge_vel"]}),
    ("relara", "cartpole", CARTPOLE, {}),
    pytest.param("relara", "inverted_pendulum", PENDULUM, {}, marks=SECOND),
    pytest.param("rosa", "cartpole", CARTPOLE, {"epochs": 4}, marks=SECOND),
    ("rosa", "inverted_pendulum", {**PENDULUM, "frames": 16_384}, {"epochs": 4}),
]  # fmt: skip


@pytest.mark.parametrize(
    "name, env, algo, options", LEARNING, ids=[f"{v[0]}-{v[1]}" for v in (getattr(c, "values", c) for c in LEARNING)]
)
def test_baseline_policy_improves_over_the_untrained_one(name, env, algo, options):
    task = tasks.get(env)
    cfg = PPOConfig(**algo)
    torch.manual_seed(0)
    untrained = make_actor_critic(task.obs_dim, make_env(task).action_spec, task.discrete_actions, cfg.hidden)
    before = evaluate(task, "original", untrained, episodes=8, seed=10_000)
    result = baselines.train(name, task, cfg, seed=0, options=options)
    assert result.trained.frames == cfg.frames and result.search_frames >= cfg.frames
    after = evaluate(task, result.reward, result.trained.model, 8, seed=10_000, step_reward=result.step_reward)
    json.dumps(result.info)  # the details go into runs.jsonl
    gain = {"cartpole": 2.0, "inverted_pendulum": 4.0}[env]  # untrained: ~25 steps; ~0.026 of uprightness
    assert np.mean(after["fitness"]) > gain * np.mean(before["fitness"]), (before["fitness"], after["fitness"])
    assert len(after["return"]) == 8 and all(math.isfinite(x) for x in after["return"])


def test_compare_runs_every_method_in_one_run_and_writes_table2(tmp_path):
    """recipes/compare.py env=hopper rewards=[original,lisr,eorp,relara,rosa,file:...] on a tiny budget."""
    reward = ROOT / "docs/examples/hopper_best_reward.json"
    tiny = ["baselines.lisr.pop=2", "baselines.lisr.segment=512", "baselines.eorp.population=2",
            "baselines.eorp.offspring=2", "baselines.eorp.generations=1", "baselines.eorp.candidate_frames=512",
            "baselines.eorp.scale_frames=256", "baselines.rosa.epochs=2", "baselines.relara.epochs=2"]  # fmt: skip
    cmd = [sys.executable, str(ROOT / "recipes/compare.py"), "env=hopper",
           f"rewards=[original,lisr,eorp,relara,rosa,file:{reward}]", "seeds=1", "eval_episodes=4", "permutations=200",
           "algo.frames=1024", "algo.frames_per_batch=512", "algo.num_envs=4", "algo.epochs=2", "evaluator=serial",
           *tiny, "logger.mode=disabled", f"hydra.run.dir={tmp_path}"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = {r.key: r.seeds[0] for r in read_journal(tmp_path / "runs.jsonl")}
    assert sorted(runs) == sorted(["original", "lisr", "eorp", "relara", "rosa", f"file:{reward}"])
    for name, run in runs.items():
        assert run.error is None, (name, run.error)
        assert run.frames == 1024 and len(run.episodes["return"]) == 4
    assert runs["lisr"].search_frames == 2 * 1024  # two learners of the population, algo.frames each
    assert runs["eorp"].search_frames > 1024 and runs["original"].search_frames == 1024
    md = (tmp_path / "comparison.md").read_text()
    header = "| Environment | RevolveRL | PPO (orig. reward) | ReLara | ROSA | LISR | EORP |"
    assert header in md
    row = md.split(header)[1].splitlines()[2]
    assert row.startswith("| Hopper | ") and len(row.split("|")) == 9  # one TAC (or n/a) per method
    # the table of several compare runs: report.py compare=[...]
    table = [sys.executable, str(ROOT / "recipes/report.py"), f"compare=[{tmp_path}]", f"out={tmp_path / 'report'}"]
    report = subprocess.run(table, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert report.returncode == 0, report.stderr[-2000:]
    assert header in (tmp_path / "report" / "table2.md").read_text()


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["rewards=[original,lisr]", "algo=dqn", "env=cartpole"],
            "baseline 'lisr' trains with PPO; got DQNConfig: run it with algo=ppo",
        ),
        (["rewards=[original,relara]", "baselines.relara.beta=-1"], "baselines.relara.beta=-1"),
        (["rewards=[bogus]"], "or a baseline: ['eorp', 'lisr', 'relara', 'rosa']"),
        (["rewards=[original,rosa]", "+baselines.rosa.bogus=1"], "unknown key baselines.rosa.bogus; accepted: ["),
        (["rewards=[original,rosa]", "baselines.rosa.switch_cost=free"], "baselines.rosa.switch_cost='free' is"),
    ],
)
def test_compare_rejects_bad_baseline_settings_before_training(tmp_path, capsys, args, message):
    cfg = compose_config("compare", ["env=mock", *args, "logger.mode=disabled"])
    with pytest.raises(SystemExit) as stop:
        run_cleanly(lambda: revolverl.compare(cfg, out=tmp_path, progress=False))
    err = capsys.readouterr().err
    assert stop.value.code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "runs.jsonl").exists()

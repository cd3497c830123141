"""DQN (TorchRL ``DQNLoss``): configs by name, learning that improves, and the recipe's algo choice."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from _recipes import compose_config

from revolverl import tasks
from revolverl.rl import DQNConfig, PPOConfig, algo_config, algo_dict, evaluate
from revolverl.rl.dqn import train

ROOT = Path(__file__).resolve().parents[1]


def test_algo_config_round_trip_and_errors():
    for cfg in (PPOConfig(frames=4096, hidden=(32,)), DQNConfig(frames=1000, double_dqn=True)):
        assert algo_config(algo_dict(cfg)) == cfg
    assert isinstance(algo_config({"frames": 10}), PPOConfig)  # no name: PPO (older journals)
    with pytest.raises(ValueError, match=r"unknown algo 'sac'; accepted: \['dqn', 'ppo', 'sb3_dqn'\]"):
        algo_config({"name": "sac"})
    with pytest.raises(ValueError, match=r"unknown key algo.epochs; accepted: \[.activation., .batch_size."):
        algo_config({"name": "dqn", "epochs": 3})
    with pytest.raises(ValueError, match=r"algo.frames_per_batch=30 must be a multiple of num_envs=8"):
        DQNConfig(frames_per_batch=30)
    with pytest.raises(ValueError, match=r"algo.exploration_fraction=0.0"):
        DQNConfig(exploration_fraction=0.0)
    with pytest.raises(ValueError, match="algo=dqn needs discrete actions; env 'hopper'"):
        train(tasks.get("hopper"), "original", DQNConfig(frames=64))


def test_dqn_learns_cartpole():
    task = tasks.get("cartpole")
    cfg = DQNConfig(frames=16_384, learning_starts=500, target_update=500, eval_episodes=10)
    torch.manual_seed(0)
    untrained = train(task, "original", DQNConfig(frames=32, learning_starts=10**6))
    before = np.mean(evaluate(task, "original", untrained.model, 10)["fitness"])
    result = train(task, "original", cfg, seed=0)
    after = evaluate(task, "original", result.model, 10)["fitness"]
    assert result.frames >= cfg.frames and len(result.curve) == 8
    assert result.curve[-1][1] > 2 * result.curve[0][1]  # training episodes get longer
    assert np.mean(after) > max(2 * before, 60), (before, after)


def test_algo_env_presets_follow_the_learner():
    ppo = compose_config("evolve", ["env=taxi"])  # the recipes' composition (the groups' schemas stored)
    dqn = compose_config("evolve", ["env=taxi", "algo=dqn"])
    user = compose_config("evolve", ["env=taxi", "algo.epochs=7"])
    assert ppo.algo.epochs == 4 and ppo.algo.entropy_coeff == 0.01  # conf/algo_env/ppo_taxi.yaml
    assert "epochs" not in dqn.algo and isinstance(algo_config(dqn.algo), DQNConfig)
    assert user.algo.epochs == 7  # the command line beats the preset


def test_train_recipe_with_dqn(tmp_path):
    cmd = [sys.executable, str(ROOT / "recipes/train.py"), "env=taxi", "algo=dqn", "algo.frames=640",
           "algo.learning_starts=64", "algo.eval_episodes=2", f"hydra.run.dir={tmp_path}"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    saved = torch.load(tmp_path / "policy.pt", weights_only=False)
    assert saved["algo"]["name"] == "dqn" and any(k.startswith("actor") for k in saved["state_dict"])
    assert (tmp_path / "metrics.json").is_file() and (tmp_path / "learning_curve.csv").is_file()

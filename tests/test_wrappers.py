"""The gymnasium wrapper: the evolved reward and M outside TorchRL, and the checkers of gymnasium and SB3."""

import re

import gymnasium as gym
import numpy as np
import pytest

from revolverl import tasks
from revolverl.envs.wrapper import EvolvedRewardWrapper
from revolverl.gp import RewardProgram


def test_wrapper_replaces_reward_and_reports_fitness():
    task = tasks.get("taxi")
    program = RewardProgram.from_string("-1.0", task.features)
    env = EvolvedRewardWrapper(gym.make("Taxi-v4", max_episode_steps=200), program, "taxi")
    env.reset(seed=0)
    rewards, originals = [], []
    rng = np.random.default_rng(0)
    while True:
        _, r, term, trunc, info = env.step(int(rng.integers(6)))
        rewards.append(r)
        originals.append(info["original_reward"])
        if term or trunc:
            break
    assert set(rewards) == {-1.0}
    assert set(originals) <= {-1.0, -10.0, 20.0} and -1.0 in originals
    expected = 200 - len(rewards) if term else 0
    assert info["episode_fitness"] == expected


def test_wrapper_forward_distance_and_features_from_info():
    task = tasks.get("hopper")
    program = RewardProgram.from_string("add(x_velocity, mul(-1.0, ctrl_cost))", task.features)
    env = EvolvedRewardWrapper(gym.make("Hopper-v5"), program, task)
    _, info = env.reset(seed=0)
    x0 = info["x_position"]
    for _ in range(1000):
        _, r, term, trunc, info = env.step(env.action_space.sample())
        assert r == pytest.approx(info["x_velocity"] + info["reward_ctrl"], rel=1e-4, abs=1e-5)
        if term or trunc:
            break
    assert info["episode_fitness"] == pytest.approx(info["x_position"] - x0)


def test_wrapper_trains_with_stable_baselines3():
    from stable_baselines3 import PPO

    task = tasks.get("cartpole")
    program = RewardProgram.from_string("if_float(action_left, 1.0, 0.5)", task.features)
    env = EvolvedRewardWrapper(gym.make("CartPole-v1"), program, "cartpole")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, device="cpu", seed=0)
    model.learn(128)
    rewards = [r for r in model.rollout_buffer.rewards.ravel()]
    assert set(np.round(rewards, 6)) <= {1.0, 0.5} and len(set(rewards)) == 2


def test_wrapper_rejects_foreign_features():
    program = RewardProgram.from_string("taxi_row", tasks.get("taxi").features)
    with pytest.raises(ValueError, match=r"features \['taxi_row'\] that env 'cartpole' lacks"):
        EvolvedRewardWrapper(gym.make("CartPole-v1"), program, "cartpole")


@pytest.mark.parametrize("name", ["taxi", "cartpole", "blackjack", "hopper", "ant"])
def test_gymnasium_and_sb3_env_checkers_pass(name):
    """gymnasium's check_env (which re-creates the env from env.spec) and SB3's accept the wrapper."""
    import warnings

    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    task = tasks.get(name)
    feature = next(f for f, t in task.features.items() if t is float)
    program = RewardProgram.from_string(f"mul({feature}, 2.0)", task.features)
    env = EvolvedRewardWrapper(task.make_gym_env(), program, name)
    assert env.spec is not None and env.spec.additional_wrappers[-1].kwargs == {"program": program, "task": name}
    with warnings.catch_warnings():  # its advice on the envs' own spaces (infinite bounds) is not a failure
        warnings.simplefilter("ignore", category=UserWarning)
        check_env(env, skip_render_check=True)  # raises on a failed check
    sb3_check_env(env, warn=False)
    env.reset(seed=1)
    _, reward, *_ = env.step(env.action_space.sample())
    assert isinstance(reward, float)


def test_sb3_dqn_comparison_records_resumes_and_runs_on_one_thread(tmp_path):
    import torch

    from revolverl.analysis.book import comparison_runs
    from revolverl.api.sb3 import sb3_compare
    from revolverl.evaluation import comparison_seeds

    config = {"env": {"name": "taxi"}, "rewards": ["original", "expr:-1.0"], "seeds": 2, "frames": 300,
              "eval_episodes": 2, "settings": {"learning_starts": 50}, "workers": 1}  # fmt: skip
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        runs = sb3_compare(config, tmp_path, progress=False)
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(threads)
    seeds = comparison_seeds(0, 2)  # fresh seeds, disjoint from an evolve's
    assert sorted((r.reward, r.seed) for r in runs) == sorted((k, s) for k in config["rewards"] for s in seeds)
    for r in runs:
        assert r.frames == 300 and r.post_episodes == 2 and len(r.episodes["fitness"]) == 2
        assert 0.0 <= r.F_post <= 200.0  # Taxi's M: steps left when delivered, else 0
    minus_one = [r for r in runs if r.reward == "expr:-1.0"]
    # -1 per step: an evaluation episode's return is minus its length, and M = 200 - length
    assert all(
        ret == m - 200.0 for r in minus_one for m, ret in zip(*map(r.episodes.get, ("fitness", "return")), strict=True)
    )
    cfg, records = comparison_runs(tmp_path)  # the compare-folder format the results book reads
    assert cfg["algo"]["threads"] == 1 and len(records) == 4
    before = (tmp_path / "runs.jsonl").read_text(), (tmp_path / "config.yaml").read_text()
    again = sb3_compare(config, tmp_path, progress=False)  # resumed: every training is in the journal
    assert ((tmp_path / "runs.jsonl").read_text(), (tmp_path / "config.yaml").read_text()) == before
    assert sorted(r.F_post for r in again) == sorted(r.F_post for r in runs)
    # other settings on the same folder would mix two budgets in one journal: refused, nothing overwritten
    with pytest.raises(ValueError, match=re.escape("trained with other settings (algo.frames: 300 -> 400)")):
        sb3_compare({**config, "frames": 400}, tmp_path, progress=False)
    with pytest.raises(ValueError, match="'threads' is not a DQN argument"):
        sb3_compare({**config, "settings": {"threads": 2}}, tmp_path, progress=False)
    with pytest.raises(ValueError, match=re.escape("sb3_dqn workers=0 is invalid: must be an integer >= 1")):
        sb3_compare({**config, "workers": 0}, tmp_path, progress=False)
    assert ((tmp_path / "runs.jsonl").read_text(), (tmp_path / "config.yaml").read_text()) == before
    # a third seed, in 2 worker processes (the default: one per core): the two seeds journaled are kept
    more = sb3_compare({**config, "seeds": 3, "workers": 2}, tmp_path, progress=False)
    assert (tmp_path / "runs.jsonl").read_text().startswith(before[0]) and len(more) == 6
    assert sorted(r.F_post for r in more if r.seed in seeds) == sorted(r.F_post for r in runs)


@pytest.mark.parametrize(
    "name, expr",
    [("taxi", "if_float(passenger_in_taxi, sub(taxi_row, prev_taxi_row), mul(destination, -0.5))"),
     ("hopper", "add(x_velocity, mul(-1.0, ctrl_cost))"), ("cartpole", "if_float(action_left, pole_angle, 0.25)")],
)  # fmt: skip
def test_wrapper_values_equal_the_task_envs(name, expr):
    """The wrapper's lean step gives the reward, the env's own reward and M of the batched task env's
    TorchRL step (TensorDict, EvolvedReward's rewards()) on the same gymnasium env, seed and actions."""
    import torch
    from tensordict import TensorDict

    from revolverl.envs import TaskEnv
    from revolverl.envs.transforms import RewardSpec, rewards

    # the reference steps a gymnasium env too (GymSim), not the native or batched MuJoCo simulator
    task = tasks.get(name, batched_physics=False) if name == "hopper" else tasks.get(name, native=False)
    program = RewardProgram.from_string(expr, task.features)
    wrapped = EvolvedRewardWrapper(task.make_gym_env(), program, task)
    ref = TaskEnv(task, 1, seed=5, features=program.used_features)  # GymSim: sub-env 0 seeded with 5
    wrapped.reset(seed=5)
    ref.reset()
    rng, ends = np.random.default_rng(0), 0
    for _ in range(300):
        action = wrapped.action_space.sample() if name == "hopper" else int(rng.integers(wrapped.action_space.n))
        _, r, term, trunc, info = wrapped.step(action)
        act = torch.as_tensor(action, dtype=ref.action_spec.dtype).reshape(ref.action_spec.shape)
        out = ref._step(TensorDict({"action": act}, batch_size=[1]))
        feats = {n: out.get(("features", n)).reshape(1, 1) for n in program.used_features}
        want = rewards([RewardSpec("program", program)], out.get("reward").reshape(1, 1), None, feats)
        # the wrapper passes gymnasium's own reward on (float64); the task env keeps it as float32
        assert r == float(want) and np.float32(info["original_reward"]) == float(out.get("reward"))
        assert (term, trunc) == (bool(out.get("terminated")), bool(out.get("truncated")))
        if term or trunc:
            assert info["episode_fitness"] == float(out.get("episode_fitness"))
            ends += 1
            seed = int(rng.integers(1000))
            wrapped.reset(seed=seed)
            ref.reset(seed=seed)  # gymnasium's reset options reach the reference's env alike
    assert ends > 0

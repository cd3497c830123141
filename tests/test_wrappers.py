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


def _sb3_dqn(**overrides):
    from revolverl.rl import algo_config

    return algo_config({"name": "sb3_dqn", "settings": {"learning_starts": 50}, **overrides})


def test_sb3_dqn_trains_through_the_registry_and_is_scored_by_score_seed():
    """algo=sb3_dqn: SB3's DQN on Taxi through the wrapper, its record score_seed's; the adapter acts greedily."""
    import time

    import torch
    from torchrl.envs import ExplorationType, set_exploration_type

    from revolverl.envs import make_env
    from revolverl.evaluation.scoring import run_seed, score_seed

    task, cfg = tasks.get("taxi"), _sb3_dqn(frames=600, eval_episodes=3)
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        record, trained = run_seed(task, "expr:-1.0", cfg, seed=500)
        assert torch.get_num_threads() == 1  # algo.threads
    finally:
        torch.set_num_threads(threads)
    assert record.frames == trained.frames == 600 and record.post_episodes == 3
    # training episodes: M of each at its end, one curve row each (frames, M, original return, return)
    assert record.train_episodes == len(record.train_fitness) == len(record.curve) >= 3
    assert [row[1] for row in record.curve] == record.train_fitness and record.curve[-1][0] <= 600
    assert all(row[3] == row[1] - 200.0 for row in record.curve)  # -1 per step: return = -length = M - 200
    assert record.F_train == np.mean(record.train_fitness) and np.isfinite(record.original_return_train)
    assert record.F_total == record.F_train + record.F_post
    assert all(ret == m - 200.0 for m, ret in zip(record.episodes["fitness"], record.episodes["return"], strict=True))
    post = score_seed(task, "expr:-1.0", cfg, 500, trained, "post", time.perf_counter())  # fitness.mode is honoured
    assert post.F_total == post.F_post == record.F_post
    # the adapter: greedy under DETERMINISTIC is SB3's predict(deterministic=True) on the same observations
    env, model = make_env(task, "original", num_envs=8, seed=3), trained.model.model
    policy, td = trained.model.collector_policy(), env.reset()
    for _ in range(20):
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            action = policy(td.clone())["action"]
        expected, _ = model.predict(td["observation"].squeeze(-1).numpy(), deterministic=True)
        assert action.dtype == torch.int64 and action.shape == (8,) and action.tolist() == expected.tolist()
        td = env.step_and_maybe_reset(td.set("action", torch.randint(6, (8,))))[1]  # other states
    env.close()


def test_sb3_dqn_with_no_finished_training_episode_scores_f_post(tmp_path):
    # 100 frames: no Taxi episode (200 steps) ends; F_train is NaN, F_total F_post (score_seed's rule)
    import revolverl

    config = {"env": {"name": "taxi"}, "algo": {"name": "sb3_dqn", "frames": 100}, "reward": "original"}
    outcome = revolverl.train(config, out=tmp_path, progress=False)
    r = outcome.record
    assert r.train_episodes == 0 and r.train_fitness == [] and r.curve == [] and np.isnan(r.F_train)
    assert r.F_total == r.F_post and np.isfinite(r.F_total) and r.post_episodes == 10  # algo.eval_episodes
    assert (tmp_path / "policy.pt").is_file()  # the SB3 policy's parameters


def test_sb3_dqn_compares_into_the_folder_the_results_book_reads(tmp_path):
    import revolverl
    from revolverl.analysis.book import comparison_runs
    from revolverl.evaluation import comparison_seeds

    config = {"env": {"name": "taxi"}, "algo": {"name": "sb3_dqn", "frames": 200, "settings": {"learning_starts": 50}},
              "rewards": ["original", "expr:-1.0"], "seeds": 2, "eval_episodes": 2, "permutations": 10,
              "evaluator": {"backend": "serial"}, "logger": {"mode": "disabled"}}  # fmt: skip
    revolverl.compare(config, out=tmp_path, progress=False)
    cfg, runs = comparison_runs(tmp_path)
    assert cfg["algo"]["name"] == "sb3_dqn" and cfg["algo"]["frames"] == 200
    seeds = comparison_seeds(0, 2)
    assert sorted((r.reward, r.seed) for r in runs) == sorted((k, s) for k in config["rewards"] for s in seeds)
    assert all(r.error is None and r.frames == 200 and r.post_episodes == 2 and np.isfinite(r.F_total) for r in runs)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"frames": 0}, "algo.frames=0 is invalid: must be positive"),
        ({"learning_rate": -1.0}, "algo.learning_rate=-1.0 is invalid: must be positive"),
        ({"exploration_fraction": 1.5}, "algo.exploration_fraction=1.5 is invalid: must be in (0, 1]"),
        ({"eval_episodes": -1}, "algo.eval_episodes=-1 is invalid: must be >= 0"),
        ({"device": "tpu"}, "algo.device='tpu' is not a device of this machine"),
        ({"settings": {"threads": 2}}, "algo.settings.threads is not an argument of SB3's DQN left to settings; "
                                       "accepted: ['batch_size', 'buffer_size'"),
        ({"settings": {"learning_rate": 1e-3}}, "algo.settings.learning_rate is not an argument"),
        ({"settings": {"seed": 1}}, "algo.settings.seed is not an argument"),
        ({"lr": 1e-3}, "unknown key algo.lr; accepted: ['device', 'eval_episodes', 'exploration_fraction'"),
    ],
)  # fmt: skip
def test_sb3_dqn_refuses_bad_settings(overrides, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        _sb3_dqn(**overrides)


def test_sb3_dqn_refuses_tasks_and_rewards_it_cannot_train():
    from revolverl.envs import RewardSpec
    from revolverl.rl.sb3 import gym_env

    cfg = _sb3_dqn()
    with pytest.raises(ValueError, match="algo=sb3_dqn needs discrete actions; env 'hopper'"):
        cfg.check_task(tasks.get("hopper"))
    with pytest.raises(ValueError, match="algo=sb3_dqn needs a Box or Discrete observation space; env 'blackjack'"):
        cfg.check_task(tasks.get("blackjack"))
    cfg.check_task(tasks.get("cartpole"))
    with pytest.raises(ValueError, match="algo=sb3_dqn cannot train on reward 'no_penalty'; accepted: original"):
        gym_env(tasks.get("taxi"), RewardSpec("no_penalty"))


def test_taxi_dqn_plans_sb3_dqn_as_a_compare_stage():
    from _recipes import result_plan

    from revolverl.api.config import CompareConfig, load
    from revolverl.rl import SB3DQNConfig

    p, _ = result_plan("taxi_dqn")  # the committed result's budget
    s = p.sb3_dqn
    assert (s["algo"]["name"], s["algo"]["frames"], s["seeds"], s["eval_episodes"]) == ("sb3_dqn", 100_000, 5, 100)
    assert s["rewards"] == ["original", "expr:-1.0"] and s["env"]["name"] == "taxi"
    assert isinstance(load(CompareConfig, s).algo, SB3DQNConfig)
    p, _ = result_plan("taxi_dqn", ["extra.sb3_dqn.frames=1500", "extra.compare=['seeds=2']"])
    assert (p.sb3_dqn["algo"]["frames"], p.sb3_dqn["seeds"], p.dqn["algo"]["frames"]) == (1500, 2, 200_000)


@pytest.mark.parametrize(
    "name, expr",
    [("taxi", "if_float(passenger_in_taxi, sub(taxi_row, prev_taxi_row), mul(destination, -0.5))"),
     ("hopper", "add(x_velocity, mul(-1.0, ctrl_cost))"), ("cartpole", "if_float(action_left, pole_angle, 0.25)"),
     ("bipedal_walker", "if_float(leg_1_contact, vel_x, mul(hull_angle, -2.0))"),
     ("blackjack", "if_float(action_hit, sub(prev_player_sum, player_sum), dealer_card)")],
)  # fmt: skip
def test_wrapper_values_equal_the_task_envs(name, expr):
    """The wrapper's lean step gives the reward, the env's own reward and M of the batched task env's
    TorchRL step (TensorDict, EvolvedReward's rewards()) on the same gymnasium env, seed and actions."""
    import torch
    from tensordict import TensorDict

    from revolverl.envs import TaskEnv
    from revolverl.envs.transforms import RewardSpec, rewards

    # the reference steps a gymnasium env too (GymSim), not the native or batched MuJoCo simulator
    kw = {"hopper": {"batched_physics": False}, "bipedal_walker": {}}.get(name, {"native": False})
    task = tasks.get(name, **kw)
    program = RewardProgram.from_string(expr, task.features)
    wrapped = EvolvedRewardWrapper(task.make_gym_env(), program, task)
    ref = TaskEnv(task, 1, seed=5, features=program.used_features)  # GymSim: sub-env 0 seeded with 5
    wrapped.reset(seed=5)
    wrapped.action_space.seed(0)  # the same actions on every run: each task's episodes end within the steps
    ref.reset()
    rng, ended = np.random.default_rng(0), []
    for _ in range(600 if name == "bipedal_walker" else 300):
        continuous = name in ("hopper", "bipedal_walker")
        action = wrapped.action_space.sample() if continuous else int(rng.integers(wrapped.action_space.n))
        _, r, term, trunc, info = wrapped.step(action)
        act = torch.as_tensor(action, dtype=ref.action_spec.dtype).reshape(ref.action_spec.shape)
        out = ref._step(TensorDict({"action": act}, batch_size=[1]))
        feats = {n: out.get(("features", n)).reshape(1, 1) for n in program.used_features}
        want = rewards([RewardSpec("program", program)], out.get("reward").reshape(1, 1), None, feats)
        # the wrapper passes gymnasium's own reward on (float64); the task env keeps it as float32
        assert r == float(want) and np.float32(info["original_reward"]) == float(out.get("reward"))
        assert (term, trunc) == (bool(out.get("terminated")), bool(out.get("truncated")))
        if term or trunc:
            ended.append(info)
            assert info["episode_fitness"] == float(out.get("episode_fitness"))
            for k in task.reported:  # Bipedal Walker's hull distance
                assert info[f"episode_{k}"] == float(out.get(f"episode_{k}"))
            seed = int(rng.integers(1000))
            wrapped.reset(seed=seed)
            ref.reset(seed=seed)  # gymnasium's reset options reach the reference's env alike
    assert ended
    if name == "blackjack":  # M is the last step's term (+1 win, -1 loss, 0 draw), computed on that step only
        assert {info["episode_fitness"] for info in ended} - {0.0}

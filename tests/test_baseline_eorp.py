"""EORP: settings, the weighted-sum reward, its objectives, the MO-CMA-ES search and the final policy."""

import json
import math
import pickle

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from revolverl import tasks
from revolverl.baselines import config, eorp
from revolverl.baselines import train as train_baseline
from revolverl.envs import make_env
from revolverl.envs.transforms import RewardSpec
from revolverl.rl.episodes import evaluate
from revolverl.rl.ppo import PPOConfig

TINY = PPOConfig(frames=1024, frames_per_batch=256, num_envs=8, minibatch_size=128, epochs=2, lr=1e-3, eval_episodes=0)


# ----- settings -----
def test_defaults_are_valid_and_unknown_keys_are_named():
    cfg = config("eorp")
    assert (cfg.population, cfg.offspring, cfg.select, cfg.original) == (10, 10, "behaviour", True)
    with pytest.raises(ValueError, match=r"unknown key baselines\.eorp\.pop; accepted: \["):
        config("eorp", {"pop": 3})


@pytest.mark.parametrize(
    "key, value",
    [
        ("population", 0),
        ("offspring", 1.5),
        ("generations", -1),
        ("sigma", 0.0),
        ("candidate_frames", -0.1),
        ("window", 1.5),
        ("time_fraction", 0.0),
        ("smooth", 0),
        ("select", "best"),
        ("original", "yes"),
        ("features", "pole_angle"),
        ("scale_frames", 0),
    ],
)
def test_bad_settings_raise_naming_the_key(key, value):
    with pytest.raises(ValueError, match=rf"baselines\.eorp\.{key}="):
        eorp.Config(**{key: value})


def test_a_reward_without_components_is_refused():
    with pytest.raises(ValueError, match=r"baselines\.eorp\.features=\[\].*at least one component"):
        eorp.Config(original=False, bias=False, features=[])


def test_unknown_features_and_too_many_candidate_frames_raise_at_train():
    task = tasks.get("cartpole")
    with pytest.raises(ValueError, match=r"baselines\.eorp\.features=.*unknown: \['x_velocity'\]"):
        eorp.train(task, TINY, 0, eorp.Config(features=["x_velocity"]))
    with pytest.raises(ValueError, match=r"baselines\.eorp\.candidate_frames=4096 .*at most algo.frames=1024"):
        eorp.train(task, TINY, 0, eorp.Config(candidate_frames=4096))


# ----- the reward -----
def _space():
    task = tasks.get("cartpole")
    names = ["pole_angle", "action_left", "cart_velocity", eorp.BIAS, eorp.ORIGINAL]
    return eorp.RewardSpace(task, names, [2.0, 1.0, 3.0, 4.0, 1.0])


def test_weights_become_a_program_and_a_step_reward():
    space = _space()
    w = [0.5, -1.0, 0.0, 0.25, 2.0]
    w_orig, program = space.split(w)
    assert w_orig == 2.0
    # scaled coefficients; the zero term is left out; bools enter through if_float
    assert str(program) == "add(add(mul(1.0, pole_angle), if_float(action_left, -1.0, 0.0)), 1.0)"
    feats = TensorDict(
        {"pole_angle": torch.tensor([0.1, -0.2]), "action_left": torch.tensor([True, False])}, batch_size=[2]
    )
    td = TensorDict({"next": {"features": feats, "original_reward": torch.tensor([[1.0], [0.5]])}}, batch_size=[2])
    r = eorp.StepReward(w_orig, program)(td)
    torch.testing.assert_close(r, torch.tensor([2.0 * 1.0 + 0.1 - 1.0 + 1.0, 2.0 * 0.5 - 0.2 + 1.0]))
    assert space.describe(w)["weights"][eorp.ORIGINAL] == 2.0
    torch.testing.assert_close(pickle.loads(pickle.dumps(eorp.StepReward(w_orig, program)))(td), r)  # once called
    assert space.split(space.initial()) == (1.0, None)  # the search starts at the original reward


def test_features_are_scaled_to_the_original_rewards_rms():
    task = tasks.get("inverted_pendulum")
    cfg = eorp.Config(features=["hinge", "slider_vel", "ctrl_0"], scale_frames=512)
    space, frames, ref = eorp._space(task, TINY, 3, cfg)
    assert frames == 512 and space.names == ["hinge", "slider_vel", "ctrl_0", eorp.BIAS, eorp.ORIGINAL]
    env = make_env(task, "original", num_envs=8, seed=3, keep_features=True)
    torch.manual_seed(3)
    nxt = env.rollout(64, break_when_any_done=False)["next"]
    env.close()
    rms = lambda x: float(x.double().pow(2).mean().sqrt())  # noqa: E731
    assert ref == pytest.approx(rms(nxt["original_reward"]))
    for name, scale in zip(space.names[:3], space.scales[:3], strict=True):
        assert scale * rms(nxt["features", name]) == pytest.approx(ref, rel=1e-5)
    assert space.scales[3:] == [ref, 1.0]


def test_the_weighted_reward_enters_the_policys_batch():
    task = tasks.get("cartpole")
    space = eorp.RewardSpace(task, ["pole_angle", eorp.BIAS, eorp.ORIGINAL], [10.0, 1.0, 1.0])
    learner, _ = eorp._learner(task, space, [0.3, 0.5, 2.0], TINY, 0)
    seen = []
    hook = learner.reward_hook

    def spy(batch):
        hook(batch)
        seen.append((batch["next", "reward"].clone(), batch["next", "original_reward"], batch["next", "features"]))

    learner.reward_hook = spy
    learner.run(256)
    learner.close()
    reward, original, feats = seen[0]
    expected = 2.0 * original.squeeze(-1) + 3.0 * feats["pole_angle"] + 0.5
    torch.testing.assert_close(reward.squeeze(-1), expected)
    assert not torch.allclose(reward, original)


# ----- objectives and choice -----
def test_objectives_measure_final_level_and_time_to_learn():
    cfg = eorp.Config(smooth=1, window=0.1, time_fraction=0.9)
    frames = np.arange(1, 101) * 10.0
    rising = np.minimum(np.arange(100), 50.0)  # reaches 45 (90% of 0 -> 50) at episode 45
    behaviour, time = eorp.objectives(frames, rising, 1000, cfg)
    assert behaviour == 50.0 and time == pytest.approx(0.47)  # start 4.5, threshold 45.45: episode 46
    assert eorp.objectives(frames, np.full(100, 7.0), 1000, cfg) == (7.0, 1.0)  # never learnt
    assert eorp.objectives(frames, 50.0 - rising, 1000, cfg)[1] == 1.0  # got worse


def _front(points):
    out = []
    for b, t in points:
        c = eorp._Candidate([b, t])
        c.fitness.values = (b, t)
        out.append(c)
    return out


def test_choice_rules_pick_from_the_front():
    front = _front([(10.0, 0.9), (8.0, 0.2), (2.0, 0.05)])
    assert eorp.choose(front, "behaviour").fitness.values == (10.0, 0.9)
    assert eorp.choose(front, "time").fitness.values == (2.0, 0.05)
    assert eorp.choose(front, "knee").fitness.values == (8.0, 0.2)
    dominated = _front([(10.0, 0.5), (9.0, 0.6), (3.0, 0.1)])
    assert sorted(c.fitness.values for c in eorp._front(dominated)) == [(3.0, 0.1), (10.0, 0.5)]


# ----- the search -----
def test_mo_cma_es_moves_towards_better_rewards_and_returns_the_best(monkeypatch):
    """With a cheap stand-in for the PPO runs, the real MO-CMA-ES search improves and is deterministic."""
    target = np.array([0.8, -0.6, 0.4])

    def fake(task, space, weights, algo, seed, cfg):
        w = np.asarray(weights)
        return {"behaviour": -float(((w - target) ** 2).sum()), "learning_time": float(abs(w).sum()), "frames": 1}

    monkeypatch.setattr(eorp, "_evaluate", fake)
    task = tasks.get("cartpole")
    cfg = eorp.Config(
        population=4, offspring=4, generations=15, sigma=0.3, original=False, bias=False, normalize=False,
        features=["pole_angle", "cart_velocity", "pole_angular_velocity"], candidate_frames=256,
    )  # fmt: skip
    res = eorp.train(task, TINY, 5, cfg)
    hist = res.info["history"]
    assert len(hist) == res.info["candidates"] == 4 + 15 * 4
    first = max(h["behaviour"] for h in hist if h["generation"] == 0)
    best = max(hist, key=lambda h: h["behaviour"])
    assert best["behaviour"] > first + 0.3 and best["generation"] > 0  # found by the search, not at the start
    assert res.info["chosen"]["behaviour"] == best["behaviour"]
    assert res.info["pareto_front"][0]["behaviour"] == best["behaviour"]
    assert isinstance(res.reward, RewardSpec) and res.step_reward is None
    assert res.search_frames == len(hist) + res.trained.frames
    again = eorp.train(task, TINY, 5, cfg)
    assert again.info["history"] == hist


def test_eorp_end_to_end_on_cartpole_is_deterministic():
    task = tasks.get("cartpole")
    opts = {"population": 2, "offspring": 2, "generations": 1, "candidate_frames": 512, "scale_frames": 256}
    res = train_baseline("eorp", task, TINY, 0, opts)
    info = res.info
    json.dumps(info)
    assert info["candidates"] == len(info["history"]) == 4
    assert res.search_frames == 256 + 4 * 512 + 1024 and res.trained.frames == 1024
    assert info["history"][0]["weights"][-1] == 1.0 and not any(info["history"][0]["weights"][:-1])
    assert info["chosen"]["behaviour"] == max(h["behaviour"] for h in info["history"])
    assert all(0.0 <= h["learning_time"] <= 1.0 and h["episodes"] > 0 for h in info["history"])
    assert res.reward == "original" and res.step_reward is not None
    assert res.step_reward.w_orig == info["chosen"]["original_weight"]
    program = res.step_reward.program
    assert (str(program) if program is not None else None) == info["chosen"]["expression"]
    ev = evaluate(task, res.reward, res.trained.model, 4, step_reward=res.step_reward)
    assert len(ev["return"]) == 4
    again = train_baseline("eorp", task, TINY, 0, opts)
    assert again.info["history"] == info["history"]
    assert again.trained.train_fitness == res.trained.train_fitness


def test_without_the_original_reward_eorp_gives_a_program():
    task = tasks.get("inverted_pendulum")
    opts = {"population": 2, "offspring": 1, "generations": 1, "candidate_frames": 256, "scale_frames": 256,
            "original": False, "features": ["hinge", "hinge_vel"]}  # fmt: skip
    res = train_baseline("eorp", task, TINY, 1, opts)
    assert res.step_reward is None and res.reward.kind == "program"
    assert set(res.reward.program.used_features) <= {"hinge", "hinge_vel"}
    assert str(res.reward.program) == res.info["chosen"]["expression"]
    assert res.info["candidates"] == 3 and math.isfinite(res.info["chosen"]["behaviour"])
    assert all(any(h["weights"]) for h in res.info["history"])  # the all-zero mean is no reward: not a parent
    ev = evaluate(task, res.reward, res.trained.model, 2)
    assert len(ev["return"]) == 2

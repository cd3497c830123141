"""ReLara: settings checks, the reward agent's trajectory, the shaped reward in the PA's batch, the learned reward."""

import json
import math

import pytest
import torch

from revolverl import baselines, tasks
from revolverl.baselines import relara
from revolverl.envs.make import make_env
from revolverl.rl.episodes import evaluate
from revolverl.rl.ppo import PPOConfig, PPOLearner

TINY = dict(frames_per_batch=512, num_envs=8, minibatch_size=256, epochs=2, lr=1e-3, eval_episodes=0)


def tiny(frames: int = 1024, **kw) -> PPOConfig:
    return PPOConfig(frames=frames, **{**TINY, **kw})


@pytest.mark.parametrize(
    "options, key",
    [
        ({"beta": -0.1}, "beta"),
        ({"beta": 1.5}, "beta"),
        ({"shaping_scale": 0.0}, "shaping_scale"),
        ({"lr": 0.0}, "lr"),
        ({"hidden": []}, "hidden"),
        ({"activation": "gelu"}, "activation"),
        ({"gamma": 1.5}, "gamma"),
        ({"lmbda": -1.0}, "lmbda"),
        ({"epochs": 0}, "epochs"),
        ({"entropy_coeff": -0.01}, "entropy_coeff"),
    ],
)
def test_bad_settings_name_the_key(options, key):
    with pytest.raises(ValueError, match=rf"baselines\.relara\.{key}="):
        baselines.config("relara", options)


def test_unknown_key_and_oversized_minibatch_raise():
    with pytest.raises(ValueError, match=r"unknown key baselines\.relara\."):
        baselines.config("relara", {"betta": 0.1})
    with pytest.raises(ValueError, match=r"baselines\.relara\.minibatch_size=4096.*frames_per_batch=512"):
        relara.Config(minibatch_size=4096).ppo(tiny())


def test_reward_agent_ppo_inherits_algo_unless_set():
    algo = tiny(gamma=0.97, lmbda=0.9, epochs=3)
    ppo = relara.Config().ppo(algo)
    assert (ppo.gamma, ppo.lmbda, ppo.epochs, ppo.minibatch_size) == (0.97, 0.9, 3, 256)
    assert (ppo.lr, ppo.hidden, ppo.activation) == (3e-4, (256, 256), "relu")  # the official RA's
    ppo = relara.Config(gamma=0.9, epochs=1, minibatch_size=128, lr=1e-4).ppo(algo)
    assert (ppo.gamma, ppo.epochs, ppo.minibatch_size, ppo.lr) == (0.9, 1, 128, 1e-4)
    assert relara.Config().beta == 0.2 and relara.Config().shaping_scale == 1.0  # run-ReLara.py defaults
    assert relara.Config().ppo(tiny(normalize_obs=True)).normalize_obs  # algo's, unless set
    assert not relara.Config(normalize_obs=False).ppo(tiny(normalize_obs=True)).normalize_obs


def test_on_humanoid_the_reward_agent_needs_its_input_normalised():
    # Humanoid's state reaches ~4,000 beside actions within 0.4: the default learner (no normalisation) passes
    # that to the RA, whose TanhNormal saturates; its parameters are NaN by its third batch, and the option
    # the humanoid results set (baselines.relara.normalize_obs=true) trains it (2026-12-24: every seed failed)
    task, algo = tasks.get("humanoid"), PPOConfig(frames=6144, compile=False)
    with pytest.raises(RuntimeError, match=r"std >= 0\.0"):
        baselines.train("relara", task, algo, seed=1500)
    res = baselines.train("relara", task, algo, seed=1500, options={"normalize_obs": True})
    assert res.info["ra_updates"] == 3 and math.isfinite(res.info["shaping_std"])
    assert all(torch.isfinite(p).all() for p in res.step_reward.ra.ac.parameters())


def evaluate_step(task):
    """One env step's TensorDict as ``evaluate`` hands it to a step reward."""
    env = make_env(task, "original", num_envs=3, seed=5, keep_features=True)
    td = env.reset()
    td.set("action", torch.tensor([0, 1, 1]))
    td, _ = env.step_and_maybe_reset(td)
    env.close()
    return td


def _batch(task_name: str, algo: PPOConfig):
    """One collected PA batch (hook-time view) and the learner."""
    learner = PPOLearner(tasks.get(task_name), "original", algo, seed=0)
    seen = {}
    learner.reward_hook = lambda b: seen.setdefault("batch", b.clone())
    learner.run(algo.frames_per_batch)
    return learner, seen["batch"]


def test_reward_agent_trajectory_is_the_pas_state_action_chain():
    algo = tiny()
    learner, batch = _batch("cartpole", algo)
    task = tasks.get("cartpole")
    ra = relara.RewardAgent(task, 0, relara.Config(shaping_scale=0.5), relara.Config().ppo(algo))
    td = ra.transitions(batch, learner.ac)
    learner.close()
    e, t = batch.batch_size
    assert ra.obs_dim == task.obs_dim + 2  # observation and one-hot action
    x, nx = td.get("observation"), td.get(("next", "observation"))
    assert x.shape == (e, t, 6) and nx.shape == (e, t, 6)
    torch.testing.assert_close(x[..., :4], batch.get("observation"))
    torch.testing.assert_close(x[..., 4:].argmax(-1), batch.get("action"))
    assert bool((x[..., 4:].sum(-1) == 1).all())
    # (s_{t+1}, a_{t+1}) is the next row wherever the episode goes on inside the batch
    done = batch.get(("next", "done")).squeeze(-1)
    inside = ~done[:, :-1]
    assert inside.sum() > 0 and done.sum() > 0
    torch.testing.assert_close(nx[:, :-1][inside], x[:, 1:][inside])
    # at episode ends the next state is the terminal observation, not the reset one
    torch.testing.assert_close(nx[..., :4][done], batch.get(("next", "observation"))[done])
    assert not torch.allclose(nx[:, :-1][done[:, :-1]], x[:, 1:][done[:, :-1]])
    # its reward is the env reward; its actions lie in the shaping range
    torch.testing.assert_close(td.get(("next", "reward")), batch.get(("next", "original_reward")))
    shaping = td.get("action")
    assert shaping.shape == (e, t, 1) and float(shaping.abs().max()) <= 0.5 and float(shaping.std()) > 0.05
    assert torch.isfinite(td.get("action_log_prob")).all()


def test_shaped_reward_enters_the_policy_batch_and_the_agent_learns():
    """The PA's GAE sees r_E + beta * r_A; the RA's weights move after each batch."""
    algo = tiny()
    cfg = relara.Config(beta=0.5)
    task = tasks.get("cartpole")
    learner = PPOLearner(task, "original", algo, seed=0)
    ra = relara.RewardAgent(task, 0, cfg, cfg.ppo(algo))
    trainer = relara._Trainer(learner, ra, cfg)
    seen = []

    def hook(batch):
        before = [p.clone() for p in ra.ac.parameters()]
        trainer(batch)
        seen.append((batch.clone(), before))

    learner.reward_hook = hook
    learner.run()
    learner.close()
    assert len(seen) == 2 and len(trainer.batch_means) == 2
    for batch, _ in seen:
        nxt = batch.get("next")
        bonus = (nxt.get("reward") - nxt.get("original_reward")) / cfg.beta
        assert float(bonus.abs().max()) <= 1.0 + 1e-5 and float(bonus.std()) > 0.1
    assert any(not torch.equal(a, b) for a, b in zip(seen[0][1], seen[1][1], strict=True))
    stats = trainer.stats()
    assert -1.0 <= stats["shaping_min"] < stats["shaping_mean"] < stats["shaping_max"] <= 1.0
    assert 0.1 < stats["shaping_std"] < 1.0


def test_train_is_deterministic_and_returns_the_learned_step_reward():
    algo = tiny()
    first = baselines.train("relara", tasks.get("cartpole"), algo, seed=3)
    again = baselines.train("relara", tasks.get("cartpole"), algo, seed=3)
    assert first.search_frames == first.trained.frames == 1024
    assert first.reward == "original" and isinstance(first.step_reward, relara.ShapedReward)
    assert first.info == again.info and json.loads(json.dumps(first.info)) == first.info
    assert first.info["ra_updates"] == 2 and len(first.trained.curve) == 2
    for a, b in zip(first.trained.model.parameters(), again.trained.model.parameters(), strict=True):
        torch.testing.assert_close(a, b)
    # the learned reward: r_E + beta * the RA's deterministic shaping, summed per episode by evaluate
    task = tasks.get("cartpole")
    out = evaluate(task, "original", first.trained.model, 4, step_reward=first.step_reward)
    assert len(out["return"]) == 4
    ra = first.step_reward.ra
    td = evaluate_step(task)
    expected = td.get(("next", "original_reward")).squeeze(-1) + 0.2 * ra.shaping(
        td.get("observation"), td.get("action")
    ).squeeze(-1)
    torch.testing.assert_close(first.step_reward(td), expected)
    for ret, orig in zip(out["return"], out["original_return"], strict=True):
        assert abs(ret - orig) <= 0.2 * orig + 1e-6  # cartpole: orig = steps, and |beta * r_A| <= 0.2 per step


def test_step_reward_is_frozen_and_beta_zero_leaves_the_env_reward():
    algo = tiny(frames=512)
    task = tasks.get("cartpole")
    res = baselines.train("relara", task, algo, seed=0, options={"beta": 0.0})
    td = evaluate_step(task)
    torch.testing.assert_close(res.step_reward(td), td.get(("next", "original_reward")).squeeze(-1))
    cfg = relara.Config()
    ra = relara.RewardAgent(task, 0, cfg, cfg.ppo(algo))
    frozen = relara.ShapedReward(ra)
    value = frozen(td)
    with torch.no_grad():
        for p in ra.ac.parameters():
            p.add_(1.0)
    torch.testing.assert_close(frozen(td), value)


def test_continuous_task_trains_with_a_bounded_shaping():
    """InvertedPendulum (MuJoCo): the RA reads (obs, ctrl) and its shaping stays in [-scale, scale]."""
    res = baselines.train(
        "relara", tasks.get("inverted_pendulum"), tiny(frames=512), seed=0, options={"shaping_scale": 0.3}
    )
    info = res.info
    assert info["ra_obs_dim"] == 5 and info["ra_updates"] == 1
    assert -0.3 <= info["shaping_min"] < info["shaping_max"] <= 0.3
    assert math.isfinite(info["shaping_std"]) and info["shaping_std"] > 0.01
    assert res.trained.frames == 512

"""ROSA: potential-based shaping from the Shaper's switches enters the Controller's batch; the Shaper learns."""

import dataclasses
import itertools
import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from revolverl import baselines, tasks
from revolverl.baselines import rosa
from revolverl.rl.episodes import evaluate
from revolverl.rl.ppo import PPOConfig, PPOLearner

SMALL = PPOConfig(frames=2048, frames_per_batch=256, num_envs=4, minibatch_size=64, epochs=2, lr=1e-3,
                  gamma=0.98, lmbda=0.8, eval_episodes=0)  # fmt: skip
TINY = dataclasses.replace(SMALL, frames=1024)


@pytest.mark.parametrize(
    "key, value",
    [("num_shaping_actions", 0), ("switch_cost", -1.0), ("bonus_coeff", math.nan), ("potential_scale", 0.0),
     ("potential_hidden", ()), ("rnd_lr", 0.0), ("rnd_embedding", 0), ("lr", -1e-3), ("epochs", 0),
     ("entropy_coeff", -0.1)],
)  # fmt: skip
def test_config_rejects_bad_values(key, value):
    with pytest.raises(ValueError, match=rf"baselines\.rosa\.{key}="):
        rosa.Config(**{key: value})


def test_config_through_registry():
    cfg = baselines.config("rosa", {"switch_cost": 0.3, "epochs": 3})
    assert cfg.switch_cost == 0.3 and cfg.ppo(SMALL).epochs == 3 and cfg.ppo(SMALL).lr == SMALL.lr
    with pytest.raises(ValueError, match=r"unknown key baselines\.rosa\."):
        baselines.config("rosa", {"switching_cost": 1.0})


def _shaped_batches(task, algo, cfg, batches):
    """Run a Controller with a Shaper; keep a copy of each batch right after shaping, and the Shaper's decisions."""
    learner = PPOLearner(task, "original", algo, seed=0)
    shaper = rosa.Shaper(task.obs_dim, algo, cfg)
    seen = []

    def hook(batch):
        shaper(batch, learner.iteration / learner.iterations)
        seen.append((batch.clone(), {k: v.clone() for k, v in shaper.last.items()}))

    learner.reward_hook = hook
    learner.run(batches * algo.frames_per_batch)
    learner.close()
    return shaper, seen


def test_shaping_is_potential_based_and_enters_the_controller_batch():
    task, gamma = tasks.get("cartpole"), SMALL.gamma
    _, seen = _shaped_batches(task, SMALL, rosa.Config(), 2)
    checked = 0
    for batch, last in seen:
        nxt = batch["next"]
        reward, orig = nxt["reward"].squeeze(-1), nxt["original_reward"].squeeze(-1)
        done, term = nxt["done"].squeeze(-1), nxt["terminated"].squeeze(-1)
        # the Controller trains on r + gamma * Phi(s') - Phi(s), Phi = 0 where the Shaper stays out
        torch.testing.assert_close(reward, orig + gamma * last["phi_next"] - last["phi"])
        assert torch.all(last["phi"][last["g"] == 0] == 0) and torch.all(last["phi_next"][term] == 0)
        assert 0 < last["g"].float().mean() < 1 and last["shaping"].abs().max() > 0
        # Phi(s') of a step is Phi(s) of the next step: over a whole episode the shaping telescopes to -Phi(s_0)
        torch.testing.assert_close(last["phi_next"][:, :-1][~done[:, :-1]], last["phi"][:, 1:][~done[:, :-1]])
        for e in range(done.shape[0]):
            ends = torch.nonzero(done[e]).flatten().tolist()
            for start, end in itertools.pairwise(ends):
                s, f = start + 1, last["shaping"][e, start + 1 : end + 1].double()
                discounted = float((f * gamma ** torch.arange(f.numel(), dtype=torch.float64)).sum())
                assert discounted == pytest.approx(-float(last["phi"][e, s]), abs=1e-4)
                checked += 1
    assert checked > 5
    # the decision at a batch's last next state carries over: the potentials agree across the boundary
    (b0, l0), (_, l1) = seen
    going = ~b0["next", "done"].squeeze(-1)[:, -1]
    torch.testing.assert_close(l0["phi_next"][going, -1], l1["phi"][going, 0])


def test_switch_cost_drives_the_shaper_out():
    """A cost far above the bonus: the Shaper's PPO learns to stop intervening; free interventions: it stays in."""
    task, algo = tasks.get("cartpole"), dataclasses.replace(SMALL, minibatch_size=128)
    dear, _ = _shaped_batches(task, algo, rosa.Config(switch_cost=20.0, bonus_coeff=0.0, lr=3e-3, epochs=8), 7)
    free, _ = _shaped_batches(task, algo, rosa.Config(switch_cost=0.0, bonus_coeff=5.0, lr=3e-3, epochs=8), 7)
    assert dear.switch_rates[0] == pytest.approx(0.5, abs=0.1) == free.switch_rates[0]
    assert dear.switch_rates[-1] < 0.2 and free.switch_rates[-1] > 0.7


def test_step_reward_is_the_deterministic_shaping():
    task = tasks.get("cartpole")
    shaper = rosa.Shaper(task.obs_dim, SMALL, rosa.Config())
    torch.manual_seed(1)
    obs, nobs = torch.randn(6, 4), torch.randn(6, 4)
    term = torch.tensor([True, False, False, True, False, False]).unsqueeze(-1)
    td = TensorDict({"observation": obs, "next": {"observation": nobs, "terminated": term,
                     "original_reward": torch.ones(6, 1)}}, batch_size=[6])  # fmt: skip
    out = shaper.step_reward(td)
    now, after = shaper.decide(obs, True), shaper.decide(nobs, True)
    phi, phi_next = shaper.potential(obs, now["g"], now["theta"]), shaper.potential(nobs, after["g"], after["theta"])
    expected = 1.0 + SMALL.gamma * phi_next * (~term.squeeze(-1)) - phi
    assert out.shape == (6,)
    torch.testing.assert_close(out, expected)
    torch.testing.assert_close(shaper.step_reward(td), out)  # deterministic: no state, no sampling
    assert shaper.potential(obs, torch.zeros(6, dtype=torch.long), now["theta"]).abs().sum() == 0


def test_train_is_deterministic_and_evaluates_with_its_reward():
    task = tasks.get("cartpole")
    a = rosa.train(task, TINY, 3, rosa.Config())
    b = rosa.train(task, TINY, 3, rosa.Config())
    assert a.trained.frames == a.search_frames == TINY.frames
    assert a.trained.curve == b.trained.curve and a.info == b.info
    assert 0 < a.info["switch_rate"] < 1 and a.info["shaping_abs_mean"] > 0
    assert sum(a.info["theta_share"]) == pytest.approx(1.0)
    ev = evaluate(task, "original", a.trained.model, 4, step_reward=a.step_reward)
    again = evaluate(task, "original", a.trained.model, 4, step_reward=a.step_reward)
    assert ev == again and len(ev["return"]) == 4
    assert np.all(np.isfinite(ev["return"])) and ev["return"] != ev["original_return"]


def test_train_on_continuous_actions():
    task = tasks.get("inverted_pendulum")
    res = rosa.train(task, TINY, 0, rosa.Config(num_shaping_actions=3))
    assert res.trained.frames == TINY.frames and len(res.info["theta_share"]) == 3
    ev = evaluate(task, "original", res.trained.model, 2, step_reward=res.step_reward)
    assert len(ev["return"]) == 2 and np.all(np.isfinite(ev["return"]))

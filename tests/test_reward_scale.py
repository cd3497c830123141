"""algo.normalize_reward: rewards scaled by a running std of the discounted return, as SB3's VecNormalize."""

import numpy as np
import pytest
import torch
from stable_baselines3.common.running_mean_std import RunningMeanStd

from revolverl import tasks
from revolverl.rl import PPOConfig, PPOLearner, train
from revolverl.rl.norm import ReturnScale
from revolverl.rl.population import train_population, train_population_until


def _sb3_reference(rewards, dones, gamma, clip, eps=1e-8):
    """SB3's VecNormalize.step_wait for one learner's envs: per step, returns, RunningMeanStd, the scaled reward."""
    rms, ret, out = RunningMeanStd(shape=()), np.zeros(rewards.shape[0]), []
    for t in range(rewards.shape[1]):
        ret = ret * gamma + rewards[:, t]
        rms.update(ret)
        out.append(np.clip(rewards[:, t] / np.sqrt(rms.var + eps), -clip, clip))
        ret[dones[:, t]] = 0
    return np.stack(out, 1), rms


def test_one_step_batches_are_sb3s_vecnormalize():
    """Batches of one step each: every update is SB3's per-step one (per learner, over its envs)."""
    rng = np.random.default_rng(0)
    k, e, steps = 2, 3, 60
    rewards, dones = rng.normal(2.0, 3.0, (k, e, steps)), rng.random((k, e, steps)) < 0.1
    scale = ReturnScale(k, gamma=0.9, clip=2.5)
    got = torch.cat([scale(torch.as_tensor(rewards[..., t : t + 1]), torch.as_tensor(dones[..., t : t + 1]))
                     for t in range(steps)], -1).numpy()  # fmt: skip
    for j in range(k):
        want, rms = _sb3_reference(rewards[j], dones[j], 0.9, 2.5)
        np.testing.assert_allclose(got[j], want, rtol=1e-12)
        assert scale.var[j].item() == pytest.approx(rms.var, rel=1e-12)
    assert (np.abs(got) == 2.5).any() and (np.abs(got) < 2.5).any()  # the clip bit, not everywhere


def test_a_batch_merges_all_its_returns_once_and_the_returns_go_on():
    rng = np.random.default_rng(1)
    rewards, dones = rng.normal(size=(1, 4, 10)), rng.random((1, 4, 10)) < 0.2
    scale = ReturnScale(1, gamma=0.99, clip=10.0)
    first = scale(torch.as_tensor(rewards[..., :5]), torch.as_tensor(dones[..., :5]))
    scale(torch.as_tensor(rewards[..., 5:]), torch.as_tensor(dones[..., 5:]))
    # the returns of all ten steps, each batch's merged at once into RunningMeanStd (mean 0, var 1, count 1e-4)
    ret, returns = np.zeros(4), []
    for t in range(10):
        ret = ret * 0.99 + rewards[0, :, t]
        returns.append(ret.copy())
        ret[dones[0, :, t]] = 0
    rms = RunningMeanStd(shape=())
    rms.update(np.stack(returns[:5], 1).ravel())
    np.testing.assert_allclose(first[0].numpy(), np.clip(rewards[0, :, :5] / np.sqrt(rms.var + 1e-8), -10, 10))
    rms.update(np.stack(returns[5:], 1).ravel())
    assert scale.var.item() == pytest.approx(rms.var, rel=1e-12) and scale.count.item() == pytest.approx(rms.count)
    np.testing.assert_allclose(scale.returns[0].numpy(), ret)


CFG = PPOConfig(frames=5 * 256, frames_per_batch=256, num_envs=4, minibatch_size=64, epochs=2, normalize_reward=True)


def test_population_of_one_is_a_single_run_bit_for_bit_and_the_scale_changes_learning():
    task = tasks.get("hopper")
    (pop,) = train_population(task, ["original"], CFG, seeds=[3])
    single = train(task, "original", CFG, seed=3)
    plain = train(task, "original", PPOConfig(**{**CFG.__dict__, "normalize_reward": False}), seed=3)
    for a, b in zip(pop.model.state_dict().values(), single.model.state_dict().values(), strict=True):
        assert all(torch.equal(a[key], b[key]) for key in a)
    assert pop.train_fitness == single.train_fitness and pop.train_returns == single.train_returns
    # the recorded returns are the program's own (here the env's reward), not the scaled ones
    np.testing.assert_allclose(single.train_returns, single.train_original_returns, rtol=1e-5)
    weights = [r.model.state_dict() for r in (single, plain)]
    assert any(not torch.equal(weights[0][m][key], weights[1][m][key]) for m in weights[0] for key in weights[0][m])


def test_return_statistics_travel_in_checkpoints():
    task = tasks.get("cartpole")
    cfg = PPOConfig(**{**CFG.__dict__, "frames": 2048})
    _, cks = train_population_until(task, ["original", "expr:1.0"], cfg, [0, 1], 512)
    stats = [ck["returns"] for ck in cks]
    assert all(st["count"] > 512 and st["var"] > 1.0 for st in stats)  # returns of +1 a step grow past 1
    _, again = train_population_until(task, ["expr:1.0"], cfg, [1], 512, [cks[1]])  # no frames: as it was
    assert again[0]["returns"] == stats[1]
    learner = PPOLearner(task, "original", cfg, seed=0)
    try:
        learner.run(512)
        state = learner.checkpoint()
        assert state["returns"]["count"] > 512
        with pytest.raises(ValueError, match="normalize_reward is on, but a checkpoint has no return statistics"):
            learner.restore({**state, "returns": None})
    finally:
        learner.close()
    off = PPOConfig(**{**cfg.__dict__, "normalize_reward": False})
    assert train_population_until(task, ["original"], off, [0], 512)[1][0]["returns"] is None
    with pytest.raises(ValueError, match=r"algo.reward_clip=0.0 is invalid: must be positive"):
        PPOConfig(reward_clip=0.0)

"""Population PPO: K learners batched in one process behave as K single runs."""

import math

import numpy as np
import pytest
import torch

from revolverl import tasks
from revolverl.analysis import permutation_test
from revolverl.envs import TaskEnv, make_env
from revolverl.envs.transforms import rewards
from revolverl.evaluation import score_seed
from revolverl.rl import PPOConfig, PPOLearner, evaluate, train
from revolverl.rl.core import PPOCore
from revolverl.rl.networks import ActorCritic, BatchedActorCritic, make_actor_critic
from revolverl.rl.population import init_learners, train_population, train_population_until

CPU = torch.device("cpu")
TINY = PPOConfig(frames=2048, frames_per_batch=512, num_envs=4, minibatch_size=128, epochs=2, eval_episodes=4)
# the statistical comparison's budget (cartpole learns visibly in it)
SMALL = PPOConfig(frames=24_576, frames_per_batch=1024, num_envs=8, minibatch_size=256, epochs=10, lr=1e-3,
                  gamma=0.98, lmbda=0.8, eval_episodes=10)  # fmt: skip


def test_plumbing_and_scoring():
    task = tasks.get("cartpole")
    res = train_population(task, ["original", "expr:add(pole_angle, 1.0)"], TINY, seeds=[0, 1])
    assert len(res) == 2
    for r in res:
        assert r.frames == TINY.frames and len(r.curve) == TINY.frames // TINY.frames_per_batch
        assert r.curve[-1][0] == TINY.frames and r.train_fitness and isinstance(r.model, ActorCritic)
        assert len(r.train_fitness) == len(r.train_original_returns) == len(r.train_returns)
        s = score_seed(task, "original", TINY, 0, r, "total", 0.0)  # the evaluator's scoring, unchanged
        assert s.post_episodes == TINY.eval_episodes and math.isfinite(s.F_total)
    # cartpole: M = steps = original return; "original" learner's trained-on return is that too
    assert res[0].train_fitness == res[0].train_original_returns == res[0].train_returns
    assert res[1].train_returns != res[1].train_original_returns


def test_lean_step_matches_torchrl_stepping_and_the_reward_transform():
    """TaskEnv.step_and_reset (the population's lean path) and the rewards of EvolvedReward's function
    give what TorchRL's step_and_maybe_reset through the transform gives."""
    task = tasks.get("cartpole")
    prog = "expr:add(mul(pole_angle, 3.0), prev_cart_velocity)"
    ref = make_env(task, prog, num_envs=6, seed=7, keep_features=True)
    spec = ref.transform.reward
    ours = TaskEnv(task, 6, 7, features=spec.program.used_features)
    td, obs = ref.reset(), ours.reset().get("observation")
    gen = torch.Generator().manual_seed(0)
    for _ in range(60):  # long enough for resets
        torch.testing.assert_close(obs, td.get("observation"))
        action = torch.randint(0, 2, (6,), generator=gen)
        td.set("action", action)
        td, td_next = ref.step_and_maybe_reset(td)
        (out, obs), nxt = ours.step_and_reset(action), td.get("next")
        for key in ("observation", "done", "episode_fitness", "episode_original_return"):
            assert torch.equal(out.get(key), nxt.get(key)), key
        feats = {n: out["features"].get(n)[None] for n in spec.program.used_features}
        reward = rewards([spec], out.get("reward").reshape(1, 6), None, feats)
        assert torch.equal(reward.reshape(6, 1), nxt.get("reward"))
        td = td_next


def test_initial_weights_are_single_runs_and_independent_of_others():
    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=1024, frames_per_batch=512, num_envs=4, minibatch_size=128)
    spec = make_env(task, num_envs=4).action_spec
    acs = init_learners(task, spec, cfg, [5, 11])
    single = PPOLearner(task, "original", cfg, seed=11)
    for a, b in zip(acs[1].parameters(), single.ac.parameters(), strict=True):
        assert torch.equal(a, b)
    single.close()
    other = init_learners(task, spec, cfg, [99, 11])[1]
    assert all(torch.equal(a, b) for a, b in zip(acs[1].parameters(), other.parameters(), strict=True))


def _observations(task, *shape: int) -> torch.Tensor:
    if task.obs_categories:  # state indices, a few states often (skewed statistics)
        return torch.randint(0, task.obs_categories, (*shape, 1)) % torch.randint(5, task.obs_categories, (1,))
    return torch.randn(*shape, task.obs_dim) * 2 + 1


@pytest.mark.parametrize("name, entropy", [("cartpole", 0.01), ("mock", 0.0), ("taxi", 0.01)])
def test_batched_loss_and_step_equal_single_learners(name, entropy):
    """Learner k's loss and clipped Adam step in a population of 3 equal those of a population of one."""
    task = tasks.get(name)
    env = make_env(task, num_envs=4)
    # small: clipping is active; eager (auto would compile mock's continuous step at the default 1M frames)
    cfg = PPOConfig(entropy_coeff=entropy, max_grad_norm=0.05, minibatch_size=32, compile=False, normalize_obs=True)
    acs = init_learners(task, env.action_spec, cfg, [0, 1, 2])
    for ac in acs:
        ac.norm.update(_observations(task, 50))
    net = BatchedActorCritic(acs, torch.device("cpu"))
    n = 32
    with torch.no_grad():
        obs = _observations(task, 3, n)
        z = net.norm(obs)
        action = net.dist(z).sample()
        logp = net.dist(z).log_prob(action) + 0.1 * torch.randn(3, n)  # ratios != 1
    adv, target = torch.randn(3, n), torch.randn(3, n)
    core = PPOCore(net, cfg)
    torch.manual_seed(0)
    losses = core.loss(z, action, logp, adv, target)
    core.step(z, action, logp, adv, target)
    for k, ac in enumerate(acs):  # learner k alone: a population of one
        alone = PPOCore(BatchedActorCritic([ac], CPU), cfg)
        one = [x[k : k + 1] for x in (obs, action, logp, adv, target)]
        torch.manual_seed(0)  # the entropy estimate of TanhNormal samples: same draws only for k = 0
        loss = alone.loss(alone.net.norm(one[0]), *one[1:])
        if k == 0 or task.discrete_actions or not entropy:
            torch.testing.assert_close(losses[k], loss[0], rtol=1e-5, atol=1e-6)
        alone.step(alone.net.norm(one[0]), *one[1:])
        for a, b in zip(alone.net.parameters(), net.parameters(), strict=True):
            torch.testing.assert_close(a[0], b[k], rtol=1e-5, atol=1e-6)


def test_index_observations_train_as_their_one_hot():
    """Taxi's index observation: the batched networks and their statistics equal those on the one-hot."""
    task, n = tasks.get("taxi"), 500
    spec = make_env(task, num_envs=4).action_spec
    cfg = PPOConfig(normalize_obs=True)  # Taxi's (conf/algo_env/ppo_taxi.yaml): its statistics are checked
    index = init_learners(task, spec, cfg, [0, 1])
    dense = []
    for s in (0, 1):  # as init_learners, with a dense observation
        torch.manual_seed(s)
        dense.append(make_actor_critic(n, spec, 6, normalize_obs=True))
    net_i, net_d = BatchedActorCritic(index, CPU), BatchedActorCritic(dense, CPU)
    obs = _observations(task, 2, 300)
    one_hot = torch.nn.functional.one_hot(obs[..., 0], n).float()
    net_i.update_norm(obs)
    net_d.update_norm(one_hot)
    torch.testing.assert_close(net_i.var, net_d.var)
    z_i, z_d = net_i.norm(obs), net_d.norm(one_hot)
    torch.testing.assert_close(net_i.dist(z_i).logits, net_d.dist(z_d).logits)
    torch.testing.assert_close(net_i.values(z_i), net_d.values(z_d))
    # one update step from the same state: the same weights after it
    action, logp = net_d.dist(z_d).sample().detach(), torch.zeros(2, 300)
    adv, target = torch.randn(2, 300), torch.randn(2, 300)
    for net, z in ((net_i, z_i), (net_d, z_d)):
        PPOCore(net, cfg).step(z, action, logp, adv, target)
    for a, b in zip(net_i.parameters(), net_d.parameters(), strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)


def test_resume_from_checkpoints_in_any_grouping():
    """train_population_until: checkpoints round-trip exactly, survivors go on in another population."""
    task = tasks.get("cartpole")
    cfg = PPOConfig(**{**TINY.__dict__, "frames": 4096})
    progs, seeds = ["original", "expr:add(pole_angle, 1.0)", "expr:1.0"], [0, 1, 2]
    low, cks = train_population_until(task, progs, cfg, seeds, 1024)
    assert [r.frames for r in low] == [1024] * 3 and [c["iteration"] for c in cks] == [2] * 3
    minibatches = cfg.epochs * cfg.frames_per_batch // cfg.minibatch_size
    assert all(c["optim"]["step"] == 2 * minibatches for c in cks)
    # going on for no frames, in another grouping, gives back the same learners bit for bit
    same, again = train_population_until(task, [progs[2], progs[0]], cfg, [2, 0], 1024, [cks[2], cks[0]])
    for r, c, j in zip(same, again, (2, 0), strict=True):
        torch.testing.assert_close(r.model.state_dict(), low[j].model.state_dict(), rtol=0, atol=0)
        for a, b in zip(c["optim"]["exp_avg"] + c["optim"]["exp_avg_sq"],
                        cks[j]["optim"]["exp_avg"] + cks[j]["optim"]["exp_avg_sq"], strict=True):  # fmt: skip
            assert torch.equal(a, b)
        assert r.train_fitness == low[j].train_fitness and r.curve == low[j].curve
    # resumed to the full budget: one record of the whole run, the full run's schedule of updates
    full, done = train_population_until(task, [progs[2], progs[0]], cfg, [2, 0], cfg.frames, [cks[2], cks[0]])
    for r, c, j in zip(full, done, (2, 0), strict=True):
        assert r.frames == cfg.frames and len(r.curve) == cfg.frames // cfg.frames_per_batch
        assert r.curve[:2] == low[j].curve and r.train_fitness[: len(low[j].train_fitness)] == low[j].train_fitness
        assert c["iteration"] == 8 and c["optim"]["step"] == 8 * minibatches
        with pytest.raises(AssertionError):  # it trained on
            torch.testing.assert_close(r.model.state_dict(), low[j].model.state_dict(), rtol=0, atol=0)
    with pytest.raises(ValueError, match="one per learner"):
        train_population_until(task, progs[:2], cfg, [0, 1], 2048, cks)
    with pytest.raises(ValueError, match=r"iterations \[2, 8\]"):
        train_population_until(task, progs[:2], cfg, [0, 1], 4096, [cks[0], done[0]])


def test_zero_reward_learner_does_not_learn():
    task = tasks.get("cartpole")
    cfg = PPOConfig(**{**SMALL.__dict__, "frames": 12_288, "eval_episodes": 0})
    res = train_population(task, ["original", "expr:0.0", "original"], cfg, seeds=[0, 1, 2])
    assert all(r == 0.0 for r in res[1].train_returns)
    late = [np.mean([row[1] for row in r.curve[-3:]]) for r in res]
    assert late[1] < 30 < min(late[0], late[2])  # random play balances ~22 steps


def test_continuous_population_learns_shapes():
    task = tasks.get("mock")
    res = train_population(task, ["original", "no_penalty", "expr:x_velocity"], TINY, seeds=[0, 1, 2])
    assert all(r.frames == TINY.frames and r.model.discrete == 0 for r in res)
    s = score_seed(task, "original", TINY, 0, res[0], "total", 0.0)
    assert math.isfinite(s.F_post)


@pytest.mark.slow
def test_population_matches_single_runs_statistically():
    """K=6 population learners vs 6 single runs, same settings: no detectable difference in F_train, F_post.

    Runs are deterministic for fixed seeds, so this is not flaky; alpha = 0.01 per metric. Slow: 12
    trainings, 300k frames in all (K = 1 is checked bit for bit against a single run in every CI).
    """
    task, seeds = tasks.get("cartpole"), list(range(6))
    pop = [score_seed(task, "original", SMALL, s, r, "total", 0.0)
           for s, r in zip(seeds, train_population(task, ["original"] * 6, SMALL, seeds), strict=True)]  # fmt: skip
    single = [score_seed(task, "original", SMALL, s, train(task, "original", SMALL, seed=s), "total", 0.0)
              for s in seeds]  # fmt: skip
    for key in ("F_train", "F_post"):
        a, b = [getattr(r, key) for r in pop], [getattr(r, key) for r in single]
        p = permutation_test(a, b, n=20_000, seed=0).pvalue
        assert p > 0.01, (key, a, b, p)
    assert np.mean([r.F_train for r in pop]) > 50  # it learns (random: ~22)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_population_and_halving_resume_on_cuda():
    """The population trainer on CUDA (native Taxi): trains, checkpoints and goes on as on CPU."""
    task = tasks.get("taxi")
    cfg = PPOConfig(frames=8192, frames_per_batch=1024, num_envs=16, minibatch_size=256, epochs=2,
                    eval_episodes=2, device="cuda")  # fmt: skip
    progs = ["original", "expr:-1.0", "expr:mul(-0.5, destination)"]
    low, cks = train_population_until(task, progs, cfg, [0, 1, 2], 2048)
    assert all(r.frames == 2048 for r in low) and all(c["iteration"] == 2 for c in cks)
    assert all(t.device.type == "cpu" for c in cks for t in c["optim"]["exp_avg"])  # checkpoints travel on CPU
    full, _ = train_population_until(task, progs[1:], cfg, [1, 2], cfg.frames, cks[1:])
    for r in full:
        assert r.frames == cfg.frames and len(r.curve) == 8 and r.model is not None
        assert all(p.device.type == "cpu" for p in r.model.parameters())
        s = score_seed(task, "original", cfg, 0, r, "total", 0.0)
        assert s.post_episodes == 2 and math.isfinite(s.F_total)


@pytest.mark.parametrize(
    "name, reward, dist",
    [
        ("cartpole", "expr:add(mul(pole_angle, -3.0), 1.0)", "tanh_normal"),
        ("taxi", "original", "tanh_normal"),
        ("hopper", "no_penalty", "tanh_normal"),
        ("hopper", "original", "normal"),
    ],
)
def test_population_of_one_is_a_single_run_bit_for_bit(name, reward, dist):
    """K = 1 of the population trainer and PPOLearner (the collector path) run the same core on the same
    stream: the same weights, training episodes (F_train) and evaluation episodes (F_post), the staggered
    starts and the cut episodes left out of F_train included (5 x 256 frames: past Taxi's 200-step limit)."""
    task = tasks.get(name)
    cfg = PPOConfig(
        frames=5 * 256, frames_per_batch=256, num_envs=4, minibatch_size=64, epochs=2, entropy_coeff=0.01, dist=dist
    )
    (pop,) = train_population(task, [reward], cfg, seeds=[7])
    single = train(task, reward, cfg, seed=7)
    assert pop.frames == single.frames == cfg.frames and pop.train_fitness  # some episodes ended
    assert pop.train_fitness == single.train_fitness
    assert pop.train_original_returns == single.train_original_returns and pop.train_returns == single.train_returns
    np.testing.assert_array_equal(np.asarray(pop.curve), np.asarray(single.curve))  # NaN where none ended
    for a, b in zip(pop.model.state_dict().values(), single.model.state_dict().values(), strict=True):
        for k in a:
            assert torch.equal(a[k], b[k]), k
    post = [evaluate(task, reward, r.model, episodes=4, seed=123)["fitness"] for r in (pop, single)]
    assert post[0] == post[1] and len(post[0]) == 4

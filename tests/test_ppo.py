"""PPO: the core's loss equals ClipPPOLoss, normalisation statistics, and learning that improves."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from revolverl import tasks
from revolverl.envs import make_env
from revolverl.evaluation import combine, run_seed
from revolverl.rl import PPOConfig, evaluate, train
from revolverl.rl.core import PPOCore
from revolverl.rl.networks import BatchedActorCritic, action_dist, make_actor_critic
from revolverl.rl.norm import RunningNorm


def _ordered(ac):
    """The module's parameters in BatchedActorCritic.parameters()'s order (policy, value, log-scale)."""
    lin = [[m for m in body.modules() if isinstance(m, torch.nn.Linear)] for body in (ac.policy_body, ac.value_body)]
    out = [t for layers in lin for m in layers for t in (m.weight, m.bias)]
    return out + ([] if ac.discrete else [ac.policy_body[1].state_independent_scale])


@pytest.mark.parametrize(
    "name, entropy, dist",
    [
        ("hopper", 0.0, "tanh_normal"),
        ("hopper", 0.01, "normal"),
        ("cartpole", 0.01, "tanh_normal"),
        ("taxi", 0.01, "tanh_normal"),
    ],
)
def test_core_loss_equals_clip_ppo_loss(name, entropy, dist):
    """PPOCore's loss of one learner (K = 1) and its gradients are TorchRL's ClipPPOLoss on the same modules
    (a Normal policy's entropy exact, as ClipPPOLoss takes it)."""
    torch.manual_seed(0)  # the data, not the tests run before in this worker, decide the summation-order noise
    task = tasks.get(name)
    env = make_env(task, "original", num_envs=4, seed=0)
    ac = make_actor_critic(
        task.obs_dim,
        env.action_spec,
        task.discrete_actions,
        normalize_obs=True,
        obs_categories=task.obs_categories,
        dist=dist,
    )
    if task.obs_categories:
        ac.norm.update(torch.randint(0, 50, (100, 1)))
    else:
        ac.norm.update(torch.randn(100, task.obs_dim) * 3 + 1)
    with torch.no_grad():
        td = env.rollout(32, ac.collector_policy(), break_when_any_done=False)
        GAE(gamma=0.99, lmbda=0.95, value_network=ac.critic)(td)
        for p in ac.policy_body.parameters():  # move away from the behaviour policy: ratios != 1
            p.add_(0.05 * torch.randn_like(p))
    data = td.reshape(-1)[:64]
    ref = ClipPPOLoss(ac.actor, ac.critic, entropy_bonus=entropy > 0, entropy_coeff=entropy, critic_coeff=0.5,
                      loss_critic_type="l2", normalize_advantage=True)  # fmt: skip
    net = BatchedActorCritic([ac])
    core = PPOCore(net, PPOConfig(entropy_coeff=entropy, dist=dist))
    inputs = [data.get(k) for k in ("action", "action_log_prob")]
    inputs += [data.get(k).squeeze(-1) for k in ("advantage", "value_target")]

    def ours():
        return core.loss(net.norm(data.get("observation")[None]), *(x[None] for x in inputs))[0]

    def theirs():
        return sum(v for k, v in ref(data).items() if k.startswith("loss_"))

    torch.manual_seed(0)
    expected = theirs()
    torch.manual_seed(0)
    torch.testing.assert_close(ours(), expected, rtol=1e-6, atol=1e-7)
    torch.manual_seed(0)
    g_ref = torch.autograd.grad(theirs(), _ordered(ac))
    torch.manual_seed(0)
    g_core = torch.autograd.grad(ours(), net.parameters())
    # a weight is stacked as [K, in, out] (nn.Linear's transposed). Taxi's one-hot gradient is a scatter of rows,
    # not the dense one-hot's matmul: another summation order, ~1e-6 apart on its small entries (the largest: ~20)
    atol = 1e-6 if task.obs_categories else 1e-7
    for a, b in zip(g_ref, g_core, strict=True):
        torch.testing.assert_close(b[0].T if a.ndim == 2 else b.reshape(a.shape), a, rtol=1e-5, atol=atol)


def test_running_norm_matches_numpy():
    norm = RunningNorm(3)
    chunks = [torch.randn(50, 3) * torch.tensor([1.0, 5.0, 0.1]) + 2 for _ in range(4)]
    for c in chunks:
        norm.update(c)
    allx = torch.cat(chunks).numpy()
    np.testing.assert_allclose(norm.mean.numpy(), allx.mean(0), rtol=1e-5)
    np.testing.assert_allclose(norm.var.numpy(), allx.var(0), rtol=1e-4)
    assert norm(torch.full((1, 3), 1e6)).max() == 10.0  # clipped


def test_index_observation_networks_are_those_of_its_one_hot():
    """OneHotNorm + OneHotLinear on state indices = RunningNorm + Linear on their one-hot vectors."""
    n, spec = 40, make_env(tasks.get("taxi"), num_envs=2).action_spec
    torch.manual_seed(1)
    dense = make_actor_critic(n, spec, 6, normalize_obs=True)
    torch.manual_seed(1)
    index = make_actor_critic(n, spec, 6, normalize_obs=True, obs_categories=n)
    for a, b in zip(dense.state_dict().values(), index.state_dict().values(), strict=True):  # same init and keys
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    obs = torch.cat([torch.randint(0, n, (200, 1)), torch.full((300, 1), 3)])  # state 3 common: clipping on
    one_hot = torch.nn.functional.one_hot(obs[:, 0], n).float()
    dense.norm.update(one_hot)
    index.norm.update(obs)
    torch.testing.assert_close(index.norm.mean, dense.norm.mean)
    torch.testing.assert_close(index.norm.var, dense.norm.var)
    q = torch.arange(n).unsqueeze(1)
    q_dense = torch.nn.functional.one_hot(q[:, 0], n).float()
    assert dense.norm(q_dense).min() < -1 and dense.norm(q_dense).max() == 10.0  # both clips reached
    torch.testing.assert_close(index.dist(q).logits, dense.dist(q_dense).logits)
    v_i, v_d = index.critic(TensorDict(observation=q)), dense.critic(TensorDict(observation=q_dense))
    torch.testing.assert_close(v_i["state_value"], v_d["state_value"])
    g_i = torch.autograd.grad(v_i["state_value"].sum(), index.value_body[0].weight)[0]
    g_d = torch.autograd.grad(v_d["state_value"].sum(), dense.value_body[0].weight)[0]
    torch.testing.assert_close(g_i, g_d)
    with pytest.raises(ValueError, match="obs_categories=7 must equal obs_dim=40"):
        make_actor_critic(n, spec, 6, obs_categories=7)


@pytest.mark.parametrize("dist", ["tanh_normal", "normal"])
def test_collector_policy_is_the_actor(dist):
    task = tasks.get("hopper")
    env = make_env(task, "original", num_envs=3, seed=0)
    ac = make_actor_critic(task.obs_dim, env.action_spec, 0, dist=dist)
    td = env.reset()
    from torchrl.envs import ExplorationType, set_exploration_type

    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a = ac.actor(td.clone())["action"]
        b = ac.collector_policy()(td.clone())
    torch.testing.assert_close(a, b["action"])
    dist = ac.dist(td["observation"])
    torch.testing.assert_close(b["action_log_prob"], dist.log_prob(a))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"frames": -5}, "algo.frames=-5"),
        ({"minibatch_size": 4096}, "algo.minibatch_size=4096"),
        ({"frames_per_batch": 1000, "num_envs": 16}, "multiple of"),
        ({"dist": "beta"}, "algo.dist='beta' is invalid: must be normal or tanh_normal"),
    ],
)
def test_bad_ppo_config(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PPOConfig(**kwargs)


def test_cartpole_learning_improves_and_evaluation_counts_episodes():
    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=24_576, frames_per_batch=1024, num_envs=8, minibatch_size=256, epochs=10, lr=1e-3,
                    gamma=0.98, lmbda=0.8, eval_episodes=0)  # fmt: skip
    result = train(task, "original", cfg, seed=0)
    first = np.nanmean([row[1] for row in result.curve[:2]])
    last = np.nanmean([row[1] for row in result.curve[-3:]])
    assert result.frames == 24_576
    assert first < 40 and last > 2 * first  # random play balances ~22 steps
    post = evaluate(task, "original", result.model, episodes=7, num_envs=3)
    assert len(post["fitness"]) == 7
    assert post["fitness"] == post["original_return"]  # CartPole: M = steps = original return


def test_run_seed_fitness_components():
    task = tasks.get("mock")
    cfg = PPOConfig(frames=2048, frames_per_batch=512, num_envs=4, minibatch_size=256, epochs=2, eval_episodes=4)
    res, trained = run_seed(task, "original", cfg, seed=1, mode="total")
    assert res.train_episodes == 2048 // 20 // 4 * 4 or res.train_episodes > 0
    assert res.post_episodes == 4
    assert res.F_total == pytest.approx(res.F_train + res.F_post)
    assert res.F_train == pytest.approx(np.mean(trained.train_fitness))
    assert combine(1.0, 2.0, "post") == 2.0 and combine(1.0, 2.0, "train") == 1.0
    with pytest.raises(ValueError, match=r"fitness\.mode='both'"):
        combine(1.0, 2.0, "both")


def _train_recipe(tmp_path, *args):
    return subprocess.run(
        [sys.executable, "recipes/train.py", *args, f"hydra.run.dir={tmp_path}"],
        capture_output=True, text=True, cwd=Path(__file__).parents[1], timeout=600,
    )  # fmt: skip


def test_train_recipe_writes_outputs(tmp_path):
    proc = _train_recipe(tmp_path, "env=mock", "experiment=quick", "reward='expr:mul(2.0, x_velocity)'")
    assert proc.returncode == 0, proc.stderr[-2000:]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("F_train", "F_post", "F_total", "original_return", "episodes", "frames", "wall_time"):
        assert key in metrics
    assert metrics["frames"] == 4096 and metrics["reward"] == "mul(2.0, x_velocity)"
    assert math.isclose(metrics["F_total"], metrics["F_train"] + metrics["F_post"])
    lines = (tmp_path / "learning_curve.csv").read_text().splitlines()
    assert lines[0] == "frames,mean_fitness,mean_original_return,mean_program_return" and len(lines) == 1 + 4096 // 2048
    state = torch.load(tmp_path / "policy.pt")
    assert state["env"] == "mock" and state["algo"]["name"] == "ppo"
    task = tasks.get("mock")
    env = make_env(task, "original")
    algo = state["algo"]  # the saved training's network settings (the mock's algo_env normalises observations)
    ac = make_actor_critic(
        task.obs_dim, env.action_spec, task.discrete_actions, normalize_obs=algo["normalize_obs"], dist=algo["dist"]
    )
    obs = torch.randn(5, task.obs_dim)
    before = ac.dist(obs).mean
    ac.load_state_dict(state["state_dict"])  # the saved policy loads back into a fresh actor-critic
    assert not torch.equal(ac.dist(obs).mean, before)
    assert all(torch.equal(v, state["state_dict"]["policy_body"][k]) for k, v in ac.policy_body.state_dict().items())


def test_train_recipe_unknown_env_lists_accepted(tmp_path):
    proc = _train_recipe(tmp_path, "env=nope")
    assert proc.returncode != 0
    assert "Could not find 'env/nope'" in proc.stderr and "taxi" in proc.stderr


@pytest.mark.slow
def test_cartpole_reaches_475_within_200k_frames(tmp_path):
    proc = _train_recipe(tmp_path, "env=cartpole", "algo.frames=200000", "algo.eval_episodes=20")
    assert proc.returncode == 0, proc.stderr[-2000:]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["F_post"] >= 475


@pytest.mark.slow
def test_taxi_minus_one_per_step_delivers_within_1m_frames(tmp_path):
    proc = _train_recipe(tmp_path, "env=taxi", "reward='expr:-1.0'", "algo.frames=1000000", "algo.eval_episodes=50")
    assert proc.returncode == 0, proc.stderr[-2000:]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["F_post"] > 0
    delivered = np.mean([m > 0 for m in metrics["post_fitness"]])
    assert delivered > 0.5


def test_training_in_segments_equals_one_run():
    """PPOLearner.run in pieces continues the same schedule: identical curve and weights to train()."""
    from revolverl.rl import PPOLearner

    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=3 * 512, frames_per_batch=512, num_envs=8, epochs=2, minibatch_size=128)
    whole = train(task, "original", cfg, seed=3)
    learner = PPOLearner(task, "original", cfg, seed=3)
    learner.run(512)
    assert learner.iteration == 1 and not learner.done
    pieces = learner.run()  # the rest
    assert learner.done and learner.run(512).frames == pieces.frames  # nothing beyond cfg.frames
    learner.close()
    assert pieces.frames == whole.frames == 3 * 512
    np.testing.assert_allclose(np.asarray(pieces.curve), np.asarray(whole.curve), equal_nan=True)
    for a, b in zip(pieces.model.parameters(), whole.model.parameters(), strict=True):
        assert torch.equal(a, b)


def test_checkpoint_restore_continues_in_a_new_learner():
    """A learner restored from a checkpoint goes on with the same schedule, weights and record."""
    from revolverl.rl import PPOLearner

    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=3 * 512, frames_per_batch=512, num_envs=8, epochs=2, minibatch_size=128)
    first = PPOLearner(task, "original", cfg, seed=5)
    first.run(1024)
    ck = first.checkpoint()
    first.close()
    second = PPOLearner(task, "original", cfg, seed=5)
    second.restore(ck)
    assert second.iteration == 2 and second.result.frames == 1024 and len(second.result.curve) == 2
    for a, b in zip(second.ac.parameters(), first.ac.parameters(), strict=True):
        assert torch.equal(a, b)
    done = second.run()
    second.close()
    assert done.frames == 3 * 512 and len(done.curve) == 3 and second.done
    assert done.train_fitness[: len(ck["result"]["train_fitness"])] == ck["result"]["train_fitness"]


def test_reward_hook_rewrites_the_trained_on_reward_and_its_recorded_returns():
    from revolverl.rl import PPOLearner

    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=2 * 512, frames_per_batch=512, num_envs=8, epochs=1, minibatch_size=256)
    learner = PPOLearner(task, "original", cfg, seed=0)
    seen = []

    def hook(batch):
        seen.append(batch.get(("next", "reward")).clone())
        batch.set(("next", "reward"), torch.full_like(seen[-1], 2.0))

    learner.reward_hook = hook
    result = learner.run()
    learner.close()
    assert len(seen) == 2 and all(float(r.sum()) == 512 for r in seen)  # CartPole pays 1 per step
    # CartPole's M is the episode length: a reward of 2 per step returns twice it, across batch boundaries
    assert len(result.train_returns) > 10
    np.testing.assert_allclose(result.train_returns, 2 * np.asarray(result.train_fitness))
    np.testing.assert_allclose(result.train_original_returns, result.train_fitness)


def test_training_with_worker_processes_finishes_and_closes_once():
    """algo.num_workers=2: a ParallelEnv of two processes; closing the learner must not close it twice."""
    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=512, frames_per_batch=256, num_envs=4, num_workers=2, epochs=1, minibatch_size=128)
    result = train(task, "original", cfg, seed=0)
    assert result.frames == 512 and len(result.curve) == 2


def test_update_takes_a_batch_smaller_than_a_minibatch_as_one():
    """A shaper's subset of 10 samples with minibatches of 64 still gets its epochs of updates."""
    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=512, frames_per_batch=512, num_envs=8, epochs=2, minibatch_size=64)
    net = BatchedActorCritic([make_actor_critic(task.obs_dim, make_env(task).action_spec, task.discrete_actions)])
    before = [p.detach().clone() for p in net.parameters()]
    PPOCore(net, cfg).update(torch.randn(1, 10, 4), torch.randint(0, 2, (1, 10)), torch.full((1, 10), -0.69),
                             torch.randn(1, 10), torch.randn(1, 10))  # fmt: skip
    assert all(not torch.equal(a, b) for a, b in zip(before, net.parameters(), strict=True))


@pytest.mark.parametrize("name", ["hopper", "taxi"])
def test_compiled_step_matches_the_eager_one(name):
    """algo.compile: one PPO iteration of K = 2 learners ends at the eager step's weights, up to rounding.

    Hopper: TanhNormal, dense observations; Taxi: Categorical on index observations (OneHot).
    """
    task = tasks.get(name)
    spec = make_env(task, num_envs=4).action_spec
    k, e, t = 2, 4, 32
    if task.obs_categories:
        obs, next_obs = (torch.randint(0, task.obs_categories, (k, e, t, 1)) for _ in range(2))
    else:
        obs, next_obs = torch.randn(k, e, t, task.obs_dim), torch.randn(k, e, t, task.obs_dim)
    action = torch.stack([torch.stack([spec.rand() for _ in range(t)], 1) for _ in range(k)])  # [K, E, T, ...]
    log_prob, reward, done = torch.full((k, e, t), -1.2), torch.randn(k, e, t), torch.rand(k, e, t) < 0.1
    weights = {}
    for compiled in (False, True):
        torch.manual_seed(0)
        acs = [make_actor_critic(task.obs_dim, spec, task.discrete_actions, obs_categories=task.obs_categories)
               for _ in range(k)]  # fmt: skip
        net = BatchedActorCritic(acs)
        cfg = PPOConfig(frames_per_batch=e * t, num_envs=e, minibatch_size=32, epochs=3, compile=compiled)
        core = PPOCore(net, cfg)
        before = [p.detach().clone() for p in net.parameters()]
        core.learn(0.0, obs, action, log_prob, next_obs, reward, done, done)
        weights[compiled] = [p.detach().clone() for p in net.parameters()]
    moved = max((a - b).abs().max().item() for a, b in zip(weights[False], before, strict=True))
    assert moved > 1e-3  # the update moved the weights (12 Adam steps of lr 3e-4)
    for a, b in zip(weights[True], weights[False], strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=1e-5)


@pytest.mark.parametrize("dist", ["tanh_normal", "normal"])
def test_sample_draws_what_dist_sample_draws_and_compiles_to_the_same_draws(dist):
    """``BatchedActorCritic.sample`` gives ``dist.sample()``'s bits; the compiled rollout step, the same draws.

    Under ``algo.compile`` the rollout's continuous sampling is a compiled graph; its noise comes from
    torch's generator, so from one seed both paths draw the same numbers (up to rounding).
    """
    task = tasks.get("hopper")
    spec = make_env(task, num_envs=4).action_spec
    torch.manual_seed(0)
    net = BatchedActorCritic([make_actor_critic(task.obs_dim, spec, 0, dist=dist) for _ in range(2)])
    obs = 3 * torch.randn(2, 5, task.obs_dim)
    net.update_norm(obs)
    with torch.no_grad():
        torch.manual_seed(1)
        policy = net.dist(net.norm(obs))
        want = policy.sample()
        want_log_prob = policy.log_prob(want)
        torch.manual_seed(1)
        got, got_log_prob = net.sample(obs)
    assert torch.equal(got, want) and torch.equal(got_log_prob, want_log_prob)
    acts = {}
    for compiled in (False, True):
        core = PPOCore(net, PPOConfig(frames_per_batch=64, num_envs=4, minibatch_size=32, compile=compiled, dist=dist))
        torch.manual_seed(2)
        acts[compiled] = core.act(obs)
        assert acts[compiled][0].shape == (2, 5, spec.shape[-1]) and acts[compiled][1].shape == (2, 5)
    torch.testing.assert_close(acts[True][0], acts[False][0], rtol=0, atol=1e-6)
    torch.testing.assert_close(acts[True][1], acts[False][1], rtol=1e-5, atol=1e-5)
    assert not torch.equal(acts[False][0], got)  # seed 2 draws other actions: the match comes from the shared noise


def test_staggered_starts_end_the_first_episodes_out_of_phase_and_evaluation_envs_together():
    """A training env (stagger) truncates sub-env i's first episode at 1000 - 250 i steps, then runs whole
    episodes (so the four stay out of phase); an evaluation env (make_env's default) ends all four at 1000."""
    task = tasks.get("swimmer")
    ends = {}
    for stagger in (True, False):
        env = make_env(task, "original", num_envs=4, seed=0, stagger=stagger).base_env
        env.start()
        action = torch.zeros(4, *env.action_spec.shape[1:])
        steps = [[] for _ in range(4)]
        for t in range(1, 2001):
            out = env.advance(action)
            assert not out.terminated.any()
            for i in out.truncated.nonzero().flatten().tolist():
                steps[i].append(t)
            if out.truncated.any():
                env.start(out.truncated)
        ends[stagger] = steps
        assert env.staggered.tolist() == ([False, True, True, True] if stagger else [False] * 4)
    assert ends[True] == [[1000, 2000], [750, 1750], [500, 1500], [250, 1250]]
    assert ends[False] == [[1000, 2000]] * 4


@pytest.mark.parametrize("population", [False, True])
def test_the_episodes_a_staggered_start_cut_short_are_left_out_of_f_train(population):
    """Swimmer never terminates: of 4 sub-envs x 1280 steps, staggered, sub-env 0 ends a whole episode at
    1000 and sub-env 3 its second at 1250 (250 + 1000); the cut ones (750, 500, 250 steps) are not
    recorded. Unstaggered, all four end at 1000. The single run and a population learner agree."""
    from revolverl.rl.population import train_population

    task = tasks.get("swimmer")
    counts = {}
    for stagger in (True, False):
        cfg = PPOConfig(frames=5 * 1024, frames_per_batch=1024, num_envs=4, epochs=1, stagger_starts=stagger)
        res = train_population(task, ["original"], cfg, seeds=[3])[0] if population else train(task, "original", cfg)
        counts[stagger] = len(res.train_fitness)
        assert res.frames == 5 * 1024 and len(res.train_returns) == counts[stagger]
        assert sum(1 for row in res.curve if not math.isnan(row[1])) == (2 if stagger else 1)  # batches 4 and 5
    assert counts == {True: 2, False: 4}


def test_a_normal_policy_acts_out_of_bounds_and_the_env_clips():
    """``algo.dist=normal``: greedy action ``loc``, samples beyond the bounds; the task env clips them (the
    simulator and the control cost see the bound) and keeps the policy's action in the rollout."""
    from torchrl.modules import IndependentNormal, TanhNormal

    task = tasks.get("swimmer")  # actions in [-1, 1]; the original reward has a control cost
    loc, scale = torch.full((1, 2), 5.0), torch.ones(1, 2)
    normal = action_dist(0, loc, scale, -torch.ones(2), torch.ones(2), squash=False)
    assert isinstance(normal, IndependentNormal) and torch.equal(normal.deterministic_sample, loc)
    assert isinstance(action_dist(0, loc, scale, -torch.ones(2), torch.ones(2)), TanhNormal)

    def step(action: float) -> tuple[torch.Tensor, float]:
        env = make_env(task, "original", num_envs=1, seed=3)
        td = env.reset()
        td.set("action", torch.full((1, 2), action))
        out = env.step(td)
        env.close()
        assert torch.all(out.get("action") == action)  # the stored action is what the policy chose
        return out.get(("next", "observation")), float(out.get(("next", "reward")))

    (obs_far, r_far), (obs_bound, r_bound), (obs_in, r_in) = step(100.0), step(1.0), step(0.5)
    assert torch.equal(obs_far, obs_bound) and r_far == r_bound  # clipped to the bound
    assert not torch.equal(obs_in, obs_bound) and r_in != r_bound  # inside the bounds, untouched
    env = make_env(task, num_envs=1)
    ac = make_actor_critic(task.obs_dim, env.action_spec, 0, dist="normal")
    assert type(ac.actor.get_dist(env.reset())) is IndependentNormal  # the TorchRL actor handed back

"""Every task: env builds, specs pass, random steps are finite, M is right on scripted episodes."""

import numpy as np
import pytest
import torch
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import check_env_specs

from revolverl import tasks
from revolverl.envs import make_env, parse_reward
from revolverl.gp import RewardProgram

PAPER_TASKS = [
    "ant", "half_cheetah", "hopper", "humanoid", "swimmer", "inverted_pendulum", "inverted_double_pendulum",
    "humanoid_standup", "bipedal_walker", "taxi", "blackjack", "cartpole", "mock",
]  # fmt: skip


def test_registry_has_every_paper_task():
    assert set(PAPER_TASKS) <= set(tasks.names())


def test_unknown_task_lists_accepted():
    with pytest.raises(ValueError, match=r"unknown env 'nope'; accepted: \['ant'"):
        tasks.get("nope")


class Fixed(TensorDictModuleBase):
    """A policy that always takes the same action."""

    def __init__(self, action: torch.Tensor):
        super().__init__()
        self.action = action
        self.in_keys, self.out_keys = ["observation"], ["action"]

    def forward(self, td):
        return td.set("action", self.action.clone())


def _program_over(task) -> RewardProgram:
    """A program reading one float and one bool feature (if any), to exercise the transform."""
    floats = [k for k, t in task.features.items() if t is float]
    bools = [k for k, t in task.features.items() if t is bool]
    expr = f"add({floats[0]}, mul(0.5, {floats[-1]}))"
    if bools:
        expr = f"if_float({bools[0]}, {expr}, -1.0)"
    return RewardProgram.from_string(expr, task.features)


@pytest.mark.parametrize("name", tasks.names())  # every registered task, a new one included
def test_task_env_specs_and_random_steps(name):
    task = tasks.get(name)
    program = _program_over(task)
    env = make_env(task, program, num_envs=4, seed=0, keep_features=True)
    check_env_specs(env)
    td = env.rollout(250, break_when_any_done=False)  # 1,000 random transitions
    nxt = td["next"]
    assert nxt["reward"].dtype == torch.float32 and nxt["reward"].shape == (4, 250, 1)
    stats = ("reward", "original_reward", "episode_fitness", "episode_original_return")
    for key in (*stats, "episode_penalty", "reward_penalty") if task.has_penalty else stats:
        assert torch.isfinite(nxt[key]).all(), key
    if not task.has_penalty:  # no zeros on every step where the reward has no penalty terms
        assert "episode_penalty" not in nxt.keys() and "reward_penalty" not in nxt.keys()  # noqa: SIM118
    assert set(nxt["features"].keys()) == set(task.features)
    feats = {k: nxt["features", k] for k in program.used_features}
    torch.testing.assert_close(nxt["reward"].squeeze(-1), program(feats))
    for fname in task.features:  # every feature name resolves in the language
        RewardProgram.from_string(f"if_float({fname}, 1.0, 0.0)" if task.features[fname] is bool else fname,
                                  task.features)  # fmt: skip


def _done_values(td, key="episode_fitness"):
    nxt = td["next"]
    done = nxt["done"].squeeze(-1)
    return nxt[key].squeeze(-1)[done]


def test_taxi_optimal_route_scores_time_limit_minus_route_length():
    task = tasks.get("taxi", native=False)  # reads the gymnasium env's state
    tenv = make_env(task, "original", num_envs=1, seed=3)
    td = tenv.reset()
    gym_env = tenv.base_env.sim.envs[0].unwrapped
    start = int(gym_env.s)
    # breadth-first search over the env's own transition table for the shortest delivering route
    P = gym_env.P
    frontier, parent = [start], {start: None}
    goal = None
    while frontier and goal is None:
        nxt = []
        for s in frontier:
            for a in range(6):
                (_, s2, _, done) = P[s][a][0]
                if done and goal is None:
                    goal = (s, a)
                if s2 not in parent:
                    parent[s2] = (s, a)
                    nxt.append(s2)
        frontier = nxt
    route = [goal[1]]
    s = goal[0]
    while parent[s] is not None:
        s, a = parent[s]
        route.append(a)
    route.reverse()
    fitness = None
    for a in route:
        td["action"] = torch.tensor([a])
        td = tenv.step(td)
        if bool(td["next", "done"]):
            fitness = float(td["next", "episode_fitness"])
        td = td["next"]
    assert fitness == task.max_episode_steps - len(route)
    assert len(route) >= 2


def test_taxi_undelivered_scores_zero_and_decode_matches_gymnasium():
    task = tasks.get("taxi", native=False)
    env = make_env(task, "original", num_envs=2, seed=0)
    td = env.rollout(200, policy=Fixed(torch.zeros(2, dtype=torch.long)))  # always south
    assert td["next", "done"][:, -1].all()
    assert (_done_values(td) == 0).all()
    gym_env = env.base_env.sim.envs[0].unwrapped
    for s in range(0, 500, 7):
        assert list(task.decode([s])[0, :4].astype(int)) == list(gym_env.decode(s))


def test_blackjack_win_loss_draw():
    task = tasks.get("blackjack")
    env = make_env(task, "original", num_envs=64, seed=0)
    td = env.rollout(1, policy=Fixed(torch.zeros(64, dtype=torch.long)))  # sticking ends every hand at once
    m = td["next", "episode_fitness"].squeeze()
    r = td["next", "original_reward"].squeeze()
    assert td["next", "done"].all()
    torch.testing.assert_close(m, torch.sign(r).double())
    assert set(m.tolist()) == {-1.0, 0.0, 1.0}


def test_pendulum_falling_at_step_k_scores_k_proportionally():
    task = tasks.get("inverted_pendulum")
    env = make_env(task, "original", num_envs=1, seed=0)
    td = env.rollout(1000, policy=Fixed(torch.full((1, 1), 0.2)))  # stops at the fall
    k = td.shape[-1]
    assert td["next", "terminated"][0, -1] and 3 < k < 100
    m = float(td["next", "episode_fitness"][0, -1])
    angles = td["next", "observation"][0, :, 1].double()
    assert m == pytest.approx(float(torch.cos(angles).sum()) / 1000, rel=1e-5)
    assert 0.98 * k / 1000 <= m <= k / 1000


def test_forward_distance_equals_env_x_positions():
    task = tasks.get("hopper")
    env = make_env(task, "original", num_envs=1, seed=0)
    td = env.reset()
    data = env.base_env.sim.envs[0].unwrapped.data
    x0 = float(data.qpos[0])
    torch.manual_seed(0)
    for _ in range(1000):  # random actions: the hopper falls long before the time limit
        stepped = env.step(env.rand_action(td))
        if bool(stepped["next", "done"]):
            break
        td = stepped["next"]
    assert bool(stepped["next", "done"])
    assert float(stepped["next", "episode_fitness"]) == pytest.approx(float(data.qpos[0]) - x0, abs=1e-9)


def test_bipedal_walker_reports_the_hull_distance_of_each_episode():
    # M is -1 in every episode that reaches no end; the hull's distance, read off the Box2D body, is reported
    # beside it: per episode its last x minus its x after the reset, through partial resets of 2 envs
    from revolverl.envs import TaskEnv
    from revolverl.rl.episodes import evaluate
    from revolverl.rl.networks import make_actor_critic

    task = tasks.get("bipedal_walker")
    assert list(task.reported) == ["hull_distance"] and "hull_x" not in task.features
    env = TaskEnv(task, num_envs=2, seed=3)
    env.start()
    bodies = [e.unwrapped for e in env.sim.envs]
    start = [b.hull.position[0] for b in bodies]
    torch.manual_seed(0)
    ends = 0
    for _ in range(400):
        t = env.advance(torch.rand(2, 4) * 2 - 1)
        done = t.terminated | t.truncated
        for e in torch.nonzero(done).squeeze(-1).tolist():
            assert float(t.stats["episode_hull_distance"][e]) == pytest.approx(bodies[e].hull.position[0] - start[e])
            assert float(t.stats["episode_fitness"][e]) == -1.0
            ends += 1
        if bool(done.any()):
            env.start(done)
            start = [b.hull.position[0] if d else s for b, s, d in zip(bodies, start, done.tolist(), strict=True)]
    assert ends >= 2
    model = make_actor_critic(task.obs_dim, make_env(task).action_spec, task.discrete_actions)
    out = evaluate(task, "original", model, episodes=2, seed=0, num_envs=2)
    assert len(out["hull_distance"]) == len(out["fitness"]) == 2 and all(v == -1.0 for v in out["fitness"])


def test_a_reported_metric_its_simulator_cannot_compute_is_one_clear_error():
    import copy

    from revolverl.envs import TaskEnv
    from revolverl.tasks.base import Metric

    task = copy.copy(tasks.get("cartpole"))  # the native simulator computes no reported terms
    task.__class__ = type("Reporting", (type(task),), {"reported": property(lambda self: {"lean": Metric()})})
    env = TaskEnv(task, 2)
    env.start()
    with pytest.raises(ValueError, match=r"simulator of env 'cartpole' computes no term of its reported metric 'lean'"):
        env.advance(torch.zeros(2, dtype=torch.int64))


def test_standup_metric_is_mean_torso_height():
    task = tasks.get("humanoid_standup")
    env = make_env(task, "original", num_envs=1, seed=0)
    td = env.rollout(20)
    z = td["next", "observation"][0, :, 0].double()
    assert float(td["next", "episode_fitness"][0, -1]) == pytest.approx(float(z.mean()), rel=1e-5)


def test_cartpole_partial_resets_keep_per_env_episodes():
    task = tasks.get("cartpole")
    env = make_env(task, "original", num_envs=5, seed=1)
    td = env.rollout(300, break_when_any_done=False)
    done = td["next", "done"].squeeze(-1)
    for e in range(5):
        ends = torch.nonzero(done[e]).squeeze(-1).tolist()
        starts = [-1, *ends[:-1]]
        for s, t in zip(starts, ends, strict=True):  # M of each episode = its own length
            assert float(td["next", "episode_fitness"][e, t]) == t - s
            assert float(td["next", "episode_original_return"][e, t]) == t - s


def test_rewards_original_no_penalty_and_program_on_mock():
    task = tasks.get("mock")
    td = make_env(task, "no_penalty", num_envs=2, seed=0, keep_features=True).rollout(20)
    pos = td["next", "observation"][..., 0]
    torch.testing.assert_close(td["next", "reward"].squeeze(-1), -(pos - 1).abs(), rtol=1e-5, atol=1e-6)
    ctrl = td["next", "features", "ctrl_cost"]
    torch.testing.assert_close(td["next", "original_reward"].squeeze(-1), -(pos - 1).abs() - ctrl, rtol=1e-5, atol=1e-6)
    td = make_env(task, "expr:mul(2.0, x_velocity)", num_envs=2, seed=0).rollout(20)
    pos, vel = td["next", "observation"][..., 0], td["next", "observation"][..., 1]
    torch.testing.assert_close(td["next", "reward"].squeeze(-1), 2 * vel, rtol=1e-5, atol=1e-6)
    assert "features" not in td["next"]  # dropped once the reward is computed
    # M (final position) and the two returns
    assert float(td["next", "episode_fitness"][0, -1]) == pytest.approx(
        float(pos[0, -1] - td["observation"][0, 0, 0]), abs=1e-6
    )
    torch.testing.assert_close(td["next", "episode_return"][:, -1, 0].float(), (2 * vel).sum(-1), rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize(
    "spec, message",
    [
        ("bogus", "unknown reward spec 'bogus'; accepted: original, no_penalty, expr:"),
        ("expr:add(nope, 1.0)", "token 'nope'"),
        ("file:/does/not/exist.json", "does not exist"),
    ],
)
def test_bad_reward_specs(spec, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        parse_reward(spec, tasks.get("mock"))


def test_no_penalty_refused_where_undefined():
    with pytest.raises(ValueError, match="no_penalty' is not defined for env 'taxi'"):
        parse_reward("no_penalty", tasks.get("taxi"))


def test_humanoid_derived_blocks_are_optional():
    small, big = tasks.get("humanoid"), tasks.get("humanoid", derived_blocks=True)
    assert len(big.features) - len(small.features) == 130 + 78 + 17 + 78
    assert small.obs_dim == big.obs_dim == 348
    assert np.all([f in big.features for f in small.features])


def test_envs_across_processes():
    task = tasks.get("cartpole")
    env = make_env(task, "expr:if_float(action_left, 1.0, 0.0)", num_envs=3, seed=0, num_workers=2)
    try:
        check_env_specs(env)
        td = env.rollout(40, break_when_any_done=False)
        assert td.batch_size == (2, 3, 40)
        left = td["action"] == 0
        torch.testing.assert_close(td["next", "reward"].squeeze(-1), left.float())
        assert (td["next", "original_reward"] == 1).all()
        done = td["next", "done"].squeeze(-1)
        assert (td["next", "episode_fitness"].squeeze(-1)[done] >= 8).all()
        # workers are seeded apart: their first observations differ
        assert not torch.equal(td["observation"][0, :, 0], td["observation"][1, :, 0])
    finally:
        env.close()


def _taxi_q(env):
    """Q of Taxi's optimal policy, by value iteration over the env's own transition table."""
    table = env.unwrapped.P
    nxt, rew, done = (np.array([[table[s][a][0][i] for a in range(6)] for s in range(500)]) for i in (1, 2, 3))
    v = np.zeros(500)
    for _ in range(60):
        q = rew + 0.95 * v[nxt] * ~done.astype(bool)
        v = q.max(1)
    return q


@pytest.mark.parametrize("name", [n for n in PAPER_TASKS if tasks.get(n).original_program])
def test_original_program_is_the_envs_reward(name):
    """What gp.seed_programs=[original] seeds: the task's own reward as a program over its features gives the
    gymnasium env's reward on every step (the wrapper's program reward against its info's original)."""
    from revolverl.envs.wrapper import EvolvedRewardWrapper

    task = tasks.get(name)
    program = RewardProgram.from_string(task.original_program, task.features)
    env = EvolvedRewardWrapper(task.make_gym_env(), program, task)
    env.action_space.seed(0)
    rng, q = np.random.default_rng(0), _taxi_q(env) if name == "taxi" else None
    obs, _ = env.reset(seed=0)
    got, want = [], []
    for _ in range(4000 if name == "taxi" else 1000):
        # Taxi: the optimal action half the time, so that deliveries, drop-offs elsewhere and illegal moves all occur
        greedy = q is not None and rng.random() < 0.5
        action = int(q[int(obs)].argmax()) if greedy else env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        got.append(reward)
        want.append(info["original_reward"])
        if terminated or truncated:
            obs, _ = env.reset()
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-5)
    if name == "taxi":
        assert {20.0, -10.0, -1.0} <= set(want)
    assert len(set(np.round(want, 6))) > 1 or name in ("cartpole", "inverted_pendulum")  # not a constant


def test_tasks_without_an_original_program_say_so():
    from revolverl.api.evolve import seed_program

    assert [n for n in PAPER_TASKS if not tasks.get(n).original_program] == ["bipedal_walker", "blackjack", "mock"]
    with pytest.raises(ValueError, match=r"entry 'original': env 'blackjack' has no original program .*; accepted: a"):
        seed_program("original", tasks.get("blackjack"))

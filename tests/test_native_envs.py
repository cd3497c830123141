"""Native batched envs: step-by-step differential tests against gymnasium, specs, resets, selection, PPO."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import ParallelEnv
from torchrl.envs.utils import check_env_specs

from revolverl import tasks
from revolverl.envs import TaskEnv, make_env
from revolverl.envs.simulators import SIMULATORS, GymSim
from revolverl.envs.simulators.native import CardQueue, CartPoleSim, NativeSim, TaxiSim, taxi_tables
from revolverl.envs.simulators.native.blackjack import DECK
from revolverl.rl.episodes import evaluate
from revolverl.rl.ppo import PPOConfig, train

CPU = torch.device("cpu")
NATIVE_TASKS = ("taxi", "blackjack", "cartpole")
STEP_KEYS = ("observation", "reward", "done", "terminated", "truncated", "episode_fitness", "episode_original_return")


def _assert_same(native: TensorDict, reference: TensorDict, keys=STEP_KEYS, where: str = "") -> None:
    """Every entry equal, bit for bit, with the same dtype and shape (features: all of them)."""
    for key in keys:
        a, b = native.get(key), reference.get(key)
        assert a.dtype == b.dtype and a.shape == b.shape, (where, key, a.dtype, b.dtype, a.shape, b.shape)
        assert torch.equal(a, b), (where, key, (a != b).nonzero()[:5].tolist())
    fa, fb = native.get("features"), reference.get("features")
    assert list(fa.keys()) == list(fb.keys())
    for name, b in fb.items():  # (iterating a TensorDict itself walks its batch, not its keys)
        a = fa.get(name)
        assert a.dtype == b.dtype and torch.equal(a, b), (where, name, (a != b).nonzero()[:5].tolist())


def _pair(name: str, num_envs: int, **kw):
    """The task env over gymnasium's envs and over the native simulator, all features written."""
    ref = TaskEnv(tasks.get(name, native=False, **kw), num_envs=num_envs, seed=0)
    nat = TaskEnv(tasks.get(name, **kw), num_envs=num_envs, seed=0)
    return ref, nat


# ----- Taxi -----


def test_taxi_every_state_and_action_matches_gymnasium():
    """All 500 x 6 transitions, stepped in gymnasium's env and in the simulator from the same state."""
    task = tasks.get("taxi")
    states = torch.arange(500).repeat_interleave(6)
    actions = torch.arange(6).repeat(500)
    sim = TaxiSim(task, len(states), 0, CPU)
    sim.s = states.clone()
    obs, dec = sim.observation(), torch.stack(sim.decoded(), 1)
    assert torch.equal(obs, torch.from_numpy(task.encode(states.tolist())))
    assert torch.equal(dec, torch.from_numpy(task.decode(states.tolist())).float())
    reward, terminated = sim.transition(actions)
    env = gym.make("Taxi-v4").unwrapped
    env.reset(seed=0)
    want = []
    for s, a in zip(states.tolist(), actions.tolist(), strict=True):
        env.s = s
        s2, r, te, tr, _ = env.step(a)
        want.append((s2, r, te, tr))
    s2, r, te, tr = map(np.array, zip(*want, strict=True))
    assert torch.equal(sim.s, torch.from_numpy(s2))
    assert torch.equal(reward, torch.from_numpy(r).float()) and reward.dtype == torch.float32
    assert torch.equal(terminated, torch.from_numpy(te)) and not tr.any()
    assert set(r.tolist()) == {-1, -10, 20} and te.sum() == 4  # a drop-off on each destination, passenger aboard


def test_taxi_initial_states_follow_gymnasium_distribution():
    sim = TaxiSim(tasks.get("taxi"), 60_000, 0, CPU)
    sim.reset()
    counts = torch.bincount(sim.s, minlength=500)
    support = np.flatnonzero(gym.make("Taxi-v4").unwrapped.initial_state_distrib > 0)
    assert set(torch.nonzero(counts).squeeze(1).tolist()) == set(support.tolist()) and len(support) == 300
    assert int(counts[support].min()) > 130 and int(counts.max()) < 280  # 200 expected each: +-5 sigma


def _taxi_greedy() -> np.ndarray:
    """A near-optimal action per state (value iteration on gymnasium's own table)."""
    nxt, rew, term, _ = taxi_tables()
    v = np.zeros(500)
    for _ in range(60):
        q = rew + 0.95 * np.where(term, 0.0, v[nxt])
        v = q.max(1)
    return q.argmax(1)


def test_taxi_env_matches_gymnasium_step_by_step():
    """Same states, same actions: every output over gymnasium and over the native simulator,
    over resets and time limits."""
    E, T = 32, 900
    ref, nat = _pair("taxi", E)
    greedy = _taxi_greedy()
    rng = np.random.default_rng(0)
    td_r, td_n = ref.reset(), nat.reset()
    nat.sim.s = torch.tensor([int(e.unwrapped.s) for e in ref.sim.envs])
    delivered = truncated = 0
    for t in range(T):
        s = np.array([int(e.unwrapped.s) for e in ref.sim.envs])
        # half the envs mostly greedy (deliveries), half random (time limits)
        explore = rng.random(E) < np.where(np.arange(E) < E // 2, 0.2, 1.0)
        action = torch.from_numpy(np.where(explore, rng.integers(0, 6, E), greedy[s]))
        td_r["action"], td_n["action"] = action, action.clone()
        td_r, nxt_r = ref.step_and_maybe_reset(td_r)
        td_n, nxt_n = nat.step_and_maybe_reset(td_n)
        _assert_same(td_n["next"], td_r["next"], where=f"step {t}")
        done = td_r["next", "done"].squeeze(-1)
        delivered += int(td_r["next", "terminated"].sum())
        truncated += int(td_r["next", "truncated"].sum())
        if done.any():  # gymnasium drew new initial states: start the native envs there too
            nat.sim.s[done] = torch.tensor([int(e.unwrapped.s) for e in ref.sim.envs])[done]
        td_r, td_n = nxt_r, nxt_n
    assert delivered > 50 and truncated >= E // 2


# ----- CartPole -----


def _cartpole_policy(obs: np.ndarray, rng: np.random.Generator, noise: np.ndarray) -> torch.Tensor:
    """A balancing controller with per-env noise: long episodes (time limits) and falls."""
    a = (obs[:, 2] + 0.5 * obs[:, 3] + 0.05 * obs[:, 0] + 0.1 * obs[:, 1] > 0).astype(np.int64)
    return torch.from_numpy(np.where(rng.random(len(obs)) < noise, rng.integers(0, 2, len(obs)), a))


def test_cartpole_step_matches_gymnasium_bit_for_bit():
    """Random states over the whole episode range (thresholds included), random actions: float64 state exactly."""
    E = 4000
    rng = np.random.default_rng(1)
    state = rng.uniform([-2.5, -3, -0.22, -3.5], [2.5, 3, 0.22, 3.5], size=(E, 4))
    action = rng.integers(0, 2, E)
    sim = CartPoleSim(tasks.get("cartpole"), E, 0, CPU)
    sim.state = torch.from_numpy(state)
    reward, terminated = sim.transition(torch.from_numpy(action))
    env = gym.make("CartPole-v1").unwrapped
    env.reset(seed=0)
    want_state, want_obs, want_term = [], [], []
    for s, a in zip(state, action, strict=True):
        env.state, env.steps_beyond_terminated = s.copy(), None
        obs, r, te, _, _ = env.step(int(a))
        want_state.append(env.state)
        want_obs.append(obs)
        want_term.append(te)
        assert r == 1.0
    assert torch.equal(sim.state, torch.from_numpy(np.array(want_state)))
    assert torch.equal(sim.observation(), torch.from_numpy(np.array(want_obs)))
    assert torch.equal(terminated, torch.from_numpy(np.array(want_term)))
    assert 0.1 < terminated.float().mean() < 0.9
    assert torch.equal(reward, torch.ones(E))
    # stepping on after a fall (without reset) gives 0, as gymnasium's steps_beyond_terminated
    fell = terminated.clone()
    reward, _ = sim.transition(torch.from_numpy(action))
    assert torch.equal(reward, (~fell).float())


def test_cartpole_env_matches_gymnasium_step_by_step():
    E, T = 16, 1100
    ref, nat = _pair("cartpole", E)
    rng = np.random.default_rng(0)
    noise = np.where(np.arange(E) < E // 2, 0.05, 1.0)
    td_r, td_n = ref.reset(), nat.reset()
    nat.sim.state = torch.from_numpy(np.stack([e.unwrapped.state for e in ref.sim.envs]))
    fell = timed_out = 0
    for t in range(T):
        action = _cartpole_policy(td_r["observation"].numpy(), rng, noise)
        td_r["action"], td_n["action"] = action, action.clone()
        td_r, nxt_r = ref.step_and_maybe_reset(td_r)
        td_n, nxt_n = nat.step_and_maybe_reset(td_n)
        _assert_same(td_n["next"], td_r["next"], where=f"step {t}")
        done = td_r["next", "done"].squeeze(-1)
        fell += int(td_r["next", "terminated"].sum())
        timed_out += int(td_r["next", "truncated"].sum())
        if done.any():
            state = nat.sim.state
            state[done] = torch.from_numpy(np.stack([e.unwrapped.state for e in ref.sim.envs]))[done]
            nat.sim.state = state
        td_r, td_n = nxt_r, nxt_n
    assert fell > 100 and timed_out >= E // 2


# ----- Blackjack -----


class _Dealt:
    """Stands in for a gymnasium env's ``np_random``: deals a fixed card sequence, picks suits deterministically."""

    def __init__(self, cards: list[int]):
        self.cards = iter(cards)

    def choice(self, options):
        return next(self.cards) if list(options) == list(DECK) else options[0]


@pytest.mark.parametrize("env_kwargs", [{}, {"sab": False}, {"sab": False, "natural": True}])
def test_blackjack_env_matches_gymnasium_with_same_cards(env_kwargs):
    """Same cards dealt to both, same actions: every output equal, resets included."""
    E, T, L = 48, 300, 3000
    ref, nat = _pair("blackjack", E, env_kwargs=env_kwargs)
    cards = torch.tensor(DECK)[torch.randint(len(DECK), (E, L), generator=torch.Generator().manual_seed(0))]
    ref.reset()  # seeds the gymnasium envs once; later resets keep the generator we put in
    for env, row in zip(ref.sim.envs, cards.tolist(), strict=True):
        env.unwrapped.np_random = _Dealt(row)
    nat.sim.card_source = CardQueue(cards)
    td_r, td_n = ref.reset(), nat.reset()
    _assert_same(td_n, td_r, keys=("observation", "done", "terminated", "truncated"), where="reset")
    rng = np.random.default_rng(0)
    rewards = []
    for t in range(T):
        action = torch.from_numpy((rng.random(E) < 0.55).astype(np.int64))
        td_r["action"], td_n["action"] = action, action.clone()
        td_r, nxt_r = ref.step_and_maybe_reset(td_r)
        td_n, nxt_n = nat.step_and_maybe_reset(td_n)
        _assert_same(td_n["next"], td_r["next"], where=f"step {t}")
        _assert_same(nxt_n, nxt_r, keys=("observation",), where=f"reset after step {t}")
        rewards += td_r["next", "reward"][td_r["next", "done"]].tolist()
        td_r, td_n = nxt_r, nxt_n
    expected = {-1.0, 0.0, 1.0} | ({1.5} if env_kwargs.get("natural") else set())
    assert set(rewards) == expected


def test_blackjack_random_cards_have_gymnasium_odds():
    """Native draws: the first card shown is an ace 1/13 and a ten 4/13 of the time."""
    env = TaskEnv(tasks.get("blackjack"), num_envs=52_000, seed=0)
    dealer = env.reset()["features", "dealer_card"]
    assert abs(float((dealer == 10).float().mean()) - 4 / 13) < 0.01
    assert abs(float((dealer == 1).float().mean()) - 1 / 13) < 0.005


# ----- TorchRL contract -----


@pytest.mark.parametrize("name", NATIVE_TASKS)
def test_native_env_specs_and_gymnasium_specs_agree(name):
    ref, nat = _pair(name, 4)
    check_env_specs(nat)
    assert nat.observation_spec == ref.observation_spec
    assert nat.action_spec == ref.action_spec and nat.reward_spec == ref.reward_spec
    assert nat.full_done_spec == ref.full_done_spec
    # through make_env: the native env is the default, and a reward program runs on its features
    env = make_env(tasks.get(name), "original", num_envs=4, seed=0, keep_features=True)
    assert isinstance(env.base_env.sim, NativeSim)
    check_env_specs(env)
    td = env.rollout(300, break_when_any_done=False)
    assert td["next", "done"].any() and torch.isfinite(td["next", "episode_fitness"]).all()


def test_partial_reset_resets_only_masked_envs():
    E = 6
    env = TaskEnv(tasks.get("cartpole"), num_envs=E, seed=0)
    td = env.reset()
    for _ in range(5):
        td["action"] = torch.ones(E, dtype=torch.int64)
        _, td = env.step_and_maybe_reset(td)
    before, elapsed = env.sim.state, env.elapsed.clone()
    mask = torch.tensor([True, False, False, True, False, False])
    td["_reset"] = mask.unsqueeze(-1)
    out = env.reset(td)
    after = env.sim.state
    assert torch.equal(after[~mask], before[~mask]) and (after[mask] != before[mask]).all()
    assert (after[mask].abs() <= 0.05).all()
    assert torch.equal(env.elapsed, torch.where(mask, 0, elapsed)) and (elapsed == 5).all()
    assert torch.equal(out["observation"], after.float())
    assert not out["done"].any()
    # the episode clock: the untouched envs hit the 500-step limit 5 steps before the reset ones
    td = out
    for t in range(495):
        td["action"] = _cartpole_policy(td["observation"].numpy(), np.random.default_rng(t), np.zeros(E))
        td = env.step(td)
        if t < 494:
            assert not td["next", "truncated"][~mask].any()
        td = td["next"]
    assert td["truncated"][~mask].all() and not td["truncated"][mask].any()


def test_same_seed_same_episodes():
    def run(seed):
        env = TaskEnv(tasks.get("blackjack"), num_envs=16, seed=seed)
        torch.manual_seed(0)  # the random actions of rollout come from torch's global generator
        return env.rollout(20, break_when_any_done=False)

    a, b, c = run(3), run(3), run(4)
    assert (a == b).all()
    assert not torch.equal(a["observation"][:, 0], c["observation"][:, 0])


def test_selection_by_task_option_and_bad_input():
    assert tasks.get("taxi").options["native"] is True
    assert isinstance(make_env(tasks.get("taxi", native=False)).base_env.sim, GymSim)
    assert isinstance(make_env(tasks.get("cartpole", native=True)).base_env.sim, CartPoleSim)
    with pytest.raises(ValueError, match=r"options.native='no'; accepted: true"):
        tasks.get("blackjack", native="no")
    with pytest.raises(ValueError, match=r"num_envs=0: need at least 1"):
        TaskEnv(tasks.get("taxi"), num_envs=0)
    with pytest.raises(
        ValueError, match=r"features \['speed'\] are not features of env 'taxi'; accepted: \['taxi_row'"
    ):
        TaskEnv(tasks.get("taxi"), features=["speed"])
    with pytest.raises(ValueError, match=r"unknown simulator 'warp'; accepted: \['blackjack', 'cartpole', 'gym', "):
        SIMULATORS.get("warp")
    with pytest.raises(ValueError, match=r"does not support env_kwargs \['is_rainy'\]"):
        TaskEnv(tasks.get("taxi", env_kwargs={"is_rainy": True}))


def test_only_requested_features_are_written():
    env = TaskEnv(tasks.get("taxi"), num_envs=3, features=["prev_taxi_row", "action_pickup"])
    td = env.reset()
    assert list(td["features"].keys()) == ["prev_taxi_row", "action_pickup"]
    td["action"] = torch.tensor([4, 0, 4])
    nxt = env.step(td)["next"]
    assert nxt["features", "action_pickup"].tolist() == [True, False, True]
    assert torch.equal(nxt["features", "prev_taxi_row"], td["features", "prev_taxi_row"])


def test_parallel_workers_step_native_envs():
    env = make_env(tasks.get("taxi"), "original", num_envs=4, seed=0, num_workers=2)
    try:
        assert isinstance(env.base_env, ParallelEnv)
        td = env.rollout(10, break_when_any_done=False)
    finally:
        env.close()
    assert td["next", "reward"].shape == (2, 4, 10, 1) and (td["next", "reward"] != 0).all()  # -1, -10 or 20
    # worker w is seeded seed + w * num_envs: the two workers start from different states
    assert not torch.equal(td["observation"][0, :, 0], td["observation"][1, :, 0])


def test_ppo_trains_on_native_cartpole():
    task = tasks.get("cartpole")
    cfg = PPOConfig(frames=4096, frames_per_batch=512, num_envs=16, epochs=2, minibatch_size=256, eval_episodes=0)
    result = train(task, "original", cfg, seed=0)
    assert result.frames == 4096 and len(result.curve) == 8
    assert len(result.train_fitness) > 50 and all(1 <= m <= 500 for m in result.train_fitness)
    out = evaluate(task, "original", result.model, episodes=4, num_envs=4)
    assert len(out["fitness"]) == 4 and out["fitness"] == out["original_return"]


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
@pytest.mark.parametrize("name", NATIVE_TASKS)
def test_cuda_matches_cpu(name):
    """On CUDA: specs pass, and from the same states with the same actions the outputs match the CPU env's
    (exactly for Taxi and Blackjack; CartPole to float32 rounding, CUDA's sine and cosine not being libm's)."""
    cpu = TaskEnv(tasks.get(name), num_envs=64, seed=0)
    gpu = TaskEnv(tasks.get(name), num_envs=64, seed=0, device="cuda")
    check_env_specs(gpu)
    if name == "blackjack":
        cards = torch.tensor(DECK)[torch.randint(len(DECK), (64, 2000), generator=torch.Generator().manual_seed(0))]
        cpu.sim.card_source, gpu.sim.card_source = CardQueue(cards), CardQueue(cards.cuda())
    td_c, td_g = cpu.reset(), gpu.reset()
    for _ in range(40):
        if name == "taxi":
            gpu.sim.s = cpu.sim.s.cuda()
        if name == "cartpole":
            gpu.sim.state = cpu.sim.state.cuda()
        action = torch.randint(0, cpu.task.discrete_actions, (64,))
        td_c["action"], td_g["action"] = action, action.cuda()
        td_c, nxt_c = cpu.step_and_maybe_reset(td_c)
        td_g, nxt_g = gpu.step_and_maybe_reset(td_g)
        nc, ng = td_c["next"], td_g["next"].cpu()
        assert ng.device == CPU and td_g["next", "observation"].is_cuda
        if name == "cartpole":
            torch.testing.assert_close(ng["observation"], nc["observation"], rtol=0, atol=1e-6)
            assert torch.equal(ng["reward"], nc["reward"])
        else:
            _assert_same(ng, nc)
        td_c, td_g = nxt_c, nxt_g

"""The batched MuJoCo simulator: differential tests against gymnasium's own step (each of the paper's eight
MuJoCo tasks over 1,000 steps with terminations, truncations and resets), thread counts, selection."""

import dataclasses
import threading

import gymnasium as gym
import numpy as np
import pytest
import torch
from tensordict import TensorDict

from revolverl import tasks
from revolverl.envs import TaskEnv
from revolverl.envs.simulators import GymSim, MujocoSim, simulator_of
from revolverl.envs.simulators.mujoco_envs import reproduces
from revolverl.tasks.mujoco import MujocoTask

CPU = torch.device("cpu")


def supports(task) -> bool:
    return simulator_of(task) is MujocoSim


def _env(task, num_envs, seed=0, threads=None):
    """The task env over the batched simulator (threads: None -> default), or gymnasium's (threads=0)."""
    sim = GymSim(task, num_envs, seed, CPU) if threads == 0 else MujocoSim(task, num_envs, seed, CPU, threads)
    return TaskEnv(task, num_envs=num_envs, seed=seed, sim=sim)


_BITS = {torch.float64: torch.int64, torch.float32: torch.int32, torch.float16: torch.int16}


def _assert_same(got: TensorDict, want: TensorDict, where: str) -> None:
    """Every entry (features included) of the same dtype and shape, and equal bit for bit."""
    got, want = dict(got.items(True, True)), dict(want.items(True, True))
    assert got.keys() == want.keys(), (where, sorted(map(str, got.keys() ^ want.keys())))
    for key, b in want.items():
        a = got[key]
        assert a.dtype == b.dtype and a.shape == b.shape, (where, key, a.dtype, b.dtype, a.shape, b.shape)
        bits = _BITS.get(a.dtype)
        if not (torch.equal(a.view(bits), b.view(bits)) if bits else torch.equal(a, b)):
            torch.testing.assert_close(a, b, rtol=0, atol=0, msg=lambda m, w=where, k=key: f"{w} {k}: {m}")
            raise AssertionError(f"{where} {key}: equal but not bit for bit (a signed zero or a NaN payload)")


def _same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _assert_same_sim(got: MujocoSim, want: GymSim, where: str) -> None:
    """The simulators' own float64 outputs, before the task env's casts: raw observations, reward, info."""
    assert _same_bits(got._raw, np.asarray(want._raw)), (where, "raw observation")
    assert _same_bits(got._reward, np.array([last[1] for last in want.last], dtype=np.float64)), (where, "reward")
    for key, value in want._info.items():
        assert _same_bits(got._info[key], value), (where, key)


def _differential(task, num_envs: int, steps: int, threads=(1, 2), seed: int = 5) -> dict[str, int]:
    """Step the task env over gymnasium's envs and over the batched simulator (one per thread count) with the
    same random actions, resetting finished sub-envs through a ``_reset`` mask as the population's lean step
    does; every output must match, and so must the simulators' raw observations, rewards and info (float64).
    Returns the end counts."""
    ref = _env(task, num_envs, seed, threads=0)
    envs = [_env(task, num_envs, seed, threads=t) for t in threads]
    rng = np.random.default_rng(seed)
    low, high = ref.action_spec.space.low.numpy(), ref.action_spec.space.high.numpy()
    counts = {"terminated": 0, "truncated": 0}
    try:
        want = ref._reset(None)
        for env in envs:
            _assert_same(env._reset(None), want, "reset")
        for t in range(steps):
            action = torch.as_tensor(rng.uniform(low, high), dtype=torch.float32)
            want = ref._step(TensorDict({"action": action}, batch_size=[num_envs]))
            for env in envs:
                _assert_same(env._step(TensorDict({"action": action}, batch_size=[num_envs])), want, f"step {t}")
                _assert_same_sim(env.sim, ref.sim, f"step {t}")
            done = want.get("done")
            if done.any():
                counts["terminated"] += int(want.get("terminated").sum())
                counts["truncated"] += int(want.get("truncated").sum())
                mask = TensorDict({"_reset": done}, batch_size=[num_envs])
                want = ref._reset(mask)
                for env in envs:
                    _assert_same(env._reset(mask.clone()), want, f"reset after step {t}")
    finally:
        for env in (ref, *envs):
            env.close()
    return counts


# task -> (time limit, minimum terminations, minimum truncations) over 1,000 steps of 2 sub-envs with random
# actions; the limits are short so that both ends happen (Hopper, Ant, Humanoid and the pendulums fall)
PAPER_TASKS = {
    "hopper": (40, 20, 2),
    "half_cheetah": (100, 0, 15),
    "swimmer": (100, 0, 15),
    "ant": (60, 5, 10),
    "humanoid": (40, 20, 1),
    "humanoid_standup": (100, 0, 15),
    "inverted_pendulum": (10, 100, 10),
    "inverted_double_pendulum": (8, 100, 10),
}


@pytest.mark.parametrize("name", sorted(PAPER_TASKS))
def test_every_paper_task_matches_gymnasium_over_1000_steps(name):
    limit, terminated, truncated = PAPER_TASKS[name]
    task = dataclasses.replace(tasks.get(name), max_episode_steps=limit)
    assert supports(task)
    counts = _differential(task, num_envs=2, steps=1000, threads=(2,))
    assert counts["terminated"] >= terminated and counts["truncated"] >= truncated, counts


def test_batched_mass_center_is_gymnasiums_bit_for_bit():
    # beyond the trajectories above: positions over six orders of magnitude, as gymnasium's mass_center gives them
    from gymnasium.envs.mujoco.humanoid_v5 import mass_center

    from revolverl.envs.simulators.mujoco_envs import _mass_center_xy

    env = gym.make("Humanoid-v5").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    xipos = rng.normal(size=(4000, env.model.nbody, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(4000, 1, 1))
    expected = []
    for x in xipos:
        env.data.xipos[:] = x
        expected.append(mass_center(env.model, env.data))
    got = _mass_center_xy(env, xipos.reshape(len(xipos), -1))
    assert got.shape == (4000, 2) and np.array_equal(got, np.array(expected))


def test_hopper_matches_gymnasium_step_for_step_with_terminations_and_truncations():
    # 7 sub-envs over 1, 2 and 3 threads (chunks of unequal sizes); a 40-step limit: random actions make the
    # hopper fall (terminated) and time out (truncated)
    task = dataclasses.replace(tasks.get("hopper"), max_episode_steps=40)
    counts = _differential(task, num_envs=7, steps=250, threads=(1, 2, 3))
    assert counts["terminated"] >= 5 and counts["truncated"] >= 5, counts


def test_hopper_non_default_env_kwargs_are_read_off_the_env():
    kwargs = {
        "forward_reward_weight": 2.0,
        "ctrl_cost_weight": 0.1,
        "healthy_reward": 0.5,
        "healthy_z_range": (0.9, 2.0),
        "healthy_angle_range": (-0.3, 0.3),
        "healthy_state_range": (-50.0, 50.0),
        "frame_skip": 3,
        "reset_noise_scale": 0.05,
    }
    task = dataclasses.replace(tasks.get("hopper", env_kwargs=kwargs), max_episode_steps=60)
    assert supports(task)
    counts = _differential(task, num_envs=4, steps=120)
    assert counts["terminated"] >= 3, counts


def test_walker2d_and_half_cheetah_match_gymnasium():
    walker = MujocoTask(
        name="walker2d",
        env_id="Walker2d-v5",
        max_episode_steps=50,
        metric=tasks.get("hopper").metric,
        info_map={"x_velocity": ("x_velocity", 1.0), "healthy_reward": ("reward_survive", 1.0)},
        healthy=True,
        penalty_keys=("reward_ctrl",),
    )
    assert supports(walker)
    assert sum(_differential(walker, num_envs=4, steps=100).values()) >= 4
    cheetah = dataclasses.replace(tasks.get("half_cheetah"), max_episode_steps=30)
    assert _differential(cheetah, num_envs=3, steps=70)["truncated"] == 6


NON_DEFAULT_KWARGS = {
    "ant": {
        "forward_reward_weight": 2.0,
        "ctrl_cost_weight": 0.1,
        "contact_cost_weight": 1e-3,
        "contact_force_range": (-0.5, 0.5),
        "healthy_reward": 0.5,
        "healthy_z_range": (0.3, 0.9),
        "main_body": "torso",
        "frame_skip": 4,
        "reset_noise_scale": 0.2,
    },
    "humanoid": {"contact_cost_weight": 1e-3, "contact_cost_range": (0.0, 0.5), "healthy_z_range": (0.9, 1.9)},
    "humanoid_standup": {"uph_cost_weight": 2.0, "impact_cost_weight": 1e-3, "impact_cost_range": (0.0, 0.2)},
    "swimmer": {"forward_reward_weight": 2.0, "ctrl_cost_weight": 0.01, "frame_skip": 3},
    "inverted_pendulum": {"reset_noise_scale": 0.05, "frame_skip": 3},
    "inverted_double_pendulum": {"healthy_reward": 5.0, "reset_noise_scale": 0.2},
}


@pytest.mark.parametrize("name", sorted(NON_DEFAULT_KWARGS))
def test_non_default_env_kwargs_are_read_off_the_env(name):
    task = dataclasses.replace(tasks.get(name, env_kwargs=NON_DEFAULT_KWARGS[name]), max_episode_steps=25)
    assert supports(task)
    assert sum(_differential(task, num_envs=2, steps=100, threads=(1,)).values()) >= 4


def test_supports_refuses_other_tasks_and_kwargs():
    assert reproduces("Hopper-v5", {}) and not reproduces("Hopper-v5", {"xml_file": "my_hopper.xml"})
    assert not reproduces("Pusher-v5", {}) and not reproduces(None, {})
    for name in PAPER_TASKS:
        assert supports(tasks.get(name)), name
        assert not supports(tasks.get(name, batched_physics=False)), name
    assert not supports(tasks.get("cartpole"))
    assert not supports(tasks.get("cartpole", native=False))
    assert not supports(tasks.get("hopper", env_kwargs={"xml_file": "hopper.xml"}))
    assert not supports(tasks.get("hopper", env_kwargs={"render_mode": "rgb_array"}))
    assert not supports(tasks.get("half_cheetah", env_kwargs={"healthy_reward": 1.0}))
    assert not supports(tasks.get("ant", env_kwargs={"include_cfrc_ext_in_observation": False}))
    assert not supports(tasks.get("humanoid", env_kwargs={"include_cinert_in_observation": False}))

    @dataclasses.dataclass
    class Custom(MujocoTask):  # may decode or read the env otherwise
        pass

    hopper = tasks.get("hopper")
    assert not supports(Custom(**{f.name: getattr(hopper, f.name) for f in dataclasses.fields(MujocoTask)}))
    with pytest.raises(ValueError, match="batched physics has"):
        MujocoSim(tasks.get("cartpole"), 2, 0, CPU)
    # an info entry the batched step leaves out
    swimmer = dataclasses.replace(tasks.get("swimmer"), info_map={"d": ("distance_from_origin", 1.0)})
    with pytest.raises(ValueError, match="distance_from_origin"):
        MujocoSim(swimmer, 2, 0, CPU)


def test_step_before_reset_and_bad_threads_raise():
    env = _env(tasks.get("hopper"), 2, threads=1)
    with pytest.raises(gym.error.ResetNeeded):
        env._step(TensorDict({"action": torch.zeros(2, 3)}, batch_size=[2]))
    env.close()
    with pytest.raises(ValueError, match="threads=0"):
        MujocoSim(tasks.get("hopper"), 2, 0, CPU, threads=0)


def test_population_env_selection_option_and_pool_shutdown():
    def workers() -> int:
        return sum(t.name.startswith("mj_step") for t in threading.enumerate())

    before = workers()
    env = TaskEnv(tasks.get("hopper", physics_threads=2), 4, 0, features=[])
    assert type(env.sim) is MujocoSim and env.sim.threads == 2
    env.reset()
    env.step_and_reset(torch.zeros(4, 3))
    assert workers() == before + 1  # the calling thread is the second one
    env.close()
    assert workers() == before
    off = TaskEnv(tasks.get("hopper", batched_physics=False), 2, 0, features=[])
    assert type(off.sim) is GymSim
    off.close()
    ant = TaskEnv(tasks.get("ant"), 1, 0, features=[])
    assert type(ant.sim) is MujocoSim
    ant.close()
    for bad in ({"batched_physics": "no"}, {"physics_threads": -1}):
        with pytest.raises(ValueError, match="options"):
            tasks.get("hopper", **bad)

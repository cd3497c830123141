"""``MujocoSim``: a :class:`~revolverl.envs.simulators.gym.GymSim` whose MuJoCo sub-envs are stepped in batch.

Gymnasium's ``env.step`` costs ~290 us on Hopper-v5, of which only ~165 us is physics; the
rest is Python (wrappers, info dicts, reading the info back). Here the physics runs on each
sub-env's own ``MjData`` exactly as gymnasium's ``MujocoEnv._step_mujoco_simulation`` does
(``mj_step(nstep=frame_skip)``, then ``mj_rnePostConstraint``), split over a small thread pool
(the bindings release the GIL inside MuJoCo calls), and what the env's ``step`` returns
(observation, reward, termination, info) is computed once for all sub-envs with numpy, from
the parameters read off the gymnasium env objects. The result is bit-identical to
:class:`GymSim`'s. Resets stay gymnasium's own ``env.reset(seed=...)``.

Supported: the envs of :data:`revolverl.tasks.mujoco.BATCHED_PHYSICS` (Hopper-v5, Walker2d-v5 and
HalfCheetah-v5: forward reward, control cost and, for the first two, the healthy check), with the
``env_kwargs`` the vectorised step reproduces; a task declares it (``MujocoTask.simulator``).
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
from concurrent.futures import ThreadPoolExecutor

import gymnasium as gym
import mujoco
import numpy as np
import torch
from gymnasium.wrappers import OrderEnforcing, TimeLimit

from revolverl.envs.simulators.base import SimStep
from revolverl.envs.simulators.gym import GymSim
from revolverl.tasks.base import StepBatch, Task
from revolverl.tasks.mujoco import BATCHED_PHYSICS

MAX_THREADS = 8
CHUNKS_PER_THREAD = 4  # threads pull chunks as they finish: a core taken by another process slows none long


def default_threads() -> int:
    """The physics threads used when none are asked for: the usable cores, at most :data:`MAX_THREADS`.

    One in a worker process (``multiprocessing``'s, as the ``processes`` backend starts): the
    workers already share the cores out.
    """
    if multiprocessing.parent_process() is not None:
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, min(cores, MAX_THREADS))


def _unwrap(env: gym.Env) -> tuple[gym.Env, OrderEnforcing | None, int | None]:
    """(the MuJoCo env, its OrderEnforcing wrapper, the TimeLimit's step limit) of a ``gym.make`` env.

    Raises:
        ValueError: another wrapper, whose ``step`` the batch would skip.
    """
    order, limit = None, None
    while isinstance(env, gym.Wrapper):
        if isinstance(env, TimeLimit):
            limit = env._max_episode_steps
        elif isinstance(env, OrderEnforcing):
            order = env
        else:
            raise ValueError(f"MujocoSim: wrapper {type(env).__name__} is not reproduced by the batched step")
        env = env.env
    return env, order, limit


class MujocoSim(GymSim):
    """:class:`GymSim` with batched physics and a vectorised step, for the envs of ``BATCHED_PHYSICS``.

    Args:
        task: the task.
        num_envs: sub-envs stepped together.
        seed: sub-env ``i`` is seeded with ``seed + i`` at its first reset.
        device: device of the output tensors.
        features: the features to write (default: all of the task's).
        threads: physics threads (1: no pool); default the task option ``physics_threads`` if set
            (> 0), else :func:`default_threads`. Never more than ``num_envs``.

    Raises:
        ValueError: the env is not one of ``BATCHED_PHYSICS``, or ``threads < 1``.
    """

    def __init__(self, task: Task, num_envs: int, seed: int, device: torch.device, threads: int | None = None):
        if task.env_id not in BATCHED_PHYSICS:
            raise ValueError(f"env {task.name!r}: batched physics has {sorted(BATCHED_PHYSICS)}; got {task.env_id!r}")
        if threads is None:
            threads = int(task.options.get("physics_threads", 0)) or default_threads()
        if threads < 1:
            raise ValueError(f"threads={threads}: need at least 1")
        self._pool = None  # before GymSim's __init__: close() may run if it fails
        super().__init__(task, num_envs, seed, device)
        unwrapped = [_unwrap(env) for env in self.envs]
        self._sims = [u[0].unwrapped for u in unwrapped]
        self._orders = [u[1] for u in unwrapped]
        self._limit = unwrapped[0][2]
        self._all_reset = False
        sim = self._sims[0]  # every sub-env is made with the same kwargs: one holds the parameters
        self._sim = sim
        self._healthy_kind, self._clip_qvel, _ = BATCHED_PHYSICS[task.env_id]
        self._models = [s.model for s in self._sims]
        self._datas = [s.data for s in self._sims]
        self._init_z = np.array([s.init_qpos[1] for s in self._sims])
        self._qpos = np.zeros((num_envs, sim.model.nq))
        self._qvel = np.zeros((num_envs, sim.model.nv))
        self._x_before = np.zeros(num_envs)
        threads = min(threads, num_envs)
        chunks = 1 if threads == 1 else min(num_envs, threads * CHUNKS_PER_THREAD)
        bounds = np.linspace(0, num_envs, chunks + 1).astype(int)
        self._chunks = [(int(lo), int(hi)) for lo, hi in itertools.pairwise(bounds)]
        # the calling thread steps chunks too: threads - 1 workers
        self.threads = threads
        self._pool = ThreadPoolExecutor(threads - 1, thread_name_prefix="mj_step") if threads > 1 else None

    def _physics(self, lo: int, hi: int, ctrl: np.ndarray) -> None:
        # gymnasium's _step_mujoco_simulation on each env's own MjData; rows lo:hi of the buffers are this chunk's
        models, datas, nstep = self._models, self._datas, self._sim.frame_skip
        for i in range(lo, hi):
            m, d = models[i], datas[i]
            self._x_before[i] = d.qpos[0]
            d.ctrl[:] = ctrl[i]
            mujoco.mj_step(m, d, nstep=nstep)
            mujoco.mj_rnePostConstraint(m, d)
            self._qpos[i] = d.qpos
            self._qvel[i] = d.qvel

    def _drain(self, queue: itertools.count, ctrl: np.ndarray) -> None:
        # next() on an itertools.count is atomic under the GIL: each chunk is taken once
        chunks = self._chunks
        while (c := next(queue)) < len(chunks):
            self._physics(*chunks[c], ctrl)

    def _run_physics(self, ctrl: np.ndarray) -> None:
        if self._pool is None:
            self._physics(0, self.num_envs, ctrl)
            return
        queue = itertools.count()
        futures = [self._pool.submit(self._drain, queue, ctrl) for _ in range(self.threads - 1)]
        try:
            self._drain(queue, ctrl)
        finally:
            for f in futures:  # all of them finish (and raise) before the buffers are read
                f.result()

    def _healthy(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        # the env's is_healthy, elementwise: strict bounds on z (qpos[1]), angle (qpos[2]) and, for Hopper,
        # every entry of state_vector()[2:]
        sim = self._sim
        z, angle = qpos[:, 1], qpos[:, 2]
        (min_z, max_z), (min_a, max_a) = sim._healthy_z_range, sim._healthy_angle_range
        ok = (min_z < z) & (z < max_z) & (min_a < angle) & (angle < max_a)
        if self._healthy_kind == "state":
            state = np.concatenate((qpos, qvel), axis=1)[:, 2:]
            lo, hi = sim._healthy_state_range
            ok &= np.all((lo < state) & (state < hi), axis=1)
        return ok

    def step(self, action: torch.Tensor, elapsed: torch.Tensor) -> SimStep:
        action = action.detach().cpu().numpy()
        n, sim = self.num_envs, self._sim
        if action.shape != (n, sim.model.nu):
            raise ValueError(f"action shape {action.shape}: expected {(n, sim.model.nu)}")
        if not self._all_reset:  # as the OrderEnforcing wrapper each env.step would go through
            if not all(o is None or o._has_reset for o in self._orders):
                raise gym.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
            self._all_reset = True
        self._run_physics(action)
        qpos, qvel = self._qpos, self._qvel
        # the env's step, vectorised; every array below is fresh (the buffers are refilled next step)
        x = qpos[:, 0].copy()
        x_velocity = (x - self._x_before) / sim.dt  # the env's dt: model.opt.timestep * frame_skip
        position = qpos[:, 1:] if sim._exclude_current_positions_from_observation else qpos
        velocity = np.clip(qvel, -10, 10) if self._clip_qvel else qvel
        raw = np.concatenate((position, velocity), axis=1)
        forward = sim._forward_reward_weight * x_velocity
        # as control_cost: weight * sum(square(action)) in the action's dtype (float32 for a float32 action)
        ctrl_cost = sim._ctrl_cost_weight * np.sum(np.square(action), axis=1)
        info = {"x_position": x, "x_velocity": x_velocity, "reward_forward": forward, "reward_ctrl": -ctrl_cost}
        if self._healthy_kind:
            healthy = self._healthy(qpos, qvel)
            survive = healthy * sim._healthy_reward
            reward = (forward + survive) - ctrl_cost
            terminated = ~healthy & bool(sim._terminate_when_unhealthy)
            info["reward_survive"] = survive
            info["z_distance_from_origin"] = qpos[:, 1] - self._init_z
        else:
            reward = forward - ctrl_cost
            terminated = np.zeros(n, dtype=bool)
        reward = np.asarray(reward, dtype=np.float64)
        steps = elapsed.cpu().numpy()
        truncated = np.zeros(n, dtype=bool) if self._limit is None else steps >= self._limit
        # what task.read_info gives: float values, 0.0 for keys the env's info lacks
        info_prev = self._info
        self._info = {k: np.array(info[k], dtype=np.float64) if k in info else np.zeros(n) for k in self.task.info_keys}
        obs_prev = self._obs
        self._raw = raw  # rows replaced in place by _reset
        self._obs = self.task.decode(self._raw)
        b = StepBatch(obs_prev, action, self._obs, reward, terminated, truncated, self._info, info_prev, steps)
        return self.sim_step(b)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        super().close()

"""``MujocoSim``: a :class:`~revolverl.envs.simulators.gym.GymSim` whose MuJoCo sub-envs are stepped in batch.

Gymnasium's ``env.step`` costs ~290 us on Hopper-v5, of which only ~165 us is physics; the
rest is Python (wrappers, info dicts, reading the info back). Here the physics runs on each
sub-env's own ``MjData`` exactly as gymnasium's ``MujocoEnv._step_mujoco_simulation`` does
(``mj_step(nstep=frame_skip)``, then ``mj_rnePostConstraint``), split over a small thread pool
(the bindings release the GIL inside MuJoCo calls); each sub-env's readings (qpos, qvel, contact
forces ...) go into ``[E, size]`` arrays, and what the env's ``step`` returns (observation, reward,
termination, info) is computed once for all sub-envs with numpy by the env's
:class:`~revolverl.envs.simulators.mujoco_envs.BatchedEnv`, from the parameters read off the
gymnasium env objects. The result is bit-identical to :class:`GymSim`'s. Resets stay gymnasium's
own ``env.reset(seed=...)``.

Supported: the eight MuJoCo v5 tasks of the paper (Ant, HalfCheetah, Hopper, Humanoid,
HumanoidStandup, Swimmer, InvertedPendulum, InvertedDoublePendulum) and Walker2d, with the
``env_kwargs`` of :attr:`~revolverl.envs.simulators.mujoco_envs.BatchedEnv.kwargs`; a task declares it
(``MujocoTask.simulator``).

Why not ``mujoco.rollout``: its persistent C++ pool steps copies of the state on per-thread
scratch ``MjData`` and returns the full physics state only, which leaves out the warm start
(``qacc_warmstart``: the next control step from it is not bit-identical once constraints are
active). It does not call ``mj_rnePostConstraint`` (``cfrc_ext``, which Ant's and the humanoids'
observations read, stays zero), the quantities computed inside the step (``cinert``, ``xpos``,
``site_xpos``, ``qfrc_constraint`` ...) stay on the scratch data, and each sub-env's ``MjData``
(where gymnasium's resets happen) would have to be written back. It steps 1.1-1.3x faster than
this pool on a shared 2-core box (``bench/bench_mj_rollout.py``), but cannot give gymnasium's
values, so the pool stays.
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
from revolverl.envs.simulators.mujoco_envs import ENVS, READS, reproduces
from revolverl.tasks.base import StepBatch, Task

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
    """:class:`GymSim` with batched physics and a vectorised step, for the envs of :data:`.mujoco_envs.ENVS`.

    Args:
        task: the task.
        num_envs: sub-envs stepped together.
        seed: sub-env ``i`` is seeded with ``seed + i`` at its first reset.
        device: device of the output tensors.
        threads: physics threads (1: no pool); default the task option ``physics_threads`` if set
            (> 0), else :func:`default_threads`. Never more than ``num_envs``.

    Raises:
        ValueError: the env is not one of ``ENVS``, the task reads an info entry the
            vectorised step does not give, or ``threads < 1``.
    """

    @classmethod
    def supports(cls, task: Task) -> bool:
        """Whether :data:`.mujoco_envs.ENVS` reproduces the task's env with its ``env_kwargs``."""
        return reproduces(task.env_id, task.env_kwargs)

    def __init__(self, task: Task, num_envs: int, seed: int, device: torch.device, threads: int | None = None):
        if task.env_id not in ENVS:
            raise ValueError(f"env {task.name!r}: batched physics has {sorted(ENVS)}; got {task.env_id!r}")
        self._spec = ENVS[task.env_id]
        if missing := set(task.info_keys) - self._spec.info_keys:
            raise ValueError(f"env {task.name!r}: info {sorted(missing)} is not given by the batched step")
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
        self._reward = np.zeros(num_envs)  # the last step's reward in float64 (SimStep's is float32)
        self._sim = self._sims[0]  # every sub-env is made with the same kwargs: one holds the parameters
        spec = self._spec
        self._reads = [(name, READS[name]) for name in spec.reads]
        self._track = READS[spec.tracked] if spec.tracked else None
        # the size of each reading, off the first sub-env (its values are not used)
        self._sizes = {name: np.size(fn(self._sim)) for name, fn in self._reads}
        if spec.tracked:
            self._sizes["before"] = self._sizes[spec.tracked]
        threads = min(threads, num_envs)
        chunks = 1 if threads == 1 else min(num_envs, threads * CHUNKS_PER_THREAD)
        bounds = np.linspace(0, num_envs, chunks + 1).astype(int)
        self._chunks = [(int(lo), int(hi)) for lo, hi in itertools.pairwise(bounds)]
        # the calling thread steps chunks too: threads - 1 workers
        self.threads = threads
        self._pool = ThreadPoolExecutor(threads - 1, thread_name_prefix="mj_step") if threads > 1 else None

    def _physics(self, lo: int, hi: int, ctrl: np.ndarray, out: dict[str, np.ndarray]) -> None:
        # gymnasium's _step_mujoco_simulation on each env's own MjData; rows lo:hi of the readings are this chunk's
        sims, nstep, reads, track = self._sims, self._sim.frame_skip, self._reads, self._track
        before = out.get("before")
        for i in range(lo, hi):
            e = sims[i]
            m, d = e.model, e.data
            if track is not None:
                before[i] = track(e)
            d.ctrl[:] = ctrl[i]
            mujoco.mj_step(m, d, nstep=nstep)
            mujoco.mj_rnePostConstraint(m, d)
            for name, fn in reads:
                out[name][i] = fn(e)

    def _drain(self, queue: itertools.count, ctrl: np.ndarray, out: dict[str, np.ndarray]) -> None:
        # next() on an itertools.count is atomic under the GIL: each chunk is taken once
        chunks = self._chunks
        while (c := next(queue)) < len(chunks):
            self._physics(*chunks[c], ctrl, out)

    def _run_physics(self, ctrl: np.ndarray) -> dict[str, np.ndarray]:
        """Step every sub-env's physics with ``ctrl`` ``[E, nu]``; its readings, fresh ``[E, size]`` arrays."""
        out = {name: np.empty((self.num_envs, size)) for name, size in self._sizes.items()}
        if self._pool is None:
            self._physics(0, self.num_envs, ctrl, out)
            return out
        queue = itertools.count()
        futures = [self._pool.submit(self._drain, queue, ctrl, out) for _ in range(self.threads - 1)]
        try:
            self._drain(queue, ctrl, out)
        finally:
            for f in futures:  # all of them finish (and raise) before the readings are used
                f.result()
        return out

    def step(self, action: torch.Tensor, elapsed: torch.Tensor) -> SimStep:
        action = action.detach().cpu().numpy()
        n, sim = self.num_envs, self._sim
        if action.shape != (n, sim.model.nu):
            raise ValueError(f"action shape {action.shape}: expected {(n, sim.model.nu)}")
        if not self._all_reset:  # as the OrderEnforcing wrapper each env.step would go through
            if not all(o is None or o._has_reset for o in self._orders):
                raise gym.error.ResetNeeded("Cannot call env.step() before calling env.reset()")
            self._all_reset = True
        out = self._spec.step(sim, self._run_physics(action), action)
        reward = self._reward = np.asarray(out.reward, dtype=np.float64)
        steps = elapsed.cpu().numpy()
        truncated = np.zeros(n, dtype=bool) if self._limit is None else steps >= self._limit
        # what task.read_info gives: float values (copies: the readings are views)
        info_prev = self._info
        self._info = {k: np.array(out.info[k], dtype=np.float64) for k in self.task.info_keys}
        obs_prev = self._obs
        self._raw = out.obs  # rows replaced in place by reset
        self._obs = self.task.decode(self._raw)
        b = StepBatch(obs_prev, action, self._obs, reward, out.terminated, truncated, self._info, info_prev, steps)
        return self.sim_step(b)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        super().close()

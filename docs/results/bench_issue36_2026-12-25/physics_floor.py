"""The per-sub-env physics of a population on one core, in microseconds per env step over N sub-envs.

Three loops over N gymnasium MuJoCo envs (uniform random controls, unhealthy envs reset outside the timing):
bare ``mj_step(nstep=frame_skip)``; then ``mj_rnePostConstraint`` too; then the readings as
``MujocoSim._physics`` takes them (Hopper's: x before, qpos, qvel, x after). 8 rounds of 20 steps each.

    python physics_floor.py Hopper-v5 128
"""

import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

ENV, N = (sys.argv[1] if len(sys.argv) > 1 else "Hopper-v5"), (int(sys.argv[2]) if len(sys.argv) > 2 else 128)
envs = [gym.make(ENV).unwrapped for _ in range(N)]
for i, e in enumerate(envs):
    e.reset(seed=i)
rng = np.random.default_rng(0)
model = envs[0].model
lo, hi, fs = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1], envs[0].frame_skip
qp, qv, x, before = np.empty((N, model.nq)), np.empty((N, model.nv)), np.empty((N, 1)), np.empty((N, 1))


def bare(ctrl):
    for i, e in enumerate(envs):
        e.data.ctrl[:] = ctrl[i]
        mujoco.mj_step(e.model, e.data, nstep=fs)


def rne(ctrl):
    for i, e in enumerate(envs):
        e.data.ctrl[:] = ctrl[i]
        mujoco.mj_step(e.model, e.data, nstep=fs)
        mujoco.mj_rnePostConstraint(e.model, e.data)


def full(ctrl):
    for i, e in enumerate(envs):
        d = e.data
        before[i] = d.qpos[:1]
        d.ctrl[:] = ctrl[i]
        mujoco.mj_step(e.model, d, nstep=fs)
        mujoco.mj_rnePostConstraint(e.model, d)
        qp[i], qv[i], x[i] = d.qpos, d.qvel, d.qpos[:1]


def reset_unhealthy():
    for i, e in enumerate(envs):
        q = e.data.qpos
        if not np.isfinite(q).all() or abs(q[2]) > 0.5 or q[1] < 0.7:
            e.reset(seed=i)


res = {"bare": [], "rne": [], "full": []}
for _ in range(8):
    for name, fn in (("bare", bare), ("rne", rne), ("full", full)):
        spent = 0.0
        for _ in range(20):
            ctrl = rng.uniform(lo, hi, size=(N, model.nu))
            t0 = time.perf_counter()
            fn(ctrl)
            spent += time.perf_counter() - t0
            reset_unhealthy()
        res[name].append(spent / 20 / N * 1e6)
for name, v in res.items():
    print(f"{name} min {min(v):.1f} med {np.median(v):.1f} us/env-step")

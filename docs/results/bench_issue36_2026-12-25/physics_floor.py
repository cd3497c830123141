"""The per-sub-env physics of a population on one core, in microseconds per env step over N sub-envs.

One ``MujocoSim`` of N sub-envs on one physics thread (uniform random controls; unhealthy sub-envs reset
outside the timing), three loops over its sub-envs: bare ``mj_step(nstep=frame_skip)``; then
``mj_rnePostConstraint`` too; then ``MujocoSim._run_physics`` itself (both, and the readings the task's
step takes). 8 rounds of 20 steps each.

    python physics_floor.py hopper 128
"""

import sys
import time

import mujoco
import numpy as np
import torch

from revolverl import tasks
from revolverl.envs.simulators import MujocoSim

task = tasks.get(sys.argv[1] if len(sys.argv) > 1 else "hopper")
N = int(sys.argv[2]) if len(sys.argv) > 2 else 128
sim = MujocoSim(task, N, 0, torch.device("cpu"), threads=1)
sim.reset_envs()
envs = sim._sims  # the unwrapped gymnasium envs, each with its own MjData
model = envs[0].model
lo, hi, fs = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1], envs[0].frame_skip


def bare(ctrl):
    for i, e in enumerate(envs):
        e.data.ctrl[:] = ctrl[i]
        mujoco.mj_step(e.model, e.data, nstep=fs)


def rne(ctrl):
    for i, e in enumerate(envs):
        e.data.ctrl[:] = ctrl[i]
        mujoco.mj_step(e.model, e.data, nstep=fs)
        mujoco.mj_rnePostConstraint(e.model, e.data)


rng = np.random.default_rng(0)
res = {"bare": [], "rne": [], "full": []}
for _ in range(8):
    for name, fn in (("bare", bare), ("rne", rne), ("full", sim._run_physics)):
        spent = 0.0
        for _ in range(20):
            ctrl = rng.uniform(lo, hi, size=(N, model.nu))
            t0 = time.perf_counter()
            fn(ctrl)
            spent += time.perf_counter() - t0
            unhealthy = [i for i, e in enumerate(envs) if not getattr(e, "is_healthy", True)]
            if unhealthy:
                sim.reset_envs(unhealthy)
        res[name].append(spent / 20 / N * 1e6)
for name, v in res.items():
    print(f"{name} min {min(v):.1f} med {np.median(v):.1f} us/env-step")

"""The drift probe of the MuJoCo benches: the raw physics rate around a timed span, and its verdict.

This VM's speed drifts by 20-60% within minutes, so a span's rate is read against bare ``mj_step``
probes taken just before and after it, and a span whose probes moved by more than :data:`DRIFT` is
judged invalid.
"""

from __future__ import annotations

import time

import numpy as np

DRIFT = 0.15  # a span whose probe before and after it differ by more than this is judged invalid


def judge(span: str, before: list[float], after: list[float]) -> bool:
    """Print the drift probe around one span (each process's rate, the spread, the move) and whether it holds."""
    moved = np.mean(after) / np.mean(before) - 1.0
    every = [*before, *after]
    spread = (max(every) - min(every)) / np.mean(every)
    ok = abs(moved) <= DRIFT
    print(f"drift probe around the {span} ({len(before)} process{'es' if len(before) > 1 else ''}): before "
          f"{', '.join(f'{r:.0f}' for r in before)}, after {', '.join(f'{r:.0f}' for r in after)} steps/s; "
          f"moved {moved:+.1%}, spread {spread:.1%} (bound: moved within +-{DRIFT:.0%}): "
          f"{'valid' if ok else 'INVALID, rerun'}")  # fmt: skip
    return ok


def raw_physics_rate(task, seconds: float = 3.0) -> float:
    """Env steps per second of bare ``mj_step(nstep=frame_skip)`` on one core, from states a policy sees.

    Four envs of the task take uniform random actions; one that falls is reset (outside the timing).
    """
    import mujoco

    envs = [task.make_gym_env() for _ in range(4)]
    sims = [env.unwrapped for env in envs]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    rng, spent, steps = np.random.default_rng(0), 0.0, 0
    while spent < seconds:
        for env, sim in zip(envs, sims, strict=True):
            sim.data.ctrl[:] = rng.uniform(sim.model.actuator_ctrlrange[:, 0], sim.model.actuator_ctrlrange[:, 1])
            t0 = time.perf_counter()
            mujoco.mj_step(sim.model, sim.data, nstep=sim.frame_skip)
            spent += time.perf_counter() - t0
            steps += 1
            if not getattr(sim, "is_healthy", True) or steps % 4000 == 0:
                env.reset()
    for env in envs:
        env.close()
    return steps / spent

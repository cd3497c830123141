"""Population PPO throughput: K learners in one process against K sequential single runs (and SB3).

All train PPO on the original reward of ``--task`` for ``--frames`` frames per learner,
``--num-envs`` envs per learner, rollouts of ``--frames-per-batch`` frames, 10 epochs of
minibatches of ``--minibatch-size``, lr 1e-3, gamma 0.98, GAE lambda 0.8, and ``PPOConfig``'s
defaults for the rest (clip 0.2, value coefficient 0.5, grad-norm 0.5, 64x64 tanh MLPs, the Normal
policy, a constant rate, no observation normalisation; SB3's the same, ``bench/_sb3.py``), one torch
thread (``--threads``). Prints the aggregate training frames per second (all learners' frames over the
wall time, set-up included) of each and the ratio population / sequential last. For a
MuJoCo task it also probes the raw physics rate (``mj_step`` of ``frame_skip`` substeps on
the task's model) before and after each timed span (SB3's too), with as many processes side by side
as the span runs, prints each probe, their spread and the span's share of the raw rate, and judges a span
invalid (``INVALID RUN``) when its probes moved by more than :data:`DRIFT` (15%); it also prints the
population's ratio to SB3 at one machine speed (each rate over the one-process probes around it);
``--profile`` times the population's phases (physics, vectorised step, resets, policy,
update) with wall-clock timers around them. ``--compile`` is ``algo.compile`` (``auto``, the default:
each training as :func:`revolverl.rl.core.compiles` decides; ``true``, also a bare ``--compile``; ``false``).
``--warmup`` frames per learner (default: one rollout's where the population compiles, else none) are
trained first in each timing process, with the same shapes and untimed, so that a span measures
the steady state an evolve's long-lived workers see, not the compilation; the warm-up's wall time
is printed.

    python bench/bench_population.py [--k 16] [--frames 24576] [--task cartpole|hopper] [--sb3] [--profile]
    python bench/bench_population.py --task hopper --k 16 --frames 8192 --num-envs 16 \
        --frames-per-batch 2048 --minibatch-size 64 --sb3 --profile   # the paper's Hopper PPO settings

``--processes 2`` also times the K learners as 2 populations of K/2 in 2 processes side by side,
as an evolve's 2 workers run ``evaluator.batch=K`` population jobs: one's update overlaps the
other's physics.

``--rounds N`` repeats the timed spans N times, SB3's first and then ours in each round, and ends with
each round's ratios, their median and minimum over the valid rounds: within a round the spans are
adjacent, so its ratio is read at nearly one machine speed, where one set's spans lie minutes apart
and the VM's drift between them goes into the ratio.
"""

from __future__ import annotations

import argparse
import functools
import os
import time
from collections import defaultdict

import numpy as np
import torch
from _drift import judge, raw_physics_rate  # bench/ is the script's folder
from _sb3 import sb3_ppo


def make_task(args: argparse.Namespace):
    from revolverl import tasks

    kw = {}  # only when asked: non-MuJoCo task factories do not take these options
    if args.physics_threads is not None:
        kw["physics_threads"] = args.physics_threads
    if args.no_batched_physics:
        kw["batched_physics"] = False
    return tasks.get(args.task, **kw)


def config(args: argparse.Namespace, frames: int | None = None):
    """The PPO settings of a timed training; ``frames`` (a warm-up's) keeps the timed training's ``compile``."""
    import dataclasses

    from revolverl.rl import PPOConfig
    from revolverl.rl.core import compiles

    cfg = PPOConfig(
        frames=args.frames,
        frames_per_batch=args.frames_per_batch,
        num_envs=args.num_envs,
        minibatch_size=args.minibatch_size,
        epochs=10,
        lr=1e-3,
        gamma=0.98,
        lmbda=0.8,
        eval_episodes=0,
        device=args.device,
        compile=args.compile,
        threads=args.threads,
    )
    if frames is None:
        return cfg
    # a warm-up compiles (or not) as the training it warms up, whatever its own length
    return dataclasses.replace(cfg, frames=frames, compile=compiles(cfg, bool(make_task(args).discrete_actions)))


def population_fps(args: argparse.Namespace) -> float:
    frames, start, end = _population_span(args)
    return frames / (end - start)


_BARRIER = None  # --processes: every process ends its warm-up before any starts its span


def _set_barrier(barrier) -> None:
    global _BARRIER
    _BARRIER = barrier


def _population_span(args: argparse.Namespace) -> tuple[int, float, float]:
    # one process of --processes: its frames and (start, end) on the shared wall clock
    from revolverl.rl.population import train_population

    torch.set_num_threads(args.threads)
    if args.warmup:
        t0 = time.time()
        train_population(make_task(args), ["original"] * args.k, config(args, args.warmup), list(range(args.k)))
        print(f"  warm-up, K={args.k}, {args.warmup} frames per learner (untimed): {time.time() - t0:.1f} s")
    if _BARRIER is not None:
        _BARRIER.wait()
    t0 = time.time()
    res = train_population(make_task(args), ["original"] * args.k, config(args), list(range(args.k)))
    return sum(r.frames for r in res), t0, time.time()


def processes_fps(args: argparse.Namespace) -> float:
    """``--processes`` populations of ``K / processes`` learners side by side (as an evolve's workers run
    ``evaluator.batch=K``): all their frames over the wall time from the first start to the last end."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    part = argparse.Namespace(**{**vars(args), "k": args.k // args.processes})
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(
        args.processes, mp_context=ctx, initializer=_set_barrier, initargs=(ctx.Barrier(args.processes),)
    ) as pool:
        spans = list(pool.map(_population_span, [part] * args.processes))
    return sum(f for f, _, _ in spans) / (max(e for _, _, e in spans) - min(s for _, s, _ in spans))


def _probe(args: argparse.Namespace) -> float:
    if _BARRIER is not None:
        _BARRIER.wait()  # the probes of side-by-side processes run together, as the span's processes do
    return raw_physics_rate(make_task(args))


def raw_rates(args: argparse.Namespace, processes: int) -> list[float]:
    """The raw rate of ``processes`` probes side by side (as many as the span they bracket uses), one per process.

    A slow-down that hits two busy processes (a noisy neighbour, memory bandwidth) escapes a one-process probe.
    """
    if processes == 1:
        return [_probe(args)]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(
        processes, mp_context=ctx, initializer=_set_barrier, initargs=(ctx.Barrier(processes),)
    ) as pool:
        return list(pool.map(_probe, [args] * processes))


class PhaseTimer:
    """Wall-clock totals of the population's phases, by wrapping the methods that run them.

    Exclusive times: env set-up (making the task env and its simulator); physics (the sub-envs'
    ``mj_step``, threads included); simulator step (the rest of the simulator's ``step``: gymnasium's
    ``env.step`` loop, or the vectorised MuJoCo step); env step (the task env's ``_step`` around it:
    time limit, features, episode statistics, the output TensorDict); resets (the task env's
    ``_reset`` of finished sub-envs, gymnasium's ``env.reset`` included); policy (the rest of the
    rollout: normalisation, forward, sampling, recording); update (``PPOCore._update``: the PPO
    epochs); other (rewards, returns, GAE, networks' set-up).
    """

    def __init__(self):
        from revolverl.envs import TaskEnv
        from revolverl.envs.simulators import GymSim, MujocoSim
        from revolverl.rl import core, population

        self.total: dict[str, float] = defaultdict(float)
        self._stack: list[str] = []
        self._patched = []
        self._wrap(MujocoSim, "_run_physics", "physics")
        self._wrap(MujocoSim, "step", "simulator step")
        self._wrap(GymSim, "step", "simulator step")
        self._wrap(TaskEnv, "_step", "env step")
        self._wrap(TaskEnv, "_reset", "resets")
        self._wrap(TaskEnv, "__init__", "env set-up")
        self._wrap(population, "_rollout", "policy")
        self._wrap(core.PPOCore, "_update", "update")

    def _wrap(self, owner, name: str, phase: str) -> None:
        fn = owner.__dict__[name]

        @functools.wraps(fn)
        def timed(*a, **kw):
            # exclusive time: a nested phase's time is taken off its caller's
            self._stack.append(phase)
            t0 = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                dt = time.perf_counter() - t0
                self._stack.pop()
                self.total[phase] += dt
                if self._stack:
                    self.total[self._stack[-1]] -= dt

        setattr(owner, name, timed)
        self._patched.append((owner, name, fn))

    def restore(self) -> None:
        for owner, name, fn in self._patched:
            setattr(owner, name, fn)

    def report(self, wall: float, frames: int) -> None:
        self.total["other"] = wall - sum(v for k, v in self.total.items() if k != "other")
        for phase, t in sorted(self.total.items(), key=lambda kv: -kv[1]):
            print(f"  {phase:20s} {t:7.2f} s  {100 * t / wall:5.1f}%  {1e6 * t / frames:7.1f} us/frame")


def sequential_fps(args: argparse.Namespace, runs: int) -> float:
    from revolverl import tasks
    from revolverl.rl import train

    if args.warmup:
        train(tasks.get(args.task), "original", config(args, args.warmup), seed=runs)
    t0 = time.perf_counter()
    frames = sum(train(tasks.get(args.task), "original", config(args), seed=s).frames for s in range(runs))
    return frames / (time.perf_counter() - t0)


def sb3_fps(args: argparse.Namespace, runs: int) -> float:
    from revolverl import tasks

    task, cfg = tasks.get(args.task), config(args)
    t0 = time.perf_counter()
    for seed in range(runs):  # the task's own gymnasium env and kwargs (gym.make's registered time limit)
        sb3_ppo(cfg, task.env_id, seed, task.env_kwargs).learn(total_timesteps=args.frames)
    return runs * args.frames / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="cartpole", help="RevolveRL task (native cartpole, or gymnasium hopper)")
    ap.add_argument("--k", type=int, default=16, help="learners in the population")
    ap.add_argument("--frames", type=int, default=24_576, help="frames per learner")
    ap.add_argument("--frames-per-batch", type=int, default=1024)
    ap.add_argument("--num-envs", type=int, default=8, help="envs per learner")
    ap.add_argument("--minibatch-size", type=int, default=256)
    ap.add_argument("--sequential-runs", type=int, default=4, help="single runs timed (fps is per run: K not needed)")
    ap.add_argument("--sb3", action="store_true", help="also time SB3 PPO, same hyperparameters")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--physics-threads", type=int, default=None, help="MuJoCo physics threads (default: cores)")
    ap.add_argument("--no-batched-physics", action="store_true", help="MuJoCo: gymnasium's env.step per sub-env")
    ap.add_argument("--threads", type=int, default=1, help="torch threads of every trainer, SB3's included")
    ap.add_argument(
        "--processes",
        type=int,
        default=1,
        help="also time K learners as this many populations side by side (an evolve's workers)",
    )
    ap.add_argument(
        "--compile",
        nargs="?",
        const="true",
        default="auto",
        choices=["auto", "true", "false"],
        help="algo.compile: the PPO step as torch.compile graphs (default auto; a bare --compile is true)",
    )
    ap.add_argument("--profile", action="store_true", help="time the population's phases (a second run)")
    ap.add_argument(
        "--rounds",
        type=int,
        default=1,
        help="repeat the timed spans (SB3's first, then ours) this many times and print each round's ratio",
    )
    ap.add_argument(
        "--warmup",
        type=int,
        default=None,
        help="frames per learner trained untimed first (default: --frames-per-batch where it compiles, else 0)",
    )
    args = ap.parse_args()
    from revolverl.rl.core import compiles

    compiled = compiles(config(args), bool(make_task(args).discrete_actions))
    if args.warmup is None:
        args.warmup = args.frames_per_batch if compiled else 0
    if args.warmup < 0:
        ap.error(f"--warmup={args.warmup}: frames per learner, 0 (none) or more")
    if args.rounds < 1:
        ap.error(f"--rounds={args.rounds}: at least 1")
    if args.sb3 and args.sequential_runs < 1:
        ap.error("--sb3 times SB3 over --sequential-runs runs: give at least 1")
    torch.set_num_threads(args.threads)
    print(f"{args.task}: K={args.k}, {args.frames} frames per learner, {args.num_envs} envs per learner, "
          f"batches of {args.frames_per_batch}, minibatches of {args.minibatch_size}, "
          f"--compile {args.compile}: the population {'compiles' if compiled else 'is eager'}")  # fmt: skip
    from revolverl.tasks.mujoco import MujocoTask

    mujoco = isinstance(make_task(args), MujocoTask)
    rounds = [one_round(args, mujoco, sequential=r == 0, label=f" {r + 1}" if args.rounds > 1 else "")
              for r in range(args.rounds)]  # fmt: skip
    if args.rounds > 1 and args.sb3:
        # adjacent spans, minutes apart at most: each round's ratio is read at (nearly) one machine speed
        print(f"over {args.rounds} rounds (each: SB3, then ours), the ratio of each round:")
        for key, name in (("pop", "population / SB3"), ("side", f"{args.processes} side by side / SB3")):
            if key in rounds[0]:
                got = [r[key] / r["peer"] for r in rounds]
                ok = [g for g, r in zip(got, rounds, strict=True) if r["valid"]]
                print(f"  {name}: {', '.join(f'{g:.2f}x' for g in got)}; valid rounds {len(ok)} of {len(got)}"
                      + (f", median {np.median(ok):.2f}x, min {min(ok):.2f}x" if ok else ""))  # fmt: skip
        if "ceiling" in rounds[0]:
            ceilings = ", ".join(f"{r['ceiling']:.2f}x" for r in rounds)
            print(f"  ceiling (bare mj_step on the cores / SB3): {ceilings}")
    if args.profile:
        timer = PhaseTimer()
        t0 = time.perf_counter()
        try:
            population_fps(argparse.Namespace(**{**vars(args), "warmup": 0}))  # warm from the first run
        finally:
            timer.restore()
        wall = time.perf_counter() - t0
        print(f"population phases (second run, {wall:.1f} s with the timers):")
        timer.report(wall, args.k * args.frames)


def one_round(args: argparse.Namespace, mujoco: bool, sequential: bool, label: str = "") -> dict:
    """One set of timed spans (SB3, the sequential runs where ``sequential``, the population, the populations
    side by side), each probed where the task is MuJoCo; prints them and returns their rates and validity."""
    from revolverl.envs.simulators import MujocoSim, simulator_of

    task = make_task(args)
    if label:
        print(f"--- round{label}")
    # the raw rate before and after each span (the peer's too), probed by as many processes as the span runs:
    # this VM's speed drifts by 20-60% within minutes, so a span's share is taken against the probes around it,
    # and a span whose probes moved more than DRIFT is judged invalid
    out: dict = {"valid": True}
    cores = os.cpu_count() or 1
    if args.sb3:
        around_peer = raw_rates(args, 1) if mujoco else []
        peer = out["peer"] = sb3_fps(args, args.sequential_runs)
        print(f"SB3 PPO, sequential:             {peer:9.0f} frames/s")
        if mujoco:
            around_peer += raw_rates(args, 1)
            out["valid"] &= judge("SB3 run", around_peer[:1], around_peer[1:])
            # what any learner could reach on these cores if its whole time were bare mj_step, in SB3's units:
            # a ratio target above it cannot be met, and a target's share of it is the raw-physics share it needs
            ceiling = out["ceiling"] = np.mean(around_peer) * cores / peer
            print(f"ceiling: bare mj_step on {cores} cores at the SB3 run's speed is {ceiling:.2f}x SB3 (a learner "
                  f"doing only physics); R x SB3 needs R / {ceiling:.2f} of the raw rate")  # fmt: skip
    if sequential and args.sequential_runs > 0:
        seq = sequential_fps(args, args.sequential_runs)
        print(f"RevolveRL ppo.train, sequential: {seq:9.0f} frames/s  ({args.sequential_runs} runs)")
    probes = raw_rates(args, 1) if mujoco else []
    pop = out["pop"] = population_fps(args)
    print(f"RevolveRL population (K={args.k}):   {pop:9.0f} frames/s")
    if mujoco:
        after = after_pop = raw_rates(args, 1)
        out["valid"] &= judge("population", probes, after)
        kind = "batched" if simulator_of(task) is MujocoSim else "gymnasium"
        print(f"population at {pop / (np.mean([*probes, *after]) * cores):.1%} of the raw mj_step rate "
              f"(one process's probe x {cores} cores; {kind} physics)")  # fmt: skip
    if args.processes > 1:
        before = raw_rates(args, args.processes) if mujoco else []
        side = out["side"] = processes_fps(args)
        print(f"RevolveRL {args.processes} populations (K={args.k // args.processes} each), side by side: "
              f"{side:9.0f} frames/s")  # fmt: skip
        if mujoco:
            after = raw_rates(args, args.processes)
            out["valid"] &= judge(f"{args.processes} populations side by side", before, after)
            machine = (sum(before) + sum(after)) / 2  # the processes' probes together: the machine's raw rate
            print(f"{args.processes} populations side by side at {side / machine:.1%} of the raw mj_step rate "
                  f"({args.processes} probes side by side)")  # fmt: skip
    if mujoco and not out["valid"]:
        print("INVALID RUN: the machine's speed moved during a span beyond the bound; rerun it")
    if args.sb3:
        print(f"ratio (population / SB3): {pop / peer:.2f}x")
        if args.processes > 1:
            print(f"ratio ({args.processes} populations side by side / SB3): {side / peer:.2f}x")
        if mujoco:  # each span's rate over the one-process raw rate around it: the ratio at one machine speed
            speed = np.mean(around_peer) / np.mean([*probes, *after_pop])
            print(f"ratio at the SB3 run's machine speed (one-process probes; the VM's drift between the spans "
                  f"divided out, x{speed:.2f}): population / SB3 {pop / peer * speed:.2f}x")  # fmt: skip
    if sequential and args.sequential_runs > 0:
        print(f"ratio (population / sequential): {pop / seq:.2f}x")
    return out


if __name__ == "__main__":
    main()

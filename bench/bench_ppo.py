"""PPO training throughput on Hopper-v5: RevolveRL against Stable-Baselines3, same hyperparameters.

Both train PPO for ``--frames`` frames with ``--num-envs`` envs (default 16) in
one process with ``PPOConfig``'s defaults (``bench/_sb3.py`` builds SB3's from them): rollouts of
2048 frames, 10 epochs of minibatches of 64, lr 3e-4 constant, gamma 0.99, GAE lambda 0.95, clip
0.2, value coefficient 0.5, grad-norm 0.5, 64x64 tanh MLPs, an unsquashed Normal policy (SB3's own),
no observation normalisation, one torch thread. Prints frames per second of each whole training
run (set-up included) and the ratio last.

    python bench/bench_ppo.py [--frames 51200] [--env hopper]
"""

from __future__ import annotations

import argparse
import time

import torch
from _sb3 import sb3_ppo  # bench/ is the script's folder


def config(frames: int, num_envs: int):
    from revolverl.rl import PPOConfig

    return PPOConfig(frames=frames, frames_per_batch=2048, num_envs=num_envs, eval_episodes=0)


def sb3_fps(env_id: str, frames: int, seed: int, num_envs: int) -> float:
    t0 = time.perf_counter()
    sb3_ppo(config(frames, num_envs), env_id, seed).learn(total_timesteps=frames)
    return frames / (time.perf_counter() - t0)


def ours_fps(task_name: str, frames: int, seed: int, num_envs: int) -> float:
    from revolverl import tasks
    from revolverl.rl import train

    t0 = time.perf_counter()
    result = train(tasks.get(task_name), "original", config(frames, num_envs), seed=seed)
    return result.frames / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=51_200)
    ap.add_argument("--env", default="hopper", help="RevolveRL task name")
    ap.add_argument("--gym-id", default="Hopper-v5")
    ap.add_argument("--num-envs", type=int, default=16, help="envs stepped together, for both")
    args = ap.parse_args()
    torch.set_num_threads(1)
    peer = sb3_fps(args.gym_id, args.frames, 0, args.num_envs)
    print(f"{args.num_envs} envs, rollouts of 2048 frames, {args.frames} frames per run")
    print(f"SB3 PPO ({args.gym_id}):              {peer:8.0f} frames/s")
    ours = ours_fps(args.env, args.frames, 0, args.num_envs)
    print(f"RevolveRL PPO (the PPO core, K=1):  {ours:8.0f} frames/s")
    print(f"ratio (ours / SB3): {ours / peer:.2f}x")


if __name__ == "__main__":
    main()

"""PPO training throughput on Hopper-v5: RevolveRL against Stable-Baselines3, same hyperparameters.

Both train PPO for ``--frames`` frames with ``--num-envs`` envs (default 16) in
one process, rollouts of 2048 frames, 10 epochs of minibatches of 64, lr 3e-4 annealed,
gamma 0.99, GAE lambda 0.95, clip 0.2, value coefficient 0.5, grad-norm 0.5,
64x64 tanh MLPs, observation normalisation, one torch thread. Prints frames
per second of each whole training run (set-up included) and the ratio last.

    python bench/bench_ppo.py [--frames 51200] [--env hopper]
"""

from __future__ import annotations

import argparse
import time

import torch


def sb3_fps(env_id: str, frames: int, seed: int, num_envs: int) -> float:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    t0 = time.perf_counter()
    venv = VecNormalize(make_vec_env(env_id, n_envs=num_envs, seed=seed), norm_obs=True, norm_reward=False)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=2048 // num_envs,
        batch_size=64,
        n_epochs=10,
        learning_rate=lambda progress: 3e-4 * progress,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.0,
        vf_coef=0.5,
        max_grad_norm=0.5,
        policy_kwargs={"net_arch": [64, 64], "activation_fn": torch.nn.Tanh},
        device="cpu",
        seed=seed,
        verbose=0,
    )
    model.learn(total_timesteps=frames)
    return frames / (time.perf_counter() - t0)


def ours_fps(task_name: str, frames: int, seed: int, num_envs: int) -> float:
    from revolverl import tasks
    from revolverl.rl import PPOConfig, train

    t0 = time.perf_counter()
    cfg = PPOConfig(frames=frames, frames_per_batch=2048, num_envs=num_envs, eval_episodes=0)
    result = train(tasks.get(task_name), "original", cfg, seed=seed)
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

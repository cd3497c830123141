"""Stable-Baselines3's PPO built from one of our :class:`~revolverl.rl.PPOConfig` s: the timing benches' peer.

``bench_ppo.py`` and ``bench_population.py`` time SB3 doing the same work as ours (the same envs
per process, rollout, epochs, minibatch, learning rate and schedule, GAE, clipping, network and
observation normalisation), so its settings come from the config ours trains with, in one place.
``bench_parity.py`` trains SB3 with *its own* defaults instead (a fairness check, not a timing).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch


def sb3_ppo(cfg: Any, env_id: str, seed: int, env_kwargs: Mapping[str, Any] | None = None) -> Any:
    """SB3 ``PPO`` on ``cfg.num_envs`` copies of gymnasium's ``env_id`` with ``cfg``'s settings.

    Args:
        cfg: our PPO settings (a ``revolverl.rl.PPOConfig``).
        env_id: the gymnasium id (a task's ``env_id``); ``env_kwargs`` its keyword arguments.
        seed: SB3's and the envs' seed.
    """
    from stable_baselines3 import PPO  # optional: the benches' peer only
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    venv = make_vec_env(env_id, n_envs=cfg.num_envs, seed=seed, env_kwargs=dict(env_kwargs or {}))
    if cfg.normalize_obs:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=False)
    lr, activation = cfg.lr, {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[cfg.activation]
    return PPO(
        "MlpPolicy",
        venv,
        n_steps=cfg.frames_per_batch // cfg.num_envs,
        batch_size=cfg.minibatch_size,
        n_epochs=cfg.epochs,
        learning_rate=(lambda progress: lr * progress) if cfg.anneal_lr else lr,
        gamma=cfg.gamma,
        gae_lambda=cfg.lmbda,
        clip_range=cfg.clip_epsilon,
        ent_coef=cfg.entropy_coeff,
        vf_coef=cfg.critic_coeff,
        max_grad_norm=cfg.max_grad_norm,
        policy_kwargs={"net_arch": list(cfg.hidden), "activation_fn": activation},
        device="cpu",
        seed=seed,
        verbose=0,
    )

"""ReLara: reward shaping with an assistant reward agent (Ma, Sima, Vo, Fu, Leong, ICML 2024).

ReLara trains two agents together. The policy agent (PA) acts in the environment
and learns from the augmented reward ``r_E + beta * r_A``. The reward agent (RA)
observes the PA's state and action ``(s_t, a_t)`` and acts by proposing the
shaping reward ``r_A`` in ``[-shaping_scale, shaping_scale]``; it treats the env
and the PA together as its environment: its transition is ``(s_t, a_t) ->
(s_{t+1}, a_{t+1})`` and its reward is the environment reward ``r_E``, so it
learns dense rewards whose effect on the PA raises the env return. Paper:
"Reward Shaping for Reinforcement Learning with An Assistant Reward Agent",
PMLR 235:33925-33939; code: github.com/mahaozhe/ReLara (``ReLara/Algorithms.py``,
``run-ReLara.py``), where the defaults below come from.

Here the PA is the project's :class:`~revolverl.rl.ppo.PPOLearner` on the
original reward; a ``reward_hook`` samples the RA's shaping for every ``(s, a)``
of each collected batch (exact after the fact: shaping never changes the env),
rewrites ``("next", "reward")`` to ``r_E + beta * r_A`` before the PA's GAE, and
updates the RA by PPO on that same trajectory with its own GAE. The learned
reward, evaluated per step for the TAC, is ``r_E + beta * r_A`` with the RA's
deterministic shaping (``tanh`` of its mean, as the official actor's ``mean``).

Departures from the published method:

* Both agents are trained by PPO (the project's PPO with ``algo``; the RA with
  its own actor-critic, one learner of :class:`~revolverl.rl.core.PPOCore`), not SAC with
  replay buffers, target networks and entropy autotuning: every method of the
  comparison uses the same PPO. The RA's PPO settings default to ``algo``'s.
* No burn-in (official: 5e3 RA steps with uniform random shaping, 1e4 random PA
  steps): PPO is on-policy, and the RA's initial policy (TanhNormal around 0
  with unit scale) already proposes broad shaping.
* The PA trains on the very shaping sample the RA acted with; the official code
  resamples it from the current RA actor when it replays a transition.
* The RA's PPO has no entropy target (official: SAC's temperature autotuned
  towards entropy -1, which narrows the shaping); with ``entropy_coeff`` 0 its
  shaping spread stays near the initial one (std ~0.63 of ``shaping_scale``)
  over short runs.
* The RA's networks are plain MLPs from ``make_actor_critic`` (default
  256x256 ReLU) with their own running observation normalisation (as
  ``algo.normalize_obs``), not the official residual network (width 256, three
  residual blocks, 128-unit head), and one Adam for actor and critic
  (official: actor 3e-4, critic 1e-3).
* Truncated episodes bootstrap (the project's GAE convention); the official
  buffers treat every episode end as terminal. At a batch's last step and at
  episode ends, the RA's next action ``a_{t+1}`` is sampled from the PA at
  ``s_{t+1}`` (the PA's next action is not collected there).
* Discrete actions (the paper's tasks are all continuous) enter the RA's
  observation one-hot.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded

from revolverl.baselines.base import BaselineResult
from revolverl.rl.core import PPOCore
from revolverl.rl.networks import ActorCritic, BatchedActorCritic, make_actor_critic
from revolverl.rl.norm import dense_observation
from revolverl.rl.ppo import PPOConfig, PPOLearner
from revolverl.runtime.config import check_value, check_values
from revolverl.tasks.base import Task

NAME = "relara"


@dataclass
class Config:
    """ReLara's settings (``baselines.relara.*``).

    Attributes:
        beta: weight of the shaping reward in the PA's reward ``r_E + beta * r_A``
            (official ``--beta`` 0.2; the paper takes beta in (0, 1]; 0 leaves the env reward alone).
        shaping_scale: the RA's action bound: ``r_A`` in ``[-shaping_scale, shaping_scale]``
            (official ``--proposed-reward-scale`` 1).
        sample_shaping: the PA trains on sampled shaping (official: the RA actor's
            ``get_action`` sample); False: on the RA's deterministic shaping.
        lr: the RA's Adam learning rate (official RA actor lr 3e-4).
        hidden, activation: the RA's actor and critic MLPs (official: width 256, ReLU).
        gamma, lmbda: the RA's discount and GAE lambda; None: ``algo``'s (official: one gamma, 0.99,
            for both agents).
        epochs, minibatch_size, clip_epsilon, entropy_coeff, anneal_lr: the RA's PPO
            (no published value: the paper uses SAC); None: ``algo``'s.
        normalize_obs: the RA's running normalisation of its input ``(s, a)``; None: ``algo``'s (ours).
            Set it where the state's scale dwarfs the action's: on Humanoid (state entries up to about
            4,000, actions within 0.4) an RA without it saturated its TanhNormal and its parameters went
            NaN in its second update on every seed (2026-12-24), which the PA's Normal policy survives.
    """

    beta: float = 0.2  # run-ReLara.py --beta
    shaping_scale: float = 1.0  # run-ReLara.py --proposed-reward-scale
    sample_shaping: bool = True  # Algorithms.py: optimize_pa uses ra_actor.get_action's sample
    lr: float = 3e-4  # run-ReLara.py --ra-actor-lr
    hidden: tuple[int, ...] = (256, 256)  # Networks.py: ActorResidual / QNetworkResidual width 256
    activation: str = "relu"  # Networks.py: ReLU throughout
    gamma: float | None = None  # run-ReLara.py --gamma 0.99, shared by both agents
    lmbda: float | None = None
    epochs: int | None = None
    minibatch_size: int | None = None
    clip_epsilon: float | None = None
    entropy_coeff: float | None = None
    anneal_lr: bool | None = None
    normalize_obs: bool | None = None

    def __post_init__(self):
        self.hidden = tuple(self.hidden)
        try:
            checks = self._checks()
        except TypeError as e:  # e.g. a string where a number belongs
            raise ValueError(f"baselines.{NAME}: a setting has the wrong type ({e})") from None
        check_values(f"baselines.{NAME}", self, checks)

    def _checks(self) -> dict[str, tuple[bool, str]]:
        return {
            "beta": (0.0 <= self.beta <= 1.0, "a number in [0, 1]"),
            "shaping_scale": (self.shaping_scale > 0 and math.isfinite(self.shaping_scale), "a positive number"),
            "lr": (self.lr > 0, "a positive number"),
            "hidden": (
                len(self.hidden) > 0 and all(isinstance(h, int) and h > 0 for h in self.hidden),
                "positive ints",
            ),
            "activation": (self.activation in ("relu", "tanh"), "'relu' or 'tanh'"),
            "gamma": (self.gamma is None or 0.0 < self.gamma <= 1.0, "null or a number in (0, 1]"),
            "lmbda": (self.lmbda is None or 0.0 <= self.lmbda <= 1.0, "null or a number in [0, 1]"),
            "epochs": (self.epochs is None or self.epochs > 0, "null or a positive int"),
            "minibatch_size": (self.minibatch_size is None or self.minibatch_size > 0, "null or a positive int"),
            "clip_epsilon": (self.clip_epsilon is None or self.clip_epsilon > 0, "null or a positive number"),
            "entropy_coeff": (self.entropy_coeff is None or self.entropy_coeff >= 0, "null or a number >= 0"),
        }

    def ppo(self, algo: PPOConfig) -> PPOConfig:
        """The RA's PPO settings: ``algo`` with this config's reward-agent keys where they are set.

        Raises:
            ValueError: ``minibatch_size`` larger than ``algo.frames_per_batch`` (one batch is one RA update).
        """
        size = self.minibatch_size
        check_value(size is None or size <= algo.frames_per_batch, f"baselines.{NAME}.minibatch_size", size,
                    f"at most algo.frames_per_batch={algo.frames_per_batch}")  # fmt: skip
        keys = (
            "gamma",
            "lmbda",
            "epochs",
            "minibatch_size",
            "clip_epsilon",
            "entropy_coeff",
            "anneal_lr",
            "normalize_obs",
        )
        overrides = {k: getattr(self, k) for k in keys if getattr(self, k) is not None}
        return dataclasses.replace(algo, lr=self.lr, hidden=self.hidden, activation=self.activation, **overrides)


class RewardAgent:
    """The RA: a PPO actor-critic over ``(s, a)`` whose 1-d bounded action is the shaping reward.

    Args:
        task: the task (its observation size and discrete action count).
        act_dim: size of the PA's continuous action (ignored for discrete tasks).
        cfg: ReLara's settings.
        ppo: the RA's PPO settings (:meth:`Config.ppo`).
    """

    def __init__(self, task: Task, act_dim: int, cfg: Config, ppo: PPOConfig):
        self.discrete, self.categories = task.discrete_actions, task.obs_categories
        self.obs_dim = task.obs_dim + (self.discrete or act_dim)
        self.beta, self.ppo = cfg.beta, ppo
        s = cfg.shaping_scale
        spec = Bounded(low=-s, high=s, shape=(1, 1))
        # a TanhNormal whatever algo.dist is: no env clips the RA's action, the shaping stays within +-s
        self.ac: ActorCritic = make_actor_critic(
            self.obs_dim, spec, 0, ppo.hidden, ppo.activation, ppo.normalize_obs, dist="tanh_normal"
        )
        self.core = PPOCore(BatchedActorCritic([self.ac]), ppo)  # the RA is one learner of the PPO core

    def inputs(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """The RA's observation ``[..., obs_dim + act]``: the PA's observation and action (one-hot if discrete)."""
        obs = dense_observation(obs, self.categories)
        if self.discrete:
            action = torch.nn.functional.one_hot(action.long(), self.discrete).to(obs.dtype)
        return torch.cat([obs, action.to(obs.dtype)], dim=-1)

    @torch.no_grad()
    def shaping(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """The RA's deterministic shaping ``[..., 1]`` at the PA's ``(obs, action)``."""
        return self.ac.dist(self.inputs(obs, action)).deterministic_sample

    @torch.no_grad()
    def transitions(self, batch: TensorDictBase, pa: ActorCritic, sample: bool = True) -> TensorDict:
        """The RA's trajectory over a PA batch ``[E, T]``, with its shaping actions drawn.

        Its state is ``(s_t, a_t)``, its action the shaping ``r_A`` (sampled when ``sample``, else
        deterministic) with its log-probability, its next state ``(s_{t+1}, a_{t+1})`` and its reward
        the env reward ``r_E``; ``a_{t+1}`` is the PA's collected next action, or one sampled from
        the PA at ``s_{t+1}`` where that is not in the batch (at episode ends and the last step).
        """
        nxt = batch.get("next")
        obs, action, next_obs = batch.get("observation"), batch.get("action"), nxt.get("observation")
        x = self.inputs(obs, action)
        dist = self.ac.dist(x)
        shaping = dist.sample() if sample else dist.deterministic_sample
        cut = nxt.get("done").squeeze(-1).clone()
        cut[..., -1] = True  # the time axis is the last batch dim ([E, T], or [W, E, T] with workers)
        sampled = pa.dist(next_obs).sample().to(action.dtype)
        rolled = torch.roll(action, -1, cut.ndim - 1)
        next_action = torch.where(cut if self.discrete else cut.unsqueeze(-1), sampled, rolled)
        return TensorDict(
            {
                "observation": x,
                "action": shaping,
                "action_log_prob": dist.log_prob(shaping),
                "next": {
                    "observation": self.inputs(next_obs, next_action),
                    "reward": nxt.get("original_reward"),  # Algorithms.py: the RA buffer's reward is r_E
                    "done": nxt.get("done"),
                    "terminated": nxt.get("terminated"),
                },
            },
            batch_size=batch.batch_size,
        )

    def learn(self, td: TensorDictBase, progress: float = 0.0) -> None:
        """PPO epochs of the RA on its trajectory (from :meth:`transitions`).

        Args:
            td: the RA's trajectory ``[E, T]``.
            progress: the fraction of training done, which anneals the learning rate as the PA's.
        """
        self.core.learn_batch(progress, td)
        self.core.net.write_into(0, self.ac)


class _Trainer:
    """The ``reward_hook`` of the PA's learner: shapes each batch's reward and trains the RA on it."""

    def __init__(self, learner: PPOLearner, ra: RewardAgent, cfg: Config):
        self.learner, self.ra, self.cfg = learner, ra, cfg
        self.sum = self.sum_sq = 0.0
        self.count = 0
        self.low, self.high = math.inf, -math.inf
        self.batch_means: list[float] = []

    def __call__(self, batch: TensorDictBase) -> None:
        td = self.ra.transitions(batch, self.learner.ac, self.cfg.sample_shaping)
        shaping, env_reward = td.get("action"), td.get(("next", "reward"))
        batch.set(("next", "reward"), (env_reward + self.cfg.beta * shaping).to(env_reward.dtype))
        self._record(shaping)
        self.ra.learn(td, self.learner.iteration / self.learner.iterations)

    def _record(self, shaping: torch.Tensor) -> None:
        v = shaping.detach().double()
        self.sum += float(v.sum())
        self.sum_sq += float(v.square().sum())
        self.count += v.numel()
        self.low, self.high = min(self.low, float(v.min())), max(self.high, float(v.max()))
        self.batch_means.append(float(v.mean()))

    def stats(self) -> dict[str, Any]:
        """Shaping statistics over all of training (the ``r_A`` the PA trained on, before ``beta``)."""
        n = max(self.count, 1)
        mean = self.sum / n
        return {
            "shaping_mean": mean,
            "shaping_std": math.sqrt(max(self.sum_sq / n - mean**2, 0.0)),
            "shaping_min": self.low if self.count else float("nan"),
            "shaping_max": self.high if self.count else float("nan"),
            "shaping_batch_means": self.batch_means,
        }


class ShapedReward:
    """The learned reward of one step: ``original_reward + beta * r_A`` with the RA's deterministic shaping.

    A :data:`~revolverl.baselines.base.StepReward` for :func:`revolverl.rl.episodes.evaluate`: it holds its own
    copy of the RA's networks, so later training does not change it.
    """

    def __init__(self, ra: RewardAgent):
        self.ra = copy.copy(ra)
        self.ra.ac = copy.deepcopy(ra.ac)
        self.beta = ra.beta

    def __call__(self, td: TensorDictBase) -> torch.Tensor:
        shaping = self.ra.shaping(td.get("observation"), td.get("action")).squeeze(-1)
        env_reward = td.get(("next", "original_reward")).reshape(shaping.shape)
        return env_reward + self.beta * shaping.to(env_reward.dtype)


def train(task: Task, algo: PPOConfig, seed: int, cfg: Config) -> BaselineResult:
    """Train the PA (PPO with ``algo``, ``algo.frames`` frames) on ReLara's shaped reward, with the RA alongside.

    Returns:
        The PA's training record; ``step_reward`` is :class:`ShapedReward` of the final RA;
        ``info`` holds the shaping statistics and the RA's settings.
    """
    ra_ppo = cfg.ppo(algo)
    learner = PPOLearner(task, "original", algo, seed)
    try:
        act_dim = 0 if task.discrete_actions else int(learner.env.action_spec.shape[-1])
        ra = RewardAgent(task, act_dim, cfg, ra_ppo)
        trainer = _Trainer(learner, ra, cfg)
        learner.reward_hook = trainer
        trained = learner.run()
    finally:
        learner.close()
    info = {
        "method": NAME,
        "beta": cfg.beta,
        "shaping_scale": cfg.shaping_scale,
        "ra_obs_dim": ra.obs_dim,
        "ra_updates": len(trainer.batch_means),
        "ra_ppo": {k: getattr(ra_ppo, k) for k in ("lr", "gamma", "lmbda", "epochs", "minibatch_size")}
        | {"hidden": list(ra_ppo.hidden), "activation": ra_ppo.activation},
        **trainer.stats(),
    }
    return BaselineResult(
        trained=trained, reward="original", step_reward=ShapedReward(ra), search_frames=trained.frames, info=info
    )

"""ROSA: learning to shape rewards in a game of two partners (Mguni, Jafferjee, Wang, et al., AAAI 2023).

ROSA (Reinforcement Learning Optimising Shaping Algorithm) builds the shaping
reward in a Markov game between two agents that learn together. The Controller
is the policy of the task: it trains on the env reward plus a shaping reward.
The Shaper decides, with a *switching control* ``g(s) in {0, 1}``, at which
states to intervene, paying a switching cost ``c`` each time it does, and at
those states picks a shaping action ``theta`` from a finite set ``Theta`` (one-hot
codes) that selects the potential ``phi(s, theta)``, a fixed randomly
initialised network. The shaping is potential-based, ``F = gamma * Phi' - Phi``
with ``Phi = g * phi(s, theta)`` (0 where the Shaper stays out and at terminal
states), so the Controller's optimal policies are those of the env reward. The
Shaper's own reward is the env reward plus the shaping, minus the switching
costs, plus an exploration bonus ``L(s)`` (RND). Both agents learn by PPO.
Paper: "Learning to Shape Rewards using a Game of Two Partners", AAAI 37(10),
11604-11612 (arXiv 2103.09159).

Here the Controller is the project's :class:`~revolverl.rl.ppo.PPOLearner` on the
original reward; a ``reward_hook`` plays the Shaper along each collected batch
(exact after the fact: its actions never change the env): it samples the switch
and the shaping action at every state, writes ``("next", "reward") = r + F``
before the Controller's GAE, and updates the Shaper by PPO on that trajectory
with its own GAE. The learned reward evaluated for the TAC is ``r + F`` under the
deterministic Shaper (most likely switch and action), a pure function of a step.

Departures from the published method, and readings of it:

* Neither the paper's appendix nor public code could be consulted (only its
  abstract and introduction were retrievable), so the action-set size,
  switching cost, bonus weight and networks below are our choices, marked as
  such; the structure (switch and action policies trained by PPO, a fixed
  random potential of ``(s, theta)``, a cost per intervention, an RND bonus)
  follows the paper's description of the method.
* The exploration bonus is counted at the states where the Shaper intervenes:
  counted everywhere it would not depend on the Shaper's actions (they never
  change the states), and the switch would have nothing to trade the cost
  against. It is RND's error normalised by its running standard deviation.
* The shaping follows Ng et al.'s indexing on the Controller's transition,
  ``F_t = gamma * Phi(s_{t+1}) - Phi(s_t)``; the Shaper's reward at step ``t``
  holds the same ``F_t``. At truncated episode ends the next potential is that
  of the final state under a fresh Shaper decision (bootstrapping, the project's
  GAE convention); at terminal states it is 0. The decision at a batch's last
  next state is carried into the next batch, so the shaping telescopes exactly.
* The Shaper's two policies are separate PPO actor-critics from
  ``make_actor_critic`` with ``algo``'s networks; they share one advantage (GAE
  with the switch's critic), the action policy being trained on the states where
  the Shaper intervened. The Shaper's PPO settings are ``algo``'s unless set here.
* ``phi`` reads the raw observation (a fixed network, so the potential stays
  fixed over training) and is bounded by a ``tanh`` to ``potential_scale``.
* Both agents' PPO is the project's (every method of the comparison trains with it);
  the Shaper's entropy bonus defaults to 0.01 whatever ``algo``'s.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import Any

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.data import Categorical

from revolverl.baselines.base import BaselineResult
from revolverl.rl.core import PPOCore
from revolverl.rl.networks import BatchedActorCritic, make_actor_critic
from revolverl.rl.norm import RunningNorm, dense_observation
from revolverl.rl.ppo import PPOConfig, PPOLearner
from revolverl.runtime.config import check_values
from revolverl.tasks.base import Task

NAME = "rosa"


@dataclass
class Config:
    """ROSA's settings (``baselines.rosa.*``).

    Attributes:
        num_shaping_actions: size of the Shaper's action set ``Theta`` (one-hot codes; ours).
        switch_cost: the Shaper's cost per intervention, in units of the normalised bonus (ours).
        bonus_coeff: weight of the RND bonus in the Shaper's reward (ours; 0 disables it).
        potential_scale: the potential's range: ``phi`` in ``[-potential_scale, potential_scale]`` (ours).
        potential_hidden: the fixed random potential network's hidden layers (ours).
        rnd_lr: Adam learning rate of the RND predictor (RND, Burda et al. 2019: 1e-4).
        rnd_embedding: RND's embedding size (ours; the networks are MLPs of ``potential_hidden``).
        lr, epochs, entropy_coeff: the Shaper's PPO; None: ``algo``'s (the paper trains both agents
            with PPO; entropy 0.01 is PPO's usual bonus for discrete actions).
    """

    num_shaping_actions: int = 2  # ours: the smallest Theta with a choice between potentials
    switch_cost: float = 1.0  # ours: intervene where the normalised bonus (mean ~1) beats its mean
    bonus_coeff: float = 1.0  # ours
    potential_scale: float = 1.0  # ours: the scale of a unit env reward per step
    potential_hidden: tuple[int, ...] = (64, 64)  # ours
    rnd_lr: float = 1e-4  # RND (Burda et al., ICLR 2019): Adam 1e-4
    rnd_embedding: int = 64  # ours
    lr: float | None = None
    epochs: int | None = None
    entropy_coeff: float | None = 0.01  # PPO's usual discrete-action entropy bonus

    def __post_init__(self):
        self.potential_hidden = tuple(self.potential_hidden)
        finite = math.isfinite
        checks = {
            "num_shaping_actions": (
                int(self.num_shaping_actions) == self.num_shaping_actions and self.num_shaping_actions >= 1,
                "an int >= 1",
            ),
            "switch_cost": (finite(self.switch_cost) and self.switch_cost >= 0, "a number >= 0"),
            "bonus_coeff": (finite(self.bonus_coeff) and self.bonus_coeff >= 0, "a number >= 0"),
            "potential_scale": (finite(self.potential_scale) and self.potential_scale > 0, "a positive number"),
            "potential_hidden": (
                len(self.potential_hidden) > 0 and all(int(h) == h and h > 0 for h in self.potential_hidden),
                "positive ints",
            ),
            "rnd_lr": (finite(self.rnd_lr) and self.rnd_lr > 0, "a positive number"),
            "rnd_embedding": (int(self.rnd_embedding) == self.rnd_embedding and self.rnd_embedding > 0, "an int > 0"),
            "lr": (self.lr is None or (finite(self.lr) and self.lr > 0), "null or a positive number"),
            "epochs": (
                self.epochs is None or (int(self.epochs) == self.epochs and self.epochs > 0),
                "null or a positive int",
            ),
            "entropy_coeff": (
                self.entropy_coeff is None or (finite(self.entropy_coeff) and self.entropy_coeff >= 0),
                "null or a number >= 0",
            ),
        }
        check_values(f"baselines.{NAME}", self, checks)
        self.num_shaping_actions, self.rnd_embedding = int(self.num_shaping_actions), int(self.rnd_embedding)

    def ppo(self, algo: PPOConfig) -> PPOConfig:
        """The Shaper's PPO settings: ``algo`` with this config's keys where set."""
        over = {"lr": self.lr, "epochs": self.epochs, "entropy_coeff": self.entropy_coeff}
        return dataclasses.replace(algo, **{k: v for k, v in over.items() if v is not None})


def _fixed_mlp(in_dim: int, out_dim: int, hidden: tuple[int, ...], out_gain: float = 1.0) -> nn.Sequential:
    layers, dims = [], (in_dim, *hidden)
    for a, b in itertools.pairwise(dims):
        layers += [nn.Linear(a, b), nn.Tanh()]
    layers.append(nn.Linear(dims[-1], out_dim))
    linears = [m for m in layers if isinstance(m, nn.Linear)]
    for layer in linears:
        nn.init.orthogonal_(layer.weight, gain=2**0.5)
        nn.init.zeros_(layer.bias)
    nn.init.orthogonal_(linears[-1].weight, gain=out_gain)
    return nn.Sequential(*layers)


class Shaper:
    """ROSA's Shaper: switch and shaping-action policies, the potential, the RND bonus, and their PPO.

    Args:
        obs_dim: size of the observation it reads (the Controller's; of its one-hot, for an index).
        obs_categories: the task's ``obs_categories`` (an index observation when > 0).
        algo: the Controller's PPO settings (its gamma shapes ``F``; networks and PPO defaults).
        cfg: ROSA's settings.

    Attributes:
        last: the decisions and shaping of the last batch (``g``, ``theta``, ``phi``, ``phi_next``,
            ``shaping``, ``bonus``, each ``[envs, T]``), for inspection.
    """

    def __init__(self, obs_dim: int, algo: PPOConfig, cfg: Config, obs_categories: int = 0):
        self.cfg, self.gamma, m = cfg, algo.gamma, cfg.num_shaping_actions
        self.ppo, self.categories = cfg.ppo(algo), obs_categories
        nets = (algo.hidden, algo.activation, algo.normalize_obs, obs_categories)
        self.switch = make_actor_critic(obs_dim, Categorical(2), 2, *nets)
        self.choose = make_actor_critic(obs_dim, Categorical(m), m, *nets)
        # each policy is one learner of the PPO core; the action policy reuses the switch critic's
        # advantages, so its own critic is not trained
        self.switch_core = PPOCore(BatchedActorCritic([self.switch]), self.ppo)
        self.choose_core = PPOCore(BatchedActorCritic([self.choose]), dataclasses.replace(self.ppo, critic_coeff=0.0))
        self.phi_net = _fixed_mlp(obs_dim + m, 1, cfg.potential_hidden).requires_grad_(False)
        self.rnd_target = _fixed_mlp(obs_dim, cfg.rnd_embedding, cfg.potential_hidden).requires_grad_(False)
        self.rnd_pred = _fixed_mlp(obs_dim, cfg.rnd_embedding, cfg.potential_hidden)
        self.rnd_optim = torch.optim.Adam(self.rnd_pred.parameters(), lr=cfg.rnd_lr)
        self.rnd_norm, self.bonus_var = RunningNorm(obs_dim, clip=5.0), RunningNorm(1)  # RND clips obs at 5
        self._carry: dict[str, torch.Tensor] | None = None
        self.last: dict[str, torch.Tensor] = {}
        self.totals = {"steps": 0, "switches": 0, "shaping": 0.0, "shaping_abs": 0.0, "shaping_sq": 0.0,
                       "bonus": 0.0, "theta": [0] * m}  # fmt: skip
        self.switch_rates: list[float] = []

    # ----- the potential and the decisions -----
    @torch.no_grad()
    def potential(self, obs: torch.Tensor, g: torch.Tensor, theta: torch.Tensor) -> torch.Tensor:
        """``Phi = g * phi(s, theta)``, ``phi = potential_scale * tanh(f(s, onehot(theta)))`` with f fixed."""
        obs = dense_observation(obs, self.categories)
        onehot = nn.functional.one_hot(theta, self.cfg.num_shaping_actions).to(obs.dtype)
        phi = self.cfg.potential_scale * torch.tanh(self.phi_net(torch.cat([obs, onehot], -1)).squeeze(-1))
        return g.to(phi.dtype) * phi

    @torch.no_grad()
    def decide(self, obs: torch.Tensor, deterministic: bool = False) -> dict[str, torch.Tensor]:
        """The switch ``g`` and shaping action ``theta`` at ``obs [..., obs_dim]``, with their log-probabilities."""
        dg, dt = self.switch.dist(obs), self.choose.dist(obs)
        g, theta = (dg.mode, dt.mode) if deterministic else (dg.sample(), dt.sample())
        return {"g": g, "theta": theta, "lp_g": dg.log_prob(g), "lp_theta": dt.log_prob(theta)}

    @torch.no_grad()
    def step_reward(self, td: TensorDictBase) -> torch.Tensor:
        """The learned reward of one step: ``original_reward + gamma * Phi(s') - Phi(s)``, deterministic Shaper."""
        obs, nxt = td.get("observation"), td.get("next")
        now, after = self.decide(obs, True), self.decide(nxt.get("observation"), True)
        phi = self.potential(obs, now["g"], now["theta"])
        phi_next = self.potential(nxt.get("observation"), after["g"], after["theta"])
        phi_next = phi_next * (~nxt.get("terminated").reshape(phi_next.shape)).to(phi_next.dtype)
        return nxt.get("original_reward").reshape(phi.shape) + self.gamma * phi_next - phi

    # ----- one collected batch -----
    def __call__(self, batch: TensorDictBase, progress: float = 0.0) -> None:
        """Shape ``batch`` in place (``("next", "reward") = r + F``) and update the Shaper on it.

        Args:
            batch: the Controller's batch ``[..., T]`` (time last), as collected.
            progress: fraction of training done (anneals the Shaper's learning rates as ``algo``'s).
        """
        T, nxt = batch.batch_size[-1], batch.get("next")
        obs = batch.get("observation").reshape(-1, T, batch.get("observation").shape[-1])
        nobs = nxt.get("observation").reshape(obs.shape)
        done = nxt.get("done").reshape(obs.shape[:2])
        term = nxt.get("terminated").reshape(obs.shape[:2])
        now = self.decide(obs)
        if self._carry is not None:  # the previous batch's last next state is this batch's first state
            keep = self._carry.pop("valid")
            for k, v in self._carry.items():
                now[k][:, 0] = torch.where(keep, v, now[k][:, 0])
        after = self.decide(nobs)  # fresh decisions where the next state starts no row of this batch
        for k in after:
            after[k][:, :-1] = torch.where(done[:, :-1], after[k][:, :-1], now[k][:, 1:])
        self._carry = {k: v[:, -1].clone() for k, v in after.items()} | {"valid": ~done[:, -1]}
        phi = self.potential(obs, now["g"], now["theta"])
        phi_next = self.potential(nobs, after["g"], after["theta"]) * (~term).to(phi.dtype)
        shaping = self.gamma * phi_next - phi
        reward = nxt.get("original_reward")
        nxt.set("reward", reward + shaping.reshape(reward.shape).to(reward.dtype))
        bonus = self._bonus(obs)
        g = now["g"].to(phi.dtype)
        shaper_reward = reward.reshape(phi.shape) + shaping + g * (self.cfg.bonus_coeff * bonus - self.cfg.switch_cost)
        self.last = {"g": now["g"], "theta": now["theta"], "phi": phi, "phi_next": phi_next,
                     "shaping": shaping, "bonus": bonus}  # fmt: skip
        self._record()
        self._learn(obs, nobs, done, term, now, shaper_reward, progress)

    def _bonus(self, obs: torch.Tensor) -> torch.Tensor:
        """RND's prediction error at ``obs`` over its running std; then one predictor epoch on ``obs``."""
        obs = dense_observation(obs, self.categories)
        self.rnd_norm.update(obs)
        x = self.rnd_norm(obs).reshape(-1, obs.shape[-1])
        with torch.no_grad():
            target = self.rnd_target(x)
            err = (self.rnd_pred(x) - target).pow(2).mean(-1)
        self.bonus_var.update(err.unsqueeze(-1))
        bonus = err / torch.sqrt(self.bonus_var.var + 1e-8)
        mb = self.ppo.minibatch_size
        for idx in torch.randperm(x.shape[0]).split(mb):
            loss = (self.rnd_pred(x[idx]) - target[idx]).pow(2).mean()
            self.rnd_optim.zero_grad(set_to_none=True)
            loss.backward()
            self.rnd_optim.step()
        return bonus.reshape(obs.shape[:-1])

    def _learn(self, obs, nobs, done, term, now, shaper_reward, progress: float) -> None:
        """PPO on the Shaper's trajectory: the switch on every state, the action where it intervened."""
        cores = ((self.switch_core, self.switch), (self.choose_core, self.choose))
        for core, _ in cores:
            core.set_lr(progress)
        adv, target = self.switch_core.advantages(obs[None], nobs[None], shaper_reward[None].float(), done[None],
                                                  term[None])  # fmt: skip
        flat = [x.reshape(1, -1, *x.shape[3:]) for x in (obs[None], adv, target)]
        self.switch_core.update(flat[0], now["g"].reshape(1, -1), now["lp_g"].reshape(1, -1), flat[1], flat[2])
        on = now["g"].reshape(-1) == 1
        if int(on.sum()) >= 2:  # advantage standardisation needs two samples; fewer than a minibatch is one
            theta, lp_theta = now["theta"].reshape(1, -1)[:, on], now["lp_theta"].reshape(1, -1)[:, on]
            self.choose_core.update(flat[0][:, on], theta, lp_theta, flat[1][:, on], flat[2][:, on])
        for core, ac in cores:  # statistics after the update, as the Controller's; the modules follow
            core.net.update_norm(flat[0])
            core.net.write_into(0, ac)

    def _record(self) -> None:
        t, last = self.totals, self.last
        f, g = last["shaping"].double(), last["g"]
        t["steps"] += g.numel()
        t["switches"] += int(g.sum())
        t["shaping"] += float(f.sum())
        t["shaping_abs"] += float(f.abs().sum())
        t["shaping_sq"] += float(f.pow(2).sum())
        t["bonus"] += float(last["bonus"].double().sum())
        counts = torch.bincount(last["theta"][g == 1].reshape(-1), minlength=self.cfg.num_shaping_actions)
        t["theta"] = [a + int(b) for a, b in zip(t["theta"], counts, strict=True)]
        self.switch_rates.append(float(g.double().mean()))

    def info(self) -> dict[str, Any]:
        """JSON-able statistics of the Shaper over training."""
        t, n = self.totals, max(self.totals["steps"], 1)
        mean = t["shaping"] / n
        return {
            "switch_rate": t["switches"] / n,
            "switch_rate_first": self.switch_rates[0] if self.switch_rates else float("nan"),
            "switch_rate_last": self.switch_rates[-1] if self.switch_rates else float("nan"),
            "shaping_mean": mean,
            "shaping_abs_mean": t["shaping_abs"] / n,
            "shaping_std": math.sqrt(max(t["shaping_sq"] / n - mean * mean, 0.0)),
            "bonus_mean": t["bonus"] / n,
            "theta_share": [c / max(t["switches"], 1) for c in t["theta"]],
            "config": dataclasses.asdict(self.cfg),
        }


def train(task: Task, algo: PPOConfig, seed: int, cfg: Config) -> BaselineResult:
    """Train the Controller (``PPOLearner`` on the original reward, for ``algo.frames``) with ROSA's Shaper.

    Returns:
        The Controller's training, the learned reward as ``step_reward`` (env reward plus the
        deterministic Shaper's shaping), the frames used (the Shaper uses no frames of its own)
        and the Shaper's statistics in ``info``.
    """
    learner = PPOLearner(task, "original", algo, seed)
    shaper = Shaper(task.obs_dim, algo, cfg, task.obs_categories)
    learner.reward_hook = lambda batch: shaper(batch, learner.iteration / learner.iterations)
    try:
        trained = learner.run()
    finally:
        learner.close()
    return BaselineResult(
        trained=trained, reward="original", step_reward=shaper.step_reward, search_frames=trained.frames,
        info=shaper.info(),
    )  # fmt: skip

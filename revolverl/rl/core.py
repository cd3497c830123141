"""The PPO core: K learners as the leading dimension of every tensor; a single run is K = 1.

One set of kernels, called by the collector-driven :class:`~revolverl.rl.ppo.PPOLearner` (K = 1)
and the population trainer (:mod:`revolverl.rl.population`):

* :class:`~revolverl.rl.networks.BatchedActorCritic`: the K learners' networks as stacked
  tensors ``[K, in, out]``, applied with ``torch.baddbmm``, with per-learner observation statistics;
* :class:`PPOCore`: one PPO iteration on a ``[K, E, T]`` batch: the learning-rate schedule,
  advantages (TorchRL's ``generalized_advantage_estimate``), epochs of minibatch steps of the
  clipped loss with per-learner advantage standardisation, gradient-norm clipping and Adam
  moments (one Adam over the stacked tensors is K Adams: it is elementwise), then the
  observation statistics' update; with ``normalize_reward``, the rewards scaled first
  (:class:`~revolverl.rl.norm.ReturnScale`); and the rollout's sampling (:meth:`PPOCore.act`).

The loss is the sum of the learners' losses, so each learner's gradient is its own.

``algo.compile`` (``auto``, ``true``, ``false``) is read in one place, :func:`compiles`, which
:class:`PPOCore` calls; a compiling core keeps Inductor's cache in a per-user folder
(:func:`inductor_cache_dir`) unless the user set ``TORCHINDUCTOR_CACHE_DIR``.
"""

from __future__ import annotations

import math
import os
from typing import Any

import torch
from torchrl.objectives.value.functional import generalized_advantage_estimate

from revolverl.rl.networks import BatchedActorCritic
from revolverl.rl.norm import OneHot, ReturnScale

_EPS = torch.finfo(torch.float).resolution  # ClipPPOLoss's advantage standardisation epsilon

# algo.compile=auto compiles a training from this many frames per learner (continuous actions, CPU).
# Measured on Hopper's shapes (bench/README.md, "algo.compile=auto"): a rollout and update of 2,048
# frames per learner takes 1.5 s (K = 1) to 2.1 s (K = 8) less compiled, and the first one costs 7-9 s
# more from a warm Inductor cache, 67-70 s more cold (the same load). So the compiled step repays its
# cost from 12k frames per learner with the cache warm (7k at K = 8), from 96k (65k) cold; 32,768
# frames repay a warm cache 2.7 times over, and the cache (inductor_cache_dir) makes cold the exception.
AUTO_COMPILE_FRAMES = 32_768


def compiles(cfg: Any, discrete: bool) -> bool:
    """Whether a training compiles its PPO step: ``cfg.compile``, with ``"auto"`` resolved.

    ``True`` and ``False`` are kept. ``"auto"`` compiles continuous-action trainings on CPU of at
    least :data:`AUTO_COMPILE_FRAMES` (32,768) frames per learner, where the compiled step repays
    its compilation (from about 12k frames per learner with Inductor's cache warm, 96k cold, on
    Hopper's shapes); short trainings (the tests'), the discrete toy tasks (Taxi, the main job) and
    GPU trainings (not measured) stay eager.

    Args:
        cfg: the PPO settings (a :class:`~revolverl.rl.ppo.PPOConfig`; a config without
            ``compile`` is eager).
        discrete: whether the actions are discrete (``BatchedActorCritic.discrete``).

    Examples:
        >>> from revolverl.rl import PPOConfig
        >>> compiles(PPOConfig(frames=200_000), discrete=True)  # Taxi: the main job stays eager
        False
        >>> compiles(PPOConfig(frames=1_000_000), discrete=False)  # a long Hopper training
        True
        >>> compiles(PPOConfig(frames=8192), discrete=False), compiles(PPOConfig(frames=8192, compile=True), True)
        (False, True)
    """
    mode = getattr(cfg, "compile", False)
    if mode != "auto":
        return bool(mode)
    return not discrete and cfg.frames >= AUTO_COMPILE_FRAMES and torch.device(cfg.device).type == "cpu"


def inductor_cache_dir() -> str:
    """Where compiled steps cache their code: ``TORCHINDUCTOR_CACHE_DIR`` if set, else a per-user folder.

    ``$XDG_CACHE_HOME/revolverl/inductor`` (``~/.cache/revolverl/inductor`` without it), which
    outlives a reboot, unlike Inductor's own default under the system's temp folder: a second
    run loads its graphs in 7-15 s instead of compiling them for 20-24 s (bench/README.md).

    Examples:
        >>> import os
        >>> inductor_cache_dir() == os.environ.get("TORCHINDUCTOR_CACHE_DIR", inductor_cache_dir())
        True
    """
    if "TORCHINDUCTOR_CACHE_DIR" in os.environ:
        return os.environ["TORCHINDUCTOR_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "revolverl", "inductor")


def advantages(
    gamma: float,
    lmbda: float,
    value: torch.Tensor,
    next_value: torch.Tensor,
    reward: torch.Tensor,
    done: torch.Tensor,
    terminated: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:
    """GAE advantages and value targets of ``[K, E, T]`` rollouts (time last), by TorchRL's function.

    Bootstraps from ``next_value`` unless ``terminated``; traces are cut at ``done``.
    """
    adv, target = generalized_advantage_estimate(
        gamma, lmbda, *(x.unsqueeze(-1) for x in (value, next_value, reward, done, terminated)), time_dim=-2
    )
    return adv.squeeze(-1), target.squeeze(-1)


class PPOCore:
    """PPO iterations of K learners at once.

    Args:
        net: the learners' networks (trained in place).
        cfg: the PPO settings (a :class:`~revolverl.rl.ppo.PPOConfig`).

    Examples:
        >>> import torch
        >>> from torchrl.data import Categorical
        >>> from revolverl.rl import PPOConfig
        >>> from revolverl.rl.networks import make_actor_critic
        >>> acs = [make_actor_critic(3, Categorical(2, shape=(4,)), 2, normalize_obs=True) for _ in range(2)]
        >>> net = BatchedActorCritic(acs)
        >>> core = PPOCore(net, PPOConfig(frames_per_batch=64, num_envs=4, minibatch_size=16, epochs=1))
        >>> k, e, t = 2, 4, 16  # learners, envs, steps
        >>> obs, next_obs = torch.randn(k, e, t, 3), torch.randn(k, e, t, 3)
        >>> action, log_prob = torch.randint(0, 2, (k, e, t)), torch.full((k, e, t), -0.69)
        >>> reward, done = torch.randn(k, e, t), torch.zeros(k, e, t, dtype=torch.bool)
        >>> core.learn(0.0, obs, action, log_prob, next_obs, reward, done, done)
        >>> float(net.count[0, 0, 0])  # each learner's statistics took its e * t observations
        64.0
    """

    def __init__(self, net: BatchedActorCritic, cfg: Any):
        self.net, self.cfg = net, cfg
        self.params = net.parameters()
        self.optim = torch.optim.Adam(self.params, lr=cfg.lr, eps=1e-5, fused=True)
        self.clip = (math.log1p(-cfg.clip_epsilon), math.log1p(cfg.clip_epsilon))
        # algo.normalize_reward: the rewards scaled by a running std of the return (a config without it: off)
        scaled = getattr(cfg, "normalize_reward", False)
        self.returns = ReturnScale(net.k, cfg.gamma, cfg.reward_clip) if scaled else None
        # algo.compile: loss, backward and clipping as one graph, and the rollout's continuous sampling as
        # another. The cache is per process and shared by every core of the same shapes; a second K makes
        # the learner dimension dynamic (one more compile)
        self._grads, self._sample = None, net.sample
        if compiles(cfg, net.discrete):
            import torch._inductor.config as inductor

            # set before the first compilation (torch.compile is lazy), in every process that compiles:
            # Inductor reads the variable when it first looks its cache up
            os.environ["TORCHINDUCTOR_CACHE_DIR"] = inductor_cache_dir()

            # compile in this process: Inductor's pool of compile workers outlives the compilation and took
            # CPU from the physics (Hopper, K=8 on 2 cores: 118 against 92 us per frame; bench/README.md).
            # A TORCHINDUCTOR_COMPILE_THREADS the user set wins
            if "TORCHINDUCTOR_COMPILE_THREADS" not in os.environ:
                inductor.compile_threads = 1
            # tanh as 2 / (1 + exp(-2x)) - 1: Sleef's vectorised tanh costs 4x a sigmoid on AVX2 (a quarter
            # of the compiled step at Hopper's K = 8 shapes); the two differ by about 1e-7 (bench/README.md)
            options = {"cpp.use_decompose_tanh": True}
            self._grads = torch.compile(self._clipped_grads, options=options)
            if not net.discrete:  # a categorical draw stays eager: its noise is not an argument
                self._sample = torch.compile(net.sample, options=options)

    @torch.no_grad()
    def act(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The rollout's actions at raw observations ``[K, N, D]`` and their log-probabilities ``[K, N]``.

        :meth:`BatchedActorCritic.sample`, compiled where :func:`compiles` (continuous actions). The
        noise is drawn here from torch's generator, so both paths draw the same numbers.
        """
        if self.net.discrete:
            return self._sample(obs)
        noise = torch.randn(*obs.shape[:-1], self.net.log_scale.shape[-1], device=obs.device)
        return self._sample(obs, noise)

    def set_lr(self, progress: float) -> None:
        """The learning rate at ``progress`` (the fraction of the budget done): ``cfg.lr``, linearly
        annealed to 0 if ``cfg.anneal_lr``."""
        lr = self.cfg.lr * (1.0 - progress) if self.cfg.anneal_lr else self.cfg.lr
        for group in self.optim.param_groups:
            group["lr"] = lr

    def loss(
        self, z: torch.Tensor | OneHot, action: torch.Tensor, old_log_prob: torch.Tensor, adv: torch.Tensor,
        target: torch.Tensor,
    ) -> torch.Tensor:  # fmt: skip
        """Each learner's PPO loss ``[K]`` on its minibatch (``adv``, ``target``: ``[K, M]``).

        The clipped surrogate, ``critic_coeff`` times the L2 value loss, and the entropy bonus
        (exact, or a one-sample estimate for a TanhNormal, as ``ClipPPOLoss``); a test checks the values
        and gradients against TorchRL's ``ClipPPOLoss(loss_critic_type="l2")``.
        """
        cfg = self.cfg
        if cfg.normalize_advantage and adv.shape[1] > 1:  # per learner
            adv = (adv - adv.mean(1, keepdim=True)) / adv.std(1, keepdim=True).clamp_min(_EPS)
        dist = self.net.dist(z)
        log_weight = dist.log_prob(action) - old_log_prob
        gain = torch.minimum(log_weight.exp() * adv, log_weight.clamp(*self.clip).exp() * adv)
        loss = -gain.mean(1)
        if cfg.entropy_coeff:
            squashed = not self.net.discrete and self.net.squash
            entropy = -dist.log_prob(dist.rsample()) if squashed else dist.entropy()
            loss = loss - cfg.entropy_coeff * entropy.mean(1)
        value = self.net.values(z).squeeze(-1)
        return loss + cfg.critic_coeff * (value - target).pow(2).mean(1)

    def step(self, *minibatch: torch.Tensor | OneHot) -> None:
        """One Adam step of every learner on its minibatch, its gradient norm clipped on its own."""
        if self._grads is not None:  # algo.compile
            grads = self._grads([p.detach() for p in self.params], *minibatch)
            for p, g in zip(self.params, grads, strict=True):
                p.grad = g
        else:
            self.optim.zero_grad(set_to_none=True)
            self.loss(*minibatch).sum().backward()  # learners share no weights: each gets its own gradient
            with torch.no_grad():
                grads = [p.grad for p in self.params]
                coef = self._clip_coef(grads)
                for g in grads:
                    g.mul_(coef.reshape(-1, *([1] * (g.ndim - 1))))
        self.optim.step()

    def _clip_coef(self, grads: list[torch.Tensor]) -> torch.Tensor:
        # clip_grad_norm_ per learner (a norm of the per-tensor norms, as it computes): the factor [K] of each
        # learner's gradients
        norms = torch.stack([torch.linalg.vector_norm(g.reshape(g.shape[0], -1), dim=1) for g in grads])
        norm = torch.linalg.vector_norm(norms, dim=0)
        return (self.cfg.max_grad_norm / (norm + 1e-6)).clamp(max=1.0)

    def _clipped_grads(self, params: list[torch.Tensor], *minibatch: torch.Tensor | OneHot) -> list[torch.Tensor]:
        # step()'s gradients as a function of the parameters (torch.func.grad), what algo.compile compiles
        def total_loss(ps: list[torch.Tensor]) -> torch.Tensor:
            own = self.net.parameters()
            self.net.set_parameters(ps)
            try:
                return self.loss(*minibatch).sum()
            finally:
                self.net.set_parameters(own)

        grads = torch.func.grad(total_loss)(params)
        coef = self._clip_coef(grads)
        # contiguous, as the parameters: the fused Adam reads a gradient in the parameter's memory order
        return [(g * coef.reshape(-1, *([1] * (g.ndim - 1)))).contiguous() for g in grads]

    def advantages(
        self, obs: torch.Tensor, next_obs: torch.Tensor, reward: torch.Tensor, done: torch.Tensor,
        terminated: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:  # fmt: skip
        """:func:`advantages` of ``[K, E, T]`` rollouts with the values of the current networks."""
        k, n = reward.shape[0], reward[0].numel()
        with torch.no_grad():
            z = self.net.norm(obs.reshape(k, n, *obs.shape[3:]))
        return self._advantages(z, next_obs, reward, done, terminated)

    @torch.no_grad()
    def _advantages(
        self, z: torch.Tensor | OneHot, next_obs: torch.Tensor, reward: torch.Tensor, done: torch.Tensor,
        terminated: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:  # fmt: skip
        # as advantages(), from the observations already normalised (``[K, E * T, ...]``)
        net, (k, e, t) = self.net, reward.shape
        value = net.values(z).reshape(k, e, t)
        next_value = net.values(net.norm(next_obs.reshape(k, e * t, *next_obs.shape[3:]))).reshape(k, e, t)
        return advantages(self.cfg.gamma, self.cfg.lmbda, value, next_value, reward, done, terminated)

    def update(
        self, obs: torch.Tensor, action: torch.Tensor, logp: torch.Tensor, adv: torch.Tensor, target: torch.Tensor
    ) -> None:
        """Epochs of minibatch steps on flat per-learner batches ``[K, N, ...]`` (raw observations).

        The observations are normalised once (the statistics are fixed within an iteration). A
        batch smaller than a minibatch is taken as one minibatch.
        """
        with torch.no_grad():
            z = self.net.norm(obs)
        self._update(z, action, logp, adv, target)

    def _update(
        self, z: torch.Tensor | OneHot, action: torch.Tensor, logp: torch.Tensor, adv: torch.Tensor,
        target: torch.Tensor,
    ) -> None:  # fmt: skip
        # as update(), from the observations already normalised
        cfg, (k, n) = self.cfg, logp.shape
        m = min(cfg.minibatch_size, n)
        flat = [z] if isinstance(z, torch.Tensor) else [z.index] + ([] if z.gain is None else [z.gain])
        data = [t.reshape(k * n, *t.shape[2:]) for t in (*flat, action, logp, adv, target)]
        offset = (torch.arange(k, device=logp.device) * n).unsqueeze(1)
        for _ in range(cfg.epochs):
            perm = (torch.rand(k, n, device=logp.device).argsort(1) + offset).reshape(-1)  # one per learner
            # one gather per tensor and epoch; the minibatches are then slices of it (the same values as
            # gathering each minibatch, without a gather per step)
            shuffled = [t[perm].reshape(k, n, *t.shape[1:]) for t in data]
            for start in range(0, n - m + 1, m):
                mb = [t[:, start : start + m] for t in shuffled]
                if not isinstance(z, torch.Tensor):  # OneHot: minibatch its index (and gain), share off
                    mb[: len(flat)] = [OneHot(mb[0], z.off, mb[1] if z.gain is not None else None)]
                self.step(*mb)

    def learn(
        self, progress: float, obs: torch.Tensor, action: torch.Tensor, log_prob: torch.Tensor,
        next_obs: torch.Tensor, reward: torch.Tensor, done: torch.Tensor, terminated: torch.Tensor,
    ) -> None:  # fmt: skip
        """One PPO iteration on ``[K, E, T, ...]`` rollouts (``reward``, ``done``, ``terminated``: ``[K, E, T]``).

        The learning rate at ``progress``, advantages, the update, then the observation
        statistics (after the update: one iteration sees one normalisation).
        """
        self.set_lr(progress)
        if self.returns is not None:
            reward = self.returns(reward, done)
        k, n = reward.shape[0], reward[0].numel()
        flat_obs = obs.reshape(k, n, *obs.shape[3:])
        with torch.no_grad():
            z = self.net.norm(flat_obs)  # once: the values and every minibatch see the same normalisation
        adv, target = self._advantages(z, next_obs, reward, done, terminated)
        self._update(z, action.reshape(k, n, *action.shape[3:]), log_prob.reshape(k, n), adv.reshape(k, n),
                     target.reshape(k, n))  # fmt: skip
        self.net.update_norm(flat_obs)

    def learn_batch(self, progress: float, batch: Any) -> None:
        """:meth:`learn` for one learner (K = 1) on a collector-style batch (TorchRL keys, time the last dim)."""
        batch = batch.reshape(-1, batch.shape[-1])  # [E, T] (or [W, E, T] with worker processes)
        nxt = batch.get("next")
        per_step = [nxt.get(key).squeeze(-1) for key in ("reward", "done", "terminated")]
        self.learn(
            progress, batch.get("observation")[None], batch.get("action")[None], batch.get("action_log_prob")[None],
            nxt.get("observation")[None], *(x[None] for x in per_step),
        )  # fmt: skip

    def moments(self, j: int) -> dict[str, Any]:
        """Learner ``j``'s Adam state (its slices of the stacked moments, in the parameters' stacked layout,
        and the shared step count): what :meth:`load_moments` reads back."""
        states = [self.optim.state.get(p, {}) for p in self.params]
        if not states or not states[0]:  # no step taken yet
            return {"step": 0.0, "exp_avg": None, "exp_avg_sq": None}
        return {
            "step": float(states[0]["step"]),
            "exp_avg": [s["exp_avg"][j].detach().cpu().clone() for s in states],
            "exp_avg_sq": [s["exp_avg_sq"][j].detach().cpu().clone() for s in states],
        }

    def return_stats(self, j: int) -> dict[str, float] | None:
        """Learner ``j``'s return statistics with ``normalize_reward`` (None without): what
        :meth:`load_return_stats` reads back."""
        return None if self.returns is None else self.returns.state(j)

    def load_return_stats(self, stats: list[dict[str, float] | None]) -> None:
        """The learners' return statistics, one :meth:`return_stats` each (None: the learner had none)."""
        if self.returns is not None:
            if any(st is None for st in stats):
                raise ValueError("algo.normalize_reward is on, but a checkpoint has no return statistics")
            self.returns.load(stats)

    def load_moments(self, moments: list[dict[str, Any]]) -> None:
        """Stack the learners' Adam states (:meth:`moments`, one per learner) into the optimiser's."""
        if moments[0]["exp_avg"] is None:  # no step taken yet
            self.optim.state.clear()
            return
        state = self.optim.state_dict()
        for i in range(len(self.params)):
            state["state"][i] = {
                "step": torch.tensor(moments[0]["step"]),
                "exp_avg": torch.stack([m["exp_avg"][i] for m in moments]),
                "exp_avg_sq": torch.stack([m["exp_avg_sq"][i] for m in moments]),
            }
        self.optim.load_state_dict(state)  # casts and moves the state to the parameters' dtype and device

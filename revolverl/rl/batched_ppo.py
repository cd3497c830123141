"""K PPO learners as stacked tensors: the batched actor-critic, GAE and update of the population trainer.

The learners' weights are stacked ``[K, out, in]`` and applied with ``torch.baddbmm``.
Everything stays per learner, as in :func:`revolverl.rl.ppo.train`: observation
statistics, GAE, minibatch permutations, advantage standardisation, gradient-norm
clipping and Adam moments (one Adam over the stacked tensors is K Adams: it is
elementwise). The loss is the sum of the learners' losses, so each learner's gradient is
its own. :mod:`revolverl.rl.population` drives them.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torchrl.modules import TanhNormal

from revolverl.rl.loss import _EPS
from revolverl.rl.networks import ActorCritic, OneHot, OneHotLinear, RunningNorm
from revolverl.rl.ppo import PPOConfig


def _linears(module: nn.Module) -> list[nn.Linear]:
    return [m for m in module.modules() if isinstance(m, nn.Linear)]


class BatchedActorCritic:
    """K actor-critics as stacked tensors (the trainable ones are leaves with ``requires_grad``).

    Args:
        acs: the K learners' modules, as ``make_actor_critic`` built them; their weights are copied.
        device: where the stacked tensors live.
    """

    def __init__(self, acs: list[ActorCritic], device: torch.device):
        ac0 = acs[0]
        self.k, self.discrete = len(acs), ac0.discrete
        self.act = torch.tanh if isinstance(_act_of(ac0.value_body), nn.Tanh) else torch.relu

        def stack(tensors: list[torch.Tensor]) -> torch.Tensor:
            return torch.stack([t.detach() for t in tensors]).to(device).requires_grad_(True)

        def layers(bodies: list[nn.Module]) -> list[tuple[torch.Tensor, torch.Tensor]]:
            per = [_linears(b) for b in bodies]
            return [
                (stack([p[i].weight for p in per]), stack([p[i].bias.unsqueeze(0) for p in per]))
                for i in range(len(per[0]))
            ]

        self.policy = layers([ac.policy_body for ac in acs])
        self.value = layers([ac.value_body for ac in acs])
        # continuous: the state-independent log-scale of AddStateIndependentNormalScale (scale = exp, >= 1e-4)
        self.log_scale = None if self.discrete else stack([ac.policy_body[1].state_independent_scale for ac in acs])
        self.low = None if ac0.low is None else ac0.low.to(device)
        self.high = None if ac0.high is None else ac0.high.to(device)
        self.normalize_obs = isinstance(ac0.norm, RunningNorm)
        first = _linears(ac0.policy_body)[0]
        # an index observation (OneHotLinear first layers): the norm's output is a sparse OneHot
        self.categories = first.in_features if isinstance(first, OneHotLinear) else 0
        if self.normalize_obs:
            self.mean = torch.stack([ac.norm.mean for ac in acs]).unsqueeze(1).to(device)  # [K, 1, D]
            self.var = torch.stack([ac.norm.var for ac in acs]).unsqueeze(1).to(device)
            self.count = torch.stack([ac.norm.count for ac in acs]).reshape(-1, 1, 1).to(device)
            self.clip, self.eps = ac0.norm.clip, ac0.norm.eps

    def parameters(self) -> list[torch.Tensor]:
        """The stacked trainable tensors, each with a leading K dim."""
        out = [t for layer in self.policy + self.value for t in layer]
        return out + ([self.log_scale] if self.log_scale is not None else [])

    def norm(self, obs: torch.Tensor) -> torch.Tensor | OneHot:
        """``[K, N, D]`` raw to normalised observations, each learner with its own statistics.

        An index observation (``[K, N, 1]``) gives a :class:`OneHot` (``off`` ``[K, 1, n]``,
        ``index`` and ``gain`` ``[K, N]``), as :class:`~revolverl.rl.networks.OneHotNorm`.
        """
        if self.categories:
            index = obs[..., 0]
            if not self.normalize_obs:
                return OneHot(index)
            inv = torch.rsqrt(self.var + self.eps)
            off = (-self.mean * inv).clamp(-self.clip, self.clip)
            on = ((1 - self.mean) * inv).clamp(-self.clip, self.clip)
            return OneHot(index, off, (on - off)[:, 0].gather(1, index))
        if not self.normalize_obs:
            return obs
        return ((obs - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)

    @torch.no_grad()
    def update_norm(self, obs: torch.Tensor) -> None:
        """Merge each learner's batch ``[K, N, D]`` into its statistics (as :meth:`RunningNorm.update`)."""
        if not self.normalize_obs:
            return
        n = obs.shape[1]
        if self.categories:  # frequencies of the one-hot components, and their 0/1 variances
            ones = torch.ones(obs.shape[:2], dtype=self.mean.dtype, device=obs.device)
            counts = torch.zeros(self.k, self.categories, dtype=self.mean.dtype, device=obs.device)
            b_mean = (counts.scatter_add_(1, obs[..., 0], ones) / n).unsqueeze(1)
            b_var = b_mean * (1 - b_mean)
        else:
            x = obs.to(self.mean.dtype)
            b_mean, b_var = x.mean(1, keepdim=True), x.var(1, unbiased=False, keepdim=True)
        delta = b_mean - self.mean
        total = self.count + n
        self.mean = self.mean + delta * n / total
        self.var = (self.var * self.count + b_var * n + delta.square() * self.count * n / total) / total
        self.count = total

    def _mlp(self, z: torch.Tensor | OneHot, layers: list[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
        for i, (w, b) in enumerate(layers):
            if isinstance(z, OneHot):  # OneHotLinear, per learner: a row of W^T per sample
                wt = w.transpose(1, 2)
                rows = wt[torch.arange(self.k, device=wt.device).unsqueeze(1), z.index]
                if z.gain is not None:
                    rows = rows * z.gain.unsqueeze(-1)
                z = rows + (b if z.off is None else torch.baddbmm(b, z.off, wt))
            else:
                z = torch.baddbmm(b, z, w.transpose(1, 2))
            if i < len(layers) - 1:
                z = self.act(z)
        return z

    def values(self, z: torch.Tensor) -> torch.Tensor:
        """``[K, N, 1]`` values at normalised observations."""
        return self._mlp(z, self.value)

    def dist(self, z: torch.Tensor) -> torch.distributions.Distribution:
        """The K learners' action distributions at normalised observations ``[K, N, D]``, batch ``[K, N]``."""
        out = self._mlp(z, self.policy)
        if self.discrete:
            return torch.distributions.Categorical(logits=out, validate_args=False)
        scale = self.log_scale.unsqueeze(1).expand_as(out).exp().clamp_min(1e-4)
        return TanhNormal(out, scale, low=self.low, high=self.high)

    @torch.no_grad()
    def write_into(self, k: int, ac: ActorCritic) -> ActorCritic:
        """Copy learner ``k``'s weights and statistics into ``ac`` (a module of the same shape); return it."""
        for layers, body in ((self.policy, ac.policy_body), (self.value, ac.value_body)):
            for (w, b), lin in zip(layers, _linears(body), strict=True):
                lin.weight.copy_(w[k])
                lin.bias.copy_(b[k, 0])
        if self.log_scale is not None:
            ac.policy_body[1].state_independent_scale.copy_(self.log_scale[k])
        if self.normalize_obs:
            ac.norm.mean.copy_(self.mean[k, 0])
            ac.norm.var.copy_(self.var[k, 0])
            ac.norm.count.copy_(self.count[k, 0, 0])
        return ac


def _act_of(body: nn.Module) -> nn.Module:
    return next(m for m in body.modules() if isinstance(m, nn.Tanh | nn.ReLU))


def _gae(
    gamma: float, lmbda: float, value: torch.Tensor, next_value: torch.Tensor, reward: torch.Tensor,
    done: torch.Tensor, terminated: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor]:  # fmt: skip
    # torchrl's generalized_advantage_estimate, time last ([K, E, T]): bootstrap unless terminated, cut at done
    delta = reward + gamma * (~terminated).to(reward.dtype) * next_value - value
    discount = lmbda * gamma * (~done).to(reward.dtype)
    adv = torch.empty_like(delta)
    prev = torch.zeros_like(delta[..., 0])
    for t in reversed(range(delta.shape[-1])):
        prev = adv[..., t] = delta[..., t] + prev * discount[..., t]
    return adv, adv + value


class _Update:
    """Epochs of minibatch Adam steps for all K learners at once (the math of :class:`FusedPPOLoss`)."""

    def __init__(self, net: BatchedActorCritic, cfg: PPOConfig):
        self.net, self.cfg = net, cfg
        self.params = net.parameters()
        self.optim = torch.optim.Adam(self.params, lr=cfg.lr, eps=1e-5, fused=True)
        self.clip = (math.log1p(-cfg.clip_epsilon), math.log1p(cfg.clip_epsilon))

    def set_lr(self, lr: float) -> None:
        for group in self.optim.param_groups:
            group["lr"] = lr

    def loss(
        self,
        z: torch.Tensor | OneHot,
        action: torch.Tensor,
        old_log_prob: torch.Tensor,
        adv: torch.Tensor,
        target: torch.Tensor,
    ) -> torch.Tensor:
        """Each learner's PPO loss ``[K]`` on its minibatch (``adv``, ``target``: ``[K, M]``)."""
        cfg = self.cfg
        if cfg.normalize_advantage and adv.shape[1] > 1:  # per learner
            adv = (adv - adv.mean(1, keepdim=True)) / adv.std(1, keepdim=True).clamp_min(_EPS)
        dist = self.net.dist(z)
        log_weight = dist.log_prob(action) - old_log_prob
        gain = torch.minimum(log_weight.exp() * adv, log_weight.clamp(*self.clip).exp() * adv)
        loss = -gain.mean(1)
        if cfg.entropy_coeff:
            entropy = dist.entropy() if self.net.discrete else -dist.log_prob(dist.rsample())
            loss = loss - cfg.entropy_coeff * entropy.mean(1)
        value = self.net.values(z).squeeze(-1)
        return loss + cfg.critic_coeff * (value - target).pow(2).mean(1)

    def step(self, *minibatch: torch.Tensor) -> None:
        self.optim.zero_grad(set_to_none=True)
        self.loss(*minibatch).sum().backward()  # learners share no weights: each gets its own gradient
        with torch.no_grad():  # clip_grad_norm_ per learner
            grads = [p.grad for p in self.params]
            norm = torch.stack([g.reshape(g.shape[0], -1).pow(2).sum(1) for g in grads]).sum(0).sqrt()
            coef = (self.cfg.max_grad_norm / (norm + 1e-6)).clamp(max=1.0)
            for g in grads:
                g.mul_(coef.reshape(-1, *([1] * (g.ndim - 1))))
        self.optim.step()

    def __call__(
        self, z: torch.Tensor, action: torch.Tensor, logp: torch.Tensor, adv: torch.Tensor, target: torch.Tensor
    ):
        """Update on flat per-learner batches ``[K, N, ...]``; ``z`` already normalised."""
        cfg, (k, n), m = self.cfg, logp.shape, self.cfg.minibatch_size
        flat = [z] if isinstance(z, torch.Tensor) else [z.index] + ([] if z.gain is None else [z.gain])
        data = [t.reshape(k * n, *t.shape[2:]) for t in (*flat, action, logp, adv, target)]
        offset = (torch.arange(k, device=logp.device) * n).unsqueeze(1)
        for _ in range(cfg.epochs):
            perm = torch.rand(k, n, device=logp.device).argsort(1) + offset  # one permutation per learner
            for start in range(0, n - m + 1, m):
                idx = perm[:, start : start + m].reshape(-1)
                mb = [t[idx].reshape(k, m, *t.shape[1:]) for t in data]
                if not isinstance(z, torch.Tensor):  # OneHot: minibatch its index (and gain), share off
                    mb[: len(flat)] = [OneHot(mb[0], z.off, mb[1] if z.gain is not None else None)]
                self.step(*mb)

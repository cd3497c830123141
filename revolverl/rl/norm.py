"""Observation and reward normalisation, and index observations: the math once, for one learner or K stacked.

Every function broadcasts over leading dims, so the modules of one learner
(:class:`RunningNorm`, :class:`OneHotNorm`, :class:`OneHotLinear`, inside its TorchRL actor and
critic) and the stacked networks of K learners (:class:`~revolverl.rl.networks.BatchedActorCritic`,
statistics ``[K, 1, D]``) compute the same thing with the same code.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import nn


def normalize(x: torch.Tensor, mean: torch.Tensor, var: torch.Tensor, clip: float, eps: float) -> torch.Tensor:
    """``(x - mean) / sqrt(var + eps)``, clipped to ``[-clip, clip]``."""
    return ((x - mean) / torch.sqrt(var + eps)).clamp(-clip, clip)


def merge_moments(
    mean: torch.Tensor, var: torch.Tensor, count: torch.Tensor, b_mean: torch.Tensor, b_var: torch.Tensor, n: int
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Running (mean, var, count) merged with a batch's moments over ``n`` samples (parallel variance formula)."""
    delta = b_mean - mean
    total = count + n
    new_mean = mean + delta * n / total
    new_var = (var * count + b_var * n + delta.square() * count * n / total) / total
    return new_mean, new_var, total


class ReturnScale:
    """Rewards divided by a running standard deviation of the discounted return, K learners at once.

    What SB3's ``VecNormalize(norm_reward=True)`` and gymnasium's ``NormalizeReward`` do, on a
    ``[K, E, T]`` batch: each sub-env's discounted return ``G = gamma * G + r`` (reset after ``done``)
    goes on across batches; each learner's returns of the batch are merged into its running variance
    (from mean 0, variance 1 and count ``eps``, as SB3's ``RunningMeanStd``), and the batch's rewards
    are divided by ``sqrt(var + eps)`` of the merged statistics and clipped to ``[-clip, clip]``
    (SB3: 10). The statistics are per learner and are what a checkpoint keeps (:meth:`state`); the
    running returns belong to the envs' episodes and restart with them.

    Args:
        k: learners.
        gamma: the discount of the return.
        clip: the bound of the scaled rewards.
        eps: added to the variance.

    Examples:
        >>> import torch
        >>> scale = ReturnScale(1, gamma=0.5, clip=10.0)
        >>> reward = torch.ones(1, 1, 4)  # returns 1, 1.5, 1.75, 1.875: variance 0.1123, merged into 1 (count 1e-4)
        >>> out = scale(reward, torch.zeros(1, 1, 4, dtype=torch.bool))
        >>> round(float(scale.var[0]), 4), round(float(out[0, 0, 0]), 4)
        (0.1124, 2.9829)
    """

    def __init__(self, k: int, gamma: float, clip: float, eps: float = 1e-8):
        self.gamma, self.clip, self.eps = gamma, clip, eps
        self.mean = torch.zeros(k, dtype=torch.float64)
        self.var = torch.ones(k, dtype=torch.float64)
        self.count = torch.full((k,), 1e-4, dtype=torch.float64)
        self.returns: torch.Tensor | None = None  # [K, E], from the first batch

    @torch.no_grad()
    def __call__(self, reward: torch.Tensor, done: torch.Tensor) -> torch.Tensor:
        """The scaled rewards of a ``[K, E, T]`` batch (``done`` bool ``[K, E, T]``), in ``reward``'s dtype."""
        r = reward.to(torch.float64)
        g = self.returns if self.returns is not None else torch.zeros(r.shape[:2], dtype=r.dtype, device=r.device)
        out = []
        for t in range(r.shape[2]):
            g = g * self.gamma + r[..., t]
            out.append(g)
            g = g.masked_fill(done[..., t], 0.0)
        self.returns = g
        flat = torch.stack(out, -1).reshape(r.shape[0], -1)
        moments = (self.mean.to(r.device), self.var.to(r.device), self.count.to(r.device))
        self.mean, self.var, self.count = merge_moments(*moments, flat.mean(1), flat.var(1, unbiased=False),
                                                        flat.shape[1])  # fmt: skip
        scaled = r * torch.rsqrt(self.var + self.eps)[:, None, None]
        return scaled.clamp(-self.clip, self.clip).to(reward.dtype)

    def state(self, j: int) -> dict[str, float]:
        """Learner ``j``'s statistics (what :meth:`load` reads back)."""
        return {"mean": float(self.mean[j]), "var": float(self.var[j]), "count": float(self.count[j])}

    def load(self, states: list[dict[str, float]]) -> None:
        """The learners' statistics, one :meth:`state` each (the running returns restart)."""
        for key in ("mean", "var", "count"):
            setattr(self, key, torch.tensor([st[key] for st in states], dtype=torch.float64))
        self.returns = None


class OneHot(NamedTuple):
    """A batch of (normalised) one-hot vectors of ``n`` states, kept sparse.

    The dense vector of a sample is ``off`` everywhere but at its state ``index``, where it
    is ``off[index] + gain``. :func:`one_hot_linear` applies a layer to it at the cost of a
    row lookup instead of an ``n``-wide product.

    Attributes:
        index: int64 ``[K, N]`` state indices (``[N]`` for one learner's modules).
        off: ``[K, 1, n]`` value of every state's component when it is not the sample's (None: 0).
        gain: ``[K, N]`` the jump at the sample's own state (None: 1).
    """

    index: torch.Tensor
    off: torch.Tensor | None = None
    gain: torch.Tensor | None = None


def one_hot_normalize(index: torch.Tensor, mean: torch.Tensor, var: torch.Tensor, clip: float, eps: float) -> OneHot:
    """:func:`normalize` of the one-hot vectors of ``index`` ``[K, N]``, statistics ``[K, 1, n]``, kept sparse."""
    inv = torch.rsqrt(var + eps)
    off = (-mean * inv).clamp(-clip, clip)
    on = ((1 - mean) * inv).clamp(-clip, clip)
    return OneHot(index, off, (on - off)[:, 0].gather(1, index))


def one_hot_moments(index: torch.Tensor, n: int, dtype: torch.dtype) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-row moments ``[K, 1, n]`` of the one-hot vectors of ``index`` ``[K, N]``: frequencies m, m (1 - m)."""
    k, samples = index.shape
    ones = torch.ones(index.shape, dtype=dtype, device=index.device)
    counts = torch.zeros(k, n, dtype=dtype, device=index.device).scatter_add_(1, index, ones)
    mean = (counts / samples).unsqueeze(1)
    return mean, mean * (1 - mean)


def one_hot_linear(x: OneHot, wt: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """A linear layer (``wt``: ``[K, n, out]``, ``b``: ``[K, 1, out]``) on sparse one-hots, ``[K, N, out]``."""
    rows = wt[torch.arange(wt.shape[0], device=wt.device).unsqueeze(1), x.index]
    if x.gain is not None:
        rows = rows * x.gain.unsqueeze(-1)
    return rows + (b if x.off is None else torch.baddbmm(b, x.off, wt))


class RunningNorm(nn.Module):
    """Observation normalisation with running mean and variance (kept in the policy's state dict).

    Statistics change only through :meth:`update`, called between PPO iterations,
    so that one iteration's log-probabilities and values all see the same normalisation.

    Examples:
        >>> import torch
        >>> norm = RunningNorm(2)
        >>> norm.update(torch.tensor([[0.0, 1.0], [2.0, 1.0]]))
        >>> norm.mean.tolist(), [round(v, 6) for v in norm.var.tolist()]
        ([1.0, 1.0], [1.0, 0.0])
    """

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8):
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("var", torch.ones(dim))
        self.register_buffer("count", torch.tensor(eps))
        self.clip, self.eps = clip, eps

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge the statistics of a batch ``[..., dim]``."""
        x = x.reshape(-1, x.shape[-1]).to(self.mean.dtype)
        self._merge(x.mean(0), x.var(0, unbiased=False), x.shape[0])

    def _merge(self, b_mean: torch.Tensor, b_var: torch.Tensor, n: int) -> None:
        mean, var, count = merge_moments(self.mean, self.var, self.count, b_mean, b_var, n)
        self.mean.copy_(mean)
        self.var.copy_(var)
        self.count.copy_(count)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return normalize(x, self.mean, self.var, self.clip, self.eps)


class OneHotNorm(RunningNorm):
    """:class:`RunningNorm` of one-hot observations, read as state indices ``[..., 1]``.

    Same statistics, updates and output as a ``RunningNorm(n)`` on the one-hot vectors,
    returned as a sparse :class:`OneHot` (of one learner: ``index`` ``[N]``) rather than an
    ``[..., n]`` tensor.
    """

    def __init__(self, n: int, clip: float = 10.0, eps: float = 1e-8):
        super().__init__(n, clip, eps)
        self.n = n

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge the statistics of a batch of indices ``[..., 1]``."""
        b_mean, b_var = one_hot_moments(x.reshape(1, -1), self.n, self.mean.dtype)
        self._merge(b_mean[0, 0], b_var[0, 0], x.numel())

    def forward(self, x: torch.Tensor) -> OneHot:
        lead = x.shape[:-1]
        z = one_hot_normalize(x.reshape(1, -1), self.mean.reshape(1, 1, -1), self.var.reshape(1, 1, -1), self.clip,
                              self.eps)  # fmt: skip
        return OneHot(z.index.reshape(lead), z.off, z.gain.reshape(lead))


class OneHotLinear(nn.Linear):
    """``nn.Linear`` over ``in_features`` states that also takes them as indices or :class:`OneHot`.

    Weights, initialisation and state dict are those of the dense layer, and the output is
    the dense layer's on the one-hot vector; an index costs a row lookup, not an
    ``in_features``-wide product. Float input is read as dense vectors.
    """

    def forward(self, x: torch.Tensor | OneHot) -> torch.Tensor:
        if isinstance(x, torch.Tensor):
            if x.is_floating_point():
                return super().forward(x)
            x = OneHot(x[..., 0])
        lead = x.index.shape
        flat = OneHot(x.index.reshape(1, -1), x.off, None if x.gain is None else x.gain.reshape(1, -1))
        out = one_hot_linear(flat, self.weight.t().unsqueeze(0), self.bias.reshape(1, 1, -1))
        return out.reshape(*lead, -1)


def dense_observation(obs: torch.Tensor, categories: int) -> torch.Tensor:
    """The float32 policy input of a task's ``observation``: the one-hot of an index observation
    (``categories > 0``, ``obs`` int64 ``[..., 1]``), else ``obs`` itself.

    For modules that need the dense vector (concatenations, plain MLPs).
    """
    if not categories:
        return obs
    return nn.functional.one_hot(obs[..., 0], categories).to(torch.float32)


class DenseObservation(nn.Module):
    """:func:`dense_observation` as a module (the first layer of a plain MLP on an index observation)."""

    def __init__(self, categories: int):
        super().__init__()
        self.categories = categories

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return dense_observation(obs, self.categories)

"""Policy and value networks for PPO on a task's env (TorchRL modules)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import torch
from tensordict import TensorDictBase
from tensordict.nn import AddStateIndependentNormalScale, InteractionType, TensorDictModule, TensorDictModuleBase
from tensordict.nn.probabilistic import interaction_type
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator


class RunningNorm(nn.Module):
    """Observation normalisation with running mean and variance (kept in the policy's state dict).

    Statistics change only through :meth:`update`, called between PPO iterations,
    so that one iteration's log-probabilities and values all see the same normalisation.
    """

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8):
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("var", torch.ones(dim))
        self.register_buffer("count", torch.tensor(eps))
        self.clip, self.eps = clip, eps

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge the statistics of a batch ``[..., dim]`` (parallel variance formula)."""
        x = x.reshape(-1, x.shape[-1]).to(self.mean.dtype)
        self._merge(x.mean(0), x.var(0, unbiased=False), x.shape[0])

    def _merge(self, b_mean: torch.Tensor, b_var: torch.Tensor, n: int) -> None:
        delta = b_mean - self.mean
        total = self.count + n
        self.mean += delta * n / total
        self.var = (self.var * self.count + b_var * n + delta.square() * self.count * n / total) / total
        self.count = total

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)


class OneHot(NamedTuple):
    """A batch of (normalised) one-hot vectors of ``n`` states, kept sparse.

    The dense vector of a sample is ``off`` everywhere but at its state ``index``, where it
    is ``off[index] + gain``. :class:`OneHotLinear` applies a layer to it at the cost of a
    row lookup instead of an ``n``-wide product.

    Attributes:
        index: int64 ``[...]`` state indices.
        off: ``[n]`` value of every state's component when it is not the sample's (None: 0).
        gain: ``[...]`` the jump at the sample's own state (None: 1).
    """

    index: torch.Tensor
    off: torch.Tensor | None = None
    gain: torch.Tensor | None = None

    def rows(self, idx: torch.Tensor) -> OneHot:
        """The samples ``idx`` (of the leading dim), as ``tensor[idx]`` selects a dense batch's."""
        return OneHot(self.index[idx], self.off, None if self.gain is None else self.gain[idx])


def take_rows(x: torch.Tensor | OneHot, idx: torch.Tensor) -> torch.Tensor | OneHot:
    """``x[idx]`` for a tensor or a :class:`OneHot`."""
    return x.rows(idx) if isinstance(x, OneHot) else x[idx]


class OneHotNorm(RunningNorm):
    """:class:`RunningNorm` of one-hot observations, read as state indices ``[..., 1]``.

    Same statistics, updates and output as a ``RunningNorm(n)`` on the one-hot vectors (a
    0/1 component's mean is its frequency ``m``, its variance ``m (1 - m)``), returned as a
    sparse :class:`OneHot` rather than an ``[..., n]`` tensor.
    """

    def __init__(self, n: int, clip: float = 10.0, eps: float = 1e-8):
        super().__init__(n, clip, eps)
        self.n = n

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge the statistics of a batch of indices ``[..., 1]``."""
        counts = torch.bincount(x.reshape(-1), minlength=self.n).to(self.mean.dtype)
        b_mean = counts / x.numel()
        self._merge(b_mean, b_mean * (1 - b_mean), x.numel())

    def forward(self, x: torch.Tensor) -> OneHot:
        inv = torch.rsqrt(self.var + self.eps)
        off = (-self.mean * inv).clamp(-self.clip, self.clip)
        on = ((1 - self.mean) * inv).clamp(-self.clip, self.clip)
        index = x[..., 0]
        return OneHot(index, off, (on - off)[index])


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
        out = self.weight.t()[x.index]
        if x.gain is not None:
            out = out * x.gain.unsqueeze(-1)
        base = self.bias if x.off is None else nn.functional.linear(x.off, self.weight, self.bias)
        return out + base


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


def _mlp(
    in_dim: int, out_dim: int, hidden: tuple[int, ...], activation: type[nn.Module], gain: float, index_input: bool
) -> nn.Module:
    net = MLP(in_features=in_dim, out_features=out_dim, num_cells=list(hidden), activation_class=activation)
    if index_input:  # the same layer (weights, init, RNG draws) that also reads indices and OneHot
        net[0].__class__ = OneHotLinear
    linears = [m for m in net.modules() if isinstance(m, nn.Linear)]
    for layer in linears:  # orthogonal init, as in the PPO implementation details
        nn.init.orthogonal_(layer.weight, gain=2**0.5)
        nn.init.zeros_(layer.bias)
    nn.init.orthogonal_(linears[-1].weight, gain=gain)
    return net


@dataclass
class ActorCritic:
    """The PPO modules of one learner.

    Attributes:
        actor: TorchRL ``ProbabilisticActor`` (what ``ClipPPOLoss`` uses).
        critic: TorchRL ``ValueOperator``.
        norm: the shared observation normalisation (identity when disabled).
        policy_body: normalised observation -> distribution parameters (``(loc, scale)`` or ``logits``).
        value_body: normalised observation -> value ``[..., 1]``.
        discrete: number of discrete actions (0: continuous).
        low, high: action bounds of the TanhNormal (continuous).
    """

    actor: ProbabilisticActor
    critic: ValueOperator
    norm: nn.Module
    policy_body: nn.Module
    value_body: nn.Module
    discrete: int
    low: torch.Tensor | None = None
    high: torch.Tensor | None = None

    def dist_normalized(self, z: torch.Tensor) -> torch.distributions.Distribution:
        """The action distribution at a normalised observation, exactly as the actor builds it."""
        if self.discrete:
            return torch.distributions.Categorical(logits=self.policy_body(z))
        loc, scale = self.policy_body(z)
        return TanhNormal(loc, scale, low=self.low, high=self.high)

    def dist(self, obs: torch.Tensor) -> torch.distributions.Distribution:
        """The action distribution at a raw observation."""
        return self.dist_normalized(self.norm(obs))

    def parameters(self) -> list[nn.Parameter]:
        """Trainable parameters of actor and critic, each once."""
        return list(dict.fromkeys([*self.policy_body.parameters(), *self.value_body.parameters()]))

    def state_dict(self) -> dict[str, dict[str, torch.Tensor]]:
        """The learned state: ``norm``, ``policy_body`` and ``value_body`` state dicts."""
        return {k: getattr(self, k).state_dict() for k in ("norm", "policy_body", "value_body")}

    def load_state_dict(self, state: dict[str, dict[str, torch.Tensor]]) -> None:
        """Inverse of :meth:`state_dict`."""
        for k, v in state.items():
            getattr(self, k).load_state_dict(v)

    def collector_policy(self) -> CollectorPolicy:
        """A lean policy for collectors, equivalent to :attr:`actor` (see :class:`CollectorPolicy`)."""
        return CollectorPolicy(self)


class CollectorPolicy(TensorDictModuleBase):
    """Writes ``action`` and ``action_log_prob`` from ``observation``, as the ``ProbabilisticActor`` does.

    It builds the same distribution without the TensorDict round trips of the
    probabilistic module (about a millisecond per call on CPU). Actions are
    sampled under ``ExplorationType.RANDOM`` and deterministic otherwise, as the
    actor's default.
    """

    def __init__(self, ac: ActorCritic):
        super().__init__()
        self.ac = ac
        self.modules_ = nn.ModuleList([ac.norm, ac.policy_body])
        self.in_keys = ["observation"]
        self.out_keys = ["action", "action_log_prob"]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        with torch.no_grad():
            dist = self.ac.dist(tensordict.get("observation"))
            if interaction_type() == InteractionType.RANDOM:
                action = dist.sample()
            elif self.ac.discrete:
                action = dist.mode
            else:
                action = dist.deterministic_sample
            tensordict.set("action", action)
            tensordict.set("action_log_prob", dist.log_prob(action))
        return tensordict


def make_actor_critic(
    obs_dim: int,
    action_spec,
    discrete: int,
    hidden: tuple[int, ...] = (64, 64),
    activation: str = "tanh",
    normalize_obs: bool = True,
    obs_categories: int = 0,
) -> ActorCritic:
    """A PPO actor (TanhNormal for continuous actions, Categorical for discrete) and critic.

    Both read ``observation`` through one shared :class:`RunningNorm` (if ``normalize_obs``).
    With ``obs_categories = n > 0`` the observation is a state index (int64 ``[..., 1]``) and
    the networks are those of its ``n``-wide one-hot (:class:`OneHotNorm`, :class:`OneHotLinear`):
    the same function, without the one-hot's cost.
    """
    if obs_categories and obs_categories != obs_dim:
        raise ValueError(f"obs_categories={obs_categories} must equal obs_dim={obs_dim} (the one-hot's width)")
    if activation not in ("tanh", "relu"):
        raise ValueError(f"algo.activation={activation!r}; accepted: ['relu', 'tanh']")
    act = {"tanh": nn.Tanh, "relu": nn.ReLU}[activation]
    index = obs_categories > 0
    norm = (OneHotNorm(obs_dim) if index else RunningNorm(obs_dim)) if normalize_obs else nn.Identity()
    low = high = None
    if discrete:
        policy_body = _mlp(obs_dim, discrete, hidden, act, 0.01, index)
        module = TensorDictModule(nn.Sequential(norm, policy_body), in_keys=["observation"], out_keys=["logits"])
        actor = ProbabilisticActor(
            module,
            in_keys=["logits"],
            out_keys=["action"],
            spec=action_spec,
            distribution_class=torch.distributions.Categorical,
            return_log_prob=True,
        )
    else:
        n_act = action_spec.shape[-1]
        mlp = _mlp(obs_dim, n_act, hidden, act, 0.01, index)
        policy_body = nn.Sequential(mlp, AddStateIndependentNormalScale(n_act))
        module = TensorDictModule(nn.Sequential(norm, policy_body), in_keys=["observation"], out_keys=["loc", "scale"])
        low, high = action_spec.space.low[0], action_spec.space.high[0]
        actor = ProbabilisticActor(
            module,
            in_keys=["loc", "scale"],
            out_keys=["action"],
            spec=action_spec,
            distribution_class=TanhNormal,
            distribution_kwargs={"low": low, "high": high},
            return_log_prob=True,
        )
    value_body = _mlp(obs_dim, 1, hidden, act, 1.0, index)
    critic = ValueOperator(nn.Sequential(norm, value_body), in_keys=["observation"])
    return ActorCritic(actor, critic, norm, policy_body, value_body, discrete, low, high)

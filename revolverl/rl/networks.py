"""Policy and value networks for PPO on a task's env (TorchRL modules)."""

from __future__ import annotations

from dataclasses import dataclass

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
        n = x.shape[0]
        b_mean, b_var = x.mean(0), x.var(0, unbiased=False)
        delta = b_mean - self.mean
        total = self.count + n
        self.mean += delta * n / total
        self.var = (self.var * self.count + b_var * n + delta.square() * self.count * n / total) / total
        self.count = total

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)


def _mlp(in_dim: int, out_dim: int, hidden: tuple[int, ...], activation: type[nn.Module], gain: float) -> nn.Module:
    net = MLP(in_features=in_dim, out_features=out_dim, num_cells=list(hidden), activation_class=activation)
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
) -> ActorCritic:
    """A PPO actor (TanhNormal for continuous actions, Categorical for discrete) and critic.

    Both read ``observation`` through one shared :class:`RunningNorm` (if ``normalize_obs``).
    """
    if activation not in ("tanh", "relu"):
        raise ValueError(f"algo.activation={activation!r}; accepted: ['relu', 'tanh']")
    act = {"tanh": nn.Tanh, "relu": nn.ReLU}[activation]
    norm = RunningNorm(obs_dim) if normalize_obs else nn.Identity()
    low = high = None
    if discrete:
        policy_body = _mlp(obs_dim, discrete, hidden, act, gain=0.01)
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
        policy_body = nn.Sequential(_mlp(obs_dim, n_act, hidden, act, gain=0.01), AddStateIndependentNormalScale(n_act))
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
    value_body = _mlp(obs_dim, 1, hidden, act, gain=1.0)
    critic = ValueOperator(nn.Sequential(norm, value_body), in_keys=["observation"])
    return ActorCritic(actor, critic, norm, policy_body, value_body, discrete, low, high)

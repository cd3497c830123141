"""Policy and value networks for PPO: one learner's TorchRL modules, and K learners stacked.

:class:`ActorCritic` is one learner as TorchRL modules (a ``ProbabilisticActor`` and a
``ValueOperator``): what a trained policy is handed back, evaluated and exported as.
:class:`BatchedActorCritic` is K of them as stacked tensors, what :mod:`revolverl.rl.core` trains
(a single run is K = 1), and what acts in the envs (:class:`CollectorPolicy`).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import AddStateIndependentNormalScale, InteractionType, TensorDictModule, TensorDictModuleBase
from tensordict.nn.probabilistic import interaction_type
from torch import nn
from torchrl.modules import MLP, IndependentNormal, ProbabilisticActor, TanhNormal, ValueOperator

from revolverl.rl.norm import (
    OneHot,
    OneHotLinear,
    OneHotNorm,
    RunningNorm,
    merge_moments,
    normalize,
    one_hot_linear,
    one_hot_moments,
    one_hot_normalize,
)

ACTIVATIONS: dict[str, type[nn.Module]] = {"relu": nn.ReLU, "tanh": nn.Tanh}  # ``algo.activation`` of every learner
# ``algo.dist``: a continuous policy's distribution, TorchRL's class for each
DISTRIBUTIONS: dict[str, type] = {"normal": IndependentNormal, "tanh_normal": TanhNormal}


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
        squash: a continuous policy's distribution is the TanhNormal (else an unsquashed Normal).
    """

    actor: ProbabilisticActor
    critic: ValueOperator
    norm: nn.Module
    policy_body: nn.Module
    value_body: nn.Module
    discrete: int
    low: torch.Tensor | None = None
    high: torch.Tensor | None = None
    squash: bool = True

    def dist(self, obs: torch.Tensor) -> torch.distributions.Distribution:
        """The action distribution at a raw observation, as the actor builds it."""
        out = self.policy_body(self.norm(obs))
        return action_dist(self.discrete, *((out, None) if self.discrete else out), self.low, self.high, self.squash)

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
        """The policy that acts in envs (what evaluation runs): :class:`CollectorPolicy` of these weights."""
        return CollectorPolicy(BatchedActorCritic([self], next(self.policy_body.parameters()).device))


def action_dist(
    discrete: int,
    out: torch.Tensor,
    scale: torch.Tensor | None,
    low: torch.Tensor | None,
    high: torch.Tensor | None,
    squash: bool = True,
) -> torch.distributions.Distribution:
    """The action distribution of a policy output: Categorical logits (``discrete``), else a TanhNormal
    ``(loc, scale)`` within ``[low, high]`` (``squash``) or an unsquashed diagonal Normal, whose greedy
    action is ``loc`` and whose actions the env clips to its bounds (SB3's policy)."""
    if discrete:
        return torch.distributions.Categorical(logits=out, validate_args=False)
    if squash:
        return TanhNormal(out, scale, low=low, high=high)
    return IndependentNormal(out, scale, validate_args=False)


def _linears(module: nn.Module) -> list[nn.Linear]:
    return [m for m in module.modules() if isinstance(m, nn.Linear)]


class BatchedActorCritic:
    """K actor-critics as stacked tensors (the trainable ones are leaves with ``requires_grad``).

    Args:
        acs: the K learners' modules, as ``make_actor_critic`` built them; their weights are copied.
        device: where the stacked tensors live.

    Examples:
        >>> import torch
        >>> from torchrl.data import Categorical
        >>> from revolverl.rl.networks import make_actor_critic
        >>> acs = [make_actor_critic(4, Categorical(2, shape=(3,)), 2) for _ in range(5)]
        >>> net = BatchedActorCritic(acs, torch.device("cpu"))
        >>> net.dist(net.norm(torch.randn(5, 3, 4))).sample().shape  # [K, N]
        torch.Size([5, 3])
    """

    def __init__(self, acs: list[ActorCritic], device: torch.device | str = "cpu"):
        ac0, device = acs[0], torch.device(device)
        self.k, self.discrete, self.squash = len(acs), ac0.discrete, ac0.squash
        self.act = torch.tanh if any(isinstance(m, nn.Tanh) for m in ac0.value_body.modules()) else torch.relu

        def stack(tensors: list[torch.Tensor]) -> torch.Tensor:
            return torch.stack([t.detach() for t in tensors]).to(device).requires_grad_(True)

        def layers(bodies: list[nn.Module]) -> list[tuple[torch.Tensor, torch.Tensor]]:
            # weights stored as [K, in, out] (nn.Linear's transposed): the weight gradient that baddbmm's
            # backward computes then has the parameter's own memory layout, with no transposing copy into
            # .grad (Humanoid's 348-wide first layers: 0.8 ms of a 6 ms minibatch step, bench/README.md)
            per = [_linears(b) for b in bodies]
            return [
                (stack([p[i].weight.T for p in per]), stack([p[i].bias.unsqueeze(0) for p in per]))
                for i in range(len(per[0]))
            ]

        self.policy = layers([ac.policy_body for ac in acs])
        self.value = layers([ac.value_body for ac in acs])
        # continuous: the state-independent log-scale of AddStateIndependentNormalScale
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
        """The stacked trainable tensors, each with a leading K dim: per layer its weight ``[K, in, out]``
        (``nn.Linear``'s transposed) and bias ``[K, 1, out]``, policy then value; the log-scale last."""
        out = [t for layer in self.policy + self.value for t in layer]
        return out + ([self.log_scale] if self.log_scale is not None else [])

    def set_parameters(self, params: list[torch.Tensor]) -> None:
        """Use ``params`` (as :meth:`parameters` lists them) as the networks' tensors."""
        n, m = len(self.policy), len(self.value)
        pairs = [(params[2 * i], params[2 * i + 1]) for i in range(n + m)]
        self.policy, self.value = pairs[:n], pairs[n:]
        if self.log_scale is not None:
            self.log_scale = params[2 * (n + m)]

    def norm(self, obs: torch.Tensor) -> torch.Tensor | OneHot:
        """``[K, N, D]`` raw to normalised observations, each learner with its own statistics.

        An index observation (``[K, N, 1]``) gives a :class:`~revolverl.rl.networks.OneHot`.
        """
        if self.categories:
            if not self.normalize_obs:
                return OneHot(obs[..., 0])
            return one_hot_normalize(obs[..., 0], self.mean, self.var, self.clip, self.eps)
        if not self.normalize_obs:
            return obs
        return normalize(obs, self.mean, self.var, self.clip, self.eps)

    @torch.no_grad()
    def update_norm(self, obs: torch.Tensor) -> None:
        """Merge each learner's batch ``[K, N, D]`` into its statistics (as :meth:`RunningNorm.update`)."""
        if not self.normalize_obs:
            return
        if self.categories:
            b_mean, b_var = one_hot_moments(obs[..., 0], self.categories, self.mean.dtype)
        else:
            x = obs.to(self.mean.dtype)
            b_mean, b_var = x.mean(1, keepdim=True), x.var(1, unbiased=False, keepdim=True)
        self.mean, self.var, self.count = merge_moments(self.mean, self.var, self.count, b_mean, b_var, obs.shape[1])

    def _mlp(self, z: torch.Tensor | OneHot, layers: list[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
        for i, (w, b) in enumerate(layers):
            z = one_hot_linear(z, w, b) if isinstance(z, OneHot) else torch.baddbmm(b, z, w)
            if i < len(layers) - 1:
                z = self.act(z)
        return z

    def values(self, z: torch.Tensor | OneHot) -> torch.Tensor:
        """``[K, N, 1]`` values at normalised observations."""
        return self._mlp(z, self.value)

    def dist(self, z: torch.Tensor | OneHot) -> torch.distributions.Distribution:
        """The K learners' action distributions at normalised observations, batch ``[K, N]``."""
        out = self._mlp(z, self.policy)
        scale = None if self.discrete else self.log_scale.unsqueeze(1).expand_as(out).exp().clamp_min(1e-4)
        return action_dist(self.discrete, out, scale, self.low, self.high, self.squash)

    def sample(self, obs: torch.Tensor, noise: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Actions drawn at raw observations ``[K, N, D]`` and their log-probabilities ``[K, N]``.

        A continuous action is ``noise * scale + loc``, then a TanhNormal's transforms, which is how
        ``dist.sample()`` draws it: with ``noise`` from the same generator, the same bits. ``noise`` (the
        standard normal draws ``[K, N, A]``; default: drawn here) is an argument so that a compiled
        ``sample`` draws from torch's generator, not Inductor's. Discrete actions: ``dist.sample()``.

        Examples:
            >>> import torch
            >>> from torchrl.data import Bounded
            >>> from revolverl.rl.networks import make_actor_critic
            >>> spec = Bounded(-torch.ones(5, 3), torch.ones(5, 3), shape=(5, 3))  # 5 envs, 3 action dims
            >>> net = BatchedActorCritic([make_actor_critic(4, spec, 0, dist="tanh_normal") for _ in range(2)])
            >>> action, log_prob = net.sample(torch.randn(2, 5, 4))
            >>> action.shape, log_prob.shape, bool(action.abs().max() <= 1)  # a TanhNormal's within the bounds
            (torch.Size([2, 5, 3]), torch.Size([2, 5]), True)
        """
        dist = self.dist(self.norm(obs))
        if self.discrete:
            action = dist.sample()
        else:
            # TransformedDistribution(Independent(Normal(loc, scale)), transforms), or Independent(Normal)
            normal = dist.base_dist.base_dist if self.squash else dist.base_dist
            action = (torch.randn_like(normal.loc) if noise is None else noise) * normal.scale + normal.loc
            for t in dist.transforms if self.squash else ():
                action = t(action)
        return action, dist.log_prob(action)

    @torch.no_grad()
    def write_into(self, k: int, ac: ActorCritic) -> ActorCritic:
        """Copy learner ``k``'s weights and statistics into ``ac`` (a module of the same shape); return it."""
        for layers, body in ((self.policy, ac.policy_body), (self.value, ac.value_body)):
            for (w, b), lin in zip(layers, _linears(body), strict=True):
                lin.weight.copy_(w[k].T)
                lin.bias.copy_(b[k, 0])
        if self.log_scale is not None:
            ac.policy_body[1].state_independent_scale.copy_(self.log_scale[k])
        if self.normalize_obs:
            ac.norm.mean.copy_(self.mean[k, 0])
            ac.norm.var.copy_(self.var[k, 0])
            ac.norm.count.copy_(self.count[k, 0, 0])
        return ac

    @torch.no_grad()
    def read_from(self, k: int, ac: ActorCritic) -> None:
        """Copy ``ac``'s weights and statistics into learner ``k`` (the inverse of :meth:`write_into`)."""
        for layers, body in ((self.policy, ac.policy_body), (self.value, ac.value_body)):
            for (w, b), lin in zip(layers, _linears(body), strict=True):
                w[k].copy_(lin.weight.T)
                b[k, 0].copy_(lin.bias)
        if self.log_scale is not None:
            self.log_scale[k].copy_(ac.policy_body[1].state_independent_scale)
        if self.normalize_obs:
            self.mean[k, 0].copy_(ac.norm.mean)
            self.var[k, 0].copy_(ac.norm.var)
            self.count[k, 0, 0].copy_(ac.norm.count)


class CollectorPolicy(TensorDictModuleBase):
    """Writes ``action`` and ``action_log_prob`` from ``observation`` with learner 0 of a :class:`BatchedActorCritic`.

    The distribution of the ``ProbabilisticActor`` of :class:`ActorCritic`, computed by the
    kernels that train it (a single run is K = 1), without the probabilistic module's
    TensorDict round trips (about a millisecond per call on CPU). Actions are sampled under
    ``ExplorationType.RANDOM`` and deterministic otherwise, as the actor's default.

    Args:
        net: the networks (``net.k == 1``); the policy reads them live, as they train.
    """

    def __init__(self, net: BatchedActorCritic):
        super().__init__()
        if net.k != 1:
            raise ValueError(f"a collector policy acts for one learner; got {net.k}")
        self.net = net
        self.in_keys = ["observation"]
        self.out_keys = ["action", "action_log_prob"]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        with torch.no_grad():
            obs = tensordict.get("observation")
            lead = obs.shape[:-1]
            obs = obs.reshape(1, -1, obs.shape[-1])
            if interaction_type() == InteractionType.RANDOM:
                action, log_prob = self.net.sample(obs)
            else:
                dist = self.net.dist(self.net.norm(obs))
                action = dist.mode if self.net.discrete else dist.deterministic_sample
                log_prob = dist.log_prob(action)
            tensordict.set("action", action.reshape(*lead, *action.shape[2:]))
            tensordict.set("action_log_prob", log_prob.reshape(lead))
        return tensordict


def make_actor_critic(
    obs_dim: int,
    action_spec,
    discrete: int,
    hidden: tuple[int, ...] = (64, 64),
    activation: str = "tanh",
    normalize_obs: bool = False,
    obs_categories: int = 0,
    dist: str = "normal",
) -> ActorCritic:
    """A PPO actor (Categorical for discrete actions, ``dist`` for continuous ones) and critic.

    Both read ``observation`` through one shared :class:`RunningNorm` (if ``normalize_obs``).
    ``dist`` is a key of :data:`DISTRIBUTIONS`: ``tanh_normal``, TorchRL's TanhNormal within the
    action bounds, or ``normal``, an unsquashed diagonal Normal whose actions the env clips (SB3's).
    With ``obs_categories = n > 0`` the observation is a state index (int64 ``[..., 1]``) and
    the networks are those of its ``n``-wide one-hot (:class:`OneHotNorm`, :class:`OneHotLinear`):
    the same function, without the one-hot's cost. The defaults are :class:`~revolverl.rl.ppo.PPOConfig`'s.
    """
    if obs_categories and obs_categories != obs_dim:
        raise ValueError(f"obs_categories={obs_categories} must equal obs_dim={obs_dim} (the one-hot's width)")
    if activation not in ACTIVATIONS:
        raise ValueError(f"algo.activation={activation!r}; accepted: {sorted(ACTIVATIONS)}")
    if dist not in DISTRIBUTIONS:
        raise ValueError(f"algo.dist={dist!r}; accepted: {sorted(DISTRIBUTIONS)}")
    act = ACTIVATIONS[activation]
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
            distribution_class=DISTRIBUTIONS[dist],
            distribution_kwargs={"low": low, "high": high} if dist == "tanh_normal" else {},
            return_log_prob=True,
        )
    value_body = _mlp(obs_dim, 1, hidden, act, 1.0, index)
    critic = ValueOperator(nn.Sequential(norm, value_body), in_keys=["observation"])
    return ActorCritic(actor, critic, norm, policy_body, value_body, discrete, low, high, dist == "tanh_normal")

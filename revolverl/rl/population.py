"""Population PPO: K independent learners, one (program, seed) each, trained together in one process.

A single PPO run on a small MLP spends most of its time in Python overhead (module
calls, TensorDict traffic, one optimiser step per minibatch), not arithmetic. Here K
learners share that overhead: their weights are stacked ``[K, out, in]`` and applied
with ``torch.baddbmm``; one batched env of ``K * num_envs`` sub-envs is stepped once per
step, learner ``k`` acting on (and rewarded by its own program on) the slice
``[k * num_envs, (k + 1) * num_envs)``. Everything else stays per learner, as in
:func:`revolverl.rl.ppo.train`: the initial weights (made by ``make_actor_critic`` after
seeding with the learner's seed), observation statistics, GAE, minibatch permutations,
advantage standardisation, gradient-norm clipping and Adam moments (one Adam over the
stacked tensors is K Adams: it is elementwise). The loss is the sum of the learners'
losses, so each learner's gradient is its own.

What is not per learner: the randomness (one torch stream for all actions and
permutations, one env seed for all sub-envs), so a learner's run is a run of the same
distribution as a single one, not the same bits.
"""

from __future__ import annotations

import math
import time

import numpy as np
import torch
from tensordict import TensorDict
from torch import nn
from torchrl.modules import TanhNormal

from revolverl.envs.make import env_class, parse_reward
from revolverl.envs.transforms import RewardSpec
from revolverl.gp.program import RewardProgram
from revolverl.rl.loss import _EPS
from revolverl.rl.networks import ActorCritic, OneHot, OneHotLinear, RunningNorm, make_actor_critic
from revolverl.rl.ppo import PPOConfig, TrainResult
from revolverl.tasks.base import Task, aggregate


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


def _reward_spec(program: RewardSpec | str | RewardProgram, task: Task) -> RewardSpec:
    spec = parse_reward(program, task)
    if spec.program is not None:
        unknown = set(spec.program.features) - set(task.features)
        if unknown:
            raise ValueError(f"the reward program uses features {sorted(unknown)} that env {task.name!r} lacks")
    return spec


class PopulationEnv:
    """The shared env: the task's batched env stepped through its ``_step``/``_reset``, without TorchRL's wrapping.

    ``EnvBase.step_and_maybe_reset`` with the episode transforms costs ~3 ms a step on CPU, four
    times the simulator's own step; this keeps what the transforms compute (M as
    :class:`~revolverl.envs.transforms.EpisodeFitness`, the original return as ``EpisodeStat``, with
    :func:`~revolverl.tasks.base.aggregate`) on plain tensors, and resets finished sub-envs in place.

    Args:
        task: the task (:func:`~revolverl.envs.make.env_class` picks the env).
        num_envs: all sub-envs (K learners times ``cfg.num_envs``).
        seed: the env seed.
        device: where the tensors live.
        features: the reward features to write (those the programs read).
    """

    def __init__(self, task: Task, num_envs: int, seed: int, device: str | torch.device, features: list[str]):
        self.base = env_class(task)(task, num_envs=num_envs, seed=seed, device=device, features=features)
        self.n, self.device, self.metric = num_envs, self.base.device, task.metric
        self.action_spec = self.base.action_spec
        # a CPU env checks for finished episodes for free; elsewhere reset with a mask every step (no sync)
        self._sync_free = self.device.type == "cpu"

    def reset(self) -> torch.Tensor:
        """Reset every sub-env; returns the observations ``[n, D]``."""
        zero = torch.zeros(self.n, dtype=torch.float64, device=self.device)
        self.fitness, self.original, self.count = zero, zero.clone(), zero.clone()
        return self.base._reset(None).get("observation")

    def step(self, action: torch.Tensor) -> dict[str, torch.Tensor]:
        """One step of all sub-envs; finished ones are reset, their next first observation in ``obs``.

        Returns:
            ``next_obs`` (the step's, before any reset), ``obs`` (to act on next), ``reward`` and
            ``penalty`` (float32 ``[n]``), ``done``, ``terminated`` (bool ``[n]``), ``fitness`` and
            ``original_return`` (float64 ``[n]``, final at ``done``) and ``features`` (a TensorDict).
        """
        out = self.base._step(TensorDict({"action": action}, batch_size=[self.n], device=self.device))
        done = out.get("done").reshape(self.n)
        m = self.metric
        value = out.get("metric_term").reshape(self.n).to(torch.float64) * m.scale
        self.count = self.count + 1
        self.fitness = aggregate(m.mode, self.fitness, value, self.count)
        reward = out.get("reward").reshape(self.n).to(torch.float32)
        self.original = self.original + reward.to(torch.float64)
        step = {
            "next_obs": out.get("observation"),
            "reward": reward,
            "penalty": out.get("reward_penalty").reshape(self.n),
            "done": done,
            "terminated": out.get("terminated").reshape(self.n),
            "fitness": self.fitness,
            "original_return": self.original,
            "features": out.get("features", None),
        }
        obs = step["next_obs"]
        if not self._sync_free or bool(done.any()):
            first = self.base._reset(
                TensorDict({"_reset": done.unsqueeze(-1)}, batch_size=[self.n], device=self.device)
            )
            obs = torch.where(done.unsqueeze(-1), first.get("observation"), obs)
            self.fitness, self.original, self.count = (
                x.masked_fill(done, 0.0) for x in (self.fitness, self.original, self.count)
            )
        step["obs"] = obs
        return step

    def close(self) -> None:
        self.base.close()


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


def _combined_seed(seeds: list[int]) -> int:
    return int(np.random.SeedSequence([s % 2**32 for s in seeds]).generate_state(1)[0])


def init_learners(task: Task, action_spec, cfg: PPOConfig, seeds: list[int]) -> list[ActorCritic]:
    """One actor-critic per seed, with the initial weights of a single :func:`~revolverl.rl.ppo.train` run.

    Args:
        action_spec: one learner's action spec (``num_envs`` sub-envs), as its single-run env has.
    """
    acs = []
    for s in seeds:  # as PPOLearner: seed torch, then make_actor_critic (building the env draws nothing)
        torch.manual_seed(s)
        acs.append(
            make_actor_critic(
                task.obs_dim,
                action_spec,
                task.discrete_actions,
                cfg.hidden,
                cfg.activation,
                cfg.normalize_obs,
                task.obs_categories,
            )
        )
    return acs


def train_population(
    task: Task, programs: list[RewardSpec | str | RewardProgram], cfg: PPOConfig, seeds: list[int]
) -> list[TrainResult]:
    """Train K = ``len(programs)`` PPO learners together, learner ``k`` on ``programs[k]`` with ``seeds[k]``.

    Each result is what :func:`revolverl.rl.ppo.train` gives for one learner (frames, training
    episodes, curve, ``model`` a CPU :class:`ActorCritic`), so :func:`revolverl.fitness.score_seed`
    scores it as a single run. ``wall_time`` is the population's time divided by K.

    Args:
        task: the task (native or gymnasium-backed).
        programs: the K rewards (``original``, ``no_penalty``, ``expr:...``, specs or programs).
        cfg: PPO settings of every learner (``num_envs`` sub-envs each; ``num_workers`` must be 1;
            ``loss`` is not read: the update is always the fused loss's math).
        seeds: the K seeds: learner ``k``'s initial weights are those of a single run with ``seeds[k]``.

    Raises:
        ValueError: ``programs`` and ``seeds`` differ in length or are empty, a bad reward, or
            ``cfg.num_workers > 1``.
    """
    t0 = time.perf_counter()
    if not programs or len(programs) != len(seeds):
        raise ValueError(f"need as many programs as seeds (>0); got {len(programs)} programs, {len(seeds)} seeds")
    if cfg.num_workers != 1:
        raise ValueError(f"algo.num_workers={cfg.num_workers}: the population trainer steps one process")
    if cfg.threads > 0:
        torch.set_num_threads(cfg.threads)
    specs = [_reward_spec(p, task) for p in programs]
    k, e, dev = len(specs), cfg.num_envs, torch.device(cfg.device)
    used = sorted({f for s in specs if s.program is not None for f in s.program.used_features})
    env = PopulationEnv(task, k * e, seeds[0], dev, used)
    acs = init_learners(task, env.action_spec[:e], cfg, seeds)
    net = BatchedActorCritic(acs, dev)
    update = _Update(net, cfg)
    torch.manual_seed(_combined_seed(seeds))
    results = [TrainResult() for _ in range(k)]
    steps, iterations = cfg.frames_per_batch // e, math.ceil(cfg.frames / cfg.frames_per_batch)
    running = torch.zeros(k, e, dtype=torch.float64, device=dev)  # program return of each sub-env's episode
    obs = env.reset()
    for it in range(iterations):
        batch, obs = _rollout(env, net, obs, k, steps, used)
        # each learner's reward, from its own program on its own slice (one call per learner per batch)
        rewards = []
        for j, spec in enumerate(specs):
            r = batch["reward"][j]
            if spec.kind == "no_penalty":
                r = r + batch["penalty"][j]
            elif spec.kind == "program":
                vals = {n: batch["features"][n][j] for n in spec.program.used_features}
                r = spec.program(vals, batch_shape=(e, steps)).to(dev, torch.float32)
            rewards.append(r)
        reward, done = torch.stack(rewards), batch["done"]  # [K, E, T]
        ret = torch.empty_like(reward, dtype=torch.float64)  # program returns, final at done
        for t in range(steps):
            running = running + reward[..., t].to(torch.float64)
            ret[..., t] = running
            running = running.masked_fill(done[..., t], 0.0)
        # record finished episodes and the curve, per learner (one host copy for all)
        host = [x.cpu().numpy() for x in (done, batch["fitness"], batch["original_return"], ret)]
        for j, res in enumerate(results):
            ep = [x[j][host[0][j]] for x in host[1:]]  # env-major, as a collector's [E, T] batch
            res.frames += e * steps
            res.train_fitness += ep[0].tolist()
            res.train_original_returns += ep[1].tolist()
            res.train_returns += ep[2].tolist()
            res.curve.append((res.frames, *(float(v.mean()) if v.size else float("nan") for v in ep)))
        # GAE and the update
        if cfg.anneal_lr:
            update.set_lr(cfg.lr * (1.0 - it / iterations))
        n = e * steps
        flat_obs = batch["obs"].reshape(k, n, -1)
        with torch.no_grad():
            z = net.norm(flat_obs)
            value = net.values(z).reshape(k, e, steps)
            next_value = net.values(net.norm(batch["next_obs"].reshape(k, n, -1))).reshape(k, e, steps)
            adv, target = _gae(cfg.gamma, cfg.lmbda, value, next_value, reward, done, batch["terminated"])
        act = batch["action"]
        update(z, act.reshape(k, n, *act.shape[3:]), batch["log_prob"].reshape(k, n), adv.reshape(k, n),
               target.reshape(k, n))  # fmt: skip
        net.update_norm(flat_obs)  # after the update: one iteration sees one normalisation
    env.close()
    wall = (time.perf_counter() - t0) / k
    for j, res in enumerate(results):
        res.model = net.write_into(j, acs[j])
        res.wall_time = wall
    return results


@torch.no_grad()
def _rollout(
    env: PopulationEnv, net: BatchedActorCritic, obs: torch.Tensor, k: int, steps: int, features: list[str]
) -> tuple[dict, torch.Tensor]:
    """``steps`` steps of all sub-envs; returns the batch as ``[K, E, T, ...]`` tensors and the next observations."""
    e = env.n // k
    keys = ("next_obs", "reward", "penalty", "done", "terminated", "fitness", "original_return")
    rec: dict[str, list[torch.Tensor]] = {n: [] for n in ("obs", "action", "log_prob", *keys)}
    feats: dict[str, list[torch.Tensor]] = {n: [] for n in features}
    for _ in range(steps):
        dist = net.dist(net.norm(obs.reshape(k, e, -1)))
        action = dist.sample()
        rec["obs"].append(obs)
        rec["action"].append(action.reshape(env.n, *action.shape[2:]))
        rec["log_prob"].append(dist.log_prob(action).reshape(env.n))
        out = env.step(rec["action"][-1])
        for key in keys:
            rec[key].append(out[key])
        for n in features:
            feats[n].append(out["features"].get(n))
        obs = out["obs"]

    def stacked(xs: list[torch.Tensor]) -> torch.Tensor:  # [T, K*E, ...] -> [K, E, T, ...] (a collector's layout)
        return torch.stack(xs).reshape(steps, k, e, *xs[0].shape[1:]).movedim(0, 2)

    batch = {key: stacked(v) for key, v in rec.items()}
    batch["features"] = {n: stacked(v) for n, v in feats.items()}
    return batch, obs

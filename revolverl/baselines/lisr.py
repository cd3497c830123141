"""LISR: symbolic intrinsic rewards evolved together with the policies that learn from them.

LISR (H. Sheikh, S. Khadka, S. Miret, S. Majumdar, "Learning Intrinsic Symbolic
Rewards in Reinforcement Learning", IJCNN 2022, arXiv:2010.03694) keeps a
population of learners, each a pair of a symbolic reward tree (simple operators
over the agent's observation, returning a scalar) and a policy that trains only
on that tree's reward. The fitness of a member is the extrinsic (the env's own)
return of its episodes. Every generation the members are ranked by fitness: the
elites pass unchanged, every other member gets a new tree, the crossover of an
elite's tree with a tournament winner's, then mutated. The final policy is the
member with the best fitness, and its tree is the learned reward.

Here every member is a :class:`~revolverl.rl.ppo.PPOLearner` on the ``original``
reward whose ``reward_hook`` overwrites ``("next", "reward")`` with its tree's
value, a :class:`~revolverl.gp.program.RewardProgram` built by RevolveRL's own
GP machinery. All members train in lockstep for ``algo.frames`` frames each, a
generation every ``segment`` frames; the champion's tree is returned as
``RewardSpec("program", ...)``, so evaluation reports its returns for the TAC.

Departures from the published method:

* PPO for every member (every method trains with the same PPO), not
  LISR's off-policy learners (SAC, and its discrete variant) that all sample one shared
  replay buffer: a member learns from its own on-policy rollouts only.
* No separate neuroevolution population of actors (LISR inherits CERL's: k actors
  mutated by weight noise, learners' actors migrating into it). Selection acts on
  the (tree, policy) pairs: a replaced member copies the tournament winner's
  policy, critic, observation normalisation and optimiser state, PBT style
  (``inherit_policy=False`` keeps LISR's portfolio rule: networks stay, trees change).
* Operators: RevolveRL's typed Table I (add, sub, mul, protected div, lt, gt, eq,
  and, or, not, if-then-else, constants in ``const_range``), not LISR's set; its
  square, abs, min/max, pass_greater/smaller, gate, equal_to, is_negative and
  div_by_10/100 are expressible (``mul(x, x)``, ``if_float(gt(a, b), a, b)``,
  ``mul(0.1, x)``), its sin, cos and tan are not.
* Tree inputs are the task's named observation features (``prev_*`` too where the
  task has them); ``features="all"`` adds the action and info features.
* Fitness is the mean original return of the episodes a member finished during its
  last segment of training (stochastic policy; an episode may span a policy copy),
  not dedicated evaluation rollouts; with no finished episode, the mean return so
  far of the running ones.
* A generation is ``segment`` frames of PPO training (default: one episode horizon
  per sub-env, i.e. one episode per member as in LISR's generations).
* Budget: every member trains ``algo.frames``, so the search uses ``pop * algo.frames``
  env frames (``search_frames``); the champion's record is that of its lineage
  (the segments of the members whose policy it inherited), ``algo.frames`` in all.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tensordict import TensorDictBase

from revolverl.baselines.base import BaselineResult
from revolverl.envs.transforms import RewardSpec
from revolverl.gp.operators import GPConfig, Individual, make_toolbox
from revolverl.gp.primitives import make_pset
from revolverl.gp.program import RewardProgram
from revolverl.rl.ppo import PPOConfig, PPOLearner
from revolverl.rl.record import TrainResult
from revolverl.runtime.config import check_value
from revolverl.tasks.base import Task

FEATURE_SETS = ("observation", "all")


@dataclass
class Config:
    """LISR settings (``baselines.lisr.*``).

    The paper's own hyperparameter table was not available to us; the values marked
    [impl] are those of a public re-implementation of LISR's Algorithm 1 (its Breakout
    config: a portfolio of 5 symbolic-reward learners with 1 elite, trees of at most
    3 operator layers); [CERL] are the settings LISR inherits from CERL/ERL.

    Attributes:
        pop: members, each a (reward tree, policy) pair (LISR's learner portfolio m) [impl].
        elites: best members kept unchanged each generation (LISR's j) [impl].
        tournament: tournament size of the parent selection [CERL].
        segment: frames each member trains between two selections (rounded up to whole
            PPO batches); 0: one episode horizon per sub-env (LISR: a generation is one
            episode per member).
        min_height, max_height: heights of the initial trees; ``max_height`` also caps
            crossover and mutation [impl: 3 operator layers].
        cxpb: probability that a new tree is the crossover of its parent's with an elite's
            (Algorithm 1: always).
        mutpb: probability that a new tree is then mutated (Algorithm 1: always).
        const_range: range of the trees' ephemeral constants (RevolveRL's default).
        features: ``observation`` (the trees read the observation, as in LISR) or ``all``
            (also the action and info features of the task).
        inherit_policy: a replaced member copies its parent's policy (our default, see
            the module docstring); False keeps its own networks (LISR's portfolio).
    """

    pop: int = 5
    elites: int = 1
    tournament: int = 3
    segment: int = 0
    min_height: int = 1
    max_height: int = 3
    cxpb: float = 1.0
    mutpb: float = 1.0
    const_range: tuple[float, float] = (-1.0, 1.0)
    features: str = "observation"
    inherit_policy: bool = True

    def __post_init__(self):
        def whole(v, low: int) -> bool:
            return isinstance(v, int) and not isinstance(v, bool) and v >= low

        def prob(v) -> bool:
            return isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 <= v <= 1.0

        def const_range(v) -> bool:
            try:
                low, high = (float(x) for x in v)
            except (TypeError, ValueError):
                return False
            return low <= high

        checks = [  # in order: a later check may rely on an earlier key being valid
            ("pop", lambda: whole(self.pop, 2), "an integer >= 2"),
            ("elites", lambda: whole(self.elites, 1) and self.elites < self.pop, "an integer in [1, pop)"),
            ("tournament", lambda: whole(self.tournament, 1), "an integer >= 1"),
            ("segment", lambda: whole(self.segment, 0), "an integer >= 0 (0: one episode per sub-env)"),
            ("min_height", lambda: whole(self.min_height, 0), "an integer >= 0"),
            ("max_height", lambda: whole(self.max_height, max(1, self.min_height)), "an integer >= max(1, min_height)"),
            ("cxpb", lambda: prob(self.cxpb), "in [0, 1]"),
            ("mutpb", lambda: prob(self.mutpb), "in [0, 1]"),
            ("const_range", lambda: const_range(self.const_range), "[low, high] with low <= high"),
            ("features", lambda: self.features in FEATURE_SETS, f"one of {list(FEATURE_SETS)}"),
            ("inherit_policy", lambda: isinstance(self.inherit_policy, bool), "true or false"),
        ]
        for name, ok, accepted in checks:  # lazily: a rule may assume the fields before it are good
            check_value(ok(), f"baselines.lisr.{name}", getattr(self, name), accepted)
        self.const_range = tuple(float(x) for x in self.const_range)


def tree_features(task: Task, which: str = "observation") -> dict[str, type]:
    """The feature schema the reward trees read: the observation features (with ``prev_*``) or all."""
    feats = task.features
    if which == "all":
        return dict(feats)
    names = set(task.obs_names) | ({f"prev_{n}" for n in task.obs_names} if task.prev_features else set())
    return {k: t for k, t in feats.items() if k in names}


@dataclass
class _Member:
    """One (reward tree, policy) pair, with its fitness and the record of its policy's lineage."""

    learner: PPOLearner
    tree: Individual
    program: RewardProgram
    record: TrainResult = field(default_factory=TrainResult)
    marks: tuple[int, int] = (0, 0)  # where the learner's episodes and curve stood at the last segment's end
    partial: float = float("nan")  # mean return so far of the episodes running at the end of the last batch

    def hook(self, batch: TensorDictBase) -> None:
        """Train on the tree: write its value from the batch's features into ``("next", "reward")``."""
        nxt = batch.get("next")
        feats = nxt.get("features")
        reward = nxt.get("reward")
        r = self.program({k: feats.get(k) for k in self.program.used_features}, batch_shape=batch.batch_size)
        nxt.set("reward", r.to(reward.dtype).reshape(reward.shape))
        self.partial = float(nxt.get("episode_original_return")[..., -1, :].mean())

    def close_segment(self) -> float:
        """Append the segment to the lineage record; return its fitness (mean original return)."""
        res, (n_ep, n_curve) = self.learner.result, self.marks
        self.record.train_fitness += res.train_fitness[n_ep:]
        self.record.train_original_returns += res.train_original_returns[n_ep:]
        self.record.train_returns += res.train_returns[n_ep:]
        self.record.curve += res.curve[n_curve:]
        self.record.frames = res.frames
        returns = res.train_original_returns[n_ep:]
        self.marks = (len(res.train_fitness), len(res.curve))
        return float(np.mean(returns)) if returns else self.partial


def _with_rng(rng: random.Random, fn, *args):
    # DEAP draws from the global `random`: swap ours in so that the run depends on `seed` only
    state = random.getstate()
    random.setstate(rng.getstate())
    try:
        return fn(*args)
    finally:
        rng.setstate(random.getstate())
        random.setstate(state)


def _breed(tb, parent: Individual, elite: Individual, cfg: Config) -> Individual:
    """Algorithm 1's offspring: the parent's tree crossed with an elite's (``cxpb``), then mutated (``mutpb``)."""
    child = tb.clone(parent)
    if random.random() < cfg.cxpb:
        child, _ = tb.mate(child, tb.clone(elite))
    if random.random() < cfg.mutpb:
        (child,) = tb.mutate(child)
    return child


def _rank(v: float) -> float:
    return v if math.isfinite(v) else -math.inf


def _select(fitness: list[float], cfg: Config, rng: random.Random) -> tuple[list[int], list[tuple[int, int]]]:
    """Elites (best first) and, for every other member in rank order, ``(member, tournament-selected parent)``."""
    order = sorted(range(len(fitness)), key=lambda i: (-_rank(fitness[i]), i))
    elites, rest = order[: cfg.elites], order[cfg.elites :]
    k = min(cfg.tournament, len(fitness))
    parents = [max(rng.sample(range(len(fitness)), k), key=lambda i: (_rank(fitness[i]), -i)) for _ in rest]
    return elites, list(zip(rest, parents, strict=True))


def _next_generation(
    members: list[_Member], fitness: list[float], cfg: Config, tb, rng: random.Random, features: dict[str, type]
) -> list[tuple[int, int, int]]:
    """Algorithm 1's variation: elites stay; every other member gets a new tree bred from a
    tournament winner's and an elite's, and (``inherit_policy``) the winner's policy and record.

    Returns:
        ``(member, parent, elite)`` of every replaced member.
    """
    elites, slots = _select(fitness, cfg, rng)
    # snapshot first: a parent may itself be replaced in this generation
    states = {p: members[p].learner.state_dict() for _, p in slots} if cfg.inherit_policy else {}
    old = [(m.tree, m.record) for m in members]
    bred = []
    for slot, parent in slots:
        elite = rng.choice(elites)
        m = members[slot]
        m.tree = _with_rng(rng, _breed, tb, old[parent][0], old[elite][0], cfg)
        m.program = RewardProgram(list(m.tree), features)
        if cfg.inherit_policy:
            m.learner.load_state_dict(states[parent])
            rec = old[parent][1]
            m.record = TrainResult(list(rec.train_fitness), list(rec.train_original_returns),
                                   list(rec.train_returns), list(rec.curve), rec.frames)  # fmt: skip
        bred.append((slot, parent, elite))
    return bred


def train(task: Task, algo: PPOConfig, seed: int, cfg: Config) -> BaselineResult:
    """Run LISR on ``task``: ``cfg.pop`` PPO learners on evolving symbolic rewards, ``algo.frames`` each.

    Returns:
        The champion's policy and lineage record, its tree as the learned reward, and
        ``search_frames`` of all members.
    """
    t0 = time.perf_counter()
    rng = random.Random(seed)
    features = tree_features(task, cfg.features)
    pset = make_pset(features, cfg.const_range)
    shape = GPConfig(min_height=cfg.min_height, max_height=cfg.max_height, mut_min_height=0,
                     mut_max_height=min(2, cfg.max_height), max_tree_height=cfg.max_height,
                     const_range=cfg.const_range)  # fmt: skip
    tb = make_toolbox(pset, shape)

    members: list[_Member] = []
    try:
        for i in range(cfg.pop):
            tree = _with_rng(rng, tb.individual)
            learner = PPOLearner(task, "original", algo, seed + 10_007 * i, keep_features=True)
            m = _Member(learner, tree, RewardProgram(list(tree), features))
            learner.reward_hook = m.hook
            members.append(m)
        batches = cfg.segment or algo.num_envs * algo.num_workers * task.max_episode_steps
        batches = max(1, math.ceil(batches / algo.frames_per_batch))
        generations = math.ceil(members[0].learner.iterations / batches)
        history: list[dict[str, Any]] = []
        for gen in range(generations):
            for m in members:
                m.learner.run(batches * algo.frames_per_batch)
            fitness = [m.close_segment() for m in members]
            history.append({"gen": gen, "frames": members[0].record.frames, "fitness": fitness,
                            "programs": [str(m.program) for m in members]})  # fmt: skip
            if gen == generations - 1:
                break
            history[-1]["bred"] = [list(b) for b in _next_generation(members, fitness, cfg, tb, rng, features)]
        best = max(range(cfg.pop), key=lambda i: (_rank(fitness[i]), -i))
        champ = members[best]
        trained = champ.record
        trained.model = champ.learner.ac
        trained.wall_time = time.perf_counter() - t0
        reward = RewardProgram(list(champ.tree), features, metadata={"method": "lisr", "fitness": fitness[best]})
        info = {
            "best_program": str(reward),
            "best_infix": reward.to_infix(),
            "best_fitness": fitness[best],
            "best_member": best,
            "population": cfg.pop,
            "generations": generations,
            "segment_frames": batches * algo.frames_per_batch,
            "features": sorted(features),
            "history": history,
        }
        return BaselineResult(
            trained=trained,
            reward=RewardSpec("program", reward),
            search_frames=sum(m.learner.result.frames for m in members),
            info=info,
        )
    finally:
        for m in members:
            m.learner.close()

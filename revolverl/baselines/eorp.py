"""EORP: reward weights searched by multi-objective CMA-ES for good behaviour in little learning time.

The extended optimal reward problem (Grunitzki, da Silva and Bazzan, "Towards designing optimal
reward functions in multi-agent reinforcement learning problems", IJCNN 2018) extends Singh et al.'s
optimal reward problem: the designer searches the parameters of the agent's reward for the best
behaviour under the designer's fitness AND the least learning time, a trade-off with a Pareto front
(the RevolveRL paper: "finds Pareto-optimal solutions by using CMA-ES"). Here the reward is a weighted
sum of components: the task's named features (each scaled so that its RMS under a random policy is the
original reward's), a constant, and optionally the original reward itself. MO-CMA-ES (DEAP's
``cma.StrategyMultiObjective``) searches the weights; each candidate trains a short PPO run, scored by
behaviour (mean ORIGINAL return over the last ``window`` of its frames) and learning time (fraction of
its frames before its smoothed original-return curve reaches ``time_fraction`` of its improvement; 1
if it does not improve). A rule picks one member of the Pareto front of all candidates, and the final
policy trains on it with ``algo`` for ``algo.frames``.

Departures from the published method:

- PPO (the project's :class:`~revolverl.rl.ppo.PPOLearner`) instead of tabular Q-learning, and
  single-agent tasks instead of multi-agent traffic assignment: every method trains with the same PPO.
- The reward space: the paper's domain-specific reward features (the authors' public simulator,
  ``rgrunitzki/tap-simulator``, weights the designer's cost in each situation, the standard reward
  being one point of that space) become the task's named features, a constant and optionally the
  original reward (``original``), from which the search then starts, as the authors' code starts
  from the standard reward's weights. The RMS scaling of the features is ours.
- Learning time is the project's learning-speed metric (:func:`revolverl.rl.curves.frames_to_threshold`)
  on a PPO run of ``candidate_frames``, not Q-learning episodes to convergence; behaviour is the
  original reward's return (every method's signals use the original reward, not RevolveRL's M).
- The paper's text was not available to us: population, offspring and step size follow DEAP's
  MO-CMA-ES example (mu = lambda = 10); generations and the candidate budget are ours, sized to keep
  the search a few times ``algo.frames``.
- Every candidate trains with the same ``seed`` (common random numbers); the final policy trains
  from scratch on the chosen weights; the choice rule (``select``) is ours.
- With ``original`` the learned reward is not a program (the original reward is not a feature): it is
  a ``step_reward`` in evaluation, and a reward hook in training (whose returns the learner records).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from deap import base, cma, tools
from tensordict import TensorDictBase

from revolverl.baselines.base import BaselineResult
from revolverl.envs.make import make_env
from revolverl.envs.transforms import RewardSpec
from revolverl.gp.program import RewardProgram
from revolverl.rl.curves import THRESHOLD, final_performance, frames_to_threshold, moving_average
from revolverl.rl.ppo import PPOConfig, PPOLearner
from revolverl.runtime.config import check_value
from revolverl.tasks.base import Task

log = logging.getLogger(__name__)

ORIGINAL, BIAS = "(original)", "(bias)"  # component names no feature can have
SELECT = ("behaviour", "time", "knee")


@dataclass
class Config:
    """EORP settings (``baselines.eorp.*``).

    Attributes:
        population: MO-CMA-ES parents mu (DEAP's MO-CMA-ES example: 10).
        offspring: offspring lambda per generation (DEAP's example: lambda = mu, one per parent).
        generations: generations after the initial population (ours: budget).
        sigma: initial step size per weight (ours: at 0.5 most cartpole candidates broke; DEAP example: 1.0).
        candidate_frames: PPO frames of each candidate: a fraction of ``algo.frames`` if <= 1, else frames.
        original: the original reward is a component; the search then starts from it (weight 1, others 0).
        bias: a constant component (an alive bonus or a per-step cost).
        features: task features used as components; None: all of them.
        normalize: scale each feature so that its RMS under a random policy equals the original reward's.
        scale_frames: random-policy frames that estimate those RMS (counted in ``search_frames``).
        window: frame fraction that gives a candidate's final and initial level (the project's 10%).
        smooth: episodes in the moving average whose threshold crossing is the learning time.
        time_fraction: fraction of the improvement that counts as learnt (compare's ``threshold``, 0.9).
        select: which Pareto-front member trains the final policy: best ``behaviour`` (ties: less
            time), least ``time`` (ties: better behaviour), or ``knee`` (closest to the ideal point
            after scaling both objectives to [0, 1] over the front).
    """

    population: int = 10
    offspring: int = 10
    generations: int = 4
    sigma: float = 0.2
    candidate_frames: float = 0.1
    original: bool = True
    bias: bool = True
    features: list[str] | None = None
    normalize: bool = True
    scale_frames: int = 2048
    window: float = 0.1
    smooth: int = 10
    time_fraction: float = THRESHOLD
    select: str = "behaviour"

    def __post_init__(self):
        feats = self.features
        ok = feats is None or (not isinstance(feats, str) and all(isinstance(f, str) for f in feats))
        _check(ok, "features", feats, "a list of feature names, or null for all")
        self.features = None if feats is None else list(feats)
        for key, low in (("population", 1), ("offspring", 1), ("smooth", 1), ("generations", 0)):
            _check(_is_int(getattr(self, key)) and getattr(self, key) >= low, key, getattr(self, key),
                   f"an integer >= {low}")  # fmt: skip
        n = self.scale_frames
        _check(_is_int(n) and n >= 0 and not (self.normalize and n == 0), "scale_frames", n,
               "an integer >= 0 (> 0 with normalize)")  # fmt: skip
        for key in ("original", "bias", "normalize"):
            _check(isinstance(getattr(self, key), bool), key, getattr(self, key), "true or false")
        _check(_is_num(self.sigma) and 0 < self.sigma < math.inf, "sigma", self.sigma, "a positive number")
        n = self.candidate_frames
        _check(_is_num(n) and 0 < n < math.inf, "candidate_frames", n,
               "a fraction of algo.frames in (0, 1] or frames > 1")  # fmt: skip
        for key in ("window", "time_fraction"):
            v = getattr(self, key)
            _check(_is_num(v) and 0 < v <= 1, key, v, "a fraction in (0, 1]")
        _check(self.select in SELECT, "select", self.select, f"one of {list(SELECT)}")
        _check(self.original or self.bias or self.features != [], "features", self.features,
               "at least one component (features, bias or original)")  # fmt: skip


def _check(ok: bool, key: str, value: Any, must: str) -> None:
    check_value(ok, f"baselines.eorp.{key}", value, must)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


class _Fitness(base.Fitness):
    weights = (1.0, -1.0)  # maximise behaviour, minimise learning time


class _Candidate(list):
    """A weight vector with its DEAP fitness (module level: picklable, no ``creator`` globals)."""

    def __init__(self, values=()):
        super().__init__(float(v) for v in values)
        self.fitness = _Fitness()


@dataclass
class RewardSpace:
    """The weighted-sum rewards EORP searches: ``w . (scale * components)``.

    Attributes:
        task: the task (feature types).
        names: component names: features, ``(bias)`` and ``(original)``.
        scales: each component's factor (1 for ``(original)``).
    """

    task: Task
    names: list[str]
    scales: list[float]

    def initial(self) -> np.ndarray:
        """The search's initial mean: the original reward when it is a component, else zeros."""
        return np.array([1.0 if n == ORIGINAL else 0.0 for n in self.names])

    def split(self, weights) -> tuple[float | None, RewardProgram | None]:
        """(weight of the original reward or None, the program of the other components or None)."""
        w_orig, terms = None, []
        for name, scale, w in zip(self.names, self.scales, weights, strict=True):
            c = _const(w * scale)
            if name == ORIGINAL:
                w_orig = float(w)
            elif float(c) == 0.0:
                continue  # a zero term only lengthens the program
            elif name == BIAS:
                terms.append(c)
            elif self.task.features[name] is bool:
                terms.append(f"if_float({name}, {c}, 0.0)")
            else:
                terms.append(f"mul({c}, {name})")
        if not terms and w_orig is None:
            terms = ["0.0"]
        program = RewardProgram.from_string(_balanced_sum(terms), self.task.features) if terms else None
        return w_orig, program

    def describe(self, weights) -> dict[str, Any]:
        w_orig, program = self.split(weights)
        return {
            "weights": {n: float(w) for n, w in zip(self.names, weights, strict=True)},
            "original_weight": w_orig,
            "expression": str(program) if program is not None else None,
        }


def _const(x: float) -> str:
    return repr(float(f"{x:.6g}"))  # short, parseable (``1e-05`` included)


def _balanced_sum(terms: list[str]) -> str:
    """``add`` of the terms as a balanced tree: height log2(n), not n."""
    while len(terms) > 1:
        terms = [f"add({a}, {b})" for a, b in zip(terms[::2], terms[1::2], strict=False)] + (
            [terms[-1]] if len(terms) % 2 else []
        )
    return terms[0]


class StepReward:
    """The learned reward ``w_orig * original_reward + program(features)`` of a step or batch TensorDict."""

    def __init__(self, w_orig: float, program: RewardProgram | None):
        self.w_orig, self.program = w_orig, program

    def __getstate__(self) -> dict[str, Any]:  # a called RewardProgram holds its compiled kernel: send the text
        p = self.program
        return {"w_orig": self.w_orig, "program": None if p is None else (str(p), p.features)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        p = state["program"]
        self.__init__(state["w_orig"], None if p is None else RewardProgram.from_string(*p))

    def __call__(self, td: TensorDictBase) -> torch.Tensor:
        nxt = td.get("next")
        r = self.w_orig * nxt.get("original_reward").squeeze(-1)
        if self.program is not None:
            feats = nxt.get("features")
            values = {k: feats.get(k) for k in self.program.used_features}
            r = r + self.program(values, batch_shape=nxt.batch_size).to(r.device)
        return r


def _space(task: Task, algo: PPOConfig, seed: int, cfg: Config) -> tuple[RewardSpace, int, float]:
    """The components and their scales; returns (space, frames used, the original reward's RMS)."""
    names = list(task.features) if cfg.features is None else cfg.features
    unknown = [n for n in names if n not in task.features]
    _check(not unknown, "features", cfg.features, f"names among {sorted(task.features)} (unknown: {unknown})")
    names = names + [BIAS] * cfg.bias
    tail = [ORIGINAL] * cfg.original  # the original reward keeps its own scale
    if not cfg.normalize:
        return RewardSpace(task, names + tail, [1.0] * len(names + tail)), 0, 1.0
    env = make_env(task, "original", num_envs=algo.num_envs, seed=seed, keep_features=True)
    torch.manual_seed(seed)  # the random actions
    steps = math.ceil(cfg.scale_frames / algo.num_envs)
    with torch.no_grad():
        td = env.rollout(steps, break_when_any_done=False)
    env.close()
    nxt = td.get("next")

    def rms(x: torch.Tensor) -> float:
        return float(x.to(torch.float64).pow(2).mean().sqrt())

    ref = rms(nxt.get("original_reward")) or 1.0
    feats = nxt.get("features")
    scales = [ref / (rms(feats.get(n)) or ref) if n != BIAS else ref for n in names]  # all-zero feature: 1
    return RewardSpace(task, names + tail, scales + [1.0] * len(tail)), td.numel(), ref


def _learner(task: Task, space: RewardSpace, weights, algo: PPOConfig, seed: int) -> tuple[PPOLearner, list]:
    """A PPO learner on the weighted reward; also returns a 1-slot box the hook fills with the running
    original returns of the last batch (a candidate's behaviour when no episode ends)."""
    w_orig, program = space.split(weights)
    if w_orig is None:
        learner = PPOLearner(task, RewardSpec("program", program), algo, seed)
        reward = None
    else:
        learner = PPOLearner(task, "original", algo, seed, keep_features=program is not None)
        reward = StepReward(w_orig, program)
    last: list = [None]

    def hook(batch: TensorDictBase) -> None:
        last[0] = batch.get(("next", "episode_original_return"))[..., -1, :].mean().item()  # last step
        if reward is not None:
            batch.set(("next", "reward"), reward(batch).unsqueeze(-1).to(torch.float32))

    learner.reward_hook = hook
    return learner, last


def objectives(frames, returns, total: int, cfg: Config) -> tuple[float, float]:
    """(behaviour, learning time) of one candidate run from its episodes' end frames and original returns.

    Behaviour is the mean return over the last ``cfg.window`` of the frames; learning time is the
    fraction of ``total`` frames before the ``cfg.smooth``-episode moving average first reaches
    ``start + cfg.time_fraction * (behaviour - start)`` (``start``: the first ``window``), and 1 when
    the run does not improve (it never learnt) or never gets there.
    """
    f, v = np.asarray(frames, dtype=np.float64), np.asarray(returns, dtype=np.float64)
    behaviour = final_performance(f, v, cfg.window)
    start = float(v[f <= f[0] + cfg.window * (f[-1] - f[0])].mean())
    if not behaviour > start:
        return behaviour, 1.0
    reached = frames_to_threshold(
        frames, moving_average(returns, cfg.smooth), cfg.time_fraction, final=behaviour, start=start
    )
    return behaviour, min(reached / total, 1.0)


WORST_BEHAVIOUR = -1e9


def _evaluate(task: Task, space: RewardSpace, weights, algo: PPOConfig, seed: int, cfg: Config) -> dict[str, Any]:
    learner, last = _learner(task, space, weights, algo, seed)
    ends: list[int] = []  # frame count at the end of each finished episode (batch resolution)
    try:
        while not learner.done:
            before = len(learner.result.train_original_returns)
            learner.run(algo.frames_per_batch)
            ends += [learner.result.frames] * (len(learner.result.train_original_returns) - before)
    finally:
        learner.close()
    returns, total = learner.result.train_original_returns, learner.result.frames
    if not all(math.isfinite(r) for r in returns):  # a diverged candidate scores the worst, the search goes on
        behaviour, time = WORST_BEHAVIOUR, 1.0
    elif returns:
        behaviour, time = objectives(ends, returns, total, cfg)
    else:  # no episode ended: the running returns of the last batch, never learnt
        behaviour, time = float(last[0]), 1.0
    return {"behaviour": float(behaviour), "learning_time": float(time), "frames": total, "episodes": len(returns)}


def _front(archive: list[_Candidate]) -> list[_Candidate]:
    return tools.sortNondominated(archive, len(archive), first_front_only=True)[0]


def choose(front: list[_Candidate], rule: str) -> _Candidate:
    """The Pareto-front member that trains the final policy (see :attr:`Config.select`)."""
    if rule == "behaviour":
        return max(front, key=lambda c: (c.fitness.values[0], -c.fitness.values[1]))
    if rule == "time":
        return min(front, key=lambda c: (c.fitness.values[1], -c.fitness.values[0]))
    f = np.array([c.fitness.values for c in front])
    span = np.where(np.ptp(f, axis=0) > 0, np.ptp(f, axis=0), 1.0)
    gap = np.stack([(f[:, 0].max() - f[:, 0]) / span[0], (f[:, 1] - f[:, 1].min()) / span[1]], axis=1)
    return front[int(np.argmin(np.hypot(gap[:, 0], gap[:, 1])))]


def train(task: Task, algo: PPOConfig, seed: int, cfg: Config) -> BaselineResult:
    """Search the reward weights with MO-CMA-ES, then train the final policy on the chosen ones.

    Args:
        task: the task.
        algo: PPO settings of the final policy (``algo.frames``); candidates use them with ``candidate_frames``.
        seed: seeds the search, every candidate and the final policy.
        cfg: EORP settings.

    Returns:
        The final policy's training, its reward (a program, or a ``step_reward`` with ``original``),
        all frames used, and in ``info`` the Pareto front, the choice and every candidate's objectives.

    Raises:
        ValueError: unknown features, or ``candidate_frames`` above ``algo.frames``.
    """
    n = cfg.candidate_frames
    cand_frames = round(n * algo.frames) if n <= 1 else round(n)
    _check(cand_frames <= algo.frames, "candidate_frames", cfg.candidate_frames, f"at most algo.frames={algo.frames}")
    cand_algo = dataclasses.replace(algo, frames=max(cand_frames, 1), eval_episodes=0)
    space, frames_used, ref = _space(task, algo, seed, cfg)
    # DEAP's cma samples from numpy's global RNG, which every PPO run reseeds: draw each generation's seed here
    rng = np.random.default_rng(seed)
    archive: list[_Candidate] = []
    history: list[dict[str, Any]] = []

    def evaluate_all(cands: list[_Candidate], generation: int) -> None:
        nonlocal frames_used
        for c in cands:
            out = _evaluate(task, space, c, cand_algo, seed, cfg)
            c.fitness.values = (out["behaviour"], out["learning_time"])
            frames_used += out["frames"]
            archive.append(c)
            history.append({"generation": generation, **out, "weights": list(c)})
        best = max(c.fitness.values[0] for c in cands)
        log.info("eorp generation %d: best behaviour %.4g, front %d", generation, best, len(_front(archive)))

    np.random.seed(int(rng.integers(2**32)))
    mean = space.initial()  # a parent itself only if it is the original reward (all zeros is no reward)
    first = [_Candidate(mean)] if cfg.original else []
    parents = first + [
        _Candidate(mean + cfg.sigma * np.random.standard_normal(mean.size)) for _ in range(cfg.population - len(first))
    ]
    evaluate_all(parents, 0)
    strategy = cma.StrategyMultiObjective(parents, sigma=cfg.sigma, mu=cfg.population, lambda_=cfg.offspring)
    for g in range(1, cfg.generations + 1):
        np.random.seed(int(rng.integers(2**32)))
        offspring = strategy.generate(_Candidate)
        evaluate_all(offspring, g)
        strategy.update(offspring)

    front = _front(archive)
    chosen = choose(front, cfg.select)
    w_orig, program = space.split(chosen)
    learner, _ = _learner(task, space, chosen, algo, seed)
    try:
        trained = learner.run()
    finally:
        learner.close()
    frames_used += trained.frames

    def entry(c: _Candidate) -> dict[str, Any]:
        return {**space.describe(c), "behaviour": c.fitness.values[0], "learning_time": c.fitness.values[1]}

    info = {
        "components": space.names,
        "scales": space.scales,
        "original_reward_rms": ref,
        "candidate_frames": cand_algo.frames,
        "candidates": len(archive),
        "pareto_front": sorted((entry(c) for c in front), key=lambda e: -e["behaviour"]),
        "chosen": entry(chosen),
        "select": cfg.select,
        "history": history,
    }
    if w_orig is None:  # the training's program is compiled; a fresh copy for the result
        program = RewardProgram.from_string(str(program), task.features)
        return BaselineResult(trained, RewardSpec("program", program), None, frames_used, info)
    return BaselineResult(trained, "original", StepReward(w_orig, program), frames_used, info)

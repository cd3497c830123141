"""An independent learner for the DQN cross-check: stable-baselines3's DQN on rewards through the gymnasium wrapper.

Each (reward, seed) trains SB3's ``DQN`` on the task's gymnasium env wrapped by
:class:`~revolverl.envs.EvolvedRewardWrapper` (``original``: the same wrapper, trained on the
env's own reward it reports), then runs ``eval_episodes`` greedy episodes on env seeds
:func:`~revolverl.evaluation.seeds.post_seed`. The records are RevolveRL's :class:`RunRecord` in
a ``runs.jsonl`` journal and a ``config.yaml``, the format of a compare folder, so the results
book summarises both learners by one code path.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from omegaconf import OmegaConf

from revolverl import tasks
from revolverl.analysis.stats import PERMUTATIONS
from revolverl.envs.wrapper import EvolvedRewardWrapper
from revolverl.evaluation import EvalResult, EvalSpec, Evaluator, RunRecord, comparison_seeds
from revolverl.evaluation.seeds import post_seed
from revolverl.gp.program import RewardProgram
from revolverl.rl.curves import THRESHOLD
from revolverl.runtime.backends import Backend
from revolverl.runtime.files import atomic_write_text

# SB3's DQN defaults, but lr 1e-4, target update 10k steps, exploration fraction 0.1 (the cross-algorithm check)
SB3_DQN = {"learning_rate": 1e-4, "target_update_interval": 10_000, "exploration_fraction": 0.1}


class _Original(gym.Wrapper):
    """Train on the env's own reward (the wrapper's ``original_reward``), keeping its ``episode_fitness``."""

    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        return obs, info["original_reward"], terminated, truncated, info


def make_env(task_name: str, reward: str) -> gym.Env:
    """The task's gymnasium env with ``reward`` (``original`` or ``expr:<prefix expression>``).

    Examples:
        >>> env = make_env("taxi", "expr:-1.0")
        >>> _ = env.reset(seed=0)
        >>> env.step(0)[1]
        -1.0
    """
    task = tasks.get(task_name)
    if reward == "original":
        return _Original(
            EvolvedRewardWrapper(task.make_gym_env(), RewardProgram.from_string("0.0", task.features), task)
        )
    if not reward.startswith("expr:"):
        raise ValueError(f"sb3_dqn reward {reward!r}: accepted are original and expr:<prefix expression>")
    program = RewardProgram.from_string(reward[len("expr:") :], task.features)
    return EvolvedRewardWrapper(task.make_gym_env(), program, task)


def _episode(env: gym.Env, model: Any, seed: int) -> tuple[float, float, float]:
    obs, _ = env.reset(seed=seed)
    ret = orig = 0.0
    while True:
        action, _ = model.predict(obs, deterministic=True)
        obs, r, terminated, truncated, info = env.step(int(action))
        ret, orig = ret + float(r), orig + float(info["original_reward"])
        if terminated or truncated:
            return float(info["episode_fitness"]), ret, orig


def train_one(
    task_name: str,
    reward: str,
    seed: int,
    frames: int,
    eval_episodes: int,
    settings: dict[str, Any],
    threads: int = 1,
) -> RunRecord:
    """One SB3 DQN training and its evaluation, as a :class:`RunRecord`.

    ``threads`` is torch's thread count: one, as every RevolveRL training job has. SB3's 64x64
    MLP on batches of 32 gains nothing from more, and two threads on a busy 2-core machine made
    each gradient step about 4x slower on 10k Taxi frames.
    """
    from stable_baselines3 import DQN
    from stable_baselines3.common.callbacks import BaseCallback

    start = time.time()
    torch.set_num_threads(threads)
    env = make_env(task_name, reward)
    env.reset(seed=seed)
    episodes: list[tuple[int, float, float, float]] = []
    acc = {"ret": 0.0, "orig": 0.0}

    class Record(BaseCallback):
        def _on_step(self) -> bool:
            info, r = self.locals["infos"][0], float(self.locals["rewards"][0])
            acc["ret"] += r
            acc["orig"] += float(info.get("original_reward", r))
            if self.locals["dones"][0]:
                episodes.append((self.num_timesteps, float(info["episode_fitness"]), acc["orig"], acc["ret"]))
                acc["ret"] = acc["orig"] = 0.0
            return True

    model = DQN("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **{**SB3_DQN, **settings})
    model.learn(total_timesteps=frames, callback=Record())
    evals = [_episode(env, model, post_seed(seed) + j) for j in range(eval_episodes)]
    train = [e[1] for e in episodes]
    f_train = float(np.mean(train)) if train else math.nan
    f_post = float(np.mean([e[0] for e in evals]))
    return RunRecord(
        seed=seed,
        reward=reward,
        F_train=f_train,
        F_post=f_post,
        F_total=f_train + f_post,
        train_episodes=len(train),
        post_episodes=len(evals),
        original_return_post=float(np.mean([e[2] for e in evals])),
        program_return_post=float(np.mean([e[1] for e in evals])),
        frames=frames,
        search_frames=frames,
        wall_time=time.time() - start,
        train_fitness=train,
        curve=[[float(f), m, o, r] for f, m, o, r in episodes],
        episodes={
            "fitness": [e[0] for e in evals],
            "return": [e[1] for e in evals],
            "original_return": [e[2] for e in evals],
        },
    )


def sb3_compare(config: dict[str, Any], out: str | Path, progress: bool = True) -> list[RunRecord]:
    """Train every (reward, seed) with SB3's DQN into the compare-format folder ``out``; resumable.

    Args:
        config: ``env`` (``{"name": ...}``), ``rewards``, ``seeds``, ``seed``, ``frames``,
            ``eval_episodes``, ``threshold``, ``permutations``, ``settings`` (SB3 ``DQN`` keyword
            arguments over :data:`SB3_DQN`), ``threads`` (torch's per training, default 1) and
            ``workers`` (trainings side by side, in processes; default: one per core; 1: in this process).
        out: the folder (``runs.jsonl``, ``config.yaml``).
        progress: print one line per finished training.

    Returns:
        Every training's record.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = comparison_seeds(int(config.get("seed", 0)), int(config["seeds"]))
    settings = dict(config.get("settings") or {})
    for key in ("threads", "workers"):
        if key in settings:
            raise ValueError(f"sb3_dqn settings: {key!r} is not a DQN argument; set the config's {key} key")
    workers = config.get("workers")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ValueError(f"sb3_dqn workers={workers!r} is invalid: must be an integer >= 1 (or null: one per core)")
    saved = {
        "env": dict(config["env"]),
        "rewards": list(config["rewards"]),
        "seeds": int(config["seeds"]),
        "seed": int(config.get("seed", 0)),
        "eval_episodes": int(config["eval_episodes"]),
        "threshold": float(config.get("threshold", THRESHOLD)),
        "permutations": int(config.get("permutations", PERMUTATIONS)),
        "algo": {
            "name": "sb3_dqn",
            "frames": int(config["frames"]),
            "threads": int(config.get("threads", 1)),
            **SB3_DQN,
            **settings,
        },
    }
    # the one journal and resume of the project: the evaluator's, with this module's job in place of PPO's;
    # it refuses a folder trained with other settings (torch's threads may differ), before anything is written
    spec = EvalSpec(task=saved["env"]["name"], task_options={}, algo=saved["algo"], seeds=seeds,
                    eval_episodes=saved["eval_episodes"], detail=True)  # fmt: skip
    backend = "serial" if workers == 1 else Backend("processes", workers)
    evaluator = Evaluator(spec, backend, journal=out / "runs.jsonl", run_fn=_run)
    atomic_write_text(out / "config.yaml", OmegaConf.to_yaml(OmegaConf.create(saved)))

    def report(result: EvalResult) -> None:
        if progress:
            print(f"sb3_dqn {result.key} seed {result.seed}: F_post {result.fitness:.4g} ({result.wall_time:.0f} s)",
                  flush=True)  # fmt: skip

    try:
        results = evaluator.runs(saved["rewards"], seeds, detail=True, on_result=report)
    finally:
        evaluator.close()
    return [r.seeds[0] for r in results]


def _run(spec: EvalSpec, reward: str, seed: int) -> EvalResult:
    """The evaluator's single-seed job: :func:`train_one` with the settings ``spec.algo`` holds."""
    settings = {k: v for k, v in spec.algo.items() if k not in ("name", "frames", "threads")}  # SB3_DQN and more
    threads = int(spec.algo.get("threads", 1))
    run = train_one(spec.task, reward, seed, spec.algo["frames"], spec.eval_episodes, settings, threads)
    return EvalResult(reward, reward, run.F_post, seeds=[run], frames=run.frames, wall_time=run.wall_time, seed=seed)

"""``revolverl.train``: one training of one reward on one seed, scored, with its policy and curve."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from revolverl.api.config import TrainConfig, load
from revolverl.api.runs import make_task, save_config
from revolverl.envs import parse_reward
from revolverl.evaluation import RunRecord, run_seed
from revolverl.rl import TrainResult, algo_dict
from revolverl.runtime import write_csv, write_json

CURVE_HEADER = ["frames", "mean_fitness", "mean_original_return", "mean_program_return"]


@dataclass
class TrainOutcome:
    """What one training gives back.

    Attributes:
        record: its score (F_train, F_post, F_total, episodes, frames, ...).
        trained: the learner's outcome (``model``: the trained policy; ``curve``).
        run_dir: where ``metrics.json``, ``learning_curve.csv`` and ``policy.pt`` went (None: not written).
    """

    record: RunRecord
    trained: TrainResult = field(repr=False)
    run_dir: Path | None = None

    def metrics(self, env: str) -> dict[str, Any]:
        """``metrics.json``'s content."""
        r = self.record
        return {"env": env, "reward": r.reward, "seed": r.seed, "F_train": r.F_train, "F_post": r.F_post,
                "F_total": r.F_total, "original_return": r.original_return_post,
                "original_return_train": r.original_return_train, "program_return_post": r.program_return_post,
                "episodes": r.train_episodes, "eval_episodes": r.post_episodes, "post_fitness": r.post_fitness,
                "frames": r.frames, "wall_time": r.wall_time}  # fmt: skip


def train(
    config: TrainConfig | Mapping[str, Any] | None = None, out: str | Path | None = None, progress: bool = True
) -> TrainOutcome:
    """Train one reward on one seed (see :func:`revolverl.train`)."""
    import torch

    cfg = load(TrainConfig, config)
    task = make_task(cfg.env, cfg.algo)
    reward = parse_reward(cfg.reward, task)
    with tqdm(total=cfg.algo.frames, desc=f"{task.name} / {reward}", unit="frame", mininterval=5,
              disable=not progress) as bar:  # fmt: skip

        def step(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)

        record, trained = run_seed(task, reward, cfg.algo, cfg.seed, progress=step)
    outcome = TrainOutcome(record, trained, None if out is None else Path(out))
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "metrics.json", outcome.metrics(task.name) | {"algo": algo_dict(cfg.algo)})
        write_csv(out / "learning_curve.csv", CURVE_HEADER, trained.curve)
        torch.save({"env": task.name, "reward": str(reward), "algo": algo_dict(cfg.algo),
                    "state_dict": trained.model.state_dict()}, out / "policy.pt")  # fmt: skip
        save_config(out, cfg)
    return outcome

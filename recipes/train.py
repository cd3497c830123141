"""Train a policy (PPO, or ``algo=dqn``) on one task with one reward and score it by the end goal.

    python recipes/train.py env=hopper reward=original
    python recipes/train.py env=taxi reward='expr:-1.0' experiment=quick
    python recipes/train.py env=hopper reward=file:outputs/.../best_reward.json seed=3

Writes to the Hydra run directory: ``metrics.json`` (F_train, F_post, F_total,
original return, episodes, frames, wall time), ``learning_curve.csv`` and
``policy.pt`` (the trained model's ``state_dict``, with env, reward and algo).
"""

from __future__ import annotations

from pathlib import Path

import hydra
import torch
from _common import make_algo, make_task, run_cleanly, write_curve, write_json
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from revolverl.envs import parse_reward
from revolverl.fitness import run_seed
from revolverl.rl import algo_dict


def train_main(cfg: DictConfig) -> dict:
    # ----- config -> typed objects -----
    task = make_task(cfg)
    algo = make_algo(cfg, task)
    reward = parse_reward(str(cfg.reward), task)
    out = Path(HydraConfig.get().runtime.output_dir)

    # ----- train and evaluate -----
    with tqdm(total=algo.frames, desc=f"{task.name} / {reward}", unit="frame", mininterval=5) as bar:

        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)

        result, trained = run_seed(task, reward, algo, int(cfg.seed), progress=progress)

    # ----- outputs -----
    metrics = {
        "env": task.name,
        "reward": str(reward),
        "seed": int(cfg.seed),
        "F_train": result.F_train,
        "F_post": result.F_post,
        "F_total": result.F_total,
        "original_return": result.original_return_post,
        "original_return_train": result.original_return_train,
        "program_return_post": result.program_return_post,
        "episodes": result.train_episodes,
        "eval_episodes": result.post_episodes,
        "post_fitness": result.post_fitness,
        "frames": result.frames,
        "wall_time": result.wall_time,
        "algo": algo_dict(algo),
    }
    write_json(out / "metrics.json", metrics)
    write_curve(out / "learning_curve.csv", trained.curve)
    model = trained.model
    torch.save(
        {"env": task.name, "reward": str(reward), "algo": algo_dict(algo), "state_dict": model.state_dict()},
        out / "policy.pt",
    )
    OmegaConf.save(cfg, out / "config.yaml", resolve=True)
    print(
        f"{task.name} / {reward}: F_train={result.F_train:.4g} F_post={result.F_post:.4g} "
        f"F_total={result.F_total:.4g} original return={result.original_return_post:.4g} "
        f"({result.frames} frames, {result.wall_time:.0f} s) -> {out}"
    )
    return metrics


@hydra.main(version_base=None, config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> None:
    run_cleanly(lambda: train_main(cfg))


if __name__ == "__main__":
    main()

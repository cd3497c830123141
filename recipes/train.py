"""Train a policy (PPO, or ``algo=dqn``) on one task with one reward and score it by the end goal.

    python recipes/train.py env=hopper reward=original
    python recipes/train.py env=taxi reward='expr:-1.0' experiment=quick
    python recipes/train.py env=hopper reward=file:outputs/.../best_reward.json seed=3

Writes to the Hydra run directory: ``metrics.json`` (F_train, F_post, F_total,
original return, episodes, frames, wall time), ``learning_curve.csv`` and
``policy.pt`` (the trained model's ``state_dict``, with env, reward and algo).
The same run in Python: ``revolverl.train(config, out=...)``.
"""

import hydra
from _common import output_dir, run_cleanly
from omegaconf import DictConfig

import revolverl


@hydra.main(version_base=None, config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> None:
    out = output_dir()
    r = run_cleanly(lambda: revolverl.train(cfg, out=out)).record
    print(f"{cfg.env.name} / {r.reward}: F_train={r.F_train:.4g} F_post={r.F_post:.4g} F_total={r.F_total:.4g} "
          f"original return={r.original_return_post:.4g} ({r.frames} frames, {r.wall_time:.0f} s)")  # fmt: skip
    print(f"-> {out}")


if __name__ == "__main__":
    main()

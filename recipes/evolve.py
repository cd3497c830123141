"""Evolve reward programs for a task by genetic programming, scored by the end goal.

    python recipes/evolve.py env=taxi experiment=quick
    python recipes/evolve.py env=ant gp.pop=50
    python recipes/evolve.py -m env=taxi,blackjack seed=0,1
    python recipes/evolve.py env=taxi resume=outputs/evolve/taxi/<run>

Writes to the run directory: ``evaluations.jsonl`` (every training result, as
it finishes), ``checkpoint.json`` (after every generation), ``logbook.csv``,
``best_reward.json``, ``hall_of_fame.json`` and ``summary.md``. With
``compare_original=true`` (set by ``experiment=quick``) the task's original reward
then trains with the same settings and seeds, and ``summary.md`` and
``original_reward.json`` put its fitness beside the best program's.
The same run in Python: ``revolverl.evolve(config, out=...)``.
"""

import hydra
from _common import output_dir, run_cleanly
from omegaconf import DictConfig

import revolverl


@hydra.main(version_base=None, config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    result = run_cleanly(lambda: revolverl.evolve(cfg, out=output_dir()))
    print("\n".join(result.lines(cfg.env.name)))


if __name__ == "__main__":
    main()

"""Compare rewards on one task: every reward trains on the same seeds, then the paper's statistics.

    python recipes/compare.py env=taxi "rewards=[original,'expr:-1.0']" seeds=10
    python recipes/compare.py env=hopper "rewards=[original,no_penalty,file:outputs/.../best_reward.json]"
    python recipes/compare.py env=taxi algo=dqn "rewards=[original,'expr:-1.0']"
    python recipes/compare.py env=hopper "rewards=[original,lisr,eorp,relara,rosa,file:<run>/best_reward.json]"

The training seeds are ``1000 seed + 500 + i`` (revolverl.evaluation.comparison_seeds): never
those an evolve run selected its programs on. Writes to the run directory: ``runs.jsonl``
(every training as it finishes, in the journal format of evolve: curve, evaluation episodes,
error; a ``resume=`` retrains nothing it holds), ``comparison.json`` (per-reward statistics),
``comparison.md`` (the tables, the TAC also in the layout of the paper's Table II) and the
plots ``learning_curves.png``, ``tac.png`` and, for tasks whose original reward has penalty
terms, ``control_cost.png``. The same run in Python: ``revolverl.compare(config, out=...)``.
"""

import hydra
from _common import output_dir, run_cleanly
from omegaconf import DictConfig

import revolverl


@hydra.main(version_base=None, config_path="../conf", config_name="compare")
def main(cfg: DictConfig) -> None:
    result = run_cleanly(lambda: revolverl.compare(cfg, out=output_dir()))
    print(result.markdown)
    print(f"-> {result.run_dir}")


if __name__ == "__main__":
    main()

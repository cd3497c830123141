"""One result of the results book: its evolves, comparisons and ablation, then its tables and figures.

    python recipes/reproduce.py result=taxi
    python recipes/reproduce.py result=blackjack out=/tmp/bj work=/tmp/bj-work \
        "extra.evolve=['gp.pop=4','gp.generations=1','algo.frames=4096']" "extra.compare=['seeds=2']"

``conf/result/<name>.yaml`` lists the stages as overrides of ``recipes/evolve.py`` and
``recipes/compare.py`` (``compare``, ``dqn``, ``sb3_dqn``: PPO, our DQN, SB3's DQN);
``revolverl.api.reproduce.plan`` checks the result against its schema and composes each stage like
those recipes' configs, ``revolverl.api.reproduce.reproduce`` runs them in ``work`` (resumable), and
their small text files go to ``out`` (default ``docs/results/<name>/``) with ``tables.md``,
``tables.json`` and the PNGs.
"""

import hydra
from _common import run_cleanly
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from revolverl.api.reproduce import plan, reproduce


@hydra.main(version_base=None, config_path="../conf", config_name="reproduce")
def main(cfg: DictConfig) -> None:
    command = " ".join(["python recipes/reproduce.py", *HydraConfig.get().overrides.task])
    paths = run_cleanly(lambda: reproduce(plan(cfg, command), progress=bool(cfg.progress)))
    print("\n".join(f"-> {p}" for p in paths))


if __name__ == "__main__":
    main()

"""Report on an evolve run: fitness and program size per generation, the best programs as formulas.

    python recipes/report.py run=outputs/evolve/taxi/<run>
    python recipes/report.py "compare=[outputs/compare/hopper/<run>,outputs/compare/taxi/<run>]" out=docs

The second form writes ``table2.md``: the TAC of every method on every environment
of those compare runs, in the layout of the paper's Table II.

Reads only the files the run wrote (``logbook.csv``, ``hall_of_fame.json``,
``evaluations.jsonl``, ``config.yaml``) and writes ``report.md``,
``fitness_per_generation.png`` and ``tree_size_per_generation.png`` into the run
directory (or ``out=``). In Python: ``revolverl.analysis.evolve_report``, ``table2_report``.
"""

import hydra
from _common import run_cleanly
from omegaconf import DictConfig

from revolverl.analysis.report import evolve_report, table2_report
from revolverl.api.result_config import ReportConfig
from revolverl.runtime.config import structured


def report(config: DictConfig) -> str:
    cfg = structured(ReportConfig, config, "")
    if cfg.compare:
        return f"table -> {table2_report(list(cfg.compare), cfg.out)}"
    if cfg.run is None:
        raise ValueError("run= is required: the evolve run directory, e.g. run=outputs/evolve/taxi/<date>")
    return f"report -> {evolve_report(cfg.run, cfg.out, cfg.top)}"


@hydra.main(version_base=None, config_path="../conf", config_name="report")
def main(cfg: DictConfig) -> None:
    print(run_cleanly(lambda: report(cfg)))


if __name__ == "__main__":
    main()

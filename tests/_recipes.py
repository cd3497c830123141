"""The recipes' configs in this process: Hydra's compose API over ``conf/``, as each recipe composes it."""

import sys
from pathlib import Path

from hydra import compose, initialize_config_dir

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "recipes"))
from _common import run_cleanly  # noqa: E402  (stores the groups' defaults in Hydra's config store)

CONFIGS = {"evolve": "config", "train": "train", "compare": "compare", "report": "report"}

__all__ = ["CONFIGS", "ROOT", "compose_config", "result_plan", "run_cleanly", "without_times"]


def compose_config(recipe: str, args: list[str]):
    """The config ``recipes/<recipe>.py`` would get for the command-line overrides ``args``."""
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        return compose(CONFIGS[recipe], overrides=list(args))


def result_plan(name: str, overrides: list[str] = ()):
    """What ``python recipes/reproduce.py result=<name> <overrides>`` would run (its ``ResultPlan``) and the
    composed config."""
    from revolverl.api.reproduce import plan

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        cfg = compose("reproduce", overrides=[f"result={name}", *overrides])
        return plan(cfg, " ".join(["python recipes/reproduce.py", f"result={name}", *overrides])), cfg


def without_times(record):
    """A journal record (nested dicts and lists) without its ``wall_time`` entries, for comparisons."""
    if isinstance(record, dict):
        return {k: without_times(v) for k, v in record.items() if k != "wall_time"}
    if isinstance(record, list):
        return [without_times(v) for v in record]
    return record

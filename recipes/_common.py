"""What the recipes share: the schemas' defaults in Hydra's config store, and one-line errors.

Hydra lives here and in ``conf/`` only. The defaults of every group are declared once, in its
dataclass (:mod:`revolverl.api.config`); :func:`store_defaults` puts them in Hydra's store as
``<group>/schema`` (``algo/ppo_schema``, ``algo/dqn_schema``), which ``conf/<group>/*.yaml``
extend, so Hydra knows every key (``algo.bogus=1`` is Hydra's error) while the types are checked
by the schemas (``gp.pop=abc`` is ours).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig

from revolverl.api.config import group_defaults


def store_defaults() -> None:
    """Register every group's defaults, from its dataclass, in Hydra's config store."""
    cs = ConfigStore.instance()
    for (group, name), node in group_defaults().items():
        cs.store(name=name, node=node, group=group)


def output_dir() -> Path:
    """The Hydra run directory of this job."""
    return Path(HydraConfig.get().runtime.output_dir)


def run_cleanly(fn: Callable[[], Any]) -> Any:
    """Call ``fn``; a ``ValueError`` (a bad config, input file or run directory) becomes one ``error:`` line, exit 2."""
    try:
        return fn()
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


def _recipes_on_path() -> None:
    """Put ``recipes/`` on the path of every process started from here: a launcher's jobs (submitit, locally or on
    SLURM, which exports the environment) unpickle the recipe's function, which imports this module."""
    here = str(Path(__file__).resolve().parent)
    paths = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    if here not in paths:
        os.environ["PYTHONPATH"] = os.pathsep.join([here, *paths])


_recipes_on_path()
store_defaults()

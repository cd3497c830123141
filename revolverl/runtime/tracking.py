"""Experiment tracking: wandb (offline unless configured online) beside plain files.

Every figure logged here is also in the run's plain files (``logbook.csv``,
``metrics.json``), so nothing depends on the service. ``mode="offline"`` (the
default) writes a wandb run under ``<run dir>/wandb`` that ``wandb sync`` can
upload later; ``online`` syncs as it goes; ``disabled`` does nothing. Nothing
is sent anywhere unless ``online`` is chosen.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

MODES = ("offline", "online", "disabled")


class Tracker:
    """A thin wrapper over a wandb run.

    Args:
        mode: ``offline``, ``online`` or ``disabled``.
        run_dir: where the wandb files go.
        config: the resolved run configuration.
        project, name, group, tags: wandb run metadata.
    """

    def __init__(
        self,
        mode: str,
        run_dir: Path,
        config: dict[str, Any],
        project: str = "revolverl",
        name: str | None = None,
        group: str | None = None,
        tags: list[str] | None = None,
    ):
        if mode not in MODES:
            raise ValueError(f"logger.mode={mode!r}; accepted: {list(MODES)}")
        self.mode = mode
        self.run = None
        if mode == "disabled":
            return
        import wandb

        os.environ.setdefault("WANDB_SILENT", "true")
        self.run = wandb.init(
            project=project,
            name=name,
            group=group,
            tags=tags,
            config=config,
            dir=str(run_dir),
            mode=mode,
            reinit="finish_previous",
        )

    def log(self, data: dict[str, Any], step: int | None = None) -> None:
        if self.run is not None:
            self.run.log(data, step=step)

    def summary(self, data: dict[str, Any]) -> None:
        if self.run is not None:
            self.run.summary.update(data)

    def finish(self) -> None:
        if self.run is not None:
            self.run.finish()
            self.run = None

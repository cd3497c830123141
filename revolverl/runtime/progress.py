"""Frames trained so far, reported by the workers and read by the run that waits on them.

A long run's single training can be millions of frames, so a count of finished trainings
alone would not move for hours. Each training loop calls :func:`report` after every batch it
trains (the population trainer after every step it collects); where a run has switched reporting
on in that process (:func:`activate`, which the evaluation jobs do with the run's progress
folder), the process's cumulative count goes to ``<folder>/<pid>.json``, at most every
:data:`EVERY` seconds and when the job ends (:func:`finish`). :class:`Watcher`, in the run's own
process, sums the folder's files and shows them as a progress bar in frames, with the rate.

Workers on other machines (a Ray cluster) write to their own disks: their frames are not seen.
"""

from __future__ import annotations

import contextlib
import json
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from revolverl.runtime.files import atomic_write_text

__all__ = ["EVERY", "Watcher", "activate", "callback", "finish", "flush", "read", "report"]

EVERY = 0.5  # seconds between two writes of a process's count

_state: dict[str, Any] = {"folder": None, "last": None, "frames": 0, "written": 0.0}


def activate(folder: str | os.PathLike | None) -> None:
    """Report this process's frames to ``folder`` (None: stop reporting). Counts go on across jobs of one folder."""
    if folder is not None and str(folder) != _state["last"]:
        Path(folder).mkdir(parents=True, exist_ok=True)
        _state["frames"], _state["last"] = 0, str(folder)  # another run's folder: this process starts at 0 for it
    _state["folder"] = None if folder is None else str(folder)


def report(frames: int) -> None:
    """Add ``frames`` trained (all learners of a batch together); write the count if it is time."""
    if _state["folder"] is None:
        return
    _state["frames"] += int(frames)
    if time.monotonic() - _state["written"] >= EVERY:
        flush()


def callback(start: int = 0) -> Callable[[int, int], None]:
    """A learner's ``progress(frames so far, total)`` callback that reports each call's new frames.

    Args:
        start: the frames the learner had trained before (a resumed one's), not reported again.
    """
    done = [start]

    def progress(frames: int, total: int) -> None:
        report(frames - done[0])
        done[0] = frames

    return progress


def flush() -> None:
    """Write this process's count now (a job's end)."""
    if _state["folder"] is None:
        return
    _state["written"] = time.monotonic()
    path = Path(_state["folder"]) / f"{os.getpid()}.json"
    with contextlib.suppress(OSError):  # a full or vanished disk must not fail a training
        atomic_write_text(path, json.dumps({"frames": _state["frames"]}))


def finish() -> None:
    """A job's end: write the count, then stop reporting until the next job activates it again."""
    flush()
    _state["folder"] = None


def read(folder: str | os.PathLike) -> int:
    """The frames all processes have reported to ``folder``.

    Examples:
        >>> import tempfile
        >>> folder = tempfile.mkdtemp()
        >>> activate(folder); report(2048); flush(); report(1024); flush(); activate(None)
        >>> read(folder)
        3072
    """
    total = 0
    for path in Path(folder).glob("*.json"):
        try:
            total += int(json.loads(path.read_text())["frames"])
        except (OSError, ValueError, KeyError, TypeError):  # a file being replaced: the next look sees it
            continue
    return total


class Watcher:
    """A thread that shows the frames reported to ``folder`` as a tqdm bar (frames, frames/s).

    Args:
        folder: the run's progress folder (emptied first: each call of a run counts from 0).
        total: the frames the run may train (the bar's end; None: no end).
        desc: the bar's label.
        disable: show nothing (the thread does not start).
    """

    def __init__(self, folder: Path, total: float | None = None, desc: str = "frames", disable: bool = False):
        from tqdm import tqdm

        self.folder, self.disable = Path(folder), disable
        self.folder.mkdir(parents=True, exist_ok=True)
        for old in self.folder.glob("*.json"):
            old.unlink(missing_ok=True)
        self.bar = tqdm(total=total, desc=desc, unit="frame", unit_scale=True, disable=disable, position=1,
                        leave=False, smoothing=0.1)  # fmt: skip
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        if not disable:
            self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(EVERY):
            self.update()

    def update(self) -> int:
        """Read the folder now; move the bar to its count."""
        frames = read(self.folder)
        if frames > self.bar.n:
            self.bar.update(frames - self.bar.n)
        return frames

    def close(self) -> None:
        """Stop the thread and close the bar."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5)
        self.bar.close()

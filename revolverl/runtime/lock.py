"""One writer per run directory: an OS file lock (``fcntl.flock``) held while a process writes it.

A second evolve or compare on the same directory (a ``resume=`` started twice, a requeued
cluster job while the old one still runs) would append to the same journal and checkpoint.
:class:`RunLock` makes it stop at once with :class:`RunDirBusy`. The kernel releases the
lock when its process ends, however it ends (SIGKILL included), so a stale lock never
blocks a resume; the pid in the lock file is only there for the message.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

LOCK_NAME = ".revolverl.lock"


class RunDirBusy(ValueError):
    """The run directory is locked by another live process."""


class RunLock:
    """An exclusive, non-blocking lock on ``<run_dir>/.revolverl.lock``; a context manager.

    Args:
        run_dir: the run directory (created if missing).

    Raises:
        RunDirBusy: on :meth:`acquire`, when another process holds the lock.

    Examples:
        >>> import tempfile
        >>> d = tempfile.mkdtemp()
        >>> with RunLock(d):
        ...     RunLock(d).acquire()
        Traceback (most recent call last):
        ...
        revolverl.runtime.lock.RunDirBusy: ...
        >>> with RunLock(d):  # released on exit
        ...     pass
    """

    def __init__(self, run_dir: str | os.PathLike):
        self.path = Path(run_dir) / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise RunDirBusy(
                f"run directory {str(self.path.parent)!r} is in use by another process (pid {holder}); "
                "wait for it to finish or stop it, then resume"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()

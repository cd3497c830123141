"""Worker processes of the ``processes`` backend die with the process that spawned them."""

from __future__ import annotations

import os
import sys

WORKER_ENV = "REVOLVERL_WORKER_OF"  # set by revolverl.runtime.backends for the worker processes it spawns


def die_with_parent() -> None:
    """In a worker, have the kernel kill this process when its parent dies (Linux); elsewhere nothing.

    A `processes` worker must not outlive the evolve process that spawned it. Spawned, it
    re-imports the main script (hydra, torch: seconds on a loaded machine) before its own
    watcher thread starts; so ``revolverl/__init__.py`` calls this on the first import of the
    package. Only a worker's own start-up environment has the variable.
    """
    parent = os.environ.pop(WORKER_ENV, None)  # popped: the worker's own children are not workers
    if parent is None or not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != int(parent):  # the parent died before the call
        os._exit(1)

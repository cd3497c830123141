"""RevolveRL: end-goal-driven reward discovery by genetic programming."""

import os as _os
import sys as _sys

__version__ = "0.1.0"

WORKER_ENV = "REVOLVERL_WORKER_OF"  # set by revolverl.runtime.backends for the worker processes it spawns


def _die_with_parent() -> None:
    # A `processes` worker must not outlive the evolve process that spawned it. Spawned, it
    # re-imports the main script (hydra, torch: seconds on a loaded machine) before its own
    # watcher thread starts; so, on Linux, have the kernel kill it when its parent dies, from the
    # first import of this package on. Only a worker's own start-up environment has the variable.
    parent = _os.environ.pop(WORKER_ENV, None)  # popped: the worker's own children are not workers
    if parent is None or not _sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if _os.getppid() != int(parent):  # the parent died before the call
        _os._exit(1)


_die_with_parent()

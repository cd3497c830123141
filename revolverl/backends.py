"""Where trainings run: this process (``serial``), a pool of worker processes (``processes``) or Ray (``ray``).

:class:`Backend` maps a picklable function over argument tuples and yields the
results in completion order, so callers can journal each one as soon as it is
known. Worker processes use one torch thread each (several trainings side by
side would oversubscribe the cores otherwise) and exit when the process that
started them dies.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

BACKENDS = ("serial", "processes", "ray")


def _exit_with_parent(parent: int) -> None:
    # a pool worker outlives a killed parent and would finish its training for nothing
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(threads: int, parent: int) -> None:
    import threading

    import torch

    torch.set_num_threads(threads)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _ray_call(fn: Callable[..., Any], args: tuple) -> Any:
    import torch

    torch.set_num_threads(1)
    return fn(*args)


class Backend:
    """Runs calls of a function on one of :data:`BACKENDS`.

    Args:
        kind: ``serial``, ``processes`` or ``ray``.
        workers: processes for ``processes``, CPUs of a local Ray (default: one per core).
        address: a Ray cluster to connect to (``ray`` only; None starts a local one).
    """

    def __init__(self, kind: str = "processes", workers: int | None = None, address: str | None = None):
        if kind not in BACKENDS:
            raise ValueError(f"unknown evaluator {kind!r}; accepted: {list(BACKENDS)}")
        if workers is not None and workers < 1:
            raise ValueError(f"evaluator.workers={workers!r} is invalid: must be >= 1 (or null: one per core)")
        self.kind, self.address = kind, address
        self.workers = workers or os.cpu_count() or 1
        self._pool: ProcessPoolExecutor | None = None
        self._owns_ray = False

    def map_unordered(self, fn: Callable[..., Any], calls: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        """``(i, fn(*calls[i]))`` for every call, in completion order (``fn`` must be picklable)."""
        if self.kind == "serial":
            for i, args in enumerate(calls):
                yield i, fn(*args)
        elif self.kind == "ray":
            yield from self._map_ray(fn, calls)
        else:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(
                    self.workers,
                    mp_context=mp.get_context("spawn"),
                    initializer=_worker_init,
                    initargs=(1, os.getpid()),
                )
            futures = {self._pool.submit(fn, *args): i for i, args in enumerate(calls)}
            for fut in as_completed(futures):
                yield futures[fut], fut.result()

    def _map_ray(self, fn: Callable[..., Any], calls: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        import ray

        if not ray.is_initialized():
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
            self._owns_ray = not self.address
        remote = ray.remote(num_cpus=1)(_ray_call)
        fn_ref = ray.put(fn)
        pending = {remote.remote(fn_ref, args): i for i, args in enumerate(calls)}
        while pending:
            (done,), _ = ray.wait(list(pending), num_returns=1)
            yield pending.pop(done), ray.get(done)

    def close(self) -> None:
        """Shut the worker pool (or the local Ray this backend started) down."""
        if self._owns_ray:
            import ray

            ray.shutdown()
            self._owns_ray = False
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None

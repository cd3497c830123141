"""Where trainings run: this process (``serial``), worker processes (``processes``) or Ray (``ray``).

:class:`Backend` maps a picklable function over argument tuples and yields the
results in completion order, so callers can journal each one as soon as it is
known. A call whose worker dies (killed, out of memory, a crash in native code)
or that runs past ``timeout`` seconds is retried ``retries`` times on a fresh
worker, then given back as a :class:`JobFailed`; the other calls go on. An
exception raised by the function itself is not retried (it would raise again)
and also comes back as a :class:`JobFailed`.

Worker processes use one torch thread each (several trainings side by side would
oversubscribe the cores otherwise) and exit when the process that started them dies.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Any

from revolverl.runtime.config import check_value
from revolverl.runtime.registry import Registry
from revolverl.runtime.workers import WORKER_ENV

_STARTED = "started"
TIMEOUT_EXIT = 124  # exit code of a Ray worker that stopped itself at the timeout
STARTUP_GRACE = 120.0  # seconds a fresh worker may take to import torch and pick its call up


@dataclass
class JobFailed:
    """A call that raised, or crashed or hung its worker on every attempt."""

    error: str
    attempts: int


def _exit_with_parent(parent: int) -> None:
    # a worker outlives a killed parent and would finish its training for nothing
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(threads: int, parent: int) -> None:
    import torch

    torch.set_num_threads(threads)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _call(fn: Callable[..., Any], args: tuple) -> Any:
    try:
        return fn(*args)
    except Exception as err:
        return JobFailed(f"{type(err).__name__}: {err}\n{traceback.format_exc(limit=5)}", 1)


def _worker_main(conn, parent: int) -> None:  # pragma: no cover - runs in the worker process
    _worker_init(1, parent)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        fn, args = msg
        conn.send(_STARTED)  # the timeout counts from here, not from the worker's start-up
        conn.send(_call(fn, args))


def _ray_call(fn: Callable[..., Any], args: tuple, timeout: float | None) -> Any:
    import torch

    torch.set_num_threads(1)
    done = threading.Event()
    if timeout is not None:  # timed from the call's real start in the worker, not from its submission
        threading.Thread(target=lambda: done.wait(timeout) or os._exit(TIMEOUT_EXIT), daemon=True).start()
    try:
        return _call(fn, args)
    finally:
        done.set()


class _Worker:
    """One long-lived worker process and its pipe."""

    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, os.getpid()), daemon=True)
        # in the worker's environment only: it asks the kernel to kill it with this process
        # (revolverl/__init__.py). The kernel does that when the starting *thread* ends, so only
        # workers started by the main thread ask.
        main = threading.current_thread() is threading.main_thread()
        if main:
            os.environ[WORKER_ENV] = str(os.getpid())
        try:
            self.process.start()
        finally:
            if main:
                os.environ.pop(WORKER_ENV, None)
        child.close()

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(5)
        self.conn.close()

    def stop(self) -> None:
        with contextlib.suppress(BrokenPipeError, OSError):
            self.conn.send(None)
        self.process.join(5)
        self.kill()


class Backend:
    """Runs calls of a function on one of :data:`BACKENDS`.

    Args:
        kind: ``serial``, ``processes`` or ``ray``.
        workers: processes for ``processes``, CPUs of a local Ray (default: one per core).
        address: a Ray cluster to connect to (``ray`` only; None starts a local one).
        retries: further attempts for a call whose worker died or that timed out.
        timeout: seconds one call may run (``processes`` and ``ray``; None: no limit).
    """

    def __init__(
        self,
        kind: str = "processes",
        workers: int | None = None,
        address: str | None = None,
        retries: int = 2,
        timeout: float | None = None,
    ):
        BACKENDS.get(kind)  # an unknown kind: one error listing the accepted ones
        check_value(workers is None or workers >= 1, "evaluator.workers", workers, ">= 1 (or null: one per core)")
        check_value(retries >= 0, "evaluator.retries", retries, ">= 0")
        check_value(timeout is None or timeout > 0, "evaluator.timeout", timeout, "> 0 seconds (or null: no limit)")
        self.kind, self.address, self.retries, self.timeout = kind, address, retries, timeout
        self.workers = workers or os.cpu_count() or 1
        self._idle: list[_Worker] = []
        self._owns_ray = False

    def map_unordered(self, fn: Callable[..., Any], calls: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        """``(i, fn(*calls[i]))`` for every call, in completion order; a :class:`JobFailed` for failed calls."""
        yield from BACKENDS.get(self.kind)(self, fn, calls)

    def _map_serial(self, fn: Callable[..., Any], calls: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        for i, args in enumerate(calls):
            yield i, _call(fn, args)

    def _retry_or_fail(self, queue: deque, i: int, attempts: int, reason: str) -> JobFailed | None:
        if attempts <= self.retries:
            queue.append((i, attempts))
            return None
        return JobFailed(f"{reason} (attempt {attempts} of {self.retries + 1})", attempts)

    def _map_processes(self, fn: Callable[..., Any], calls: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        ctx = mp.get_context("spawn")
        queue: deque[tuple[int, int]] = deque((i, 0) for i in range(len(calls)))  # (call, attempts so far)
        running: dict[_Worker, tuple[int, int, float]] = {}  # worker -> (call, attempts, start)
        try:
            while queue or running:
                while queue and len(running) < self.workers:
                    w = self._idle.pop() if self._idle else _Worker(ctx)
                    i, attempts = queue.popleft()
                    w.conn.send((fn, calls[i]))
                    # until the worker says it started, the clock runs from a start STARTUP_GRACE ahead
                    running[w] = (i, attempts + 1, time.monotonic() + STARTUP_GRACE)
                limit = None
                if self.timeout is not None:
                    limit = max(0.0, min(s for _, _, s in running.values()) + self.timeout - time.monotonic())
                wait([w.conn for w in running] + [w.process.sentinel for w in running], limit)
                for w, (i, attempts, start) in list(running.items()):
                    result, reason = None, None
                    try:
                        while result is None and w.conn.poll():
                            result = w.conn.recv()
                            if result == _STARTED:
                                result, start = None, time.monotonic()
                                running[w] = (i, attempts, start)
                    except (EOFError, OSError):
                        pass
                    if result is not None:
                        del running[w]
                        self._idle.append(w)
                        if isinstance(result, JobFailed):
                            result.attempts = attempts
                        yield i, result
                        continue
                    if not w.process.is_alive():
                        reason = f"worker died (exit code {w.process.exitcode})"
                    elif self.timeout is not None and time.monotonic() - start > self.timeout:
                        reason = f"timed out after {self.timeout:g} s"
                    if reason is None:
                        continue
                    del running[w]
                    w.kill()
                    failed = self._retry_or_fail(queue, i, attempts, reason)
                    if failed is not None:
                        yield i, failed
        finally:  # the caller stopped early (or failed): unfinished calls are not wanted
            for w in running:
                w.kill()

    def _map_ray(self, fn: Callable[..., Any], calls: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        import ray
        from ray.exceptions import RayError, RayTaskError

        if not ray.is_initialized():
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
            self._owns_ray = not self.address
        remote = ray.remote(num_cpus=1, max_retries=0)(_ray_call)  # retries are ours, as for processes
        fn_ref = ray.put(fn)
        capacity = self.workers if not self.address else max(1, int(ray.cluster_resources().get("CPU", 1)))
        queue: deque[tuple[int, int]] = deque((i, 0) for i in range(len(calls)))
        pending: dict[Any, tuple[int, int]] = {}
        try:
            while queue or pending:
                while queue and len(pending) < capacity:
                    i, attempts = queue.popleft()
                    pending[remote.remote(fn_ref, calls[i], self.timeout)] = (i, attempts + 1)
                (ref,), _ = ray.wait(list(pending), num_returns=1)
                i, attempts = pending.pop(ref)
                try:
                    result = ray.get(ref)
                except RayTaskError as err:  # our wrapper catches the function's errors: a Ray-side one
                    result = JobFailed(str(err), attempts)
                except RayError as err:  # the worker died, or stopped itself at the timeout
                    why = "worker died" + (f" or ran past the timeout of {self.timeout:g} s" if self.timeout else "")
                    result = self._retry_or_fail(queue, i, attempts, f"{why} ({type(err).__name__})")
                if result is not None:
                    yield i, result
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def close(self) -> None:
        """Stop the worker processes (or the local Ray this backend started)."""
        if self._owns_ray:
            import ray

            ray.shutdown()
            self._owns_ray = False
        while self._idle:
            self._idle.pop().stop()


BACKENDS: Registry[Callable[..., Iterator[tuple[int, Any]]]] = Registry("evaluator")  # kind -> Backend's map
BACKENDS.register("serial", Backend._map_serial)
BACKENDS.register("processes", Backend._map_processes)
BACKENDS.register("ray", Backend._map_ray)

"""Where a sweep's draws run: in-process, on a process pool, or on a Dask cluster.

Every choice is a :class:`concurrent.futures.Executor`, so a sweep submits
the same picklable tasks to each and results do not depend on which ran
them. Dask (``distributed``) is an optional extra: ``pip install ivsrc[sweep]``.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

from .._choices import EXECUTORS as EXECUTORS
from .._cores import default_workers
from ..errors import ParameterError

__all__ = ["SerialExecutor", "make_executor", "EXECUTORS", "QUIET_CLUSTER", "default_workers",
           "MAX_WORKERS"]

#: Most worker processes an executor may start (a pool's pipes and a cluster's ports).
MAX_WORKERS = 1024

#: Dask settings of a local cluster. What its idle machinery costs, a draw's worker loses.
#: Measured on 2 cores, an idle LocalCluster of 2 workers took 21 % of one core with Dask's
#: defaults (a stack sample every 10 ms in each worker, a 20 ms tick, memory and system
#: monitors several times a second), 3.5 % with these.
QUIET_CLUSTER = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "2s",
                 "distributed.worker.memory.monitor-interval": "2s"}


class SerialExecutor(Executor):
    """Runs each task at submission, in this process (the reference for the others)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        """Run ``fn(*args, **kwargs)`` now; its result or exception is in the future."""
        future: Future[Any] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # the future carries it, as a pool's would
            if isinstance(exc, KeyboardInterrupt):
                raise
            future.set_exception(exc)
        return future


def _quiet_worker() -> None:
    """Leave Ctrl-C to the parent: it stops the sweep; a worker would print a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def make_executor(kind: str, workers: int | None = None, dask: str = "local"
                  ) -> tuple[Executor, Callable[..., None]]:
    """An executor of ``kind`` and the function that shuts it (and any cluster) down.

    ``close(now=False)`` waits for running tasks; ``close(True)`` (after Ctrl-C or a
    failure) stops the worker processes at once.

    Args:
        kind: ``"serial"``, ``"process"`` (a pool of ``workers`` processes,
            started by spawn so no thread state is forked) or ``"dask"``.
        workers: Worker count (default: one per core).
        dask: ``"local"`` starts a ``distributed.LocalCluster`` of ``workers``
            single-threaded worker processes; else the scheduler address to join
            (e.g. ``tcp://host:8786``).
    """
    if kind not in EXECUTORS:
        raise ParameterError("executor", kind, f"one of {', '.join(EXECUTORS)}")
    n = min(default_workers(), MAX_WORKERS) if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_WORKERS:
        raise ParameterError("workers", workers, f"an integer from 1 to {MAX_WORKERS}")
    if kind == "serial":
        return SerialExecutor(), lambda now=False: None
    if kind == "process":
        pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_quiet_worker)

        def close(now: bool = False) -> None:
            if now:  # the running draws are lost either way: do not wait for them
                for proc in list(getattr(pool, "_processes", {}).values()):
                    proc.terminate()
            pool.shutdown(wait=True, cancel_futures=True)

        return pool, close
    return _dask_executor(n, dask)


def _dask_executor(workers: int, address: str) -> tuple[Executor, Callable[..., None]]:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("executor", "dask", "installed with its extra: pip install "
                             "'ivsrc[sweep]' (distributed)") from None
    if address == "local":
        import dask

        with dask.config.set(QUIET_CLUSTER):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        client = Client(cluster)

        def close(now: bool = False) -> None:
            client.close()
            cluster.close()
    else:
        try:
            client = Client(address, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ParameterError("dask", address, f"the address of a reachable Dask scheduler "
                                 f"({type(exc).__name__}: {exc})") from None
        def close(now: bool = False) -> None:
            client.close()
    executor: Executor = client.get_executor(pure=False)
    return executor, close

"""Where a sweep's draws run: in-process, on a process pool, or on a Dask cluster.

Every choice is a :class:`concurrent.futures.Executor`, so a sweep submits
the same picklable tasks to each and results do not depend on which ran
them. Dask (``distributed``) is an optional extra: ``pip install ivsrc[sweep]``.
"""

from __future__ import annotations

import asyncio
import ipaddress
import multiprocessing
import re
import signal
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

from .._choices import DASK_TIMEOUT as DASK_TIMEOUT
from .._choices import EXECUTORS as EXECUTORS
from .._cores import default_workers
from ..errors import ParameterError

__all__ = ["SerialExecutor", "make_executor", "EXECUTORS", "QUIET_CLUSTER", "default_workers",
           "MAX_WORKERS", "DASK_TIMEOUT", "dask_address"]

#: Most worker processes an executor may start (a pool's pipes and a cluster's ports).
MAX_WORKERS = 1024

#: Longest handshake timeout one may ask for [s], an hour (a cluster still being queued).
MAX_DASK_TIMEOUT = 3600.0
#: Dask's own default scheduler port, used when an address gives none.
DASK_PORT = 8786
#: The one transport a sweep joins (TLS needs certificates and UCX a build of its own,
#: neither of which a command line can hand over).
DASK_SCHEMES = ("tcp",)
#: A host name (RFC 1123 labels) or an IPv4 address; an IPv6 address comes in brackets.
_HOST = re.compile(r"(?=.{1,253}$)[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
                   r"(\.[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*")
_VALID_ADDRESS = "local or a Dask scheduler's address tcp://HOST:PORT"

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


def make_executor(kind: str, workers: int | None = None, dask: str = "local",
                  dask_timeout: float = DASK_TIMEOUT) -> tuple[Executor, Callable[..., None]]:
    """An executor of ``kind`` and the function that shuts it (and any cluster) down.

    ``close(now=False)`` waits for running tasks; ``close(True)`` (after Ctrl-C or a
    failure) stops the worker processes at once.

    Args:
        kind: ``"serial"``, ``"process"`` (a pool of ``workers`` processes,
            started by spawn so no thread state is forked) or ``"dask"``.
        workers: Worker count (default: one per core).
        dask: ``"local"`` starts a ``distributed.LocalCluster`` of ``workers``
            single-threaded worker processes; else the scheduler address to join
            (``tcp://host:8786``; see :func:`dask_address`).
        dask_timeout: Seconds [s] a scheduler has to answer Dask's handshake, and then
            to have at least one worker; past it the call raises instead of waiting.

    Raises:
        ParameterError: an unknown ``kind``, a bad worker count, address or timeout, a
            scheduler that does not answer in time or has no worker.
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
    if not isinstance(dask, str):
        raise ParameterError("dask", dask, _VALID_ADDRESS)
    from .._validate import scalar

    timeout = scalar("dask_timeout", dask_timeout, unit="s", low=0.0, high=MAX_DASK_TIMEOUT)
    address = dask if dask == "local" else dask_address(dask)
    return _dask_executor(n, address, timeout)


def dask_address(address: str) -> str:
    """``address`` as ``tcp://HOST:PORT``, checked: the scheme, the host and the port.

    ``HOST:PORT`` alone means TCP; a missing port is Dask's default (8786).

    Raises:
        ParameterError: (named ``dask``) an empty address, another scheme (``tls``,
            ``ucx``, ``inproc``...), a malformed host, or a port outside 1-65535.
    """
    if not isinstance(address, str):
        raise ParameterError("dask", address, _VALID_ADDRESS)
    if not address.strip():
        raise ParameterError("dask", address, f"{_VALID_ADDRESS} (not an empty address)")
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in DASK_SCHEMES:
        raise ParameterError("dask", address, f"{_VALID_ADDRESS} (the scheme {scheme!r} is "
                             "not supported)")
    host, port = _host_port(rest)
    if host is None:
        raise ParameterError("dask", address, f"{_VALID_ADDRESS} (no valid host)")
    if port is None or not 1 <= port <= 65535:
        raise ParameterError("dask", address, f"{_VALID_ADDRESS} (a port from 1 to 65535)")
    return f"tcp://{host}:{port}"


def _host_port(rest: str) -> tuple[str | None, int | None]:
    """The host (brackets kept on IPv6) and port of ``HOST[:PORT]``; None where invalid."""
    if rest.startswith("["):
        inside, close, tail = rest[1:].partition("]")
        try:
            ipaddress.IPv6Address(inside)
        except ValueError:
            return None, None
        host, port = (f"[{inside}]" if close else None), tail.removeprefix(":") if tail else ""
        if tail and not tail.startswith(":"):
            return None, None
    else:
        host, _, port = rest.partition(":")
        host = host if _HOST.fullmatch(host) else None
    if port == "" and not rest.endswith(":"):
        return host, DASK_PORT
    # Five digits at most: int() of thousands of digits is slow, and of 4300 refused.
    ok = port.isascii() and port.isdigit() and len(port) <= 5
    return host, int(port) if ok else None


def _dask_handshake(address: str, timeout: float) -> None:
    """Complete Dask's handshake and an identity call within ``timeout`` [s], or refuse.

    ``Client(address, timeout=...)`` bounds only the TCP connect: a port that accepts
    and never answers (or answers HTTP) would hang it. Run on a thread of its own, so
    a caller's running event loop (Jupyter) is left alone.
    """
    async def identity() -> Any:
        from distributed.comm import connect

        comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout)
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), timeout)
            return await asyncio.wait_for(comm.read(), timeout)
        finally:
            comm.abort()

    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as thread:
        try:
            reply = thread.submit(asyncio.run, identity()).result()
        except Exception as exc:  # noqa: BLE001 - whatever the far end did, it is no scheduler
            raise ParameterError("dask", address, f"the address of a Dask scheduler that "
                                 f"answers within the timeout of {timeout:g} s (got "
                                 f"{type(exc).__name__})") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise ParameterError("dask", address, "the address of a Dask scheduler (what "
                             "answered there is not one)")


def _dask_executor(workers: int, address: str, timeout: float
                   ) -> tuple[Executor, Callable[..., None]]:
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
        client = _join(address, timeout)

        def close(now: bool = False) -> None:
            client.close()
    executor: Executor = client.get_executor(pure=False)
    return executor, close


def _join(address: str, timeout: float) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address`` once it has a worker."""
    from distributed import Client

    _dask_handshake(address, timeout)
    client = None
    try:
        client = Client(address, timeout=timeout)
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        if client is not None:
            client.close()
        raise ParameterError("dask", address, f"the address of a Dask scheduler with a "
                             f"worker within the timeout of {timeout:g} s "
                             f"({type(exc).__name__})") from None
    return client

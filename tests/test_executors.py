"""Executors: Dask addresses are checked, and a scheduler must answer in time.

Every case here must end within its timeout: a port that accepts and never
answers, an HTTP server and a scheduler without workers are real servers on
127.0.0.1, started by the test.
"""

from __future__ import annotations

import http.server
import os
import re
import socket
import threading
import time
from collections.abc import Iterator

import pytest

from ivsrc.analysis.executors import dask_address, make_executor
from ivsrc.cli import main
from ivsrc.errors import ParameterError

#: The handshake timeout the servers below get [s]: short, so the suite stays fast.
TIMEOUT = 1.0


@pytest.mark.parametrize("address, match", [
    ("", "not an empty address"),
    ("   ", "not an empty address"),
    ("ucx://127.0.0.1:8786", "the scheme 'ucx' is not supported"),
    ("tls://127.0.0.1:8786", "the scheme 'tls' is not supported"),
    ("inproc://x", "the scheme 'inproc' is not supported"),
    ("ws://127.0.0.1:8786", "the scheme 'ws' is not supported"),
    ("http://127.0.0.1:8787", "the scheme 'http' is not supported"),
    ("tcp://:8786", "no valid host"),
    ("tcp://-bad-:8786", "no valid host"),
    ("tcp://a b:8786", "no valid host"),
    ("tcp://[::zz]:8786", "no valid host"),
    ("tcp://h:0", "a port from 1 to 65535"),
    ("tcp://h:65536", "a port from 1 to 65535"),
    ("tcp://h:-1", "a port from 1 to 65535"),
    ("tcp://h:abc", "a port from 1 to 65535"),
    ("tcp://h:8786/path", "a port from 1 to 65535"),
    ("tcp://[::1]:8786x", "a port from 1 to 65535"),
    ("tcp://h:\u0661\u0662", "a port from 1 to 65535"),
    ("tcp://h:" + "9" * 5000, "a port from 1 to 65535"),
    ("tcp://h:", "a port from 1 to 65535"),
    ("[::1]:", "a port from 1 to 65535"),
])
def test_a_malformed_dask_address_is_refused_by_name(address: str, match: str) -> None:
    """Scheme, host and port are checked before any connection: one ParameterError each."""
    with pytest.raises(ParameterError, match=rf"^dask must be local or .*{match}"):
        dask_address(address)


@pytest.mark.parametrize("address, expected", [
    ("tcp://127.0.0.1:8786", "tcp://127.0.0.1:8786"),
    ("127.0.0.1:9000", "tcp://127.0.0.1:9000"),
    ("scheduler.example.org", "tcp://scheduler.example.org:8786"),
    ("tcp://[::1]:8786", "tcp://[::1]:8786"),
    ("[fe80::1]", "tcp://[fe80::1]:8786"),
])
def test_a_well_formed_dask_address_is_normalized(address: str, expected: str) -> None:
    """A bare HOST:PORT is TCP, and a missing port is Dask's default 8786."""
    assert dask_address(address) == expected


@pytest.mark.parametrize("kwargs, match", [
    ({"dask": 8786}, "dask must be local or"),
    ({"dask": None}, "dask must be local or"),
    ({"dask": ["tcp://127.0.0.1:8786"]}, "dask must be local or"),
    ({"dask": "tcp://127.0.0.1:8786", "dask_timeout": 10**5000}, "dask_timeout must be finite"),
    ({"dask": "tcp://127.0.0.1:8786", "dask_timeout": 0}, "dask_timeout must be > 0"),
    ({"dask": "tcp://127.0.0.1:8786", "dask_timeout": -1}, "dask_timeout must be > 0"),
    ({"dask": "tcp://127.0.0.1:8786", "dask_timeout": float("nan")}, "dask_timeout must be finite"),
    ({"dask": "tcp://127.0.0.1:8786", "dask_timeout": 1e9}, "dask_timeout must be <= 3600"),
    ({"dask": "tcp://127.0.0.1:8786", "dask_timeout": "10"}, "dask_timeout must be a real"),
])
def test_bad_dask_arguments_are_refused_before_connecting(kwargs: dict[str, object],
                                                          match: str) -> None:
    """The address's type and the timeout's range are checked by name."""
    with pytest.raises(ParameterError, match=match):
        make_executor("dask", 1, **kwargs)


def _silent_server() -> Iterator[int]:
    """A TCP server that accepts every connection and never says a word."""
    server = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []

    def accept() -> None:
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    yield server.getsockname()[1]
    server.close()
    for conn in held:
        conn.close()


@pytest.fixture
def silent_port() -> Iterator[int]:
    """The port of :func:`_silent_server`."""
    yield from _silent_server()


@pytest.fixture
def http_port() -> Iterator[int]:
    """The port of a real HTTP server (it answers Dask's handshake with an HTTP error)."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield server.server_address[1]
    server.shutdown()
    server.server_close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _refused_within(address: str, match: str) -> float:
    start = time.perf_counter()
    with pytest.raises(ParameterError, match=match):
        make_executor("dask", 1, address, dask_timeout=TIMEOUT)
    return time.perf_counter() - start


def test_a_port_that_accepts_and_never_answers_is_refused_within_the_timeout(
        silent_port: int) -> None:
    """The handshake is bounded, not only the connect (Client's timeout alone hangs here)."""
    took = _refused_within(f"tcp://127.0.0.1:{silent_port}", "answers within the timeout of 1 s")
    assert took < 10 * TIMEOUT


def test_an_http_server_is_not_taken_for_a_scheduler(http_port: int) -> None:
    """An HTTP reply to the handshake ends in one ParameterError, not a huge allocation."""
    took = _refused_within(f"tcp://127.0.0.1:{http_port}", "answers within the timeout|not one")
    assert took < 10 * TIMEOUT


def test_a_closed_port_is_refused_within_the_timeout() -> None:
    """Nothing listening: refused by name once the timeout has passed."""
    took = _refused_within(f"tcp://127.0.0.1:{_free_port()}", "answers within the timeout")
    assert took < 10 * TIMEOUT


def test_a_scheduler_without_workers_is_refused_within_the_timeout() -> None:
    """A real scheduler with no worker: the sweep would wait for ever; it is refused."""
    import dask
    from distributed import LocalCluster

    from ivsrc.analysis.executors import QUIET_CLUSTER

    with dask.config.set(QUIET_CLUSTER), LocalCluster(
            n_workers=0, dashboard_address=None, processes=False, protocol="tcp") as cluster:
        _refused_within(cluster.scheduler_address, "with a worker within the timeout of 1 s")


def test_a_real_scheduler_with_a_worker_is_joined() -> None:
    """The handshake lets a real scheduler through, and its executor runs a task."""
    import dask
    from distributed import LocalCluster

    from ivsrc.analysis.executors import QUIET_CLUSTER

    with dask.config.set(QUIET_CLUSTER), LocalCluster(
            n_workers=1, threads_per_worker=1, dashboard_address=None, processes=False,
            protocol="tcp") as cluster:
        executor, close = make_executor("dask", 1, cluster.scheduler_address, dask_timeout=10)
        try:
            assert executor.submit(pow, 2, 10).result(timeout=30) == 1024
        finally:
            close()


@pytest.mark.parametrize("extra, match", [
    (["--dask", ""], "--dask must be a non-empty value"),
    (["--dask", "ucx://127.0.0.1:8786"], "--dask must be .*the scheme 'ucx' is not supported"),
    (["--dask", "tls://127.0.0.1:8786"], "--dask must be .*the scheme 'tls' is not supported"),
    (["--dask", "tcp://127.0.0.1:0"], "--dask must be .*a port from 1 to 65535"),
    (["--dask", "local", "--dask-timeout", "5"], "--dask-timeout must be given with --dask "
                                                 "ADDRESS"),
    (["--dask", "tcp://127.0.0.1:8786", "--dask-timeout", "0"], "--dask-timeout must be > 0"),
    (["--dask", "tcp://127.0.0.1:8786", "--dask-timeout", "nan"], "--dask-timeout must be finite"),
    (["--dask", "tcp://127.0.0.1:8786", "--dask-timeout", "1e6"], "--dask-timeout must be <= "
                                                                  "3600"),
])
def test_the_sweep_command_refuses_a_bad_dask_address_in_one_line(
        extra: list[str], match: str, tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    """``ivsrc sweep --executor dask``: exit 2, one line naming the flag, no folder left."""
    out = f"{tmp_path}/sweep"
    code = main(["sweep", "--draws", "2", "--duration", "0.1", "--mass-uncertainty", "0.1",
                 "--executor", "dask", "--out", out, "--no-progress", *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert re.search(match, err[0]), err[0]
    assert not os.path.exists(out)


def test_the_sweep_command_refuses_a_silent_port_in_one_line(
        silent_port: int, tmp_path: object, capsys: pytest.CaptureFixture[str]) -> None:
    """``--dask-timeout`` bounds the wait: exit 2 and one line, well before the default 10 s."""
    start = time.perf_counter()
    code = main(["sweep", "--draws", "2", "--duration", "0.1", "--mass-uncertainty", "0.1",
                 "--executor", "dask", "--dask", f"127.0.0.1:{silent_port}", "--dask-timeout",
                 "1", "--out", f"{tmp_path}/sweep", "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "--dask must be the address of a Dask scheduler that answers" in err[0]
    assert time.perf_counter() - start < 8

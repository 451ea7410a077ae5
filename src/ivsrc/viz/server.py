"""A live viewer: the scene served by a meshcat server on 127.0.0.1, started and stopped here.

:class:`LiveViewer` serves the scene from a meshcat server that listens on
127.0.0.1 only and stops with :meth:`LiveViewer.close`, when the viewer is
garbage-collected, at interpreter exit, or when the parent process dies.

Why loopback only: a meshcat server has no authentication. Anyone who can
reach its web port can open a websocket and send scene commands to every
connected viewer (and anyone who can reach its ZeroMQ port can drive it the
way this module does), so the server must not listen on an interface other
machines can reach. meshcat 0.3.2's own bridge binds the web port on every
interface; ``ivsrc.viz._meshcat_server`` binds both ports to 127.0.0.1.
For a remote machine, forward the port over SSH (``ssh -L``) instead.

The server runs in its own session (``start_new_session=True``, as meshcat's
own launcher does): a notebook's "interrupt" or a terminal's Ctrl-C sends
SIGINT to the whole foreground process group, which would otherwise stop
the server too. Being outside that group, it still dies with its parent
(``PR_SET_PDEATHSIG`` set before exec, and a parent-pid poll in the server).
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import selectors
import signal
import subprocess
import sys
import time
import weakref

import meshcat

from .. import _validate
from ..errors import IvsrcError, ParameterError
from ..model.robot import Robot
from ..sim.result import SimulationResult
from .scene import Scene

__all__ = ["LiveViewer"]

#: Private seam (tests replace it): the command that starts the meshcat server.
_SERVER_COMMAND = [sys.executable, "-u", "-m", "ivsrc.viz._meshcat_server"]


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """``preexec_fn``: SIGTERM this child when its parent dies (Linux)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def _spawn_server() -> subprocess.Popen[bytes]:
    """Start the server in its own session, tied to this process's life."""
    linux = sys.platform.startswith("linux")
    return subprocess.Popen(list(_SERVER_COMMAND), stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, bufsize=0,
                            start_new_session=True,
                            preexec_fn=_die_with_parent if linux else None)


def _read_urls(proc: subprocess.Popen[bytes], timeout: float) -> dict[str, str]:
    """The ``zmq_url=`` and ``web_url=`` lines the server prints, within ``timeout`` [s].

    Reads the pipe through a selector with a deadline, so that a server that
    hangs without printing (or without a newline) cannot block the caller.

    Raises:
        IvsrcError: no URLs before the deadline, or the server exited first.
    """
    assert proc.stdout is not None
    deadline = time.monotonic() + timeout
    urls: dict[str, str] = {}
    buffer = b""
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        while len(urls) < 2:
            left = deadline - time.monotonic()
            if left <= 0 or not selector.select(left):
                raise IvsrcError(f"the meshcat server did not start within {timeout:g} s "
                                 "(no URL printed)")
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                raise IvsrcError("the meshcat server exited before printing its URL "
                                 f"(exit status {proc.wait()})")
            *lines, buffer = (buffer + chunk).split(b"\n")
            for line in lines:
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    urls[key] = value
    return urls


def _stop_server(proc: subprocess.Popen[bytes]) -> None:
    """Terminate the server (kill it after 5 s) and close its pipe."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdout is not None:
        proc.stdout.close()


class LiveViewer:
    """A meshcat server on 127.0.0.1 with robot and ghost, for scripts and notebooks.

    Use as a context manager, or call :meth:`close`; the server also stops
    when the viewer is garbage-collected, at interpreter exit and when this
    process dies. It runs in its own session, so a notebook's interrupt
    (SIGINT to the kernel's process group) does not stop it.

    Args:
        robot: The robot to show.
        ghost: Whether to add the ghost.
        timeout: Seconds [s] to wait for the server to start.

    Raises:
        IvsrcError: the server did not print its URLs within ``timeout``.
    """

    def __init__(self, robot: Robot, *, ghost: bool = True, timeout: float = 20.0) -> None:
        self.robot = robot
        timeout = _validate.scalar("timeout", timeout, unit="s", low=0.0)
        proc = _spawn_server()
        self._proc: subprocess.Popen[bytes] | None = proc
        # Holds the process, not the viewer: a dropped viewer is collected
        # (and its server stopped); pending finalizers also run at exit.
        self._finalizer = weakref.finalize(self, _stop_server, proc)
        try:
            urls = _read_urls(proc, timeout)
        except BaseException:
            self.close()
            raise
        # The server sends its later output to /dev/null; the pipe is no longer needed.
        assert proc.stdout is not None
        proc.stdout.close()
        self.zmq_url, self.url = urls["zmq_url"], urls["web_url"]
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
            self.viewer = meshcat.Visualizer(zmq_url=self.zmq_url)
        self.scene = Scene(robot, self.viewer, ghost=ghost)
        self.scene.place_floor(*self.scene.frame_camera())
        self._last: tuple[SimulationResult, float] | None = None

    @property
    def pid(self) -> int | None:
        """The server's process id (None once closed)."""
        return None if self._proc is None else self._proc.pid

    def show(self, result: SimulationResult, *, fps: float = 30.0, traces: bool = True,
             target: bool = True) -> None:
        """Show a result: robot on ``theta``, ghost on ``theta_pred``, playing from the start."""
        if traces:
            self.scene.add_traces(result)
        if target:
            self.scene.add_target(result.target)
        self.scene.place_floor(*self.scene.frame_camera(result))
        self.scene.animate(result, fps=fps)
        self._last = (result, fps)

    def replay(self) -> None:
        """Play the last shown result again from its start."""
        if self._last is None:
            raise ParameterError("viewer", "nothing shown", "show(result) before replay()")
        result, fps = self._last
        self.scene.animate(result, fps=fps)

    def close(self) -> None:
        """Stop the server (idempotent)."""
        self._proc = None
        self._finalizer()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

"""A meshcat server that listens on 127.0.0.1 only (private; run as a module).

meshcat 0.3.2's ``ZMQWebSocketBridge`` binds its ZeroMQ socket to 127.0.0.1
but calls tornado's ``Application.listen(port)`` without an address, which
binds the web port on every interface. This bridge passes the address.

Binding to loopback matters because a meshcat server has no authentication:
whoever reaches its ports can send scene commands to every connected viewer.

The parent starts this process in its own session, so a SIGINT to the
parent's process group (a notebook's interrupt, Ctrl-C) does not reach it.
It exits when its parent does instead (``PR_SET_PDEATHSIG`` is set by the
parent at spawn; the parent-pid poll below covers other platforms), so a
killed script or notebook kernel leaves no server behind.

After printing its two URLs it sends its standard output to ``/dev/null``:
the parent stops reading the pipe then, and meshcat prints the odd message.
"""

from __future__ import annotations

import os
import sys

import tornado.ioloop
from meshcat.servers.zmqserver import ZMQWebSocketBridge

HOST = "127.0.0.1"


class LocalBridge(ZMQWebSocketBridge):
    """``ZMQWebSocketBridge`` whose web server listens on 127.0.0.1 only."""

    def make_app(self):  # noqa: D102 - meshcat's hook
        app = super().make_app()
        listen = app.listen

        def listen_local(port: int, **kwargs: object) -> object:
            return listen(port, address=HOST, **kwargs)

        app.listen = listen_local
        return app


def main() -> None:
    """Start the bridge, print its URLs (as meshcat's server does) and serve."""
    parent = os.getppid()
    bridge = LocalBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)

    def watch_parent() -> None:
        if os.getppid() != parent:
            tornado.ioloop.IOLoop.current().stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 500).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    sys.exit(0)


if __name__ == "__main__":
    main()

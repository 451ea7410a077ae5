"""Recordings: a standalone HTML page that plays a run's animation offline.

:func:`record` writes one file (viewer, meshes and animation embedded) that
plays without a server. It opens no port: the scene's commands are captured
by :class:`RecordingWindow` and rendered into the page meshcat's server would
build from the same template. The animation starts once the page has loaded
and drawn its first frames (not while an 18 MB page is still being parsed),
and loops unless ``loop=False``.
"""

from __future__ import annotations

import base64
import os
from dataclasses import dataclass
from pathlib import Path

import meshcat
import numpy as np
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

from ..errors import ParameterError
from ..model.robot import Robot
from ..outputs import check_writable, write_text_atomic
from ..sim.result import SimulationResult
from .scene import VIEW, Scene, y_up

__all__ = ["RecordingWindow", "Recording", "record", "check_recording_path"]

#: meshcat's viewer bundle (as ``meshcat.servers.zmqserver.VIEWER_ROOT``, whose module
#: imports a pyzmq event loop deprecated since pyzmq 17, warning at every import).
VIEWER_ROOT = Path(meshcat.__file__).parent / "viewer" / "dist"


class RecordingWindow:
    """A meshcat window that keeps the scene instead of sending it anywhere.

    It mirrors what meshcat's server stores per scene node (object,
    properties, transform, animation), so :meth:`static_html` renders the
    same page the server's ``get_scene`` would, without a server.
    """

    web_url = None

    def __init__(self) -> None:
        self.tree = SceneTree()

    def send(self, command: object) -> None:
        """Store one scene command (meshcat's ``ViewerWindow.send`` contract)."""
        data = command.lower()  # type: ignore[attr-defined]
        packed = umsgpack.packb(data)
        path = [p for p in data["path"].split("/") if p]
        kind = data["type"]
        if kind == "set_object":
            node = find_node(self.tree, path)
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            find_node(self.tree, path).transform = packed
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(packed)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = packed
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                if path[-1] in parent:
                    del parent[path[-1]]
            else:
                self.tree = SceneTree()

    def static_html(self, camera: tuple[np.ndarray, np.ndarray] | None = None, *,
                    play: bool = True) -> str:
        """The standalone page: meshcat's viewer script plus every scene command.

        The page sets ``window.ivsrcReady`` (and dispatches an ``ivsrcready``
        event on ``window``) once it has loaded and drawn its first frames;
        with ``play`` it (re)starts the animation from its first frame at that
        moment, so that no part of it plays unseen while the page loads.

        Args:
            camera: ``(pivot, position)`` [m, world frame] for the orbit
                controls, or None to keep meshcat's.
            play: Start the animation when the page is ready.
        """
        blobs = []
        for node in walk(self.tree):
            for item in ([node.object] + list(node.properties) + [node.transform]
                         + [node.animation]):
                if item is not None:
                    blobs.append(base64.b64encode(item).decode("ascii"))
        script = Path(VIEWER_ROOT, "main.min.js").read_text(encoding="utf-8")
        # Commands are applied in order, synchronously, so that the page is
        # complete when it has loaded (no fetch() promises racing each other).
        commands = ",\n".join(f'"{b}"' for b in blobs)
        js = ""
        if camera is not None:
            t, c = (y_up(np.asarray(x)) for x in camera)
            js = (f"viewer.controls.target.set({t[0]}, {t[1]}, {t[2]});\n"
                  f"viewer.camera.position.set({c[0]}, {c[1]}, {c[2]});\n"
                  "viewer.controls.update(); viewer.set_dirty();")
        start = "viewer.animator.reset(); viewer.animator.play();" if play else ""
        return _PAGE.format(script=script, commands=commands, camera=js, start=start)


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>ivsrc: robot and predicted ghost</title></head>
<body>
<div id="meshcat-pane"></div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var ivsrcCommands = [
{commands}
];
for (var i = 0; i < ivsrcCommands.length; i++) {{
  var raw = atob(ivsrcCommands[i]);
  var bytes = new Uint8Array(raw.length);
  for (var j = 0; j < raw.length; j++) {{ bytes[j] = raw.charCodeAt(j); }}
  viewer.handle_command_bytearray(bytes);
}}
{camera}
// Start when loaded: the first frames (shader compilation, mesh upload) are
// drawn after "load", so wait two animation frames, then start the clock.
window.addEventListener("load", function () {{
  requestAnimationFrame(function () {{
    requestAnimationFrame(function () {{
      {start}
      window.ivsrcReady = true;
      window.dispatchEvent(new Event("ivsrcready"));
    }});
  }});
}});
</script>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</body>
</html>
"""


@dataclass(frozen=True)
class Recording:
    """What :func:`record` wrote.

    Attributes:
        path: The HTML file.
        size_bytes: Its size [bytes].
        frames: Animation frames per robot.
        fps: Frame rate [1/s].
        duration: Animation duration [s].
        nodes: Scene paths of the animated nodes (robot and ghost).
    """

    path: Path
    size_bytes: int
    frames: int
    fps: float
    duration: float
    nodes: tuple[str, ...]


def check_recording_path(path: str | os.PathLike[str]) -> Path:
    """Fail before any work if ``path`` cannot be written (a recording's path).

    Raises:
        OutputPathError: folder missing or not writable, or ``path`` a folder.
    """
    return check_writable(path, "path")


def record(result: SimulationResult, robot: Robot, path: str | os.PathLike[str], *,
           fps: float = 30.0, traces: bool = True, target: bool = True,
           loop: bool = True) -> Recording:
    """Write a standalone HTML recording of robot and ghost; no server, no port.

    The animation starts when the page has loaded, and keeps meshcat's
    controls (Open Controls -> Animations: play, pause, time to scrub).

    Args:
        result: The simulation (``theta`` drives the robot, ``theta_pred`` the ghost).
        robot: The robot it was simulated on.
        path: The ``.html`` file, written whole or not at all.
        fps: Animation frame rate [1/s].
        traces: Draw the tip's actual and predicted paths.
        target: Mark the tip's target position.
        loop: Play the animation over and over (False: once).

    Raises:
        OutputPathError: the file cannot be written.
        ParameterError: the result does not belong to the robot.
    """
    out = check_recording_path(path)
    if tuple(result.joint_names) != tuple(robot.joint_names):
        raise ParameterError("result", list(result.joint_names),
                             f"a result on the robot's joints {list(robot.joint_names)}")
    window = RecordingWindow()
    scene = Scene(robot, meshcat.Visualizer(window=window))
    if traces:
        scene.add_traces(result)
    if target:
        scene.add_target(result.target)
    center, radius = scene.frame_camera(result)
    scene.place_floor(center, radius)
    frames, duration = scene.animate(result, fps=fps, loop=loop, play=False)
    distance = 2.6 * radius
    html = window.static_html(camera=(center, center + distance * VIEW / np.linalg.norm(VIEW)))
    write_text_atomic(out, html, name="path")
    return Recording(path=out, size_bytes=out.stat().st_size, frames=frames, fps=fps,
                     duration=duration, nodes=tuple(scene.node_paths()))


"""Meshcat: the actual motion against a ghost robot on the predicted trajectory.

One :class:`Scene` holds two instances of the robot's visual model: the
robot, which follows the simulated ``q(t)``, and a semi-transparent tinted
*ghost*, which follows the ideal sliding trajectory ``q_s*(t)`` computed
before the motion. Both are keyed into **one** meshcat ``Animation`` (a
second ``set_animation`` would replace the first), at a chosen frame rate
resampled from the control samples, with meshcat's own play/pause/scrub.

- :func:`record` writes a standalone HTML file (viewer, meshes and
  animation embedded) that plays offline. It opens no port: the scene
  commands are captured by :class:`RecordingWindow` and rendered into the
  page meshcat's server would build from the same template.
- :class:`LiveViewer` serves the scene from a meshcat server that listens on
  127.0.0.1 only and stops with :meth:`LiveViewer.close`, at interpreter
  exit, or when the parent process dies.

Known meshcat 0.3.2 / pin 4.1.0 traps handled here: colour and opacity are
ignored for ``.dae`` meshes, so the ghost's geometries drop their mesh path
and Pinocchio sends the loaded triangles with a tinted material (their
vertices are already scaled, so the ghost's ``meshScale`` is reset to 1);
``Animation.set_transform`` keeps position and orientation only, so the scale
comes from a static transform set before the animation; Pinocchio's camera
helpers raise with meshcat 0.3.2, so the camera is placed through its scene
nodes.
"""

from __future__ import annotations

import atexit
import base64
import contextlib
import ctypes
import io
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation
from meshcat.servers.tree import SceneTree, find_node, walk
from meshcat.servers.zmqserver import VIEWER_ROOT
from pinocchio.visualize import MeshcatVisualizer

from .. import _validate
from .._io import check_writable, write_text_atomic
from ..errors import IvsrcError, ParameterError, ShapeError
from ..model.robot import Robot
from ..sim.result import SimulationResult

__all__ = ["Scene", "record", "check_recording_path", "LiveViewer", "RecordingWindow",
           "Recording", "trajectories", "ROBOT_PATH", "GHOST_PATH"]

#: Scene paths of the two robots.
ROBOT_PATH = "ivsrc/robot"
GHOST_PATH = "ivsrc/ghost"
GHOST_RGBA = (0.2, 0.8, 0.3, 0.35)
#: Most frames one recording may have (an hour at 30 fps is 108 000).
MAX_FRAMES = 200_000
_VIEW = np.array([0.55, -0.75, 0.4])  # camera direction from the pivot (world, z up)


def _y_up(p: np.ndarray) -> list[float]:
    """World (z up) coordinates in three.js's y-up frame of the meshcat camera."""
    return [float(p[0]), float(p[2]), float(-p[1])]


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

    def static_html(self, camera: tuple[np.ndarray, np.ndarray] | None = None) -> str:
        """The standalone page: meshcat's viewer script plus every scene command.

        Args:
            camera: ``(pivot, position)`` [m, world frame] for the orbit
                controls, or None to keep meshcat's.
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
            t, c = (_y_up(np.asarray(x)) for x in camera)
            js = (f"viewer.controls.target.set({t[0]}, {t[1]}, {t[2]});\n"
                  f"viewer.camera.position.set({c[0]}, {c[1]}, {c[2]});\n"
                  "viewer.controls.update(); viewer.set_dirty();")
        return _PAGE.format(script=script, commands=commands, camera=js)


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
window.ivsrcReady = true;
</script>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</body>
</html>
"""


def _ghost_geometry(visual: pin.GeometryModel) -> pin.GeometryModel:
    ghost = visual.copy()
    for g in ghost.geometryObjects:
        if g.meshPath:
            # Triangles already carry the mesh scale; only a coloured material
            # path honours opacity (see the module docstring).
            g.meshPath = ""
            g.meshScale = np.ones(3)
        g.meshColor = np.array(GHOST_RGBA)
        g.overrideMaterial = False
    return ghost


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


class Scene:
    """Robot and ghost in one meshcat visualizer.

    Args:
        robot: The robot whose visual model is shown.
        viewer: A ``meshcat.Visualizer`` (live, or on a :class:`RecordingWindow`).
        ghost: Whether to add the ghost.
    """

    def __init__(self, robot: Robot, viewer: meshcat.Visualizer, *, ghost: bool = True) -> None:
        self.robot = robot
        self.viewer = viewer
        visual = robot.visual_model()
        self._robot = MeshcatVisualizer(robot.model, None, visual)
        self._robot.initViewer(viewer=viewer)
        self._robot.loadViewerModel(rootNodeName=ROBOT_PATH)
        self._ghost: MeshcatVisualizer | None = None
        if ghost:
            self._ghost = MeshcatVisualizer(robot.model, None, _ghost_geometry(visual))
            self._ghost.initViewer(viewer=viewer)
            self._ghost.loadViewerModel(rootNodeName=GHOST_PATH)
        self.display(robot.q_ref)

    def _parts(self) -> list[tuple[MeshcatVisualizer, str]]:
        out = [(self._robot, ROBOT_PATH)]
        if self._ghost is not None:
            out.append((self._ghost, GHOST_PATH))
        return out

    def node_paths(self) -> list[str]:
        """Scene paths of every geometry node of the robot and the ghost."""
        return [viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
                for viz, _ in self._parts() for g in viz.visual_model.geometryObjects]

    def display(self, q: np.ndarray, q_ghost: np.ndarray | None = None) -> None:
        """Place the robot at configuration ``q`` and the ghost at ``q_ghost`` (or ``q``)."""
        self._robot.display(np.asarray(q, dtype=float))
        if self._ghost is not None:
            self._ghost.display(np.asarray(q if q_ghost is None else q_ghost, dtype=float))

    def tip_positions(self, theta: np.ndarray) -> np.ndarray:
        """World positions [m] of the robot's tip frame along rows of joint coordinates."""
        model, data = self.robot.model, self.robot.model.createData()
        fid = model.getFrameId(self.robot.tip_frame)
        out = np.empty((len(theta), 3))
        for k, a in enumerate(theta):
            pin.framesForwardKinematics(model, data, self.robot.configuration(a))
            out[k] = data.oMf[fid].translation
        return out

    def add_traces(self, result: SimulationResult) -> None:
        """Lines of the tip's path: actual, predicted and (when it moves) the reference's.

        Colours: the robot's blue, the ghost's green, orange for the reference.
        """
        series = [("actual", result.theta, 0x1f77b4), ("predicted", result.theta_pred, 0x2ca02c)]
        if result.theta_d is not None and np.ptp(result.theta_d, axis=0).max() > 0:
            series.append(("reference", result.theta_d, 0xff7f0e))
        for name, q, color in series:
            pts = self.tip_positions(q[:: max(1, len(q) // 500)]).T
            self.viewer[f"ivsrc/traces/{name}"].set_object(
                mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=color, linewidth=2)))

    def add_target(self, target: np.ndarray) -> None:
        """A small sphere where the tip is at the target configuration."""
        p = self.tip_positions(np.atleast_2d(target))[0]
        node = self.viewer["ivsrc/target"]
        node.set_object(mg.Sphere(0.015), mg.MeshLambertMaterial(color=0xd62728, opacity=0.8,
                                                                 transparent=True))
        node.set_transform(mtf.translation_matrix(p))

    def _extent(self, result: SimulationResult | None) -> tuple[np.ndarray, float]:
        """Centre [m] and radius [m] of everything the robot's joints and tip sweep."""
        rows = (result.theta[:: max(1, len(result.theta) // 50)] if result is not None
                else np.atleast_2d(self.robot.theta_ref))
        model, data = self.robot.model, self.robot.model.createData()
        fid = model.getFrameId(self.robot.tip_frame)
        pts = [np.zeros(3)]
        for a in rows:
            pin.framesForwardKinematics(model, data, self.robot.configuration(a))
            pts += [m.translation.copy() for m in data.oMi] + [data.oMf[fid].translation.copy()]
        pts_a = np.array(pts)
        lo, hi = pts_a.min(axis=0), pts_a.max(axis=0)
        return 0.5 * (lo + hi), max(0.2, 0.5 * float(np.linalg.norm(hi - lo)))

    def frame_camera(self, result: SimulationResult | None = None
                     ) -> tuple[np.ndarray, float]:
        """Place the default camera so that the robot's sweep is in view.

        meshcat 0.3.2's orbit controls pivot about the world origin (and
        Pinocchio's camera helpers raise), so a live scene keeps that pivot,
        the robot's base, and stands back far enough for the whole sweep.
        A recording also moves the pivot to the sweep's centre
        (:func:`record` does it in its page).

        Returns:
            The sweep's centre [m] (world frame, z up) and radius [m].
        """
        center, radius = self._extent(result)
        reach = float(np.linalg.norm(center)) + radius
        offset = 2.2 * reach * _VIEW / np.linalg.norm(_VIEW)
        self.viewer["/Cameras/default"].set_transform(np.eye(4))
        # A world offset (dx, dy, dz) is (dx, dz, -dy) in the camera's y-up frame.
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", _y_up(offset))
        return center, radius

    def animate(self, result: SimulationResult, *, fps: float = 30.0) -> tuple[int, float]:
        """Key robot (``theta``) and ghost (``theta_pred``) into one animation.

        Returns:
            ``(frames, duration [s])``.
        """
        rate = 1.0 / float(result.t[1] - result.t[0]) if result.t.size > 1 else math.inf
        fps = _validate.scalar("fps", fps, unit="1/s", low=0.0)
        if fps > rate * (1 + 1e-9):
            raise ParameterError("fps", fps, f"<= the sample rate {rate:g} 1/s (a frame per "
                                 "sample at most)")
        duration = float(result.t[-1] - result.t[0])
        frames = int(round(duration * fps)) + 1
        if frames > MAX_FRAMES:
            raise ParameterError("fps", fps, f"<= {(MAX_FRAMES - 1) / duration:.4g} 1/s for "
                                 f"{duration:g} s (at most {MAX_FRAMES} frames a recording)")
        times = np.minimum(np.arange(frames) / fps, duration) + result.t[0]
        anim = Animation(default_framerate=fps)
        series = [(self._robot, result.theta)]
        if self._ghost is not None:
            series.append((self._ghost, result.theta_pred))
        for viz, q in series:
            qs = np.column_stack([np.interp(times, result.t, q[:, j]) for j in range(q.shape[1])])
            geoms = viz.visual_model.geometryObjects
            names = [viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in geoms]
            for k, a in enumerate(qs):
                pin.forwardKinematics(viz.model, viz.data, self.robot.configuration(a))
                pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model,
                                             viz.visual_data)
                with anim.at_frame(self.viewer, k) as frame:
                    for i, name in enumerate(names):
                        frame[name].set_transform(viz.visual_data.oMg[i].homogeneous)
        self.display(self.robot.configuration(result.theta[0]),
                     self.robot.configuration(result.theta_pred[0]))
        self.viewer.set_animation(anim, play=True, repetitions=1)
        return frames, (frames - 1) / fps


def trajectories(robot: Robot, t: np.ndarray, theta: np.ndarray,
                 theta_pred: np.ndarray | None = None) -> SimulationResult:
    """Wrap plain arrays as a result the viewer can show (no simulation).

    Args:
        robot: The robot the joint coordinates belong to.
        t: Times [s], shape ``(T,)``, increasing.
        theta: Joint coordinates of the robot [rad], shape ``(T, n)``.
        theta_pred: Joint coordinates of the ghost [rad] (default: ``theta``).

    Raises:
        ShapeError: the arrays do not match the robot or each other.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
        raise ParameterError("t", f"shape {t.shape}", "an increasing 1-D array of >= 2 times [s]")
    n = robot.nv
    th = np.array([_validate.vector("theta", row, n, unit="rad") for row in np.atleast_2d(theta)])
    tp = th.copy() if theta_pred is None else np.array(
        [_validate.vector("theta_pred", row, n, unit="rad") for row in np.atleast_2d(theta_pred)])
    for name, arr in (("theta", th), ("theta_pred", tp)):
        if arr.shape[0] != t.size:
            raise ShapeError(name, (t.size, n), arr.shape)
    nan = np.full_like(th, np.nan)
    return SimulationResult(t=t.copy(), theta=th, v=nan, tau=nan, s=nan, theta_pred=tp,
                            v_pred=nan, target=th[-1].copy(), joint_names=robot.joint_names,
                            settings={"source": "arrays"})


def check_recording_path(path: str | os.PathLike[str]) -> Path:
    """Fail before any work if ``path`` cannot be written (a recording's path).

    Raises:
        OutputPathError: folder missing or not writable, or ``path`` a folder.
    """
    return check_writable(path, "path")


def record(result: SimulationResult, robot: Robot, path: str | os.PathLike[str], *,
           fps: float = 30.0, traces: bool = True, target: bool = True) -> Recording:
    """Write a standalone HTML recording of robot and ghost; no server, no port.

    Args:
        result: The simulation (``theta`` drives the robot, ``theta_pred`` the ghost).
        robot: The robot it was simulated on.
        path: The ``.html`` file, written whole or not at all.
        fps: Animation frame rate [1/s].
        traces: Draw the tip's actual and predicted paths.
        target: Mark the tip's target position.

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
    frames, duration = scene.animate(result, fps=fps)
    distance = 2.6 * radius
    html = window.static_html(camera=(center, center + distance * _VIEW / np.linalg.norm(_VIEW)))
    write_text_atomic(out, html, name="path")
    return Recording(path=out, size_bytes=out.stat().st_size, frames=frames, fps=fps,
                     duration=duration, nodes=tuple(scene.node_paths()))


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class LiveViewer:
    """A meshcat server on 127.0.0.1 with robot and ghost, for scripts and notebooks.

    Use as a context manager, or call :meth:`close`; the server also stops at
    interpreter exit and when this process dies.

    Args:
        robot: The robot to show.
        ghost: Whether to add the ghost.
        timeout: Seconds to wait for the server to start.
    """

    def __init__(self, robot: Robot, *, ghost: bool = True, timeout: float = 20.0) -> None:
        self.robot = robot
        self._proc: subprocess.Popen[str] | None = subprocess.Popen(
            [sys.executable, "-u", "-m", "ivsrc.viz._meshcat_server"],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
        atexit.register(self.close)
        urls: dict[str, str] = {}
        deadline = time.monotonic() + timeout
        assert self._proc.stdout is not None
        while len(urls) < 2:
            line = self._proc.stdout.readline()
            if not line or time.monotonic() > deadline:
                self.close()
                raise IvsrcError("the meshcat server did not start (no URL printed)")
            key, _, value = line.strip().partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        self.zmq_url, self.url = urls["zmq_url"], urls["web_url"]
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
            self.viewer = meshcat.Visualizer(zmq_url=self.zmq_url)
        self.scene = Scene(robot, self.viewer, ghost=ghost)
        self.scene.frame_camera()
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
        self.scene.frame_camera(result)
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
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()



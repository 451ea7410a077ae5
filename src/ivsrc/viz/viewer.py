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
  page meshcat's server would build from the same template. The animation
  starts once the page has loaded and drawn its first frames (not while an
  18 MB page is still being parsed), and loops unless ``loop=False``.
- :class:`LiveViewer` serves the scene from a meshcat server that listens on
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

The floor: meshcat's ``/Grid`` is a 20 m ``GridHelper`` in the y-up three.js
frame, rotated into the scene's x-y plane (world z = 0), so it does lie
under the robots here. Seen from a camera standing *over* it, the grid's
lines pass behind the camera, and WebGL renderers that clip such lines badly
(headless Chromium's SwiftShader) draw only its far part, a strip high in
the picture that looks like a floor above the robot seen edge-on. The scene
replaces it by a floor sized to the robot's sweep (the camera stays outside
it), at the height of the lowest point of the robot's base.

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

import base64
import contextlib
import ctypes
import io
import math
import os
import selectors
import signal
import subprocess
import sys
import time
import weakref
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
#: The floor's half-width per radius of the robot's sweep (the record camera
#: stands 2.6 radii from the sweep's centre, outside the floor).
_FLOOR_REACH = 1.25
#: Private seam (tests replace it): the command that starts the meshcat server.
_SERVER_COMMAND = [sys.executable, "-u", "-m", "ivsrc.viz._meshcat_server"]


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
            t, c = (_y_up(np.asarray(x)) for x in camera)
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


def _floor_height(robot: Robot) -> float:
    """World z [m] of the lowest point of the robot's base (its root's origin if no geometry).

    The base is every visual geometry fixed to the world (Pinocchio's joint 0);
    its lowest point is taken from the geometries' bounding boxes.
    """
    visual = robot.visual_model()
    data, gdata = robot.model.createData(), pin.GeometryData(visual)
    pin.forwardKinematics(robot.model, data, robot.q_ref)
    pin.updateGeometryPlacements(robot.model, data, visual, gdata)
    lows = []
    for g, placement in zip(visual.geometryObjects, gdata.oMg, strict=True):
        if g.parentJoint != 0 or g.geometry is None:
            continue
        g.geometry.computeLocalAABB()
        box = g.geometry.aabb_local
        corners = np.array([[x, y, z] for x in (box.min_[0], box.max_[0])
                            for y in (box.min_[1], box.max_[1])
                            for z in (box.min_[2], box.max_[2])])
        lows.append(float(np.min(corners @ placement.rotation[2] + placement.translation[2])))
    return min(lows) if lows else float(data.oMi[0].translation[2])


def _floor_cell(half: float) -> float:
    """The largest 1-2-5 cell size [m] that gives at least 10 cells per half-width [m]."""
    exp = math.floor(math.log10(half / 10.0))
    return max(c * 10.0 ** e for e in (exp - 1, exp) for c in (1.0, 2.0, 5.0)
               if c * 10.0 ** e <= half / 10.0 * (1 + 1e-9))


def _floor_lines(center: np.ndarray, half: float, z: float) -> mg.LineSegments:
    """A square grid in the world x-y plane at height ``z`` [m], about ``center`` [m].

    Lines through the world axes are darker (meshcat's grid colours).
    """
    cell = _floor_cell(half)
    n = math.ceil(half / cell)
    c = np.round(np.asarray(center[:2], dtype=float) / cell) * cell
    points, colours = [], []
    for axis in (0, 1):
        for k in range(-n, n + 1):
            u = c[axis] + k * cell
            for v in (c[1 - axis] - n * cell, c[1 - axis] + n * cell):
                p = np.array([0.0, 0.0, z])
                p[axis], p[1 - axis] = u, v
                points.append(p)
                colours.append([0.27] * 3 if abs(u) < 1e-9 else [0.53] * 3)
    return mg.LineSegments(mg.PointsGeometry(np.array(points).T, color=np.array(colours).T),
                           mg.LineBasicMaterial(vertexColors=True))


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

    def place_floor(self, center: np.ndarray, radius: float) -> float:
        """Replace meshcat's 20 m grid by a floor under the robot's base and its sweep.

        The floor is a square of half-width ``1.25 radius`` about the sweep's
        centre, in the world x-y plane at the lowest point of the base (see the
        module docstring for why meshcat's grid looks like it floats).

        Args:
            center: Centre of the robot's sweep [m] (world frame).
            radius: Radius of the sweep [m].

        Returns:
            The floor's height [m] (world z).
        """
        z = _floor_height(self.robot)
        # /Grid is a child of the scene, whose frame is the world's (z up).
        self.viewer["/Grid"].set_object(_floor_lines(center, _FLOOR_REACH * radius, z))
        return z

    def animate(self, result: SimulationResult, *, fps: float = 30.0, loop: bool = False,
                play: bool = True) -> tuple[int, float]:
        """Key robot (``theta``) and ghost (``theta_pred``) into one animation.

        Args:
            result: The simulation to show.
            fps: Frame rate [1/s].
            loop: Repeat the animation forever (else play it once).
            play: Start playing now (a recording's page starts it when loaded).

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
        self.viewer.set_animation(anim, play=play, repetitions=math.inf if loop else 1)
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
    html = window.static_html(camera=(center, center + distance * _VIEW / np.linalg.norm(_VIEW)))
    write_text_atomic(out, html, name="path")
    return Recording(path=out, size_bytes=out.stat().st_size, frames=frames, fps=fps,
                     duration=duration, nodes=tuple(scene.node_paths()))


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

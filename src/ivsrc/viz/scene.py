"""The Meshcat scene: the actual motion against a ghost robot on the predicted trajectory.

One :class:`Scene` holds two instances of the robot's visual model: the
robot, which follows the simulated ``q(t)``, and a semi-transparent tinted
*ghost*, which follows the ideal sliding trajectory ``q_s*(t)`` computed
before the motion. Both are keyed into **one** meshcat ``Animation`` (a
second ``set_animation`` would replace the first), at a chosen frame rate
resampled from the control samples, with meshcat's own play/pause/scrub.
The scene is drawn into any meshcat visualizer: a live one
(:class:`~ivsrc.viz.server.LiveViewer`) or a recording's
(:func:`~ivsrc.viz.recording.record`).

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

import math

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from .. import _validate
from .._choices import MAX_FRAMES as MAX_FRAMES
from ..errors import ParameterError, ShapeError
from ..model.robot import Robot
from ..sim.result import SimulationResult

__all__ = ["Scene", "trajectories", "ROBOT_PATH", "GHOST_PATH", "GHOST_RGBA", "MAX_FRAMES",
           "VIEW", "y_up"]

#: Scene paths of the two robots.
ROBOT_PATH = "ivsrc/robot"
GHOST_PATH = "ivsrc/ghost"
GHOST_RGBA = (0.2, 0.8, 0.3, 0.35)
#: Camera direction from the pivot (world, z up).
VIEW = np.array([0.55, -0.75, 0.4])
#: The floor's half-width per radius of the robot's sweep (the record camera
#: stands 2.6 radii from the sweep's centre, outside the floor).
_FLOOR_REACH = 1.25


def y_up(p: np.ndarray) -> list[float]:
    """World (z up) coordinates in three.js's y-up frame of the meshcat camera."""
    return [float(p[0]), float(p[2]), float(-p[1])]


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


class Scene:
    """Robot and ghost in one meshcat visualizer.

    Args:
        robot: The robot whose visual model is shown.
        viewer: A ``meshcat.Visualizer`` (live, or on a
            :class:`~ivsrc.viz.recording.RecordingWindow`).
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
        (:func:`~ivsrc.viz.recording.record` does it in its page).

        Returns:
            The sweep's centre [m] (world frame, z up) and radius [m].
        """
        center, radius = self._extent(result)
        reach = float(np.linalg.norm(center)) + radius
        offset = 2.2 * reach * VIEW / np.linalg.norm(VIEW)
        self.viewer["/Cameras/default"].set_transform(np.eye(4))
        # A world offset (dx, dy, dz) is (dx, dz, -dy) in the camera's y-up frame.
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", y_up(offset))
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


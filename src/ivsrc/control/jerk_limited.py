"""A time-optimal, jerk-limited reference through waypoints (ruckig).

Between consecutive waypoints the arm moves rest to rest along the
time-optimal trajectory whose velocity, acceleration and jerk stay within
per-joint limits, all joints synchronized to arrive together; ruckig
(Berscheid and Kroger's online trajectory generator, a well-kept library on
the package index) computes each segment in closed form, so the reference is
exact at any time, not interpolated. The velocity limits default to the
URDF's. ruckig is an optional dependency: ``pip install "ivsrc[trajectories]"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from .. import _validate
from ..errors import IvsrcError, ParameterError, ShapeError
from ..model.robot import Robot
from . import _kernels
from .reference import (
    MAX_COORDINATE,
    MAX_REFERENCE_TIME,
    Reference,
    ReferenceSample,
)

__all__ = ["JerkLimitedReference"]


def _ruckig() -> Any:
    try:
        import ruckig
    except ImportError:
        raise IvsrcError("a jerk-limited reference needs ruckig: pip install "
                         "\"ivsrc[trajectories]\"") from None
    return ruckig


@dataclass(frozen=True, eq=False)
class JerkLimitedReference(Reference):
    """Rest-to-rest, time-optimal, jerk-limited segments through waypoints.

    Args:
        waypoints: Joint coordinates [rad], shape ``(K, n)``, K >= 2; the first is the start.
        max_velocity: Per-joint velocity limit [rad/s], > 0 (one value or one per joint).
        max_acceleration: Per-joint acceleration limit [rad/s^2], > 0.
        max_jerk: Per-joint jerk limit [rad/s^3], > 0.
        dwell: Rest at each intermediate waypoint [s], >= 0.

    Raises:
        ParameterError: an argument is not such numbers (text, flags and None refused),
            a waypoint is beyond ``+-MAX_COORDINATE``, a segment ruckig cannot plan, or
            a motion longer than :data:`~ivsrc.control.reference.MAX_REFERENCE_TIME`;
            a :class:`~ivsrc.errors.ShapeError` for arrays of the wrong shape.
    """

    waypoints: np.ndarray
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray
    dwell: float = 0.0
    limits: dict[str, np.ndarray] = field(init=False, repr=False)
    starts: list[float] = field(init=False, repr=False)
    _segments: list[Any] = field(init=False, repr=False)
    _phases: list[dict[str, np.ndarray]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        w = _waypoints(self.waypoints)  # a copy: the plan is made from these
        n = w.shape[1]
        set_ = object.__setattr__
        set_(self, "n", n)
        set_(self, "waypoints", w)
        for name, unit in (("max_velocity", "rad/s"), ("max_acceleration", "rad/s^2"),
                           ("max_jerk", "rad/s^3")):
            set_(self, name, _validate.vector(name, getattr(self, name), n, unit=unit,
                                         broadcast=True, low=0.0))
        set_(self, "limits", {k: getattr(self, k) for k in ("max_velocity", "max_acceleration",
                                                             "max_jerk")})
        set_(self, "dwell", _validate.scalar("dwell", self.dwell, unit="s", low=0.0,
                                             low_open=False, high=MAX_REFERENCE_TIME))
        segments = [self._segment(w[k], w[k + 1]) for k in range(w.shape[0] - 1)]
        set_(self, "_segments", segments)
        set_(self, "_phases", [_phases(seg) for seg in segments])
        starts = [0.0]
        for seg in segments[:-1]:
            starts.append(starts[-1] + seg.duration + self.dwell)
        set_(self, "starts", starts)
        if not self.duration <= MAX_REFERENCE_TIME:
            raise ParameterError("waypoints", f"a motion of {self.duration:.4g} s under these "
                                 "limits", f"at most {MAX_REFERENCE_TIME:g} s long (larger "
                                 "limits, closer waypoints or a shorter dwell)")

    @classmethod
    def from_robot(cls, robot: Robot, waypoints: _validate.ArrayLike,
                   max_acceleration: _validate.ArrayLike, max_jerk: _validate.ArrayLike, *,
                   velocity_scale: float = 1.0, dwell: float = 0.0) -> JerkLimitedReference:
        """Waypoints under the URDF's velocity limits (times ``velocity_scale``, in (0, 1]).

        Raises:
            ParameterError: a joint has no velocity limit in the URDF, a waypoint is
                outside a joint's range, or an argument is refused as by the class.
            PartError: ``robot`` is not an :class:`~ivsrc.model.robot.Robot`.
        """
        _validate.instance("robot", robot, Robot, "an ivsrc.Robot (load_robot)")
        scale = _validate.scalar("velocity_scale", velocity_scale, low=0.0, high=1.0)
        vel = robot.velocity_limits
        if not np.all(np.isfinite(vel)):
            j = robot.joint_names[int(np.argmax(~np.isfinite(vel)))]
            raise ParameterError("max_velocity", f"none for {j} in the URDF",
                                 "finite for every joint: give it (--max-vel)")
        points = _waypoints(waypoints)
        if points.shape[1] == robot.nv:
            outside = (points < robot.lower_limits) | (points > robot.upper_limits)
            if outside.any():
                k, j = np.argwhere(outside)[0]
                raise ParameterError("waypoints", f"waypoint {k} at {points[k, j]:.4g} rad on "
                                     f"{robot.joint_names[j]}", "inside the URDF's range "
                                     f"[{robot.lower_limits[j]:.4g}, {robot.upper_limits[j]:.4g}]")
        return cls(cast(np.ndarray, waypoints), scale * vel, cast(np.ndarray, max_acceleration),
                   cast(np.ndarray, max_jerk), dwell=dwell)

    def _segment(self, start: np.ndarray, end: np.ndarray) -> Any:
        rk = _ruckig()
        inp = rk.InputParameter(self.n)
        inp.current_position, inp.target_position = start.tolist(), end.tolist()
        inp.current_velocity = inp.target_velocity = [0.0] * self.n
        inp.current_acceleration = inp.target_acceleration = [0.0] * self.n
        inp.max_velocity = self.max_velocity.tolist()
        inp.max_acceleration = self.max_acceleration.tolist()
        inp.max_jerk = self.max_jerk.tolist()
        traj = rk.Trajectory(self.n)
        try:
            result = rk.Ruckig(self.n).calculate(inp, traj)
        except Exception as exc:  # noqa: BLE001 - ruckig's own error type: report it as ours
            raise ParameterError("waypoints", f"a segment ruckig cannot plan ({exc})",
                                 "reachable within the velocity, acceleration and jerk "
                                 "limits") from None
        if result not in (rk.Result.Working, rk.Result.Finished):
            raise ParameterError("waypoints", f"a segment ruckig cannot plan ({result})",
                                 "reachable within the limits")
        return traj

    @property
    def goal(self) -> np.ndarray:
        """The last waypoint."""
        return self.waypoints[-1].copy()

    @property
    def end(self) -> float:
        """When the last waypoint is reached [s] (:attr:`duration`)."""
        return self.duration

    @property
    def duration(self) -> float:
        """Time at which the last waypoint is reached [s]."""
        return float(self.starts[-1] + self._segments[-1].duration)

    def at(self, t: float) -> ReferenceSample:
        """Position, velocity and acceleration at ``t`` [s] (the last waypoint after the end)."""
        theta, dtheta, ddtheta = self.sample(np.array([t]))
        return ReferenceSample(theta[0], dtheta[0], ddtheta[0])

    def sample(self, t: np.ndarray) -> ReferenceSample:
        """The reference at every time of ``t``, from ruckig's jerk profiles, vectorized.

        Each segment is, per joint, seven phases of constant jerk; ruckig gives
        each phase's duration and jerk and the state where it starts, so the
        state at any time is a cubic in the time since its phase began.
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        out = np.empty((3, t.size, self.n))
        seg_of = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, None)
        for k, (seg, phases) in enumerate(zip(self._segments, self._phases, strict=True)):
            rows = np.flatnonzero(seg_of == k)
            if rows.size:
                local = np.clip(t[rows] - self.starts[k], 0.0, seg.duration)
                out[:, rows] = _phase_state(phases, local)
        return ReferenceSample(out[0], out[1], out[2])


def _waypoints(value: object) -> np.ndarray:
    """``value`` as a new float array of ``K >= 2`` finite waypoints within ``+-MAX_COORDINATE``.

    Raises:
        ParameterError: not such numbers (a :class:`~ivsrc.errors.ShapeError` for the shape).
    """
    w = _validate.array("waypoints", value, "rad")
    if w.ndim != 2 or w.shape[0] < 2:
        raise ShapeError("waypoints", (2, w.shape[-1] if w.ndim else 1), w.shape)
    if not np.all(np.isfinite(w)):
        raise ParameterError("waypoints", "non-finite values", "finite [rad]")
    if np.any(np.abs(w) > MAX_COORDINATE):
        raise ParameterError("waypoints", float(np.max(np.abs(w))),
                             f"within +-{MAX_COORDINATE:g} [rad or m]")
    return w


def _phases(traj: Any) -> dict[str, np.ndarray]:
    """One segment's jerk profiles as arrays, shape ``(n, 7)`` (``begin`` and ``end`` times)."""
    profiles = traj.profiles[0]
    dur = np.array([list(p.t) for p in profiles])
    ends = np.cumsum(dur, axis=1)
    arrays = {"begin": ends - dur, "end": ends, "j": np.array([list(p.j) for p in profiles]),
              **{x: np.array([list(getattr(p, x))[:7] for p in profiles]) for x in "avp"}}
    return {k: np.ascontiguousarray(v, dtype=float) for k, v in arrays.items()}


def _phase_state(ph: dict[str, np.ndarray], local: np.ndarray) -> np.ndarray:
    """``(p, v, a)`` of every joint at times ``local`` from the segment's start: ``(3, T, n)``."""
    out = np.empty((3, local.size, ph["end"].shape[0]))
    _kernels.jerk_phases(np.ascontiguousarray(local), ph["begin"], ph["end"], ph["j"], ph["a"],
                         ph["v"], ph["p"], out)
    return out

r"""The ideal sliding ("predicted") trajectory, known before the motion.

While :math:`s = 0` each joint's error :math:`e = \theta_d - \theta` solves Eq. (8),
:math:`\ddot e + K_p \dot e + K_I e = 0`, from the error and its rate at the instant the
surface was seeded (Eq. 7), so the joint follows

.. math::

   q_s^*(t) = \theta_d(t) - e^*(t) \tag{8, 9}

in closed form (:func:`ivsrc.control.surface.error_responses`). The paper
seeds once, at ``t = 0``. A controller that re-seeds a joint's surface later
(anti-windup after saturation) starts a new *segment* for that joint from
its state at that instant: a :class:`Prediction` holds every joint's
segments, and the trajectory at time ``t`` is the one of the segment in
force. The prediction belongs to the controller that seeds it; the
simulator only records it.

Continuous joints: the error is wrapped the short way, so the predicted
coordinates are shifted by the multiple of ``2 pi`` that makes them start at
the joint's coordinate (a segment's ``shift``, 0 for every other joint).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from .. import _validate
from ..errors import ParameterError
from .reference import ConstantReference, Reference
from .surface import IntegralSlidingSurface, error_responses

__all__ = ["PredictedTrajectory", "Segment", "Prediction", "predict_trajectory"]


@dataclass(frozen=True)
class PredictedTrajectory:
    """The ideal sliding trajectory ``q_s*(t)`` at given times.

    Attributes:
        t: Times [s], shape ``(T,)``.
        theta: Predicted joint coordinates ``q_s*`` [rad], shape ``(T, n)``.
        v: Predicted velocities [rad/s], shape ``(T, n)``.
        a: Predicted accelerations [rad/s^2], shape ``(T, n)``.
        target: The reference at the last time, in the prediction's
            coordinates [rad], shape ``(n,)`` (the target ``qd`` for regulation).
    """

    t: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    a: np.ndarray
    target: np.ndarray


@dataclass(frozen=True)
class Segment:
    """One joint's prediction from ``t0`` on: Eq. (8) from ``(e0, de0)``.

    Attributes:
        t0: Start [s] (the sample where the surface was seeded).
        e0: Error ``theta_d - theta`` there [rad].
        de0: Error rate ``dtheta_d - dtheta`` there [rad/s].
        shift: Multiple of ``2 pi`` added to the predicted coordinate (continuous joints).
    """

    t0: float
    e0: float
    de0: float
    shift: float = 0.0


class Prediction:
    """Every joint's prediction segments on one reference.

    Args:
        surfaces: One surface per joint.
        reference: The reference ``theta_d(t)``.
    """

    def __init__(self, surfaces: Sequence[IntegralSlidingSurface], reference: Reference) -> None:
        self.n = len(surfaces)
        self.reference = reference
        self._kp = np.array([s.kp for s in surfaces])
        self._ki = np.array([s.ki for s in surfaces])
        self._segments: list[list[Segment]] = [[] for _ in range(self.n)]

    @classmethod
    def from_start(cls, surfaces: Sequence[IntegralSlidingSurface], reference: Reference,
                   theta0: np.ndarray, v0: np.ndarray, t0: float = 0.0) -> Prediction:
        """The prediction of a motion from ``(theta0, v0)`` at ``t0`` (every joint seeded there).

        Args:
            surfaces: One surface per joint.
            reference: The reference ``theta_d(t)``.
            theta0: Joint coordinates at ``t0`` [rad].
            v0: Velocities at ``t0`` [rad/s].
            t0: Start [s].
        """
        pred = cls(surfaces, reference)
        theta_d, dtheta_d, _ = reference.at(t0)
        for i in range(pred.n):
            pred.seed(i, Segment(float(t0), float(theta_d[i] - theta0[i]),
                                 float(dtheta_d[i] - v0[i])))
        return pred

    @property
    def segments(self) -> tuple[tuple[Segment, ...], ...]:
        """Per joint, its segments in time order."""
        return tuple(tuple(seg) for seg in self._segments)

    def first(self) -> Prediction:
        """The prediction made before the motion: every joint's first segment only."""
        out = Prediction.__new__(Prediction)
        out.n, out.reference, out._kp, out._ki = self.n, self.reference, self._kp, self._ki
        out._segments = [seg[:1] for seg in self._segments]
        return out

    @property
    def started(self) -> bool:
        """Whether every joint has a segment."""
        return all(self._segments)

    def clear(self) -> None:
        """Forget every segment (a new motion)."""
        for seg in self._segments:
            seg.clear()

    def seed(self, joint: int, segment: Segment) -> None:
        """Start ``segment`` on ``joint`` (it must not start before the joint's last one)."""
        seg = self._segments[joint]
        if seg and segment.t0 < seg[-1].t0:
            raise ParameterError("segment.t0", segment.t0, f">= {seg[-1].t0} [s], the start "
                                 "of the joint's previous segment")
        seg.append(segment)

    def trajectory(self, t: np.ndarray) -> PredictedTrajectory:
        """The predicted trajectory at times ``t`` [s] (each in some segment of every joint).

        Raises:
            ParameterError: a joint has no segment, or ``t`` is not a 1-D array
                of finite times at or after the first segment.
        """
        if not self.started:
            raise ParameterError("prediction", "not seeded",
                                 "seeded: reset() and step() the controller before asking for it")
        t = _times(t, min(seg[0].t0 for seg in self._segments))
        e = np.empty((t.size, self.n))
        de, dde, shift = np.empty_like(e), np.empty_like(e), np.zeros(self.n)
        firsts = [segments[0] for segments in self._segments]
        if all(len(seg) == 1 and seg[0].t0 == firsts[0].t0 for seg in self._segments):
            # One segment per joint, from one instant (regulation, a start): all joints
            # in one element-wise call, the same numbers as joint by joint.
            e, de, dde = error_responses(np.maximum(t - firsts[0].t0, 0.0), self._kp, self._ki,
                                         np.array([s.e0 for s in firsts]),
                                         np.array([s.de0 for s in firsts]))
            e, de, dde = (x.reshape(t.size, self.n) for x in (e, de, dde))
            shift[:] = [s.shift for s in firsts]
            return self._trajectory(t, e, de, dde, shift)
        for i, segments in enumerate(self._segments):
            for k, seg in enumerate(segments):
                end = segments[k + 1].t0 if k + 1 < len(segments) else math.inf
                rows = (t >= seg.t0) & (t < end) if k else t < end
                out = error_responses(np.maximum(t[rows] - seg.t0, 0.0), self._kp[i:i + 1],
                                      self._ki[i:i + 1],
                                      np.array([seg.e0]), np.array([seg.de0]))
                e[rows, i], de[rows, i], dde[rows, i] = (x.reshape(-1) for x in out)
            shift[i] = segments[-1].shift
        return self._trajectory(t, e, de, dde, shift)

    def _trajectory(self, t: np.ndarray, e: np.ndarray, de: np.ndarray, dde: np.ndarray,
                    shift: np.ndarray) -> PredictedTrajectory:
        """``q_s* = theta_d - e`` (and its derivatives) from the error responses."""
        theta_d, dtheta_d, ddtheta_d = self.reference.sample(t)
        theta = theta_d - e
        theta += _row_shifts(self._segments, t)
        return PredictedTrajectory(t=t.copy(), theta=theta, v=dtheta_d - de, a=ddtheta_d - dde,
                                   target=theta_d[-1] + shift)


def _times(t: np.ndarray, first: float) -> np.ndarray:
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(t < first):
        raise ParameterError("t", "array", f"a non-empty 1-D array of finite times >= {first:g} "
                                           "[s]")
    return t


def _row_shifts(segments: list[list[Segment]], t: np.ndarray) -> np.ndarray | float:
    if not any(seg.shift for joint in segments for seg in joint):
        return 0.0
    out = np.zeros((t.size, len(segments)))
    for i, joint in enumerate(segments):
        for k, seg in enumerate(joint):
            out[t >= seg.t0 if k else slice(None), i] = seg.shift
    return out


def predict_trajectory(surfaces: Sequence[IntegralSlidingSurface], theta0: _validate.ArrayLike,
                       target: _validate.ArrayLike | Reference, t: np.ndarray,
                       v0: _validate.ArrayLike | None = None) -> PredictedTrajectory:
    """Closed-form ideal sliding trajectory of every joint from ``t = 0`` (Eqs. 8-9).

    Args:
        surfaces: One surface per joint.
        theta0: Initial joint coordinates [rad], length n.
        target: Reference ``qd`` [rad], length n, or any :class:`.Reference`.
        t: Times [s] from the start, >= 0.
        v0: Initial velocities [rad/s] (default zero).

    Returns:
        The :class:`PredictedTrajectory` ``q_s* = theta_d - e``.
    """
    n = len(surfaces)
    start = _validate.vector("theta0", theta0, n, unit="rad")
    ref = (target if isinstance(target, Reference)
           else ConstantReference(cast(np.ndarray, target), n))
    if ref.n != n:
        raise ParameterError("target", f"a reference of {ref.n} joints", f"one of {n} joints")
    dq0 = np.zeros(n) if v0 is None else _validate.vector("v0", v0, n, unit="rad/s")
    return Prediction.from_start(surfaces, ref, start, dq0).trajectory(t)

"""The arm controller: per-joint IVSRC loops plus the time-delay observer.

A controller sees only sampled measurements ``(t, q, v)`` and returns the
torque to hold until the next sample; it never touches the plant. The
:class:`Controller` protocol is what :func:`ivsrc.simulate.simulate` needs,
so baselines sit beside :class:`IVSRC` on the same simulator.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from . import _validate
from .errors import ParameterError
from .loop import JointLoop, LoopBank
from .observer import TimeDelayObserver
from .parameters import ParameterSet, build_model
from .robot import Robot
from .surface import (
    IntegralSlidingSurface,
    PredictedTrajectory,
    per_joint_surfaces,
    predict_trajectory,
)

__all__ = ["Controller", "IVSRC", "surfaces_from_poles"]


@runtime_checkable
class Controller(Protocol):
    """What the simulator needs of a controller.

    Attributes:
        h: Sample time [s].
        target: Reference joint coordinates ``qd`` [rad].
    """

    h: float
    target: np.ndarray

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Prepare for a motion starting at configuration ``q0``, velocity ``v0``."""

    def step(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque [N m] to hold over the next sample, from the measurement at ``t``."""

    @property
    def surface_values(self) -> np.ndarray | None:
        """Sliding-surface value per joint at the last step [rad/s], or None.

        May be a read-only view that the next ``step`` overwrites.
        """

    def prediction(self, t: np.ndarray) -> PredictedTrajectory | None:
        """Trajectory predicted before the motion, at times ``t``, or None."""


def surfaces_from_poles(poles: _validate.ArrayLike, n: int, *,
                        zero_surface_start: bool = True) -> list[IntegralSlidingSurface]:
    """One double-pole surface per joint.

    Args:
        poles: Double-pole magnitudes [1/s], > 0; one value or one per joint.
        n: Number of joints.
        zero_surface_start: ``X0(0)`` of Eq. (7) (True) or 0.
    """
    p = _validate.vector("pole", poles, n, unit="1/s", broadcast=True, low=0.0)
    return [IntegralSlidingSurface.from_double_pole(float(x),
                                                    zero_surface_start=zero_surface_start)
            for x in p]


class IVSRC:
    """Integral Variable Structure Regulation Controller (paper Eqs. 25-33).

    Per joint, a :class:`~ivsrc.loop.JointLoop` turns the sampled error into
    an acceleration command ``v_i``; the :class:`~ivsrc.observer.TimeDelayObserver`
    maps the commands to torque, ``tau = tau(t-h) + J_N (v - qdd_est)``.

    Args:
        robot: The robot (its model is the URDF's parameters).
        target: Reference ``qd`` [rad], one per controlled joint.
        surfaces: One surface per joint, or one for all.
        kx1: Linear switching gain(s) [1/s], > 0.
        kx2: Continuous switching gain(s) [rad/s^2], > 0.
        delta: Boundary layer(s) [rad/s], > 0.
        h: Sample time [s], > 0.
        nominal: Parameters the controller believes (default: the URDF's).
        frozen_inertia_at: Joint coordinates at which ``J_N`` is frozen;
            default ``None`` evaluates it at every measured configuration.
    """

    def __init__(self, robot: Robot, target: _validate.ArrayLike, *,
                 surfaces: IntegralSlidingSurface | Sequence[IntegralSlidingSurface],
                 kx1: _validate.ArrayLike = 20.0, kx2: _validate.ArrayLike = 10.0,
                 delta: _validate.ArrayLike = 0.05, h: float = 0.002,
                 nominal: ParameterSet | None = None,
                 frozen_inertia_at: _validate.ArrayLike | None = None) -> None:
        n = robot.nv
        self.robot = robot
        self.h = _validate.scalar("h", h, unit="s", low=0.0)
        self.target = _validate.vector("target", target, n, unit="rad")
        surfaces = per_joint_surfaces(surfaces, n)
        self._bank = LoopBank(surfaces, kx1, kx2, delta, self.h)
        self.loops: tuple[JointLoop, ...] = tuple(JointLoop._view(self._bank, i)
                                                  for i in range(n))
        frozen_q = None
        if frozen_inertia_at is not None:
            frozen_q = robot.configuration(
                _validate.vector("frozen_inertia_at", frozen_inertia_at, n, unit="rad"))
        self.nominal_model = build_model(robot, nominal)
        self.observer = TimeDelayObserver(self.nominal_model, self.h, frozen_q)
        self._continuous = robot.continuous
        self._any_continuous = bool(self._continuous.any())
        self._flat = robot.model.nq == robot.model.nv
        self._q0: np.ndarray | None = None
        self._v0: np.ndarray | None = None
        self._x1 = np.empty(n)
        self._x2 = np.empty(n)
        self._accel = np.empty(n)

    @property
    def surfaces(self) -> list[IntegralSlidingSurface]:
        """The joints' surfaces, in joint order."""
        return [loop.surface for loop in self.loops]

    @property
    def surface_values(self) -> np.ndarray:
        """Surface values ``s`` [rad/s] at the last step.

        A read-only view, overwritten by the next :meth:`step`: copy it to keep
        it (the simulator copies it into its record, once).
        """
        view = self._bank.s.view()
        view.flags.writeable = False
        return view

    def _errors(self, q: np.ndarray, v: np.ndarray) -> None:
        ang = q if self._flat else self.robot.angles(q)
        np.subtract(self.target, ang, out=self._x1)
        if self._any_continuous:
            c = self._continuous
            self._x1[c] = (self._x1[c] + np.pi) % (2.0 * np.pi) - np.pi
        np.negative(v, out=self._x2)

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Start a motion at configuration ``q0`` (length nq) and velocity ``v0``.

        The loops' integral states are set at the next :meth:`step`, from the
        measurement there (Eq. 7); the observer's first sample uses the nominal
        generalized force at ``(q0, v0)``.
        """
        q0 = _validate.vector("q0", q0, self.robot.model.nq)
        v0 = _validate.vector("v0", v0, self.robot.nv, unit="rad/s")
        self._q0, self._v0 = q0, v0
        self._bank.reset()
        self.observer.reset(q0, v0)

    def step(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque [N m] from the measurement ``(q, v)`` at time ``t`` [s].

        The hot path: no validation here (:meth:`reset` validated the start,
        and a simulator passes its own arrays).
        """
        self._errors(q, v)
        self._bank.command(self._x1, self._x2, self._accel)
        return self.observer.torque(q, v, self._accel)

    def prediction(self, t: np.ndarray) -> PredictedTrajectory:
        """Ideal sliding trajectory from the state given to :meth:`reset` (Eqs. 8-9).

        Raises:
            ParameterError: :meth:`reset` has not been called.
        """
        if self._q0 is None or self._v0 is None:
            raise ParameterError("controller", "not reset",
                                 "reset(q0, v0) before asking for a prediction")
        self._errors(self._q0, self._v0)
        q0 = self.robot.angles(self._q0)
        # q0 + X1(0) is the target itself, or for a continuous joint the
        # target's copy that the wrapped error steers to (the short way round).
        return predict_trajectory(self.surfaces, q0, q0 + self._x1, t, self._v0)

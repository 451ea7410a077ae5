"""Baseline controllers the paper argues against, on the same sampled loop.

Each is a :class:`~ivsrc.controller.Controller`: it sees only the sampled
measurement and returns a torque held over the next sample. Tuned by
:func:`matched_baselines` so that their nominal response is as fast as a
given IVSRC surface (see there for how).

- :class:`ConventionalSMC`: ``s = X2 + lambda X1`` (no integral, so
  ``s(0) = lambda X1(0) != 0``: a reaching phase), the same boundary-layer
  switching ``kx1 s + kx2 s/(|s| + delta)`` and the same time-delay
  observer as IVSRC, so only the surface differs.
- Integral SMC with ``X0(0) = 0`` is :class:`~ivsrc.controller.IVSRC` with
  ``zero_surface_start=False`` surfaces (:func:`integral_smc`).
- :class:`PDGravity`: ``tau = Kp (qd - q) - Kd dq + g_N(q)``.
- :class:`ComputedTorque`: ``tau = M_N(q) (Kp e + Kd de) + h_N(q, dq)`` on the
  nominal model, one ``rnea`` call (``rnea(q, dq, a) = M a + h``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from . import _validate
from .controller import IVSRC
from .observer import TimeDelayObserver
from .parameters import ParameterSet, build_model
from .robot import Robot
from .surface import IntegralSlidingSurface, PredictedTrajectory

__all__ = ["ConventionalSMC", "PDGravity", "ComputedTorque", "integral_smc",
           "first_order_rate_matching"]


class _Regulator:
    """Shared plumbing: target, errors from the measurement, no prediction."""

    def __init__(self, robot: Robot, target: _validate.ArrayLike, h: float) -> None:
        self.robot = robot
        self.h = _validate.scalar("h", h, unit="s", low=0.0)
        self.target = _validate.vector("target", target, robot.nv, unit="rad")
        self._flat = robot.model.nq == robot.model.nv

    def _angles(self, q: np.ndarray) -> np.ndarray:
        return q if self._flat else self.robot.angles(q)

    @property
    def surface_values(self) -> np.ndarray | None:
        """No sliding surface."""
        return None

    def prediction(self, t: np.ndarray) -> PredictedTrajectory | None:
        """No trajectory is predicted before the motion."""
        return None


class ConventionalSMC(_Regulator):
    """Sliding mode control on ``s = X2 + lambda X1`` with the time-delay observer.

    Args:
        robot: The robot.
        target: Reference ``qd`` [rad].
        lam: Surface slope ``lambda`` [1/s] (scalar or per joint), > 0.
        kx1: Linear switching gain [1/s].
        kx2: Continuous switching gain [rad/s^2].
        delta: Boundary layer [rad/s].
        h: Sample time [s].
        nominal: Parameters the controller believes.
    """

    def __init__(self, robot: Robot, target: _validate.ArrayLike, *,
                 lam: _validate.ArrayLike, kx1: _validate.ArrayLike = 20.0,
                 kx2: _validate.ArrayLike = 10.0, delta: _validate.ArrayLike = 0.05,
                 h: float = 0.002, nominal: ParameterSet | None = None) -> None:
        super().__init__(robot, target, h)
        n = robot.nv
        self.lam = _validate.vector("lam", lam, n, unit="1/s", broadcast=True, low=0.0)
        self.kx1 = _validate.vector("kx1", kx1, n, unit="1/s", broadcast=True, low=0.0)
        self.kx2 = _validate.vector("kx2", kx2, n, unit="rad/s^2", broadcast=True, low=0.0)
        self.delta = _validate.vector("delta", delta, n, unit="rad/s", broadcast=True, low=0.0)
        self.observer = TimeDelayObserver(build_model(robot, nominal), self.h)
        self._s = np.zeros(n)

    @property
    def surface_values(self) -> np.ndarray:
        """``s = X2 + lambda X1`` at the last step [rad/s] (read-only view)."""
        view = self._s.view()
        view.flags.writeable = False
        return view

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Start at ``(q0, v0)``; the observer's first sample is the nominal force."""
        self.observer.reset(q0, v0)

    def step(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque [N m] for the measurement at ``t``."""
        x1 = self.target - self._angles(q)
        x2 = -v
        s = self._s
        np.multiply(self.lam, x1, out=s)
        s += x2
        accel = self.lam * x2 + self.kx1 * s + self.kx2 * s / (np.abs(s) + self.delta)
        return self.observer.torque(q, v, accel)


class _GainRegulator(_Regulator):
    """A regulator with per-joint ``kp``, ``kd`` and a nominal model of its own."""

    _units = ("", "")

    def __init__(self, robot: Robot, target: _validate.ArrayLike, *, kp: _validate.ArrayLike,
                 kd: _validate.ArrayLike, h: float = 0.002,
                 nominal: ParameterSet | None = None) -> None:
        super().__init__(robot, target, h)
        n = robot.nv
        self.kp = _validate.vector("kp", kp, n, unit=self._units[0], broadcast=True, low=0.0)
        self.kd = _validate.vector("kd", kd, n, unit=self._units[1], broadcast=True, low=0.0)
        self._model = build_model(robot, nominal)
        self._data = self._model.createData()

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Nothing to remember between samples."""


class PDGravity(_GainRegulator):
    """Joint PD with gravity compensation from the nominal model.

    Args:
        robot: The robot.
        target: Reference ``qd`` [rad].
        kp: Stiffness per joint [N m/rad], > 0.
        kd: Damping per joint [N m s/rad], > 0.
        h: Sample time [s].
        nominal: Parameters the controller believes.
    """

    _units = ("N m/rad", "N m s/rad")

    def step(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque [N m] for the measurement at ``t``."""
        tau = pin.computeGeneralizedGravity(self._model, self._data, q)
        tau += self.kp * (self.target - self._angles(q))
        tau -= self.kd * v
        return tau


class ComputedTorque(_GainRegulator):
    """Computed torque on the nominal model: ``tau = rnea_N(q, dq, Kp e + Kd de)``.

    Args:
        robot: The robot.
        target: Reference ``qd`` [rad].
        kp: Outer-loop stiffness [1/s^2], > 0 (scalar or per joint).
        kd: Outer-loop damping [1/s], > 0.
        h: Sample time [s].
        nominal: Parameters the controller believes.
    """

    _units = ("1/s^2", "1/s")

    def step(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque [N m] for the measurement at ``t``."""
        accel = self.kp * (self.target - self._angles(q)) - self.kd * v
        return pin.rnea(self._model, self._data, q, v, accel)


def integral_smc(robot: Robot, target: _validate.ArrayLike,
                 surfaces: Sequence[IntegralSlidingSurface], **kwargs: object) -> IVSRC:
    """Integral sliding mode with the conventional ``X0(0) = 0`` (reaching phase, overshoot)."""
    zero = [IntegralSlidingSurface(s.kp, s.ki, zero_surface_start=False) for s in surfaces]
    return IVSRC(robot, target, surfaces=zero, **kwargs)  # type: ignore[arg-type]


def first_order_rate_matching(surface: IntegralSlidingSurface, fraction: float = 0.02) -> float:
    """``lambda`` whose first-order decay ``exp(-lambda t)`` settles when the surface does.

    The settling time is when ``|e(t)|/|e(0)|`` (from rest) last exceeds
    ``fraction``; ``lambda = -ln(fraction) / t_settle``.
    """
    t = np.linspace(0.0, 40.0 / (-max(p.real for p in surface.poles)), 200001)
    e = np.abs(surface.error_response(t, 1.0, 0.0)[0])
    t_settle = float(t[np.flatnonzero(e > fraction)[-1] + 1])
    return -math.log(fraction) / t_settle

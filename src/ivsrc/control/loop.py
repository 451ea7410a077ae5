r"""Per-joint IVSRC loops: one joint's surface, switching term and integral state.

Each joint ``i`` runs its own loop (:doc:`docs/conventions.md </conventions>`, last open
point; paper Eqs. 31-33). From the sampled errors :math:`X_1 = \theta_d - \theta`
and :math:`X_2 = \dot\theta_d - \dot\theta` and the reference acceleration
:math:`\ddot\theta_d` it returns the acceleration command

.. math::

   v = \ddot\theta_d + K_p X_2 + K_I X_1 + k_{x1} s + k_{x2} \sigma, \qquad
   \sigma = \frac{s}{\lvert s \rvert + \delta}

(the modified equivalent control of Eq. 32 as corrected by errata 3, plus
the continuous switching term of Eq. 33 divided by ``J_N``, which the
observer multiplies back). For regulation ``ddtheta_d = 0``.

Discretization of the integral state ``X0`` (the one choice that decides
whether the sampled loop follows the prediction): the trapezoidal rule
:math:`X_0[k] = X_0[k-1] + \tfrac{h}{2} \left(X_1[k-1] + X_1[k]\right)`. Under the zero-order hold
the plant's acceleration is nearly constant over a sample, so ``X1`` is
nearly quadratic in time and the trapezoid is exact to ``O(h^3)`` per
step; the rectangle rule ``X0 += h X1`` lags by ``h X1 / 2``, which the loop
turns into a steady surface offset ``KI h X1(0) / 2`` (0.057 rad/s on the
paper's arm) and about 0.1 deg of deviation from the prediction.

Joints are independent by construction: all operations are element-wise.
The arm controller keeps every joint's numbers in one :class:`LoopBank` of
arrays (for speed); each :class:`JointLoop` is the one place a joint's gains
and state live, as a view onto its slot of that bank.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import _validate
from ..errors import ParameterError
from . import _kernels
from .surface import IntegralSlidingSurface, per_joint_surfaces
from .switching import NO_TERM, SwitchingLaw, switching_law

__all__ = ["JointLoop", "LoopBank"]


class LoopBank:
    """The loops of several joints as arrays (element-wise, so independent).

    Args:
        surfaces: One :class:`~ivsrc.control.surface.IntegralSlidingSurface` per joint.
        kx1: Linear switching gains ``kx1`` [1/s], >= 0; scalar or per joint.
        kx2: Continuous switching gains ``kx2`` [rad/s^2], >= 0.
        delta: Boundary-layer widths ``delta`` [rad/s], > 0.
        h: Sample time [s], > 0.
        switching: The switching law (:mod:`ivsrc.control.switching`; default the paper's).
    """

    def __init__(self, surfaces: Sequence[IntegralSlidingSurface],
                 kx1: _validate.ArrayLike, kx2: _validate.ArrayLike,
                 delta: _validate.ArrayLike, h: float,
                 switching: str | SwitchingLaw = "paper") -> None:
        n = len(surfaces) if isinstance(surfaces, Sequence) else 0
        if n == 0:
            raise ParameterError("surfaces", surfaces, "a non-empty list of IntegralSlidingSurface")
        self.surfaces = tuple(per_joint_surfaces(surfaces, n))
        self.n = n
        self.h = _validate.scalar("h", h, unit="s", low=0.0)
        self._half_h = 0.5 * self.h
        self.special = np.array([s.zero_surface_start for s in self.surfaces])
        self.law = switching_law(switching)
        # The kernel runs a built-in law; any other is added in numpy after it.
        self._python_law = self.law.code is None
        code = NO_TERM if self.law.code is None else self.law.code
        # One array of gains and one of states (rows are the named views below),
        # so the compiled kernel takes two arguments instead of eight.
        self.gains = np.array([
            [s.kp for s in self.surfaces], [s.ki for s in self.surfaces],
            _validate.vector("kx1", kx1, n, unit="1/s", broadcast=True, low=0.0,
                             low_open=False),
            _validate.vector("kx2", kx2, n, unit="rad/s^2", broadcast=True, low=0.0,
                             low_open=False),
            _validate.vector("delta", delta, n, unit="rad/s", broadcast=True, low=0.0),
            np.full(n, float(code))])
        self.kp, self.ki, self.kx1, self.kx2, self.delta, _ = self.gains
        self.state = np.zeros((3, n))
        self.x0, self.x1_prev, self.s = self.state
        self.started = np.zeros(n, dtype=bool)
        self._hold = np.zeros(n, dtype=bool)
        self._all_started = False

    def surface(self, i: int) -> IntegralSlidingSurface:
        """Joint ``i``'s surface (the object it was given)."""
        return self.surfaces[i]

    def loop(self, i: int) -> JointLoop:
        """Joint ``i``'s :class:`JointLoop`, a view onto slot ``i`` of this bank."""
        return JointLoop._view(self, i)

    def reset(self) -> None:
        """Forget the integral state; the next command starts every joint anew."""
        self.started[:] = False
        self._all_started = False

    def reset_one(self, i: int) -> None:
        """Forget joint ``i``'s integral state; its next command restarts at ``X0(0)``."""
        self.started[i] = False
        self._all_started = False

    def reseed_one(self, i: int) -> None:
        """Re-seed joint ``i`` at its next command so that ``s = 0`` there (Eq. 7 at that instant).

        The anti-windup of a limited joint: its integral state follows the
        state instead of integrating an error the actuator cannot remove.
        """
        self.reset_one(i)
        self._hold[i] = True

    def command(self, x1: np.ndarray, x2: np.ndarray, acc_d: np.ndarray,
                out: np.ndarray) -> np.ndarray:
        """Acceleration commands ``v`` [rad/s^2] of all joints into ``out``.

        Advances the integral state by one sample (on the first call after
        :meth:`reset`, sets it to ``X0(0)`` of Eq. 7 instead).

        Args:
            x1: ``X1 = theta_d - theta`` [rad].
            x2: ``X2 = dtheta_d - dtheta`` [rad/s].
            acc_d: Reference acceleration ``ddtheta_d`` [rad/s^2].
            out: Where the commands go.
        """
        if self._all_started:
            _kernels.loop_command(x1, x2, acc_d, self.gains, self._half_h, self.state, out)
            if self._python_law:
                out += self.law.term(self.s, self.kx1, self.kx2, self.delta)
            return out
        for i in range(self.n):
            out[i] = self.command_one(i, float(x1[i]), float(x2[i]), float(acc_d[i]))
        self._all_started = bool(self.started.all())
        return out

    def command_flat(self, ref: np.ndarray, theta: np.ndarray, v: np.ndarray,
                     out: np.ndarray, last: np.ndarray) -> bool:
        """:meth:`command` from the reference and the measured ``theta``, ``v`` directly.

        Args:
            ref: Rows ``theta_d, dtheta_d, ddtheta_d`` [rad, rad/s, rad/s^2], shape ``(3, n)``.
            theta: Measured joint coordinates [rad].
            v: Measured velocities [rad/s].
            out: Where the commands go.
            last: Shape ``(2, n)``: receives ``theta`` and ``v`` when they are used.

        Returns:
            False, with nothing written, when ``theta`` or ``v`` is not finite.

        The errors ``X1 = theta_d - theta`` and ``X2 = dtheta_d - v`` are formed
        inside the compiled kernel (the hot path of a flat configuration space),
        and so is the finite check.
        """
        if self._all_started:
            ok: bool = _kernels.loop_command_flat(ref, theta, v, self.gains, self._half_h,
                                                  self.state, out, last)
            if ok and self._python_law:
                out += self.law.term(self.s, self.kx1, self.kx2, self.delta)
            return ok
        if not (np.isfinite(theta).all() and np.isfinite(v).all()):
            return False
        last[0], last[1] = theta, v
        self.command(ref[0] - theta, ref[1] - v, ref[2], out)
        return True

    def _advance_one(self, i: int, x1: float, x2: float) -> None:
        if self.started[i]:
            self.x0[i] += 0.5 * self.h * (self.x1_prev[i] + x1)
            return
        surface = self.surface(i)
        self.x0[i] = (surface.zero_integral(x1, x2) if self._hold[i]
                      else surface.initial_integral(x1, x2))
        self._hold[i] = False
        self.started[i] = True

    def command_one(self, i: int, x1: float, x2: float, acc_d: float = 0.0) -> float:
        """Joint ``i``'s acceleration command [rad/s^2]; touches only slot ``i``."""
        self._advance_one(i, x1, x2)
        self.x1_prev[i] = x1
        s = x2 + self.kp[i] * x1 + self.ki[i] * self.x0[i]
        self.s[i] = s
        if self.law.code == 0:  # the paper's, in the kernel's order of operations
            return float(acc_d + self.kp[i] * x2 + self.ki[i] * x1 + self.kx1[i] * s
                         + self.kx2[i] * s / (abs(s) + self.delta[i]))
        term = self.law.term(np.array([s]), self.kx1[i:i + 1], self.kx2[i:i + 1],
                             self.delta[i:i + 1])
        return float(acc_d + self.kp[i] * x2 + self.ki[i] * x1 + float(np.asarray(term)[0]))


class JointLoop:
    """One joint's IVSRC loop: surface, switching gains and integral state.

    Created on its own (``JointLoop(surface, kx1, kx2, delta, h)``) it owns a
    one-joint bank; the loops of an :class:`~ivsrc.control.controller.IVSRC` are views
    onto the controller's bank, so setting ``ctrl.loops[1].kx1`` changes that
    joint and no other.

    Args:
        surface: The joint's integral sliding surface.
        kx1: Linear switching gain [1/s], >= 0.
        kx2: Continuous switching gain [rad/s^2], >= 0.
        delta: Boundary layer of ``sigma = s/(|s| + delta)`` [rad/s], > 0.
        h: Sample time [s], > 0.
    """

    __slots__ = ("_bank", "_i")

    def __init__(self, surface: IntegralSlidingSurface, kx1: float, kx2: float,
                 delta: float, h: float) -> None:
        self._bank = LoopBank([surface], kx1, kx2, delta, h)
        self._i = 0

    @classmethod
    def _view(cls, bank: LoopBank, i: int) -> JointLoop:
        loop = cls.__new__(cls)
        loop._bank, loop._i = bank, i
        return loop

    @property
    def surface(self) -> IntegralSlidingSurface:
        """The joint's integral sliding surface."""
        return self._bank.surface(self._i)

    def _set(self, name: str, value: float, unit: str) -> None:
        getattr(self._bank, name)[self._i] = _validate.scalar(
            name, value, unit=unit, low=0.0, low_open=name == "delta")

    @property
    def kx1(self) -> float:
        """Linear switching gain ``kx1`` [1/s]."""
        return float(self._bank.kx1[self._i])

    @kx1.setter
    def kx1(self, value: float) -> None:
        self._set("kx1", value, "1/s")

    @property
    def kx2(self) -> float:
        """Continuous switching gain ``kx2`` [rad/s^2]."""
        return float(self._bank.kx2[self._i])

    @kx2.setter
    def kx2(self, value: float) -> None:
        self._set("kx2", value, "rad/s^2")

    @property
    def delta(self) -> float:
        """Boundary layer ``delta`` [rad/s]."""
        return float(self._bank.delta[self._i])

    @delta.setter
    def delta(self, value: float) -> None:
        self._set("delta", value, "rad/s")

    @property
    def h(self) -> float:
        """Sample time [s]."""
        return self._bank.h

    @property
    def x0(self) -> float:
        """Integral state ``X0`` [rad s] after the last command."""
        return float(self._bank.x0[self._i])

    @property
    def s(self) -> float:
        """Surface value ``s`` [rad/s] at the last command."""
        return float(self._bank.s[self._i])

    def reset(self) -> None:
        """Forget the integral state; the next command restarts at ``X0(0)``."""
        self._bank.reset_one(self._i)

    def command(self, x1: float, x2: float, acc_d: float = 0.0) -> float:
        """Acceleration command ``v`` [rad/s^2] for one sample.

        Args:
            x1: Position error ``X1 = theta_d - theta`` [rad].
            x2: Velocity error ``X2 = dtheta_d - dtheta`` [rad/s].
            acc_d: Reference acceleration ``ddtheta_d`` [rad/s^2].
        """
        x1 = _validate.scalar("x1", x1, unit="rad")
        x2 = _validate.scalar("x2", x2, unit="rad/s")
        acc_d = _validate.scalar("acc_d", acc_d, unit="rad/s^2")
        return self._bank.command_one(self._i, x1, x2, acc_d)

    def __repr__(self) -> str:
        s = self.surface
        return (f"JointLoop(Kp={s.kp:g}, KI={s.ki:g}, kx1={self.kx1:g}, kx2={self.kx2:g}, "
                f"delta={self.delta:g}, h={self.h:g})")

r"""Time-delay estimation plus a law on an integral surface: what IVSRC's rivals share.

IVSRC's rivals that use the same time-delay estimate (:mod:`ivsrc.control.observer`)
differ from it only in the acceleration command they hand the observer. Each
is a :class:`TDELaw`: from the sampled errors ``X1 = theta_d - theta``,
``X2 = dtheta_d - dtheta`` and the integral state ``X0`` it forms the integral
surface of Eq. (6) and the command

.. math::
   :nowrap:

   \begin{align*}
   s &= X_2 + K_p X_1 + K_I X_0 \tag{6} \\
   v &= \ddot\theta_d + K_p X_2 + K_I X_1 + \mathrm{term}(s)
   \end{align*}

``term`` is the rival's (zero for time-delay control, super-twisting,
an adaptive switching gain). The integral state starts where ``s = 0``
(Eq. 7) and advances by the trapezoidal rule, as IVSRC's loops do
(:mod:`ivsrc.control.loop`), so with ``term = 0`` the command is IVSRC's with
``kx1 = kx2 = 0``: time-delay control on the integral surface.

The integral state is not re-seeded when a drive limits the torque (IVSRC's
anti-windup): the rivals run as they are published; the observer is still told
the torque that was applied.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence

import numpy as np

from .. import _validate
from ..constants import PAPER_H
from ..model.parameters import ParameterSet, build_model
from ..model.robot import Robot
from .observer import TDEObserverSpec
from .prediction import Prediction
from .reference import Reference
from .regulator import Regulator
from .spec import ObserverSpec
from .surface import IntegralSlidingSurface, per_joint_surfaces

__all__ = ["TDELaw"]


class TDELaw(Regulator):
    """A time-delay-estimation controller whose command is a law on an integral surface.

    Args:
        robot: The robot.
        target: Reference ``qd`` [rad], or any Reference (tracking).
        surfaces: One surface per joint (or one for all): ``Kp``, ``KI`` of the command.
        h: Sample time [s].
        nominal: Parameters the observer believes.
        prediction: What the run is scored against (default: its own ideal, the
            surfaces' from the first measurement; see
            :class:`~ivsrc.control.regulator.Regulator`).
        observer: The observer's spec (default: the paper's, bound to ``h``).
    """

    def __init__(self, robot: Robot, target: _validate.ArrayLike | Reference, *,
                 surfaces: IntegralSlidingSurface | Sequence[IntegralSlidingSurface],
                 h: float = PAPER_H, nominal: ParameterSet | None = None,
                 prediction: Prediction | None = None,
                 observer: ObserverSpec | None = None) -> None:
        super().__init__(robot, target, h, prediction)
        n = robot.nv
        self.surfaces = per_joint_surfaces(surfaces, n)
        self.kp = np.array([s.kp for s in self.surfaces])
        self.ki = np.array([s.ki for s in self.surfaces])
        self._zero_start = np.array([s.zero_surface_start for s in self.surfaces])
        if self._carried is None:  # its own ideal: the surfaces', from the first measurement
            self._carried = Prediction(self.surfaces, self.reference)
            self._seed_at_reset = True
        self.observer = (observer or TDEObserverSpec()).bind(robot, build_model(robot, nominal),
                                                             self.h)
        self._x0 = np.zeros(n)
        self._x1_prev = np.zeros(n)
        self._s = np.zeros(n)
        self._started = False

    @property
    def surface_values(self) -> np.ndarray:
        """``s = X2 + Kp X1 + KI X0`` at the last step [rad/s] (read-only view)."""
        view = self._s.view()
        view.flags.writeable = False
        return view

    @property
    def integral_state(self) -> np.ndarray:
        """``X0`` at the last step [rad s] (a copy)."""
        return self._x0.copy()

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Start at ``(q0, v0)``: the integral state and the law's state start at the next step."""
        self._seed(q0, v0)
        self.observer.reset(q0, v0)
        self._started = False
        self.restart()

    @abstractmethod
    def restart(self) -> None:
        """Forget the law's own state (its integrator, its adapted gain) for a new motion."""

    @abstractmethod
    def term(self, s: np.ndarray) -> np.ndarray:
        """The law's term [rad/s^2] at surface values ``s`` [rad/s]; advances its state by h."""

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The motion the errors are taken against at ``t`` [s] (default: the reference)."""
        return self.reference.at(t)

    def step(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque [N m] for the measurement at ``t`` [s]."""
        theta_d, dtheta_d, acc_d = self.desired(t)
        x1 = theta_d - self._theta(q)
        x2 = dtheta_d - v
        if self._started:
            self._x0 += 0.5 * self.h * (self._x1_prev + x1)
        else:  # Eq. (7): the integral state that makes s = 0 at the first sample
            self._x0[:] = np.where(self._zero_start, -(x2 + self.kp * x1) / self.ki, 0.0)
            self._started = True
        self._x1_prev[:] = x1
        s = self._s
        s[:] = x2 + self.kp * x1 + self.ki * self._x0
        accel = acc_d + self.kp * x2 + self.ki * x1 + self.term(s.copy())
        return self.observer.torque(q, v, accel)

    def applied(self, tau: np.ndarray) -> None:
        """Tell the observer the torque that was applied."""
        self.observer.applied(tau)

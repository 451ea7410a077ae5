r"""Observers: acceleration commands -> torque, estimating what the model misses.

The default is the paper's time-delay disturbance observer on the nominal
inertia ``J_N``, Eqs. (25)-(30) with errata 2: at sample :math:`t`

.. math::
   :nowrap:

   \begin{align*}
   \hat{\ddot q}(t) &= \frac{\dot q(t) - \dot q(t-h)}{h} \tag{27, errata 2} \\
   \tau(t) &= \tau(t-h) + J_N \left(v(t) - \hat{\ddot q}(t)\right) \tag{25, 26, 31-33}
   \end{align*}

where ``v`` stacks the joints' acceleration commands (:mod:`ivsrc.control.loop`).
``tau(t-h) - J_N qdd_est`` estimates everything but ``J_N qdd`` (gravity,
Coriolis, friction, payload, inertia error) from the previous sample.
``tau(t-h)`` is the torque that was *applied* over the last sample: the
controller tells the observer (:meth:`Observer.applied`), so a drive that
limits the command does not leave the estimate believing the command.

``J_N`` is the nominal model's mass matrix (CRBA) at the measured
configuration, or frozen at a given one. The product ``J_N x`` is computed
without forming ``J_N``: on a copy of the nominal model with gravity off,
``rnea(q, 0, x) = M(q) x`` exactly, in one call.

Friction the nominal model knows (viscous ``b_N``, Coulomb ``c_N``: its
``model.damping``, ``model.friction``, by default the URDF's) is fed forward,
and the estimate keeps only what is left::

    w(t)   = dq(t) + h v(t)                                  the velocity the command reaches
    tau(t) = [tau(t-h) - J_N qdd_est(t) - f_N(w(t-h))] + J_N v(t) + f_N(w(t))

with ``f_N(w) = b_N w + c_N sign(w)`` (``friction_velocity`` > 0: ``tanh(w /
friction_velocity)`` instead). That is the paper's torque plus the change of
the modelled friction since the last sample, so a known friction is met when
it changes instead of a sample late. It is taken at the end of the sample,
where the command has brought the velocity, because friction acts on the
velocity the joint has over the sample, not the one measured at its start:
on a light, heavily damped joint (z1's wrist: ``h b/J = 2.6`` at 2 ms) the
velocity changes within the sample as much as the whole motion's friction
torque is worth (:doc:`docs/friction.md </friction>` measures both choices). A nominal model
without friction gives the paper's observer, bit for bit.

At the first sample ``tau(t-h)`` and ``dq(t-h)`` do not exist; as the paper
leaves open (:doc:`docs/conventions.md </conventions>`: it computes ``tau_c(0)`` "off-line
from the model") they are the nominal model's generalized force at the
initial state, ``rnea_N(q0, dq0, 0)``, and ``dq(0)``.

A new observer is one subclass of :class:`Observer`
(``examples/custom_observer.py`` low-pass filters the estimate;
:class:`~ivsrc.control.filtered_observer.FilteredTimeDelayObserver` also
estimates the velocity the loops use, against measurement noise).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pinocchio as pin

from .. import _validate
from ..model.friction import friction_torque, model_friction
from . import _kernels
from .spec import ObserverSpec

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = ["Observer", "TimeDelayObserver", "TDEObserverSpec", "frozen_configuration"]


class Observer(ABC):
    """Turns the joints' acceleration commands into joint torques (an extension point).

    Attributes:
        h: The sample time [s] it was made for (a controller refuses an observer of
            another ``h``; an observer spec is bound to the controller's instead).
    """

    h: float

    @abstractmethod
    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Prepare for a motion from configuration ``q0`` (length nq), velocity ``v0``."""

    @abstractmethod
    def torque(self, q: np.ndarray, v: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """Torque [N m] to hold over the next sample.

        Args:
            q: Measured configuration (length ``nq``).
            v: Measured velocity [rad/s].
            accel: The loops' acceleration commands [rad/s^2].
        """

    @abstractmethod
    def applied(self, tau: np.ndarray) -> None:
        """Record the torque [N m] that was actually applied over the last sample."""

    def estimate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The velocity [rad/s] the loops and :meth:`torque` use, from the measured ``v``.

        The default is the measurement itself (the paper). An observer that
        filters the velocity overrides this; the controller calls it once per
        sample, before the loops, only when it is overridden.
        """
        return v


class TimeDelayObserver(Observer):
    """Time-delay estimation of the generalized disturbance, mapped by ``J_N``.

    Args:
        nominal: The nominal Pinocchio model (what the controller believes); its
            friction is fed forward (module docstring).
        h: Sample time [s], > 0.
        frozen_q: If given, ``J_N`` is frozen at this configuration
            (length ``nq``); otherwise it is evaluated at each measurement.
        friction_velocity: Regularization of the Coulomb friction fed forward [rad/s],
            >= 0 (0: ``sign``, the default plant's dry friction).
    """

    def __init__(self, nominal: pin.Model, h: float, frozen_q: np.ndarray | None = None,
                 friction_velocity: float = 0.0) -> None:
        _validate.instance("nominal", nominal, pin.Model,
                           "a pinocchio.Model (ivsrc.build_model(robot, parameters))")
        self.h = _validate.scalar("h", h, unit="s", low=0.0)
        self._inv_h = 1.0 / self.h
        self._model = pin.Model(nominal)
        self._data = self._model.createData()
        self._inertial = pin.Model(nominal)
        self._inertial.gravity = pin.Motion.Zero()
        self._idata = self._inertial.createData()
        self._zero_v = np.zeros(nominal.nv)
        nv = nominal.nv
        self._frozen: np.ndarray | None = None
        if frozen_q is not None:
            self._frozen = self.inertia(_validate.vector("frozen_q", frozen_q, nominal.nq))
        self.tau_prev = np.zeros(nv)
        self.v_prev = np.zeros(nv)
        self._acc = np.empty(nv)
        self._last: np.ndarray | None = None
        b, c = model_friction(nominal)
        #: The nominal friction fed forward, ``(b_N, c_N)`` (None: the model has none).
        self.friction: tuple[np.ndarray, np.ndarray] | None = (
            (b, c) if b.any() or c.any() else None)
        self.friction_velocity = _validate.scalar("friction_velocity", friction_velocity,
                                                  unit="rad/s", low=0.0, low_open=False)
        #: ``f_N(w(t-h))``, the friction fed forward at the last sample [N m].
        self.f_prev = np.zeros(nv)

    @property
    def inertial_model(self) -> pin.Model:
        """The nominal model with gravity off, so that ``rnea(q, 0, x) = J_N(q) x`` on it."""
        return self._inertial

    @property
    def frozen(self) -> bool:
        """Whether ``J_N`` is frozen at one configuration."""
        return self._frozen is not None

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """``J_N(q)``: the nominal CRBA mass matrix [kg m^2] (a new, symmetric array)."""
        if self._frozen is not None:
            return self._frozen.copy()
        return pin.crba(self._model, self._data, np.asarray(q, dtype=float)).copy()

    def inertia_times(self, q: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``J_N(q) x`` [N m] without forming ``J_N`` (frozen, or ``rnea(q, 0, x)``)."""
        if self._frozen is not None:
            return self._frozen @ x
        return pin.rnea(self._inertial, self._idata, q, self._zero_v, np.asarray(x, dtype=float))

    def generalized_force(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Nominal generalized force at rest acceleration, ``rnea_N(q, v, 0)`` [N m]."""
        return pin.rnea(self._model, self._data, q, v, self._zero_v)

    def modelled_friction(self, w: np.ndarray) -> np.ndarray:
        """The nominal friction ``f_N(w)`` [N m] at velocity ``w`` [rad/s] (zeros without one)."""
        if self.friction is None:
            return np.zeros(self._model.nv)
        return friction_torque(*self.friction, w, self.friction_velocity)

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Set ``tau(-h)`` to the nominal generalized force and ``dq(-h) = dq(0)``."""
        q0 = _validate.vector("q0", q0, self._model.nq)
        v0 = _validate.vector("v0", v0, self._model.nv, unit="rad/s")
        self.f_prev = self.modelled_friction(v0)
        self.tau_prev[:] = self.generalized_force(q0, v0) + self.f_prev
        self.v_prev[:] = v0
        self._last = None

    def torque(self, q: np.ndarray, v: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """Torque ``tau = tau(t-h) + J_N (accel - qdd_est)`` [N m]; advances one sample.

        Returns:
            A new array with the torque to hold until the next sample. Until
            told otherwise (:meth:`applied`), it is taken as applied.
        """
        acc = self._acc
        _kernels.acceleration_error(accel, v, self.v_prev, self._inv_h, acc)
        # inertia_times(q, acc), inline: this is the control step's hot path.
        if self._frozen is None:
            tau = pin.rnea(self._inertial, self._idata, q, self._zero_v, acc)
        else:
            tau = self._frozen @ acc
        _kernels.accumulate(tau, self.tau_prev)
        if self.friction is not None:
            # The modelled friction's change since the last sample, met now, at the
            # velocity the command reaches by the end of the sample.
            f = friction_torque(*self.friction, v + self.h * accel, self.friction_velocity)
            tau += f - self.f_prev
            self.tau_prev[:] = tau
            self.f_prev = f
        self._last = tau
        return tau

    def applied(self, tau: np.ndarray) -> None:
        """Use ``tau`` as ``tau(t-h)`` of the next sample (a no-op when it is the command)."""
        if tau is not self._last:
            self.tau_prev[:] = tau


def frozen_configuration(robot: Robot, frozen_at: tuple[float, ...] | None) -> np.ndarray | None:
    """The configuration (length ``nq``) of joint coordinates ``frozen_at`` [rad], or None."""
    if frozen_at is None:
        return None
    return robot.configuration(_validate.vector("observer.frozen_at", frozen_at, robot.nv,
                                                unit="rad"))


@dataclass(frozen=True)
class TDEObserverSpec(ObserverSpec):
    """The paper's time-delay observer, bound to its controller's nominal model and ``h``.

    Attributes:
        frozen_at: Joint coordinates [rad] at which ``J_N`` is frozen (None: at every
            measured configuration, the paper's).
        friction_velocity: Regularization of the nominal Coulomb friction fed forward
            [rad/s] (0: ``sign``).
    """

    kind: ClassVar[str] = "tde"
    frozen_at: tuple[float, ...] | None = None
    friction_velocity: float = 0.0

    def __post_init__(self) -> None:
        if self.frozen_at is not None:
            object.__setattr__(self, "frozen_at", tuple(_validate.vector(
                "observer.frozen_at", self.frozen_at, int(np.size(self.frozen_at)),
                unit="rad").tolist()))

    def bind(self, robot: Robot, model: pin.Model, h: float) -> TimeDelayObserver:
        """A :class:`TimeDelayObserver` on ``model`` at ``h`` [s]."""
        return TimeDelayObserver(model, h, frozen_configuration(robot, self.frozen_at),
                                 friction_velocity=self.friction_velocity)

"""The time-delay disturbance observer on the nominal inertia ``J_N``.

Paper Eqs. (25)-(30) with NOTES errata 2: at sample ``t``::

    qdd_est(t) = (dq(t) - dq(t-h)) / h                       (27, errata 2)
    tau(t)     = tau(t-h) + J_N (v(t) - qdd_est(t))          (25, 26, 31-33)

where ``v`` stacks the joints' acceleration commands (:mod:`ivsrc.loop`).
``tau(t-h) - J_N qdd_est`` estimates everything but ``J_N qdd`` (gravity,
Coriolis, friction, payload, inertia error) from the previous sample.

``J_N`` is the nominal model's mass matrix (CRBA) at the measured
configuration, or frozen at a given one. The product ``J_N x`` is computed
without forming ``J_N``: on a copy of the nominal model with gravity off,
``rnea(q, 0, x) = M(q) x`` exactly, in one call.

At the first sample ``tau(t-h)`` and ``dq(t-h)`` do not exist; as NOTES says
(the paper computes ``tau_c(0)`` "off-line from the model") they are the
nominal model's generalized force at the initial state,
``rnea_N(q0, dq0, 0)``, and ``dq(0)``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from . import _kernels, _validate

__all__ = ["TimeDelayObserver"]


class TimeDelayObserver:
    """Time-delay estimation of the generalized disturbance, mapped by ``J_N``.

    Args:
        nominal: The nominal Pinocchio model (what the controller believes).
        h: Sample time [s], > 0.
        frozen_q: If given, ``J_N`` is frozen at this configuration
            (length ``nq``); otherwise it is evaluated at each measurement.
    """

    def __init__(self, nominal: pin.Model, h: float, frozen_q: np.ndarray | None = None) -> None:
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

    @property
    def frozen(self) -> bool:
        """Whether ``J_N`` is frozen at one configuration."""
        return self._frozen is not None

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """``J_N(q)``: the nominal CRBA mass matrix, both triangles filled [kg m^2]."""
        if self._frozen is not None:
            return self._frozen.copy()
        m = pin.crba(self._model, self._data, np.asarray(q, dtype=float))
        return np.triu(m) + np.triu(m, 1).T

    def generalized_force(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Nominal generalized force at rest acceleration, ``rnea_N(q, v, 0)`` [N m]."""
        return pin.rnea(self._model, self._data, q, v, self._zero_v)

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Set ``tau(-h)`` to the nominal generalized force and ``dq(-h) = dq(0)``."""
        self.tau_prev[:] = self.generalized_force(q0, v0)
        self.v_prev[:] = v0

    def torque(self, q: np.ndarray, v: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """Torque ``tau = tau(t-h) + J_N (accel - qdd_est)`` [N m]; advances one sample.

        Args:
            q: Measured configuration (length ``nq``).
            v: Measured velocity [rad/s].
            accel: Acceleration command ``v`` of the loops [rad/s^2].

        Returns:
            A new array with the torque to hold until the next sample.
        """
        acc = self._acc
        _kernels.acceleration_error(accel, v, self.v_prev, self._inv_h, acc)
        if self._frozen is None:
            tau = pin.rnea(self._inertial, self._idata, q, self._zero_v, acc)
        else:
            tau = self._frozen @ acc
        tau += self.tau_prev
        self.tau_prev[:] = tau
        return tau

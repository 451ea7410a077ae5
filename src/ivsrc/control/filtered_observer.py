"""A noise-robust time-delay observer: velocity and disturbance estimates with a bandwidth.

The paper's observer (:class:`~ivsrc.control.observer.TimeDelayObserver`)
differentiates the measured velocity, ``qdd_est = (dq(t) - dq(t-h)) / h``,
and its loops use that velocity too: on an encoder whose velocity is a
backward difference, every count becomes a torque step of roughly
``J_N (1/h + Kp + kx1 + kx2/delta)`` times the velocity noise. This observer
keeps the time-delay estimate and adds two first-order filters from the
time-delay-control literature (:doc:`docs/sensors.md </sensors>` for the trade-off):

1. **Velocity** (``bandwidth``): an acceleration-aided complementary filter.
   Between samples the velocity is predicted from the acceleration the
   controller commanded (which the time-delay estimate makes the true one,
   up to the estimate's one-sample error); the measurement corrects the
   prediction with gain ``L = 1 - exp(-2 pi f h)``::

       dq_pred = dq_est(t-h) + h a(t-h)
       dq_est  = dq_pred + L (dq_meas - dq_pred)

   ``a(t-h)`` is the commanded acceleration, corrected by ``J_N^-1 (tau_applied
   - tau_commanded)`` when the drive limited the torque. The measurement
   noise is low-passed at ``f`` while the motion the controller commands
   passes without lag. The loops and ``qdd_est`` both use ``dq_est``.
2. **Disturbance** (``disturbance_bandwidth``): the estimate
   ``d = tau(t-h) - J_N qdd_est`` through ``d_f += a_d (d - d_f)``,
   ``tau = d_f + J_N v``. Less noise, but friction and payload changes are
   then seen with the filter's lag (default off).

With both bandwidths infinite it *is* the paper's observer, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pinocchio as pin

from .. import _validate
from .._choices import DEFAULT_OBSERVER_BANDWIDTH
from .observer import TimeDelayObserver, frozen_configuration
from .spec import ObserverSpec

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = ["FilteredTimeDelayObserver", "FilteredObserverSpec", "filter_gain",
           "DEFAULT_OBSERVER_BANDWIDTH"]


def filter_gain(bandwidth: float, h: float) -> float:
    """Gain ``1 - exp(-2 pi f h)`` of a first-order filter of ``bandwidth`` [Hz] at ``h`` [s].

    1 for an infinite bandwidth (no filter).
    """
    if math.isinf(bandwidth):
        return 1.0
    return 1.0 - math.exp(-2.0 * math.pi * bandwidth * h)


def _bandwidth(name: str, value: float | str) -> float:
    # A scenario's JSON writes an infinite bandwidth as "inf" (JSON has no infinity).
    if value == "inf" or (isinstance(value, (int, float)) and not isinstance(value, bool)
                          and value == math.inf):
        return math.inf
    return _validate.scalar(name, value, unit="Hz", low=0.0)


class FilteredTimeDelayObserver(TimeDelayObserver):
    """Time-delay estimation with a filtered velocity and (optionally) a filtered disturbance.

    Args:
        nominal: The nominal Pinocchio model.
        h: Sample time [s], > 0.
        bandwidth: Velocity filter bandwidth [Hz], > 0 (``inf``: the measured velocity).
        disturbance_bandwidth: Disturbance filter bandwidth [Hz], > 0 (``inf``: none).
        frozen_q: If given, ``J_N`` is frozen at this configuration (length ``nq``).
    """

    def __init__(self, nominal: pin.Model, h: float, bandwidth: float = math.inf, *,
                 disturbance_bandwidth: float = math.inf,
                 frozen_q: np.ndarray | None = None) -> None:
        super().__init__(nominal, h, frozen_q)
        self.bandwidth = _bandwidth("bandwidth", bandwidth)
        self.disturbance_bandwidth = _bandwidth("disturbance_bandwidth", disturbance_bandwidth)
        self.gain = filter_gain(self.bandwidth, self.h)
        self.disturbance_gain = filter_gain(self.disturbance_bandwidth, self.h)
        nv = nominal.nv
        self._v_est = np.zeros(nv)
        self._a_prev = np.zeros(nv)
        self._d_f = np.zeros(nv)
        self._q: np.ndarray | None = None

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """The paper's start, the velocity estimate at ``v0`` and no commanded acceleration yet."""
        super().reset(q0, v0)
        self._v_est[:] = v0
        self._a_prev[:] = 0.0
        # The filter holds the estimate of what the model misses (its friction fed forward).
        self._d_f[:] = self.tau_prev - self.modelled_friction(v0)
        self._q = None

    def estimate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``dq_est``: the prediction from the last acceleration, corrected by the measurement."""
        if self.gain == 1.0:
            self._v_est[:] = v
            return v
        pred = self._v_est + self.h * self._a_prev
        self._v_est[:] = pred + self.gain * (np.asarray(v, dtype=float) - pred)
        return self._v_est.copy()

    def torque(self, q: np.ndarray, v: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """The paper's torque on ``dq_est``, through the disturbance filter when it has one."""
        self._a_prev[:] = accel
        self._q = q
        if self.disturbance_gain == 1.0:
            return super().torque(q, v, accel)
        j_accel = self.inertia_times(q, accel)
        # d = tau(t-h) - J_N qdd_est - f_N(w(t-h)) = tau_paper - J_N accel - f_N(w(t)),
        # with tau_paper the parent's torque: what the model misses, filtered alone.
        f_now = self.modelled_friction(v + self.h * accel)
        d = super().torque(q, v, accel) - j_accel - f_now
        self._d_f += self.disturbance_gain * (d - self._d_f)
        tau = self._d_f + j_accel + f_now
        self.tau_prev[:] = tau
        self._last = tau
        return tau

    def applied(self, tau: np.ndarray) -> None:
        """``tau(t-h)``; a limited torque corrects the acceleration: ``a += J_N^-1 dtau``."""
        if tau is not self._last and self._last is not None and self._q is not None:
            self._a_prev += np.linalg.solve(self.inertia(self._q), tau - self._last)
        super().applied(tau)


@dataclass(frozen=True)
class FilteredObserverSpec(ObserverSpec):
    """The filtered time-delay observer, bound to its controller's nominal model and ``h``.

    Attributes:
        bandwidth: Velocity filter bandwidth [Hz], > 0 (``inf``: the measured velocity).
        disturbance_bandwidth: Disturbance filter bandwidth [Hz], > 0 (``inf``: none).
        frozen_at: Joint coordinates [rad] at which ``J_N`` is frozen (None: never).
    """

    kind: ClassVar[str] = "filtered"
    bandwidth: float = DEFAULT_OBSERVER_BANDWIDTH
    disturbance_bandwidth: float = math.inf
    frozen_at: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "bandwidth", _bandwidth("observer.bandwidth", self.bandwidth))
        object.__setattr__(self, "disturbance_bandwidth", _bandwidth(
            "observer.disturbance_bandwidth", self.disturbance_bandwidth))
        if self.frozen_at is not None:
            object.__setattr__(self, "frozen_at", tuple(_validate.vector(
                "observer.frozen_at", self.frozen_at, int(np.size(self.frozen_at)),
                unit="rad").tolist()))

    def bind(self, robot: Robot, model: pin.Model, h: float) -> FilteredTimeDelayObserver:
        """A :class:`FilteredTimeDelayObserver` on ``model`` at ``h`` [s]."""
        return FilteredTimeDelayObserver(model, h, self.bandwidth,
                                         disturbance_bandwidth=self.disturbance_bandwidth,
                                         frozen_q=frozen_configuration(robot, self.frozen_at))

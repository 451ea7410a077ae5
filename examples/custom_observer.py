"""A custom observer: a filtered time-delay estimate
=================================================

The time-delay estimate through a first-order low-pass filter.
The observer is one subclass of ``ivsrc.Observer`` (``reset``, ``torque``,
``applied``). It estimates the disturbance as the paper does,
``d = tau(t-h) - J_N qdd_est``, but smooths it, ``d_f += a (d - d_f)``,
before adding ``J_N v``: less noise, more lag. With ``a = 1`` it is the
paper's observer. Run: ``python examples/custom_observer.py``. The library's
own ``ivsrc.FilteredTimeDelayObserver`` also filters the velocity the loops
use, without lag (``docs/sensors.md``); this script shows how little a new
observer needs.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import ivsrc
from ivsrc.constants import PAPER_GAINS, PAPER_H, PAPER_POLE, PAPER_Q0, PAPER_TARGET


class LowPassTimeDelayObserver(ivsrc.Observer):
    """Time-delay estimation with a low-pass filter on the disturbance estimate.

    Args:
        nominal: The nominal Pinocchio model (``ivsrc.build_model(robot, nominal)``).
        h: Sample time [s].
        bandwidth: Cut-off frequency [Hz]; ``inf`` is the paper's observer.
    """

    def __init__(self, nominal: pin.Model, h: float, bandwidth: float) -> None:
        self.model, self.data = nominal, nominal.createData()
        self.h = h
        self.alpha = 1.0 if np.isinf(bandwidth) else 1.0 - np.exp(-2 * np.pi * bandwidth * h)
        self.tau_prev = np.zeros(nominal.nv)
        self.v_prev = np.zeros(nominal.nv)
        self.d_f = np.zeros(nominal.nv)

    def _inertia(self, q: np.ndarray) -> np.ndarray:
        return pin.crba(self.model, self.data, q)

    def reset(self, q0: np.ndarray, v0: np.ndarray) -> None:
        """Start from the nominal generalized force at the first measurement."""
        self.tau_prev = pin.rnea(self.model, self.data, q0, v0, np.zeros_like(v0))
        self.v_prev = np.array(v0, dtype=float)
        self.d_f = self.tau_prev.copy()

    def torque(self, q: np.ndarray, v: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """``tau = d_f + J_N v`` with the filtered disturbance ``d_f``."""
        j_n = self._inertia(q)
        d = self.tau_prev - j_n @ ((v - self.v_prev) / self.h)
        self.d_f = self.d_f + self.alpha * (d - self.d_f)
        self.v_prev = np.array(v, dtype=float)
        tau = self.d_f + j_n @ accel
        self.tau_prev = tau
        return tau

    def applied(self, tau: np.ndarray) -> None:
        """The applied torque is the next sample's ``tau(t-h)``."""
        self.tau_prev = np.array(tau, dtype=float)


def run(bandwidth: float, duration: float = 3.0) -> ivsrc.SimulationResult:
    """The paper's case 2 with the filtered observer at ``bandwidth`` [Hz]."""
    robot = ivsrc.load_robot("two_link")
    observer = LowPassTimeDelayObserver(ivsrc.build_model(robot), PAPER_H, bandwidth)
    controller = ivsrc.IVSRC(robot, PAPER_TARGET, h=PAPER_H, **PAPER_GAINS, observer=observer,
                             surfaces=ivsrc.surfaces_from_poles(PAPER_POLE, robot.nv))
    plant = ivsrc.PinocchioPlant(robot, ivsrc.ParameterSet.from_errors(mass_error=0.1))
    return ivsrc.simulate(plant, controller, PAPER_Q0, duration)


def main() -> dict[float, ivsrc.SimulationResult]:
    """Case 2 at three bandwidths; print the deviation of each."""
    out = {}
    for bandwidth in (np.inf, 50.0, 10.0):
        out[bandwidth] = result = run(bandwidth)
        print(f"bandwidth {bandwidth:>5} Hz: max |q - q_s*| [deg] =",
              np.round(np.rad2deg(result.max_deviation), 4))
    return out


if __name__ == "__main__":
    import matplotlib.pyplot as plt

    runs = main()
    fig, axes = plt.subplots(1, 2, sharey=True, figsize=(8, 3.5))
    for bandwidth, result in runs.items():
        for j, ax in enumerate(axes):
            ax.plot(result.t, np.rad2deg(result.deviation[:, j]), label=f"{bandwidth} Hz")
    for j, ax in enumerate(axes):
        ax.set(xlabel="time [s]", title=f"joint{j + 1}")
    axes[0].set_ylabel("q - q_s* [deg]")
    axes[1].legend()
    plt.show()

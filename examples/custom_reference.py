"""A custom reference: a sine, tracked as predicted
================================================

The paper's arm tracks a sine, with the prediction known beforehand.
The reference is one subclass of ``ivsrc.Reference`` with one method, ``at``.
IVSRC seeds its integral state so that s(0) = 0 on the tracking error, so
the arm follows the predicted trajectory q_s*(t) = theta_d(t) - e*(t) from
the first sample. Run: ``python examples/custom_reference.py``.
"""

from __future__ import annotations

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_GAINS, PAPER_H, PAPER_POLE


class SineReference(ivsrc.Reference):
    """``theta_d(t) = center + amplitude sin(2 pi f t)`` on every joint.

    Args:
        center: Centre of the motion [rad], one per joint.
        amplitude: Amplitude [rad], one per joint.
        frequency: Frequency [Hz].
    """

    def __init__(self, center: np.ndarray, amplitude: np.ndarray, frequency: float) -> None:
        self.center = np.asarray(center, dtype=float)
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.omega = 2.0 * np.pi * frequency
        self.n = self.center.size

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration of the sine at ``t`` [s]."""
        w, a = self.omega, self.amplitude
        sin, cos = np.sin(w * t), np.cos(w * t)
        return self.center + a * sin, a * w * cos, -a * w * w * sin


def main(duration: float = 4.0) -> ivsrc.SimulationResult:
    """Track a 0.5 Hz sine of 20 deg on both joints around (45, -30) deg; print the numbers."""
    robot = ivsrc.load_robot("two_link")
    reference = SineReference(np.deg2rad([45.0, -30.0]), np.deg2rad([20.0, 20.0]), 0.5)
    controller = ivsrc.IVSRC(robot, reference, h=PAPER_H, **PAPER_GAINS,
                             surfaces=ivsrc.surfaces_from_poles(PAPER_POLE, robot.nv))
    start = np.zeros(robot.nv)  # from rest at 0, off the reference: a transient to predict
    result = ivsrc.simulate(ivsrc.PinocchioPlant(robot), controller, start, duration)
    theta_d = reference.sample(result.t)[0]
    print("max |q - q_s*| [deg]:", np.round(np.rad2deg(result.max_deviation), 5))
    print("max |q - q_d| after 2 s [deg]:",
          np.round(np.rad2deg(np.abs(result.theta - theta_d)[result.t >= 2.0].max(axis=0)), 5))
    return result


if __name__ == "__main__":
    import matplotlib.pyplot as plt

    result = main()
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    top.plot(result.t, np.rad2deg(result.theta), lw=1.6, label=["q1", "q2"])
    top.plot(result.t, np.rad2deg(result.theta_pred), "k--", lw=0.8, label=["predicted q_s*", None])
    top.set_ylabel("angle [deg]")
    top.legend()
    bottom.plot(result.t, np.rad2deg(result.deviation), label=["joint1", "joint2"])
    bottom.set(xlabel="time [s]", ylabel="q - q_s* [deg]")
    bottom.legend()
    plt.show()

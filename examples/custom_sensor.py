"""A custom sensor: encoders
=========================

Incremental encoders, velocity by backward difference.
The sensor is one subclass of ``ivsrc.Sensor`` with one method, ``measure``.
A 17-bit encoder (2^17 counts per revolution) quantizes each angle; the
velocity is the backward difference of the quantized angles, as many drives
compute it. The time-delay observer differentiates that velocity once more,
so the torque gets noisy: this script prints by how much. The library's
own ``ivsrc.JointSensor`` does this and more (noise, delay, dropouts;
``docs/sensors.md``); this script shows how little a new sensor needs.
Run: ``python examples/custom_sensor.py``.
"""

from __future__ import annotations

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_GAINS, PAPER_POLE, PAPER_Q0, PAPER_TARGET


class EncoderSensor(ivsrc.Sensor):
    """Quantized angles and backward-difference velocities.

    Args:
        counts: Encoder counts per revolution.
        h: Sample time [s] (for the difference).
    """

    def __init__(self, counts: int, h: float) -> None:
        self.step = 2.0 * np.pi / counts
        self.h = h
        self._prev: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the previous sample."""
        self._prev = None

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The angle rounded to a count; the velocity from the last two counts."""
        q_m = np.round(q / self.step) * self.step
        v_m = np.zeros_like(v) if self._prev is None else (q_m - self._prev) / self.h
        self._prev = q_m
        return q_m, v_m


def main(counts: int = 2**17, h: float = 0.001) -> ivsrc.SimulationResult:
    """The paper's case 2 on encoders; print the deviation and the torque increments' spread."""
    robot = ivsrc.load_robot("two_link")
    controller = ivsrc.IVSRC(robot, PAPER_TARGET, h=h, **PAPER_GAINS,
                             surfaces=ivsrc.surfaces_from_poles(PAPER_POLE, robot.nv))
    plant = ivsrc.PinocchioPlant(robot, ivsrc.ParameterSet.from_errors(mass_error=0.1))
    result = ivsrc.simulate(plant, controller, PAPER_Q0, 3.0, sensor=EncoderSensor(counts, h))
    late = result.t >= 2.0
    noise = np.std(np.diff(result.tau[late], axis=0), axis=0)
    print("max |q - q_s*| [deg]:", np.round(np.rad2deg(result.max_deviation), 4))
    print("std of the torque increment after 2 s [N m]:", np.round(noise, 3))
    return result


if __name__ == "__main__":
    import matplotlib.pyplot as plt

    result = main()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.t, result.tau, lw=0.8, label=["joint1", "joint2"])
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title="through 17-bit encoders")
    ax.legend()
    plt.show()

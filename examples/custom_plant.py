"""A custom plant: springs the controller is not told of
=====================================================

The paper's arm with a spring on every joint that the controller is not told.
The plant is one subclass of ``ivsrc.Plant`` (``step``); its spec, one frozen
dataclass subclassing ``ivsrc.PlantSpec`` (``build``), is what a scenario
holds, so the same plant runs through ``simulate``, ``design`` and ``sweep``
and from a scenario file (``kind = "custom_plant:SpringPlantSpec"``). The
spring ``tau_s = -k (theta - rest)`` is evaluated at each step's start and
held over it (as the drive's torque is). IVSRC's time-delay estimate absorbs
it: the arm still follows the trajectory predicted before it moved. Run:
``python examples/custom_plant.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import ivsrc


class SpringPlant(ivsrc.Plant):
    """Pinocchio's plant plus a joint spring of stiffness ``k`` [N m/rad] about ``rest`` [rad].

    Args:
        robot: The robot.
        truth: Its true parameters.
        stiffness: ``k`` per joint [N m/rad] (one value for all).
        rest: The springs' rest angles [rad].
    """

    def __init__(self, robot: ivsrc.Robot, truth: ivsrc.ParameterSet, stiffness: float,
                 rest: tuple[float, ...]) -> None:
        self.robot = robot
        self.inner = ivsrc.PinocchioPlant(robot, truth)
        self.stiffness = np.broadcast_to(np.asarray(stiffness, dtype=float), robot.nv)
        self.rest = np.broadcast_to(np.asarray(rest, dtype=float), robot.nv)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float
             ) -> ivsrc.PlantState:
        """The inner plant's step under the torque and the spring's."""
        spring = -self.stiffness * (self.robot.coordinates(q) - self.rest)
        return self.inner.step(q, v, tau + spring, dt)

    def substeps(self, dt: float) -> int:
        """The inner plant's (its friction's) sub-steps."""
        return self.inner.substeps(dt)


@dataclass(frozen=True)
class SpringPlantSpec(ivsrc.PlantSpec):
    """A scenario's spring plant: stiffness [N m/rad] and rest angles [rad]."""

    kind: ClassVar[str] = "spring"
    stiffness: float = 1.0
    rest: tuple[float, ...] = (0.0,)

    def build(self, robot: ivsrc.Robot, truth: ivsrc.ParameterSet) -> SpringPlant:
        """The :class:`SpringPlant` of ``robot`` with ``truth``."""
        return SpringPlant(robot, truth, self.stiffness, self.rest)


def main(duration: float = 3.0) -> ivsrc.SimulationResult:
    """The paper's case 2 on springs of 1 N m/rad; print the deviation from the prediction."""
    scenario = ivsrc.Scenario(plant=SpringPlantSpec(), duration=duration,
                              truth=ivsrc.ParameterSet.from_errors(mass_error=0.1))
    result = scenario.run()
    print("springs of 1 N m/rad: max |q - q_s*| [deg] =",
          np.round(np.rad2deg(result.max_deviation), 4))
    return result


if __name__ == "__main__":
    import matplotlib.pyplot as plt

    result = main()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.t, np.rad2deg(result.deviation), label=["joint1", "joint2"])
    ax.set(xlabel="time [s]", ylabel="q - q_s* [deg]", title="on springs of 1 N m/rad")
    ax.legend()
    plt.show()

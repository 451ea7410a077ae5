"""A custom actuator: a slew-rate-limited drive
============================================

A drive whose torque can change only so fast (a slew-rate limit).
The actuator is one subclass of ``ivsrc.Actuator`` (``apply``; ``reset``
forgets the last torque); its spec, one frozen dataclass subclassing
``ivsrc.ActuatorSpec`` (``build``), is what a scenario holds
(``kind = "custom_actuator:SlewLimitSpec"`` in a file). The controller is told
the torque that was applied, so IVSRC's observer keeps an honest ``tau(t-h)``.
Run: ``python examples/custom_actuator.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import ivsrc


class SlewLimiter(ivsrc.Actuator):
    """Each joint's torque moves at most ``rate`` [N m/s] from the last one applied.

    Args:
        rate: The largest rate of change [N m/s], > 0.
    """

    def __init__(self, rate: float) -> None:
        if not rate > 0:
            raise ivsrc.ParameterError("rate", rate, "> 0 [N m/s]")
        self.rate = float(rate)
        self._last: tuple[float, np.ndarray] | None = None

    def reset(self) -> None:
        """Forget the last torque: the first sample applies the command as it is."""
        self._last = None

    def apply(self, t: float, tau: np.ndarray) -> np.ndarray:
        """The command, or a new array within ``rate`` x the time since the last sample."""
        if self._last is not None:
            t0, prev = self._last
            step = self.rate * (t - t0)
            if np.any(np.abs(tau - prev) > step):
                tau = np.clip(tau, prev - step, prev + step)
        self._last = (t, tau)
        return tau


@dataclass(frozen=True)
class SlewLimitSpec(ivsrc.ActuatorSpec):
    """A scenario's slew-limited drive: the rate [N m/s]."""

    kind: ClassVar[str] = "slew"
    rate: float = 100.0

    def build(self, robot: ivsrc.Robot, plant: ivsrc.Plant) -> SlewLimiter:
        """A :class:`SlewLimiter` (the same for any robot and plant)."""
        return SlewLimiter(self.rate)


def main(duration: float = 3.0) -> ivsrc.SimulationResult:
    """Case 2 through a drive of 100 N m/s; print the deviation and the limited share."""
    scenario = ivsrc.Scenario(actuator=SlewLimitSpec(), duration=duration,
                              truth=ivsrc.ParameterSet.from_errors(mass_error=0.1))
    result = scenario.run()
    print("slew-limited drive: max |q - q_s*| [deg] =",
          np.round(np.rad2deg(result.max_deviation), 4),
          "limited in", np.round(100 * result.saturated_fraction, 2), "% of the samples")
    return result


if __name__ == "__main__":
    import matplotlib.pyplot as plt

    result = main()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.t, result.tau, label=["joint1", "joint2"])
    ax.set(xlabel="time [s]", ylabel="applied torque [N m]", xlim=(0, 0.5),
           title="the first 0.5 s through a drive of 100 N m/s")
    ax.legend()
    plt.show()

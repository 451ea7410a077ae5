"""Sensors: the true state -> what the controller measures.

The default, :class:`PerfectSensor`, measures the configuration and the
velocity exactly (the paper's assumption). Encoders, noise, delays and
dropped samples are subclasses of :class:`Sensor`
(``examples/custom_sensor.py`` quantizes like an encoder).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .. import _validate

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = ["Sensor", "SensorSpec", "PerfectSensor", "check_measurement"]


class SensorSpec(ABC):
    """How a scenario makes its sensor once the robot and the noise seed are known.

    Every :class:`Sensor` is its own spec (:meth:`Sensor.build` returns it);
    :class:`~ivsrc.sim.joint_sensor.JointSensorSpec` builds a drive's sensor for a robot.

    Attributes:
        kind: The sensor's name in a scenario file.
    """

    kind: ClassVar[str] = ""

    @abstractmethod
    def build(self, robot: Robot, seed: int) -> Sensor:
        """The sensor of ``robot``; its random draws seeded by ``seed``."""


class Sensor(SensorSpec):
    """Measures the plant's state every sample (an extension point of the loop)."""

    def build(self, robot: Robot, seed: int) -> Sensor:
        """The sensor itself (it needs nothing of the robot)."""
        return self

    def reset(self) -> None:  # noqa: B027 - optional hook, no-op default
        """Prepare for a new motion (reseed noise, clear delay lines)."""

    @abstractmethod
    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured ``(q, v)`` at time ``t`` [s].

        Args:
            t: Sample time [s].
            q: True configuration (length ``nq``); must not be changed.
            v: True velocity [rad/s] (length ``nv``); must not be changed.

        Returns:
            Measured configuration and velocity (new arrays, or the inputs).
        """


@dataclass(frozen=True)
class PerfectSensor(Sensor):
    """Measures the true state exactly (the default)."""

    kind: ClassVar[str] = "perfect"

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, v)`` themselves."""
        return q, v


def check_measurement(name: str, sample: object, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """A sensor's first measurement, checked: ``(q, v)`` of the robot's sizes, finite numbers.

    Raises:
        PartError: naming the sensor and what it returned.
    """
    model = robot.model
    return _validate.joint_state(name, sample, model.nq, model.nv, "a sensor", "measure")

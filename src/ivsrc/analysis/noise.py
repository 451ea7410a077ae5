"""Noise gain: how much torque chatter a measurement's noise makes, before the arm moves.

The controller's torque is a linear function of small measurement errors
while every surface stays inside its boundary layer. :func:`noise_gain`
measures that function on the closed loop itself (the real loops, observer
and plant, not a model of them): a copy regulating at rest at ``theta`` on
the nominal arm gets an impulse on one joint's measured position or
velocity, and the response of the torque's sample-to-sample increment,
less that of an unperturbed run, is recorded. For white noise of standard
deviation ``sigma`` on that measurement, the increment's standard deviation
is ``sigma`` times the response's Euclidean norm (its H2 norm): the gain.
The plant's reaction matters: the time-delay estimate sees the acceleration
its own noisy torque caused and takes it back at the next sample, which
makes the increments larger than the controller alone would.

:meth:`NoiseGain.torque_noise` turns a sensor's noise into the predicted
``torque_noise`` of :class:`~ivsrc.sim.result.SimulationResult`; an
encoder's rounding counts as white noise of ``resolution / sqrt(12)``,
which holds while the joint moves across counts (at rest the rounding error
is not white, and the simulated chatter is a limit cycle around a count).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validate
from .._choices import VELOCITY_SOURCES
from ..constants import PAPER_DELTA
from ..control.controller import Controller
from ..control.reference import ConstantReference
from ..errors import ParameterError
from ..model.parameters import ParameterSet
from ..model.robot import Robot
from ..scenario.scenario import Scenario
from ..sim.joint_sensor import JointSensor
from ..sim.plant import Plant
from ..sim.sensor import Sensor
from ..sim.simulate import simulate

__all__ = ["NoiseGain", "noise_gain"]
#: Size of the test impulse relative to the boundary layer: small enough that even the
#: difference velocity's kick ``eps / h`` keeps ``|s|`` deep inside the boundary layer
#: (1e-3 read 12 % low at h = 1 ms; 1e-6 and 1e-8 agree to 0.1 %).
_IMPULSE = 1e-6
#: Samples of impulse response recorded (the loops' slowest pole decays well within).
_RESPONSE_SAMPLES = 400


@dataclass(frozen=True)
class NoiseGain:
    """Torque-increment gains of a controller's measurement-noise paths.

    Attributes:
        joint_names: Controlled joints.
        position: ``[i, j]``: std of joint ``i``'s torque increment per unit
            std of white noise on joint ``j``'s position [N m / rad].
        velocity: The same for the measured velocity [N m s / rad].
        velocity_source: ``"measured"`` or ``"difference"`` (then the position
            noise reaches the velocity too, through the difference).
        h: Sample time [s].
    """

    joint_names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    velocity_source: str
    h: float

    def torque_noise(self, noise_q: _validate.ArrayLike = 0.0, noise_v: _validate.ArrayLike = 0.0,
                     resolution: _validate.ArrayLike = 0.0) -> np.ndarray:
        """Predicted std of each joint's torque increment [N m] for independent white noises.

        Args:
            noise_q: Position noise std per joint [rad] (one value or one per joint).
            noise_v: Velocity noise std per joint [rad/s].
            resolution: Encoder resolution per joint [rad] (rounding counts as
                ``resolution / sqrt(12)`` of position noise).
        """
        n = len(self.joint_names)
        sq = _validate.vector("noise_q", noise_q, n, broadcast=True, low=0.0, low_open=False)
        sv = _validate.vector("noise_v", noise_v, n, broadcast=True, low=0.0, low_open=False)
        res = _validate.vector("resolution", resolution, n, broadcast=True, low=0.0,
                               low_open=False)
        with np.errstate(over="ignore", invalid="ignore"):
            sq = np.sqrt(sq**2 + res**2 / 12.0)
            out = np.sqrt((self.position**2) @ (sq**2) + (self.velocity**2) @ (sv**2))
        if not np.all(np.isfinite(out)):
            raise ParameterError("noise", "standard deviations this large",
                                 "small enough for a finite torque noise")
        return out

    def for_sensor(self, sensor: JointSensor) -> np.ndarray:
        """:meth:`torque_noise` for a :class:`~ivsrc.sim.joint_sensor.JointSensor`'s noise."""
        res = 0.0 if sensor.resolution is None else sensor.resolution
        return self.torque_noise(sensor.noise_q, sensor.noise_v, res)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the gain matrices and, per joint, the row norms."""
        return {"joint_names": list(self.joint_names), "velocity_source": self.velocity_source,
                "h": self.h, "position": self.position.tolist(),
                "velocity": self.velocity.tolist(),
                "per_joint_position": np.linalg.norm(self.position, axis=1).tolist(),
                "per_joint_velocity": np.linalg.norm(self.velocity, axis=1).tolist()}


def noise_gain(scenario: Scenario, theta: _validate.ArrayLike, *,
               true: ParameterSet | None = None) -> NoiseGain:
    """The noise gains of the scenario's controller, regulating at rest at ``theta``.

    The scenario gives the controller (its surfaces, gains and observer), ``h``,
    the nominal model, the plant and the sensor's velocity source (a
    :class:`~ivsrc.sim.joint_sensor.JointSensorSpec`'s ``velocity``, else measured).

    Args:
        scenario: The closed loop.
        theta: Joint coordinates [rad] of the operating point.
        true: The arm the loop is closed on (default: the nominal one).
    """
    _validate.instance("scenario", scenario, Scenario, "an ivsrc.Scenario")
    velocity = getattr(scenario.sensor, "velocity", "measured")
    if velocity not in VELOCITY_SOURCES:
        raise ParameterError("sensor.velocity", velocity, "'measured' or 'difference'")
    robot = scenario.robot.load()
    n = robot.nv
    point = _validate.vector("theta", theta, n, unit="rad")
    gains = scenario.controller.switching_gains(n)
    eps = _IMPULSE * float(np.min(gains[2] if gains is not None else PAPER_DELTA))
    plant = scenario.plant.build(robot, scenario.nominal if true is None else true)
    reference = ConstantReference(point)

    def response(kind: str, j: int) -> np.ndarray:
        ctrl = scenario.controller.build(robot, reference, scenario.h,
                                         nominal=scenario.nominal, observer=scenario.observer)
        return _impulse(plant, ctrl, point, kind, j, eps, velocity)

    rest = response("none", 0)  # the unperturbed run (at rest up to rounding)
    out = {kind: np.empty((n, n)) for kind in ("q", "v")}
    for kind, matrix in out.items():
        for j in range(n):
            dtau = np.diff(response(kind, j) - rest, axis=0)
            matrix[:, j] = np.linalg.norm(dtau, axis=0) / eps
    return NoiseGain(joint_names=robot.joint_names, position=out["q"], velocity=out["v"],
                     velocity_source=velocity, h=float(scenario.h))


class _Impulse(Sensor):
    """The exact state, plus ``eps`` on one joint's position or velocity at sample 1."""

    def __init__(self, robot: Robot, kind: str, j: int, eps: float, h: float,
                 velocity: str) -> None:
        self.robot = robot
        self.which, self.j, self.eps, self.h, self.velocity = kind, j, eps, h, velocity
        self.k = 0

    def reset(self) -> None:
        self.k = 0

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k, j, eps = self.k, self.j, self.eps
        self.k += 1
        q, v = q.copy(), v.copy()
        if self.which == "q":
            if k == 1:  # through the coordinates: a continuous joint's q is (cos, sin)
                theta = self.robot.coordinates(q)
                theta[j] += eps
                q = self.robot.configuration(theta)
            if self.velocity == "difference" and k in (1, 2):
                v[j] += (eps if k == 1 else -eps) / self.h
        elif k == 1:
            v[j] += eps
        return q, v


def _impulse(plant: Plant, ctrl: Controller, point: np.ndarray, kind: str, j: int, eps: float,
             velocity: str) -> np.ndarray:
    """The closed-loop torque response to ``eps`` on joint ``j``'s measurement at sample 1."""
    duration = _RESPONSE_SAMPLES * ctrl.h
    sensor = None if kind == "none" else _Impulse(plant.robot, kind, j, eps, ctrl.h, velocity)
    return simulate(plant, ctrl, point, duration, sensor=sensor).tau

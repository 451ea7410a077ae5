"""A joint drive's measurement: encoders, noise, velocity by difference, delay, dropouts.

:class:`JointSensor` turns the true state into what a real drive reports,
in this order every sample ``k`` (:doc:`docs/sensors.md </sensors>`)::

    theta_m = quantize(theta + noise_q N(0, 1))         encoder (counts per revolution)
    dq_m    = dq + noise_v N(0, 1)                      velocity="measured"
            | (theta_m[k] - theta_m[k-1]) / (t_k - t_{k-1})   velocity="difference"
    lost with probability `dropout`: the last delivered sample is held
    delayed by `delay_samples`: the controller sees sample k - delay_samples

Quantization rounds each coordinate to a multiple of ``2 pi / counts`` [rad]
(revolute and continuous joints) or ``1 / counts`` [m] (prismatic joints:
counts per metre). The first backward difference has no previous count and
is zero (exact from rest). Every random draw comes from one generator
seeded by ``seed`` at :meth:`JointSensor.reset`, so a run is reproducible.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import ClassVar, Literal, cast

import numpy as np

from .. import _validate
from .._choices import VELOCITY_SOURCES as VELOCITY_SOURCES
from ..errors import ParameterError, ShapeError
from ..model.robot import Robot
from .sensor import Sensor, SensorSpec

__all__ = ["JointSensor", "JointSensorSpec", "VELOCITY_SOURCES"]

#: Largest position noise [rad] (half a turn) and velocity noise [rad/s] a sensor may have.
MAX_NOISE_Q, MAX_NOISE_V = np.pi, 1e3
#: Most encoder counts per revolution (or metre), 6e-12 rad a count, finer than any
#: encoder, and ``theta / resolution`` stays far from overflow.
MAX_COUNTS = 1e12


class JointSensor(Sensor):
    """Encoders, Gaussian noise, backward-difference velocity, a delay and dropped samples.

    Args:
        robot: The robot (its joint types and coordinates).
        counts: Encoder counts per revolution (per metre for prismatic joints), whole
            numbers from 1 to :data:`MAX_COUNTS`: one value or one per joint; ``None``
            does not quantize.
        noise_q: Standard deviation of the position noise [rad or m], >= 0.
        noise_v: Standard deviation of the measured velocity's noise [rad/s], >= 0
            (0 with ``velocity="difference"``: that velocity comes from the positions).
        velocity: ``"measured"`` (the true velocity plus noise) or
            ``"difference"`` (backward difference of the measured positions).
        delay_samples: Samples between measurement and use, >= 0.
        dropout: Probability that a sample is lost (the last one is held), in [0, 1).
        seed: Seed of the noise and dropout draws, an integer >= 0.

    Raises:
        ParameterError: an argument out of its range, or not a number where one belongs
            (text, flags and None refused; a :class:`~ivsrc.errors.ShapeError` for the
            wrong length).
        PartError: ``robot`` is not an :class:`~ivsrc.model.robot.Robot`.
    """

    def __init__(self, robot: Robot, *, counts: _validate.ArrayLike | None = None,
                 noise_q: _validate.ArrayLike = 0.0, noise_v: _validate.ArrayLike = 0.0,
                 velocity: Literal["measured", "difference"] = "measured",
                 delay_samples: int = 0, dropout: float = 0.0, seed: int = 0) -> None:
        _validate.instance("robot", robot, Robot, "an ivsrc.Robot (load_robot)")
        n = robot.nv
        self.robot = robot
        self.velocity = _velocity_source("velocity", velocity)
        self.resolution: np.ndarray | None = None
        if counts is not None:
            c = _counts("counts", counts, n)
            self.resolution = np.where(robot.prismatic, 1.0, 2.0 * np.pi) / c
        self.noise_q = _noise("noise_q", noise_q, n, MAX_NOISE_Q, "rad")
        self.noise_v = _noise("noise_v", noise_v, n, MAX_NOISE_V, "rad/s")
        if velocity == "difference" and self.noise_v.any():
            raise ParameterError("noise_v", self.noise_v.tolist(), "0 with velocity='difference' "
                                 "(that velocity is computed from the noisy positions)")
        self.delay_samples = _validate.integer("delay_samples", delay_samples, low=0)
        self.dropout = _dropout("dropout", dropout)
        self.seed = _validate.integer("seed", seed, low=0)
        self.reset()

    def reset(self) -> None:
        """Reseed the draws; forget the previous count, the held sample and the delay line."""
        self._rng = np.random.default_rng(self.seed)
        self._prev: tuple[float, np.ndarray] | None = None
        self._held: tuple[np.ndarray, np.ndarray] | None = None
        self._line: deque[tuple[np.ndarray, np.ndarray]] = deque()

    def quantize(self, theta: np.ndarray) -> np.ndarray:
        """Coordinates rounded to the encoders' resolution (unchanged without encoders)."""
        if self.resolution is None:
            return np.array(theta, dtype=float)
        return np.round(theta / self.resolution) * self.resolution

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the controller sees at ``t`` [s]: the chain of the module docstring."""
        model = self.robot.model
        if np.shape(q) != (model.nq,) or np.shape(v) != (model.nv,):
            raise ShapeError("q, v", (model.nq, model.nv), (np.size(q), np.size(v)))
        theta = self.robot.coordinates(q)
        if self.noise_q.any():
            theta = theta + self.noise_q * self._rng.standard_normal(theta.shape[0])
        theta_m = self.quantize(theta)
        v_m = self._velocity(t, theta_m, v)
        sample = (self.robot.configuration(theta_m), v_m)
        if self._held is not None and self.dropout and self._rng.random() < self.dropout:
            sample = self._held
        self._held = sample
        line = self._line
        line.append(sample)
        if len(line) > self.delay_samples + 1:
            line.popleft()
        return line[0]

    def _velocity(self, t: float, theta_m: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The velocity the drive reports: measured with noise, or by backward difference."""
        if self.velocity == "measured":
            v_m = np.array(v, dtype=float)
            if self.noise_v.any():
                v_m += self.noise_v * self._rng.standard_normal(v_m.shape[0])
            return v_m
        prev, self._prev = self._prev, (t, theta_m)
        if prev is None:
            return np.zeros(theta_m.shape[0])
        if not t > prev[0]:
            raise ParameterError("t", t, f"> the previous sample's {prev[0]:g} s (a difference "
                                 "needs time to pass; reset() starts a new run)")
        step = theta_m - prev[1]
        cont = self.robot.continuous
        if cont.any():  # the short way round a continuous joint's +-pi
            step[cont] -= 2.0 * np.pi * np.round(step[cont] / (2.0 * np.pi))
        return step / (t - prev[0])


def _velocity_source(name: str, value: object) -> Literal["measured", "difference"]:
    if not isinstance(value, str) or value not in VELOCITY_SOURCES:
        raise ParameterError(name, value, "'measured' or 'difference'")
    return cast(Literal["measured", "difference"], value)


def _counts(name: str, value: object, n: int) -> np.ndarray:
    """Encoder counts: ``n`` whole numbers >= 1 (one value for every joint, or one each).

    ``True`` would read as one count per revolution and ``1.5`` as a fraction of a count:
    neither is an encoder.
    """
    c = _validate.vector(name, value, n, broadcast=True, low=1.0, low_open=False)
    for x in c.tolist():
        _validate.integer(name, x, low=1, high=int(MAX_COUNTS))
    return c


def _noise(name: str, value: object, n: int, top: float, unit: str) -> np.ndarray:
    """A noise's standard deviations: ``n`` values in ``[0, top]`` [unit]."""
    arr = _validate.vector(name, value, n, unit=unit, broadcast=True, low=0.0, low_open=False)
    if np.any(arr > top):
        raise ParameterError(name, float(arr.max()), f"<= {top:g} [{unit}] (a spread "
                             "beyond it is no measurement)")
    return arr


def _dropout(name: str, value: object) -> float:
    p = _validate.scalar(name, value, low=0.0, low_open=False, high=1.0)
    if p >= 1.0:
        raise ParameterError(name, p, "in [0, 1) (1 loses every sample)")
    return p


@dataclass(frozen=True)
class JointSensorSpec(SensorSpec):
    """A drive's measurement (:class:`JointSensor`) as a scenario says it; seeded by the scenario.

    Attributes:
        counts: Encoder counts per revolution (per metre on prismatic joints), one
            value or one per joint; None does not quantize.
        noise_q: Standard deviation of the position noise [rad or m], one or per joint.
        noise_v: Standard deviation of the velocity noise [rad/s], one or per joint.
        velocity: ``"measured"`` or ``"difference"``.
        delay_samples: Samples between measurement and use.
        dropout: Probability that a sample is lost, in [0, 1).

    Raises:
        ParameterError: a value refused as :class:`JointSensor` refuses it, named
            ``sensor.<field>``.
    """

    kind: ClassVar[str] = "joint"
    counts: float | tuple[float, ...] | None = None
    noise_q: float | tuple[float, ...] = 0.0
    noise_v: float | tuple[float, ...] = 0.0
    velocity: Literal["measured", "difference"] = "measured"
    delay_samples: int = 0
    dropout: float = 0.0

    def __post_init__(self) -> None:
        for key in ("counts", "noise_q", "noise_v"):
            value = getattr(self, key)
            if isinstance(value, list):
                object.__setattr__(self, key, tuple(value))
        _velocity_source("sensor.velocity", self.velocity)
        _validate.integer("sensor.delay_samples", self.delay_samples, low=0)
        _dropout("sensor.dropout", self.dropout)
        # Per joint or one for all: checked at the length given (the robot's comes at build).
        if self.counts is not None:
            _counts("sensor.counts", self.counts, _given_length(self.counts))
        _noise("sensor.noise_q", self.noise_q, _given_length(self.noise_q), MAX_NOISE_Q, "rad")
        _noise("sensor.noise_v", self.noise_v, _given_length(self.noise_v), MAX_NOISE_V, "rad/s")


    def build(self, robot: Robot, seed: int) -> JointSensor:
        """The :class:`JointSensor` of ``robot``, its draws seeded by ``seed``.

        Raises:
            ShapeError: per-joint values of another length than the robot's joints.
        """
        return JointSensor(robot, counts=self.counts, noise_q=self.noise_q,
                           noise_v=self.noise_v, velocity=self.velocity,
                           delay_samples=self.delay_samples, dropout=self.dropout, seed=seed)


def _given_length(value: object) -> int:
    """How many values ``value`` gives: its length for a list or a 1-D array, else 1."""
    if isinstance(value, (list, tuple)):
        return len(value)
    return value.size if isinstance(value, np.ndarray) and value.ndim == 1 else 1

"""The sampled closed loop: reference -> controller -> actuator -> plant -> sensor.

Every sample ``t[k] = k h``::

    (q_m, v_m) = sensor.measure(t, q, v)          what the controller sees
    tau_c      = controller.step(t, q_m, v_m)     the command (reference inside)
    tau        = actuator.apply(t, tau_c)         what the joints receive (limits)
    controller.applied(tau)                       the observer's tau(t-h)
    plant.sample(t)                               a switched plant changes phase here
    (q, v)     = plant.step(q, v, tau, h/substeps), substeps times (zero-order hold)

The simulator records the true state, the applied torque, the surface and
the controller's own prediction; it never corrects the prediction.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validate
from ..control.controller import Controller
from ..errors import ParameterError
from ..model.robot import Robot
from .actuator import Actuator, IdealActuator
from .plant import Plant
from .result import SimulationResult
from .sensor import PerfectSensor, Sensor

__all__ = ["simulate"]

#: Samples between two calls of ``progress``.
PROGRESS_EVERY = 100


@dataclass
class _Record:
    """The arrays a run fills, one row per sample."""

    theta: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    s: np.ndarray
    saturated: np.ndarray

    @classmethod
    def empty(cls, rows: int, n: int) -> _Record:
        return cls(np.empty((rows, n)), np.empty((rows, n)), np.empty((rows, n)),
                   np.full((rows, n), np.nan), np.zeros((rows, n), dtype=bool))


def _parts(plant: Plant, controller: Controller, sensor: Sensor | None,
           actuator: Actuator | None) -> tuple[Sensor, Actuator]:
    _validate.instance("plant", plant, Plant, "an ivsrc.Plant (e.g. PinocchioPlant)")
    _validate.instance("controller", controller, Controller, "an ivsrc.Controller (e.g. IVSRC)")
    sensor = PerfectSensor() if sensor is None else sensor
    actuator = IdealActuator() if actuator is None else actuator
    _validate.instance("sensor", sensor, Sensor, "an ivsrc.Sensor (measure(t, q, v))")
    _validate.instance("actuator", actuator, Actuator, "an ivsrc.Actuator (apply(t, tau))")
    limit = actuator.torque_limit
    if limit is not None and np.shape(limit) != (plant.robot.nv,):
        raise ParameterError("actuator", f"a torque limit of shape {np.shape(limit)}",
                             f"one limit per joint ({plant.robot.nv})")
    return sensor, actuator


def simulate(plant: Plant, controller: Controller, theta0: _validate.ArrayLike,
             duration: float, *, v0: _validate.ArrayLike | None = None, substeps: int = 1,
             sensor: Sensor | None = None, actuator: Actuator | None = None,
             progress: Callable[[int, int], None] | None = None,
             settings: dict[str, Any] | None = None) -> SimulationResult:
    """Run the sampled closed loop.

    Args:
        plant: The true arm.
        controller: Any :class:`~ivsrc.control.controller.Controller` with sample time ``h``.
        theta0: Initial joint coordinates [rad], one per controlled joint.
        duration: Simulated time [s], > 0; rounded to a whole number of samples.
        v0: Initial velocities [rad/s] (default zero).
        substeps: Plant steps per sample, >= 1.
        sensor: What the controller measures (default: the exact state).
        actuator: What the joints receive of the command (default: all of it).
        progress: Called as ``progress(k, K)`` every ``PROGRESS_EVERY`` samples.
        settings: Extra entries recorded in the result's ``settings``.

    Returns:
        The :class:`~ivsrc.sim.result.SimulationResult`, with the controller's
        prediction (``theta_pred = theta`` where it has none).
    """
    sensor, actuator = _parts(plant, controller, sensor, actuator)
    robot = plant.robot
    n = robot.nv
    start = _validate.vector("theta0", theta0, n, unit="rad")
    vel0 = np.zeros(n) if v0 is None else _validate.vector("v0", v0, n, unit="rad/s")
    duration = _validate.scalar("duration", duration, unit="s", low=0.0)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ParameterError("substeps", substeps, "an integer >= 1")
    h = controller.h
    samples = max(1, int(round(duration / h)))
    t = np.arange(samples + 1) * h
    rec = _Record.empty(samples + 1, n)
    _run(plant, controller, sensor, actuator, robot.configuration(start), vel0.copy(), t,
         substeps, rec, progress)
    if not (np.all(np.isfinite(rec.theta)) and np.all(np.isfinite(rec.v))):
        raise ParameterError("simulation", "non-finite state",
                             "finite: the closed loop diverged (try a smaller h or gains)")
    return _result(robot, controller, actuator, t, rec, substeps, start, settings)


def _run(plant: Plant, controller: Controller, sensor: Sensor, actuator: Actuator,
         q: np.ndarray, v: np.ndarray, t: np.ndarray, substeps: int, rec: _Record,
         progress: Callable[[int, int], None] | None) -> None:
    """The loop itself (the hot path): fills ``rec`` sample by sample."""
    robot = plant.robot
    flat = robot.model.nq == robot.model.nv
    samples = t.size - 1
    dt = float(t[1] - t[0]) / substeps
    has_s = controller.surface_values is not None
    sensor.reset()
    actuator.reset()
    plant.reset()
    # Plant.sample is a no-op unless a plant switches phases: call it only then.
    sample = plant.sample if type(plant).sample is not Plant.sample else None
    # The default parts are identities: skipping their calls changes no number
    # (an observer takes its command as applied until told otherwise) and keeps
    # the paper's loop as fast as it was before the parts existed.
    perfect = type(sensor) is PerfectSensor
    ideal = type(actuator) is IdealActuator
    step, measure, apply, told = plant.step, sensor.measure, actuator.apply, controller.applied
    times = t.tolist()
    qm, vm = measure(times[0], q, v)
    controller.reset(qm, vm)
    for k, tk in enumerate(times):
        rec.theta[k] = q if flat else robot.coordinates(q)
        rec.v[k] = v
        if k and not perfect:
            qm, vm = measure(tk, q, v)
        elif perfect:
            qm, vm = q, v
        tau = controller.step(tk, qm, vm)
        if not ideal:
            command, tau = tau, apply(tk, tau)
            if tau is not command:
                np.not_equal(tau, command, out=rec.saturated[k])
            told(tau)
        rec.tau[k] = tau
        if has_s:
            rec.s[k] = controller.surface_values
        if k == samples:
            break
        if sample is not None:
            sample(tk)
        for _ in range(substeps):
            q, v = step(q, v, tau, dt)
        if progress is not None and k % PROGRESS_EVERY == 0:
            progress(k, samples)
    cont = robot.continuous
    if cont.any():
        # Continuous joints: atan2's (-pi, pi] per sample, unwrapped along time.
        rec.theta[:, cont] = np.unwrap(rec.theta[:, cont], axis=0)


def _reference(controller: Controller, t: np.ndarray, theta_pred: np.ndarray,
               continuous: np.ndarray) -> np.ndarray:
    """The reference at every sample, in the prediction's coordinates (continuous joints)."""
    theta_d = np.array(controller.reference.sample(t)[0], dtype=float)
    if continuous.any():
        # A continuous joint's prediction may be shifted by 2 pi k from the reference.
        c = continuous
        theta_d[:, c] += 2 * np.pi * np.round((theta_pred[:1, c] - theta_d[:1, c]) / (2 * np.pi))
    return theta_d


def _result(robot: Robot, controller: Controller, actuator: Actuator, t: np.ndarray,
            rec: _Record, substeps: int, start: np.ndarray,
            settings: dict[str, Any] | None) -> SimulationResult:
    pred = controller.prediction(t)
    if pred is None:
        theta_pred, v_pred = rec.theta.copy(), rec.v.copy()
        target = np.array(controller.reference.at(float(t[-1]))[0], dtype=float)
    else:
        theta_pred, v_pred, target = pred.theta, pred.v, pred.target.copy()
    h = float(t[1] - t[0])
    info: dict[str, Any] = {"h": h, "duration": float((t.size - 1) * h), "substeps": substeps,
                            "q0": start.tolist(),
                            "target": np.asarray(controller.reference.at(0.0)[0]).tolist()}
    info.update(settings or {})
    return SimulationResult(t=t, theta=rec.theta, v=rec.v, tau=rec.tau, s=rec.s,
                            theta_pred=theta_pred, v_pred=v_pred, target=target,
                            joint_names=robot.joint_names, settings=info,
                            segment_starts=controller.segment_starts or (),
                            saturated=rec.saturated, torque_limit=actuator.torque_limit,
                            theta_d=_reference(controller, t, theta_pred, robot.continuous))

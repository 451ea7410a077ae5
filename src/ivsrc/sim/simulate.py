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

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validate
from ..control.controller import Controller, Telemetry, check_torque
from ..control.reference import Reference
from ..errors import DivergedError, MeasurementError, ParameterError
from ..model.robot import Robot
from .actuator import Actuator, IdealActuator
from .plant import Plant, check_state
from .result import SimulationResult
from .sensor import PerfectSensor, Sensor, check_measurement

__all__ = ["simulate", "check_run_size", "make_result", "check_finite", "Record", "MAX_SAMPLES",
           "MAX_STEPS"]

#: Samples between two calls of ``progress``.
PROGRESS_EVERY = 100
#: Most samples one run may have (about 3 h at 1 kHz).
MAX_SAMPLES = 10_000_000
#: Most plant steps one run may take (samples x substeps).
MAX_STEPS = 100_000_000
#: Float arrays of one row per sample and joint a run and its result hold.
_ARRAYS_PER_SAMPLE = 9
#: Share of the available memory a run's arrays may take.
_MEMORY_SHARE = 0.5


@dataclass
class Record:
    """The arrays a run fills, one row per sample (also what a batch hands each arm's result)."""

    theta: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    s: np.ndarray
    saturated: np.ndarray

    @classmethod
    def empty(cls, rows: int, n: int) -> Record:
        """Arrays for ``rows`` samples of ``n`` joints (``s`` NaN until written)."""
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
    samples = check_run_size(duration, h, substeps * plant.substeps(h / substeps), n)
    t = np.arange(samples + 1) * h
    rec = Record.empty(samples + 1, n)
    try:
        _run(plant, controller, sensor, actuator, robot.configuration(start), vel0.copy(), t,
             substeps, rec, progress)
    except MeasurementError as exc:
        # A perfect sensor hands a diverged plant's NaN to the controller: say "diverged".
        check_finite(robot, rec, t, int(round(exc.t / h)) + 1, sensor)
        raise
    check_finite(robot, rec, t, t.size, sensor)
    return make_result(robot, controller, actuator, t, rec, substeps, start, settings)


def check_run_size(duration: float, h: float, substeps: int, n: int) -> int:
    """The run's sample count, after refusing a run too short, too long or too large.

    Args:
        duration: Simulated time [s].
        h: Sample time [s].
        substeps: Plant steps per sample.
        n: Joints.

    Raises:
        ParameterError: ``h >= duration``, more than :data:`MAX_SAMPLES` samples,
            more than :data:`MAX_STEPS` plant steps, or arrays larger than half
            the memory available now.
    """
    h = _validate.scalar("h", h, unit="s", low=0.0)
    duration = _validate.scalar("duration", duration, unit="s", low=0.0)
    if h >= duration:
        raise ParameterError("h", h, f"< duration = {duration:g} s (a run of at least two samples)")
    samples = int(round(duration / h))
    if samples > MAX_SAMPLES:
        raise ParameterError("duration", duration, f"<= {MAX_SAMPLES * h:g} s at h = {h:g} s "
                             f"(at most {MAX_SAMPLES:g} samples; this is {samples:g})")
    if samples * substeps > MAX_STEPS:
        raise ParameterError("substeps", substeps, f"<= {MAX_STEPS // samples} for {samples} "
                             f"samples (at most {MAX_STEPS:g} plant steps a run)")
    need = (samples + 1) * n * 8 * _ARRAYS_PER_SAMPLE
    free = _available_memory()
    if free is not None and need > _MEMORY_SHARE * free:
        raise ParameterError("duration", duration, f"a run whose arrays fit in memory: "
                             f"{need / 1e9:.3g} GB needed, {free / 1e9:.3g} GB available")
    return samples


def _available_memory() -> int | None:
    """Bytes of memory available now (None where the system does not say)."""
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_finite(robot: Robot, rec: Record, t: np.ndarray, rows: int,
                 sensor: Sensor | None) -> None:
    """Raise :class:`.DivergedError` if the true state of the first ``rows`` samples is infinite."""
    bad = ~(np.isfinite(rec.theta[:rows]) & np.isfinite(rec.v[:rows]))
    if bad.any():
        k, j = np.argwhere(bad)[0]
        hint = "try a smaller h or gains"
        if sensor is not None and type(sensor) is not PerfectSensor:
            hint += ", or a sensor with less noise, delay or loss"
        raise DivergedError(robot.joint_names[int(j)], float(t[int(k)]), hint)


def _run(plant: Plant, controller: Controller, sensor: Sensor, actuator: Actuator,
         q: np.ndarray, v: np.ndarray, t: np.ndarray, substeps: int, rec: Record,
         progress: Callable[[int, int], None] | None) -> None:
    """The loop itself (the hot path): fills ``rec`` sample by sample.

    The first sample is :func:`_first_sample`'s, which checks each part's first
    output; every later one runs the loop below, which checks nothing.
    """
    robot = plant.robot
    flat = robot.model.nq == robot.model.nv
    samples = t.size - 1
    dt = float(t[1] - t[0]) / substeps
    telemetry = controller if isinstance(controller, Telemetry) else None
    has_s = telemetry is not None and telemetry.surface_values is not None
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
    q, v = _first_sample(plant, controller, sensor, actuator, q, v, times[0], substeps, dt,
                         rec, has_s)
    if progress is not None:
        progress(0, samples)
    for k in range(1, samples + 1):
        tk = times[k]
        rec.theta[k] = q if flat else robot.coordinates(q)
        rec.v[k] = v
        qm, vm = (q, v) if perfect else measure(tk, q, v)
        tau = controller.step(tk, qm, vm)
        if not ideal:
            command, tau = tau, apply(tk, tau)
            if tau is not command:
                np.not_equal(tau, command, out=rec.saturated[k])
            told(tau)
        rec.tau[k] = tau
        if has_s:
            rec.s[k] = telemetry.surface_values  # type: ignore[union-attr]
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


def _first_sample(plant: Plant, controller: Controller, sensor: Sensor, actuator: Actuator,
                  q: np.ndarray, v: np.ndarray, t0: float, substeps: int, dt: float,
                  rec: Record, has_s: bool) -> tuple[np.ndarray, np.ndarray]:
    """Sample 0, every part's first output checked (a :class:`~ivsrc.errors.PartError` names it).

    Returns:
        The state after the first sample's plant steps.
    """
    robot = plant.robot
    n = robot.nv
    rec.theta[0] = q if robot.model.nq == n else robot.coordinates(q)
    rec.v[0] = v
    qm, vm = check_measurement("sensor", sensor.measure(t0, q, v), robot)
    controller.reset(qm, vm)
    command = check_torque("controller", controller.step(t0, qm, vm), n)
    tau = check_torque("actuator", actuator.apply(t0, command), n)
    if tau is not command:
        np.not_equal(tau, command, out=rec.saturated[0])
    if type(actuator) is not IdealActuator:  # as the loop: the ideal drive's is the command
        controller.applied(tau)
    rec.tau[0] = tau
    if has_s:
        rec.s[0] = controller.surface_values  # type: ignore[attr-defined]
    if rec.theta.shape[0] == 1:
        return q, v
    if type(plant).sample is not Plant.sample:
        plant.sample(t0)
    q, v = check_state("plant", plant.step(q, v, tau, dt), robot)
    for _ in range(substeps - 1):
        q, v = plant.step(q, v, tau, dt)
    return q, v


def _reference(controller: Controller, t: np.ndarray, theta_pred: np.ndarray,
               continuous: np.ndarray) -> np.ndarray:
    """The reference at every sample, in the prediction's coordinates (continuous joints)."""
    theta_d = np.array(controller.reference.sample(t)[0], dtype=float)
    if continuous.any():
        # A continuous joint's prediction may be shifted by 2 pi k from the reference.
        c = continuous
        theta_d[:, c] += 2 * np.pi * np.round((theta_pred[:1, c] - theta_d[:1, c]) / (2 * np.pi))
    return theta_d


def _left_to_go(reference: Reference, t_end: float) -> np.ndarray:
    """How far the reference's goal lies beyond where it stands at ``t_end`` [rad or m].

    Zero for a run that outlasts its reference (the goal is where it stands) and for one
    that never ends (a sine); a run cut short is scored against the goal, not against
    where the reference had got to.
    """
    goal, end = reference.goal, reference.end
    if goal is None or end is None or end <= t_end:
        return np.zeros(reference.n)
    return np.asarray(goal, dtype=float) - np.asarray(reference.at(t_end)[0], dtype=float)


def make_result(robot: Robot, controller: Controller, actuator: Actuator, t: np.ndarray,
                rec: Record, substeps: int, start: np.ndarray,
                settings: dict[str, Any] | None) -> SimulationResult:
    """The :class:`.SimulationResult` of a run: its record and the controller's prediction."""
    telemetry = controller if isinstance(controller, Telemetry) else None
    pred = None if telemetry is None else telemetry.prediction(t)
    if pred is None:
        theta_pred, v_pred = rec.theta.copy(), rec.v.copy()
        target = np.array(controller.reference.at(float(t[-1]))[0], dtype=float)
    else:
        theta_pred, v_pred, target = pred.theta, pred.v, pred.target.copy()
    target += _left_to_go(controller.reference, float(t[-1]))
    starts = (None if telemetry is None else telemetry.segment_starts) or ()
    promised = None
    if telemetry is not None and any(len(s) > 1 for s in starts):
        # Re-seeded on the way: the score stays the prediction made before the motion.
        made = telemetry.promise(t)
        promised = None if made is None else made.theta
    h = float(t[1] - t[0])
    info: dict[str, Any] = {"h": h, "duration": float((t.size - 1) * h), "substeps": substeps,
                            "q0": start.tolist(),
                            "target": np.asarray(controller.reference.at(0.0)[0]).tolist(),
                            "reference_end": controller.reference.end}
    info.update(settings or {})
    return SimulationResult(t=t, theta=rec.theta, v=rec.v, tau=rec.tau, s=rec.s,
                            theta_pred=theta_pred, v_pred=v_pred, target=target,
                            joint_names=robot.joint_names, settings=info,
                            segment_starts=starts, theta_promised=promised,
                            saturated=rec.saturated, torque_limit=actuator.torque_limit,
                            prismatic=robot.prismatic,
                            theta_d=_reference(controller, t, theta_pred, robot.continuous))

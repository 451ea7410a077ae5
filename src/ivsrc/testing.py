"""Checkers for parts of your own: one per role, as the suite runs them on every built-in part.

A new reference, observer, plant, sensor, actuator or controller is one class;
its checker drives it the way the loop will (reset, then a few samples) and
raises a :class:`~ivsrc.errors.PartError` naming the part and what it
returned when a shape, a finite value or the part's contract is wrong. The
loop itself checks each part's first output (:func:`~ivsrc.sim.simulate.simulate`);
these go further, before a long run, sweep or design::

    from ivsrc.testing import check_plant
    check_plant(MyPlantSpec(), robot)          # or a plant you made

Each checker returns the part it checked (a spec's part, built).
"""

from __future__ import annotations

import numpy as np

from ._validate import vector
from .constants import PAPER_H
from .control.controller import Controller, check_torque
from .control.observer import Observer
from .control.reference import Reference, ReferenceSpec, check_sample
from .control.spec import ControllerSpec, ObserverSpec
from .errors import PartError
from .model.parameters import ParameterSet, build_model
from .model.robot import Robot
from .sim.actuator import Actuator, ActuatorSpec
from .sim.plant import Plant, PlantSpec, check_state
from .sim.sensor import Sensor, SensorSpec, check_measurement

__all__ = ["check_reference", "check_observer", "check_plant", "check_sensor",
           "check_actuator", "check_controller", "PROBE_TIMES"]

#: Times [s] a reference is probed at.
PROBE_TIMES = (0.0, 0.25, 0.5, 1.0, 2.0, 5.0)


def _start(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    return robot.q_ref.copy(), np.zeros(robot.nv)


def check_reference(reference: Reference | ReferenceSpec, robot: Robot) -> Reference:
    """A reference: ``n`` the robot's joints, ``at`` and ``sample`` agreeing, finite everywhere."""
    ref = reference.build(robot, robot.theta_ref) if not isinstance(reference, Reference) \
        else reference
    if not isinstance(ref, Reference):
        raise PartError("reference", ref, "a spec whose build() makes an ivsrc.Reference")
    if getattr(ref, "n", None) != robot.nv:
        raise PartError("reference", ref, f"a reference of n = {robot.nv} joints (the robot's)")
    t = np.array(PROBE_TIMES)
    rows = ref.sample(t)
    if not (isinstance(rows, tuple) and len(rows) == 3
            and all(np.shape(r) == (t.size, robot.nv) for r in rows)):
        raise PartError("reference", rows, f"a reference whose sample(t) is three arrays of "
                        f"shape ({t.size}, {robot.nv})")
    for k, tk in enumerate(PROBE_TIMES):
        one = check_sample("reference", ref.at(tk), robot.nv)
        if not all(np.allclose(one[i], rows[i][k], rtol=1e-9, atol=1e-12) for i in range(3)):
            raise PartError("reference", one, f"a reference whose at({tk:g}) equals its "
                            f"sample at t = {tk:g}")
    return ref


def check_observer(observer: Observer | ObserverSpec, robot: Robot, h: float = PAPER_H,
                   nominal: ParameterSet | None = None) -> Observer:
    """An observer (or a spec, bound here): ``h``, a first torque, ``applied``, ``estimate``."""
    model = build_model(robot, nominal)
    obs = observer.bind(robot, model, h) if isinstance(observer, ObserverSpec) else observer
    if not isinstance(obs, Observer):
        raise PartError("observer", obs, "an ivsrc.Observer (or a spec whose bind() makes one)")
    if getattr(obs, "h", h) != h:
        raise PartError("observer", obs, f"an observer of h = {h:g} s (the controller's)")
    q, v = _start(robot)
    obs.reset(q, v)
    velocity = obs.estimate(q, v)
    if np.shape(velocity) != (robot.nv,) or not np.all(np.isfinite(velocity)):
        raise PartError("observer", velocity, f"an observer whose estimate is {robot.nv} "
                        "finite velocities")
    tau = check_torque("observer", obs.torque(q, v, np.zeros(robot.nv)), robot.nv)
    obs.applied(tau)
    obs.applied(np.zeros(robot.nv))  # a limited torque, told
    check_torque("observer", obs.torque(q, v, np.zeros(robot.nv)), robot.nv)
    return obs


def check_plant(plant: Plant | PlantSpec, robot: Robot,
                truth: ParameterSet | None = None, dt: float = PAPER_H) -> Plant:
    """A plant (or a spec, built here): steps of the robot's sizes, finite, inputs untouched."""
    made = plant.build(robot, truth or ParameterSet()) if isinstance(plant, PlantSpec) else plant
    if not isinstance(made, Plant) or getattr(made, "robot", None) is not robot:
        raise PartError("plant", made, "an ivsrc.Plant of the given robot (its robot attribute)")
    steps = made.substeps(dt)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise PartError("plant", steps, "a plant whose substeps(dt) is an integer >= 1")
    made.reset()
    q, v = _start(robot)
    q_in, v_in = q.copy(), v.copy()
    tau = np.zeros(robot.nv)
    state = check_state("plant", made.step(q, v, tau, dt), robot)
    if not (np.array_equal(q, q_in) and np.array_equal(v, v_in)):
        raise PartError("plant", made, "a plant whose step leaves its q and v inputs unchanged")
    check_state("plant", made.step(state[0], state[1], tau, dt), robot)
    made.reset()
    return made


def check_sensor(sensor: Sensor | SensorSpec, robot: Robot, seed: int = 0) -> Sensor:
    """A sensor (or a spec, built here): measurements of the robot's sizes, inputs untouched."""
    made = sensor.build(robot, seed) if not isinstance(sensor, Sensor) else sensor
    if not isinstance(made, Sensor):
        raise PartError("sensor", made, "an ivsrc.Sensor (or a spec whose build() makes one)")
    made.reset()
    q, v = _start(robot)
    q_in, v_in = q.copy(), v.copy()
    for k in range(3):
        check_measurement("sensor", made.measure(k * PAPER_H, q, v), robot)
    if not (np.array_equal(q, q_in) and np.array_equal(v, v_in)):
        raise PartError("sensor", made, "a sensor whose measure leaves its q and v unchanged")
    made.reset()
    return made


def check_actuator(actuator: Actuator | ActuatorSpec, robot: Robot,
                   plant: Plant | None = None) -> Actuator:
    """An actuator (or a spec, built here): the command kept, the applied torque of its size."""
    made = actuator if isinstance(actuator, Actuator) else actuator.build(robot, plant)  # type: ignore[arg-type]
    if not isinstance(made, Actuator):
        raise PartError("actuator", made, "an ivsrc.Actuator (or a spec whose build() makes one)")
    limit = made.torque_limit
    if limit is not None:
        vector("actuator torque_limit", limit, robot.nv, low=0.0, allow_inf=True)
    made.reset()
    for scale in (0.0, 1.0, 1e9):
        command = np.full(robot.nv, scale)
        kept = command.copy()
        tau = check_torque("actuator", made.apply(0.0, command), robot.nv)
        if not np.array_equal(command, kept):
            raise PartError("actuator", made, "an actuator that does not change the command "
                            "in place (it returns it, or a new array)")
        if limit is not None and np.any(np.abs(tau) > np.asarray(limit) * (1 + 1e-12)):
            raise PartError("actuator", tau, "an actuator that applies no more than its "
                            "torque_limit")
    made.reset()
    return made


def check_controller(spec: ControllerSpec, robot: Robot, reference: Reference,
                     h: float = PAPER_H) -> Controller:
    """A controller's spec: built, reset, a few steps of finite torque, told what was applied."""
    made = spec.build(robot, reference, h)
    if not isinstance(made, Controller) or getattr(made, "h", h) != h:
        raise PartError("controller", made, f"a spec whose build() makes an ivsrc.Controller "
                        f"of h = {h:g} s")
    q, v = _start(robot)
    made.reset(q, v)
    for k in range(3):
        tau = check_torque("controller", made.step(k * h, q, v), robot.nv)
        made.applied(tau)
    return made

"""Flags -> a :class:`ivsrc.Scenario`: the one mapping every command shares.

``simulate``, ``design``, ``check`` and ``sweep`` read the same flags into the
same scenario (the robot, the start and the motion, the controller and its
observer, the sensor, the plant, the actuator, h and the duration), or take it
whole from ``--scenario FILE``. Per-joint values are read in the order of
``--joints`` and put into the model's (:mod:`.order`); ``args`` is read, never
written. What each flag means is the library's: this module only says which
spec field a flag fills, and refuses a flag that the chosen parts would ignore.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ivsrc import (
    FilteredObserverSpec,
    IdealActuator,
    JointSensorSpec,
    MujocoPlantSpec,
    ParameterError,
    ParameterSchedule,
    ParameterSet,
    PerfectSensor,
    PinocchioPlantSpec,
    Robot,
    RobotSpec,
    Scenario,
    ShapeError,
    TDEObserverSpec,
    TorqueLimitSpec,
    controller_spec,
    is_mjcf,
    read_scenario,
)
from ivsrc._choices import COULOMB_VELOCITY, DEFAULT_OBSERVER_BANDWIDTH
from ivsrc._parser import defaults
from ivsrc.constants import PAPER_ROBOT
from ivsrc.model.parameters import MAX_JOINT_VALUE, MAX_PAYLOAD, MAX_PHASES

from .common import number
from .motion import reference, settle_tolerance, start_and_target
from .order import JointOrder

__all__ = ["Flags", "read", "SCENARIO_DESTS", "PER_JOINT"]

#: The flags (by attribute) that describe the scenario: refused beside ``--scenario``.
SCENARIO_DESTS = (
    "robot", "joints", "package_dir", "gravity", "mjcf", "q0_deg", "target_deg", "via_deg",
    "segment_time", "limits", "max_vel", "max_acc", "max_jerk", "sine_deg", "sine_hz",
    "controller", "pole", "kx1", "kx2", "delta", "switching", "h", "duration", "substeps",
    "payload_frame", "torque_limit", "no_torque_limit", "settle_tol", "plant",
    "mujoco_integrator", "encoder_counts", "velocity", "noise_v", "delay_samples", "dropout",
    "observer", "observer_bandwidth", "disturbance_bandwidth", "frozen_inertia", "armature",
    "coulomb_velocity", "friction_model", "nominal_friction")
#: Flags of one value per joint (or one for all), read in ``--joints`` order.
PER_JOINT = ("q0_deg", "target_deg", "max_vel", "max_acc", "max_jerk", "sine_deg", "pole",
             "kx1", "kx2", "delta", "torque_limit", "armature", "encoder_counts", "noise_v",
             "settle_tol")
#: More of them per command (in a sweep, these flags are the ends of swept ranges).
PER_JOINT_OF = {"simulate": ("viscous", "coulomb", "noise_q"),
                "compare": ("viscous", "coulomb", "noise_q"),
                "design": ("viscous", "coulomb", "noise_q"), "check": ("viscous", "coulomb"),
                "sweep": ()}
#: Controllers with the switching gains kx1, kx2, delta (and IVSRC's law).
SWITCHED = ("ivsrc", "ismc", "smc")


@dataclass(frozen=True)
class Flags:
    """What a command's flags say: the scenario, the joint order, the robot.

    Attributes:
        scenario: The run.
        order: ``--joints`` as given against the model's order.
        robot: The robot, loaded.
    """

    scenario: Scenario
    order: JointOrder
    robot: Robot


def _given(args: argparse.Namespace, dest: str) -> bool:
    return getattr(args, dest, None) != defaults(args.command).get(dest)


def _values(args: argparse.Namespace, order: JointOrder) -> dict[str, Any]:
    """Every per-joint flag's values in the model's order (rows of waypoints too)."""
    out: dict[str, Any] = {}
    for key in PER_JOINT + PER_JOINT_OF[args.command]:
        values = getattr(args, key, None)
        out[key] = None if values is None else order.to_model(values)
    out["via_deg"] = [order.to_model(v) for v in getattr(args, "via_deg", None) or []]
    return out


def _one_or_all(values: list[float] | None) -> float | tuple[float, ...] | None:
    if values is None:
        return None
    return float(values[0]) if len(values) == 1 else tuple(float(x) for x in values)


def read(args: argparse.Namespace) -> Flags:
    """The scenario the flags (or ``--scenario``) describe."""
    if getattr(args, "scenario", None):
        return _from_file(args)
    spec = _robot(args)
    robot = spec.load()
    frame = getattr(args, "payload_frame", None)
    if frame is not None and not robot.model.existFrame(frame):  # even while the payload is 0
        raise ParameterError("--payload-frame", frame,
                             f"a frame of the model (for example {robot.tip_frame!r})")
    order = JointOrder(args.joints or robot.joint_names, robot.joint_names)
    values = _values(args, order)
    q0, target = start_and_target(args, robot, values)
    scenario = Scenario(
        robot=spec, theta0=tuple(q0.tolist()), reference=reference(args, robot, q0, target, values),
        controller=_controller(args, values), observer=_observer(args, q0),
        nominal=nominal_friction(args.nominal_friction), truth=_truth(args, values),
        plant=_plant(args), sensor=_sensor(args, values, robot.nv),
        actuator=_actuator(args, values), h=args.h, duration=args.duration,
        substeps=getattr(args, "substeps", 1),
        seed=getattr(args, "seed", 0) if args.command != "sweep" else 0,
        settle_tolerance=settle_tolerance(robot, values["settle_tol"]))
    return Flags(scenario, order, robot)


def nominal_friction(words: list[str]) -> ParameterSet:
    """--nominal-friction: the nominal model's friction (the URDF's, none, or B and C)."""
    if words == ["urdf"]:
        return ParameterSet()
    if words == ["none"]:
        return ParameterSet(viscous=0.0, coulomb=0.0)
    try:
        b, c = (float(w) for w in words)
    except ValueError:
        raise ParameterError("--nominal-friction", " ".join(words), "urdf, none, or two "
                             "numbers: viscous B [N m s/rad] and Coulomb C [N m]") from None
    for label, x, unit in (("B", b, "N m s/rad"), ("C", c, "N m")):
        number(f"--nominal-friction {label}", x, unit=unit, low=0.0, low_open=False,
               high=MAX_JOINT_VALUE)
    return ParameterSet(viscous=b, coulomb=c)


def _from_file(args: argparse.Namespace) -> Flags:
    for dest in SCENARIO_DESTS + ("mass_error", "payload", "payload_at", "viscous", "coulomb",
                                  "noise_q", "seed"):
        if args.command in ("design", "check", "sweep") and dest in (
                "mass_error", "payload", "viscous", "coulomb", "noise_q", "seed"):
            continue  # a box's or a sweep's, not the scenario's
        if hasattr(args, dest) and _given(args, dest):
            raise ParameterError(f"--{dest.replace('_', '-')}", getattr(args, dest),
                                 "left out with --scenario (the file describes the run)")
    scenario = read_scenario(args.scenario, name="--scenario")
    robot = scenario.robot.load()
    return Flags(scenario, JointOrder(scenario.robot.joints or robot.joint_names,
                                      robot.joint_names), robot)


def _robot(args: argparse.Namespace) -> RobotSpec:
    """--robot or --mjcf (the file is the robot), the joints, the meshes, the gravity."""
    name = args.robot
    mjcf = getattr(args, "mjcf", None)
    if mjcf:
        if args.robot not in (None, PAPER_ROBOT):
            raise ParameterError("--robot", args.robot, "left out with --mjcf (the file is the "
                                 "robot)")
        if not Path(mjcf).is_file():
            raise ParameterError("--mjcf", mjcf, "an existing MJCF file")
        if not is_mjcf(Path(mjcf)):
            raise ParameterError("--mjcf", mjcf, "an MJCF file (its root element <mujoco>)")
        if getattr(args, "record", None):
            raise ParameterError("--record", args.record, "left out with --mjcf (an MJCF arm "
                                 "has no meshes for the viewer yet)")
        name = mjcf
    return RobotSpec(name=name, joints=None if args.joints is None else tuple(args.joints),
                     package_dirs=tuple(args.package_dir or ()), gravity=args.gravity)


def _controller(args: argparse.Namespace, values: dict[str, Any]) -> Any:
    """--controller and its gains (the others at the controller's defaults)."""
    name = getattr(args, "controller", None) or "ivsrc"
    settings: dict[str, Any] = {}
    if values["pole"] is not None:
        settings["poles"] = _one_or_all(values["pole"])
    for key in ("kx1", "kx2", "delta"):
        if values[key] is None or not _given(args, key):
            continue
        if name not in SWITCHED:
            raise ParameterError(f"--{key}", values[key], f"given with --controller "
                                 f"{', '.join(SWITCHED)} ({name} has no switching term)")
        settings[key] = _one_or_all(values[key])
    if args.switching is not None:
        if name not in ("ivsrc", "ismc"):
            raise ParameterError("--switching", args.switching, "given with --controller "
                                 "ivsrc or ismc (IVSRC's switching law)")
        settings["switching"] = args.switching
    return controller_spec(name, **settings)


def _observer(args: argparse.Namespace, q0: np.ndarray) -> Any:
    """--observer: the paper's, or the filtered one with its bandwidths; frozen at q0."""
    frozen = tuple(q0.tolist()) if getattr(args, "frozen_inertia", False) else None
    kind = getattr(args, "observer", "tde")
    if kind == "tde":
        for flag, value in (("--observer-bandwidth", getattr(args, "observer_bandwidth", None)),
                            ("--disturbance-bandwidth",
                             getattr(args, "disturbance_bandwidth", None))):
            if value is not None:
                raise ParameterError(flag, value, "given with --observer filtered")
        return TDEObserverSpec(frozen)
    bandwidth, dist = args.observer_bandwidth, args.disturbance_bandwidth
    for flag, value in (("--observer-bandwidth", bandwidth), ("--disturbance-bandwidth", dist)):
        if value is not None:  # a flag's bandwidth is a number (the library's inf: no filter)
            number(flag, value, unit="Hz", low=0.0)
    return FilteredObserverSpec(
        bandwidth=DEFAULT_OBSERVER_BANDWIDTH if bandwidth is None else bandwidth,
        disturbance_bandwidth=math.inf if dist is None else dist, frozen_at=frozen)


def _truth(args: argparse.Namespace, values: dict[str, Any]) -> ParameterSet | ParameterSchedule:
    """simulate's true arm (a schedule with --payload-at); the box commands' fixed parts."""
    armature = _one_or_all(values["armature"])
    if args.command not in ("simulate", "compare"):
        return ParameterSet(armature=armature)  # design's and check's box, a sweep's ranges
    base = ParameterSet.from_errors(args.mass_error, args.payload, args.payload_frame,
                                    viscous=_one_or_all(values["viscous"]),
                                    coulomb=_one_or_all(values["coulomb"]), armature=armature)
    if not args.payload_at:
        return base
    if len(args.payload_at) >= MAX_PHASES:
        raise ParameterError("--payload-at", f"{len(args.payload_at)} changes",
                             f"given at most {MAX_PHASES - 1} times")
    phases: list[tuple[float, ParameterSet]] = [(0.0, base)]
    for t, kg in sorted(args.payload_at):
        number("--payload-at T", t, unit="s", low=0.0)
        if t >= args.duration or t <= phases[-1][0]:
            raise ParameterError("--payload-at T", t, f"in (0, {args.duration:g}) s (--duration), "
                                 "one change per time")
        number("--payload-at KG", kg, unit="kg", low=0.0, low_open=False, high=MAX_PAYLOAD)
        phases.append((t, replace(base, payloads=ParameterSet.from_errors(
            payload=kg, payload_frame=args.payload_frame).payloads)))
    return ParameterSchedule(tuple(phases))


def _plant(args: argparse.Namespace) -> Any:
    """--plant: Pinocchio's (with the friction law's v_c) or MuJoCo's (of the arm or --mjcf)."""
    mjcf = getattr(args, "mjcf", None)
    plant = getattr(args, "plant", None) or ("mujoco" if mjcf else "pinocchio")
    integrator = getattr(args, "mujoco_integrator", None)
    if plant == "pinocchio":
        if integrator is not None:
            raise ParameterError("--mujoco-integrator", integrator, "given with --plant mujoco")
        if args.coulomb_velocity is not None and args.friction_model != "tanh":
            raise ParameterError("--coulomb-velocity", args.coulomb_velocity, "given with "
                                 "--friction-model tanh (exact dry friction has no "
                                 "regularization velocity)")
        vc = COULOMB_VELOCITY if args.coulomb_velocity is None else args.coulomb_velocity
        return PinocchioPlantSpec(coulomb_velocity=vc, friction_model=args.friction_model)
    for flag, value in (("--friction-model", None if args.friction_model == "exact"
                         else args.friction_model), ("--coulomb-velocity", args.coulomb_velocity)):
        if value is not None:
            raise ParameterError(flag, value, "left out with --plant mujoco (MuJoCo's friction "
                                 "is its frictionloss constraint)")
    return MujocoPlantSpec(integrator=integrator or "rk4", mjcf=mjcf)


def _sensor(args: argparse.Namespace, values: dict[str, Any], n: int) -> Any:
    """The drive's measurement the flags describe, or the exact state."""
    if args.command == "check":
        return PerfectSensor()
    for key in ("encoder_counts", "noise_q", "noise_v"):
        given = values.get(key)
        if given is not None and len(given) not in (1, n):  # even zeros: one per joint
            raise ShapeError(f"--{key.replace('_', '-')}", (n,), (len(given),))
    counts = _one_or_all(values["encoder_counts"])
    noise_q = _one_or_all(values.get("noise_q")) if args.command != "sweep" else 0.0
    noise_v = _one_or_all(values["noise_v"]) or 0.0
    exact = (counts is None and args.velocity == "measured" and not np.any(noise_q)
             and not np.any(noise_v) and args.delay_samples == 0 and args.dropout == 0)
    if exact:
        return PerfectSensor()
    return JointSensorSpec(counts=counts, noise_q=noise_q or 0.0, noise_v=noise_v,
                           velocity=args.velocity, delay_samples=args.delay_samples,
                           dropout=args.dropout)


def _actuator(args: argparse.Namespace, values: dict[str, Any]) -> Any:
    """The drives' torque limits: --torque-limit, none, or the URDF's (and an MJCF's drives)."""
    if args.no_torque_limit:
        return IdealActuator()
    return TorqueLimitSpec(limit=_one_or_all(values["torque_limit"]))

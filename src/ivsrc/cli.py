"""Command line: ``ivsrc simulate``, ``design``, ``check`` and ``reproduce``.

Angles on the command line are in degrees (labelled ``-deg``); everything
inside is SI (errata 7). Bad input prints one line, ``ivsrc: error: ...``,
to stderr and exits with status 2, without a traceback; the library's errors
name its parameters, and this module names the flag instead. ``ivsrc
design`` exits with status 1 when no gains meet the accuracy (the report says
why). The CLI only parses, calls the public API and prints.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from . import _validate
from ._choices import RECORD_FPS
from ._io import check_distinct, check_folder, check_writable, write_text_atomic
from ._joint_order import JointOrder
from ._parser import (
    DEFAULT_OBSERVER_BANDWIDTH,
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    build_parser,
    parse,
)
from ._progress import Progress
from .analysis.checks import (
    SampledLoopCheck,
    inertia_pairs,
    observer_check_pairs,
    sampled_loop_check,
)
from .analysis.design import SAFETY, DesignReport, design
from .analysis.executors import make_executor
from .analysis.feasibility import (
    FeasibilityReport,
    FitReport,
    check_feasibility,
    fit_and_design,
    percent,
)
from .analysis.noise import ObserverFactory
from .analysis.sampled_loop import MAX_DELAY, sampled_eta
from .analysis.sweep import (
    DEFAULT_DRAWS,
    FIGURES,
    TABLES,
    Dimension,
    SweepResult,
    SweepSpec,
    check_tables,
    sweep,
)
from .analysis.theorems import theorem1, theorem2
from .constants import (
    PAPER_DELTA,
    PAPER_KX1,
    PAPER_KX2,
    PAPER_POLE,
    PAPER_Q0,
    PAPER_ROBOT,
    PAPER_TARGET,
)
from .control.controller import IVSRC, surfaces_from_poles
from .control.filtered_observer import FilteredTimeDelayObserver
from .control.jerk_limited import JerkLimitedReference
from .control.reference import (
    ConstantReference,
    QuinticReference,
    Reference,
    SineReference,
    SumReference,
)
from .control.surface import IntegralSlidingSurface
from .errors import (
    DivergedError,
    ExecutorError,
    InfeasibleError,
    IvsrcError,
    MissingParameterError,
    ParameterError,
    ShapeError,
    interrupted,
)
from .model.parameters import (
    MAX_MASS_ERROR,
    MAX_PAYLOAD,
    ParameterSet,
    UncertaintySet,
    build_model,
)
from .model.robot import Robot, is_mjcf, load_robot
from .sim.actuator import Actuator, IdealActuator, TorqueLimit
from .sim.joint_sensor import JointSensor
from .sim.mujoco_plant import MujocoPlant
from .sim.plant import PinocchioPlant, Plant, PlantFactory
from .sim.result import SimulationResult
from .sim.simulate import check_run_size, simulate
from .sim.switched import SwitchedPlant

__all__ = ["main", "run_args", "build_parser", "run_simulate", "run_design"]

#: Library parameter -> the flag that sets it, for error messages.
FLAGS: dict[str, str] = {
    "pole": "--pole", "kx1": "--kx1", "kx2": "--kx2", "delta": "--delta", "h": "--h",
    "duration": "--duration", "substeps": "--substeps", "gravity": "--gravity",
    "mass_error": "--mass-error", "payload": "--payload", "payload frame": "--payload-frame",
    "joints": "--joints", "robot": "--robot", "fps": "--fps", "kappa": "--kappa",
    "N": "--N", "samples": "--samples", "out": "--out", "torque_limit": "--torque-limit",
    "margin": "--margin", "viscous": "--viscous", "coulomb": "--coulomb",
    "armature": "--armature", "coulomb_velocity": "--coulomb-velocity",
    "counts": "--encoder-counts", "noise_q": "--noise-q", "noise_v": "--noise-v",
    "velocity": "--velocity", "delay_samples": "--delay-samples", "dropout": "--dropout",
    "seed": "--seed", "bandwidth": "--observer-bandwidth",
    "disturbance_bandwidth": "--disturbance-bandwidth", "draws": "--draws", "grid": "--grid",
    "workers": "--workers", "executor": "--executor", "dask": "--dask", "resume": "--resume",
    "mjcf": "--mjcf", "integrator": "--mujoco-integrator",
    "mujoco_integrator": "--mujoco-integrator", "fmt": "--format", "dpi": "--dpi",
}
#: Exit status of a run that did not settle or diverged.
EXIT_NOT_SETTLED = 3
#: Exit status of a sweep whose executor failed.
EXIT_EXECUTOR = 4
def _plant_factory(args: argparse.Namespace) -> PlantFactory | None:
    """The corners' plant factory --plant names (None: Pinocchio's, the default)."""
    if (args.plant or "pinocchio") == "pinocchio":
        if args.mujoco_integrator is not None:
            raise ParameterError("--mujoco-integrator", args.mujoco_integrator,
                                 "given with --plant mujoco")
        return None
    integrator = args.mujoco_integrator or "rk4"
    return lambda robot, params: MujocoPlant.from_robot(robot, params, integrator=integrator)


def _range(flag: str, values: list[float], symmetric: bool) -> tuple[float, float]:
    if len(values) == 1:
        v = values[0]
        if symmetric and not 0.0 <= v < 1.0:
            raise ParameterError(flag, v, "in [0, 1) as one value E (it sweeps [-E, E]); "
                                 "LOW HIGH for a wider, one-sided range")
        return (-v, v) if symmetric else (0.0, v)
    if len(values) == 2:
        return (values[0], values[1])
    raise ShapeError(flag, (2,), (len(values),))


def _dimensions(args: argparse.Namespace) -> tuple[Dimension, ...]:
    dims = []
    for flag, name in (("--mass-uncertainty", "mass_error"), ("--payload", "payload"),
                       ("--viscous", "viscous"), ("--coulomb", "coulomb"),
                       ("--noise-q", "noise_q"), ("--h-range", "h"), ("--kx1-range", "kx1"),
                       ("--kx2-range", "kx2"), ("--delta-range", "delta")):
        values = getattr(args, flag[2:].replace("-", "_"))
        if values is not None:
            if len(values) == 1 and _SWEEP_BOUNDS.get(name, (-1.0, True, 0.0))[:2] == (0.0, True):
                raise ParameterError(flag, values[0], "LOW HIGH: one value v sweeps [0, v], "
                                     "and this parameter must stay above 0")
            lo, hi = _range(flag, values, name == "mass_error")
            dims.append(_dimension(flag, name, lo, hi))
    for link, lo, hi in args.link_mass_error or []:
        if f"link:{link}" in [d.name for d in dims] or not link:
            raise ParameterError("--link-mass-error", link or "''", "a link named once")
        dims.append(_dimension("--link-mass-error", f"link:{link}",
                               _number("--link-mass-error", lo), _number("--link-mass-error",
                                                                         hi)))
    if not dims:
        raise ParameterError("--mass-uncertainty", "none", "given, or another swept parameter "
                             "(--payload, --viscous, --coulomb, --noise-q, --h-range, "
                             "--kx1-range, --kx2-range, --delta-range, --link-mass-error)")
    return tuple(dims)


def _number(flag: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ParameterError(flag, text, "a number") from None


#: The range a swept parameter may take: (low, low excluded, high).
_SWEEP_BOUNDS = {"mass_error": (-1.0, True, MAX_MASS_ERROR), "payload": (0.0, False, MAX_PAYLOAD),
                 "viscous": (0.0, False, 1e6), "coulomb": (0.0, False, 1e6),
                 "noise_q": (0.0, False, math.pi), "h": (0.0, True, 1.0),
                 "kx1": (0.0, True, 1e6), "kx2": (0.0, True, 1e6), "delta": (0.0, True, 1e6)}


def _dimension(flag: str, name: str, lo: float, hi: float) -> Dimension:
    """One swept range, checked here so a bad range fails before any draw."""
    low, excluded, high = _SWEEP_BOUNDS.get(name, _SWEEP_BOUNDS["mass_error"])
    for x in (lo, hi):
        _validate.scalar(flag, x, low=low, low_open=excluded, high=high)
    if hi < lo:
        raise ParameterError(flag, f"{lo:g} {hi:g}", "LOW HIGH with LOW <= HIGH")
    return Dimension(name, lo, hi)


def _sweep_spec(args: argparse.Namespace) -> tuple[SweepSpec, Robot]:
    """The sweep the flags describe (per-joint values put into the model's order)."""
    robot = load_robot(args.robot, joints=args.joints)
    args.joint_order = JointOrder(args.joints or robot.joint_names, robot.joint_names)
    args.joint_order.reorder_args(args)
    n = robot.nv
    q0, target = _start_and_target(args, robot)
    defaults = {"pole": PAPER_POLE, "kx1": PAPER_KX1, "kx2": PAPER_KX2, "delta": PAPER_DELTA}
    for flag in ("kx1", "kx2", "delta"):
        if getattr(args, flag) is not None and getattr(args, f"{flag}_range") is not None:
            raise ParameterError(f"--{flag}", getattr(args, flag), f"left out with --{flag}-range "
                                 f"(the range sets {flag} of every joint, draw by draw)")
    gains = {flag: tuple(_validate.vector(f"--{flag}", getattr(args, flag) or [default], n,
                                          broadcast=True, low=0.0).tolist())
             for flag, default in defaults.items()}
    _check_payload_frame(args, robot)
    _check_sweep_flags(args)
    dims = _dimensions(args)
    _check_dimensions(args, robot, dims)
    check_run_size(args.duration, min([args.h] + [d.low for d in dims if d.name == "h"]), 1, n)
    if not args.allow_outside_limits:
        _check_inside(robot, q0, ConstantReference(target, n), args.duration,
                      "--q0-deg" if args.q0_deg is not None else "the start (the robot's "
                      "reference configuration; --q0-deg sets it)")
    _plant_factory(args)  # --mujoco-integrator without --plant mujoco is refused here
    spec = SweepSpec(robot=str(args.robot), target=tuple(target.tolist()), dimensions=dims,
                     plant=args.plant or "pinocchio",
                     mujoco_integrator=args.mujoco_integrator or "rk4",
                     joints=None if args.joints is None else tuple(args.joints),
                     theta0=tuple(q0.tolist()), duration=args.duration, h=args.h,
                     poles=gains["pole"], kx1=gains["kx1"], kx2=gains["kx2"],
                     delta=gains["delta"], payload_frame=args.payload_frame,
                     draws=DEFAULT_DRAWS if args.draws is None else args.draws,
                     grid=args.grid or 1, seed=args.seed,
                     method="grid" if args.grid is not None else args.method or "lhs",
                     eps1=math.radians(_validate.scalar("--epsilon1-deg", args.epsilon1_deg,
                                                        unit="deg", low=0.0)))
    return spec, robot


def _check_sweep_flags(args: argparse.Namespace) -> None:
    """Refuse flags the chosen points or executor would ignore."""
    if args.grid is not None:
        if args.grid < 1:
            raise ParameterError("--grid", args.grid, "an integer >= 1")
        for flag, value in (("--draws", args.draws), ("--method", args.method)):
            if value is not None:
                raise ParameterError(flag, value, "left out with --grid (a grid has K points "
                                     "per swept parameter)")
    if args.executor == "serial" and args.workers is not None:
        raise ParameterError("--workers", args.workers, "given with --executor process or dask")
    if args.executor != "dask" and args.dask is not None:
        raise ParameterError("--dask", args.dask, "given with --executor dask")
    args.dask = args.dask or "local"


def _check_dimensions(args: argparse.Namespace, robot: Robot, dims: tuple[Dimension, ...]
                      ) -> None:
    """Sample times under --duration, and links the model has, before any draw."""
    for d in dims:
        if d.name == "h" and d.high >= args.duration:
            raise ParameterError("--h-range", d.high, f"< --duration = {args.duration:g} s")
        if d.name.startswith("link:"):
            try:
                build_model(robot, ParameterSet(link_scales={d.name[5:]: 1.0}))
            except IvsrcError:
                raise ParameterError("--link-mass-error", d.name[5:], "a link or joint the "
                                     f"controlled joints move (e.g. {robot.joint_names[-1]})"
                                     ) from None


def run_sweep(args: argparse.Namespace) -> SweepResult:
    """``ivsrc sweep``: check everything, then run the draws on the chosen executor."""
    check_folder(args.out, "--out")
    spec, _ = _sweep_spec(args)
    check_tables()
    outputs = list(TABLES) + (list(FIGURES) if args.plot else [])
    for name in outputs:  # a folder being resumed: every output must be ours to replace
        if Path(args.out).is_dir():
            check_writable(Path(args.out) / name, "--out")
    executor, close = make_executor(args.executor, args.workers, args.dask)
    progress, close_bar = _bar(args.no_progress)
    try:
        result = sweep(spec, args.out, executor=executor, resume=args.resume,
                       progress=progress)
    except BaseException:
        close_bar()
        close(True)  # Ctrl-C or a failure: stop the workers now, not after their draws
        raise
    close_bar()
    close(False)
    return result


def _report_sweep(result: SweepResult, order: JointOrder) -> str:
    summary = result.summary()
    names = order.to_given(result.joint_names)
    width = max(5, max(len(j) for j in names))
    eps = summary["eps1_deg"]
    lines = [f"{result.spec.count} draws ({len(result.computed)} simulated now, "
             f"{summary['errors']} failed); max|q-q_s*| [deg] over the draws:",
             f"{'joint':<{width}}  {'median':>9} {'p90':>9} {'p99':>9} {'max':>9}  "
             f"over eps1 = {eps:g} deg  not settled  worst draw"]
    for name in names:
        j = summary["joints"][name]
        if j is None:
            lines.append(f"{name:<{width}}  every draw failed")
            continue
        lines.append(f"{name:<{width}}  {j['median_deg']:9.4g} {j['p90_deg']:9.4g} "
                     f"{j['p99_deg']:9.4g} {j['max_deg']:9.4g}  {j['over_eps1']:>20d}  "
                     f"{j['not_settled']:>11d}  {j['worst_draw']}")
    return "\n".join(lines)


def _main_sweep(args: argparse.Namespace) -> int:
    result = run_sweep(args)
    print(_report_sweep(result, args.joint_order))
    for path in TABLES:
        print(f"wrote {Path(args.out) / path}")
    if args.plot:
        from .viz.plots import save_figure, sweep_figures

        for name, fig in sweep_figures(result.columns(), args.joint_order.to_given(
                result.joint_names), eps1_deg=result.summary()["eps1_deg"]).items():
            print(f"wrote {save_figure(fig, Path(args.out) / f'{name}.png')}")
    if not any(not rec["error"] for rec in result.records):
        return EXIT_NOT_SETTLED  # every draw failed: the table says why, the status too
    return 0


def _start_and_target(args: argparse.Namespace, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """--q0-deg and --target-deg in SI, or the defaults: the paper's on two_link, else rest.

    The paper's motion is the default of the registry's ``two_link`` only (by name, not a
    URDF path that happens to be called so); any other robot is refused without a motion,
    since holding the start would "track perfectly" a motion that never happens.
    """
    paper = args.robot == PAPER_ROBOT and robot.nv == len(PAPER_TARGET)
    if not paper and args.target_deg is None and not getattr(args, "via_deg", None) \
            and getattr(args, "sine_deg", None) is None:
        why = (f"{PAPER_ROBOT}'s default motion (the paper's) moves both its joints, not "
               "a --joints subset" if args.robot == PAPER_ROBOT else
               f"{args.robot} has no default motion (only {PAPER_ROBOT} has one, the paper's)")
        give = ("give --target-deg, --via-deg waypoints or a --sine-deg scan"
                if hasattr(args, "via_deg") else "give --target-deg")
        raise MissingParameterError("--target-deg", f"{why}; {give}")
    q0 = ((np.array(PAPER_Q0) if paper else robot.theta_ref) if args.q0_deg is None
          else _coordinates("--q0-deg", args.q0_deg, robot))
    if args.target_deg is not None:
        return q0, _coordinates("--target-deg", args.target_deg, robot)
    return q0, np.array(PAPER_TARGET) if paper and not getattr(args, "via_deg", None) else q0


def _robot_and_motion(args: argparse.Namespace) -> tuple[Robot, np.ndarray, Reference]:
    robot = load_robot(args.robot, joints=args.joints, package_dirs=args.package_dir,
                       gravity=args.gravity)
    # Per-joint values come in the order of --joints; the library works in the model's,
    # and the output goes back to the given one (args.joint_order).
    args.joint_order = JointOrder(args.joints or robot.joint_names, robot.joint_names)
    args.joint_order.reorder_args(args)
    n = robot.nv
    q0, target = _start_and_target(args, robot)
    for flag, values in (("--pole", args.pole), ("--kx1", args.kx1), ("--kx2", args.kx2),
                         ("--delta", args.delta)):
        if len(values) not in (1, n):
            raise ShapeError(flag, (n,), (len(values),))
    reference = _reference(args, robot, q0, target)
    if not getattr(args, "allow_outside_limits", True):
        _check_inside(robot, q0, reference, args.duration,
                      "--q0-deg" if args.q0_deg is not None else
                      "the start (the robot's reference configuration; --q0-deg sets it)")
    return robot, q0, reference


def _check_inside(robot: Robot, q0: np.ndarray, reference: Reference, duration: float,
                  start: str) -> None:
    """The start and the reference stay inside the URDF's position limits."""
    lo, hi = robot.lower_limits - 1e-9, robot.upper_limits + 1e-9
    t = np.linspace(0.0, duration, 201)
    moving = "--target-deg" if isinstance(reference, ConstantReference) else \
        "the reference (--via-deg, --target-deg, --sine-deg)"
    for flag, rows, times in ((start, q0[None, :], t[:1]),
                              (moving, np.asarray(reference.sample(t)[0]), t)):
        bad = (rows < lo) | (rows > hi)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            name = robot.joint_names[int(j)]
            scale = 1.0 if robot.prismatic[j] else 180.0 / math.pi
            span = scale * np.array([robot.lower_limits[j], robot.upper_limits[j]])
            raise ParameterError(flag, float(scale * rows[k, j]),
                                 f"inside joint {name}'s URDF range [{span[0]:.4g}, "
                                 f"{span[1]:.4g}] (at t = {times[k]:.3g} s), or "
                                 "--allow-outside-limits")


def _coordinates(flag: str, values: _validate.ArrayLike, robot: Robot) -> np.ndarray:
    """A ``-deg`` flag's values in SI: degrees -> rad, but metres as they are (prismatic)."""
    x = _validate.vector(flag, values, robot.nv, unit="deg", broadcast=True)
    return np.where(robot.prismatic, x, np.deg2rad(x))


def _shown(theta: np.ndarray, robot: Robot) -> np.ndarray:
    """Coordinates as the CLI writes them: degrees, or metres for a prismatic joint."""
    return np.where(robot.prismatic, theta, np.rad2deg(theta))


def _reference(args: argparse.Namespace, robot: Robot, q0: np.ndarray,
               target: np.ndarray) -> Reference:
    """The motion the flags describe: a target, waypoints (quintic or jerk-limited), a sine."""
    n = robot.nv
    ref: Reference = ConstantReference(target, n)
    if args.segment_time is not None and args.limits:
        raise ParameterError("--segment-time", args.segment_time, "left out with --limits (one "
                             "timing: quintic segments or jerk-limited ones)")
    if not args.via_deg and (args.segment_time is not None or args.limits):
        raise ParameterError("--segment-time" if args.limits is False else "--limits", True,
                             "given with --via-deg (they time waypoints)")
    if args.via_deg:
        vias = [_coordinates("--via-deg", v, robot) for v in args.via_deg]
        points = np.array([q0, *vias] + ([target] if args.target_deg is not None else []))
        if args.segment_time is not None:
            step = _validate.scalar("--segment-time", args.segment_time, unit="s", low=0.0)
            ref = QuinticReference(step * np.arange(len(points)), points)
        elif args.limits:
            acc = _validate.vector("--max-acc", args.max_acc, n, unit="rad/s^2", broadcast=True,
                                   low=0.0)
            jerk = _validate.vector("--max-jerk", args.max_jerk, n, unit="rad/s^3",
                                    broadcast=True, low=0.0)
            if args.max_vel is None:
                ref = JerkLimitedReference.from_robot(robot, points, acc, jerk)
            else:
                vel = _validate.vector("--max-vel", args.max_vel, n, unit="rad/s",
                                       broadcast=True, low=0.0)
                ref = JerkLimitedReference(points, vel, acc, jerk)
        else:
            raise ParameterError("--via-deg", f"{len(vias)} waypoint(s) and no timing",
                                 "given with --segment-time S (quintic) or --limits "
                                 "(jerk-limited)")
    if args.sine_deg is not None:
        amp = _coordinates("--sine-deg", _validate.vector("--sine-deg", args.sine_deg, n,
                                                          unit="deg", broadcast=True), robot)
        ref = SumReference(ref, SineReference(amp, _validate.scalar(
            "--sine-hz", args.sine_hz, unit="Hz", low=0.0)))
    return ref


def _reference_limits(robot: Robot, ref: Reference, t: np.ndarray) -> dict[str, Any]:
    """Whether the reference itself stays inside the URDF's position and velocity limits."""
    theta, dtheta, _ = ref.sample(t)
    inside = bool(np.all((theta >= robot.lower_limits) & (theta <= robot.upper_limits)))
    ratio = np.max(np.abs(dtheta) / robot.velocity_limits, axis=0)
    return {"reference_within_position_limits": inside,
            "reference_velocity_over_limit": ratio.tolist(),
            "reference_within_limits": bool(inside and np.all(ratio <= 1.0))}


def _settings(args: argparse.Namespace, robot: Robot, q0: np.ndarray,
              target: Reference) -> dict[str, Any]:
    return {
        "robot": args.robot, "joint_names": list(robot.joint_names),
        "q0_deg": _shown(q0, robot).tolist(),
        "target_deg": _shown(np.asarray(target.at(args.duration)[0]), robot).tolist(),
        "reference": type(target).__name__,
        "pole": list(args.pole), "kx1": list(args.kx1), "kx2": list(args.kx2),
        "delta": list(args.delta), "gravity": robot.gravity,
        # simulate's one true error, or the box of design and check (--mass-uncertainty)
        "mass_error" if args.command == "simulate" else "mass_uncertainty": args.mass_error,
        "payload": args.payload, "payload_frame": args.payload_frame or robot.tip_frame,
        "welded": list(robot.welded), "mimic_locked": list(robot.mimic_locked),
    }


def _torque_limit(args: argparse.Namespace, robot: Robot) -> np.ndarray:
    """The torque limit per joint [N m]: --torque-limit, none, or the URDF's (inf = none)."""
    if args.no_torque_limit:
        return np.full(robot.nv, np.inf)
    if args.torque_limit is None:
        return robot.effort_limits
    return _validate.vector("--torque-limit", args.torque_limit, robot.nv, unit="N m",
                            broadcast=True, low=0.0, allow_inf=True)


def _per_joint(flag: str, values: list[float] | None, n: int, unit: str
               ) -> tuple[float, ...] | None:
    """A per-joint flag's values (one broadcast or one per joint, each >= 0), or None."""
    if values is None:
        return None
    return tuple(_validate.vector(flag, values, n, unit=unit, broadcast=True, low=0.0,
                                  low_open=False).tolist())


def _physics(args: argparse.Namespace, robot: Robot) -> dict[str, tuple[float, ...] | None]:
    """``--viscous``, ``--coulomb``, ``--armature`` as ParameterSet fields."""
    n = robot.nv
    return {"viscous": _per_joint("--viscous", args.viscous, n, "N m s/rad"),
            "coulomb": _per_joint("--coulomb", args.coulomb, n, "N m"),
            "armature": _per_joint("--armature", args.armature, n, "kg m^2")}


def _truth(args: argparse.Namespace, robot: Robot
           ) -> tuple[Plant, list[tuple[str, ParameterSet]]]:
    """The simulated arm (switched when --payload-at is given) and its parameter sets."""
    phys = _physics(args, robot)
    vc = _validate.scalar("--coulomb-velocity", args.coulomb_velocity, unit="rad/s", low=0.0)
    base = ParameterSet.from_errors(args.mass_error, args.payload, args.payload_frame,
                                    viscous=phys["viscous"], coulomb=phys["coulomb"],
                                    armature=phys["armature"])
    if args.plant == "mujoco":
        if args.payload_at:
            raise ParameterError("--payload-at", "given", "left out with --plant mujoco (the "
                                 "MuJoCo plant does not switch its parameters)")
        integrator = args.mujoco_integrator or "rk4"
        if args.mjcf:
            _mjcf_truth_only(args, base)
            return (MujocoPlant.from_mjcf(robot, args.mjcf, integrator=integrator,
                                          mass_scale=base.mass_scale), [("simulated", base)])
        return (MujocoPlant.from_robot(robot, base, integrator=integrator),
                [("simulated", base)])
    _plant_factory(args)  # --mujoco-integrator without --plant mujoco is refused there
    if not args.payload_at:
        return PinocchioPlant(robot, base, coulomb_velocity=vc), [("simulated", base)]
    schedule = [(0.0, base)]
    for t, kg in sorted(args.payload_at):
        t = _validate.scalar("--payload-at T", t, unit="s", low=0.0)
        if t >= args.duration or t <= schedule[-1][0]:
            raise ParameterError("--payload-at T", t, f"in (0, {args.duration:g}) s (--duration), "
                                 "one change per time")
        kg = _validate.scalar("--payload-at KG", kg, unit="kg", low=0.0, low_open=False)
        schedule.append((t, replace(base, payloads=ParameterSet.from_errors(
            payload=kg, payload_frame=args.payload_frame).payloads)))
    labels = ["simulated"] + [f"simulated from t = {t:g} s" for t, _ in schedule[1:]]
    return (SwitchedPlant.from_parameters(robot, schedule, coulomb_velocity=vc),
            list(zip(labels, [p for _, p in schedule], strict=True)))


def _mjcf_robot(args: argparse.Namespace) -> None:
    """``--mjcf FILE``: the robot is the file, and the plant MuJoCo unless --plant says not."""
    args.plant = args.plant or ("mujoco" if args.mjcf else "pinocchio")
    if not args.mjcf:
        return
    if args.robot != PAPER_ROBOT:
        raise ParameterError("--robot", args.robot, "left out with --mjcf (the file is the robot)")
    path = Path(args.mjcf)
    if not path.is_file():
        raise ParameterError("--mjcf", args.mjcf, "an existing MJCF file")
    if not is_mjcf(path):
        raise ParameterError("--mjcf", args.mjcf, "an MJCF file (its root element <mujoco>)")
    if args.record:
        raise ParameterError("--record", args.record, "left out with --mjcf (an MJCF arm has "
                             "no meshes for the viewer yet)")
    args.robot = args.mjcf


def _mjcf_truth_only(args: argparse.Namespace, base: ParameterSet) -> None:
    """The MJCF file is the true arm: only --mass-error changes it (scales its masses)."""
    if base.payloads or any(getattr(base, k) is not None for k in ("viscous", "coulomb",
                                                                    "armature")):
        flag = "--payload" if base.payloads else "--viscous, --coulomb, --armature"
        raise ParameterError(flag, "given", "left out with --mjcf and --plant mujoco (the file "
                             "is the true arm, its own damping and armature included; "
                             "--mass-error scales its masses)")


def _sensor(args: argparse.Namespace, robot: Robot) -> JointSensor | None:
    """The drive's measurement the flags describe, or None for the exact state."""
    if args.seed < 0:
        raise ParameterError("--seed", args.seed, "an integer >= 0")
    n = robot.nv
    noise_q = _validate.vector("--noise-q", args.noise_q, n, unit="rad", broadcast=True)
    noise_v = _validate.vector("--noise-v", args.noise_v, n, unit="rad/s", broadcast=True)
    if (args.encoder_counts is None and args.velocity == "measured" and not noise_q.any()
            and not noise_v.any() and args.delay_samples == 0 and args.dropout == 0):
        return None
    samples = int(round(args.duration / args.h))
    if args.delay_samples >= samples:
        raise ParameterError("--delay-samples", args.delay_samples,
                             f"< the run's {samples} samples (--duration / --h)")
    return JointSensor(robot, counts=args.encoder_counts, noise_q=noise_q, noise_v=noise_v,
                       velocity=args.velocity, delay_samples=args.delay_samples,
                       dropout=args.dropout, seed=args.seed)


def _observer(args: argparse.Namespace, robot: Robot, q0: np.ndarray | None
              ) -> ObserverFactory | None:
    """``--observer``: None for the paper's, else a factory of the filtered observer."""
    if args.observer == "tde":
        for flag, value in (("--observer-bandwidth", args.observer_bandwidth),
                            ("--disturbance-bandwidth", args.disturbance_bandwidth)):
            if value is not None:
                raise ParameterError(flag, value, "given with --observer filtered")
        return None
    bandwidth = (DEFAULT_OBSERVER_BANDWIDTH if args.observer_bandwidth is None
                 else _validate.scalar("--observer-bandwidth", args.observer_bandwidth,
                                       unit="Hz", low=0.0))
    dist = (math.inf if args.disturbance_bandwidth is None
            else _validate.scalar("--disturbance-bandwidth", args.disturbance_bandwidth,
                                  unit="Hz", low=0.0))
    frozen = None if q0 is None else robot.configuration(q0)

    def factory(model: Any, h: float) -> FilteredTimeDelayObserver:
        return FilteredTimeDelayObserver(model, h, bandwidth, disturbance_bandwidth=dist,
                                         frozen_q=frozen)

    factory(robot.model, args.h)  # bad bandwidths fail here, before any simulation
    return factory


def _measurement_settings(args: argparse.Namespace) -> dict[str, Any]:
    return {"sensor": {"encoder_counts": args.encoder_counts, "velocity": args.velocity,
                       "noise_q": list(args.noise_q), "noise_v": list(args.noise_v),
                       "delay_samples": args.delay_samples, "dropout": args.dropout,
                       "seed": args.seed},
            "observer": {"kind": args.observer, "bandwidth": args.observer_bandwidth
                         if args.observer_bandwidth is not None or args.observer == "tde"
                         else DEFAULT_OBSERVER_BANDWIDTH,
                         "disturbance_bandwidth": args.disturbance_bandwidth}}


def _actuator(limit: np.ndarray) -> Actuator:
    return TorqueLimit(limit) if np.isfinite(limit).any() else IdealActuator()


def _gains(args: argparse.Namespace) -> dict[str, Any]:
    return {"kx1": args.kx1, "kx2": args.kx2, "delta": args.delta}


def _check_record(args: argparse.Namespace) -> None:
    """--fps and --no-loop: given with --record, and a frame rate the samples can feed."""
    if args.record:
        args.fps = RECORD_FPS if args.fps is None else args.fps
        fps = _validate.scalar("--fps", args.fps, unit="1/s", low=0.0)
        if fps * _validate.scalar("--h", args.h, unit="s", low=0.0) > 1.0 + 1e-9:
            raise ParameterError("--fps", fps, f"<= the sample rate 1/h = {1 / args.h:g} 1/s")
        return
    for flag, value in (("--no-loop", args.no_loop or None), ("--fps", args.fps)):
        if value is not None:
            raise ParameterError(flag, value, "given with --record (it says how the "
                                 "recording plays)")


def run_simulate(args: argparse.Namespace) -> tuple[SimulationResult, Robot]:
    """Build everything ``ivsrc simulate`` describes and run it; returns result and robot.

    Raises:
        InfeasibleError: the predicted motion violates a limit (without --allow-infeasible).
    """
    _check_outputs(args, {"--json": args.json, "--record": args.record})
    _check_record(args)
    if args.substeps < 1:
        raise ParameterError("--substeps", args.substeps, "an integer >= 1")
    _mjcf_robot(args)
    robot, q0, target = _robot_and_motion(args)
    _check_payload_frame(args, robot)
    check_run_size(args.duration, args.h, args.substeps, robot.nv)  # h, duration named first
    plant, truths = _truth(args, robot)
    # Before anything the size of the run is allocated (the feasibility check's samples too).
    check_run_size(args.duration, args.h,
                   args.substeps * plant.substeps(args.h / args.substeps), robot.nv)
    if args.record:
        robot.visual_model()  # meshes that cannot load fail here, before the simulation
    sensor = _sensor(args, robot)
    factory = _observer(args, robot, q0 if args.frozen_inertia else None)
    surfaces = surfaces_from_poles(args.pole, robot.nv)
    limit = _torque_limit(args, robot)
    if isinstance(plant, MujocoPlant) and args.torque_limit is None and not args.no_torque_limit:
        limit = np.minimum(limit, plant.effort_limits)  # an MJCF's drives limit the torque too
    controller = IVSRC(robot, target, surfaces=surfaces, h=args.h, **_gains(args),
                       frozen_inertia_at=q0 if args.frozen_inertia else None,
                       observer=None if factory is None else factory(robot.model, args.h))
    if not args.allow_infeasible:
        check = check_feasibility(robot, q0, target, surfaces=surfaces, h=args.h,
                                  duration=args.duration, torque_limit=limit,
                                  uncertainty=[("nominal", ParameterSet()), *truths],
                                  coulomb_velocity=args.coulomb_velocity, **_gains(args))
        if not check.ok:
            raise InfeasibleError(f"infeasible motion: {check.describe()}; --allow-infeasible "
                                  "runs it anyway, ivsrc design --fit-limits finds a feasible "
                                  "surface", check)
    loop_settings = _sampled_loop_warning(
        args, robot, surfaces, truths,
        [q0, *np.asarray(target.sample(np.linspace(0.0, args.duration, 5))[0])])
    settings = _settings(args, robot, q0, target)
    settings["sampled_loop"] = loop_settings
    settings.update(frozen_inertia=bool(args.frozen_inertia),
                    torque_limit=[None if np.isinf(x) else float(x) for x in limit],
                    **_reference_limits(robot, target, args.h * np.arange(
                        int(round(args.duration / args.h)) + 1)),
                    **_physics_settings(args, plant), **_measurement_settings(args))
    if args.settle_tol is not None:
        tol = _validate.vector("--settle-tol", args.settle_tol, robot.nv, unit="deg",
                               broadcast=True, low=0.0)
        settings["settle_tolerance"] = _coordinates("--settle-tol", tol, robot).tolist()
    result = simulate(plant, controller, q0, args.duration, substeps=args.substeps,
                      actuator=_actuator(limit), settings=settings, sensor=sensor)
    return result, robot


def _sampled_loop_warning(args: argparse.Namespace, robot: Robot,
                          surfaces: Sequence[IntegralSlidingSurface],
                          truths: list[tuple[str, ParameterSet]],
                          configurations: list[np.ndarray]) -> dict[str, Any]:
    """The sampled-loop check for the simulated arm; warn (or, --strict, refuse) near its edge.

    The inertia ratios are those of the arm about to be simulated (mass error, payload,
    rotor inertia) against the nominal model, at the start and along the reference. Modelled
    for the paper's observer on a measured velocity, up to MAX_DELAY samples of delay.
    """
    why = _not_modelled(args)
    if why:
        return {"analysed": False, "why": why, "warning": None}
    n = len(surfaces)
    k1, k2, dl = (_validate.vector(flag, getattr(args, flag[2:]), n, broadcast=True, low=0.0)
                  for flag in ("--kx1", "--kx2", "--delta"))
    pairs = inertia_pairs(robot, truths, None, configurations)
    ratios = observer_check_pairs(pairs, len(configurations))
    check = sampled_loop_check(surfaces, k1, k2, dl, args.h, delay=args.delay_samples,
                               rho=(ratios.rho_min, ratios.rho_max), pairs=pairs)
    warning = _loop_warning(check, robot, args.h)
    if warning is not None and args.strict:
        raise ParameterError("--h", args.h, f"a sample time the gains are stable at (--strict): "
                             f"{warning}")
    if warning is not None:
        print(f"ivsrc: warning: {warning}", file=sys.stderr)
    return {"analysed": True, **asdict(check), "warning": warning}


def _not_modelled(args: argparse.Namespace) -> str:
    """Why the sampled-loop check does not model this run's loop ('' when it does)."""
    if args.observer != "tde":
        return "--observer filtered adds a lag the check does not model"
    if args.velocity != "measured":
        return "--velocity difference adds a lag the check does not model"
    if args.delay_samples > MAX_DELAY:
        return f"--delay-samples over {MAX_DELAY}"
    return ""


def _loop_warning(check: SampledLoopCheck, robot: Robot, h: float) -> str | None:
    """The warning line for a check that fails or passes within SAFETY of a joint's limit."""
    share = [x / y if y > 0 else math.inf for x, y in zip(check.slope_h, check.limit,
                                                          strict=True)]
    worst = int(np.argmax(share))
    slope = f"h (kx1 + kx2/delta) = {check.slope_h[worst]:.3g} on joint {robot.joint_names[worst]}"
    where = (f"h = {h:g} s, Kp included, rho in [{check.rho_min:.3g}, {check.rho_max:.3g}], "
             f"delay {check.delay}")
    if check.limit[worst] == 0.0:
        cause = ("with a delay the estimate itself needs rho well under 1" if check.delay
                 else "h Kp must stay under 4/rho - 2")
        return (f"the sampled loop is unstable at every switching slope ({where}): {cause}; "
                "a smaller --h, a slower --pole"
                + (", no delay or a lighter nominal model" if check.delay else "") + " fix it")
    if not check.ok:
        cycle = check.limit_cycle[worst]
        return (f"the sampled loop is unstable: {slope} against its limit "
                f"{check.limit[worst]:.3g} ({where}"
                + (f", spectral radius {check.radius:.4g}" if check.radius is not None else "")
                + "); expect " + (f"a period-2 oscillation of |s| about {cycle:.3g} rad/s"
                                  if cycle else "divergence or a sustained oscillation")
                + "; a smaller --h or smaller gains fix it")
    if share[worst] >= SAFETY:
        return (f"the sampled loop is within {1 - SAFETY:.0%} of its stability limit: {slope} "
                f"against {check.limit[worst]:.3g} ({where}); a model error can tip it over")
    return None


def _physics_settings(args: argparse.Namespace, plant: Plant) -> dict[str, Any]:
    """The friction and rotor inertia the simulated arm has (the first phase's), and the changes."""
    first = plant.plants[0] if isinstance(plant, SwitchedPlant) else plant
    if isinstance(first, MujocoPlant):
        return {"plant": "mujoco", "mujoco_integrator": first.integrator,
                "viscous": first.viscous.tolist(), "coulomb": [0.0] * first.robot.nv,
                "mujoco_frictionloss": first.frictionloss.tolist(),
                "mujoco_stiffness": first.stiffness.tolist(),
                "armature": first.armature.tolist(), "plant_substeps": first.substeps(args.h),
                "payload_at": []}
    assert isinstance(first, PinocchioPlant)
    return {"plant": "pinocchio", "viscous": first.viscous.tolist(),
            "coulomb": first.coulomb.tolist(),
            "armature": np.asarray(first.model.armature).tolist(),
            "coulomb_velocity": first.coulomb_velocity,
            "plant_substeps": first.substeps(args.h / args.substeps),
            "payload_at": [list(x) for x in sorted(args.payload_at or [])]}


def _check_payload_frame(args: argparse.Namespace, robot: Robot) -> None:
    """--payload-frame names a frame of the model, even while the payload is 0."""
    frame = args.payload_frame
    if frame is not None and not robot.model.existFrame(frame):
        raise ParameterError("--payload-frame", frame,
                             f"a frame of the model (for example {robot.tip_frame!r})")


def _needs_robot(args: argparse.Namespace) -> None:
    """``design`` without --robot evaluates the theorems only: refuse what it would ignore."""
    given = [("--viscous", args.viscous), ("--coulomb", args.coulomb),
             ("--armature", args.armature), ("--encoder-counts", args.encoder_counts),
             ("--velocity", None if args.velocity == "measured" else args.velocity),
             ("--noise-q", args.noise_q if any(args.noise_q) else None),
             ("--noise-v", args.noise_v if any(args.noise_v) else None),
             ("--delay-samples", args.delay_samples or None),
             ("--dropout", args.dropout or None),
             ("--observer", None if args.observer == "tde" else args.observer),
             ("--fit-limits", args.fit_limits or None), *_given_motion_and_box(args)]
    for flag, value in given:
        if value is not None:
            raise ParameterError(flag, value, "used with --robot (without it design evaluates "
                                 "Theorems 1 and 2 for the given numbers only)")


#: The robot, motion and box flags ``design`` uses only with --robot.
_ROBOT_FLAGS = ("--joints", "--package-dir", "--q0-deg", "--target-deg", "--via-deg",
                "--segment-time", "--limits", "--max-vel", "--max-acc", "--max-jerk",
                "--sine-deg", "--sine-hz", "--gravity", "--payload-frame", "--torque-limit",
                "--no-torque-limit", "--mass-uncertainty", "--payload", "--samples", "--plant",
                "--mujoco-integrator", "--allow-outside-limits", "--margin", "--bound",
                "--duration", "--substeps", "--observer-bandwidth", "--disturbance-bandwidth",
                "--seed")


def _given_motion_and_box(args: argparse.Namespace) -> list[tuple[str, Any]]:
    """The flags of :data:`_ROBOT_FLAGS` that differ from a bare ``ivsrc design``."""
    bare = vars(parse(["design"]))
    dest = {"--mass-uncertainty": "mass_error"}
    out = []
    for flag in _ROBOT_FLAGS:
        key = dest.get(flag, flag[2:].replace("-", "_"))
        if getattr(args, key) != bare[key]:
            out.append((flag, getattr(args, key)))
    return out


def _check_outputs(args: argparse.Namespace, outputs: dict[str, str | None]) -> None:
    """Every output writable as a regular file, none equal to the robot file or another output."""
    for name, path in outputs.items():
        if path is not None:
            check_writable(path, name)
    robot = getattr(args, "robot", None)
    inputs = {"--robot": robot if robot is not None and os.path.isfile(robot) else None}
    check_distinct(outputs, inputs)


def _interval(flag: str, values: list[float]) -> float | tuple[float, float]:
    """One value (``--mass-uncertainty E``: [-E, E]; ``--payload m``: [0, m]) or LOW HIGH."""
    if len(values) == 1:
        high = 1.0 if flag == "--mass-uncertainty" else math.inf
        if not 0.0 <= values[0] < high:
            raise ParameterError(flag, values[0], "in [0, 1) as one value E (the box [-E, +E]); "
                                 "LOW HIGH for a wider, one-sided interval" if high == 1.0
                                 else ">= 0 and finite as one value m (the box [0, m])")
        return values[0]
    if len(values) == 2:
        return (values[0], values[1])
    raise ShapeError(flag, (2,), (len(values),))


def _box(args: argparse.Namespace, robot: Robot) -> UncertaintySet:
    phys = _physics(args, robot)
    if phys["armature"] is not None:
        raise ParameterError("--armature", args.armature, "left out of design and check (the "
                             "box spans masses, payload and friction; the rotor inertia is "
                             "the nominal model's)")
    return UncertaintySet(_interval("--mass-uncertainty", args.mass_error),
                          _interval("--payload", args.payload), args.payload_frame,
                          viscous=phys["viscous"], coulomb=phys["coulomb"])


def run_check(args: argparse.Namespace) -> FeasibilityReport:
    """``ivsrc check``: the predicted motion against the arm's limits."""
    _check_outputs(args, {"--json": args.json})
    eps1 = math.radians(_validate.scalar("--epsilon1-deg", args.epsilon1_deg, unit="deg",
                                         low=0.0))
    robot, q0, target = _robot_and_motion(args)
    return check_feasibility(robot, q0, target, h=args.h, duration=args.duration,
                             surfaces=surfaces_from_poles(args.pole, robot.nv),
                             uncertainty=_box(args, robot), torque_limit=_torque_limit(args, robot),
                             eps1=eps1, **_gains(args))


def _design_theorems(args: argparse.Namespace, eps1: float) -> dict[str, Any]:
    """``ivsrc design`` without ``--robot``: Theorems 1 and 2 for the given numbers."""
    for flag in ("pole", "kx1", "kx2", "delta"):
        if len(getattr(args, flag)) != 1:
            raise ShapeError(f"--{flag}", (1,), (len(getattr(args, flag)),))
    _needs_robot(args)
    surface = IntegralSlidingSurface.from_double_pole(args.pole[0])
    t1 = theorem1(surface, args.kappa)
    t2 = theorem2(args.kx1[0], args.kx2[0], args.delta[0], args.n_bound)
    loop = sampled_loop_check([surface], args.kx1, args.kx2, args.delta, args.h)
    sampled = sampled_eta(args.kx1[0], args.kx2[0], args.delta[0], args.n_bound, args.h)
    gamma = t1.gamma_for(eps1)
    tight_gamma = t1.gamma_for(eps1, tight=True)
    return {
        "pole": args.pole[0], "Kp": surface.kp, "KI": surface.ki,
        "K": t1.K, "kappa": t1.kappa, "kappa_optimal": args.kappa is None,
        "eps1_over_gamma": t1.eps1_over_gamma, "eps2_over_gamma": t1.eps2_over_gamma,
        "epsilon1": eps1, "epsilon1_deg": args.epsilon1_deg, "gamma": gamma,
        "tight_eps1_over_gamma": t1.tight_eps1_over_gamma,
        "tight_eps2_over_gamma": t1.tight_eps2_over_gamma, "tight_gamma": tight_gamma,
        "kx1": args.kx1[0], "kx2": args.kx2[0], "delta": args.delta[0], "N": args.n_bound,
        "eta": t2.eta, "alpha1": t2.alpha1, "beta1": t2.beta1,
        "condition_39": t2.condition_39,
        "sampled_eta": sampled.eta if sampled.exists else None,
        "sampled_map_monotone": sampled.monotone,
        "certified": bool(loop.ok and sampled.exists and sampled.eta <= gamma),
        "certified_tight": bool(loop.ok and sampled.exists and sampled.eta <= tight_gamma),
        # No invariant interval (e.g. h kx1 >= 2): nothing to certify.
        "certified_eps1_deg": math.degrees(t1.eps1_for(sampled.eta)) if sampled.exists
        else None,
        "tight_certified_eps1_deg": math.degrees(t1.eps1_for(sampled.eta, tight=True))
        if sampled.exists else None,
        "h": args.h, "sampled_loop_slope_h": loop.slope_h[0],
        "sampled_loop_limit": loop.limit[0], "sampled_loop_kind": loop.kind[0],
        "sampled_loop_ok": loop.ok, "sampled_loop_limit_cycle": loop.limit_cycle[0],
    }


def _fit(args: argparse.Namespace, robot: Robot, q0: np.ndarray, target: Reference,
         box: UncertaintySet, eps1: float) -> tuple[dict[str, Any], DesignReport | None]:
    """``--fit-limits``: the fitted poles, what binds them, and the design for them."""
    limit = _torque_limit(args, robot)
    if not any(np.isfinite(x).any() for x in (limit, robot.velocity_limits,
                                              robot.lower_limits, robot.upper_limits)):
        raise ParameterError("--fit-limits", True, "used on a robot whose URDF has position, "
                             "velocity or effort limits, or with --torque-limit")
    fit, report = fit_and_design(robot, q0, target, eps1=eps1, poles=args.pole,
                                 margin=args.margin, uncertainty=box, torque_limit=limit,
                                 h=args.h, duration=args.duration, gains=_gains(args),
                                 bound=args.bound, substeps=args.substeps, samples=args.samples,
                                 sensor=_sensor(args, robot), observer=_observer(args, robot, None),
                                 plant=_plant_factory(args))
    return _fit_dict(fit), report


def _fit_dict(fit: FitReport) -> dict[str, Any]:
    name, worst = fit.check.worst
    # A double pole p from rest leaves (1 + p t) exp(-p t) of its move: 0.1 % at p t = 9.2335.
    arrival = float(brentq(lambda x: (1 + x) * math.exp(-x) - 1e-3, 1.0, 50.0)) / min(fit.poles)
    return {"ok": fit.ok, "poles": list(fit.poles), "scale": fit.scale, "margin": fit.margin,
            "arrival_time": arrival,
            "binding": fit.binding, "simulated_peak_over_limit": fit.simulated_peak,
            "problem": fit.problem, "worst": worst.describe(name), "check": fit.check.to_dict()}


def run_design(args: argparse.Namespace) -> tuple[dict[str, Any], DesignReport | None]:
    """``ivsrc design``: the theorems' numbers, or the full procedure with ``--robot``."""
    _check_outputs(args, {"--json": args.json})
    eps1 = math.radians(_validate.scalar("--epsilon1-deg", args.epsilon1_deg, unit="deg",
                                         low=0.0))
    if args.robot is None:
        return _design_theorems(args, eps1), None
    robot, q0, target = _robot_and_motion(args)
    box = _box(args, robot)
    sensor = _sensor(args, robot)
    factory = _observer(args, robot, None)
    poles: list[float] = list(args.pole)
    fit = None
    if args.fit_limits:
        fit, fitted = _fit(args, robot, q0, target, box, eps1)
        if fitted is None:
            return {"fit": fit, "ok": False}, None
        poles, report = fit["poles"], fitted
    else:
        report = design(robot, q0, target, surfaces=surfaces_from_poles(poles, robot.nv),
                        eps1=eps1, h=args.h, uncertainty=box, bound=args.bound,
                        duration=args.duration, substeps=args.substeps, samples=args.samples,
                        sensor=sensor, observer=factory, plant=_plant_factory(args),
                        **_gains(args))
    out = report.to_dict()
    out["settings"] = _settings(args, robot, q0, target)
    out["settings"].update({"h": args.h, "duration": args.duration, "bound": args.bound,
                            "pole": poles, "viscous": args.viscous, "coulomb": args.coulomb,
                            "plant": args.plant or "pinocchio",
                            "mujoco_integrator": args.mujoco_integrator,
                            **_measurement_settings(args)})
    if fit is not None:
        out["fit"] = fit
    return out, report


def _report_simulate(result: SimulationResult, order: JointOrder) -> str:
    m = order.document(result.metrics())
    names = m["joint_names"]
    width = max(5, max(len(j) for j in names))
    if "m" in m["units"]:
        lines = ["(lengths of the prismatic joints " + ", ".join(
            j for j, u in zip(names, m["units"], strict=True) if u == "m")
            + " in m where the header says deg)"]
    else:
        lines = []
    lines += [f"{'joint':<{width}}  max|q-q_s*| [deg]  |s(0)| [rad/s]  overshoot [deg]"
             "  peak |tau| [N m]  |tau|/limit  saturated [%]  final error [deg]  segments"
             "  torque noise [N m]"]
    for i, name in enumerate(names):
        over = "-" if m["overshoot_deg"] is None else f"{m['overshoot_deg'][i]:.5f}"
        lines.append(f"{name:<{width}}  {m['max_deviation_deg'][i]:17.5f}  {m['s0'][i]:14.3g}"
                     f"  {over:>15}  {m['peak_torque'][i]:16.4f}"
                     f"  {m['peak_torque_over_limit'][i]:11.3f}"
                     f"  {100 * m['saturated_fraction'][i]:13.2f}"
                     f"  {m['final_error_deg'][i]:17.3g}  {m['prediction_segments'][i]:8d}"
                     f"  {m['torque_noise'][i]:18.3g}")
    if result.settings.get("reference", "ConstantReference") != "ConstantReference":
        track = ", ".join(f"{x:.4g}" for x in m["max_tracking_error_deg"])
        within = "yes" if result.settings.get("reference_within_limits") else "NO"
        lines.append(f"tracking {result.settings['reference']}: max|q-q_d| [deg]: {track}; the "
                     f"reference stays within the URDF's position and velocity limits: {within}")
    if result.last_saturation is not None:
        after = ", ".join(f"{x:.4g}" for x in m["max_deviation_after_saturation_deg"])
        lines.append(f"torque limited until t = {result.last_saturation:.3f} s; after it, "
                     f"max|q-q_s*| of the segment in force [deg]: {after}")
    return "\n".join(lines)


def _report_check(check: FeasibilityReport, order: JointOrder) -> str:
    width = max(5, max(len(j.name) for j in check.joints))
    lines = [f"{'joint':<{width}}  position  velocity    torque  worst"]
    for j in order.rows(check.joints):
        ratios = "".join(f"  {m.ratio:8.1%}" if m.ratio < 100 else f"  {percent(m.ratio):>8}"
                         for m in j.margins)
        when = ("at the target" if math.isinf(j.worst.time)
                else f"t = {j.worst.time:.3f} s")
        lines.append(f"{j.name:<{width}}{ratios}  {j.worst.kind}, {when}"
                     + (f" ({j.worst.corner})" if j.worst.kind == "torque" else ""))
    lines.append("(percent of each limit used by the predicted motion; position: of the "
                 "half-range from its centre)")
    lines.append(("feasible: " if check.ok else "infeasible: ") + check.describe())
    return "\n".join(lines)


def _report_fit(fit: dict[str, Any]) -> str:
    if not fit["ok"]:
        return f"no feasible surface: {fit['problem']}"
    poles = ", ".join(f"{p:.4g}" for p in fit["poles"])
    binding = (f"binding: {fit['binding']}" if fit["binding"]
               else "no limit binds below the fastest pole allowed")
    return (f"fitted double poles [1/s]: {poles} (one time scale, keeping "
            f"{fit['margin']:.0%} of every limit); {binding}\nworst at the fit: {fit['worst']}"
            f"\nthe fitted motion comes within 0.1 % of its move after {fit['arrival_time']:.2f} s"
            " (simulate it with at least that --duration)")


def _report_design(out: dict[str, Any], report: DesignReport | None,
                   order: JointOrder | None) -> str:
    if report is None:
        keys = ["K", "kappa", "eps1_over_gamma", "eps2_over_gamma", "gamma",
                "tight_eps1_over_gamma", "tight_eps2_over_gamma", "eta", "alpha1", "beta1",
                "condition_39", "sampled_eta", "sampled_map_monotone", "certified",
                "certified_tight", "certified_eps1_deg", "tight_certified_eps1_deg",
                "sampled_loop_slope_h", "sampled_loop_limit", "sampled_loop_kind",
                "sampled_loop_ok"]
        return "\n".join(f"{k:<26} {out[k]:.6g}" if isinstance(out[k], float)
                         else f"{k:<26} {out[k]}" for k in keys)
    lines = []
    obs, loop = report.observer, report.sampled_loop
    lines.append(f"observer (inertia-weighted): {'pass' if obs.weighted_ok else 'FAIL'}, "
                 f"margin {obs.weighted_margin:.3g}, rho in [{obs.rho_min:.3g}, "
                 f"{obs.rho_max:.3g}], worst at {obs.weighted_worst_corner}")
    lines.append(f"observer (Euclidean, sufficient only): "
                 f"{'pass' if obs.euclidean_ok else 'fail'}, ||I - J^-1 J_N|| up to "
                 f"{obs.euclidean_norm:.3g}")
    lines.append(loop.describe())
    if not report.ok:
        lines.append("no design:")
        lines += [f"  {p}" for p in report.problems]
        return "\n".join(lines)
    width = max(len(j) for j in report.joint_names)
    lines.append(f"{'joint':<{width}}  {'kx1':>9} {'kx2':>9} {'delta':>7}  "
                 f"max|q-q_s*| [deg]  N [rad/s^2]  eta [rad/s]  certified eps1 [deg]")
    for j in report.joints if order is None else order.rows(report.joints):
        lines.append(f"{j.name:<{width}}  {j.kx1:9.4g} {j.kx2:9.4g} {j.delta:7.4g}  "
                     f"{math.degrees(j.max_deviation):17.4f}  {j.n_bound:11.4g}  "
                     f"{j.sampled.eta:11.4g}  {math.degrees(j.certified_eps1):10.4g} "
                     f"({'yes' if j.certified else 'no'})")
    lines.append(f"eps1 = {math.degrees(report.eps1):g} deg met in simulation on every "
                 f"corner; Theorems 1 and 2 ({report.bound} bound) "
                 f"{'certify it' if report.certified else 'do not certify it'}")
    lines += [f"note: {c}" for c in report.choices]
    return "\n".join(lines)


def _bar(disable: bool) -> tuple[Progress, Callable[[], None]]:
    """A progress callback drawing a tqdm bar on stderr, and the function that closes it."""
    from tqdm import tqdm

    bars: list[Any] = []

    def progress(done: int, total: int, label: str) -> None:
        if not bars or bars[-1].n > done:  # a new phase counts from the start
            if bars:
                bars[-1].close()
            bars.append(tqdm(total=total, disable=disable, unit="step", file=sys.stderr,
                             dynamic_ncols=True))
        bar = bars[-1]
        bar.total = total
        bar.set_description(label[:40])
        bar.update(done - bar.n)

    def close() -> None:
        for bar in bars:
            bar.close()

    return progress, close


def run_reproduce(args: argparse.Namespace) -> list[str]:
    """``ivsrc reproduce``: every run, then the files; returns the paths written."""
    from .paper.report import check_reproduction_out, write_reproduction
    from .paper.reproduce import reproduce

    check_reproduction_out(args.out, args.fmt, args.dpi)  # before the runs, not after them
    progress, close = _bar(args.no_progress)
    try:
        result = reproduce(with_design=not args.no_design, progress=progress)
        paths = write_reproduction(result, args.out, progress=progress, fmt=args.fmt,
                                   dpi=args.dpi)
    finally:
        close()
    return [str(p) for p in paths]


def _error_line(exc: IvsrcError, command: str | None = None) -> str:
    """The one line for ``exc``, naming the flag where a library parameter is one.

    In ``design``, ``check`` and ``sweep`` the library's ``mass_error`` is the box's
    ``--mass-uncertainty``; in ``simulate`` it is ``--mass-error``.
    """
    text = str(exc)
    name = getattr(exc, "name", None)
    if not isinstance(name, str):  # errors without a parameter name still start with it
        name = text.split(" ", 1)[0]
    flags = FLAGS if command == "simulate" else {**FLAGS, "mass_error": "--mass-uncertainty"}
    if name in flags and text.startswith(name + " "):
        text = flags[name] + text[len(name):]
    return f"ivsrc: error: {text}"


def _write_json(path: str | None, data: dict[str, Any]) -> None:
    if path:
        write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n", name="--json")
        print(f"wrote {path}")


def _notes(robot: Robot, args: argparse.Namespace) -> list[str]:
    """What the model leaves out of the URDF, and where a payload sits, said after the table."""
    notes = []
    if args.payload or args.payload_at:
        notes.append(f"note: the payload sits at frame {args.payload_frame or robot.tip_frame}")
    if robot.welded:
        notes.append(f"note: joints of more than one degree of freedom are welded to the world: "
                     f"{', '.join(robot.welded)}")
    if robot.mimic_locked:
        notes.append(f"note: mimic joints are locked at the reference: "
                     f"{', '.join(robot.mimic_locked)}")
    return notes


def _main_simulate(args: argparse.Namespace) -> int:
    result, robot = run_simulate(args)
    print("\n".join([_report_simulate(result, args.joint_order), *_notes(robot, args)]))
    unsettled = _unsettled(result)
    _write_json(args.json, args.joint_order.document(result.to_dict()))
    if args.record:
        from .viz.viewer import record

        rec = record(result, robot, args.record, fps=args.fps, loop=not args.no_loop)
        print(f"wrote {rec.path} ({rec.size_bytes / 1e6:.1f} MB, {rec.frames} frames "
              f"at {rec.fps:g} fps)")
    if unsettled:
        print(f"ivsrc: not settled: {unsettled}", file=sys.stderr)
        return EXIT_NOT_SETTLED
    return 0


def _unsettled(result: SimulationResult) -> str:
    """'' when every joint settled, else the worst joint's final error against its tolerance."""
    m = result.metrics()
    if m["settled"]:
        return ""
    excess = np.array(m["final_error_deg"]) / np.array(m["settle_tolerance_deg"])
    i = int(np.argmax(excess))
    return (f"joint {result.joint_names[i]} ends {m['final_error_deg'][i]:.4g} deg from the "
            f"target, over the tolerance {m['settle_tolerance_deg'][i]:.4g} deg (--settle-tol; "
            "a longer --duration, other gains or a feasible motion may help)")


def _main_design(args: argparse.Namespace) -> int:
    out, report = run_design(args)
    order: JointOrder | None = getattr(args, "joint_order", None)
    if order is not None:
        out = order.document(out)
    if "fit" in out:
        print(_report_fit(out["fit"]))
    if report is not None or "fit" not in out:
        print(_report_design(out, report, order))
    _write_json(args.json, out)
    return 0 if (report is None and "fit" not in out) or (report is not None and report.ok) \
        else 1


def _main_check(args: argparse.Namespace) -> int:
    check = run_check(args)
    print(_report_check(check, args.joint_order))
    _write_json(args.json, args.joint_order.document(check.to_dict()))
    return 0 if check.ok else 1


def _main_reproduce(args: argparse.Namespace) -> int:
    for path in run_reproduce(args):
        print(f"wrote {path}")
    return 0


_COMMANDS = {"simulate": _main_simulate, "design": _main_design, "check": _main_check,
             "reproduce": _main_reproduce, "sweep": _main_sweep}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ivsrc`` command; returns the exit status.

    Exit status: 0 done; 1 no design (``design``) or an infeasible motion
    (``check``); 2 bad input, or a motion ``simulate`` refuses as infeasible;
    3 a ``simulate`` run that did not settle (final error over ``--settle-tol``)
    or diverged; 4 a sweep whose executor failed (``--resume`` continues it);
    130 interrupted (Ctrl-C).
    """
    return run_args(parse(argv))


def run_args(args: argparse.Namespace) -> int:
    """Run the command ``args`` names (parsed by :func:`ivsrc._parser.parse`); the exit status."""
    try:
        return _COMMANDS[args.command](args)
    except DivergedError as exc:
        print(_error_line(exc, args.command), file=sys.stderr)
        return EXIT_NOT_SETTLED
    except ExecutorError as exc:
        print(_error_line(exc, args.command), file=sys.stderr)
        return EXIT_EXECUTOR
    except IvsrcError as exc:
        print(_error_line(exc, args.command), file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        # Ctrl-C: one line, the shell's status for SIGINT; files are written whole or not at all.
        print("ivsrc: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemError as exc:
        # A Ctrl-C that lands inside a compiled kernel's call surfaces as a SystemError
        # whose cause is the KeyboardInterrupt (numba); it is still an interruption.
        if not interrupted(exc):
            raise
        print("ivsrc: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader closed the pipe (`| head`): stop quietly, as a Unix tool does.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

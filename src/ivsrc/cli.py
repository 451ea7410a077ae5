"""Command line: ``ivsrc simulate``.

Angles on the command line are in degrees (labelled ``-deg``); everything
inside is SI (NOTES item 7). Bad input prints one line, ``ivsrc: error: ...``,
to stderr and exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from . import _validate
from .controller import IVSRC, surfaces_from_poles
from .errors import IvsrcError, ShapeError
from .parameters import ParameterSet
from .result import SimulationResult, check_writable
from .robot import load_robot
from .simulate import Plant, simulate

__all__ = ["main", "build_parser", "run_simulate"]

_PAPER_TARGET_DEG = (90.0, -60.0)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``ivsrc`` argument parser."""
    parser = _Parser(prog="ivsrc", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = sub.add_parser(
        "simulate", help="simulate IVSRC on an arm and report the deviation from the prediction",
        description="Simulate IVSRC on a URDF arm. Defaults reproduce the paper's case 1 on "
                    "two_link: q0 = 0, target (90, -60) deg, double pole 6, kx1 = 20, "
                    "kx2 = 10, delta = 0.05, h = 2 ms, 3 s.")
    sim.add_argument("--robot", default="two_link",
                     help="robot name (two_link, panda, ur5, ...) or URDF path [two_link]")
    sim.add_argument("--joints", nargs="+", metavar="NAME",
                     help="controlled joints; the others are locked at the reference")
    sim.add_argument("--package-dir", action="append", default=None, metavar="DIR",
                     help="folder resolving package:// URIs (repeatable)")
    sim.add_argument("--q0-deg", nargs="+", type=float, metavar="DEG",
                     help="initial joint angles [deg] (default: 0 on two_link, else the "
                          "robot's reference)")
    sim.add_argument("--target-deg", nargs="+", type=float, metavar="DEG",
                     help="target joint angles [deg] (default: 90 -60 on two_link, else q0)")
    sim.add_argument("--pole", nargs="+", type=float, default=[6.0],
                     help="double pole of each joint's surface [1/s] [6]")
    sim.add_argument("--kx1", nargs="+", type=float, default=[20.0], help="kx1 [1/s] [20]")
    sim.add_argument("--kx2", nargs="+", type=float, default=[10.0],
                     help="kx2 [rad/s^2] [10]")
    sim.add_argument("--delta", nargs="+", type=float, default=[0.05],
                     help="boundary layer delta [rad/s] [0.05]")
    sim.add_argument("--h", type=float, default=0.002, help="sample time [s] [0.002]")
    sim.add_argument("--duration", type=float, default=3.0, help="simulated time [s] [3]")
    sim.add_argument("--substeps", type=int, default=1, help="RK4 steps per sample [1]")
    sim.add_argument("--gravity", type=float, default=None,
                     help="gravity [m/s^2] (default 9.8 on two_link, else 9.81)")
    sim.add_argument("--mass-error", type=float, default=0.0,
                     help="true masses and inertias = nominal x (1 + e) [0]")
    sim.add_argument("--payload", type=float, default=0.0,
                     help="unknown payload [kg] at the tip of the last link [0]")
    sim.add_argument("--payload-frame", default=None,
                     help="frame carrying the payload (default: the robot's tip frame)")
    sim.add_argument("--frozen-inertia", action="store_true",
                     help="freeze J_N at q0 instead of evaluating it at each sample")
    sim.add_argument("--json", metavar="PATH", help="write the metrics and settings as JSON")
    return parser


def run_simulate(args: argparse.Namespace) -> SimulationResult:
    """Build everything ``ivsrc simulate`` describes and run it."""
    if args.json:
        check_writable(args.json, "--json")
    robot = load_robot(args.robot, joints=args.joints, package_dirs=args.package_dir,
                       gravity=args.gravity)
    n = robot.nv
    default_q0 = np.zeros(n) if robot.name == "two_link" else robot.reference_angles
    q0 = (default_q0 if args.q0_deg is None
          else np.deg2rad(_validate.vector("--q0-deg", args.q0_deg, n, unit="deg")))
    if args.target_deg is None:
        target = np.deg2rad(_PAPER_TARGET_DEG) if robot.name == "two_link" and n == 2 else q0
    else:
        target = np.deg2rad(_validate.vector("--target-deg", args.target_deg, n, unit="deg"))
    for flag, values in (("--pole", args.pole), ("--kx1", args.kx1), ("--kx2", args.kx2),
                         ("--delta", args.delta)):
        if len(values) not in (1, n):
            raise ShapeError(flag, (n,), (len(values),))
    surfaces = surfaces_from_poles(args.pole, n)
    truth = ParameterSet.from_errors(args.mass_error, args.payload, args.payload_frame)
    controller = IVSRC(robot, target, surfaces=surfaces, kx1=args.kx1, kx2=args.kx2,
                       delta=args.delta, h=args.h,
                       frozen_inertia_at=q0 if args.frozen_inertia else None)
    plant = Plant(robot, truth)
    settings = {
        "robot": args.robot, "joint_names": list(robot.joint_names),
        "q0_deg": np.rad2deg(q0).tolist(), "target_deg": np.rad2deg(target).tolist(),
        "pole": list(args.pole), "kx1": list(args.kx1), "kx2": list(args.kx2),
        "delta": list(args.delta), "gravity": robot.gravity, "mass_error": args.mass_error,
        "payload": args.payload, "payload_frame": args.payload_frame or robot.tip_frame,
        "frozen_inertia": bool(args.frozen_inertia),
    }
    return simulate(plant, controller, q0, args.duration, substeps=args.substeps,
                    settings=settings)


def _report(result: SimulationResult) -> str:
    m = result.metrics()
    width = max(len(j) for j in result.joint_names)
    lines = [f"{'joint':<{width}}  max|q-q_s*| [deg]  |s(0)| [rad/s]  overshoot [deg]"
             "  peak |tau| [N m]"]
    for i, name in enumerate(result.joint_names):
        lines.append(f"{name:<{width}}  {m['max_deviation_deg'][i]:17.5f}  {m['s0'][i]:14.3g}"
                     f"  {m['overshoot_deg'][i]:15.5f}  {m['peak_torque'][i]:16.4f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ivsrc`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "simulate":
            result = run_simulate(args)
            print(_report(result))
            if args.json:
                result.write_json(args.json)
                print(f"wrote {args.json}")
    except IvsrcError as exc:
        print(f"ivsrc: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


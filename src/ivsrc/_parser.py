"""The ``ivsrc`` command line's parser: flags, help and exit statuses, and nothing heavy.

Building this parser imports no numpy, SciPy, numba or Pinocchio, so ``ivsrc
--help``, ``ivsrc --version`` and a mistyped flag answer at once; the command
itself (:mod:`ivsrc.cli`) is imported only once the flags have parsed. The
help is plain text: one line per flag, units in brackets, defaults last in
brackets.

Every command that runs or judges a closed loop (``simulate``, ``design``,
``check``, ``sweep``) takes the same scenario flags, added here by the same
functions, because each maps them to the same :class:`ivsrc.Scenario`; where
a command lacks one of ``simulate``'s flags, :data:`NOT_ON` says why (a test
walks the parser and holds every command to it).
"""

from __future__ import annotations

import argparse
import copy
import functools
import math
import sys
from collections.abc import Sequence
from typing import NoReturn

from . import __version__
from ._choices import (
    BUDGETS,
    COMPARED,
    CONTROLLERS,
    COULOMB_VELOCITY,
    DASK_TIMEOUT,
    DEFAULT_FRICTION_MODEL,
    DEFAULT_MARGIN,
    DEFAULT_OBSERVER_BANDWIDTH,
    EXECUTORS,
    FIGURE_DPI,
    FIGURE_FORMATS,
    FRICTION_MODELS,
    INTEGRATORS,
    OBSERVERS,
    PLANTS,
    RECORD_FPS,
    SWITCHING,
    VELOCITY_SOURCES,
    VERIFY_DRAWS,
)
from .constants import (
    PAPER_DELTA,
    PAPER_DURATION,
    PAPER_EPS1,
    PAPER_H,
    PAPER_KX1,
    PAPER_KX2,
    PAPER_N,
    PAPER_POLE,
    PAPER_ROBOT,
)

__all__ = ["build_parser", "parse", "defaults", "EXIT_STATUS", "EXIT_BAD_INPUT", "EXIT_INTERRUPTED",
           "EXIT_NOT_SETTLED", "EXIT_EXECUTOR", "EXIT_ALL_FAILED", "DEFAULT_OBSERVER_BANDWIDTH",
           "NOT_ON", "COMMANDS", "SCENARIO_COMMANDS", "NEEDS"]

#: What ``ivsrc --help`` says first.
DESCRIPTION = """\
The Integral Variable Structure Regulation Controller (IVSRC) on any URDF arm:
the trajectory the arm will follow, predicted before it moves, and a controller
that keeps it there. Angles in degrees, everything else SI. The gains and how
to choose them: docs/design.md. ivsrc COMMAND --help lists a command's flags."""
#: What each gain does, one line each (docs/design.md derives them).
GAIN_HELP = {
    "pole": "double pole of each joint's sliding surface: how fast the predicted motion "
            "q_s* reaches the target (larger: faster, more torque)",
    "kx1": "linear switching gain: pulls the sliding variable s back to 0 in proportion to "
           "it (larger: smaller deviation from q_s*, more torque and noise)",
    "kx2": "switching gain: the push against the disturbance the observer misses (it should "
           "exceed that disturbance, N)",
    "delta": "boundary layer: the width of s over which the switching term is continuous "
             "(smaller: closer to ideal sliding, stiffer loop)",
}
#: Exit status of bad input (and of a bare ``ivsrc``, which names no command).
EXIT_BAD_INPUT = 2
#: What ``ivsrc --help`` says of the exit statuses.
EXIT_STATUS = """exit status:
  0    done
  1    design: no gains meet the accuracy; check: the motion is infeasible
  2    bad input (one line, naming the flag), or a motion simulate refuses as infeasible
  3    simulate: the run did not settle (--settle-tol), ended before its reference
       did (a --duration too short for the motion), the closed loop diverged, or
       it broke the promise --epsilon1-deg gives; sweep: every draw failed;
       compare: IVSRC's own run diverged or did not settle
  4    sweep, design, compare: a worker or the cluster failed (a sweep keeps its
       finished draws; --resume)
  130  interrupted (Ctrl-C; a sweep keeps its finished draws: --resume)"""

#: Exit status of a simulate run that did not settle or diverged.
EXIT_NOT_SETTLED = 3
#: Exit status of a sweep whose every draw failed.
EXIT_ALL_FAILED = 3
#: Exit status of a sweep whose executor failed.
EXIT_EXECUTOR = 4
#: Exit status after Ctrl-C (128 + SIGINT, as a shell reports it).
EXIT_INTERRUPTED = 130
#: The commands, each one module of :mod:`ivsrc.cli` (imported when it runs).
COMMANDS = ("simulate", "design", "check", "sweep", "compare", "reproduce")
#: The commands that map their flags to a scenario.
SCENARIO_COMMANDS = ("simulate", "design", "check", "sweep", "compare")
_NO_RECORDING = "it writes no animation (ivsrc simulate --record animates a run)"
_SIMULATES_NOTHING = "check simulates nothing: it evaluates the prediction before the motion"
_BOX = "it takes a box of true arms instead: --mass-uncertainty, --payload"
#: Per command, the flags of ``simulate`` it does not take, and why.
NOT_ON: dict[str, dict[str, str]] = {
    "design": {"--mass-error": _BOX, "--payload-at": _BOX, "--record": _NO_RECORDING,
               "--fps": _NO_RECORDING, "--no-loop": _NO_RECORDING,
               "--strict": "design keeps its gains under the sampled-loop limit itself",
               "--allow-infeasible": "design refuses no motion (--fit-limits fits the limits)"},
    "check": {"--mass-error": _BOX, "--payload-at": _BOX, "--record": _NO_RECORDING,
              "--fps": _NO_RECORDING, "--no-loop": _NO_RECORDING,
              **{flag: _SIMULATES_NOTHING for flag in (
                  "--encoder-counts", "--velocity", "--noise-q", "--noise-v", "--delay-samples",
                  "--dropout", "--seed", "--observer", "--observer-bandwidth",
                  "--disturbance-bandwidth", "--frozen-inertia", "--plant",
                  "--mujoco-integrator", "--mjcf", "--substeps", "--strict",
                  "--allow-infeasible", "--settle-tol")}},
    "sweep": {"--mass-error": "a sweep varies it: --mass-uncertainty",
              "--payload-at": "a sweep varies the payload: --payload",
              "--noise-v": "a sweep varies the position noise (--noise-q); the velocity's is "
                           "not swept",
              "--record": _NO_RECORDING, "--fps": _NO_RECORDING, "--no-loop": _NO_RECORDING,
              "--json": "a sweep writes its tables and summary.json into --out",
              "--strict": "a sweep refuses no draw: each runs, its row says what happened",
              "--allow-infeasible": "a sweep refuses no draw: each runs, its row says what "
                                    "happened"},
    "compare": {"--record": _NO_RECORDING, "--fps": _NO_RECORDING, "--no-loop": _NO_RECORDING,
                "--controller": "compare runs --controllers; the scenario's controller is "
                                "IVSRC, the yardstick every rival is tuned and scored against",
                "--epsilon1-deg": "compare scores every run against its own ideal and IVSRC's "
                                  "q_s*; simulate --epsilon1-deg judges one promise"},
}


#: Flags that mean something only beside another: flag -> (the flag it needs, what it is
#: there). Given without it, on any command, it is refused with one line naming both
#: (``ivsrc.cli.app``); its help starts "with NEEDED:", which a test reads. Flags whose
#: meaning needs a value of another (``--plant mujoco``) are refused where they are read.
NEEDS: dict[str, tuple[str, str]] = {
    "--sine-hz": ("--sine-deg", "the frequency of the sine it adds"),
    "--max-vel": ("--limits", "a bound of the jerk-limited segments"),
    "--max-acc": ("--limits", "a bound of the jerk-limited segments"),
    "--max-jerk": ("--limits", "a bound of the jerk-limited segments"),
    "--segment-time": ("--via-deg", "they time waypoints"),
    "--margin": ("--fit-limits", "the share of every limit the fit keeps free"),
    "--fps": ("--record", "it says how the recording plays"),
    "--no-loop": ("--record", "it says how the recording plays"),
    "--dask-timeout": ("--dask", "it bounds the wait for the scheduler"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _per_joint(p: argparse.ArgumentParser, flag: str, help: str, **kw: object) -> None:
    p.add_argument(flag, nargs="+", type=float, help=help, **kw)  # type: ignore[arg-type]


def _add_robot(p: argparse.ArgumentParser, *, robot_default: str | None) -> None:
    """The robot: a name or a file, its joints, its meshes, its gravity, or a scenario file."""
    p.add_argument("--scenario", metavar="FILE",
                   help="the whole run from a scenario file (.toml, or the JSON an ivsrc "
                        "--json wrote); no other scenario flag with it")
    p.add_argument("--robot", default=robot_default,
                   help="robot name (two_link, panda, ur5, ...) or URDF path"
                        + (f" [{robot_default}]" if robot_default else ""))
    p.add_argument("--joints", nargs="+", metavar="NAME",
                   help="controlled joints, in any order: per-joint values are read and the "
                        "output is written in this order; the others are locked at the "
                        "reference")
    p.add_argument("--package-dir", action="append", default=None, metavar="DIR",
                   help="folder resolving package:// URIs (repeatable)")
    p.add_argument("--gravity", type=float, default=None,
                   help="gravity [m/s^2] (default 9.8 on two_link, else 9.81)")
    if not p.prog.endswith("check"):
        p.add_argument("--mjcf", metavar="FILE",
                       help="an arm that exists in MJCF: the controller's model from "
                            "Pinocchio's MJCF parser, the plant MuJoCo's own model of the file "
                            "(instead of --robot)")


def _add_motion(p: argparse.ArgumentParser) -> None:
    """The start and the reference: a target, waypoints (quintic or jerk-limited), a sine."""
    _per_joint(p, "--q0-deg", "initial joint angles [deg], one per joint or one for all "
               "(metres for prismatic joints; default: 0 on two_link, else the robot's "
               "reference)", metavar="DEG")
    _per_joint(p, "--target-deg", "target joint angles [deg], one per joint or one for all "
               "(metres for prismatic joints); needed on every robot but two_link, whose "
               "default is the paper's 90 -60 (or give --via-deg or --sine-deg)", metavar="DEG")
    p.add_argument("--via-deg", nargs="+", type=float, action="append", metavar="DEG",
                   help="a waypoint [deg], one value per joint; repeat for more (the last, or "
                        "--target-deg, is the goal); needs --segment-time or --limits")
    p.add_argument("--segment-time", type=float, metavar="S",
                   help="with --via-deg: the waypoints joined by rest-to-rest quintics of S "
                        "seconds each")
    p.add_argument("--limits", action="store_true",
                   help="waypoints joined by time-optimal jerk-limited segments (ruckig) under "
                        "the URDF velocity limits, --max-acc and --max-jerk")
    _per_joint(p, "--max-vel", "with --limits: the velocity limit [rad/s] (default: the URDF's)",
               metavar="V")
    _per_joint(p, "--max-acc", "with --limits: the acceleration limit [rad/s^2] [5]",
               default=[5.0], metavar="A")
    _per_joint(p, "--max-jerk", "with --limits: the jerk limit [rad/s^3] [50]", default=[50.0],
               metavar="J")
    _per_joint(p, "--sine-deg", "add a sine of this amplitude [deg] on top of the motion "
               "(scanning)", metavar="DEG")
    p.add_argument("--sine-hz", type=float, default=0.5,
                   help="with --sine-deg: the sine's frequency [Hz] [0.5]")


def _add_controller(p: argparse.ArgumentParser, *, defaults: bool = True) -> None:
    """The controller, its surfaces and its switching gains (a sweep's gains have no default)."""
    if not p.prog.endswith("compare"):
        p.add_argument("--controller", choices=CONTROLLERS, default=None,
                       help="the controller: IVSRC, integral SMC with X0(0) = 0 (ismc), "
                            "conventional SMC (smc), PD + gravity (pd), computed torque (ct), "
                            "time-delay control (tdc; tdc-pred tracks IVSRC's prediction), "
                            "TDE + super-twisting (sta) or adaptive TDE-SMC (atde-smc), each "
                            "with --pole [ivsrc]")
    for flag, default, unit in (("--pole", PAPER_POLE, "1/s"), ("--kx1", PAPER_KX1, "1/s"),
                                ("--kx2", PAPER_KX2, "rad/s^2"),
                                ("--delta", PAPER_DELTA, "rad/s")):
        extra = "" if defaults else "; per joint or one for all"
        p.add_argument(flag, nargs="+", type=float, default=[default] if defaults else None,
                       help=f"{GAIN_HELP[flag[2:]]}{extra} [{unit}] [{default:g}]")
    p.add_argument("--switching", choices=SWITCHING, default=None,
                   help="IVSRC's switching term: the paper's kx1 s + kx2 s/(|s| + delta), "
                        "linear of the same slope, or kx1 s + kx2 sat(s/delta) [paper]")


def _add_sampling(p: argparse.ArgumentParser) -> None:
    p.add_argument("--h", type=float, default=PAPER_H, help=f"sample time [s] [{PAPER_H:g}]")
    p.add_argument("--duration", type=float, default=PAPER_DURATION,
                   help=f"simulated time [s] [{PAPER_DURATION:g}]")
    if not p.prog.endswith("check"):
        p.add_argument("--substeps", type=int, default=1, help="RK4 steps per sample [1]")


def _add_truth(p: argparse.ArgumentParser) -> None:
    """``simulate``'s true arm: one mass error, one payload (or a schedule), friction."""
    p.add_argument("--mass-error", type=float, default=0.0,
                   help="true masses and inertias = nominal x (1 + e) [0]")
    p.add_argument("--payload", type=float, default=0.0,
                   help="unknown payload [kg] at the tip of the last link [0]")
    p.add_argument("--payload-at", nargs=2, type=float, action="append", metavar=("T", "KG"),
                   help="from the first sample at or after T [s] the payload is KG [kg] "
                        "(0 drops it); repeatable; the controller is not told")
    _add_joint_physics(p, box=False)


def _add_box(p: argparse.ArgumentParser) -> None:
    """The uncertainty box of ``design`` and ``check``."""
    p.add_argument("--mass-uncertainty", nargs="+", type=float, default=[0.0],
                   dest="mass_error", metavar="E",
                   help="the box of relative mass and inertia errors: E for [-E, +E], or LOW "
                        "HIGH [0]")
    _refuse_mass_error(p)
    p.add_argument("--payload", nargs="+", type=float, default=[0.0],
                   help="payload [kg]: m for [0, m], or LOW HIGH [0]")
    _add_joint_physics(p, box=True)


class _MassErrorIsSimulates(argparse.Action):
    """``--mass-error`` where a box is meant: say which flag to use instead."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: object, option_string: str | None = None) -> None:
        parser.error("--mass-error is simulate's one true mass error (true = nominal x (1 + "
                     "e)); here the uncertainty is a box: --mass-uncertainty E for [-E, +E], "
                     "or LOW HIGH")


def _refuse_mass_error(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mass-error", nargs="*", action=_MassErrorIsSimulates,
                   help=argparse.SUPPRESS)


def _add_joint_physics(p: argparse.ArgumentParser, *, box: bool, sweep: bool = False) -> None:
    """Friction and rotor inertia of the true arm (in the box: from 0 up to the value)."""
    if not sweep:
        span = "the box spans 0 to this" if box else "the true arm's"
        _per_joint(p, "--viscous", f"viscous friction [N m s/rad], one value or one per joint "
                   f"({span}; default: the URDF's <dynamics damping>)", metavar="B")
        _per_joint(p, "--coulomb", f"Coulomb friction [N m], one value or one per joint "
                   f"({span}; default: the URDF's <dynamics friction>)", metavar="C")
    _per_joint(p, "--armature", "rotor inertia [kg m^2] of the true arm, one value or one per "
               "joint (default: none; the controller does not know it)", metavar="I")
    p.add_argument("--friction-model", choices=FRICTION_MODELS, default=DEFAULT_FRICTION_MODEL,
                   help="the Pinocchio plant's Coulomb friction: exact (a constraint on each "
                        "joint: exact stick and slip, no sub-steps) or tanh (c tanh(v / V), "
                        f"regularised: a joint at rest creeps) [{DEFAULT_FRICTION_MODEL}]")
    p.add_argument("--coulomb-velocity", type=float, default=None, metavar="V",
                   help="with --friction-model tanh: the velocity [rad/s] over which Coulomb "
                        f"friction rises, c tanh(v / V) [{COULOMB_VELOCITY:g}]")
    p.add_argument("--nominal-friction", nargs="+", default=["urdf"], metavar="urdf|none|B C",
                   help="the friction the controller's model has and feeds forward: the "
                        "URDF's <dynamics damping friction>, none, or viscous B [N m s/rad] "
                        "and Coulomb C [N m] on every joint [urdf]")


def _add_sensor_and_observer(p: argparse.ArgumentParser, *, sweep: bool = False) -> None:
    """What the controller measures, and how it filters it."""
    _per_joint(p, "--encoder-counts", "encoder counts per revolution (per metre on prismatic "
               "joints), one value or one per joint (default: exact positions)", metavar="N")
    p.add_argument("--velocity", choices=VELOCITY_SOURCES, default="measured",
                   help="velocity measured (plus --noise-v) or by backward difference of the "
                        "measured positions [measured]")
    if not sweep:
        _per_joint(p, "--noise-q", "std of Gaussian position noise [rad], one value or one per "
                   "joint [0]", default=[0.0], metavar="RAD")
        _per_joint(p, "--noise-v", "std of Gaussian velocity noise [rad/s], one value or one "
                   "per joint [0]", default=[0.0], metavar="RAD_S")
    p.add_argument("--delay-samples", type=int, default=0, metavar="K",
                   help="samples between measurement and use [0]")
    p.add_argument("--dropout", type=float, default=0.0, metavar="RATE",
                   help="probability that a sample is lost (the last is held) [0]")
    if not sweep:
        p.add_argument("--seed", type=int, default=0, help="seed of the noise and dropouts [0]")
    p.add_argument("--observer", choices=OBSERVERS, default="tde",
                   help="the paper's time-delay observer, or one with a filtered velocity and "
                        "disturbance estimate (docs/sensors.md) [tde]")
    p.add_argument("--observer-bandwidth", type=float, metavar="HZ",
                   help="with --observer filtered: its velocity filter bandwidth [Hz] "
                        f"[{DEFAULT_OBSERVER_BANDWIDTH:g}]")
    p.add_argument("--disturbance-bandwidth", type=float, metavar="HZ",
                   help="with --observer filtered: its disturbance filter bandwidth [Hz] [none]")
    p.add_argument("--frozen-inertia", action="store_true",
                   help="freeze J_N at q0 instead of evaluating it at each sample")


def _add_plant(p: argparse.ArgumentParser) -> None:
    """--plant and --mujoco-integrator: which engine simulates the arm."""
    p.add_argument("--plant", choices=PLANTS,
                   help="the engine that simulates the arm: Pinocchio's ABA with ivsrc's RK4, "
                        "or MuJoCo (extra 'mujoco') [pinocchio; mujoco with --mjcf]")
    p.add_argument("--mujoco-integrator", choices=INTEGRATORS,
                   help="with --plant mujoco: MuJoCo's integrator [rk4]")


def _add_limits(p: argparse.ArgumentParser) -> None:
    p.add_argument("--payload-frame", default=None,
                   help="frame carrying the payload (default: the robot's tip frame)")
    limits = p.add_mutually_exclusive_group()
    limits.add_argument("--torque-limit", nargs="+", type=float, metavar="NM",
                        help="torque limit per joint [N m] (one value or one per joint; "
                             "default: the URDF's effort limits, none where it has none)")
    limits.add_argument("--no-torque-limit", action="store_true",
                        help="no torque limit (an ideal actuator)")
    p.add_argument("--allow-outside-limits", action="store_true",
                   help="accept a start or reference outside the URDF's position limits")
    if not p.prog.endswith("check"):
        p.add_argument("--settle-tol", nargs="+", type=float, metavar="DEG",
                       help="final error [deg] above which a run did not settle (exit 3); one "
                            "value or one per joint (default: the larger of 0.1 deg and 1 %% "
                            "of the joint's move)")


def _add_scenario(p: argparse.ArgumentParser, *, robot_default: str | None) -> None:
    """The flags every scenario command shares (sweep adds its own physics and sensor)."""
    _add_robot(p, robot_default=robot_default)
    _add_motion(p)
    _add_controller(p, defaults=not p.prog.endswith("sweep"))
    _add_sampling(p)
    _add_limits(p)
    if not p.prog.endswith(("check", "sweep")):
        _add_plant(p)
        _add_sensor_and_observer(p)
    if not p.prog.endswith("sweep"):
        p.add_argument("--json", metavar="PATH", help="write the results as JSON")


def build_parser() -> argparse.ArgumentParser:
    """The ``ivsrc`` argument parser."""
    parser = _Parser(prog="ivsrc", description=DESCRIPTION, epilog=EXIT_STATUS,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"ivsrc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add_simulate(sub)
    _add_design(sub)
    _add_check_and_reproduce(sub)
    _add_sweep(sub)
    _add_compare(sub)
    return parser


def defaults(command: str) -> dict[str, object]:
    """Every flag's default of ``command``, by its attribute name (what "not given" reads as).

    The parser is built once per command and process (a CLI run asks for the defaults once
    per flag it checks); each caller gets its own copy.
    """
    return copy.deepcopy(_defaults(command))


@functools.cache
def _defaults(command: str) -> dict[str, object]:
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    sub = commands.choices[command]
    return {a.dest: a.default for a in sub._actions
            if a.dest != "help" and a.help != argparse.SUPPRESS}


def parse(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Parse ``argv`` (default ``sys.argv[1:]``); exit 2 with the usage when it names no command.

    ``--help`` and ``--version`` print and exit 0 here, a malformed flag exits 2 with
    one line, as argparse does.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        parser.exit(EXIT_BAD_INPUT, f"ivsrc: error: name a command ({', '.join(COMMANDS)}); "
                                    "ivsrc COMMAND --help says more\n")
    return args


def _add_simulate(sub: argparse._SubParsersAction[_Parser]) -> None:
    sim = sub.add_parser(
        "simulate", help="simulate IVSRC on an arm and report the deviation from the prediction",
        description="Simulate IVSRC (or --controller) on a URDF arm. Defaults reproduce the "
                    f"paper's case 1 on {PAPER_ROBOT}: q0 = 0, target (90, -60) deg, double "
                    f"pole {PAPER_POLE:g}, kx1 = {PAPER_KX1:g}, kx2 = {PAPER_KX2:g}, delta = "
                    f"{PAPER_DELTA:g}, h = {PAPER_H * 1e3:g} ms, {PAPER_DURATION:g} s. Any "
                    "other robot (a name or a URDF path) needs its motion: --target-deg, "
                    "--via-deg or --sine-deg.")
    _add_scenario(sim, robot_default=PAPER_ROBOT)
    _add_truth(sim)
    sim.add_argument("--record", metavar="HTML",
                     help="write a standalone HTML animation: robot and predicted ghost")
    sim.add_argument("--fps", type=float,
                     help=f"with --record: the animation's frame rate [1/s] [{RECORD_FPS:g}]")
    sim.add_argument("--no-loop", action="store_true",
                     help="with --record: the animation plays once instead of looping (it "
                          "starts when the page has loaded either way)")
    sim.add_argument("--strict", action="store_true",
                     help="refuse (exit 2) a run the sampled-loop check warns of, instead of "
                          "warning and running it")
    sim.add_argument("--allow-infeasible", action="store_true",
                     help="simulate even if the predicted motion violates a limit of the arm")
    sim.add_argument("--epsilon1-deg", type=float, nargs="+", metavar="DEG",
                     help="the accuracy promised: the run is scored against the trajectory "
                          "predicted before the motion, the JSON says whether the promise was "
                          "kept, and a broken one exits 3; one value or one per joint")


def _add_design(sub: argparse._SubParsersAction[_Parser]) -> None:
    des = sub.add_parser(
        "design", help="Theorems 1 and 2, and gains for a prescribed accuracy",
        description="Without --robot: evaluate Theorems 1 and 2 for the given numbers. With "
                    "--robot (or --scenario): find per-joint kx1, kx2, delta that keep "
                    "max |q - q_s*| <= epsilon1 over every corner of the uncertainty set "
                    "(--mass-uncertainty, --payload), and report every check. --kx1/--kx2/"
                    "--delta are the starting gains; design chooses IVSRC's gains (the "
                    "paper's switching law).")
    _add_scenario(des, robot_default=None)
    des.add_argument("--epsilon1-deg", type=float, default=math.degrees(PAPER_EPS1),
                     help=f"prescribed accuracy eps1 [deg] [{math.degrees(PAPER_EPS1):g}]")
    des.add_argument("--kappa", type=float, default=None,
                     help="decay rate of Theorem 1 [1/s] (default: the one minimising K/kappa)")
    des.add_argument("--N", type=float, default=PAPER_N, dest="n_bound",
                     help="bound on the resultant disturbance |n1| [rad/s^2], without --robot "
                          f"[{PAPER_N:g}]")
    _add_box(des)
    des.add_argument("--fit-limits", action="store_true",
                     help="first choose the fastest double poles (one time scale for all "
                          "joints) whose predicted motion keeps --margin of every limit")
    des.add_argument("--margin", type=float, default=DEFAULT_MARGIN,
                     help=f"with --fit-limits: the fraction of every limit it keeps free "
                          f"[{DEFAULT_MARGIN:g}]")
    des.add_argument("--bound", choices=("paper", "tight"), default="paper",
                     help="factor that certifies eps1 from eta: K/kappa or the tight one [paper]")
    des.add_argument("--samples", type=int, default=200,
                     help="random configurations for the observer check [200]")
    des.add_argument("--verify", type=int, default=VERIFY_DRAWS, metavar="N",
                     help="run the design over N random draws of the box (a seeded Latin "
                          "hypercube, --seed) before it says met; a broken draw joins the "
                          f"corners and the design goes on (0: corners only) [{VERIFY_DRAWS}]")
    des.add_argument("--max-torque-noise", type=float, metavar="NM",
                     help="the largest torque noise [N m] a design may have on any joint "
                          "(a noisy sensor's design then picks the fastest observer under it)")
    _add_executor(des, default="serial", what="the corners of each round and the draws")
    des.add_argument("--no-progress", action="store_true",
                     help="no progress bar (one is drawn on stderr when it is a terminal)")


def _add_executor(p: argparse.ArgumentParser, *, default: str, what: str) -> None:
    """Where a command's independent runs go: --executor, --dask, --workers."""
    p.add_argument("--executor", choices=EXECUTORS, default=default,
                   help=f"where {what} run [{default}"
                        + (": one worker per core]" if default == "process" else "]"))
    p.add_argument("--dask", metavar="local|ADDRESS",
                   help="with --executor dask: start a LocalCluster, or join a scheduler "
                        "(tcp://host:8786) [local]")
    p.add_argument("--dask-timeout", type=float, metavar="S",
                   help=f"with --dask ADDRESS: seconds the scheduler has to answer the "
                        f"handshake, then to have a worker [{DASK_TIMEOUT:g}]")
    p.add_argument("--workers", type=int, help="worker processes [one per core]")


def _add_check_and_reproduce(sub: argparse._SubParsersAction[_Parser]) -> None:
    chk = sub.add_parser(
        "check", help="check the predicted motion against the arm's limits before it runs",
        description="Evaluate the predicted trajectory, its velocity and the torque it needs "
                    "(inverse dynamics on every corner of the uncertainty box, plus the "
                    "switching term's share) against the URDF's position, velocity and effort "
                    "limits. Exit status 0 when every limit holds, 1 when one does not.")
    _add_scenario(chk, robot_default=PAPER_ROBOT)
    _add_box(chk)
    chk.add_argument("--epsilon1-deg", type=float, default=math.degrees(PAPER_EPS1),
                     help="prescribed accuracy eps1 [deg], for the switching share "
                          f"[{math.degrees(PAPER_EPS1):g}]")

    rep = sub.add_parser(
        "reproduce", help="reproduce the paper's Section 3: figures, results.json, results.md",
        description="Run cases 1-3, surfaces 1-3 and four baselines on two_link and write "
                    "Figures 3-8 (and two more), results.json and results.md into --out.")
    rep.add_argument("--out", required=True, metavar="DIR", help="output folder")
    rep.add_argument("--no-design", action="store_true",
                     help="skip IVSRC with designed gains (the paper's gains only)")
    rep.add_argument("--format", choices=FIGURE_FORMATS, default="png", dest="fmt",
                     help="file format of the figures [png]")
    rep.add_argument("--dpi", type=int, default=FIGURE_DPI,
                     help=f"resolution of the figures [dots per inch] [{FIGURE_DPI}]")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_sweep(sub: argparse._SubParsersAction[_Parser]) -> None:
    sw = sub.add_parser(
        "sweep", help="robustness sweep: many simulations over an uncertainty box",
        description="Simulate the scenario on every point of an uncertainty box (seeded "
                    "random draws, a Latin hypercube or a grid), on a process pool or a Dask "
                    "cluster, and write sweep.csv, sweep.parquet and summary.json into --out. "
                    "Each finished draw is recorded at once; --resume continues an "
                    "interrupted sweep. Ranges: LOW HIGH, or one value (E: [-E, E] for "
                    "--mass-uncertainty, [0, v] otherwise).")
    _add_scenario(sw, robot_default=PAPER_ROBOT)
    _add_plant(sw)
    _add_sensor_and_observer(sw, sweep=True)
    _add_joint_physics(sw, box=False, sweep=True)
    _refuse_mass_error(sw)
    for flag, what in (("--mass-uncertainty", "relative mass error of every link"),
                       ("--payload", "payload [kg]"), ("--viscous", "viscous friction "
                       "[N m s/rad], every joint"), ("--coulomb", "Coulomb friction [N m], "
                       "every joint"), ("--noise-q", "std of position noise [rad]"),
                       ("--h-range", "sample time [s]"),
                       ("--kx1-range", "linear switching gain kx1 [1/s], every joint"),
                       ("--kx2-range", "switching gain kx2 [rad/s^2], every joint"),
                       ("--delta-range", "boundary layer delta [rad/s], every joint")):
        sw.add_argument(flag, nargs="+", type=float, metavar="X", help=f"sweep the {what}")
    sw.add_argument("--link-mass-error", nargs=3, action="append", metavar=("LINK", "LOW",
                    "HIGH"), help="sweep one link's relative mass error (repeatable)")
    sw.add_argument("--dimension", nargs=3, action="append", metavar=("FIELD", "LOW", "HIGH"),
                    help="sweep any field of the scenario by its path, e.g. controller.kx1 "
                         "or reference.frequency, a part of yours included (repeatable)")
    _add_sweep_run(sw)


def _add_sweep_run(sw: argparse.ArgumentParser) -> None:
    sw.add_argument("--draws", type=int, help="number of draws [100]")
    sw.add_argument("--method", choices=("uniform", "lhs"),
                    help="random points: plain uniform or a Latin hypercube [lhs]")
    sw.add_argument("--grid", type=int, metavar="K", help="a grid of K points per swept "
                    "parameter instead of random draws")
    sw.add_argument("--seed", type=int, default=0, help="seed of the points and the noise [0]")
    sw.add_argument("--epsilon1-deg", type=float, default=math.degrees(PAPER_EPS1),
                    help=f"accuracy the summary counts against [deg] "
                         f"[{math.degrees(PAPER_EPS1):g}]")
    _add_executor(sw, default="process", what="the draws")
    sw.add_argument("--out", required=True, metavar="DIR", help="output folder (new or empty, "
                    "or the sweep's own with --resume)")
    sw.add_argument("--resume", action="store_true", help="continue the sweep recorded in "
                    "--out: only the missing draws run")
    sw.add_argument("--plot", action="store_true", help="also write the deviation's "
                    "distribution per joint and its scatter against the swept parameters")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_compare(sub: argparse._SubParsersAction[_Parser]) -> None:
    cmp = sub.add_parser(
        "compare", help="IVSRC beside its rivals on one scenario, each tuned under one budget",
        description="Run IVSRC on the scenario the flags describe, then each of --controllers "
                    "on the same scenario, each rival's free gain chosen on a small grid for "
                    "the smallest deviation from its own ideal within IVSRC's --budget (equal "
                    "peak torque, RMS torque or torque noise on every joint). Prints the table "
                    "(max over joints); --out writes it as CSV, Markdown and JSON with the "
                    "figures. The scenario's gains (--pole, --kx1, ...) are IVSRC's; the rivals "
                    "take its poles. Exit 3 (after the table) when IVSRC's own run did not "
                    "settle or diverged.")
    _add_scenario(cmp, robot_default=PAPER_ROBOT)
    _add_truth(cmp)
    cmp.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=list(COMPARED),
                     metavar="NAME", help="the controllers to compare (ivsrc always runs, "
                     f"first): any of {', '.join(CONTROLLERS)} [{' '.join(COMPARED)}]")
    cmp.add_argument("--budget", choices=BUDGETS, default="peak",
                     help="what every rival may spend, per joint, as IVSRC's run measures it: "
                          "peak torque, RMS torque or torque noise [peak]")
    cmp.add_argument("--out", metavar="DIR", help="write comparison.csv, .md, .json and the "
                     "figures (deviation, torque, chatter) into this folder (a new one, or one "
                     "whose files of these names are regular files to replace)")
    cmp.add_argument("--allow-infeasible", action="store_true",
                     help="compare even if IVSRC's predicted motion violates a limit of the arm")
    cmp.add_argument("--strict", action="store_true",
                     help="refuse (exit 2) a scenario whose IVSRC loop the sampled-loop check "
                          "warns of, instead of warning and running it")
    # Serial by default: a pool's start-up outweighs runs this short (41 s serial, 49 s on a
    # 2-process pool for the six scenarios of docs/comparison.md).
    _add_executor(cmp, default="serial", what="the runs")
    cmp.add_argument("--no-progress", action="store_true", help="no progress bar")

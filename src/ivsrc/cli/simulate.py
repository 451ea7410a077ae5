"""``ivsrc simulate``: the flags' scenario, its checks before the run, the run, the table."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from ivsrc import (
    InfeasibleError,
    ParameterError,
    Scenario,
    ShapeError,
    SimulationResult,
    check_feasibility,
)
from ivsrc._choices import MAX_FRAMES, RECORD_FPS
from ivsrc._parser import EXIT_NOT_SETTLED
from ivsrc.analysis.preflight import (
    check_inside_limits,
    reference_limits,
    sampled_loop_report,
    truth_corners,
)
from ivsrc.model.parameters import ParameterSet
from ivsrc.scenario.scenario import Parts
from ivsrc.sim.simulate import check_run_size

from .common import check_outputs, input_files, number, write_json
from .flags import Flags, read
from .order import JointOrder

__all__ = ["main", "run", "names"]

def names(args: argparse.Namespace) -> dict[str, str]:
    """This run's names for library parameters that no flag alone sets."""
    if getattr(args, "q0_deg", None) is None and not getattr(args, "scenario", None):
        return {"theta0": "the start (the robot's reference configuration; --q0-deg sets it)"}
    return {}


#: Slowest frame rate of a recording [1/s]: below it, an animation is a still.
MIN_FPS = 1.0
#: A reference may end this many samples after the last one and the run still count as
#: whole (its last segment ends between two samples).
CUT_SHORT_SLACK = 1.0


def _check_record(args: argparse.Namespace) -> float | None:
    """--fps and --no-loop: given with --record, and a frame rate the samples can feed."""
    if args.record:
        fps = number("--fps", RECORD_FPS if args.fps is None else args.fps, unit="1/s",
                     low=MIN_FPS, low_open=False)
        h = number("--h", args.h, unit="s", low=0.0)
        if fps * h > 1.0 + 1e-9:
            raise ParameterError("--fps", fps, f"<= the sample rate 1/h = {1 / h:g} 1/s")
        duration = number("--duration", args.duration, unit="s", low=0.0)
        if duration * fps + 1 > MAX_FRAMES:  # refused before the run, not after it
            raise ParameterError("--fps", fps, f"<= {(MAX_FRAMES - 1) / duration:.4g} 1/s for "
                                 f"{duration:g} s (at most {MAX_FRAMES} frames a recording)")
        return fps
    for flag, value in (("--no-loop", args.no_loop or None), ("--fps", args.fps)):
        if value is not None:
            raise ParameterError(flag, value, "given with --record (it says how the "
                                 "recording plays)")
    return None


def preflight(args: argparse.Namespace, scenario: Scenario, parts: Parts) -> dict[str, object]:
    """The checks before the run (refusals, the warning); the settings that say what was checked."""
    if not args.allow_outside_limits:
        check_inside_limits(parts.robot, parts.theta0, parts.reference, scenario.duration)
    if not args.allow_infeasible and scenario.controller.prediction_surfaces(parts.robot.nv):
        check = check_feasibility(scenario, parts=parts, uncertainty=[
            ("nominal", ParameterSet()), *truth_corners(scenario)])
        if not check.ok:
            raise InfeasibleError(f"infeasible motion: {check.describe()}; --allow-infeasible "
                                  "runs it anyway, ivsrc design --fit-limits finds a feasible "
                                  "surface", check)
    loop = sampled_loop_report(scenario, parts)
    if loop.warning is not None and args.strict:
        raise ParameterError("--h", scenario.h, f"a sample time the gains are stable at "
                             f"(--strict): {loop.warning}")
    if loop.warning is not None:
        print(f"ivsrc: warning: {loop.warning}", file=sys.stderr)
    t = scenario.h * np.arange(int(round(scenario.duration / scenario.h)) + 1)
    return {"sampled_loop": loop.to_dict(), **reference_limits(parts.robot, parts.reference, t)}


def run(args: argparse.Namespace) -> tuple[SimulationResult, Flags]:
    """Build everything ``ivsrc simulate`` describes and run it; returns the result and flags.

    Raises:
        InfeasibleError: the predicted motion violates a limit (without --allow-infeasible).
    """
    check_outputs({"--json": args.json, "--record": args.record}, args.robot,
                  input_files(args))
    _check_record(args)
    flags = read(args)
    promised_accuracy(args, flags)  # a wrong one fails before the run
    scenario = flags.scenario
    check_run_size(scenario.duration, scenario.h, scenario.substeps, flags.robot.nv)
    parts = scenario.build()
    samples = scenario.check_size(parts)
    delay = int(getattr(scenario.sensor, "delay_samples", 0))
    if delay >= samples:
        raise ParameterError("sensor.delay_samples", delay,
                             f"< the run's {samples} samples (duration / h)")
    if args.record:
        parts.robot.visual_model()  # meshes that cannot load fail here, before the simulation
    return scenario.run(parts=parts, settings=preflight(args, scenario, parts)), flags


def promised_accuracy(args: argparse.Namespace, flags: Flags) -> np.ndarray | None:
    """--epsilon1-deg per joint [rad] in the model's order, or None."""
    if args.epsilon1_deg is None:
        return None
    eps = flags.order.to_model([number("--epsilon1-deg", x, unit="deg", low=0.0)
                                for x in args.epsilon1_deg])
    if len(eps) not in (1, flags.robot.nv):
        raise ShapeError("--epsilon1-deg", (flags.robot.nv,), (len(eps),))
    return np.radians(np.broadcast_to(eps, flags.robot.nv)).copy()


def report(result: SimulationResult, order: JointOrder) -> str:
    """The table ``ivsrc simulate`` prints: one row per joint, then what the run tracked."""
    m = order.document(result.metrics())
    joints = m["joint_names"]
    width = max(5, max(len(j) for j in joints))
    lines = []
    if "m" in m["units"]:
        lines.append("(lengths of the prismatic joints " + ", ".join(
            j for j, u in zip(joints, m["units"], strict=True) if u == "m")
            + " in m where the header says deg)")
    lines.append(f"{'joint':<{width}}  max|q-q_s*| [deg]  |s(0)| [rad/s]  overshoot [deg]"
                 "  peak |tau| [N m]  |tau|/limit  saturated [%]  final error [deg]  segments"
                 "  torque noise [N m]")
    for i, name in enumerate(joints):
        over = "-" if m["overshoot_deg"] is None else f"{m['overshoot_deg'][i]:.5f}"
        s0 = "-" if m["s0"] is None else f"{m['s0'][i]:.3g}"
        lines.append(f"{name:<{width}}  {m['max_deviation_deg'][i]:17.5f}  {s0:>14}"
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
    if result.last_saturation is not None and result.last_saturation >= result.t[-1]:
        lines.append(f"torque limited to the end of the run (t = {result.last_saturation:.3f} "
                     "s): no sample after the limits to score")
    elif result.last_saturation is not None:
        after = ", ".join(f"{x:.4g}" for x in m["max_deviation_after_saturation_deg"])
        lines.append(f"torque limited until t = {result.last_saturation:.3f} s; after it, "
                     f"max|q-q_s*| of the segment in force [deg]: {after}")
    reseeded = [(j, ts) for j, ts in zip(joints, m["reseed_times"], strict=True) if ts]
    if reseeded:
        where = "; ".join(f"{j} {len(ts)}x from t = {ts[0]:.3f} s" for j, ts in reseeded)
        segs = ", ".join(f"{x:.4g}" for x in m["max_deviation_from_segments_deg"])
        lines.append(f"prediction re-seeded (anti-windup): {where}; against the re-seeded "
                     f"segments max|q-q_s*| [deg]: {segs} (the table scores the prediction "
                     "made before the motion)")
    return "\n".join(lines)


def promise_line(promise: dict[str, Any]) -> str:
    """One line: whether the run kept the accuracy promised before the motion."""
    eps = promise["eps1_deg"]
    shown = f"{eps[0]:g}" if len(set(eps)) == 1 else ", ".join(f"{x:g}" for x in eps)
    if promise["kept"]:
        return (f"promise kept: within eps1 = {shown} deg of the trajectory predicted before "
                f"the motion on every joint (closest: {promise['worst_joint']}, "
                f"{promise['worst_deg']:.4g} deg at t = {promise['worst_time']:.3f} s)")
    return (f"promise broken: {promise['worst_joint']} strays {promise['worst_deg']:.4g} deg "
            f"from the trajectory predicted before the motion at t = "
            f"{promise['worst_time']:.3f} s (eps1 = {shown} deg)")


def notes(flags: Flags) -> list[str]:
    """What the model leaves out of the URDF, and where a payload sits, said after the table."""
    robot, settings = flags.robot, flags.scenario
    out = []
    if any(p.payloads for _, p in settings.phases()):
        frame = next((load.frame for _, p in settings.phases() for load in p.payloads
                      if load.frame), None)
        out.append(f"note: the payload sits at frame {frame or robot.tip_frame}")
    if robot.welded:
        out.append(f"note: joints of more than one degree of freedom are welded to the world: "
                   f"{', '.join(robot.welded)}")
    if robot.mimic_locked:
        out.append(f"note: mimic joints are locked at the reference: "
                   f"{', '.join(robot.mimic_locked)}")
    return out


def cut_short(result: SimulationResult) -> str:
    """'' unless the run ended before its reference did; else when each ended."""
    end = result.settings.get("reference_end")
    t_end = float(result.t[-1])
    if end is None or end <= t_end + CUT_SHORT_SLACK * result.settings.get("h", 0.0):
        return ""
    return (f"the run ends at t = {t_end:g} s, before its reference does (t = {end:.6g} s), so "
            f"the final errors are to the goal it never reached: a --duration of at least "
            f"{end:.6g} s lets the motion finish")


def unsettled(result: SimulationResult) -> str:
    """'' when every joint settled, else the worst joint's final error against its tolerance."""
    m = result.metrics()
    if m["settled"]:
        return ""
    excess = np.array(m["final_error_deg"]) / np.array(m["settle_tolerance_deg"])
    i = int(np.argmax(excess))
    return (f"joint {result.joint_names[i]} ends {m['final_error_deg'][i]:.4g} deg from the "
            f"target, over the tolerance {m['settle_tolerance_deg'][i]:.4g} deg (--settle-tol; "
            "a longer --duration, other gains or a feasible motion may help)")


def main(args: argparse.Namespace) -> int:
    """``ivsrc simulate``: run, print the table and notes, write the JSON and recording."""
    result, flags = run(args)
    out = result.to_dict()
    lines = [report(result, flags.order), *notes(flags)]
    eps = promised_accuracy(args, flags)
    if eps is not None:
        out["promise"] = result.promise(eps)
        lines.append(promise_line(out["promise"]))
    print("\n".join(lines))
    late = unsettled(result)
    write_json(args.json, flags.order.document(out))
    if args.record:
        from ivsrc.viz.recording import record

        fps = _check_record(args)
        rec = record(result, flags.robot, args.record, fps=fps or RECORD_FPS,
                     loop=not args.no_loop)
        print(f"wrote {rec.path} ({rec.size_bytes / 1e6:.1f} MB, {rec.frames} frames "
              f"at {rec.fps:g} fps)")
    short = cut_short(result)
    if short:
        print(f"ivsrc: cut short: {short}", file=sys.stderr)
        return EXIT_NOT_SETTLED
    if late:
        print(f"ivsrc: not settled: {late}", file=sys.stderr)
        return EXIT_NOT_SETTLED
    if "promise" in out and not out["promise"]["kept"]:
        print("ivsrc: promise broken (see above)", file=sys.stderr)
        return EXIT_NOT_SETTLED
    return 0

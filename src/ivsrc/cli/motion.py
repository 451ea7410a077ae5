"""Flags -> the start and the reference: a target, waypoints (quintic or jerk-limited), a sine."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ivsrc import (
    ConstantReference,
    JerkLimitedReference,
    MissingParameterError,
    ParameterError,
    QuinticReference,
    Reference,
    Robot,
    SineReference,
)
from ivsrc.constants import PAPER_Q0, PAPER_ROBOT, PAPER_TARGET
from ivsrc.control.reference import MAX_REFERENCE_TIME, MIN_SEGMENT_TIME

from .common import number

__all__ = ["start_and_target", "reference"]


def start_and_target(args: argparse.Namespace, robot: Robot, values: dict[str, Any]
                      ) -> tuple[np.ndarray, np.ndarray]:
    """--q0-deg and --target-deg in SI, or the defaults: the paper's on two_link, else rest.

    The paper's motion is the default of the registry's ``two_link`` only (by name, not a
    URDF path that happens to be called so); any other robot is refused without a motion,
    since holding the start would "track perfectly" a motion that never happens.
    """
    paper = args.robot == PAPER_ROBOT and not getattr(args, "mjcf", None) \
        and robot.nv == len(PAPER_TARGET)
    if not paper and values["target_deg"] is None and not values["via_deg"] \
            and values["sine_deg"] is None:
        why = (f"{PAPER_ROBOT}'s default motion (the paper's) moves both its joints, not "
               "a --joints subset" if args.robot == PAPER_ROBOT else
               f"{args.robot} has no default motion (only {PAPER_ROBOT} has one, the paper's)")
        raise MissingParameterError("--target-deg", f"{why}; give --target-deg, --via-deg "
                                    "waypoints or a --sine-deg scan")
    q0 = ((np.array(PAPER_Q0) if paper else robot.theta_ref) if values["q0_deg"] is None
          else robot.from_degrees("--q0-deg", values["q0_deg"]))
    if values["target_deg"] is not None:
        return q0, robot.from_degrees("--target-deg", values["target_deg"])
    return q0, np.array(PAPER_TARGET) if paper and not values["via_deg"] else q0


def reference(args: argparse.Namespace, robot: Robot, q0: np.ndarray, target: np.ndarray,
               values: dict[str, Any]) -> Reference:
    """The motion: a target, waypoints (quintic or jerk-limited), and a sine on top."""
    ref: Reference = ConstantReference(target, robot.nv)
    if args.segment_time is not None and args.limits:
        raise ParameterError("--segment-time", args.segment_time, "left out with --limits (one "
                             "timing: quintic segments or jerk-limited ones)")
    if not values["via_deg"] and (args.segment_time is not None or args.limits):
        raise ParameterError("--segment-time" if args.limits is False else "--limits", True,
                             "given with --via-deg (they time waypoints)")
    if values["via_deg"]:
        vias = [robot.from_degrees("--via-deg", v) for v in values["via_deg"]]
        points = np.array([q0, *vias] + ([target] if values["target_deg"] is not None else []))
        if args.segment_time is not None:
            step = number("--segment-time", args.segment_time, unit="s", low=MIN_SEGMENT_TIME,
                          low_open=False, high=MAX_REFERENCE_TIME / len(points))
            ref = QuinticReference(step * np.arange(len(points)), points)
        elif args.limits:
            vel = values["max_vel"]
            ref = (JerkLimitedReference.from_robot(robot, points, values["max_acc"],
                                                   values["max_jerk"]) if vel is None else
                   JerkLimitedReference(points, vel, values["max_acc"], values["max_jerk"]))
        else:
            raise ParameterError("--via-deg", f"{len(vias)} waypoint(s) and no timing",
                                 "given with --segment-time S (quintic) or --limits "
                                 "(jerk-limited)")
    if values["sine_deg"] is not None:
        ref = ref + SineReference(robot.from_degrees("--sine-deg", values["sine_deg"]),
                                  args.sine_hz)
    return ref


def settle_tolerance(robot: Robot, degrees: Any) -> tuple[float, ...] | None:
    """--settle-tol in SI, its bounds checked (and said) in the degrees it was given in."""
    if degrees is None:
        return None
    si = robot.from_degrees("--settle-tol", degrees)  # one or one per joint, finite
    for x in degrees:  # more than a turn is no tolerance of a final error
        number("--settle-tol", x, unit="deg", low=0.0, high=360.0)
    return tuple(si.tolist())

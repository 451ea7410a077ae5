"""Checks before a run: the motion inside the joint ranges, and the sampled loop's margin.

``ivsrc simulate`` runs these before it simulates (the feasibility check of
:mod:`ivsrc.analysis.feasibility` too); each is a function of a scenario and
its built parts, so a notebook or another tool asks the same questions and
gets the same answers.

- :func:`check_inside_limits`: the start and the reference inside the URDF's
  position limits (a motion outside them is refused, naming the time and joint);
- :func:`reference_limits`: whether the reference itself stays inside the
  position and velocity limits (a tracking run says so);
- :func:`sampled_loop_report`: the sampled-loop check on the arm about to be
  simulated, and the one-line warning when its gains are unstable at ``h`` or
  within ``1 - SAFETY`` of the limit.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..control.controller import IVSRCSpec
from ..control.observer import TDEObserverSpec
from ..control.reference import ConstantReference, Reference
from ..errors import ParameterError
from ..model.parameters import ParameterSet, build_model
from ..model.robot import Robot
from ..scenario.scenario import Parts, Scenario
from .checks import SampledLoopCheck, inertia_pairs, observer_check_pairs, sampled_loop_check
from .design import SAFETY
from .sampled_loop import MAX_DELAY

__all__ = ["check_inside_limits", "reference_limits", "truth_corners", "LoopReport",
           "sampled_loop_report", "damping_lag", "INSIDE_TOLERANCE", "DAMPING_LAG"]

#: How far past a URDF position limit a start or reference may lie [rad or m] (rounding).
INSIDE_TOLERANCE = 1e-9
#: Largest ``h |b - b_N| / J`` :func:`sampled_loop_report` lets pass without a warning:
#: past it the damping the estimate meets a sample late is more than half the joint's
#: inertial response within the sample (z1's wrist without its URDF friction in the
#: nominal model: 2.6, and 4.1 deg of deviation; docs/friction.md).
DAMPING_LAG = 0.5


def check_inside_limits(robot: Robot, theta0: np.ndarray, reference: Reference,
                        duration: float) -> None:
    """The start and the reference (on 201 times over ``duration``) inside the URDF's ranges.

    Raises:
        ParameterError: named ``theta0`` (the start) or ``reference`` (the target, for a
            constant one), with the joint, its range and the time.
    """
    lo, hi = robot.lower_limits - INSIDE_TOLERANCE, robot.upper_limits + INSIDE_TOLERANCE
    t = np.linspace(0.0, duration, 201)
    moving = "target" if isinstance(reference, ConstantReference) else "reference"
    for name, rows, times in (("theta0", theta0[None, :], t[:1]),
                              (moving, np.asarray(reference.sample(t)[0]), t)):
        bad = (rows < lo) | (rows > hi)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            joint = robot.joint_names[int(j)]
            scale = 1.0 if robot.prismatic[j] else 180.0 / math.pi
            span = scale * np.array([robot.lower_limits[j], robot.upper_limits[j]])
            # Back in the user's unit, rid of the round trip's last bits (30, not 29.999...).
            raise ParameterError(name, float(f"{scale * rows[k, j]:.12g}"),
                                 f"inside joint {joint}'s URDF range [{span[0]:.4g}, "
                                 f"{span[1]:.4g}] (at t = {times[k]:.3g} s), or "
                                 "--allow-outside-limits")


def reference_limits(robot: Robot, reference: Reference, t: np.ndarray) -> dict[str, Any]:
    """Whether the reference itself stays inside the URDF's position and velocity limits."""
    theta, dtheta, _ = reference.sample(t)
    inside = bool(np.all((theta >= robot.lower_limits) & (theta <= robot.upper_limits)))
    ratio = np.max(np.abs(dtheta) / robot.velocity_limits, axis=0)
    return {"reference_within_position_limits": inside,
            "reference_velocity_over_limit": ratio.tolist(),
            "reference_within_limits": bool(inside and np.all(ratio <= 1.0))}


def truth_corners(scenario: Scenario) -> list[tuple[str, ParameterSet]]:
    """The true arms of a run, labelled: ``simulated`` and each later phase of a schedule."""
    phases = scenario.phases()
    return [("simulated" if t == 0.0 else f"simulated from t = {t:g} s", p) for t, p in phases]


@dataclass(frozen=True)
class LoopReport:
    """The sampled-loop check of a run about to be simulated.

    Attributes:
        analysed: Whether the check models this run's loop.
        why: Why not (empty when analysed).
        check: The check (None when not analysed).
        warning: One line when the gains are unstable or near the limit, or a joint's
            unmodelled damping makes the estimate lag, else None.
        damping_lag: Per joint, ``h |b - b_N| / J``: the unmodelled viscous friction
            (true against nominal) over the joint's smallest true inertia along the
            motion, the share of a sample's inertial response the one-sample-late
            estimate misses (None when not analysed).
    """

    analysed: bool
    why: str
    check: SampledLoopCheck | None
    warning: str | None
    damping_lag: list[float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``analysed``, the check's fields (or ``why``) and ``warning``."""
        if self.check is None:
            return {"analysed": False, "why": self.why, "warning": None}
        return {"analysed": True, **asdict(self.check), "warning": self.warning,
                "damping_lag": self.damping_lag}


def _not_modelled(scenario: Scenario) -> str:
    """Why the sampled-loop check does not model this run's loop ('' when it does)."""
    if not isinstance(scenario.controller, IVSRCSpec):
        return "the check models IVSRC's loop (an integral surface and its switching term)"
    if not isinstance(scenario.observer, TDEObserverSpec):
        return "a filtered observer adds a lag the check does not model"
    if getattr(scenario.sensor, "velocity", "measured") != "measured":
        return "a differenced velocity adds a lag the check does not model"
    if int(getattr(scenario.sensor, "delay_samples", 0)) > MAX_DELAY:
        return f"a delay over {MAX_DELAY} samples"
    return ""


def sampled_loop_report(scenario: Scenario, parts: Parts) -> LoopReport:
    """The sampled-loop check for the simulated arm, and its warning near the edge.

    The inertia ratios are those of the arm about to be simulated (mass error,
    payload, rotor inertia) against the nominal model, at the start and along the
    reference. Modelled for IVSRC with the paper's observer on a measured velocity,
    up to ``MAX_DELAY`` samples of delay.
    """
    why = _not_modelled(scenario)
    if why:
        return LoopReport(False, why, None, None)
    robot, n = parts.robot, parts.robot.nv
    spec = scenario.controller
    assert isinstance(spec, IVSRCSpec)
    surfaces = spec.prediction_surfaces(n)
    k1, k2, dl = spec.switching_gains(n)
    configurations = [parts.theta0, *np.asarray(parts.reference.sample(
        np.linspace(0.0, scenario.duration, 5))[0])]
    pairs = inertia_pairs(robot, truth_corners(scenario), scenario.nominal, configurations)
    ratios = observer_check_pairs(pairs, len(configurations))
    delay = int(getattr(scenario.sensor, "delay_samples", 0))
    check = sampled_loop_check(surfaces, k1, k2, dl, scenario.h, delay=delay,
                               rho=(ratios.rho_min, ratios.rho_max), pairs=pairs)
    lag = damping_lag(scenario, robot, pairs)
    warnings = [w for w in (_loop_warning(check, robot, scenario.h),
                            _lag_warning(lag, robot)) if w]
    return LoopReport(True, "", check, "; and ".join(warnings) or None, lag.tolist())


def damping_lag(scenario: Scenario, robot: Robot, pairs: list[Any]) -> np.ndarray:
    """Per joint, ``h |b - b_N| / J_ii``: unmodelled damping against the smallest true inertia.

    ``b`` is the true arm's viscous friction (every phase of a schedule), ``b_N`` the
    nominal model's (fed forward, :mod:`ivsrc.control.observer`), ``J_ii`` the true
    mass matrix's diagonal over the inertia pairs' configurations and corners.
    """
    nominal = np.array(build_model(robot, scenario.nominal).damping, dtype=float)
    unmodelled = np.zeros(robot.nv)
    for _, params in truth_corners(scenario):
        true = np.array(build_model(robot, params).damping, dtype=float)
        unmodelled = np.maximum(unmodelled, np.abs(true - nominal))
    inertia = np.min([np.diag(j) for _, _, _, j in pairs], axis=0)
    return np.asarray(scenario.h * unmodelled / inertia, dtype=float)


def _lag_warning(lag: np.ndarray, robot: Robot) -> str | None:
    """The warning for a joint whose unmodelled damping the estimate meets a sample late."""
    worst = int(np.argmax(lag))
    if lag[worst] <= DAMPING_LAG:
        return None
    return (f"joint {robot.joint_names[worst]}'s viscous friction differs from the nominal "
            f"model's by h |b - b_N| / J = {lag[worst]:.3g} of its inertia's response in a "
            f"sample (over {DAMPING_LAG:g}): the one-sample-late estimate lags it, expect a "
            "large deviation; a nominal friction closer to the arm's (--nominal-friction) "
            "feeds it forward")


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
                "a smaller h, a slower pole"
                + (", no delay or a lighter nominal model" if check.delay else "") + " fix it")
    if check.only_marginal:
        names = ", ".join(robot.joint_names[i] for i in check.marginal)
        return (f"the sampled loop is marginal: kx1 = kx2 = 0 on {names}, so nothing drives "
                "s back to 0 (time-delay control on the integral surface); s keeps what the "
                "observer's lag leaves and Theorem 2 bounds nothing; kx1 > 0 regulates it")
    if not check.ok:
        cycle = check.limit_cycle[worst]
        return (f"the sampled loop is unstable: {slope} against its limit "
                f"{check.limit[worst]:.3g} ({where}"
                + (f", spectral radius {check.radius:.4g}" if check.radius is not None else "")
                + "); expect " + (f"a period-2 oscillation of |s| about {cycle:.3g} rad/s"
                                  if cycle else "divergence or a sustained oscillation")
                + "; a smaller h or smaller gains fix it")
    if share[worst] >= SAFETY:
        return (f"the sampled loop is within {1 - SAFETY:.0%} of its stability limit: {slope} "
                f"against {check.limit[worst]:.3g} ({where}); a model error can tip it over")
    return None

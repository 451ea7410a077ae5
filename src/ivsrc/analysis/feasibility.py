"""Feasibility before the motion: the predicted trajectory against the arm's limits.

Because IVSRC's trajectory ``q_s*(t)`` is known in closed form before the arm
moves (Eqs. 8-9), so are its velocity and acceleration, and so is the torque
it needs: inverse dynamics along the prediction on each true arm of the
uncertainty box, ::

    tau_need = rnea_true(q_s*, dq_s*, ddq_s*) + |J_N(q_s*)| (kx1 g + kx2 g / (g + delta))

where the second term is the switching term's torque with every surface at
``|s| = g``, the bound ``gamma`` Theorem 1 needs for the prescribed accuracy
``eps1`` (``g = eps1 kappa / K``): a loop designed to hold its accuracy
keeps ``|s|`` under it (Theorem 2). The absolute value of ``J_N`` takes the
worst signs. :func:`check_feasibility` compares the prediction's
positions, velocities and that torque with the URDF's position, velocity and
effort limits (or given torque limits) and reports, per joint, the worst
ratio of value to limit, where and on which corner it occurs.
:func:`fit_surfaces` finds the fastest surfaces whose motion keeps every
ratio under ``1 - margin``.

The check is necessary, not sufficient: it is the ideal sliding motion's
torque. IVSRC's own torque can exceed it while the time-delay observer
catches up after the cold start (its first torque is the nominal model's),
so :func:`fit_surfaces` also simulates the loop on every corner.

Ratios: torque and velocity ``|x| / limit``; position ``|q - c| / r`` with
``c`` and ``r`` the centre and half-width of the joint's range, so 1 is the
bound itself for every kind, and 0 where a joint has no limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validate
from .._choices import DEFAULT_MARGIN as DEFAULT_MARGIN
from ..constants import (
    PAPER_DELTA,
    PAPER_DURATION,
    PAPER_EPS1,
    PAPER_H,
    PAPER_KX1,
    PAPER_KX2,
    PAPER_POLE,
)
from ..control.controller import IVSRC, as_reference, surfaces_from_poles
from ..control.prediction import PredictedTrajectory, Prediction
from ..control.reference import Reference
from ..control.surface import IntegralSlidingSurface, per_joint_surfaces
from ..errors import ParameterError
from ..model.parameters import ParameterSet, UncertaintySet, build_model
from ..model.robot import Robot
from ..sim.plant import COULOMB_VELOCITY, PinocchioPlant, friction_torque
from ..sim.simulate import check_run_size, simulate
from .design import DesignReport, design
from .theorems import theorem1

__all__ = ["LimitMargin", "JointFeasibility", "FeasibilityReport", "FitReport",
           "check_feasibility", "fit_surfaces", "fit_and_design", "required_torque",
           "simulated_peak", "KINDS", "DEFAULT_MARGIN", "POLE_RANGE"]

#: The limits checked, in the order they are reported.
KINDS = ("position", "velocity", "torque")
UNITS = {"position": "rad", "velocity": "rad/s", "torque": "N m"}
#: The double poles :func:`fit_surfaces` may choose from [1/s].
POLE_RANGE = (0.5, 50.0)
#: Relative resolution of the fitted time scale.
FIT_TOLERANCE = 1e-3

Corners = Sequence[tuple[str, ParameterSet]]


@dataclass(frozen=True)
class LimitMargin:
    """One joint's worst case against one kind of limit.

    Attributes:
        kind: ``"position"``, ``"velocity"`` or ``"torque"``.
        value: The predicted value there [rad, rad/s or N m] (signed).
        limit: The limit it is compared with (the nearer bound for a position; inf if none).
        ratio: ``|value| / limit`` (position: distance from the range's centre over its
            half-width); > 1 violates the limit.
        time: When it occurs [s] (``inf``: at the target, where the motion converges).
        corner: On which true arm of the box (torque only; else None).
    """

    kind: str
    value: float
    limit: float
    ratio: float
    time: float
    corner: str | None = None

    @property
    def margin(self) -> float:
        """``1 - ratio``: the fraction of the limit left (< 0 when violated)."""
        return 1.0 - self.ratio

    def describe(self, joint: str) -> str:
        """One line: the joint, the limit, the value and the time."""
        unit = UNITS[self.kind]
        where = f" ({self.corner})" if self.corner else ""
        when = "at the target" if math.isinf(self.time) else f"at t = {self.time:.3f} s"
        if math.isinf(self.limit):
            return (f"joint {joint}: no {self.kind} limit (predicted {self.kind} "
                    f"{self.value:.4g} {unit} {when})")
        return (f"joint {joint}: predicted {self.kind} {self.value:.4g} {unit} against the "
                f"limit {self.limit:.4g} {unit} ({percent(self.ratio)} of it) {when}{where}")


@dataclass(frozen=True)
class JointFeasibility:
    """One joint's margins, one per kind of limit."""

    name: str
    margins: tuple[LimitMargin, ...]

    @property
    def worst(self) -> LimitMargin:
        """The kind of limit this joint comes closest to (or violates most)."""
        return max(self.margins, key=lambda m: m.ratio)


@dataclass(frozen=True)
class FeasibilityReport:
    """The prediction of one motion against every limit, per joint.

    Attributes:
        joints: Per-joint margins.
        corners: Labels of the true arms the torque was computed on.
        duration: Checked time [s].
        h: Time step of the check [s] (the sample time).
    """

    joints: tuple[JointFeasibility, ...]
    corners: tuple[str, ...]
    duration: float
    h: float

    @property
    def worst(self) -> tuple[str, LimitMargin]:
        """The joint and margin with the largest ratio of all."""
        j = max(self.joints, key=lambda j: j.worst.ratio)
        return j.name, j.worst

    def feasible(self, margin: float = 0.0) -> bool:
        """Whether every ratio is at most ``1 - margin``."""
        return self.worst[1].ratio <= 1.0 - margin

    @property
    def ok(self) -> bool:
        """Whether the motion respects every limit."""
        return self.feasible(0.0)

    def describe(self) -> str:
        """The worst case as one line."""
        name, m = self.worst
        return m.describe(name)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (an infinite limit as None)."""
        def margin(m: LimitMargin) -> dict[str, Any]:
            return {"kind": m.kind, "value": m.value,
                    "limit": None if math.isinf(m.limit) else m.limit, "ratio": m.ratio,
                    "margin": m.margin, "time": None if math.isinf(m.time) else m.time,
                    "corner": m.corner}
        return {"ok": self.ok, "corners": list(self.corners), "duration": self.duration,
                "h": self.h, "worst": {"joint": self.worst[0], **margin(self.worst[1])},
                "joints": [{"name": j.name, "worst": j.worst.kind,
                            **{m.kind: margin(m) for m in j.margins}} for j in self.joints]}


@lru_cache(maxsize=256)
def percent(ratio: float) -> str:
    """``ratio`` as a percentage, in powers of ten once it is beyond 10 000 %."""
    return f"{ratio:.0%}" if abs(ratio) < 100 else f"{100 * ratio:.3g} %"


def _paper_factor(kp: float, ki: float) -> float:
    """Theorem 1's ``K / kappa`` [s] at the optimal ``kappa`` (cached: the fit asks often)."""
    return theorem1(IntegralSlidingSurface(kp, ki)).eps1_over_gamma


def _corners(uncertainty: UncertaintySet | Corners | None) -> list[
        tuple[str, ParameterSet]]:
    if uncertainty is None:
        return [("nominal", ParameterSet())]
    if isinstance(uncertainty, UncertaintySet):
        return uncertainty.corners()
    out = list(uncertainty)
    for item in out:
        if not (isinstance(item, tuple) and len(item) == 2
                and isinstance(item[1], ParameterSet)):
            raise ParameterError("uncertainty", item, "an UncertaintySet or (label, "
                                 "ParameterSet) pairs")
    return out


def _worst(kind: str, values: np.ndarray, ratios: np.ndarray, limits: np.ndarray,
           t: np.ndarray, corner: str | None = None) -> list[LimitMargin]:
    # A value that is not a number cannot be shown to respect its limit.
    ratios = np.where(np.isnan(ratios), np.inf, ratios)
    k = np.argmax(ratios, axis=0)
    cols = np.arange(values.shape[1])
    return [LimitMargin(kind, float(values[k[i], i]), float(limits[k[i], i] if limits.ndim == 2
                                                              else limits[i]),
                        float(ratios[k[i], i]), float(t[k[i]]), corner) for i in cols]


def _positions(robot: Robot, pred: PredictedTrajectory) -> list[LimitMargin]:
    """Positions along the prediction and at its end, the target (time ``inf``)."""
    lo, hi = robot.lower_limits, robot.upper_limits
    both = np.isfinite(lo) & np.isfinite(hi)
    centre = 0.5 * (np.where(both, lo, 0.0) + np.where(both, hi, 0.0))
    half = np.where(both, 0.5 * (hi - lo), np.inf)
    theta = np.vstack([pred.theta, pred.target])
    ratio = np.where(both, np.abs(theta - centre) / half, 0.0)
    # A one-sided range: inside is < 1, on the bound 1, beyond it > 1 (by the distance).
    ratio = np.where(~both & np.isfinite(lo), np.maximum(ratio, 1.0 + (lo - theta)), ratio)
    ratio = np.where(~both & np.isfinite(hi), np.maximum(ratio, 1.0 + (theta - hi)), ratio)
    nearer = np.where(theta >= centre, hi, lo) * np.ones_like(theta)
    return _worst("position", theta, ratio, nearer, np.append(pred.t, math.inf))


def _velocities(robot: Robot, pred: PredictedTrajectory) -> list[LimitMargin]:
    lim = robot.velocity_limits
    return _worst("velocity", pred.v, np.abs(pred.v) / lim, lim, pred.t)


def required_torque(robot: Robot, pred: PredictedTrajectory, true: ParameterSet | None = None,
                    share: np.ndarray | None = None,
                    coulomb_velocity: float = COULOMB_VELOCITY) -> np.ndarray:
    """Torque [N m] the true arm needs to follow ``pred``: ``rnea(q_s*, dq_s*, ddq_s*)`` + friction.

    Args:
        robot: The robot.
        pred: The predicted trajectory (positions, velocities, accelerations).
        true: The true arm's parameters (default: the URDF's).
        share: Per-sample margin added away from zero (``(T, n)``; the switching share).
        coulomb_velocity: Regularization velocity of Coulomb friction [rad/s].

    Returns:
        Shape ``(T, n)``, one row per time of ``pred``.
    """
    model = build_model(robot, true)
    data = model.createData()
    tau = np.array([pin.rnea(model, data, robot.configuration(x), v, a)
                    for x, v, a in zip(pred.theta, pred.v, pred.a, strict=True)])
    # Joint friction (the URDF's, or the parameter set's), as the plant applies it.
    tau += friction_torque(np.array(model.damping), np.array(model.friction), pred.v,
                           coulomb_velocity)
    # The share adds to the magnitude (a zero torque counts as positive).
    return tau if share is None else tau + np.where(tau < 0, -1.0, 1.0) * share


def _torques(robot: Robot, pred: PredictedTrajectory, corners: Corners,
             nominal: ParameterSet | None, switching: np.ndarray,
             limit: np.ndarray, coulomb_velocity: float) -> list[LimitMargin]:
    """Inverse dynamics along the prediction on every corner, plus the switching share."""
    nom = build_model(robot, nominal)
    nom_data = nom.createData()
    share = np.array([np.abs(pin.crba(nom, nom_data, robot.configuration(x))) @ switching
                      for x in pred.theta])
    best: list[LimitMargin] | None = None
    for label, params in corners:
        need = required_torque(robot, pred, params, share, coulomb_velocity)
        got = _worst("torque", need, np.abs(need) / limit, limit, pred.t, label)
        best = got if best is None else [max(a, b, key=lambda m: m.ratio)
                                         for a, b in zip(best, got, strict=True)]
    assert best is not None
    return best


def check_feasibility(robot: Robot, theta0: _validate.ArrayLike,
                      target: _validate.ArrayLike | Reference, *,
                      surfaces: IntegralSlidingSurface | Sequence[IntegralSlidingSurface],
                      h: float = PAPER_H, duration: float = PAPER_DURATION,
                      uncertainty: UncertaintySet | Corners | None = None,
                      nominal: ParameterSet | None = None, kx1: _validate.ArrayLike = PAPER_KX1,
                      kx2: _validate.ArrayLike = PAPER_KX2,
                      delta: _validate.ArrayLike = PAPER_DELTA,
                      torque_limit: _validate.ArrayLike | None = None,
                      v0: _validate.ArrayLike | None = None,
                      eps1: float = PAPER_EPS1,
                      coulomb_velocity: float = COULOMB_VELOCITY) -> FeasibilityReport:
    """The predicted motion against the position, velocity and torque limits, before it runs.

    Args:
        robot: The robot (its URDF limits).
        theta0: Start [rad].
        target: Reference ``qd`` [rad], or any :class:`~ivsrc.control.reference.Reference`.
        surfaces: One surface per joint, or one for all.
        h: Time step of the check [s] (the controller's sample time).
        duration: How long to check [s].
        uncertainty: True arms to compute the torque on: a box (its corners) or
            ``(label, ParameterSet)`` pairs; default the nominal arm only.
        nominal: The controller's parameters (its ``J_N``).
        kx1: Linear switching gains [1/s] (for the switching share).
        kx2: Continuous switching gains [rad/s^2].
        delta: Boundary layers [rad/s].
        torque_limit: Per-joint torque limits [N m] (inf for none); default the
            URDF's effort limits.
        v0: Initial velocities [rad/s] (default zero).
        eps1: Prescribed accuracy [rad]: sets the surface bound ``gamma`` of the
            switching share (module docstring).
        coulomb_velocity: Regularization velocity of Coulomb friction [rad/s] (as the plant's).
    """
    n = robot.nv
    surfaces = per_joint_surfaces(surfaces, n)
    start = _validate.vector("theta0", theta0, n, unit="rad")
    vel0 = np.zeros(n) if v0 is None else _validate.vector("v0", v0, n, unit="rad/s")
    h = _validate.scalar("h", h, unit="s", low=0.0)
    duration = _validate.scalar("duration", duration, unit="s", low=0.0)
    limit = (robot.effort_limits if torque_limit is None else _validate.vector(
        "torque_limit", torque_limit, n, unit="N m", broadcast=True, low=0.0, allow_inf=True))
    k1, k2, dl = (_validate.vector(name, x, n, unit=u, broadcast=True, low=0.0)
                  for name, x, u in (("kx1", kx1, "1/s"), ("kx2", kx2, "rad/s^2"),
                                     ("delta", delta, "rad/s")))
    corners = _corners(uncertainty)
    eps1 = _validate.scalar("eps1", eps1, unit="rad", low=0.0)
    gamma = np.array([eps1 / _paper_factor(s.kp, s.ki) for s in surfaces])
    vc = _validate.scalar("coulomb_velocity", coulomb_velocity, unit="rad/s", low=0.0)
    t = np.arange(check_run_size(duration, h, 1, n) + 1) * h
    pred = Prediction.from_start(surfaces, as_reference(target, n), start, vel0).trajectory(t)
    rows = zip(_positions(robot, pred), _velocities(robot, pred),
               _torques(robot, pred, corners, nominal, k1 * gamma + k2 * gamma / (gamma + dl),
                        limit, vc), strict=True)
    joints = tuple(JointFeasibility(name, tuple(r))
                   for name, r in zip(robot.joint_names, rows, strict=True))
    return FeasibilityReport(joints=joints, corners=tuple(c for c, _ in corners),
                             duration=float(t[-1]), h=h)


@dataclass(frozen=True)
class FitReport:
    """The outcome of :func:`fit_surfaces`.

    Attributes:
        ok: Whether some time scale in the pole range keeps every margin.
        poles: The fitted double poles per joint [1/s] (the slowest tried when not ok).
        scale: The common factor applied to the given poles.
        margin: The margin kept [fraction of each limit].
        check: The feasibility of the fitted motion (the prediction's).
        binding: ``"joint: kind"`` of the limit that stops a faster motion
            (``"joint: torque (simulated)"`` when the controller's transient
            binds), or None when the fastest pole allowed already fits.
        simulated_peak: Largest simulated ``|tau| / limit`` over the corners at
            the fit (None when not simulated).
        problem: Why there is no fit (empty when ok).
        tried: Number of time scales evaluated.
    """

    ok: bool
    poles: tuple[float, ...]
    scale: float
    margin: float
    check: FeasibilityReport
    binding: str | None
    simulated_peak: float | None = None
    problem: str = ""
    tried: int = field(default=0)

    @property
    def surfaces(self) -> list[IntegralSlidingSurface]:
        """The fitted surfaces (double poles)."""
        return surfaces_from_poles(list(self.poles), len(self.poles))


def _largest(fits: Callable[[float], bool], lo: float, hi: float) -> float:
    """The largest scale in ``[lo, hi]`` that ``fits``, by bisection (``fits(lo)`` holds)."""
    while hi / lo > 1.0 + FIT_TOLERANCE:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def simulated_peak(robot: Robot, theta0: _validate.ArrayLike,
                    target: _validate.ArrayLike | Reference,
                    surfaces: list[IntegralSlidingSurface], check: dict[str, Any]
                    ) -> tuple[float, str]:
    """Largest ``|tau| / limit`` of IVSRC's own torque on every corner, and its joint."""
    limit = (robot.effort_limits if check.get("torque_limit") is None
             else _validate.vector("torque_limit", check["torque_limit"], robot.nv,
                                   broadcast=True, low=0.0, allow_inf=True))
    gains = {k: check.get(k, d) for k, d in (("kx1", PAPER_KX1), ("kx2", PAPER_KX2),
                                             ("delta", PAPER_DELTA))}
    h, duration = check.get("h", PAPER_H), check.get("duration", PAPER_DURATION)
    worst, joint = 0.0, robot.joint_names[0]
    for _, params in _corners(check.get("uncertainty")):
        ctrl = IVSRC(robot, target, surfaces=surfaces, h=h, nominal=check.get("nominal"), **gains)
        res = simulate(PinocchioPlant(robot, params), ctrl, theta0, duration)
        ratio = res.peak_torque / limit
        if ratio.max() > worst:
            worst, joint = float(ratio.max()), robot.joint_names[int(np.argmax(ratio))]
    return worst, joint


def fit_surfaces(robot: Robot, theta0: _validate.ArrayLike,
                 target: _validate.ArrayLike | Reference, *,
                 poles: _validate.ArrayLike = PAPER_POLE, margin: float = DEFAULT_MARGIN,
                 pole_range: tuple[float, float] = POLE_RANGE, verify: bool = True,
                 **check: Any) -> FitReport:
    """The fastest surfaces whose motion keeps ``margin`` of every limit.

    All joints' double poles are scaled by one common factor (the given
    ``poles`` set their ratios): the torque a joint needs depends on every
    joint's acceleration through the inertia coupling, so per-joint searches
    are not separable, and a common time scale keeps the joints arriving
    together on the path the poles shape. Slower motions need less velocity
    and less inertial torque, so the ratios fall as the scale falls; the
    largest scale that fits is found by bisection, to ``FIT_TOLERANCE``.
    With ``verify`` it then lowers the scale until IVSRC's simulated torque
    keeps the margin too (the cold-start transient, module docstring).

    Args:
        robot: The robot.
        theta0: Start [rad].
        target: Reference ``qd`` [rad] (or a Reference).
        poles: Relative double poles [1/s], one or one per joint.
        margin: Fraction of each limit to keep free, in [0, 1).
        pole_range: Smallest and largest double pole allowed [1/s].
        verify: Also require the simulated torque to keep the margin.
        **check: Passed to :func:`check_feasibility` (``h``, ``duration``,
            ``uncertainty``, ``nominal``, gains, ``torque_limit``, ``eps1``).
    """
    n = robot.nv
    base = _validate.vector("poles", poles, n, unit="1/s", broadcast=True, low=0.0)
    margin = _validate.scalar("margin", margin, low=0.0, low_open=False, high=0.999)
    lo_p, hi_p = _pole_range(pole_range)
    scales = _Scales(robot, theta0, target, base, check)
    at, simulated, tried = scales.check, scales.simulated, scales.tried
    lo, hi = lo_p / float(base.min()), hi_p / float(base.max())
    if lo > hi:
        raise ParameterError("poles", base.tolist(), f"poles whose ratios fit in the pole range "
                             f"[{lo_p:g}, {hi_p:g}] 1/s (largest / smallest <= {hi_p / lo_p:g})")
    slow = at(lo)
    if not slow.feasible(margin):
        joint, m = slow.worst
        return FitReport(False, tuple((lo * base).tolist()), lo, margin, slow,
                         f"{joint}: {m.kind}", problem=f"no double pole in [{lo_p:g}, {hi_p:g}] "
                         f"1/s keeps {margin:.0%} of every limit; at the slowest, "
                         + m.describe(joint), tried=tried[0])
    scale = hi if at(hi).feasible(margin) else _largest(lambda c: at(c).feasible(margin), lo, hi)
    binding = None if scale == hi else "{}: {}".format(*_kind(at(min(hi, scale * 1.01))))
    if not verify:
        return FitReport(True, tuple((scale * base).tolist()), scale, margin, at(scale), binding,
                         tried=tried[0])
    peak, joint = simulated(scale)
    if peak > 1.0 - margin:
        scale = _largest(lambda c: simulated(c)[0] <= 1.0 - margin, lo, scale)
        (peak, joint), binding = simulated(scale), f"{joint}: torque (simulated)"
    ok = peak <= 1.0 - margin
    return FitReport(ok, tuple((scale * base).tolist()), scale, margin, at(scale), binding, peak,
                     problem="" if ok else f"the simulated torque exceeds {1 - margin:.0%} of "
                     f"the limit on {joint} even at the slowest pole", tried=tried[0])


@dataclass
class _Scales:
    """One motion evaluated at time scales of its poles; counts the evaluations."""

    robot: Robot
    theta0: _validate.ArrayLike
    target: _validate.ArrayLike | Reference
    base: np.ndarray
    options: dict[str, Any]
    tried: list[int] = field(default_factory=lambda: [0])

    def _surfaces(self, scale: float) -> list[IntegralSlidingSurface]:
        self.tried[0] += 1
        return surfaces_from_poles(scale * self.base, self.robot.nv)

    def check(self, scale: float) -> FeasibilityReport:
        return check_feasibility(self.robot, self.theta0, self.target,
                                 surfaces=self._surfaces(scale), **self.options)

    def simulated(self, scale: float) -> tuple[float, str]:
        return simulated_peak(self.robot, self.theta0, self.target, self._surfaces(scale),
                              self.options)


def _pole_range(pole_range: tuple[float, float]) -> tuple[float, float]:
    lo = _validate.scalar("pole_range[0]", pole_range[0], unit="1/s", low=0.0)
    return lo, _validate.scalar("pole_range[1]", pole_range[1], unit="1/s", low=lo)


def _kind(rep: FeasibilityReport) -> tuple[str, str]:
    joint, m = rep.worst
    return joint, m.kind


#: Fit-then-design rounds :func:`fit_and_design` makes before it gives up.
FIT_DESIGN_ROUNDS = 3


def fit_and_design(robot: Robot, theta0: _validate.ArrayLike,
                   target: _validate.ArrayLike | Reference, *,
                   eps1: float, poles: _validate.ArrayLike = PAPER_POLE,
                   margin: float = DEFAULT_MARGIN, uncertainty: UncertaintySet | None = None,
                   torque_limit: _validate.ArrayLike | None = None, h: float = PAPER_H,
                   duration: float = PAPER_DURATION, nominal: ParameterSet | None = None,
                   gains: dict[str, Any] | None = None, **design_options: Any
                   ) -> tuple[FitReport, DesignReport | None]:
    """:func:`fit_surfaces`, then :func:`~ivsrc.analysis.design.design` for those surfaces.

    The designed gains are usually stronger than the starting ones, and a
    stronger switching term makes a larger cold-start transient, so the fit
    is repeated with the designed gains until the simulated torque of the
    designed loop keeps the margin too (at most ``FIT_DESIGN_ROUNDS`` rounds).

    Returns:
        The last fit and its design (None when no surface fits).
    """
    start = dict(gains or {})
    current = {k: start.get(k, d) for k, d in (("kx1", PAPER_KX1), ("kx2", PAPER_KX2),
                                               ("delta", PAPER_DELTA))}
    common: dict[str, Any] = {"h": h, "duration": duration, "nominal": nominal,
                              "uncertainty": uncertainty, "torque_limit": torque_limit}
    fit = report = None
    for _ in range(FIT_DESIGN_ROUNDS):
        fit = fit_surfaces(robot, theta0, target, poles=poles, margin=margin, eps1=eps1,
                           **common, **current)
        if not fit.ok:
            return fit, None
        report = design(robot, theta0, target, surfaces=fit.surfaces, eps1=eps1, h=h,
                        uncertainty=uncertainty, nominal=nominal, duration=duration,
                        **start, **design_options)
        if not report.ok or _same_gains(report, current):
            return fit, report
        current = {"kx1": report.kx1, "kx2": report.kx2, "delta": report.delta}
        peak, joint = simulated_peak(robot, theta0, target, fit.surfaces, {**common, **current})
        if peak <= 1.0 - margin:
            return fit, report
    assert fit is not None
    return replace(fit, ok=False, problem=f"after {FIT_DESIGN_ROUNDS} fit-and-design rounds the "
                   f"designed gains' simulated torque still peaks at {peak:.0%} of {joint}'s "
                   "limit"), None


def _same_gains(report: DesignReport, gains: dict[str, Any]) -> bool:
    designed = [np.asarray(x, dtype=float) for x in (report.kx1, report.kx2, report.delta)]
    return all(np.array_equal(a, np.broadcast_to(np.asarray(b, dtype=float), a.shape))
               for a, b in zip(designed, gains.values(), strict=True))

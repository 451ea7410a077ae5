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
from dataclasses import dataclass, field, fields, is_dataclass, replace
from functools import lru_cache
from typing import Any, cast

import numpy as np
import pinocchio as pin

from .. import _validate
from .._brent import root
from .._choices import DEFAULT_MARGIN as DEFAULT_MARGIN
from ..constants import PAPER_EPS1
from ..control.controller import IVSRCSpec, surfaces_from_poles
from ..control.prediction import PredictedTrajectory, Prediction
from ..control.surface import IntegralSlidingSurface
from ..errors import ParameterError
from ..model.friction import friction_torque
from ..model.parameters import ParameterSet, UncertaintySet, build_model
from ..model.robot import Robot
from ..scenario.scenario import Parts, Scenario
from ..sim.actuator import Actuator, IdealActuator
from ..sim.plant import COULOMB_VELOCITY, Plant
from ..sim.simulate import check_run_size
from .design import DesignReport, design, designable
from .theorems import theorem1

__all__ = ["LimitMargin", "JointFeasibility", "FeasibilityReport", "FitReport",
           "check_feasibility", "fit_surfaces", "fit_and_design", "required_torque",
           "simulated_peak", "torque_limits", "promised_surfaces", "with_poles", "arrival_time",
           "KINDS", "DEFAULT_MARGIN", "POLE_RANGE", "ARRIVAL_FRACTION"]

#: The limits checked, in the order they are reported.
KINDS = ("position", "velocity", "torque")
UNITS = {"position": "rad", "velocity": "rad/s", "torque": "N m"}
#: The double poles :func:`fit_surfaces` may choose from [1/s].
POLE_RANGE = (0.5, 50.0)
#: Relative resolution of the fitted time scale.
FIT_TOLERANCE = 1e-3
#: Share of its move a motion has left when it has "arrived" (:func:`arrival_time`).
ARRIVAL_FRACTION = 1e-3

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


@lru_cache(maxsize=256)
def _paper_factor(kp: float, ki: float) -> float:
    """Theorem 1's ``K / kappa`` [s] at the optimal ``kappa`` (cached: the fit asks often)."""
    return theorem1(IntegralSlidingSurface(kp, ki)).eps1_over_gamma


def _corners(uncertainty: UncertaintySet | Corners | None, robot: Robot | None = None
             ) -> list[tuple[str, ParameterSet]]:
    if uncertainty is None:
        return [("nominal", ParameterSet())]
    if isinstance(uncertainty, UncertaintySet):
        return uncertainty.corners(robot)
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
        coulomb_velocity: Regularization velocity of Coulomb friction [rad/s] (0: the
            dry law, ``c sign(v)``).

    Returns:
        Shape ``(T, n)``, one row per time of ``pred``.
    """
    model = build_model(robot, true)
    data, rnea = model.createData(), pin.rnea
    tau = np.array([rnea(model, data, q, v, a)
                    for q, v, a in zip(_configurations(robot, pred), pred.v, pred.a, strict=True)])
    # Joint friction (the URDF's, or the parameter set's), as the plant applies it.
    tau += friction_torque(np.array(model.damping), np.array(model.friction), pred.v,
                           coulomb_velocity)
    # The share adds to the magnitude (a zero torque counts as positive).
    return tau if share is None else tau + np.where(tau < 0, -1.0, 1.0) * share


def _configurations(robot: Robot, pred: PredictedTrajectory) -> Sequence[np.ndarray]:
    """The prediction's configurations: its coordinates themselves when ``nq == nv``."""
    if robot.model.nq == robot.nv:  # pin.integrate from the neutral 0 is the identity, exactly
        return pred.theta  # type: ignore[return-value]
    return [robot.configuration(x) for x in pred.theta]


def _torques(robot: Robot, pred: PredictedTrajectory, corners: Corners,
             nominal: ParameterSet | None, switching: np.ndarray,
             limit: np.ndarray, coulomb_velocity: float) -> list[LimitMargin]:
    """Inverse dynamics along the prediction on every corner, plus the switching share."""
    nom = build_model(robot, nominal)
    nom_data, crba = nom.createData(), pin.crba
    share = np.array([np.abs(crba(nom, nom_data, q)) @ switching
                      for q in _configurations(robot, pred)])
    best: list[LimitMargin] | None = None
    for label, params in corners:
        need = required_torque(robot, pred, params, share, coulomb_velocity)
        got = _worst("torque", need, np.abs(need) / limit, limit, pred.t, label)
        best = got if best is None else [max(a, b, key=lambda m: m.ratio)
                                         for a, b in zip(best, got, strict=True)]
    assert best is not None
    return best


def torque_limits(scenario: Scenario, robot: Robot, plant: Plant | None = None) -> np.ndarray:
    """The scenario's drive limits per joint [N m] (inf where none): what its actuator applies."""
    spec = scenario.actuator
    actuator = spec if isinstance(spec, Actuator) else spec.build(
        robot, scenario.make_plant(robot) if plant is None else plant)
    limit = actuator.torque_limit
    return np.full(robot.nv, np.inf) if limit is None else np.asarray(limit, dtype=float)


def promised_surfaces(scenario: Scenario, n: int) -> list[IntegralSlidingSurface]:
    """The surfaces of the trajectory the scenario's controller promises (or is scored against).

    Raises:
        ParameterError: a controller without a predicted trajectory.
    """
    surfaces = scenario.controller.prediction_surfaces(n)
    if surfaces is None:
        raise ParameterError("controller", getattr(scenario.controller, "kind", "yours"),
                             "a controller with a predicted trajectory (its "
                             "prediction_surfaces), which the check evaluates")
    return surfaces


def check_feasibility(scenario: Scenario, *,
                      uncertainty: UncertaintySet | Corners | None = None,
                      eps1: float = PAPER_EPS1, v0: _validate.ArrayLike | None = None,
                      parts: Parts | None = None) -> FeasibilityReport:
    """The predicted motion against the position, velocity and torque limits, before it runs.

    The scenario gives the robot, the start, the reference, the surfaces and
    switching gains (its controller's), ``h``, the duration, the nominal model,
    the drive's torque limits (its actuator's) and the friction law's ``v_c``.

    Args:
        scenario: The run to check.
        uncertainty: True arms to compute the torque on: a box (its corners) or
            ``(label, ParameterSet)`` pairs; default the nominal arm only.
        eps1: Prescribed accuracy [rad]: sets the surface bound ``gamma`` of the
            switching share (module docstring).
        v0: Initial velocities [rad/s] (default zero).
        parts: The scenario's parts, if built already.
    """
    robot = scenario.robot.load() if parts is None else parts.robot
    n = robot.nv
    surfaces = promised_surfaces(scenario, n)
    start = scenario.start(robot) if parts is None else parts.theta0
    reference = scenario.motion(robot, start) if parts is None else parts.reference
    vel0 = np.zeros(n) if v0 is None else _validate.vector("v0", v0, n, unit="rad/s")
    h, duration = scenario.h, scenario.duration
    limit = torque_limits(scenario, robot, None if parts is None else parts.plant)
    gains = scenario.controller.switching_gains(n)
    k1, k2, dl = (np.zeros(n), np.zeros(n), np.ones(n)) if gains is None else gains
    corners = _corners(uncertainty, robot)
    eps1 = _validate.scalar("eps1", eps1, unit="rad", low=0.0)
    gamma = np.array([eps1 / _paper_factor(s.kp, s.ki) for s in surfaces])
    # The plant's friction law: dry friction needs c as soon as a joint moves (v_c = 0).
    vc = (0.0 if getattr(scenario.plant, "friction_model", "tanh") == "exact"
          else float(getattr(scenario.plant, "coulomb_velocity", COULOMB_VELOCITY)))
    t = np.arange(check_run_size(duration, h, 1, n) + 1) * h
    pred = Prediction.from_start(surfaces, reference, start, vel0).trajectory(t)
    rows = zip(_positions(robot, pred), _velocities(robot, pred),
               _torques(robot, pred, corners, scenario.nominal,
                        k1 * gamma + k2 * gamma / (gamma + dl), limit, vc), strict=True)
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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the poles, what binds them, the worst case and when the motion arrives."""
        name, worst = self.check.worst
        return {"ok": self.ok, "poles": list(self.poles), "scale": self.scale,
                "margin": self.margin, "arrival_time": arrival_time(self.poles),
                "binding": self.binding, "simulated_peak_over_limit": self.simulated_peak,
                "problem": self.problem, "worst": worst.describe(name),
                "check": self.check.to_dict()}


def _largest(fits: Callable[[float], bool], lo: float, hi: float) -> float:
    """The largest scale in ``[lo, hi]`` that ``fits``, by bisection (``fits(lo)`` holds)."""
    while hi / lo > 1.0 + FIT_TOLERANCE:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def simulated_peak(scenario: Scenario, uncertainty: UncertaintySet | Corners | None = None
                   ) -> tuple[float, str]:
    """Largest ``|tau| / limit`` of the controller's own torque on every corner, and its joint.

    Each corner replaces the scenario's true arm; the whole command is applied
    (the peak of what the controller asks, against the scenario's drive limits).
    """
    robot = scenario.robot.load()
    limit = torque_limits(scenario, robot)
    base = replace(scenario, actuator=IdealActuator())
    worst, joint = 0.0, robot.joint_names[0]
    for _, params in _corners(uncertainty, robot):
        peak, where = _corner_peak(base, params, limit)
        if peak > worst:
            worst, joint = peak, where
    return worst, joint


def _corner_peak(base: Scenario, params: ParameterSet, limit: np.ndarray) -> tuple[float, str]:
    """One corner's largest ``|tau| / limit`` and its joint."""
    res = replace(base, truth=params).run()
    ratio = res.peak_torque / limit
    return float(ratio.max()), res.joint_names[int(np.argmax(ratio))]


def with_poles(scenario: Scenario, poles: _validate.ArrayLike) -> Scenario:
    """The scenario with its controller's double poles replaced.

    Raises:
        ParameterError: a controller whose speed is not its ``poles`` (explicit surfaces).
    """
    spec = scenario.controller
    if not (is_dataclass(spec) and "poles" in {f.name for f in fields(spec)}) \
            or getattr(spec, "surfaces", None) is not None:
        raise ParameterError("controller", getattr(spec, "kind", type(spec).__name__),
                             "a controller whose speed is its double poles (not explicit "
                             "surfaces): the fit scales the poles")
    values = np.atleast_1d(np.asarray(poles, dtype=float))
    return replace(scenario, controller=replace(spec, poles=tuple(values.tolist())))


def fit_surfaces(scenario: Scenario, *, margin: float = DEFAULT_MARGIN,
                 pole_range: tuple[float, float] = POLE_RANGE, verify: bool = True,
                 uncertainty: UncertaintySet | Corners | None = None,
                 eps1: float = PAPER_EPS1) -> FitReport:
    """The fastest surfaces whose motion keeps ``margin`` of every limit.

    All joints' double poles (the scenario controller's ``poles``, which set
    their ratios) are scaled by one common factor: the torque a joint needs
    depends on every joint's acceleration through the inertia coupling, so
    per-joint searches are not separable, and a common time scale keeps the
    joints arriving together on the path the poles shape. Slower motions need
    less velocity and less inertial torque, so the ratios fall as the scale
    falls; the largest scale that fits is found by bisection, to
    ``FIT_TOLERANCE``. With ``verify`` it then lowers the scale until the
    controller's simulated torque keeps the margin too (the cold-start
    transient, module docstring).

    Args:
        scenario: The run (its controller's poles set the ratios).
        margin: Fraction of each limit to keep free, in [0, 1).
        pole_range: Smallest and largest double pole allowed [1/s].
        verify: Also require the simulated torque to keep the margin.
        uncertainty: The true arms (a box or labelled sets; default the nominal one).
        eps1: Prescribed accuracy [rad] (for the switching share).
    """
    robot = scenario.robot.load()
    poles = cast(Any, getattr(scenario.controller, "poles", None))
    base = _validate.vector("poles", poles, robot.nv,
                            unit="1/s", broadcast=True, low=0.0)
    margin = _validate.scalar("margin", margin, low=0.0, low_open=False, high=0.999)
    lo_p, hi_p = _pole_range(pole_range)
    scales = _Scales(scenario, base, uncertainty, eps1)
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
        scale = _largest(lambda c: scales.keeps(c, 1.0 - margin), lo, scale)
        (peak, joint), binding = simulated(scale), f"{joint}: torque (simulated)"
    ok = peak <= 1.0 - margin
    return FitReport(ok, tuple((scale * base).tolist()), scale, margin, at(scale), binding, peak,
                     problem="" if ok else f"the simulated torque exceeds {1 - margin:.0%} of "
                     f"the limit on {joint} even at the slowest pole", tried=tried[0])


@dataclass
class _Scales:
    """One motion evaluated at time scales of its poles; counts the evaluations.

    Each scale's check and simulated peak are kept (the fit asks some twice), and
    whether a scale breaks the margin stops at the first corner that does, the
    corner that broke it last tried first.
    """

    scenario: Scenario
    base: np.ndarray
    uncertainty: UncertaintySet | Corners | None
    eps1: float
    tried: list[int] = field(default_factory=lambda: [0])
    _kept: dict[tuple[str, float], Any] = field(default_factory=dict)
    _first: list[str] = field(default_factory=list)

    def _at(self, scale: float) -> Scenario:
        self.tried[0] += 1
        return with_poles(self.scenario, scale * self.base)

    def check(self, scale: float) -> FeasibilityReport:
        key = ("check", scale)
        if key not in self._kept:
            self._kept[key] = check_feasibility(self._at(scale), uncertainty=self.uncertainty,
                                                eps1=self.eps1)
        report: FeasibilityReport = self._kept[key]
        return report

    def simulated(self, scale: float) -> tuple[float, str]:
        key = ("simulated", scale)
        if key not in self._kept:
            self._kept[key] = simulated_peak(self._at(scale), self.uncertainty)
        peak: tuple[float, str] = self._kept[key]
        return peak

    def keeps(self, scale: float, ceiling: float) -> bool:
        """Whether every corner's simulated peak at ``scale`` is at most ``ceiling``."""
        if ("simulated", scale) in self._kept:
            return bool(self._kept[("simulated", scale)][0] <= ceiling)
        scenario = self._at(scale)
        base = replace(scenario, actuator=IdealActuator())
        limit = torque_limits(scenario, scenario.robot.load())
        corners = sorted(_corners(self.uncertainty, scenario.robot.load()),
                         key=lambda c: c[0] not in self._first)
        for label, params in corners:
            if _corner_peak(base, params, limit)[0] > ceiling:
                self._first[:] = [label]
                return False
        return True


def _pole_range(pole_range: tuple[float, float]) -> tuple[float, float]:
    lo = _validate.scalar("pole_range[0]", pole_range[0], unit="1/s", low=0.0)
    return lo, _validate.scalar("pole_range[1]", pole_range[1], unit="1/s", low=lo)


def _kind(rep: FeasibilityReport) -> tuple[str, str]:
    joint, m = rep.worst
    return joint, m.kind


#: Fit-then-design rounds :func:`fit_and_design` makes before it gives up.
FIT_DESIGN_ROUNDS = 3


def fit_and_design(scenario: Scenario, *, eps1: float, margin: float = DEFAULT_MARGIN,
                   uncertainty: UncertaintySet | None = None, **design_options: Any
                   ) -> tuple[FitReport, DesignReport | None]:
    """:func:`fit_surfaces`, then :func:`~ivsrc.analysis.design.design` for those surfaces.

    The designed gains are usually stronger than the starting ones (the
    scenario controller's), and a stronger switching term makes a larger
    cold-start transient, so the fit is repeated with the designed gains until
    the simulated torque of the designed loop keeps the margin too (at most
    ``FIT_DESIGN_ROUNDS`` rounds). Each design starts from the scenario's gains.

    Args:
        scenario: The run; its controller's poles and gains start the fit and the design.
        eps1: Prescribed accuracy [rad].
        margin: Fraction of every limit to keep free.
        uncertainty: The box of true arms.
        **design_options: Passed to :func:`~ivsrc.analysis.design.design` (``bound``,
            ``samples``, ``seed``, ``max_rounds``, ``progress``).

    Returns:
        The last fit and its design (None when no surface fits).
    """
    current = scenario  # the given poles (the fit's ratios), the gains of the last design
    fit = report = None
    # The rounds design with the whole command applied: what the gains would ask of the
    # drives. Once the fit keeps that inside the margin, the design that counts runs the
    # scenario's own drive, its limits included (scored against the promise).
    unlimited = replace(scenario, actuator=IdealActuator())
    for _ in range(FIT_DESIGN_ROUNDS):
        fit = fit_surfaces(current, margin=margin, eps1=eps1, uncertainty=uncertainty)
        if not fit.ok:
            return fit, None
        report = design(with_poles(unlimited, fit.poles), eps1=eps1, uncertainty=uncertainty,
                        **design_options)
        if not report.ok or _same_gains(report, designable(current)):
            return fit, _final(scenario, fit, report, eps1, uncertainty, design_options)
        current = replace(scenario, controller=replace(
            designable(scenario), kx1=tuple(report.kx1), kx2=tuple(report.kx2),  # type: ignore[arg-type]
            delta=tuple(report.delta)))  # type: ignore[arg-type]
        peak, joint = simulated_peak(with_poles(current, fit.poles), uncertainty)
        if peak <= 1.0 - margin:
            return fit, _final(scenario, fit, report, eps1, uncertainty, design_options)
    assert fit is not None
    return replace(fit, ok=False, problem=f"after {FIT_DESIGN_ROUNDS} fit-and-design rounds the "
                   f"designed gains' simulated torque still peaks at {peak:.0%} of {joint}'s "
                   "limit"), None


def _final(scenario: Scenario, fit: FitReport, report: DesignReport, eps1: float,
           uncertainty: UncertaintySet | None, options: dict[str, Any]) -> DesignReport:
    """The design for the fitted poles on the scenario's own drive (its limits in force)."""
    if not report.ok or isinstance(scenario.actuator, IdealActuator):
        return report
    return design(with_poles(scenario, fit.poles), eps1=eps1, uncertainty=uncertainty,
                  **options)


def _same_gains(report: DesignReport, spec: IVSRCSpec) -> bool:
    designed = [np.asarray(x, dtype=float) for x in (report.kx1, report.kx2, report.delta)]
    given = spec.switching_gains(len(designed[0]))
    return all(np.array_equal(a, b) for a, b in zip(designed, given, strict=True))


def arrival_time(poles: _validate.ArrayLike, fraction: float = ARRIVAL_FRACTION) -> float:
    """When the slowest double pole's motion from rest is within ``fraction`` of its move [s].

    A double pole ``p`` from rest leaves ``(1 + p t) exp(-p t)`` of its move: 0.1 % at
    ``p t = 9.2335``.
    """
    p = np.atleast_1d(np.asarray(poles, dtype=float))
    frac = _validate.scalar("fraction", fraction, low=1e-20, high=0.7)
    return root(lambda x: (1 + x) * math.exp(-x) - frac, 1.0, 50.0) / float(p.min())

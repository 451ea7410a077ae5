"""The paper's two-phase design, automated, with the checks a sampled loop needs.

*Performance design* is the choice of surfaces (:mod:`ivsrc.control.surface`): it fixes
the predicted trajectory. *Robustness design* (this module) chooses per-joint
``kx1, kx2, delta`` so that the arm stays within ``eps1`` of that trajectory
over an uncertainty set, and reports what Theorems 1 and 2 can certify.

:func:`design` works in rounds (the paper's procedure, Sec. 2.3, made
executable):

1. Theorem 1 per joint (``K``, optimal ``kappa``, tight bound).
2. The observer condition over sampled configurations and every corner of
   the uncertainty set (:func:`ivsrc.analysis.checks.observer_check`). If it fails, no gain helps.
3. The sampled-loop cap on the slope ``kx1 + kx2/delta``: 0.9 of the
   smallest stable slope of the joints' sampled loops over the observer
   check's ``rho`` range, ``Kp`` and any sensor delay included
   (:func:`ivsrc.analysis.sampled_loop.boundary_over`).
4. Simulate every corner with the current gains. A joint that misses
   ``eps1`` gets its linear gain ``kx1`` doubled, up to the cap; at the cap
   its boundary layer ``delta`` is doubled, which halves the switching
   term's share ``kx2/delta`` of the slope and frees room for ``kx1``.
5. Stop when every corner meets ``eps1`` on every joint (the design), or
   when a joint still misses with ``kx2/delta`` under 5 % of the cap (no
   design: the report says which joint, by how much, and what would help).
6. With the final gains, measure ``N`` from the corners' sampled surface
   signals (Eq. 35, at the final gains: the ``N`` the certificate uses is
   the one those gains produce), and bound the sampled ``|s|`` by the
   invariant ``eta`` of :func:`ivsrc.analysis.sampled_loop.sampled_eta`
   (the paper's Eq. 40 where ``h (kx1 + kx2/delta) <= 1``, larger beyond).
   The theorems *certify* ``eps1`` on a joint when (``K/kappa`` or the tight
   factor) x ``eta`` <= ``eps1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np

from .. import _validate
from ..constants import PAPER_DELTA, PAPER_DURATION, PAPER_H, PAPER_KX1, PAPER_KX2
from ..control.controller import IVSRC, as_reference
from ..control.reference import Reference
from ..control.surface import IntegralSlidingSurface, per_joint_surfaces
from ..errors import ParameterError, PartError
from ..model.parameters import ParameterSet, UncertaintySet, build_model
from ..model.robot import Robot
from ..sim.joint_sensor import JointSensor
from ..sim.plant import PinocchioPlant, PlantFactory
from ..sim.result import SimulationResult
from ..sim.sensor import Sensor
from ..sim.simulate import simulate
from .checks import (
    InertiaPair,
    ObserverCheck,
    SampledLoopCheck,
    estimate_disturbance_bound,
    inertia_pairs,
    observer_check_pairs,
    sample_configurations,
    sampled_loop_check,
)
from .noise import NoiseGain, ObserverFactory, make_observer, noise_gain
from .sampled_loop import MAX_DELAY, SampledEta, boundary_over, sampled_eta
from .theorems import Theorem1, Theorem2, theorem1, theorem2

__all__ = ["JointDesign", "DesignReport", "design", "SAFETY", "MAX_ROUNDS"]

#: Fraction of the sampled-loop limit the design may use.
SAFETY = 0.9
#: Most simulation rounds before the procedure gives up.
MAX_ROUNDS = 30
#: A joint is stuck when its switching share ``kx2/delta`` is under this fraction of the cap.
STUCK_SHARE = 0.05


@dataclass(frozen=True)
class JointDesign:
    """One joint's gains and what the theorems say about them.

    Attributes:
        name: Joint name.
        kx1: Linear switching gain [1/s].
        kx2: Continuous switching gain [rad/s^2].
        delta: Boundary layer [rad/s].
        theorem1: Theorem 1's constants for the joint's surface.
        n_bound: Measured ``N`` [rad/s^2] (max over corners, at these gains).
        theorem2: Theorem 2 at these gains and ``N`` (continuous time).
        sampled: Its sampled-loop counterpart: the invariant bound on ``|s|``.
        certified_eps1: ``factor x sampled.eta`` [rad], with the design's bound.
        certified: Whether ``certified_eps1 <= eps1``.
        max_deviation: Simulated max ``|q - q_s*|`` over all corners [rad].
        worst_corner: Corner where it occurs.
    """

    name: str
    kx1: float
    kx2: float
    delta: float
    theorem1: Theorem1
    n_bound: float
    theorem2: Theorem2
    sampled: SampledEta
    certified_eps1: float
    certified: bool
    max_deviation: float
    worst_corner: str


@dataclass(frozen=True)
class DesignReport:
    """The outcome of :func:`design`.

    Attributes:
        ok: Whether gains were found that meet ``eps1`` in every corner with
            the sampled-loop and observer checks passing.
        joint_names: Controlled joints.
        joints: Per-joint designs (empty when not ``ok``).
        eps1: Prescribed accuracy [rad].
        h: Sample time [s].
        bound: ``"paper"`` (``K/kappa``) or ``"tight"`` certification factor.
        observer: The observer check.
        sampled_loop: The sampled-loop check at the final (or last tried) gains.
        corners: Labels of the simulated corners.
        deviations: Corner label -> max ``|q - q_s*|`` per joint [rad], at the
            final (or last tried) gains.
        start_deviations: The same at the starting gains.
        rounds: Simulation rounds used.
        problems: Why there is no design (empty when ``ok``).
        last_tried: The last gains simulated, ``{"kx1": [...], ...}``.
        choices: What the procedure chose where it had to (e.g. a lowered kx2).
        noise: Noise gains of the final (or last tried) configuration
            (:func:`ivsrc.analysis.noise.noise_gain`, at the reference's end).
        predicted_torque_noise: Per joint, the torque noise [N m] the noise
            gains predict for the design's sensor (None without a JointSensor).
        torque_noise: Per joint, the largest simulated torque noise over the
            corners [N m] (``SimulationResult.torque_noise``).
    """

    ok: bool
    joint_names: tuple[str, ...]
    joints: tuple[JointDesign, ...]
    eps1: float
    h: float
    bound: str
    observer: ObserverCheck
    sampled_loop: SampledLoopCheck
    corners: tuple[str, ...]
    deviations: dict[str, list[float]]
    start_deviations: dict[str, list[float]]
    rounds: int
    problems: tuple[str, ...] = ()
    last_tried: dict[str, list[float]] = field(default_factory=dict)
    choices: tuple[str, ...] = ()
    noise: NoiseGain | None = None
    predicted_torque_noise: list[float] | None = None
    torque_noise: list[float] | None = None

    @property
    def kx1(self) -> list[float] | None:
        """Per-joint ``kx1`` [1/s], or None without a design."""
        return [j.kx1 for j in self.joints] if self.ok else None

    @property
    def kx2(self) -> list[float] | None:
        """Per-joint ``kx2`` [rad/s^2], or None without a design."""
        return [j.kx2 for j in self.joints] if self.ok else None

    @property
    def delta(self) -> list[float] | None:
        """Per-joint ``delta`` [rad/s], or None without a design."""
        return [j.delta for j in self.joints] if self.ok else None

    @property
    def certified(self) -> bool:
        """Whether Theorems 1 and 2 certify ``eps1`` on every joint."""
        return self.ok and all(j.certified for j in self.joints)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (angles in rad; ``*_deg`` keys in degrees)."""
        deg = 180.0 / math.pi
        joints = []
        for j in self.joints:
            d = asdict(j)
            d["max_deviation_deg"] = j.max_deviation * deg
            d["certified_eps1_deg"] = j.certified_eps1 * deg
            joints.append(_finite_or_none(d))
        return {
            "ok": self.ok, "certified": self.certified, "joint_names": list(self.joint_names),
            "kx1": self.kx1, "kx2": self.kx2, "delta": self.delta,
            "eps1": self.eps1, "eps1_deg": self.eps1 * deg, "h": self.h, "bound": self.bound,
            "sampled_loop_ok": self.sampled_loop.ok, "observer_ok": self.observer.weighted_ok,
            "sampled_loop": asdict(self.sampled_loop), "observer": asdict(self.observer),
            "joints": joints, "corners": list(self.corners),
            "max_deviation_deg": {k: [x * deg for x in v] for k, v in self.deviations.items()},
            "start_max_deviation_deg": {k: [x * deg for x in v]
                                        for k, v in self.start_deviations.items()},
            "rounds": self.rounds, "problems": list(self.problems),
            "last_tried": self.last_tried, "choices": list(self.choices),
            "noise_gain": None if self.noise is None else self.noise.to_dict(),
            "predicted_torque_noise": self.predicted_torque_noise,
            "torque_noise": self.torque_noise,
        }


def design(robot: Robot, theta0: _validate.ArrayLike, target: _validate.ArrayLike | Reference, *,
           surfaces: IntegralSlidingSurface | Sequence[IntegralSlidingSurface],
           eps1: float, h: float = PAPER_H, uncertainty: UncertaintySet | None = None,
           nominal: ParameterSet | None = None, bound: Literal["paper", "tight"] = "paper",
           kx1: _validate.ArrayLike = PAPER_KX1, kx2: _validate.ArrayLike = PAPER_KX2,
           delta: _validate.ArrayLike = PAPER_DELTA, duration: float = PAPER_DURATION,
           substeps: int = 1, max_rounds: int = MAX_ROUNDS, samples: int = 200, seed: int = 0,
           sensor: Sensor | None = None, observer: ObserverFactory | None = None,
           plant: PlantFactory | None = None,
           progress: Callable[[int, int, str], None] | None = None) -> DesignReport:
    """Robustness design: per-joint gains that keep ``|q - q_s*| <= eps1`` over the box.

    Args:
        robot: The robot.
        theta0: Start [rad], one per joint.
        target: Reference ``qd`` [rad], or any ``Reference`` (the corners follow it).
        surfaces: The performance design (one surface per joint, or one for all).
        eps1: Prescribed accuracy [rad], > 0.
        h: Sample time [s].
        uncertainty: Box of true parameters (default: nominal only).
        nominal: The controller's parameters (default: the URDF's).
        bound: Certification factor: the paper's ``K/kappa`` or the tight one.
        kx1: Starting linear gains [1/s] (default: the paper's 20).
        kx2: Continuous switching gains [rad/s^2] (kept unless the cap forces less).
        delta: Starting boundary layers [rad/s].
        duration: Simulated time per corner [s].
        substeps: RK4 sub-steps per sample.
        max_rounds: Most simulation rounds before giving up.
        samples: Random configurations for the observer check.
        seed: Their seed.
        sensor: What every corner's controller measures (default: the exact state).
        observer: ``factory(nominal_model, h)`` of every corner's observer (default: the paper's).
        plant: ``factory(robot, parameters)`` of every corner's plant (default: PinocchioPlant).
        progress: Called as ``progress(round, max_rounds, message)`` after each round.

    Returns:
        A :class:`DesignReport`; ``report.ok`` says whether there is a design.
    """
    parts = _parts(sensor, observer, plant)
    proc = _Procedure.setup(robot, theta0, target, surfaces, eps1, h, uncertainty, nominal,
                            bound, (kx1, kx2, delta), samples, seed, duration, _delay(sensor))
    proc.sensor, proc.observer, proc.plant = parts
    if not proc.obs.weighted_ok or proc.cap <= 0:
        return proc.observer_problem()
    proc.initial_gains()
    rounds, start = 0, dict[str, list[float]]()
    while True:  # the rounds of the module docstring's steps 4-6
        rounds += 1
        runs = proc.simulate_corners(duration, substeps)
        devs = {label: r.max_deviation.tolist() for label, r in runs.items()}
        start, worst = (devs if rounds == 1 else start), np.max(list(devs.values()), axis=0)
        failing = np.flatnonzero(worst > proc.eps1)
        if progress is not None:
            progress(rounds, max_rounds, proc.describe(worst))
        if failing.size == 0:
            return proc.report(True, proc.certify(runs, devs, worst), devs, start, rounds)
        stuck = proc.adapt(failing)
        if stuck or rounds >= max_rounds:
            proc.give_up(stuck, failing, worst, rounds)
            return proc.report(False, (), devs, start, rounds)


@dataclass
class _Procedure:
    """The state of one :func:`design` run: its fixed inputs and the gains it adapts."""

    robot: Robot
    theta0: np.ndarray
    qd: Reference
    surfaces: list[IntegralSlidingSurface]
    eps1: float
    h: float
    corners: list[tuple[str, ParameterSet]]
    nominal: ParameterSet | None
    bound: str
    th1: list[Theorem1]
    obs: ObserverCheck
    pairs: list[InertiaPair]
    limit: float
    cap: float
    k1: np.ndarray
    k2: np.ndarray
    dl: np.ndarray
    slope: float = 0.0
    problems: list[str] = field(default_factory=list)
    choices: list[str] = field(default_factory=list)
    sensor: Sensor | None = None
    observer: ObserverFactory | None = None
    plant: PlantFactory = PinocchioPlant
    torque_noise: np.ndarray | None = None
    duration: float = PAPER_DURATION
    delay: int = 0

    @classmethod
    def setup(cls, robot: Robot, theta0: _validate.ArrayLike,
              target: _validate.ArrayLike | Reference,
              surfaces: IntegralSlidingSurface | Sequence[IntegralSlidingSurface], eps1: float,
              h: float, uncertainty: UncertaintySet | None, nominal: ParameterSet | None,
              bound: str, gains: tuple[_validate.ArrayLike, ...], samples: int, seed: int,
              duration: float, delay: int = 0) -> _Procedure:
        """Validate the inputs, evaluate Theorem 1 and the observer condition, set the cap."""
        n = robot.nv
        eps1 = _validate.scalar("eps1", eps1, unit="rad", low=0.0)
        h = _validate.scalar("h", h, unit="s", low=0.0)
        if bound not in ("paper", "tight"):
            raise ParameterError("bound", bound, "'paper' or 'tight'")
        start = _validate.vector("theta0", theta0, n, unit="rad")
        qd = as_reference(target, n)
        surfaces = per_joint_surfaces(surfaces, n)
        k1 = _validate.vector("kx1", gains[0], n, unit="1/s", broadcast=True, low=0.0)
        k2 = _validate.vector("kx2", gains[1], n, unit="rad/s^2", broadcast=True, low=0.0)
        dl = _validate.vector("delta", gains[2], n, unit="rad/s", broadcast=True, low=0.0)
        box = uncertainty or UncertaintySet()
        extra = [start]
        for row in qd.sample(np.linspace(0.0, duration, 5))[0]:
            if not any(np.array_equal(row, e) for e in extra):
                extra.append(row)
        qs = sample_configurations(robot, samples, seed, extra)
        pairs = inertia_pairs(robot, box, nominal, qs)
        obs = observer_check_pairs(pairs, len(qs))
        limit = (min(boundary_over(obs.rho_min, obs.rho_max, h, srf.kp, srf.ki, delay)
                     .slope_h_max for srf in surfaces)
                 if obs.weighted_ok else -1.0)
        # Six significant digits keep the reported gains readable (520, not 519.9999999999966).
        cap = float(f"{SAFETY * limit / h:.6g}")
        return cls(robot=robot, theta0=start, qd=qd, surfaces=surfaces, eps1=eps1, h=h,
                   corners=box.corners(), nominal=nominal, bound=bound, delay=delay,
                   th1=[theorem1(s) for s in surfaces], obs=obs, pairs=pairs, limit=limit,
                   cap=cap, k1=k1, k2=k2, dl=dl, duration=duration)

    def observer_problem(self) -> DesignReport:
        """The report that says why no gain can help (the observer condition, no stable slope)."""
        self._why_no_gain()
        return self.report(False, (), {}, {}, 0)

    def _why_no_gain(self) -> None:
        obs = self.obs
        if obs.weighted_ok:
            self.problems.append(
                f"the sampled loop is unstable at every switching slope for rho in "
                f"[{obs.rho_min:.3g}, {obs.rho_max:.3g}] at h = {self.h:g} s with a delay of "
                f"{self.delay} sample(s) (the limit h (Kp + kx1 + kx2/delta) is at or under "
                "h Kp, or a delayed estimate with rho >= 1); no gain can fix this: a smaller "
                "h, slower surface poles, no delay, or a nominal model that does not "
                "overestimate the inertia")
            return
        bad = obs.rho_max if obs.rho_max >= 2 else obs.rho_min
        self.problems.append(
            f"observer condition fails: generalized eigenvalue {bad:.3g} of (J_N, J) is "
            f"outside (0, 2) at q = {np.round(np.rad2deg(obs.weighted_worst_q), 1).tolist()} "
            f"deg, {obs.weighted_worst_corner}; no gain can fix this: use a nominal model "
            "closer to the true one (e.g. include an expected payload in the nominal parameters)")

    def initial_gains(self) -> None:
        """One slope ``kx1 + kx2/delta`` for every joint, under the cap.

        Every joint gets the same slope: the sampled loop then decouples along
        the generalized eigenvectors of ``(J_N, J)`` and the scalar limit is
        exact; unequal slopes can be destabilized by inertia coupling.
        """
        k1, k2, dl, cap, names = self.k1, self.k2, self.dl, self.cap, self.robot.joint_names
        slope = float(np.max(k1 + k2 / dl))
        for i in range(self.robot.nv):
            if k2[i] / dl[i] >= 0.5 * cap:
                new = 0.25 * cap * dl[i]
                self.choices.append(f"{names[i]}: kx2 lowered from {k2[i]:g} to {new:g} so that "
                                    f"kx2/delta fits half the sampled-loop cap {cap:.4g} 1/s")
                k2[i] = new
        slope = min(slope, cap)
        k1[:] = slope - k2 / dl
        if np.any(k1 <= 0):
            k1[:] = np.maximum(k1, 0.05 * slope)
            slope = float(np.max(k1 + k2 / dl))
            k1[:] = slope - k2 / dl
        self.slope = slope

    def simulate_corners(self, duration: float, substeps: int) -> dict[str, SimulationResult]:
        """Every corner of the box, simulated with the current gains."""
        runs = {}
        for label, params in self.corners:
            obs = (None if self.observer is None
                   else make_observer(self.observer, build_model(self.robot, self.nominal),
                                      self.h))
            ctrl = IVSRC(self.robot, self.qd, surfaces=self.surfaces, kx1=self.k1, kx2=self.k2,
                         delta=self.dl, h=self.h, nominal=self.nominal, observer=obs)
            runs[label] = simulate(self.plant(self.robot, params), ctrl, self.theta0,
                                   duration, substeps=substeps, sensor=self.sensor)
        self.torque_noise = np.max([r.torque_noise for r in runs.values()], axis=0)
        return runs

    def describe(self, worst: np.ndarray) -> str:
        """One progress line: the gains and the worst deviation of the round."""
        return (f"kx1 {np.round(self.k1, 3).tolist()} kx2 {np.round(self.k2, 3).tolist()} delta "
                f"{np.round(self.dl, 4).tolist()}: worst |q - q_s*| "
                f"{np.round(np.rad2deg(worst), 4).tolist()} deg")

    def adapt(self, failing: np.ndarray) -> list[int]:
        """Raise the slope toward the cap, then widen the failing joints' boundary layers.

        Returns:
            The failing joints that nothing more can help (switching share under
            ``STUCK_SHARE`` of the cap).
        """
        stuck: list[int] = []
        if self.slope < self.cap * (1 - 1e-9):
            self.slope = min(1.5 * self.slope, self.cap)
        else:
            for i in failing.tolist():
                if self.k2[i] / self.dl[i] > STUCK_SHARE * self.cap:
                    self.dl[i] *= 2.0
                else:
                    stuck.append(i)
        self.k1[:] = self.slope - self.k2 / self.dl
        return stuck

    def give_up(self, stuck: list[int], failing: np.ndarray, worst: np.ndarray,
                rounds: int) -> None:
        """Say which joints miss ``eps1``, by how much, and what would help."""
        for i in (stuck or failing.tolist()):
            self.problems.append(
                f"{self.robot.joint_names[i]}: max |q - q_s*| = {math.degrees(worst[i]):.4g} deg "
                f"> eps1 = {math.degrees(self.eps1):.4g} deg at the sampled-loop cap "
                f"(h (kx1 + kx2/delta) = {self.h * self.slope:.3g}, {SAFETY:g} of the sampled "
                f"loop's limit {self.limit:.3g} for rho in [{self.obs.rho_min:.3g}, "
                f"{self.obs.rho_max:.3g}]); a smaller h raises the cap about as 1/h, a nominal "
                "model closer to the truth raises the limit, slower surface poles lower the "
                "disturbance")
        if not stuck:
            self.problems.append(f"gave up after {rounds} rounds (max_rounds)")

    def certify(self, runs: dict[str, SimulationResult], devs: dict[str, list[float]],
                worst: np.ndarray) -> tuple[JointDesign, ...]:
        """Per joint: ``N`` from the corners (Eq. 35), Theorem 2, and what it certifies."""
        k1, k2, dl = self.k1, self.k2, self.dl
        n_est = np.max([estimate_disturbance_bound(r, k1, k2, dl) for r in runs.values()],
                       axis=0)
        joints = []
        for i in range(self.robot.nv):
            t1 = self.th1[i]
            factor = t1.eps1_over_gamma if self.bound == "paper" else t1.tight_eps1_over_gamma
            t2 = theorem2(k1[i], k2[i], dl[i], n_est[i])
            sampled = sampled_eta(k1[i], k2[i], dl[i], n_est[i], self.h)
            cert = float(factor * sampled.eta)
            joints.append(JointDesign(
                name=self.robot.joint_names[i], kx1=float(k1[i]), kx2=float(k2[i]),
                delta=float(dl[i]), theorem1=t1, n_bound=float(n_est[i]), theorem2=t2,
                sampled=sampled, certified_eps1=cert, certified=bool(cert <= self.eps1),
                max_deviation=float(worst[i]),
                worst_corner=max(devs, key=lambda lab, i=i: devs[lab][i])))  # type: ignore[misc]
        return tuple(joints)

    def report(self, ok: bool, joints: tuple[JointDesign, ...], devs: dict[str, list[float]],
               start: dict[str, list[float]], rounds: int) -> DesignReport:
        """The :class:`DesignReport`, with the sampled-loop check at the last gains."""
        if self.observer is not None or getattr(self.sensor, "velocity", "") == "difference":
            self.choices.append("the sampled-loop check models the paper's observer on a "
                                "measured velocity; this loop's extra lag (a filtered observer "
                                "or a differenced velocity) lowers its real limit, so the "
                                "simulated corners decide")
        loop = sampled_loop_check(self.surfaces, self.k1, self.k2, self.dl, self.h,
                                  rho=(max(self.obs.rho_min, 1e-9),
                                       max(self.obs.rho_max, 1e-9)),
                                  delay=self.delay, pairs=self.pairs)
        gain = predicted = None
        if self.cap > 0 and self.obs.weighted_ok:
            gain = noise_gain(self.robot, np.asarray(self.qd.at(self.duration)[0], dtype=float),
                              surfaces=self.surfaces, kx1=self.k1, kx2=self.k2, delta=self.dl,
                              h=self.h, nominal=self.nominal, observer=self.observer,
                              velocity=getattr(self.sensor, "velocity", "measured"))
            if isinstance(self.sensor, JointSensor):
                predicted = gain.for_sensor(self.sensor).tolist()
        return DesignReport(
            ok=ok and loop.ok, joint_names=self.robot.joint_names,
            joints=joints if loop.ok else (), eps1=self.eps1, h=self.h, bound=self.bound,
            observer=self.obs, sampled_loop=loop,
            corners=tuple(label for label, _ in self.corners), deviations=devs,
            start_deviations=start, rounds=rounds, problems=tuple(self.problems),
            choices=tuple(self.choices),
            last_tried={"kx1": self.k1.tolist(), "kx2": self.k2.tolist(),
                        "delta": self.dl.tolist()},
            noise=gain, predicted_torque_noise=predicted,
            torque_noise=None if self.torque_noise is None else self.torque_noise.tolist())


def _finite_or_none(d: dict[str, Any]) -> dict[str, Any]:
    """JSON has no infinity: an eta with no invariant interval (inf) is written as null."""
    return {k: _finite_or_none(v) if isinstance(v, dict)
            else None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in d.items()}


def _delay(sensor: Sensor | None) -> int:
    """The sensor's delay [samples], which the sampled-loop analysis models up to MAX_DELAY."""
    delay = int(getattr(sensor, "delay_samples", 0))
    if delay > MAX_DELAY:
        raise ParameterError("sensor", f"delay_samples = {delay}", f"at most {MAX_DELAY} "
                             "samples of delay (the sampled-loop analysis models no more)")
    return delay


def _parts(sensor: Sensor | None, observer: ObserverFactory | None, plant: PlantFactory | None
           ) -> tuple[Sensor | None, ObserverFactory | None, PlantFactory]:
    """The design's sensor, observer factory and plant factory, checked."""
    if sensor is not None:
        _validate.instance("sensor", sensor, Sensor, "an ivsrc.Sensor (measure(t, q, v))")
    if observer is not None and not callable(observer):
        raise PartError("observer", observer, "a callable factory(nominal_model, h) -> Observer")
    if plant is not None and not callable(plant):
        raise PartError("plant", plant, "a factory plant(robot, parameters) -> ivsrc.Plant, "
                        "e.g. ivsrc.PinocchioPlant")
    return sensor, observer, plant or PinocchioPlant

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
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

import numpy as np

from .. import _validate
from ..control.controller import IVSRCSpec
from ..control.observer import TDEObserverSpec
from ..control.reference import Reference
from ..control.registry import DESIGNABLE
from ..control.surface import IntegralSlidingSurface
from ..control.switching import PaperSwitching
from ..errors import DivergedError, ParameterError
from ..model.parameters import ParameterSet, UncertaintySet
from ..model.robot import Robot
from ..scenario.scenario import Scenario
from ..sim.joint_sensor import JointSensor
from ..sim.result import SimulationResult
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
from .corners import simulate_all
from .noise import NoiseGain, noise_gain
from .sampled_loop import MAX_DELAY, SampledEta, boundary_over, sampled_eta
from .theorems import Theorem1, Theorem2, theorem1, theorem2

__all__ = ["JointDesign", "DesignReport", "design", "designable", "SAFETY", "MAX_ROUNDS"]

#: Fraction of the sampled-loop limit the design may use.
SAFETY = 0.9
#: Most simulation rounds before the procedure gives up.
MAX_ROUNDS = 30
#: A joint is stuck when its switching share ``kx2/delta`` is under this fraction of the cap.
STUCK_SHARE = 0.05
#: Before a design gives up, the best round's switching slope times each of these is
#: tried on every corner (the rounds step the slope by 1.5: the best may lie between).
REFINE_FACTORS = (0.8, 1.1, 1.2, 1.3, 1.4)
#: Given no switching at all (``kx1 = kx2 = 0``), the design starts its slope at this
#: fraction of the cap (there is nothing to scale up).
ZERO_START_SHARE = 0.05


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
        best_reached: The smallest eps1 any round reached [rad]: the worst corner's
            largest deviation at that round's gains (what a design for a looser eps1
            would meet).
        best_gains: That round's gains, ``{"kx1": [...], "kx2": [...], "delta": [...]}``.
        best_corner: That round's worst corner.
        extra: The corners given beyond the box's (labelled true arms).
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
    torque_noise: list[float | None] | None = None
    best_reached: float | None = None
    best_gains: dict[str, list[float]] | None = None
    best_corner: str | None = None
    extra: tuple[tuple[str, ParameterSet], ...] = ()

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
            # A corner that diverged has no deviation (None), not an infinite one.
            "max_deviation_deg": {k: [x * deg if math.isfinite(x) else None for x in v]
                                  for k, v in self.deviations.items()},
            "start_max_deviation_deg": {k: [x * deg if math.isfinite(x) else None for x in v]
                                        for k, v in self.start_deviations.items()},
            "rounds": self.rounds, "problems": list(self.problems),
            "last_tried": self.last_tried, "choices": list(self.choices),
            "noise_gain": None if self.noise is None else self.noise.to_dict(),
            "predicted_torque_noise": self.predicted_torque_noise,
            "torque_noise": self.torque_noise,
            "best_reached_deg": None if self.best_reached is None or not math.isfinite(
                self.best_reached) else self.best_reached * deg,
            "best_gains": self.best_gains, "best_corner": self.best_corner,
        }


def design(scenario: Scenario, *, eps1: float, uncertainty: UncertaintySet | None = None,
           bound: Literal["paper", "tight"] = "paper", max_rounds: int = MAX_ROUNDS,
           samples: int = 200, seed: int = 0,
           progress: Callable[[int, int, str], None] | None = None,
           executor: Executor | None = None,
           extra_corners: Sequence[tuple[str, ParameterSet]] = ()) -> DesignReport:
    """Robustness design: per-joint gains that keep ``|q - q_s*| <= eps1`` over the box.

    The scenario is the loop designed for: the surfaces, the starting gains (``kx2``
    kept unless the cap forces less), ``h``, the nominal model, observer, sensor,
    plant and drive. Each corner of ``uncertainty`` replaces its true arm and is
    scored against the prediction made before the motion (limits and all); a
    corner whose loop diverges misses.

    Args:
        scenario: The closed loop to design for.
        eps1: Prescribed accuracy [rad], > 0.
        uncertainty: Box of true parameters (default: nominal only).
        bound: Certification factor: the paper's ``K/kappa`` or the tight one.
        max_rounds: Most simulation rounds before giving up.
        samples: Random configurations for the observer check.
        seed: Their seed.
        progress: Called as ``progress(done, corners, message)`` as each corner of a
            round finishes (the message names the round, and at its end the worst
            deviation).
        executor: Where the corners run (None: one after the other here; any
            :mod:`ivsrc.analysis.executors` executor, with the same results).
        extra_corners: More true arms to meet eps1 on, labelled (e.g. the draws a
            verification found broken: :func:`~ivsrc.analysis.verify.design_verified`).

    Returns:
        A :class:`DesignReport`; ``report.ok`` says whether there is a design.
    """
    proc = _Procedure.setup(scenario, eps1, uncertainty, bound, samples, seed)
    proc.extra = tuple(extra_corners)
    proc.corners = [*proc.corners, *proc.extra]
    if not proc.obs.weighted_ok or proc.cap <= 0:
        return proc.observer_problem()
    proc.initial_gains()
    rounds, start = 0, dict[str, list[float]]()
    while True:  # the rounds of the module docstring's steps 4-6
        rounds += 1
        runs = proc.simulate_corners(executor, progress, f"round {rounds}")
        devs = proc.deviations(runs)
        start, worst = (devs if rounds == 1 else start), np.max(list(devs.values()), axis=0)
        failing = np.flatnonzero(worst > proc.eps1)
        proc.remember(devs, worst)
        if progress is not None:
            progress(len(runs), len(runs), f"round {rounds}: {proc.describe(worst)}")
        if failing.size == 0:
            return proc.report(True, proc.certify(runs, devs, worst), devs, start, rounds)
        stuck = proc.adapt(failing)
        if stuck or rounds >= max_rounds:
            return proc.finish(executor, progress, (stuck, failing, worst, devs), start,
                               rounds)


def designable(scenario: Scenario) -> IVSRCSpec:
    """The scenario's controller, if :func:`design` can choose its gains.

    Raises:
        ParameterError: another controller, or IVSRC with another switching law.
    """
    spec = scenario.controller
    if type(spec) is not IVSRCSpec:
        raise ParameterError("controller", getattr(spec, "kind", type(spec).__name__),
                             f"{' or '.join(DESIGNABLE)} (design chooses IVSRC's kx1, kx2 and "
                             "delta; the theorems are IVSRC's)")
    if spec.switching != "paper" and not isinstance(spec.switching, PaperSwitching):
        raise ParameterError("controller.switching", spec.switching, "'paper' (Theorems 1 and "
                             "2 and the sampled-loop cap are the paper's law's)")
    return spec


@dataclass
class _Procedure:
    """The state of one :func:`design` run: its fixed inputs and the gains it adapts."""

    scenario: Scenario
    robot: Robot
    theta0: np.ndarray
    qd: Reference
    surfaces: list[IntegralSlidingSurface]
    eps1: float
    corners: list[tuple[str, ParameterSet]]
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
    torque_noise: np.ndarray | None = None
    diverged: dict[str, str] = field(default_factory=dict)
    best: tuple[float, dict[str, list[float]], str] | None = None
    extra: tuple[tuple[str, ParameterSet], ...] = ()
    delay: int = 0

    @property
    def h(self) -> float:
        """The sample time [s]."""
        return self.scenario.h

    @classmethod
    def setup(cls, scenario: Scenario, eps1: float, uncertainty: UncertaintySet | None,
              bound: str, samples: int, seed: int) -> _Procedure:
        """Validate the inputs, evaluate Theorem 1 and the observer condition, set the cap."""
        _validate.instance("scenario", scenario, Scenario, "an ivsrc.Scenario")
        spec = designable(scenario)
        eps1 = _validate.scalar("eps1", eps1, unit="rad", low=0.0)
        if bound not in ("paper", "tight"):
            raise ParameterError("bound", bound, "'paper' or 'tight'")
        if uncertainty is not None:
            _validate.instance("uncertainty", uncertainty, UncertaintySet,
                               "an ivsrc.UncertaintySet or None")
        robot = scenario.robot.load()
        n, h, delay = robot.nv, scenario.h, _delay(scenario.sensor)
        start = scenario.start(robot)
        qd = scenario.motion(robot, start)
        surfaces = spec.prediction_surfaces(n)
        k1, k2, dl = spec.switching_gains(n)
        box = uncertainty or UncertaintySet()
        extra = [start]
        for row in qd.sample(np.linspace(0.0, scenario.duration, 5))[0]:
            if not any(np.array_equal(row, e) for e in extra):
                extra.append(row)
        qs = sample_configurations(robot, samples, seed, extra)
        pairs = inertia_pairs(robot, box, scenario.nominal, qs)
        obs = observer_check_pairs(pairs, len(qs))
        limit = (min(boundary_over(obs.rho_min, obs.rho_max, h, srf.kp, srf.ki, delay)
                     .slope_h_max for srf in surfaces)
                 if obs.weighted_ok else -1.0)
        # Six significant digits keep the reported gains readable (520, not 519.9999999999966).
        cap = float(f"{SAFETY * limit / h:.6g}")
        return cls(scenario=scenario, robot=robot, theta0=start, qd=qd, surfaces=surfaces,
                   eps1=eps1, corners=box.corners(robot), bound=bound, delay=delay,
                   th1=[theorem1(s) for s in surfaces], obs=obs, pairs=pairs, limit=limit,
                   cap=cap, k1=k1, k2=k2, dl=dl)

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
        if slope == 0.0:
            slope = ZERO_START_SHARE * cap
            self.choices.append(f"kx1 = kx2 = 0 given (no switching): the design starts from "
                                f"kx1 = {slope:.4g} 1/s, {ZERO_START_SHARE:.0%} of the "
                                "sampled-loop cap")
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

    def gains_scenario(self) -> Scenario:
        """The scenario with the current gains."""
        spec = replace(designable(self.scenario), kx1=tuple(self.k1.tolist()),
                       kx2=tuple(self.k2.tolist()), delta=tuple(self.dl.tolist()))
        return replace(self.scenario, controller=spec)

    def simulate_corners(self, executor: Executor | None = None,
                         progress: Callable[[int, int, str], None] | None = None,
                         label: str = "") -> dict[str, SimulationResult]:
        """Every corner of the box, simulated with the current gains, the scenario's drive.

        Under the drive's limits a limited joint is re-seeded, and the corner is still
        scored against the prediction made before the motion: a design whose motion
        needs the limits does not meet eps1 by its re-seeded segments.
        """
        base = self.gains_scenario()
        runs = simulate_all([(name, replace(base, truth=params)) for name, params in self.corners],
                            executor, progress=progress, label=label)
        self.diverged = {name: str(r) for name, r in runs.items()
                         if isinstance(r, DivergedError)}
        done = [r for r in runs.values() if isinstance(r, SimulationResult)]
        self.torque_noise = (np.max([r.torque_noise for r in done], axis=0) if done
                             else np.full(self.robot.nv, np.inf))
        return {name: r for name, r in runs.items() if isinstance(r, SimulationResult)}

    def describe(self, worst: np.ndarray) -> str:
        """One progress line: the gains and the worst deviation of the round."""
        return (f"kx1 {np.round(self.k1, 3).tolist()} kx2 {np.round(self.k2, 3).tolist()} delta "
                f"{np.round(self.dl, 4).tolist()}: worst |q - q_s*| "
                f"{np.round(np.rad2deg(worst), 4).tolist()} deg")

    def refine(self, executor: Executor | None,
               progress: Callable[[int, int, str], None] | None
               ) -> tuple[dict[str, SimulationResult], dict[str, list[float]], np.ndarray,
                          int] | None:
        """Before giving up: the best round's slope on a finer grid (:data:`REFINE_FACTORS`).

        The rounds raise the slope by half at a time, so the best slope may lie
        between two of them. Each factor is one more round on every corner (kx2 and
        delta kept, kx1 taking the change). Returns the first that meets eps1 (its
        runs, deviations, worst, and the rounds it took), else None; every one counts
        for the best reached.
        """
        if self.best is None:
            return None
        gains = {k: np.array(v) for k, v in self.best[1].items()}
        share = gains["kx2"] / gains["delta"]
        slope = float(np.max(gains["kx1"] + share))
        for more, factor in enumerate(REFINE_FACTORS, start=1):
            k1 = min(slope * factor, self.cap) - share
            if np.any(k1 < 0):
                continue
            self.k1[:], self.k2[:], self.dl[:] = k1, gains["kx2"], gains["delta"]
            runs = self.simulate_corners(executor, progress, f"refining x{factor:g}")
            devs = self.deviations(runs)
            worst = np.max(list(devs.values()), axis=0)
            self.remember(devs, worst)
            if np.all(worst <= self.eps1):
                self.choices.append(f"met at {factor:g} x the best round's switching slope "
                                    "(between the rounds' steps)")
                return runs, devs, worst, more
        return None

    def deviations(self, runs: dict[str, SimulationResult]) -> dict[str, list[float]]:
        """Max ``|q - q_s*|`` per corner; a corner whose loop diverged misses on every joint."""
        return {label: (runs[label].max_deviation.tolist() if label in runs
                        else [math.inf] * self.robot.nv) for label, _ in self.corners}

    def remember(self, devs: dict[str, list[float]], worst: np.ndarray) -> None:
        """Keep this round as the best reached if its worst deviation is the smallest yet."""
        reached = float(np.max(worst))
        if self.best is None or reached < self.best[0]:
            corner = max(devs, key=lambda label: max(devs[label]))
            self.best = (reached, {"kx1": self.k1.tolist(), "kx2": self.k2.tolist(),
                                   "delta": self.dl.tolist()}, corner)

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

    def finish(self, executor: Executor | None,
               progress: Callable[[int, int, str], None] | None,
               last: tuple[list[int], np.ndarray, np.ndarray, dict[str, list[float]]],
               start: dict[str, list[float]], rounds: int) -> DesignReport:
        """The rounds are over: a refined slope that meets eps1, else the last round's miss.

        ``last`` is the last round's stuck and failing joints, worst deviation and
        deviations per corner.
        """
        stuck, failing, worst, devs = last
        diverged = self.diverged  # the last round's, which the report describes
        found = self.refine(executor, progress)
        if found is not None:  # a slope between the rounds' meets eps1 after all
            runs, devs, worst, more = found
            return self.report(True, self.certify(runs, devs, worst), devs, start,
                               rounds + more)
        self.diverged = diverged
        self.give_up(stuck, failing, worst, rounds)
        return self.report(False, (), devs, start, rounds)

    def give_up(self, stuck: list[int], failing: np.ndarray, worst: np.ndarray,
                rounds: int) -> None:
        """Say which joints miss ``eps1``, by how much, and what would help."""
        for i in (stuck or failing.tolist()):
            eps = f"eps1 = {math.degrees(self.eps1):.4g} deg"
            missed = (f"max |q - q_s*| = {math.degrees(worst[i]):.4g} deg > {eps}"
                      if math.isfinite(worst[i]) else f"a corner's loop diverged ({eps})")
            self.problems.append(
                f"{self.robot.joint_names[i]}: {missed} "
                f"{'at' if self.slope >= self.cap * (1 - 1e-9) else 'under'} the sampled-loop "
                f"cap (h (kx1 + kx2/delta) = {self.h * self.slope:.3g}; the cap is "
                f"{SAFETY:g} of the sampled loop's limit {self.limit:.3g} for rho in "
                f"[{self.obs.rho_min:.3g}, "
                f"{self.obs.rho_max:.3g}]); a smaller h raises the cap about as 1/h, a nominal "
                "model closer to the truth raises the limit, slower surface poles lower the "
                "disturbance")
        if self.best is not None and math.isfinite(self.best[0]):
            self.problems.append(f"the smallest eps1 reached: {math.degrees(self.best[0]):.4g} "
                                 f"deg (corner {self.best[2]}, kx1 "
                                 f"{np.round(self.best[1]['kx1'], 3).tolist()})")
        for name, why in self.diverged.items():
            self.problems.append(f"corner {name}: the closed loop diverged with the last "
                                 f"gains tried ({why})")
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
        velocity = getattr(self.scenario.sensor, "velocity", "measured")
        if not isinstance(self.scenario.observer, TDEObserverSpec) or velocity == "difference":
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
            gain = noise_gain(self.gains_scenario(), np.asarray(
                self.qd.at(self.scenario.duration)[0], dtype=float))
            sensor = self.scenario.sensor.build(self.robot, self.scenario.seed)
            if isinstance(sensor, JointSensor):
                predicted = gain.for_sensor(sensor).tolist()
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
            torque_noise=None if self.torque_noise is None else [
                float(x) if math.isfinite(x) else None for x in self.torque_noise],
            best_reached=None if self.best is None else self.best[0],
            best_gains=None if self.best is None else self.best[1],
            best_corner=None if self.best is None else self.best[2], extra=self.extra)


def _finite_or_none(d: dict[str, Any]) -> dict[str, Any]:
    """JSON has no infinity: an eta with no invariant interval (inf) is written as null."""
    return {k: _finite_or_none(v) if isinstance(v, dict)
            else None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in d.items()}


def _delay(sensor: object) -> int:
    """The sensor's delay [samples], which the sampled-loop analysis models up to MAX_DELAY."""
    delay = int(getattr(sensor, "delay_samples", 0))
    if delay > MAX_DELAY:
        raise ParameterError("sensor.delay_samples", delay, f"at most {MAX_DELAY} samples of "
                             "delay (the sampled-loop analysis models no more)")
    return delay

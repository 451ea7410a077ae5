"""The paper's two-phase design, automated, with the checks a sampled loop needs.

*Performance design* is the choice of surfaces (:mod:`ivsrc.surface`): it fixes
the predicted trajectory. *Robustness design* (this module) chooses per-joint
``kx1, kx2, delta`` so that the arm stays within ``eps1`` of that trajectory
over an uncertainty set, and reports what Theorems 1 and 2 can certify.

:func:`design` works in rounds (the paper's procedure, Sec. 2.3, made
executable):

1. Theorem 1 per joint (``K``, optimal ``kappa``, tight bound).
2. The observer condition over sampled configurations and every corner of
   the uncertainty set (:func:`observer_check`). If it fails, no gain helps.
3. The sampled-loop cap on the slope ``kx1 + kx2/delta``:
   ``0.9 (4/rho_max - 2) / h`` (:func:`ivsrc.theorems.sampled_loop_limit`).
4. Simulate every corner with the current gains. A joint that misses
   ``eps1`` gets its linear gain ``kx1`` doubled, up to the cap; at the cap
   its boundary layer ``delta`` is doubled, which halves the switching
   term's share ``kx2/delta`` of the slope and frees room for ``kx1``.
5. Stop when every corner meets ``eps1`` on every joint (the design), or
   when a joint still misses with ``kx2/delta`` under 5 % of the cap (no
   design: the report says which joint, by how much, and what would help).
6. With the final gains, estimate ``N`` from the corners' surface signals
   (Eq. 35) and evaluate Theorem 2; the theorems *certify* ``eps1`` on a
   joint when (``K/kappa`` or the tight factor) x ``eta`` <= ``eps1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin
import scipy.linalg

from . import _validate
from .controller import IVSRC
from .errors import ParameterError
from .parameters import ParameterSet, UncertaintySet, build_model
from .result import SimulationResult
from .robot import Robot
from .simulate import Plant, simulate
from .surface import IntegralSlidingSurface, per_joint_surfaces
from .theorems import Theorem1, Theorem2, sampled_loop_limit, theorem1, theorem2

__all__ = [
    "ObserverCheck",
    "SampledLoopCheck",
    "JointDesign",
    "DesignReport",
    "observer_check",
    "sampled_loop_check",
    "estimate_disturbance_bound",
    "design",
]

#: Fraction of the sampled-loop limit the design may use.
SAFETY = 0.9


@dataclass(frozen=True)
class ObserverCheck:
    """The time-delay observer's condition over configurations and corners.

    Attributes:
        weighted_ok: All generalized eigenvalues ``rho`` of ``(J_N, J)`` lie
            in (0, 2), i.e. ``||I - J^-1/2 J_N J^-1/2|| < 1``.
        weighted_margin: ``1 - max |1 - rho|`` (> 0 passes).
        rho_min: Smallest ``rho`` seen.
        rho_max: Largest ``rho`` seen.
        weighted_worst_q: Joint coordinates of the worst case [rad].
        weighted_worst_corner: Corner of the worst case.
        euclidean_ok: ``||I - J^-1 J_N||_2 < 1`` everywhere (sufficient only).
        euclidean_norm: Its largest value.
        euclidean_worst_q: Where it occurs [rad].
        euclidean_worst_corner: Corner where it occurs.
        configurations: Number of configurations evaluated (per corner).
    """

    weighted_ok: bool
    weighted_margin: float
    rho_min: float
    rho_max: float
    weighted_worst_q: list[float]
    weighted_worst_corner: str
    euclidean_ok: bool
    euclidean_norm: float
    euclidean_worst_q: list[float]
    euclidean_worst_corner: str
    configurations: int


def _mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    m = pin.crba(model, data, q)
    return np.triu(m) + np.triu(m, 1).T


def _configurations(robot: Robot, samples: int, seed: int,
                    extra: Sequence[_validate.ArrayLike]) -> list[np.ndarray]:
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
        raise ParameterError("samples", samples, "an integer >= 0")
    lo = np.where(np.isfinite(robot.lower_limits), robot.lower_limits, -math.pi)
    hi = np.where(np.isfinite(robot.upper_limits), robot.upper_limits, math.pi)
    rng = np.random.default_rng(seed)
    qs = [robot.reference_angles] + [_validate.vector("configurations", c, robot.nv, unit="rad")
                                     for c in extra]
    return qs + list(rng.uniform(lo, hi, size=(samples, robot.nv)))


def _inertia_pairs(robot: Robot, box: UncertaintySet, nominal: ParameterSet | None,
                   qs: list[np.ndarray]) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """``(corner, q, J_N(q), J(q))`` for every corner and configuration."""
    nom = build_model(robot, nominal)
    nom_data = nom.createData()
    jn = [_mass_matrix(nom, nom_data, robot.configuration(q)) for q in qs]
    out = []
    for label, params in box.corners():
        true = build_model(robot, params)
        data = true.createData()
        for q, j_n in zip(qs, jn, strict=True):
            out.append((label, q, j_n, _mass_matrix(true, data, robot.configuration(q))))
    return out


def observer_check(robot: Robot, uncertainty: UncertaintySet | None = None, *,
                   nominal: ParameterSet | None = None, samples: int = 200, seed: int = 0,
                   configurations: Sequence[_validate.ArrayLike] = ()) -> ObserverCheck:
    """Evaluate the observer condition over the robot's workspace and the uncertainty set.

    Args:
        robot: The robot.
        uncertainty: The true parameters' box (default: the nominal only).
        nominal: The controller's parameters (default: the URDF's).
        samples: Random configurations, uniform within the joint limits
            (``[-pi, pi]`` where a joint has none), besides the reference.
        seed: Seed of those samples.
        configurations: Extra joint coordinates to include [rad] (e.g. the
            motion's start and target).
    """
    qs = _configurations(robot, samples, seed, configurations)
    return _observer_check(_inertia_pairs(robot, uncertainty or UncertaintySet(), nominal, qs),
                           len(qs))


def _observer_check(pairs: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]],
                    count: int) -> ObserverCheck:
    worst_w: tuple[float, Any, str] = (-math.inf, None, "")
    worst_e: tuple[float, Any, str] = (-math.inf, None, "")
    rho_min, rho_max = math.inf, -math.inf
    for label, q, j_n, j in pairs:
        rho = scipy.linalg.eigh(j_n, j, eigvals_only=True)
        rho_min, rho_max = min(rho_min, rho[0]), max(rho_max, rho[-1])
        dev = float(np.max(np.abs(1.0 - rho)))
        if dev > worst_w[0]:
            worst_w = (dev, q, label)
        norm = float(np.linalg.norm(np.eye(len(q)) - np.linalg.solve(j, j_n), 2))
        if norm > worst_e[0]:
            worst_e = (norm, q, label)
    return ObserverCheck(
        weighted_ok=bool(worst_w[0] < 1.0), weighted_margin=1.0 - worst_w[0],
        rho_min=float(rho_min), rho_max=float(rho_max),
        weighted_worst_q=np.asarray(worst_w[1]).tolist(), weighted_worst_corner=worst_w[2],
        euclidean_ok=bool(worst_e[0] < 1.0), euclidean_norm=worst_e[0],
        euclidean_worst_q=np.asarray(worst_e[1]).tolist(), euclidean_worst_corner=worst_e[2],
        configurations=count)


@dataclass(frozen=True)
class SampledLoopCheck:
    """The switching term's discrete stability near ``s = 0``.

    Attributes:
        slope_h: ``h (kx1 + kx2/delta)`` per joint.
        limit: ``4/rho_max - 2``: the largest stable ``slope_h`` when every
            joint has the same slope (the loop then decouples along the
            generalized eigenvectors of ``(J_N, J)``).
        radius: Largest spectral radius of the linearized sampled loop
            (``None`` without a robot): the exact test for unequal slopes,
            where inertia coupling can destabilize what each joint alone
            would not.
        ok: ``radius < 1`` where evaluated, else ``max(slope_h) < limit``.
        margin: ``1 - radius``, else ``1 - max(slope_h)/limit``.
        worst_q: Configuration of the largest radius [rad] (or None).
        worst_corner: Its corner (or None).
    """

    slope_h: list[float]
    limit: float
    radius: float | None
    ok: bool
    margin: float
    worst_q: list[float] | None = None
    worst_corner: str | None = None


def _loop_matrix(p: np.ndarray, slope: np.ndarray, h: float) -> np.ndarray:
    # State (s[k], u[k-1]) with u = qdd_eq - a and a[k] = (I - P) a[k-1] + P v[k]:
    #   s[k+1] = (I - h P Ks) s[k] + h (I - P) u[k-1],  u[k] = -P Ks s[k] + (I - P) u[k-1].
    n = p.shape[0]
    eye = np.eye(n)
    pk = p * slope  # P @ diag(slope)
    return np.block([[eye - h * pk, h * (eye - p)], [-pk, eye - p]])


def sampled_loop_check(kx1: _validate.ArrayLike, kx2: _validate.ArrayLike,
                       delta: _validate.ArrayLike, h: float, rho_max: float = 1.0,
                       pairs: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]] | None = None
                       ) -> SampledLoopCheck:
    """Check the sampled loop's stability near ``s = 0`` (see :mod:`ivsrc.theorems`).

    Without ``pairs``: the scalar condition ``h (kx1 + kx2/delta) < 4/rho_max - 2``.
    With ``pairs`` (corner, q, J_N, J): the spectral radius of the linearized
    sampled loop at each, which is exact for any per-joint slopes.
    """
    h = _validate.scalar("h", h, unit="s", low=0.0)
    slope = np.asarray(kx1, dtype=float) + np.asarray(kx2, dtype=float) / np.asarray(
        delta, dtype=float)
    limit = sampled_loop_limit(rho_max)
    if pairs is None:
        ok = limit > 0 and h * slope.max() < limit
        margin = 1.0 - h * slope.max() / limit if limit > 0 else -math.inf
        return SampledLoopCheck(slope_h=(h * slope).tolist(), limit=limit, radius=None,
                                ok=bool(ok), margin=margin)
    worst: tuple[float, Any, str] = (-math.inf, None, "")
    for label, q, j_n, j in pairs:
        r = float(np.max(np.abs(np.linalg.eigvals(_loop_matrix(np.linalg.solve(j, j_n),
                                                                 slope, h)))))
        if r > worst[0]:
            worst = (r, q, label)
    return SampledLoopCheck(slope_h=(h * slope).tolist(), limit=limit, radius=worst[0],
                            ok=bool(worst[0] < 1.0), margin=1.0 - worst[0],
                            worst_q=np.asarray(worst[1]).tolist(), worst_corner=worst[2])


def estimate_disturbance_bound(result: SimulationResult, kx1: _validate.ArrayLike,
                               kx2: _validate.ArrayLike, delta: _validate.ArrayLike
                               ) -> np.ndarray:
    """``N`` per joint: max over samples of ``|n1| = |ds/dt + kx1 s + kx2 sigma|`` (Eq. 35).

    ``ds/dt`` is the forward difference of the sampled surface, so that
    ``s[k+1] = s[k] + h (n1[k] - kx1 s[k] - kx2 sigma[k])`` holds exactly:
    ``n1`` is the disturbance the sampled loop actually had to reject.
    """
    s = result.s
    if not np.all(np.isfinite(s)):
        raise ParameterError("result", "a run without a sliding surface",
                             "a SimulationResult of a controller with a surface")
    h = float(result.t[1] - result.t[0])
    k1, k2, d = (np.asarray(x, dtype=float) for x in (kx1, kx2, delta))
    sk = s[:-1]
    n1 = np.diff(s, axis=0) / h + k1 * sk + k2 * sk / (np.abs(sk) + d)
    return np.max(np.abs(n1), axis=0)


@dataclass(frozen=True)
class JointDesign:
    """One joint's gains and what the theorems say about them.

    Attributes:
        name: Joint name.
        kx1: Linear switching gain [1/s].
        kx2: Continuous switching gain [rad/s^2].
        delta: Boundary layer [rad/s].
        theorem1: Theorem 1's constants for the joint's surface.
        n_bound: Estimated ``N`` [rad/s^2] (max over corners).
        theorem2: Theorem 2 at these gains and ``N``.
        certified_eps1: ``factor x eta`` [rad], with the design's bound.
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
            joints.append(d)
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
        }


def design(robot: Robot, q0: _validate.ArrayLike, target: _validate.ArrayLike, *,
           surfaces: IntegralSlidingSurface | Sequence[IntegralSlidingSurface],
           eps1: float, h: float = 0.002, uncertainty: UncertaintySet | None = None,
           nominal: ParameterSet | None = None, bound: Literal["paper", "tight"] = "paper",
           kx1: _validate.ArrayLike = 20.0, kx2: _validate.ArrayLike = 10.0,
           delta: _validate.ArrayLike = 0.05, duration: float = 3.0, substeps: int = 1,
           max_rounds: int = 30, samples: int = 200, seed: int = 0,
           progress: Callable[[int, str], None] | None = None) -> DesignReport:
    """Robustness design: per-joint gains that keep ``|q - q_s*| <= eps1`` over the box.

    Args:
        robot: The robot.
        q0: Start [rad], one per joint.
        target: Reference ``qd`` [rad].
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
        progress: Called as ``progress(round, message)``.

    Returns:
        A :class:`DesignReport`; ``report.ok`` says whether there is a design.
    """
    n = robot.nv
    eps1 = _validate.scalar("eps1", eps1, unit="rad", low=0.0)
    h = _validate.scalar("h", h, unit="s", low=0.0)
    if bound not in ("paper", "tight"):
        raise ParameterError("bound", bound, "'paper' or 'tight'")
    q0a = _validate.vector("q0", q0, n, unit="rad")
    qd = _validate.vector("target", target, n, unit="rad")
    surfaces = per_joint_surfaces(surfaces, n)
    k1 = _validate.vector("kx1", kx1, n, unit="1/s", broadcast=True, low=0.0)
    k2 = _validate.vector("kx2", kx2, n, unit="rad/s^2", broadcast=True, low=0.0)
    dl = _validate.vector("delta", delta, n, unit="rad/s", broadcast=True, low=0.0)
    box = uncertainty or UncertaintySet()
    corners = box.corners()
    labels = tuple(label for label, _ in corners)
    say = progress or (lambda _r, _m: None)

    th1 = [theorem1(s) for s in surfaces]
    factor = np.array([t.eps1_over_gamma if bound == "paper" else t.tight_eps1_over_gamma
                       for t in th1])
    qs = _configurations(robot, samples, seed, [q0a, qd])
    pairs = _inertia_pairs(robot, box, nominal, qs)
    obs = _observer_check(pairs, len(qs))
    limit = sampled_loop_limit(obs.rho_max) if obs.rho_max > 0 else -1.0
    # Six significant digits keep the reported gains readable (520, not 519.9999999999966).
    cap = float(f"{SAFETY * limit / h:.6g}")
    problems: list[str] = []
    choices: list[str] = []
    names = robot.joint_names

    def report(ok: bool, joints: tuple[JointDesign, ...], devs: dict[str, list[float]],
               start: dict[str, list[float]], rounds: int) -> DesignReport:
        loop = sampled_loop_check(k1, k2, dl, h, max(obs.rho_max, 1e-9), pairs)
        return DesignReport(
            ok=ok and loop.ok, joint_names=names, joints=joints if loop.ok else (), eps1=eps1,
            h=h, bound=bound, observer=obs, sampled_loop=loop, corners=labels, deviations=devs,
            start_deviations=start, rounds=rounds, problems=tuple(problems),
            choices=tuple(choices),
            last_tried={"kx1": k1.tolist(), "kx2": k2.tolist(), "delta": dl.tolist()})

    if not obs.weighted_ok or cap <= 0:
        bad = obs.rho_max if obs.rho_max >= 2 else obs.rho_min
        problems.append(
            f"observer condition fails: generalized eigenvalue {bad:.3g} of (J_N, J) is "
            f"outside (0, 2) at q = {np.round(np.rad2deg(obs.weighted_worst_q), 1).tolist()} "
            f"deg, {obs.weighted_worst_corner}; no gain can fix this: use a nominal model "
            "closer to the true one (e.g. include an expected payload in the nominal parameters)")
        return report(False, (), {}, {}, 0)

    # Every joint gets the same slope kx1 + kx2/delta: the sampled loop then
    # decouples along the generalized eigenvectors of (J_N, J) and the scalar
    # limit is exact; unequal slopes can be destabilized by inertia coupling.
    slope = float(np.max(k1 + k2 / dl))
    for i in range(n):
        if k2[i] / dl[i] >= 0.5 * cap:
            new = 0.25 * cap * dl[i]
            choices.append(f"{names[i]}: kx2 lowered from {k2[i]:g} to {new:g} so that "
                           f"kx2/delta fits half the sampled-loop cap {cap:.4g} 1/s")
            k2[i] = new
    slope = min(slope, cap)
    k1[:] = slope - k2 / dl
    if np.any(k1 <= 0):
        k1[:] = np.maximum(k1, 0.05 * slope)
        slope = float(np.max(k1 + k2 / dl))
        k1[:] = slope - k2 / dl

    start: dict[str, list[float]] = {}
    runs: dict[str, SimulationResult] = {}
    rounds = 0
    while True:
        rounds += 1
        runs = {}
        for label, params in corners:
            ctrl = IVSRC(robot, qd, surfaces=surfaces, kx1=k1, kx2=k2, delta=dl, h=h,
                         nominal=nominal)
            runs[label] = simulate(Plant(robot, params), ctrl, q0a, duration, substeps=substeps)
        devs = {label: r.max_deviation.tolist() for label, r in runs.items()}
        if rounds == 1:
            start = devs
        worst = np.max(np.array(list(devs.values())), axis=0)
        failing = np.flatnonzero(worst > eps1)
        say(rounds, f"kx1 {np.round(k1, 3).tolist()} kx2 {np.round(k2, 3).tolist()} delta "
                    f"{np.round(dl, 4).tolist()}: worst |q - q_s*| "
                    f"{np.round(np.rad2deg(worst), 4).tolist()} deg")
        if failing.size == 0:
            break
        stuck: list[int] = []
        if slope < cap * (1 - 1e-9):
            slope = min(1.5 * slope, cap)
        else:
            for i in failing.tolist():
                if k2[i] / dl[i] > 0.05 * cap:
                    dl[i] *= 2.0
                else:
                    stuck.append(i)
        k1[:] = slope - k2 / dl
        if stuck or rounds >= max_rounds:
            for i in (stuck or failing.tolist()):
                problems.append(
                    f"{names[i]}: max |q - q_s*| = {math.degrees(worst[i]):.4g} deg > eps1 = "
                    f"{math.degrees(eps1):.4g} deg at the sampled-loop cap "
                    f"(h (kx1 + kx2/delta) = {h * slope:.3g}, {SAFETY:g} of the limit "
                    f"{limit:.3g} = 4/rho_max - 2 with rho_max = {obs.rho_max:.3g}); a smaller "
                    f"h raises the cap as 1/h, a nominal model closer to the truth raises the "
                    "limit, slower surface poles lower the disturbance")
            if not stuck:
                problems.append(f"gave up after {rounds} rounds (max_rounds)")
            return report(False, (), devs, start, rounds)

    n_est = np.max([estimate_disturbance_bound(r, k1, k2, dl) for r in runs.values()], axis=0)
    worst_corner = [max(devs, key=lambda lab, i=i: devs[lab][i])  # type: ignore[misc]
                    for i in range(n)]
    joints = []
    for i in range(n):
        t2 = theorem2(k1[i], k2[i], dl[i], n_est[i])
        cert = float(factor[i] * t2.eta)
        joints.append(JointDesign(
            name=names[i], kx1=float(k1[i]), kx2=float(k2[i]), delta=float(dl[i]),
            theorem1=th1[i], n_bound=float(n_est[i]), theorem2=t2, certified_eps1=cert,
            certified=bool(cert <= eps1 and t2.condition_39),
            max_deviation=float(worst[i]), worst_corner=worst_corner[i]))
    return report(True, tuple(joints), devs, start, rounds)

"""The checks a sampled IVSRC loop needs beyond the theorems.

- :func:`observer_check`: the time-delay observer's condition on the
  generalized eigenvalues ``rho`` of ``(J_N, J)`` over configurations and the
  corners of an uncertainty box.
- :func:`sampled_loop_check`: stability of the sampled loop near ``s = 0``
  (the one-joint boundaries of :mod:`ivsrc.analysis.sampled_loop`, or the
  spectral radius of the linearized arm loop).
- :func:`estimate_disturbance_bound`: ``N`` of Eq. (35) from a run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .. import _validate
from .._linalg import generalized_eigvalsh
from ..control.surface import IntegralSlidingSurface
from ..errors import ParameterError, PartError
from ..model.parameters import ParameterSet, UncertaintySet, build_model
from ..model.robot import Robot
from ..sim.result import SimulationResult
from .sampled_loop import boundary_over, flip_amplitude, loop_matrix, spectral_radius

__all__ = [
    "InertiaPair",
    "ObserverCheck",
    "SampledLoopCheck",
    "sample_configurations",
    "inertia_pairs",
    "observer_check",
    "observer_check_pairs",
    "sampled_loop_check",
    "estimate_disturbance_bound",
]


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


#: A spectral radius at most this far above 1 is a marginal joint's pole at ``z = 1``
#: (its round-off), not an unstable one.
MARGINAL_TOLERANCE = 1e-9
#: Most random configurations a check may draw (each is a CRBA per corner of the box).
MAX_CONFIGURATIONS = 100_000
#: ``(corner label, theta, J_N(theta), J(theta))``: one inertia pair of the checks.
InertiaPair = tuple[str, np.ndarray, np.ndarray, np.ndarray]


def sample_configurations(robot: Robot, samples: int, seed: int,
                   extra: Sequence[_validate.ArrayLike]) -> list[np.ndarray]:
    """The reference, ``extra`` and ``samples`` seeded uniform draws inside the joint limits.

    Joint coordinates [rad]; ``[-pi, pi]`` where a joint has no limit.
    """
    samples = _validate.integer("samples", samples, low=0, high=MAX_CONFIGURATIONS)
    lo = np.where(np.isfinite(robot.lower_limits), robot.lower_limits, -math.pi)
    hi = np.where(np.isfinite(robot.upper_limits), robot.upper_limits, math.pi)
    rng = np.random.default_rng(seed)
    qs = [robot.theta_ref] + [_validate.vector("configurations", c, robot.nv, unit="rad")
                              for c in extra]
    return qs + list(rng.uniform(lo, hi, size=(samples, robot.nv)))


def inertia_pairs(robot: Robot, box: UncertaintySet | Sequence[tuple[str, ParameterSet]],
                  nominal: ParameterSet | None, qs: list[np.ndarray]) -> list[InertiaPair]:
    """``(corner, theta, J_N(theta), J(theta))`` for every corner and configuration.

    ``box`` is an :class:`.UncertaintySet` (its corners) or labelled parameter sets.
    """
    nom = build_model(robot, nominal)
    nom_data = nom.createData()
    jn = [pin.crba(nom, nom_data, robot.configuration(q)).copy() for q in qs]
    out = []
    for label, params in (box.corners() if isinstance(box, UncertaintySet) else box):
        true = build_model(robot, params)
        data = true.createData()
        for q, j_n in zip(qs, jn, strict=True):
            out.append((label, q, j_n, pin.crba(true, data, robot.configuration(q)).copy()))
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
    qs = sample_configurations(robot, samples, seed, configurations)
    return observer_check_pairs(inertia_pairs(robot, uncertainty or UncertaintySet(), nominal,
                                              qs), len(qs))


def observer_check_pairs(pairs: list[InertiaPair], count: int) -> ObserverCheck:
    """:func:`observer_check` on given inertia pairs (``count`` configurations per corner)."""
    worst_w: tuple[float, Any, str] = (-math.inf, None, "")
    worst_e: tuple[float, Any, str] = (-math.inf, None, "")
    rho_min, rho_max = math.inf, -math.inf
    for label, q, j_n, j in pairs:
        rho = generalized_eigvalsh(j_n, j)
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
    """The sampled loop's stability near ``s = 0`` (:mod:`ivsrc.analysis.sampled_loop`).

    Attributes:
        slope_h: ``h (kx1 + kx2/delta)`` per joint.
        limit: Per joint, the largest stable ``slope_h`` of its one-joint loop
            over the ratios ``rho`` in ``[rho_min, rho_max]`` (exact for equal
            surfaces and slopes, where the arm decouples along the generalized
            eigenvectors of ``(J_N, J)``).
        kind: Per joint, how that loop loses stability (``"flip"``, ``"complex"``, ...).
        radius: Largest spectral radius of the linearized arm loop over the
            given inertia pairs (``None`` without them): exact for any surfaces
            and slopes, inertia coupling included.
        ok: ``radius < 1`` where evaluated, else ``slope_h < limit`` on every joint;
            False where a joint has no switching slope (``marginal``).
        margin: ``1 - radius``, else ``1 - max(slope_h / limit)``; None where a
            joint has no stable slope at all (``limit`` 0).
        limit_cycle: Per joint, the predicted amplitude [rad/s] of the period-2
            cycle of ``s`` where the flip boundary is passed (else None).
        delay: Computation delay modelled [samples].
        rho_min: Smallest inertia ratio considered.
        rho_max: Largest.
        worst_q: Configuration of the largest radius [rad] (or None).
        worst_corner: Its corner (or None).
        marginal: Joints with ``kx1 = kx2 = 0``: nothing drives their ``s`` back to 0
            (a pole at ``z = 1``; time-delay control on the integral surface), so
            ``s`` keeps what the observer's lag leaves and Theorem 2 bounds nothing.
    """

    slope_h: list[float]
    limit: list[float]
    kind: list[str]
    radius: float | None
    ok: bool
    margin: float | None
    limit_cycle: list[float | None]
    delay: int = 0
    rho_min: float = 1.0
    rho_max: float = 1.0
    worst_q: list[float] | None = None
    worst_corner: str | None = None
    marginal: tuple[int, ...] = ()

    @property
    def only_marginal(self) -> bool:
        """Whether the loop fails only by its marginal joints (no other joint unstable)."""
        if not self.marginal:
            return False
        if self.radius is not None:
            return self.radius <= 1.0 + MARGINAL_TOLERANCE
        return all(x < y for i, (x, y) in enumerate(zip(self.slope_h, self.limit, strict=True))
                   if i not in self.marginal)

    def describe(self) -> str:
        """One line: pass or fail, the slopes against the limits, what happens past them."""
        slopes = ", ".join(f"{x:.3g}" for x in self.slope_h)
        limits = ", ".join(f"{x:.3g}" for x in self.limit)
        status = "pass" if self.ok else "MARGINAL" if self.only_marginal else "FAIL"
        line = (f"sampled loop: {status}, h (kx1 + kx2/delta) = "
                f"{slopes} against the limit {limits} (Kp included, rho in "
                f"[{self.rho_min:.3g}, {self.rho_max:.3g}], delay {self.delay})")
        if self.radius is not None:
            line += f", spectral radius {self.radius:.3g}"
        cycles = [x for x in self.limit_cycle if x is not None]
        if cycles:
            line += (f"; past the flip boundary s settles into a period-2 oscillation of "
                     f"about {max(cycles):.3g} rad/s")
        return line


def sampled_loop_check(surfaces: Sequence[IntegralSlidingSurface], kx1: _validate.ArrayLike,
                       kx2: _validate.ArrayLike, delta: _validate.ArrayLike, h: float, *,
                       rho: float | tuple[float, float] = 1.0, delay: int = 0,
                       pairs: list[InertiaPair] | None = None) -> SampledLoopCheck:
    """Check the sampled loop's stability near ``s = 0``.

    Args:
        surfaces: One surface per joint (their ``Kp, KI`` enter the loop).
        kx1: Linear switching gains [1/s], per joint.
        kx2: Continuous switching gains [rad/s^2], per joint.
        delta: Boundary layers [rad/s], per joint.
        h: Sample time [s].
        rho: The inertia ratio ``J_N/J`` (1: an exact nominal), or its range
            ``(rho_min, rho_max)`` (e.g. an :class:`ObserverCheck`'s).
        delay: Computation (or measurement) delay [samples].
        pairs: Inertia pairs (corner, q, J_N, J); with them, the spectral radius
            of the linearized arm loop at each, exact for any per-joint slopes.
    """
    h = _validate.scalar("h", h, unit="s", low=0.0)
    if not isinstance(surfaces, (list, tuple)) or not surfaces or not all(
            isinstance(x, IntegralSlidingSurface) for x in surfaces):
        raise PartError("surfaces", surfaces, "a list of IntegralSlidingSurface, one per joint")
    n = len(surfaces)
    k1, k2, dl = (_validate.vector(name, x, n, broadcast=True, low=0.0, low_open=name == "delta")
                  for name, x in (("kx1", kx1), ("kx2", kx2), ("delta", delta)))
    lo, hi = ((float(np.asarray(rho)), float(np.asarray(rho))) if np.ndim(rho) == 0
              else _validate.vector("rho", rho, 2, low=0.0))
    lo, hi = (_validate.scalar("rho", x, low=0.0) for x in (lo, hi))
    slope = k1 + k2 / dl
    bounds = [boundary_over(lo, hi, h, srf.kp, srf.ki, delay) for srf in surfaces]
    limit = [b.slope_h_max for b in bounds]
    ratio = max(h * float(x) / y if y > 0 else math.inf for x, y in zip(slope, limit,
                                                                        strict=True))
    cycles: list[float | None] = [
        flip_amplitude(k1[i], k2[i], dl[i], hi, h, surfaces[i].kp)
        if delay == 0 and h * slope[i] >= limit[i] and bounds[i].kind == "flip" else None
        for i in range(n)]
    marginal = tuple(int(i) for i in np.flatnonzero(slope == 0.0))
    common = {"slope_h": (h * slope).tolist(), "limit": limit,
              "kind": [b.kind for b in bounds], "limit_cycle": cycles, "delay": delay,
              "rho_min": float(lo), "rho_max": float(hi), "marginal": marginal}
    if pairs is None:
        return SampledLoopCheck(radius=None, ok=bool(ratio < 1.0) and not marginal,
                                margin=1.0 - ratio if math.isfinite(ratio) else None, **common)
    kp = [srf.kp for srf in surfaces]
    ki = [srf.ki for srf in surfaces]
    stack = np.stack([loop_matrix(np.linalg.solve(j, j_n), kp, ki, slope, h, delay)
                      for _, _, j_n, j in pairs])
    radii = spectral_radius(stack)
    worst = int(np.argmax(radii))
    r = float(radii[worst])
    return SampledLoopCheck(radius=r, ok=bool(r < 1.0) and not marginal, margin=1.0 - r,
                            worst_q=np.asarray(pairs[worst][1]).tolist(),
                            worst_corner=pairs[worst][0], **common)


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

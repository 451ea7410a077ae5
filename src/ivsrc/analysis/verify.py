"""A design verified over random draws of its box before it says "met".

A design meets ``eps1`` on the corners of its uncertainty box
(:func:`~ivsrc.analysis.design.design`); the worst arm need not sit on a
corner. :func:`verify` runs the designed scenario (the loop the user will run:
its sensor, friction, limits and observer) over a seeded Latin hypercube of
the box and counts the draws that kept the promise, every joint within
``eps1`` of the trajectory predicted before the motion.
:func:`design_verified` designs, verifies, and when a draw broke the promise
designs again with the worst draws as corners, until every corner and every
draw keep it or the rounds run out.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import _validate
from .._choices import VERIFY_DRAWS as VERIFY_DRAWS
from ..control.controller import IVSRCSpec
from ..errors import ParameterError
from ..model.parameters import ParameterSet, UncertaintySet
from ..model.robot import Robot
from ..scenario.scenario import Scenario
from .design import DesignReport, design
from .sweep import Dimension, SweepSpec, apply, sweep

__all__ = ["Verification", "verify", "design_verified", "box_dimensions", "has_width",
           "with_gains",
           "VERIFY_DRAWS", "VERIFY_ROUNDS"]

#: Designs :func:`design_verified` makes at most (each after a broken verification).
VERIFY_ROUNDS = 3
#: Broken draws added as corners after a verification (the worst first).
ADDED_CORNERS = 4


@dataclass(frozen=True)
class Verification:
    """The designed loop over random draws of the box.

    Attributes:
        draws: Draws run.
        kept: Draws that kept ``eps1`` on every joint (a failed draw did not).
        eps1: The accuracy [rad].
        worst_draw: The draw furthest over its bounds, ``eps1`` (or the torque-noise
            bound, as a share of each) (None: no draws).
        worst_params: Its point in the box.
        worst_deviation_deg: Its ``max |q - q_s*|`` per joint [deg].
        broken: The draws that broke the promise, by index, with their points.
        errors: Draws that failed (their message), by index.
        max_torque_noise: The torque-noise bound a draw was held to [N m] (None: none).
        worst_torque_noise: The worst draw's torque noise per joint [N m].
        largest_deviation_deg: Per joint, the largest ``max |q - q_s*|`` of any draw
            [deg] (the worst draw's need not be, under a torque-noise bound).
    """

    draws: int
    kept: int
    eps1: float
    worst_draw: int | None
    worst_params: dict[str, float]
    worst_deviation_deg: list[float]
    broken: list[tuple[int, dict[str, float], float]] = field(default_factory=list)
    errors: dict[int, str] = field(default_factory=dict)
    max_torque_noise: float | None = None
    worst_torque_noise: list[float] = field(default_factory=list)
    largest_deviation_deg: list[float] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether every draw kept the promise."""
        return self.kept == self.draws

    @property
    def share(self) -> float:
        """The share of the draws that kept it."""
        return self.kept / self.draws if self.draws else 1.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"draws": self.draws, "kept": self.kept, "share": self.share, "ok": self.ok,
                "eps1_deg": math.degrees(self.eps1), "worst_draw": self.worst_draw,
                "worst_params": self.worst_params,
                "worst_deviation_deg": self.worst_deviation_deg,
                "broken": [i for i, _, _ in self.broken], "errors": self.errors,
                "max_torque_noise": self.max_torque_noise,
                "worst_torque_noise": self.worst_torque_noise,
                "largest_deviation_deg": self.largest_deviation_deg}


def has_width(uncertainty: UncertaintySet, robot: Robot) -> bool:
    """Whether the box has anything to draw from (a range of masses, payload or friction)."""
    m_lo, m_hi = uncertainty.mass_error  # type: ignore[misc]
    p_lo, p_hi = uncertainty.payload  # type: ignore[misc]
    boxed = uncertainty.viscous is not None or uncertainty.coulomb is not None
    return bool(m_hi > m_lo or p_hi > p_lo or boxed or np.any(robot.model.damping)
                or np.any(robot.model.friction))


def box_dimensions(uncertainty: UncertaintySet, robot: Robot) -> tuple[Dimension, ...]:
    """The box as sweep dimensions: masses, payload, and friction from 0 to its top.

    Friction spans 0 to the box's (``viscous``/``coulomb``), else to the URDF's
    where it declares any, as the corners do
    (:meth:`~ivsrc.model.parameters.UncertaintySet.corners`).
    """
    m_lo, m_hi = uncertainty.mass_error  # type: ignore[misc]
    p_lo, p_hi = uncertainty.payload  # type: ignore[misc]
    dims = [Dimension("mass_error", m_lo, m_hi)] if m_hi > m_lo else []
    if p_hi > p_lo:
        dims.append(Dimension("payload", p_lo, p_hi))
    boxed = uncertainty.viscous is not None or uncertainty.coulomb is not None
    if boxed or np.any(robot.model.damping) or np.any(robot.model.friction):
        dims.append(Dimension("friction_scale", 0.0, 1.0))
    return tuple(dims)


def _base(scenario: Scenario, uncertainty: UncertaintySet) -> Scenario:
    """The scenario whose truth holds what no draw varies; the draws set the rest.

    That is a fixed mass error or payload, and the box's friction at its top.
    """
    m_lo, m_hi = uncertainty.mass_error  # type: ignore[misc]
    p_lo, p_hi = uncertainty.payload  # type: ignore[misc]
    truth = ParameterSet.from_errors(m_lo if m_lo == m_hi else 0.0,
                                     p_lo if p_lo == p_hi else 0.0, uncertainty.payload_frame,
                                     uncertainty.payload_offset, viscous=uncertainty.viscous,
                                     coulomb=uncertainty.coulomb)
    return replace(scenario, truth=truth)


def with_gains(scenario: Scenario, report: DesignReport) -> Scenario:
    """The scenario with a design's gains in its (IVSRC) controller."""
    spec = scenario.controller
    if not isinstance(spec, IVSRCSpec) or not report.ok:
        raise ParameterError("report", "no design" if not report.ok else type(spec).__name__,
                             "a design (report.ok) of an IVSRC scenario")
    return replace(scenario, controller=replace(spec, kx1=tuple(report.kx1 or ()),
                                                kx2=tuple(report.kx2 or ()),
                                                delta=tuple(report.delta or ())))


def verify(scenario: Scenario, uncertainty: UncertaintySet, *, eps1: float,
           draws: int = VERIFY_DRAWS, seed: int = 0, executor: Executor | None = None,
           progress: Callable[[int, int, str], None] | None = None,
           max_torque_noise: float | None = None) -> Verification:
    """The scenario over ``draws`` Latin-hypercube draws of the box: who kept ``eps1``.

    With ``max_torque_noise`` [N m] a draw keeps the promise only if its torque noise
    stays under it on every joint too.

    Args:
        scenario: The loop to verify (a design's gains in its controller).
        uncertainty: The box.
        eps1: The accuracy promised [rad], > 0.
        draws: Number of draws, >= 1.
        seed: Seed of the points (and of each draw's sensor noise, ``seed + i``).
        executor: Where the draws run (None: here; the sweep's executors).
        progress: Called as ``progress(done, draws, label)``.
        max_torque_noise: Largest torque noise a draw may have [N m] (None: any).

    Raises:
        ParameterError: a box without width (its corners are all there is).
    """
    if max_torque_noise is not None:
        max_torque_noise = _validate.scalar("max_torque_noise", max_torque_noise, unit="N m",
                                            low=0.0)
    robot = scenario.robot.load()
    dims = box_dimensions(uncertainty, robot)
    if not dims:
        raise ParameterError("uncertainty", "a box without width", "a box with a range of "
                             "masses, payload or friction to draw from")
    spec = SweepSpec(_base(scenario, uncertainty), dims, draws=draws, method="lhs", seed=seed,
                     eps1=eps1, payload_frame=uncertainty.payload_frame)
    result = sweep(spec, executor=executor, progress=progress)
    scale = math.degrees(eps1)
    kept, broken, errors = 0, [], {}
    worst: tuple[float, int | None, dict[str, float], list[float], list[float]] = (
        -math.inf, None, {}, [], [])
    for rec in result.records:
        if rec["error"]:
            errors[rec["draw"]] = rec["error"]
            broken.append((rec["draw"], rec["params"], math.inf))
            continue
        over = max(rec["max_deviation_deg"]) / scale
        if max_torque_noise is not None:
            over = max(over, max(rec["torque_noise"]) / max_torque_noise)
        if over <= 1.0:
            kept += 1
        else:
            broken.append((rec["draw"], rec["params"], over))
        if over > worst[0]:
            worst = (over, rec["draw"], rec["params"], rec["max_deviation_deg"],
                     rec["torque_noise"])
    broken.sort(key=lambda b: -b[2])
    ran = [rec["max_deviation_deg"] for rec in result.records if not rec["error"]]
    largest = np.max(ran, axis=0).tolist() if ran else []
    return Verification(len(result.records), kept, eps1, worst[1], dict(worst[2]),
                        list(worst[3]), broken, errors, max_torque_noise, list(worst[4]),
                        largest)


def design_verified(scenario: Scenario, uncertainty: UncertaintySet, *, eps1: float,
                    draws: int = VERIFY_DRAWS, seed: int = 0, rounds: int = VERIFY_ROUNDS,
                    executor: Executor | None = None,
                    progress: Callable[[int, int, str], None] | None = None,
                    max_torque_noise: float | None = None, first: DesignReport | None = None,
                    **options: Any) -> tuple[DesignReport, Verification | None]:
    """Design on the corners, verify over draws; on a broken draw, design again with it.

    Each verification's worst broken draws (up to ``ADDED_CORNERS``) join the
    corners of the next design, which starts from the last gains; at most
    ``rounds`` designs.

    ``first``, a design of ``scenario`` already made, is the first round's.

    Returns:
        The last design and its verification (None when it found no gains).
    """
    extra: list[tuple[str, ParameterSet]] = []
    base = _base(scenario, uncertainty)
    start = scenario
    for r in range(rounds):
        report = first if r == 0 and first is not None else design(
            start, eps1=eps1, uncertainty=uncertainty, executor=executor, progress=progress,
            extra_corners=tuple(extra), **options)
        if not report.ok:
            return report, None
        start = with_gains(scenario, report)
        checked = verify(start, uncertainty, eps1=eps1, draws=draws, seed=seed,
                         executor=executor, progress=progress,
                         max_torque_noise=max_torque_noise)
        if checked.ok or r == rounds - 1:
            return report, checked
        for index, params, _ in checked.broken[:ADDED_CORNERS]:
            arm = base
            for name, value in params.items():
                arm = apply(arm, name, value, uncertainty.payload_frame)
            extra.append((f"draw {index}", arm.truth))  # type: ignore[arg-type]
    raise AssertionError("unreachable: the last round returns")

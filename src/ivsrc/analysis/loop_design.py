"""Design for the loop the user will run: the observer chosen, the best reached, what binds.

:func:`design_for_loop` is what ``ivsrc design`` runs with a robot. On top of
:func:`~ivsrc.analysis.verify.design_verified` (gains for the corners, verified
over random draws):

- **The observer, for a noisy sensor.** When the scenario measures through an
  encoder, noise or a differenced velocity and uses the paper's observer, the
  design is made for the paper's observer and for the filtered one at
  :data:`BANDWIDTHS`, and the one chosen is: with ``max_torque_noise``, the
  fastest (highest bandwidth) that keeps eps1 and that bound on every corner;
  without, the one with the least torque noise among those that keep eps1.
- **The best reached.** When no candidate keeps eps1, the smallest eps1 any
  round reached (the worst corner's deviation at those gains) is reported,
  and what binds it: the worst corner at those gains run again with one part
  of the real loop made ideal at a time (the sensor, the drive's limits, the
  friction), each with the deviation it leaves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from typing import Any, cast

import numpy as np

from .. import _validate
from ..control.controller import IVSRCSpec
from ..control.filtered_observer import FilteredObserverSpec
from ..control.observer import TDEObserverSpec
from ..errors import DivergedError
from ..model.parameters import ParameterSet, UncertaintySet
from ..scenario.scenario import Scenario
from ..sim.actuator import IdealActuator
from ..sim.joint_sensor import JointSensorSpec
from ..sim.sensor import PerfectSensor
from .design import DesignReport
from .verify import VERIFY_DRAWS, Verification, design_verified, has_width, verify

__all__ = ["LoopDesign", "design_for_loop", "noisy", "binding", "BANDWIDTHS"]

#: Velocity-filter bandwidths of the filtered observer a noisy sensor's design tries [Hz].
BANDWIDTHS = (50.0, 20.0, 10.0, 5.0)


@dataclass(frozen=True)
class LoopDesign:
    """A design for the real loop.

    Attributes:
        scenario: The scenario designed for (its observer the one chosen).
        report: The chosen candidate's design.
        verification: Its verification over draws (None: not verified).
        candidates: Per observer tried: its name, whether it kept eps1 (corners and
            draws), its worst torque noise [N m] and the eps1 it reached [deg].
        chosen: Why this observer (empty with one candidate).
        best_reached_deg: The smallest eps1 any round reached on the corners [deg]
            (None: eps1 kept); ``verification`` is then that round's gains over the
            draws at that eps1.
        binding: What binds the best reached: ``{part made ideal: deviation [deg]}``.
        problem: Why gains that keep eps1 are no design (a torque noise over the
            bound); empty when there is none.
    """

    scenario: Scenario
    report: DesignReport
    verification: Verification | None
    candidates: list[dict[str, Any]] = field(default_factory=list)
    chosen: str = ""
    best_reached_deg: float | None = None
    binding: dict[str, float] = field(default_factory=dict)
    problem: str = ""

    @property
    def ok(self) -> bool:
        """Whether eps1 (and the torque-noise bound) was kept on every corner and draw."""
        return (self.report.ok and not self.problem
                and (self.verification is None or self.verification.ok))

    @property
    def smallest_kept_deg(self) -> float | None:
        """The smallest eps1 the best gains keep when none was designed [deg], else None.

        The largest deviation over the corners and the random draws.
        """
        if self.best_reached_deg is None:
            return None
        drawn = (max(self.verification.largest_deviation_deg, default=0.0)
                 if self.verification is not None else 0.0)
        return max(self.best_reached_deg, drawn)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the candidates, the choice, the best reached and what binds."""
        return {"candidates": self.candidates, "chosen": self.chosen,
                "best_reached_deg": self.best_reached_deg,
                "smallest_kept_deg": self.smallest_kept_deg, "binding": self.binding,
                "problem": self.problem}


def noisy(scenario: Scenario) -> bool:
    """Whether the scenario's sensor puts noise into the velocity the observer uses."""
    s = scenario.sensor
    return bool(isinstance(s, JointSensorSpec) and (
        s.counts is not None or np.any(np.asarray(s.noise_q) > 0)
        or np.any(np.asarray(s.noise_v) > 0) or s.velocity == "difference"))


def _candidates(scenario: Scenario) -> list[tuple[str, Scenario]]:
    if not (noisy(scenario) and isinstance(scenario.observer, TDEObserverSpec)):
        return [("", scenario)]
    return [("paper", scenario), *[(f"filtered {b:g} Hz", replace(
        scenario, observer=FilteredObserverSpec(b))) for b in BANDWIDTHS]]


def design_for_loop(scenario: Scenario, uncertainty: UncertaintySet, *, eps1: float,
                    draws: int = VERIFY_DRAWS, seed: int = 0,
                    max_torque_noise: float | None = None, executor: Executor | None = None,
                    progress: Callable[[int, int, str], None] | None = None,
                    **options: Any) -> LoopDesign:
    """Gains (and, for a noisy sensor, the observer) for the real loop; see the module.

    Args:
        scenario: The loop to design for.
        uncertainty: The box of true arms.
        eps1: The accuracy to keep [rad].
        draws: Draws of the verification (0: the corners only).
        seed: Seed of the draws.
        max_torque_noise: Largest torque noise a candidate may have [N m] (None: any).
        executor: Where the corners and the draws run.
        progress: Called as each corner and draw finishes.
        **options: Passed to :func:`~ivsrc.analysis.design.design` (``bound``, ``samples``).
    """
    from .design import design

    if max_torque_noise is not None:
        max_torque_noise = _validate.scalar("max_torque_noise", max_torque_noise, unit="N m",
                                            low=0.0)
    robot = scenario.robot.load()
    draws = draws if has_width(uncertainty, robot) else 0
    tried = []  # name, scenario, corners' design, its worst torque noise
    for name, candidate in _candidates(scenario):
        report = design(candidate, eps1=eps1, uncertainty=uncertainty, executor=executor,
                        progress=progress, **options)
        noise = max((x for x in (report.torque_noise or []) if x is not None),
                    default=math.inf)
        tried.append((name, candidate, report, noise))
    quiet = [c for c in tried if c[2].ok and (max_torque_noise is None
                                               or c[3] <= max_torque_noise)]
    if not quiet and max_torque_noise is not None and any(c[2].ok for c in tried):
        return _too_noisy(tried, max_torque_noise)
    # The order of preference: the fastest observer under a noise bound, else the quietest.
    order = quiet if max_torque_noise is not None else sorted(quiet, key=lambda c: c[3])
    verdicts: dict[str, tuple[DesignReport, Verification | None, bool]] = {}
    for name, candidate, report, _ in order:
        final, checked = (design_verified(
            candidate, uncertainty, eps1=eps1, draws=draws, seed=seed, executor=executor,
            progress=progress, max_torque_noise=max_torque_noise, first=report, **options)
            if draws else (report, None))
        verdicts[name] = (final, checked, final.ok and (checked is None or checked.ok))
        if verdicts[name][2]:
            return _done(tried, verdicts, name, max_torque_noise, uncertainty)
    best = _done(tried, verdicts, None, max_torque_noise, uncertainty)
    if not draws or best.report.best_gains is None or best.best_reached_deg is None \
            or not math.isfinite(best.best_reached_deg):
        return best
    # The smallest eps1 reached, verified over the draws with the gains that reached it.
    reached = math.radians(best.best_reached_deg)
    gains = best.report.best_gains
    at_best = replace(best.scenario, controller=replace(
        cast(IVSRCSpec, best.scenario.controller), kx1=tuple(gains["kx1"]),
        kx2=tuple(gains["kx2"]), delta=tuple(gains["delta"])))
    checked = verify(at_best, uncertainty, eps1=reached, draws=draws, seed=seed,
                     executor=executor, progress=progress, max_torque_noise=max_torque_noise)
    return replace(best, verification=checked)


def _done(tried: list[tuple[Any, ...]], verdicts: dict[str, Any], name: str | None,
          max_noise: float | None, uncertainty: UncertaintySet) -> LoopDesign:
    """The loop design of the candidate ``name`` (None: none kept eps1, the best reached)."""
    table = _table(tried, verdicts)
    if name is not None:
        candidate = next(c for c in tried if c[0] == name)[1]
        report, checked, _ = verdicts[name]
        why = "" if len(tried) == 1 else (
            f"{name}: the fastest observer that keeps eps1 with a torque noise under "
            f"{max_noise:g} N m" if max_noise is not None else
            f"{name}: the least torque noise of the observers that keep eps1")
        return LoopDesign(candidate, report, checked, table if len(tried) > 1 else [], why)
    n, candidate, report, _ = min(tried, key=lambda c: _reached(c[2]))
    if n in verdicts:
        report, checked, _ = verdicts[n]
    else:
        checked = None
    why = "" if len(tried) == 1 else f"{n}: none keeps eps1; the smallest it reached"
    return LoopDesign(candidate, report, checked, table if len(tried) > 1 else [], why,
                      _reached(report), binding(candidate, report, uncertainty))


def _too_noisy(tried: list[tuple[Any, ...]], max_noise: float) -> LoopDesign:
    """Gains keep eps1, but no observer keeps the torque noise under the bound: no design."""
    name, candidate, report, noise = min((c for c in tried if c[2].ok), key=lambda c: c[3])
    joint = int(np.argmax([-1.0 if x is None else x for x in report.torque_noise or [0.0]]))
    which = f"{name}, " if name else ""
    problem = (f"eps1 is kept on every corner, but the torque noise ({which}the quietest "
               f"that keeps it) is {noise:.4g} N m on {report.joint_names[joint]}, over "
               f"the bound of {max_noise:g} N m")
    table = _table(tried, {}) if len(tried) > 1 else []
    return LoopDesign(candidate, report, None, table, "", problem=problem)


def _table(tried: list[tuple[Any, ...]], verdicts: dict[str, Any]) -> list[dict[str, Any]]:
    """Per candidate: whether it kept eps1 on the corners, its noise, its verification."""
    return [{"observer": n or "as given", "keeps_eps1_on_corners": bool(r.ok),
             "torque_noise": _finite(x),
             "verified": None if n not in verdicts else bool(verdicts[n][2]),
             "eps1_reached_deg": _finite(_reached(r))} for n, _, r, x in tried]


def _reached(report: DesignReport) -> float:
    """The smallest eps1 a design's rounds reached [deg]: its best round's worst corner."""
    return math.degrees(report.best_reached) if report.best_reached is not None else math.inf


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def binding(scenario: Scenario, report: DesignReport, uncertainty: UncertaintySet
            ) -> dict[str, float]:
    """At the best round's gains, on its worst corner: the deviation left by each part made ideal.

    Returns:
        ``{"as designed": dev, "perfect sensor": dev, "no torque limits": dev,
        "no friction (arm and model)": dev, "nominal model = true arm": dev}``
        [deg] (the max over joints), for the parts the scenario has.
    """
    if report.best_gains is None or report.best_corner is None:
        return {}
    g = report.best_gains
    spec = replace(cast(IVSRCSpec, scenario.controller), kx1=tuple(g["kx1"]),
                   kx2=tuple(g["kx2"]), delta=tuple(g["delta"]))
    truth = dict(uncertainty.corners(scenario.robot.load()) + list(report.extra)).get(
        report.best_corner, ParameterSet())
    base = replace(scenario, controller=spec, truth=truth)
    variants = {"as designed": base}
    if not isinstance(scenario.sensor, PerfectSensor):
        variants["perfect sensor"] = replace(base, sensor=PerfectSensor())
    if not isinstance(scenario.actuator, IdealActuator):
        variants["no torque limits"] = replace(base, actuator=IdealActuator())
    variants["no friction (arm and model)"] = replace(
        base, truth=replace(truth, viscous=0.0, coulomb=0.0),
        nominal=replace(scenario.nominal, viscous=0.0, coulomb=0.0))
    variants["nominal model = true arm"] = replace(base, nominal=truth)
    out = {}
    for name, variant in variants.items():
        try:
            out[name] = float(np.rad2deg(np.max(variant.run().max_deviation)))
        except DivergedError:  # a variant that diverges has no deviation to show
            out[name] = math.inf
    return out

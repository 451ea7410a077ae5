"""The paper's Section 3, reproduced: cases 1-3, surfaces 1-3, four baselines.

Scenario definitions follow :doc:`docs/conventions.md </conventions>` ("What the paper leaves
open"), with the numbers of :mod:`ivsrc.constants`: ``two_link``, ``q0 = 0``,
target (90, -60) deg, h = 2 ms, 3 s, cold
start (the observer's first sample is the nominal model's force). Case 1: no
model error; case 2: true masses and inertias x 1.1; case 3: case 2 plus an
unknown 1 kg at the tip of link 2. Surfaces 1-3 are double poles at -6, -8
and -12 on case 1.

Baselines are tuned to be as fast as surface 1 in case 1:

- conventional SMC: ``lambda`` = 4.02 1/s, the first-order rate whose 2 %
  settling time equals the double pole's at -6 (0.97 s); same switching
  gains and observer as IVSRC;
- integral SMC with ``X0(0) = 0``: surface 1 itself and IVSRC's gains;
- PD + gravity: ``Kp = 36 m_ii``, ``Kd = 12 m_ii`` with ``m_ii`` the nominal
  mass matrix's diagonal at the target, i.e. a double pole at -6 for each
  joint taken alone;
- computed torque: outer loop ``Kp = 36``, ``Kd = 12``, the same double pole.

Every deviation is measured from the IVSRC predicted trajectory of the
scenario's surface, which shows what "predetermined" buys: each IVSRC run
reports its own prediction, and each baseline carries surface 1's
(``prediction=``), so no result is rewritten after its run.

Each run is also scored against its *own* ideal, what that controller promises
before the motion (:meth:`Reproduction.own_ideal`): IVSRC's is its prediction
``q_s*``; a baseline's is the response of its own closed loop on the nominal
model (its case 1 run, where the true arm is the nominal one). So the table
shows both how far each controller lands from IVSRC's promise and how well it
keeps its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._progress import Progress, silent
from ..analysis.design import DesignReport, design
from ..constants import (
    PAPER_DELTA,
    PAPER_EPS1,
    PAPER_GAINS,
    PAPER_KX1,
    PAPER_KX2,
    PAPER_MASS_ERROR,
    PAPER_PAYLOAD,
    PAPER_POLE,
    PAPER_Q0,
    PAPER_SURFACE_POLES,
    PAPER_TARGET,
)
from ..control.baselines import CTSpec, PDSpec, SMCSpec, diagonal_inertia, first_order_rate_matching
from ..control.controller import ISMCSpec, IVSRCSpec, surfaces_from_poles
from ..control.reference import QuinticReference, Reference, SineReference
from ..model.parameters import ParameterSet, UncertaintySet
from ..scenario.scenario import Scenario
from ..sim.actuator import IdealActuator
from ..sim.result import SimulationResult

__all__ = ["Reproduction", "reproduce", "settling_time", "CASES", "SURFACES", "CONTROLLERS"]

#: Scenario name -> (true parameters, double pole of the surface).
CASES: dict[str, tuple[ParameterSet, float]] = {
    "case 1": (ParameterSet(), PAPER_POLE),
    "case 2": (ParameterSet.from_errors(mass_error=PAPER_MASS_ERROR), PAPER_POLE),
    "case 3": (ParameterSet.from_errors(mass_error=PAPER_MASS_ERROR, payload=PAPER_PAYLOAD),
               PAPER_POLE),
}
#: Section 3.3's faster surfaces on case 1 (surface 1 is case 1 itself).
SURFACES: dict[str, tuple[ParameterSet, float]] = {
    f"surface {k}": (ParameterSet(), pole) for k, pole in enumerate(PAPER_SURFACE_POLES[1:], 2)
}
CONTROLLERS = ("IVSRC (paper gains)", "IVSRC (designed gains)", "conventional SMC",
               "integral SMC, X0(0) = 0", "PD + gravity", "computed torque")
#: The tracking scenario, beyond the paper. A quintic to the paper's target in
#: TRACKING_RISE s plus a sine of TRACKING_SINE_DEG at TRACKING_HZ, sampled at TRACKING_H.
TRACKING_RISE, TRACKING_SINE_DEG, TRACKING_HZ = 1.0, 20.0, 0.5
TRACKING_H, TRACKING_DURATION = 0.001, 4.0
TRACKING: dict[str, ParameterSet] = {"tracking, case 1": CASES["case 1"][0],
                                     "tracking, case 3": CASES["case 3"][0]}
TRACKERS = (CONTROLLERS[0], CONTROLLERS[5], CONTROLLERS[4])
#: Scenario -> the scenario of the same motion without model error (the nominal one).
NOMINAL = {"case 2": "case 1", "case 3": "case 1", "tracking, case 3": "tracking, case 1"}


def tracking_reference() -> Reference:
    """The tracking scenario's reference: quintic rise to (90, -60) deg, plus a sine on top."""
    rise = QuinticReference(np.array([0.0, TRACKING_RISE]), np.array([PAPER_Q0, PAPER_TARGET]))
    return rise + SineReference(np.deg2rad([TRACKING_SINE_DEG] * len(PAPER_Q0)), TRACKING_HZ)


#: The baselines' outer loops, a double pole at -PAPER_POLE (Kp = p^2, Kd = 2 p).
BASELINE_KP = PAPER_POLE**2
BASELINE_KD = 2.0 * PAPER_POLE


def settling_time(result: SimulationResult, fraction: float = 0.02) -> np.ndarray:
    """2 % settling time per joint [s]: after it, ``|q - qd| <= fraction |qd - q0|``.

    ``inf`` if the joint is still outside the band at the end.
    """
    err = np.abs(result.theta - result.target)
    band = fraction * np.abs(result.target - result.theta[0])
    out = np.empty(err.shape[1])
    for i in range(err.shape[1]):
        outside = np.flatnonzero(err[:, i] > band[i])
        if outside.size == 0:
            out[i] = 0.0
        elif outside[-1] == err.shape[0] - 1:
            out[i] = math.inf
        else:
            out[i] = float(result.t[outside[-1] + 1])
    return out


@dataclass(frozen=True, eq=False)
class Reproduction:
    """All runs of the reproduction.

    Attributes:
        results: ``(controller, scenario)`` -> result whose ``theta_pred`` is
            the IVSRC prediction of the scenario's surface.
        design: The design report behind "IVSRC (designed gains)" (or None).
        baseline_tuning: How each baseline was tuned (numbers).
    """

    results: dict[tuple[str, str], SimulationResult]
    design: DesignReport | None
    baseline_tuning: dict[str, Any]

    def own_ideal(self, controller: str, scenario: str) -> tuple[str, np.ndarray]:
        """What ``controller`` promises for ``scenario``: a description and ``q(t)`` [rad].

        IVSRC's promise is its prediction ``q_s*`` (computed before the motion); a
        baseline's is its own closed loop on the nominal model, the run of the same
        motion on the scenario without model error (``NOMINAL``).
        """
        if controller.startswith("IVSRC"):
            return "its prediction q_s*", self.results[(controller, scenario)].theta_pred
        nominal = NOMINAL.get(scenario, scenario)
        return (f"its nominal closed loop ({nominal})",
                self.results[(controller, nominal)].theta)

    def table(self) -> list[dict[str, Any]]:
        """One row per run: the metrics of issue 4's table (degrees where labelled)."""
        rows = []
        for (ctrl, scen), r in self.results.items():
            has_s = bool(np.all(np.isfinite(r.s)))
            ideal, q_ideal = self.own_ideal(ctrl, scen)
            rows.append({
                "controller": ctrl, "scenario": scen,
                "max_deviation_deg": np.rad2deg(r.max_deviation).tolist(),
                "own_ideal": ideal,
                "max_deviation_own_ideal_deg":
                    np.rad2deg(np.max(np.abs(r.theta - q_ideal), axis=0)).tolist(),
                "overshoot_deg": None if r.tracking else np.rad2deg(r.overshoot).tolist(),
                "abs_s0": r.s0.tolist() if has_s else None,
                "settling_time_2pct": None if r.tracking else [
                    None if math.isinf(x) else x for x in settling_time(r).tolist()],
                "peak_torque": r.peak_torque.tolist(),
                "rms_torque": r.rms_torque.tolist(),
                "max_tracking_error_deg": np.rad2deg(r.max_tracking_error).tolist(),
            })
        return rows


@dataclass
class _Runner:
    """Runs the scenarios on the paper's arm, counting and reporting its own steps.

    Every run is a :class:`~ivsrc.scenario.scenario.Scenario` of the paper's
    arm, with the whole command applied (the paper's drives have no limit).
    """

    progress: Progress
    total: int
    done: int = 0

    def __post_init__(self) -> None:
        self.runs: dict[tuple[str, str], SimulationResult] = {}
        self.base = Scenario(actuator=IdealActuator())

    def tick(self, label: str) -> None:
        self.done += 1
        self.progress(self.done, self.total, label)

    def run(self, name: str, scenario: str, run: Scenario) -> None:
        self.runs[(name, scenario)] = run.run()
        self.tick(f"{name}, {scenario}")

    def tracking(self) -> None:
        """IVSRC (paper gains), computed torque and PD + gravity on the tracking scenario."""
        motion = replace(self.base, reference=tracking_reference(), h=TRACKING_H,
                         duration=TRACKING_DURATION)
        for scen, truth in TRACKING.items():
            for name, spec in zip(TRACKERS, (IVSRCSpec(), CTSpec(), PDSpec()), strict=True):
                self.run(name, scen, replace(motion, truth=truth, controller=spec))

    def ivsrc(self, name: str, scenarios: dict[str, tuple[ParameterSet, float]],
              gains: dict[str, Any]) -> None:
        for scen, (truth, pole) in scenarios.items():
            self.run(name, scen, replace(self.base, truth=truth,
                                         controller=IVSRCSpec(poles=pole, **gains)))

    def baselines(self) -> dict[str, Any]:
        """Run the four baselines on cases 1-3 (each scored against surface 1); their tuning."""
        specs = {CONTROLLERS[2]: SMCSpec(kx1=PAPER_KX1, kx2=PAPER_KX2, delta=PAPER_DELTA),
                 CONTROLLERS[3]: ISMCSpec(kx1=PAPER_KX1, kx2=PAPER_KX2, delta=PAPER_DELTA),
                 CONTROLLERS[4]: PDSpec(), CONTROLLERS[5]: CTSpec()}
        for scen, (truth, _pole) in CASES.items():
            for name, spec in specs.items():
                self.run(name, scen, replace(self.base, truth=truth, controller=spec))
        parts = self.base.build()
        surf1 = surfaces_from_poles(PAPER_POLE, parts.robot.nv)
        m_diag = diagonal_inertia(parts.robot, None, parts.reference)
        return {
            "conventional SMC": {"lambda": first_order_rate_matching(surf1[0]), **PAPER_GAINS,
                                 "rule": "2 % settling time of exp(-lambda t) = surface 1's"},
            "integral SMC, X0(0) = 0": {"Kp": surf1[0].kp, "KI": surf1[0].ki, **PAPER_GAINS},
            "PD + gravity": {"kp": (BASELINE_KP * m_diag).tolist(),
                             "kd": (BASELINE_KD * m_diag).tolist(),
                             "rule": f"double pole at -{PAPER_POLE:g} per joint with the "
                                     "nominal M_ii at the target"},
            "computed torque": {"kp": BASELINE_KP, "kd": BASELINE_KD,
                                "rule": f"double pole at -{PAPER_POLE:g} (outer loop)"},
        }


def reproduce(*, with_design: bool = True, progress: Progress | None = None) -> Reproduction:
    """Run every scenario of Section 3 and the baselines.

    Args:
        with_design: Also run IVSRC with gains from :func:`ivsrc.analysis.design.design`
            (eps1 = 0.2 deg over +-10 % masses and a 0-1 kg payload).
        progress: Called as ``progress(done, total, label)`` after each step; the
            total is fixed before the first (a design that finds no gains counts its
            runs as skipped).
    """
    scenarios = {**CASES, **SURFACES}
    runner = _Runner(progress or silent,
                     total=len(scenarios) + 4 * len(CASES)
                     + ((1 + len(CASES)) if with_design else 0) + len(TRACKERS) * len(TRACKING))
    runner.ivsrc(CONTROLLERS[0], scenarios, PAPER_GAINS)
    report = None
    if with_design:
        report = design(runner.base, eps1=PAPER_EPS1,
                        uncertainty=UncertaintySet(mass_error=PAPER_MASS_ERROR,
                                                   payload=PAPER_PAYLOAD))
        runner.tick(f"design (eps1 = {math.degrees(PAPER_EPS1):g} deg, "
                    f"+-{PAPER_MASS_ERROR:.0%}, 0-{PAPER_PAYLOAD:g} kg)")
        if report.ok:
            runner.ivsrc(CONTROLLERS[1], CASES, {"kx1": report.kx1, "kx2": report.kx2,
                                                 "delta": report.delta})
        else:
            for scen in CASES:
                runner.tick(f"{CONTROLLERS[1]}, {scen}: skipped (no design)")
    tuning = runner.baselines()
    runner.tracking()
    return Reproduction(results=runner.runs, design=report, baseline_tuning=tuning)

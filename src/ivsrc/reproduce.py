"""The paper's Section 3, reproduced: cases 1-3, surfaces 1-3, four baselines.

Scenario definitions follow ``shared/paper/NOTES.md`` ("What the paper leaves
open"): ``two_link``, ``q0 = 0``, target (90, -60) deg, h = 2 ms, 3 s, cold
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
scenario's surface (for the baselines: surface 1), which shows what
"predetermined" buys.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .baselines import ComputedTorque, ConventionalSMC, PDGravity, first_order_rate_matching
from .baselines import integral_smc as make_integral_smc
from .controller import IVSRC, Controller, surfaces_from_poles
from .design import DesignReport, design
from .errors import OutputPathError
from .observer import TimeDelayObserver
from .parameters import ParameterSet, UncertaintySet
from .result import SimulationResult, write_text_atomic
from .robot import Robot, load_robot
from .simulate import Plant, simulate
from .surface import predict_trajectory

__all__ = ["Reproduction", "reproduce", "write_reproduction", "settling_time",
           "CASES", "SURFACES", "CONTROLLERS"]

Q0 = np.zeros(2)
TARGET = np.deg2rad([90.0, -60.0])
H = 0.002
DURATION = 3.0
EPS1 = math.radians(0.2)
KX1, KX2, DELTA = 20.0, 10.0, 0.05
PAPER_GAINS: dict[str, float] = {"kx1": KX1, "kx2": KX2, "delta": DELTA}

#: Scenario name -> (true parameters, double pole of the surface).
CASES: dict[str, tuple[ParameterSet, float]] = {
    "case 1": (ParameterSet(), 6.0),
    "case 2": (ParameterSet.from_errors(mass_error=0.1), 6.0),
    "case 3": (ParameterSet.from_errors(mass_error=0.1, payload=1.0), 6.0),
}
SURFACES: dict[str, tuple[ParameterSet, float]] = {
    "surface 2": (ParameterSet(), 8.0),
    "surface 3": (ParameterSet(), 12.0),
}
CONTROLLERS = ("IVSRC (paper gains)", "IVSRC (designed gains)", "conventional SMC",
               "integral SMC, X0(0) = 0", "PD + gravity", "computed torque")


def settling_time(result: SimulationResult, fraction: float = 0.02) -> np.ndarray:
    """2 % settling time per joint [s]: after it, ``|q - qd| <= fraction |qd - q0|``.

    ``inf`` if the joint is still outside the band at the end.
    """
    err = np.abs(result.q - result.target)
    band = fraction * np.abs(result.target - result.q[0])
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
        results: ``(controller, scenario)`` -> result whose ``q_pred`` is the
            IVSRC prediction of the scenario's surface.
        design: The design report behind "IVSRC (designed gains)" (or None).
        baseline_tuning: How each baseline was tuned (numbers).
    """

    results: dict[tuple[str, str], SimulationResult]
    design: DesignReport | None
    baseline_tuning: dict[str, Any]

    def table(self) -> list[dict[str, Any]]:
        """One row per run: the metrics of issue 4's table (degrees where labelled)."""
        rows = []
        for (ctrl, scen), r in self.results.items():
            has_s = bool(np.all(np.isfinite(r.s)))
            rows.append({
                "controller": ctrl, "scenario": scen,
                "max_deviation_deg": np.rad2deg(r.max_deviation).tolist(),
                "overshoot_deg": np.rad2deg(r.overshoot).tolist(),
                "abs_s0": r.s0.tolist() if has_s else None,
                "settling_time_2pct": [None if math.isinf(x) else x
                                       for x in settling_time(r).tolist()],
                "peak_torque": r.peak_torque.tolist(),
                "rms_torque": r.rms_torque.tolist(),
            })
        return rows


def _with_reference(result: SimulationResult, robot: Robot, pole: float) -> SimulationResult:
    pred = predict_trajectory(surfaces_from_poles(pole, robot.nv), result.q[0], result.target,
                              result.t)
    return dataclasses.replace(result, q_pred=pred.q, v_pred=pred.v)


def reproduce(*, with_design: bool = True,
              progress: Callable[[str], None] | None = None) -> Reproduction:
    """Run every scenario of Section 3 and the baselines.

    Args:
        with_design: Also run IVSRC with gains from :func:`ivsrc.design.design`
            (eps1 = 0.2 deg over +-10 % masses and a 0-1 kg payload).
        progress: Called with a short label before each run.
    """
    robot = load_robot("two_link")
    say = progress or (lambda _m: None)
    surf1 = surfaces_from_poles(6.0, 2)
    runs: dict[tuple[str, str], SimulationResult] = {}

    def run(name: str, scenario: str, ctrl: Controller, truth: ParameterSet, pole: float) -> None:
        say(f"{name}, {scenario}")
        res = simulate(Plant(robot, truth), ctrl, Q0, DURATION)
        runs[(name, scenario)] = _with_reference(res, robot, pole)

    for scen, (truth, pole) in {**CASES, **SURFACES}.items():
        ctrl = IVSRC(robot, TARGET, surfaces=surfaces_from_poles(pole, 2), h=H, kx1=KX1,
                     kx2=KX2, delta=DELTA)
        run(CONTROLLERS[0], scen, ctrl, truth, pole)

    report = None
    if with_design:
        say("design (eps1 = 0.2 deg, +-10 %, 0-1 kg)")
        report = design(robot, Q0, TARGET, surfaces=surf1, eps1=EPS1, h=H,
                        uncertainty=UncertaintySet(mass_error=0.1, payload=1.0))
        if report.kx1 is not None and report.kx2 is not None and report.delta is not None:
            for scen, (truth, pole) in CASES.items():
                ctrl = IVSRC(robot, TARGET, surfaces=surf1, h=H, kx1=report.kx1,
                             kx2=report.kx2, delta=report.delta)
                run(CONTROLLERS[1], scen, ctrl, truth, pole)

    lam = first_order_rate_matching(surf1[0])
    m_diag = np.diag(TimeDelayObserver(robot.model, H).inertia(robot.configuration(TARGET)))
    tuning = {
        "conventional SMC": {"lambda": lam, **PAPER_GAINS,
                             "rule": "2 % settling time of exp(-lambda t) = surface 1's"},
        "integral SMC, X0(0) = 0": {"Kp": 12.0, "KI": 36.0, **PAPER_GAINS},
        "PD + gravity": {"kp": (36.0 * m_diag).tolist(), "kd": (12.0 * m_diag).tolist(),
                         "rule": "double pole at -6 per joint with the nominal M_ii at the target"},
        "computed torque": {"kp": 36.0, "kd": 12.0, "rule": "double pole at -6 (outer loop)"},
    }
    for scen, (truth, pole) in CASES.items():
        run(CONTROLLERS[2], scen, ConventionalSMC(robot, TARGET, lam=lam, h=H, kx1=KX1, kx2=KX2,
                                                  delta=DELTA), truth, pole)
        run(CONTROLLERS[3], scen, make_integral_smc(robot, TARGET, surf1, h=H, kx1=KX1, kx2=KX2,
                                                    delta=DELTA), truth, pole)
        run(CONTROLLERS[4], scen, PDGravity(robot, TARGET, kp=36.0 * m_diag, kd=12.0 * m_diag,
                                            h=H), truth, pole)
        run(CONTROLLERS[5], scen, ComputedTorque(robot, TARGET, kp=36.0, kd=12.0, h=H),
            truth, pole)
    return Reproduction(results=runs, design=report, baseline_tuning=tuning)


def _fmt(values: list[float | None] | None, digits: int = 3) -> str:
    if values is None:
        return "-"
    return ", ".join("never" if v is None else f"{v:.{digits}g}" for v in values)


def results_markdown(rep: Reproduction) -> str:
    """The results table as Markdown (per-joint values "link 1, link 2")."""
    lines = [
        "| controller | scenario | max \\|q - q_s*\\| [deg] | overshoot [deg] | \\|s(0)\\| "
        "[rad/s] | 2 % settling [s] | peak \\|tau\\| [N m] | RMS tau [N m] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rep.table():
        lines.append(
            f"| {row['controller']} | {row['scenario']} | {_fmt(row['max_deviation_deg'])} | "
            f"{_fmt(row['overshoot_deg'])} | {_fmt(row['abs_s0'])} | "
            f"{_fmt(row['settling_time_2pct'])} | {_fmt(row['peak_torque'])} | "
            f"{_fmt(row['rms_torque'])} |")
    if rep.design is None or not rep.design.ok:
        lines.append("")
        lines.append("IVSRC (designed gains): not run (" + (
            "; ".join(rep.design.problems) if rep.design else "design not requested") + ").")
    return "\n".join(lines) + "\n"


def write_reproduction(rep: Reproduction, out: str | os.PathLike[str],
                       progress: Callable[[str], None] | None = None) -> list[Path]:
    """Write ``results.json``, ``results.md`` and the figures into ``out``.

    Each file is written whole or not at all. Returns the paths written.

    Raises:
        OutputPathError: ``out`` cannot be created or written.
    """
    from . import plots  # matplotlib is imported only when figures are made

    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputPathError("--out", str(out), f"cannot be created: {exc.strerror}") from None
    if not os.access(folder, os.W_OK):
        raise OutputPathError("--out", str(out), "is not writable")
    data = {
        "scenario": {"robot": "two_link", "q0_deg": [0.0, 0.0], "target_deg": [90.0, -60.0],
                     "h": H, "duration": DURATION, "eps1_deg": math.degrees(EPS1)},
        "baseline_tuning": rep.baseline_tuning,
        "design": rep.design.to_dict() if rep.design else None,
        "runs": rep.table(),
    }
    written = []
    path = folder / "results.json"
    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n", name="--out")
    written.append(path)
    path = folder / "results.md"
    write_text_atomic(path, results_markdown(rep), name="--out")
    written.append(path)
    written += plots.paper_figures(rep, folder, progress=progress)
    return written

"""Why case 3 misses 0.2 deg with the paper's gains: the time-delay estimate's lag, not the start.

Two_link case 3 (+10 % masses, 1 kg at the tip, unknown to the controller), the paper's
surface and gains, 3 s. For several sample times h it simulates

- the cold start (the paper's: the observer's first torque is the nominal model's), and
- a warm start (the first torque is the *true* arm's gravity torque at q0),

and writes max |q - q_s*| per link to ``case3_lag.md`` and ``case3_lag.json``. If the miss
came from the start it would vanish with the warm start; it does not, and it shrinks with h:
at rho_min = 0.18 the estimate lags the disturbance by about h / rho samples' worth.

Run: ``python benchmarks/case3_lag.py`` (about 40 s on 2 cores).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_TARGET

HERE = Path(__file__).resolve().parent
#: Sample times [s]: the paper's 2 ms and finer.
STEPS = (2e-3, 1e-3, 5e-4, 2e-4)


class WarmTimeDelayObserver(ivsrc.TimeDelayObserver):
    """The paper's observer whose ``tau(-h)`` is the true arm's gravity torque (a warm start)."""

    def __init__(self, nominal, h, truth):
        super().__init__(nominal, h)
        self._truth = truth

    def reset(self, q0, v0):
        super().reset(q0, v0)
        import pinocchio as pin

        data = self._truth.createData()
        self.tau_prev[:] = pin.rnea(self._truth, data, q0, v0, np.zeros_like(v0))


def case3(h: float, warm: bool) -> list[float]:
    """Max |q - q_s*| [deg] per link, case 3 at sample time h."""
    robot = ivsrc.load_robot("two_link")
    truth = ivsrc.ParameterSet.from_errors(0.1, 1.0)
    observer = None
    if warm:
        observer = WarmTimeDelayObserver(ivsrc.build_model(robot, ivsrc.ParameterSet()), h,
                                         ivsrc.build_model(robot, truth))
    ctrl = ivsrc.IVSRC(robot, np.array(PAPER_TARGET), surfaces=ivsrc.surfaces_from_poles(6, 2),
                       h=h, observer=observer)
    res = ivsrc.simulate(ivsrc.PinocchioPlant(robot, truth), ctrl, [0.0, 0.0], 3.0)
    return np.rad2deg(res.max_deviation).tolist()


def main() -> int:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    rows = [{"h_ms": h * 1e3, "cold_deg": case3(h, False), "warm_deg": case3(h, True)}
            for h in STEPS]
    lines = ["# Case 3 with the paper's gains: cold and warm start against h", "",
             "max \\|q - q_s*\\| [deg], links 1, 2 (written by `benchmarks/case3_lag.py`)", "",
             "| h [ms] | cold start (the paper's) | warm start (true gravity first) |",
             "|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['h_ms']:g} | {r['cold_deg'][0]:.3f}, {r['cold_deg'][1]:.3f} | "
                     f"{r['warm_deg'][0]:.3f}, {r['warm_deg'][1]:.3f} |")
    (HERE / "case3_lag.md").write_text("\n".join(lines) + "\n")
    (HERE / "case3_lag.json").write_text(json.dumps(rows, indent=2) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

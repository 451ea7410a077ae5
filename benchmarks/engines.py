"""Two engines, one controller: Pinocchio + ivsrc's RK4 against MuJoCo (RK4, implicitfast).

Per robot (two_link at 2 ms, Panda and UR5 at 1 ms; +10 % masses, every joint moving 0.3-0.8 rad,
3 s), IVSRC with the paper's gains drives each plant: max |q - q_s*| per joint, the largest
difference of the trajectory from Pinocchio's, and the real-time factor (median of REPEATS runs,
the three engines alternated so the machine's drift hits all alike).

Run: ``python benchmarks/engines.py`` (about 30 s); writes engines.md and engines.json here.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_H
from ivsrc.sim.mujoco_plant import MujocoPlant

HERE = Path(__file__).resolve().parent
REPEATS, DURATION = 5, 3.0
ROBOTS = (("two_link", PAPER_H), ("panda", 0.001), ("ur5", 0.001))
TRUTH = ivsrc.ParameterSet(mass_scale=1.1)


def plants(robot: ivsrc.Robot) -> dict[str, ivsrc.Plant]:
    return {"pinocchio + RK4": ivsrc.PinocchioPlant(robot, TRUTH),
            "mujoco rk4": MujocoPlant.from_robot(robot, TRUTH),
            "mujoco implicitfast": MujocoPlant.from_robot(robot, TRUTH,
                                                          integrator="implicitfast")}


def run(robot: ivsrc.Robot, plant: ivsrc.Plant, h: float, duration: float
        ) -> tuple[float, ivsrc.SimulationResult]:
    target = robot.theta_ref + np.linspace(0.3, 0.8, robot.nv)
    ctrl = ivsrc.IVSRC(robot, target, surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), h=h)
    start = time.perf_counter()
    res = ivsrc.simulate(plant, ctrl, robot.theta_ref, duration)
    return time.perf_counter() - start, res


def main() -> None:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    quick = "--quick" in sys.argv
    repeats, duration = (1, 0.2) if quick else (REPEATS, DURATION)
    table: dict = {}
    for name, h in ROBOTS:
        robot = ivsrc.load_robot(name)
        engines = plants(robot)
        times: dict[str, list[float]] = {k: [] for k in engines}
        results = {}
        for _ in range(repeats):
            for k, plant in engines.items():
                wall, results[k] = run(robot, plant, h, duration)
                times[k].append(wall)
        base = results["pinocchio + RK4"].theta
        table[name] = {k: {"max_deviation_deg": np.rad2deg(r.max_deviation).tolist(),
                           "max_difference_from_pinocchio_rad":
                               float(np.max(np.abs(r.theta - base))),
                           "real_time_factor": duration / statistics.median(times[k])}
                       for k, r in results.items()}
    if not quick:
        (HERE / "engines.json").write_text(json.dumps(table, indent=2) + "\n")
        (HERE / "engines.md").write_text(markdown(table))
    print(markdown(table))


def markdown(table: dict) -> str:
    lines = ["# Engines: one controller, two physics engines", "",
             "+10 % masses, every joint 0.3-0.8 rad, 3 s; two_link at 2 ms, Panda and UR5 at "
             "1 ms (`benchmarks/engines.py`).", "",
             "| robot | plant | max abs(q - q_s*) [deg] per joint | max abs(q - q_pinocchio) "
             "[rad] | real-time factor |", "|---|---|---|---|---|"]
    for name, rows in table.items():
        for k, row in rows.items():
            dev = ", ".join(f"{x:.5f}" for x in row["max_deviation_deg"])
            lines.append(f"| {name} | {k} | {dev} | {row['max_difference_from_pinocchio_rad']:.1e}"
                         f" | {row['real_time_factor']:.1f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()

"""Dry friction at the sample rate: its cost, its solver, and how it agrees, against a baseline.

    python benchmarks/friction_step.py --baseline REV [--repeats 5]    # about 4 minutes

1. **Cost.** 3 s at 2 ms with the paper's gains: a run with friction against the same
   run without it (``viscous = coulomb = 0``), on z1 with its URDF friction, z1 with
   ``--coulomb 0.2`` and Panda with ``--coulomb 0.2``. Each command runs in a fresh
   interpreter on this checkout and on revision REV (a temporary git worktree first on
   ``PYTHONPATH``), a warm-up run then ``--repeats`` timed runs; the medians, and the
   ratio friction / none within each revision.
2. **The solver.** The compiled friction step against Pinocchio's own
   (``JointFrictionConstraintModel`` and ``PGSConstraintSolver`` on the Delassus operator)
   on the same 2000 random Panda problems: median time per step and the largest
   difference of ``v+``.
3. **Agreement and convergence** on z1 (its URDF friction, the paper's gains): the
   deviation per joint and the trajectory's distance to the finest run, for the
   friction step at 1 to 32 plant steps per sample, MuJoCo's frictionloss with and
   without its no-slip pass, and the tanh law at smaller and smaller ``v_c``.

Writes friction_step.json and friction_step.md here and docs/figures/friction_convergence.png.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_H
from ivsrc.outputs import write_text_atomic
from ivsrc.sim.dry_friction import DryFriction, pinocchio_pgs

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
FIGURE = REPO / "docs" / "figures" / "friction_convergence.png"
DEG = 180.0 / math.pi
Z1_TARGET_DEG = (30.0, 30.0, -30.0, 30.0, 30.0, 30.0)
PANDA_TARGET_DEG = (30.0, -20.0, -35.0, -115.0, 40.0, 60.0, 90.0)
#: name -> (robot, target [deg], Coulomb friction [N m] or None for the URDF's).
COST_CASES = {"z1, URDF friction": ("z1", Z1_TARGET_DEG, None),
              "z1, --coulomb 0.2": ("z1", Z1_TARGET_DEG, 0.2),
              "panda, --coulomb 0.2": ("panda", PANDA_TARGET_DEG, 0.2)}

#: One timed case in a fresh interpreter: argv = robot, target (comma-separated deg),
#: coulomb ("urdf", a number, or "none" for the frictionless arm), repeats.
SNIPPET = """
import sys, time, statistics, json
import numpy as np, ivsrc
from ivsrc.constants import PAPER_H
robot, target, coulomb, repeats = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
truth = (ivsrc.ParameterSet() if coulomb == "urdf" else
         ivsrc.ParameterSet(viscous=0.0, coulomb=0.0) if coulomb == "none" else
         ivsrc.ParameterSet(coulomb=float(coulomb)))
scenario = ivsrc.Scenario(robot=ivsrc.RobotSpec(robot), truth=truth, h=PAPER_H, duration=3.0,
    reference=ivsrc.ConstantReference(np.deg2rad([float(x) for x in target.split(",")])))
parts = scenario.build()
scenario.run(parts=parts)
times = []
for _ in range(repeats):
    start = time.perf_counter()
    scenario.run(parts=parts)
    times.append(time.perf_counter() - start)
print(json.dumps({"median_s": statistics.median(times), "min_s": min(times),
                  "substeps": parts.plant.substeps(PAPER_H)}))
"""


def _timed(path: str | None, robot: str, target: tuple[float, ...], coulomb: str,
           repeats: int) -> dict:
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = path + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", SNIPPET, robot, ",".join(map(str, target)),
                          coulomb, str(repeats)], check=True, capture_output=True, text=True,
                         env=env, timeout=3600).stdout
    return json.loads(out.strip().splitlines()[-1])


def cost(baseline: str, repeats: int) -> dict:
    """Friction against none, on this checkout and on ``baseline``, per case."""
    rows: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree),
                        baseline], check=True, capture_output=True)
        try:
            for name, (robot, target, coulomb) in COST_CASES.items():
                with_f = "urdf" if coulomb is None else str(coulomb)
                row = {}
                for label, path in (("now", None), ("baseline", str(tree / "src"))):
                    f = _timed(path, robot, target, with_f, repeats)
                    n = _timed(path, robot, target, "none", repeats)
                    row[label] = {"friction_s": f["median_s"], "none_s": n["median_s"],
                                  "ratio": f["median_s"] / n["median_s"],
                                  "substeps": f["substeps"]}
                rows[name] = row
                print(name, row, flush=True)
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force",
                            str(tree)], check=False, capture_output=True)
    return rows


def solver(problems: int = 2000) -> dict:
    """The kernel's friction step against Pinocchio's PGS on random Panda problems."""
    panda = ivsrc.load_robot("panda")
    rng = np.random.default_rng(0)
    cases = []
    for _ in range(problems):
        q = panda.configuration(rng.uniform(-1.5, 1.5, 7))
        cases.append((q, rng.normal(0.0, 10.0 ** rng.uniform(-4, -1), 7)))
    b, c = np.full(7, 0.003), np.full(7, 0.2)
    step = DryFriction(panda.model, b, c)
    step.after(*cases[0], *cases[0], PAPER_H)  # compiled
    start = time.perf_counter()
    ours = [step.after(q, v, q, v, PAPER_H)[1] for q, v in cases]
    t_ours = (time.perf_counter() - start) / problems
    start = time.perf_counter()
    theirs = [pinocchio_pgs(panda.model, q, v, b, c, PAPER_H) for q, v in cases]
    t_pgs = (time.perf_counter() - start) / problems
    diff = max(float(np.max(np.abs(a - p))) for a, p in zip(ours, theirs, strict=True))
    return {"problems": problems, "kernel_us": t_ours * 1e6, "pinocchio_pgs_us": t_pgs * 1e6,
            "max_abs_v_difference": diff, "worst_sweeps": step.worst_sweeps}


def _z1(**changes) -> ivsrc.Scenario:
    base = ivsrc.Scenario(robot=ivsrc.RobotSpec("z1"),
                          reference=ivsrc.ConstantReference(np.deg2rad(Z1_TARGET_DEG)))
    return replace(base, **changes)


def agreement() -> dict:
    """z1's deviation and trajectory gap to the finest run, per law and step count."""
    finest = _z1(substeps=64).run()
    runs: dict = {}

    def row(label: str, scenario: ivsrc.Scenario) -> None:
        start = time.perf_counter()
        res = scenario.run()
        runs[label] = {"max_deviation_deg": (res.max_deviation * DEG).tolist(),
                       "gap_to_finest_deg": (np.abs(res.theta - finest.theta).max(axis=0)
                                             * DEG).tolist(),
                       "final_error_deg": (res.final_error * DEG).tolist(),
                       "wall_s": time.perf_counter() - start}
        print(label, np.round(runs[label]["max_deviation_deg"][-1], 4), flush=True)

    for k in (1, 2, 4, 8, 16, 32):
        row(f"exact, {k} per sample", _z1(substeps=k))
    for k in (1, 2, 4):
        row(f"mujoco no-slip, {k} per sample", _z1(plant=ivsrc.MujocoPlantSpec(), substeps=k))
    soft = _z1(plant=ivsrc.MujocoPlantSpec())
    parts = soft.build()
    parts.plant.mj_model.opt.noslip_iterations = 0  # type: ignore[attr-defined]
    start = time.perf_counter()
    res = soft.run(parts=parts)
    runs["mujoco soft (no no-slip), 1 per sample"] = {
        "max_deviation_deg": (res.max_deviation * DEG).tolist(),
        "gap_to_finest_deg": (np.abs(res.theta - finest.theta).max(axis=0) * DEG).tolist(),
        "final_error_deg": (res.final_error * DEG).tolist(), "wall_s": time.perf_counter() - start}
    for vc in (1e-2, 3e-3, 1e-3):
        row(f"tanh, v_c = {vc:g}", _z1(plant=ivsrc.PinocchioPlantSpec(
            friction_model="tanh", coulomb_velocity=vc)))
    return {"finest": "exact, 64 plant steps per sample",
            "finest_max_deviation_deg": (finest.max_deviation * DEG).tolist(), "runs": runs}


def _figure(res: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = res["agreement"]["runs"]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for prefix, marker in (("exact, ", "o-"), ("mujoco no-slip, ", "s--")):
        sel = [(int(k.split(", ")[1].split()[0]), v) for k, v in runs.items()
               if k.startswith(prefix)]
        ax.plot([h for h, _ in sel], [v["gap_to_finest_deg"][-1] for _, v in sel], marker,
                label=prefix.rstrip(", ") + " (plant steps per 2 ms sample)")
    tanh = [(k, v) for k, v in runs.items() if k.startswith("tanh")]
    for k, v in tanh:
        ax.axhline(v["gap_to_finest_deg"][-1], lw=0.8, ls=":", color="0.5")
        ax.annotate(k, (1, v["gap_to_finest_deg"][-1]), fontsize=7, xytext=(2, 2),
                    textcoords="offset points")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("plant steps per sample")
    ax.set_ylabel("z1 wrist: max |q - q_finest| [deg]")
    ax.set_title("Dry friction: the step, MuJoCo and the tanh law converge to one motion",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(FIGURE, dpi=110)
    plt.close(fig)


def markdown(res: dict) -> str:
    lines = ["# Dry friction at the sample rate (benchmarks/friction_step.py)", "",
             f"Against {res['baseline']}, {res['repeats']} timed runs per command in fresh "
             "interpreters (after a warm-up run), 3 s at 2 ms, the paper's gains.", "",
             "| case | now: friction / none [s] | ratio | plant steps | baseline: friction / "
             "none [s] | ratio | plant steps |", "|---|---|---|---|---|---|---|"]
    for name, row in res["cost"].items():
        n, b = row["now"], row["baseline"]
        lines.append(f"| {name} | {n['friction_s']:.3f} / {n['none_s']:.3f} | {n['ratio']:.2f} "
                     f"| {n['substeps']} | {b['friction_s']:.3f} / {b['none_s']:.3f} | "
                     f"{b['ratio']:.2f} | {b['substeps']} |")
    s = res["solver"]
    lines += ["", f"**Solver** ({s['problems']} random Panda problems, Coulomb 0.2 N m, viscous "
              f"0.003): the compiled step {s['kernel_us']:.1f} us, Pinocchio's "
              f"JointFrictionConstraintModel + PGSConstraintSolver {s['pinocchio_pgs_us']:.1f} "
              f"us per step (crba included in both); largest difference of v+ "
              f"{s['max_abs_v_difference']:.1e} rad/s; most sweeps {s['worst_sweeps']}.", "",
              "**Agreement on z1** (its URDF friction, the paper's gains): max |q - q_s*| "
              "per joint, and the distance of the trajectory to the finest run ("
              + res["agreement"]["finest"] + ").", "",
              "| run | max abs(q - q_s*) [deg] | max abs(q - q_finest) [deg] | final error "
              "[deg] | wall [s] |", "|---|---|---|---|---|"]
    for name, r in res["agreement"]["runs"].items():
        lines.append(f"| {name} | " + ", ".join(f"{x:.4f}" for x in r["max_deviation_deg"])
                     + " | " + ", ".join(f"{x:.4f}" for x in r["gap_to_finest_deg"]) + " | "
                     + ", ".join(f"{x:.1g}" for x in r["final_error_deg"])
                     + f" | {r['wall_s']:.2f} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="git revision to compare against")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    res = {"baseline": args.baseline, "repeats": args.repeats, "solver": solver(),
           "agreement": agreement(), "cost": cost(args.baseline, args.repeats)}
    write_text_atomic(HERE / "friction_step.json", json.dumps(res, indent=2) + "\n")
    write_text_atomic(HERE / "friction_step.md", markdown(res))
    _figure(res)
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())

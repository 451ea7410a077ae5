"""The hot paths against an earlier revision, paired in one process.

    python benchmarks/against.py REV [--repeats 25] [--md FILE]

Copies ``src/ivsrc`` of git revision REV into a temporary folder as the
package ``ivsrc_base`` (its imports are relative), then times on both, alternating
runs so that the machine's drift hits both alike, and prints the median of the
per-pair ratios (now / base):

- the 3 s Panda case of ``run.py`` (+10 % masses, h = 1 ms); the current code
  runs twice: with the URDF's damping (0.003 N m s/rad, applied by default
  since friction exists) and without it (``viscous=0``), which is the same
  physics as a revision before friction;
- the paper's case 2 on two_link (3 s at h = 2 ms);
- the controller step alone: 2000 IVSRC steps on Panda over a fixed cycle of
  64 measurements.

``--md`` writes the table as Markdown.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_H

ROOT = Path(__file__).resolve().parent.parent
PANDA_MOVES = np.array([0.5, 0.4, -0.6, 0.3, 0.7, -0.5, 0.8])


def _load_base(rev: str, folder: Path):
    archive = folder / "src.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), rev, "src/ivsrc"],
                   check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(folder, filter="data")
    (folder / "src" / "ivsrc").rename(folder / "ivsrc_base")
    sys.path.insert(0, str(folder))
    import ivsrc_base  # noqa: PLC0415 - only importable once copied

    return ivsrc_base


def _case(module, viscous=None):
    robot = module.load_robot("panda")
    truth = (module.ParameterSet.from_errors(0.1) if viscous is None
             else module.ParameterSet.from_errors(0.1, viscous=viscous))

    def run():
        ctrl = module.IVSRC(robot, robot.theta_ref + PANDA_MOVES, h=0.001,
                            surfaces=module.surfaces_from_poles(6.0, robot.nv))
        return module.simulate(module.PinocchioPlant(robot, truth), ctrl, robot.theta_ref, 3.0)

    return run


def _two_link(module):
    # The copied base has no bundled URDF folder: both load the same file.
    robot = module.load_robot(str(ivsrc.load_robot("two_link").urdf_path))
    truth = module.ParameterSet.from_errors(0.1)

    def run():
        ctrl = module.IVSRC(robot, [np.pi / 2, -np.pi / 3], h=PAPER_H,
                            surfaces=module.surfaces_from_poles(6.0, robot.nv))
        return module.simulate(module.PinocchioPlant(robot, truth), ctrl, [0.0, 0.0], 3.0)

    return run


def _steps(module, steps: int = 2000):
    robot = module.load_robot("panda")
    rng = np.random.default_rng(0)
    qs = [robot.configuration(robot.theta_ref + 0.2 * rng.normal(size=robot.nv))
          for _ in range(64)]
    vs = [0.3 * rng.normal(size=robot.nv) for _ in range(64)]
    ctrl = module.IVSRC(robot, robot.theta_ref + 0.3, h=0.001,
                        surfaces=module.surfaces_from_poles(6.0, robot.nv))
    times = (np.arange(steps) * 0.001).tolist()

    def run():
        ctrl.reset(robot.q_ref, np.zeros(robot.nv))
        step = ctrl.step
        for k in range(steps):
            step(times[k], qs[k & 63], vs[k & 63])
        return ctrl

    return run


def _paired(cases: dict, repeats: int) -> dict[str, list[float]]:
    for f in cases.values():
        f()  # warm-up: compiled kernels loaded, caches filled
    times: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(repeats):
        for k, f in cases.items():
            t0 = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t0)
    return times


def main() -> None:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="git revision to compare against")
    parser.add_argument("--repeats", type=int, default=25)
    parser.add_argument("--md", help="write the table here as Markdown")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = _load_base(args.rev, Path(tmp))
        groups = {
            "Panda closed loop, 3 s at 1 ms": {"base": _case(base), "now": _case(ivsrc),
                                               "now, viscous=0": _case(ivsrc, 0.0)},
            "two_link case 2, 3 s at 2 ms": {"base": _two_link(base), "now": _two_link(ivsrc)},
            "IVSRC step on Panda, 2000 steps": {"base": _steps(base), "now": _steps(ivsrc)},
        }
        panda = {k: f() for k, f in groups["Panda closed loop, 3 s at 1 ms"].items()}
        same = {k: np.array_equal(panda["base"].theta, panda[k].theta)
                for k in ("now", "now, viscous=0")}
        for group, cases in groups.items():
            times = _paired(cases, args.repeats)
            b = np.array(times["base"])
            for k, v in times.items():
                ratio = float(np.median(np.array(v) / b))
                rows.append((group, k, statistics.median(v) * 1e3, min(v) * 1e3, ratio))
    lines = [f"# Hot paths against {args.rev}", "",
             f"Median of {args.repeats} alternating runs each; ratio = median of the per-pair "
             f"ratios now / base. Panda trajectory bit-identical to the base's: now {same['now']}, "
             f"viscous=0 {same['now, viscous=0']} (a base before friction matches viscous=0, "
             "a later one matches now).",
             "", "| case | code | median [ms] | min [ms] | paired ratio to base |",
             "|---|---|---|---|---|"]
    lines += [f"| {g} | {k} | {m:.2f} | {lo:.2f} | {r:.3f} |" for g, k, m, lo, r in rows]
    print("\n".join(lines))
    if args.md:
        Path(args.md).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

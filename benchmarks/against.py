"""The Panda closed loop against an earlier revision, paired in one process.

    python benchmarks/against.py REV [--repeats 25]

Copies ``src/ivsrc`` of git revision REV into a temporary folder as the
package ``ivsrc_base`` (its imports are relative), then times the 3 s Panda
case of ``run.py`` (+10 % masses, h = 1 ms) on both, alternating runs so
that the machine's drift hits both alike, and prints the median of the
per-pair ratios. The current code runs twice: with the URDF's damping
(0.003 N m s/rad, applied by default since friction exists) and without it
(``viscous=0``), which is the same physics as a revision before friction.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

import ivsrc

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="git revision to compare against")
    parser.add_argument("--repeats", type=int, default=25)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = _load_base(args.rev, Path(tmp))
        cases = {f"{args.rev} (base)": _case(base), "now, URDF damping applied": _case(ivsrc),
                 "now, viscous=0": _case(ivsrc, 0.0)}
        runs = {k: f() for k, f in cases.items()}
        same = np.array_equal(runs[f"{args.rev} (base)"].theta, runs["now, viscous=0"].theta)
        times: dict[str, list[float]] = {k: [] for k in cases}
        for _ in range(args.repeats):
            for k, f in cases.items():
                t0 = time.perf_counter()
                f()
                times[k].append(time.perf_counter() - t0)
    b = np.array(times[f"{args.rev} (base)"])
    print(f"base and viscous=0 trajectories bit-identical: {same}")
    for k, v in times.items():
        ratio = float(np.median(np.array(v) / b))
        print(f"{k:28s} median {statistics.median(v) * 1e3:7.2f} ms, min {min(v) * 1e3:7.2f} ms, "
              f"paired ratio to base {ratio:.3f}")


if __name__ == "__main__":
    main()

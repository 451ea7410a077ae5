"""A 200-draw Panda sweep on every executor: identical tables, and the parallel efficiency.

Panda, masses +-10 %, payload 0-1 kg at the tool frame, 3 s at 1 ms per draw, a Latin
hypercube of 200 draws. Runs it serially, on a 2-process pool and on a Dask LocalCluster of 2
single-threaded workers; checks that the three ``sweep.csv`` are byte-identical and reports
wall times and the efficiency ``serial / (workers x parallel)``. Each executor's start-up
(spawning workers, a cluster) is inside its time: that is what a user waits for.

Run: ``python benchmarks/sweep.py`` (about 1 minute on 2 cores); writes sweep.md.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

import ivsrc
from ivsrc.analysis.executors import make_executor
from ivsrc.analysis.sweep import Dimension, SweepSpec, points, run_draw, run_draws, sweep, tasks

HERE = Path(__file__).resolve().parent
WORKERS = 2
TARGET_OFFSET_DEG = (20, -20, 20, -20, 20, 20, 20)


def panda_spec(draws: int = 200) -> SweepSpec:
    """The issue's sweep: Panda, +-10 % masses, 0-1 kg at the tool frame, 3 s at 1 ms."""
    robot = ivsrc.load_robot("panda")
    target = robot.theta_ref + np.deg2rad(TARGET_OFFSET_DEG)
    scenario = ivsrc.Scenario(robot=ivsrc.RobotSpec("panda"),
                              theta0=tuple(robot.theta_ref.tolist()),
                              reference=ivsrc.ConstantReference(target), duration=3.0, h=0.001)
    return SweepSpec(scenario, (Dimension("mass_error", -0.1, 0.1),
                                Dimension("payload", 0.0, 1.0)),
                     payload_frame=robot.tip_frame, draws=draws, eps1=math.radians(0.05))


def _short(spec: SweepSpec) -> SweepSpec:
    """The spec with 10 ms runs (to start workers and load kernels)."""
    return replace(spec, scenario=replace(spec.scenario, duration=0.01))


def run(kind: str, spec: SweepSpec, out: Path) -> tuple[float, float]:
    """(start-up, sweep) wall times [s]: start-up is the executor's, and one tiny draw per worker
    (imports, the robot, compiled kernels), which a longer sweep pays once."""
    start = time.perf_counter()
    executor, close = make_executor(kind, 1 if kind == "serial" else WORKERS)
    try:
        warm = replace(_short(spec), draws=2 * WORKERS)
        for fut in [executor.submit(run_draw, warm, i, [0.0, 0.0]) for i in range(2 * WORKERS)]:
            fut.result()
        ready = time.perf_counter()
        sweep(spec, out, executor=executor)
    finally:
        close()
    return ready - start, time.perf_counter() - ready


def _spin(n: int) -> int:
    total = 0
    for i in range(n):
        total += i * i
    return total


def machine_ceiling(n: int = 20_000_000) -> float:
    """The machine's own efficiency for 2 CPU-bound processes right now (pure Python)."""
    start = time.perf_counter()
    for _ in range(WORKERS):
        _spin(n)
    serial = time.perf_counter() - start
    with ProcessPoolExecutor(WORKERS, mp_context=multiprocessing.get_context("spawn")) as pool:
        list(pool.map(_spin, [1000] * WORKERS))  # started
        start = time.perf_counter()
        list(pool.map(_spin, [n] * WORKERS))
        parallel = time.perf_counter() - start
    return serial / (WORKERS * parallel)


def _in_a_row(spec: SweepSpec, indices: list[int], values: list[list[float]]) -> float:
    start = time.perf_counter()
    for i, v in zip(indices, values, strict=True):
        run_draw(spec, i, v)
    return time.perf_counter() - start


def workload_ceiling(spec: SweepSpec, draws: int = 40) -> float:
    """The machine's efficiency for this very work: ``draws`` draws in one process, against
    the same draws in each of 2 processes at once (one task each, no executor round trips)."""
    pts = points(spec)[:draws].tolist()
    with ProcessPoolExecutor(WORKERS, mp_context=multiprocessing.get_context("spawn")) as pool:
        list(pool.map(_in_a_row, [_short(spec)] * WORKERS,
                      [[0]] * WORKERS, [[pts[0]]] * WORKERS))  # started, kernels loaded
        one = pool.submit(_in_a_row, spec, list(range(draws)), pts).result()
        both = [pool.submit(_in_a_row, spec, list(range(draws)), pts) for _ in range(WORKERS)]
        start = time.perf_counter()
        [f.result() for f in both]
        together = time.perf_counter() - start
    return one / together


def gain_sweep(draws: int = 128) -> dict[str, float]:
    """A kx1 sweep on Panda (+10 % masses): batched tasks against the same draws one by one,
    serially, and the largest difference of the table's deviation column."""
    robot = ivsrc.load_robot("panda")
    spec = replace(panda_spec(draws), dimensions=(Dimension("mass_error", 0.1, 0.1),
                                                  Dimension("kx1", 10.0, 60.0)))
    pts = points(spec)
    run_draws(spec, [0, 1], [pts[0].tolist(), pts[1].tolist()])  # kernels loaded
    start = time.perf_counter()
    batched = [rec for task in tasks(spec, pts, range(draws))
               for rec in run_draws(spec, list(task.draws), [pts[i].tolist() for i in task.draws])]
    t_batch = time.perf_counter() - start
    start = time.perf_counter()
    alone = [run_draw(spec, i, pts[i].tolist()) for i in range(draws)]
    t_alone = time.perf_counter() - start
    diff = max(abs(a - b) for x, y in zip(batched, alone, strict=True)
               for a, b in zip(x["max_deviation_deg"], y["max_deviation_deg"], strict=True))
    del robot
    return {"draws": draws, "batched_s": t_batch, "alone_s": t_alone, "max_diff_deg": diff}


def main() -> int:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    gains = gain_sweep()
    spec = panda_spec()
    ceiling = machine_ceiling()
    work = workload_ceiling(spec)
    with tempfile.TemporaryDirectory() as tmp:
        times = {kind: run(kind, spec, Path(tmp) / kind) for kind in ("serial", "process", "dask")}
        texts = {kind: (Path(tmp) / kind / "sweep.csv").read_bytes() for kind in times}
    same = texts["serial"] == texts["process"] == texts["dask"]
    lines = ["# Sweep: Panda, 200 draws, on every executor", "",
             f"Masses +-10 %, payload 0-1 kg at {spec.payload_frame}, 3 s at 1 ms per draw "
             f"(`benchmarks/sweep.py`); {WORKERS} workers. Efficiency: serial sweep time / "
             f"({WORKERS} x parallel sweep time), after start-up.", "",
             "| executor | start-up [s] | sweep [s] | efficiency against serial |",
             "|---|---|---|---|"]
    for kind, (up, t) in times.items():
        eff = times["serial"][1] / (t * (1 if kind == "serial" else WORKERS))
        lines.append(f"| {kind} | {up:.2f} | {t:.2f} | {eff:.0%} |")
    lines += ["", f"The machine's own ceiling in the same run (two CPU-bound pure-Python "
              f"processes against one): {ceiling:.0%}; for this work (40 of these draws in "
              f"each of two processes at once, against one): {work:.0%}.", "",
              f"sweep.csv byte-identical on all three: {same}", "",
              f"**Gain sweep, batched** ({gains['draws']} draws of kx1 in [10, 60] 1/s on one "
              "true model, +10 % masses; serial, one process): batched tasks of up to 32 draws "
              f"{gains['batched_s']:.2f} s, the same draws one by one {gains['alone_s']:.2f} s "
              f"({gains['alone_s'] / gains['batched_s']:.1f}x); largest difference of "
              f"max |q - q_s*|: {gains['max_diff_deg']:.1e} deg."]
    (HERE / "sweep.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

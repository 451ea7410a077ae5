"""A batch of Panda loops on one model against the batched floor, and against the single loop.

256 Panda loops share one true model (+10 % masses, the URDF's damping) and differ in their
gains and targets (kx1 from 10 to 60 1/s, every joint moving 0.3-0.8 rad), 3 s at 1 ms.

- **Floor**: per sample, 4 ``pin.abaInParallel`` (the RK4 stages) and 1 ``pin.rneaInParallel``
  (the observer's ``J_N x``) on the same ``(7, 256)`` arrays: what a batched loop cannot avoid.
- **Batch**: :func:`ivsrc.simulate_batch`, results (predictions included) built.
- **Single**: :func:`ivsrc.simulate` one loop after another, on the first ``SINGLE`` of them.

Runs alternate (floor, batch) ``REPEATS`` times so the machine's drift hits both alike; the
ratio is the median of the per-pair ratios. Also checks the batch against the single loops
(largest difference of ``theta``, ``v``, ``tau``).

Run: ``python benchmarks/batch.py`` (about 2 minutes on 2 cores); writes batch.md and batch.json.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import ivsrc
from ivsrc._cores import default_workers

HERE = Path(__file__).resolve().parent
ARMS, DURATION, H, REPEATS, SINGLE = 256, 3.0, 0.001, 7, 16


def loops(robot: ivsrc.Robot, arms: int) -> list[ivsrc.IVSRC]:
    """The batch's controllers: gains and targets differ, the model is the same."""
    rng = np.random.default_rng(0)
    return [ivsrc.IVSRC(robot, robot.theta_ref + rng.uniform(0.3, 0.8, robot.nv),
                        surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), h=H,
                        kx1=float(k)) for k in np.linspace(10.0, 60.0, arms)]


def floor(plant: ivsrc.PinocchioPlant, arms: int, samples: int, threads: int) -> float:
    """Wall time [s] of the batched floor loop (4 abaInParallel + 1 rneaInParallel a sample)."""
    model = plant.model
    pool, inertial = pin.ModelPool(model, threads), pin.ModelPool(model, threads)
    # States and torques of the size a motion has (zeros would flatter the floor: ABA's
    # trigonometry and products cost less there).
    rng = np.random.default_rng(1)
    q = plant.robot.theta_ref[:, None] + rng.uniform(0.0, 0.8, (model.nv, arms))
    v, tau = rng.uniform(-1.0, 1.0, (model.nv, arms)), rng.uniform(-20, 20, (model.nv, arms))
    a, out = np.zeros((model.nv, arms)), np.zeros((model.nv, arms))
    start = time.perf_counter()
    for _ in range(samples):
        for _ in range(4):
            pin.abaInParallel(threads, pool, q, v, tau, a)
        pin.rneaInParallel(threads, inertial, q, v, a, out)
    return time.perf_counter() - start


def batch(plant: ivsrc.PinocchioPlant, robot: ivsrc.Robot, arms: int, duration: float
          ) -> tuple[float, list[ivsrc.SimulationResult]]:
    ctrls = loops(robot, arms)
    start = time.perf_counter()
    res = ivsrc.simulate_batch(plant, ctrls, robot.theta_ref, duration)
    return time.perf_counter() - start, [r for r in res if isinstance(r, ivsrc.SimulationResult)]


def main() -> None:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    quick = "--quick" in sys.argv
    arms, repeats, single = (8, 1, 2) if quick else (ARMS, REPEATS, SINGLE)
    duration = 0.1 if quick else DURATION
    robot = ivsrc.load_robot("panda")
    plant = ivsrc.PinocchioPlant(robot, ivsrc.ParameterSet(mass_scale=1.1))
    threads, samples = default_workers(), int(round(duration / H))
    batch(plant, robot, 4, 0.01)  # compiled kernels loaded
    pairs = []
    for _ in range(repeats):
        f = floor(plant, arms, samples, threads)
        b, res = batch(plant, robot, arms, duration)
        pairs.append((f, b))
        del res
    b, res = batch(plant, robot, arms, duration)
    ctrls = loops(robot, arms)[:single]
    start = time.perf_counter()
    alone = [ivsrc.simulate(ivsrc.PinocchioPlant(robot, plant.parameters), c, robot.theta_ref,
                            duration) for c in ctrls]
    t_single = (time.perf_counter() - start) / single
    diff = {k: max(float(np.max(np.abs(getattr(r, k) - getattr(s, k))))
                   for r, s in zip(res[:single], alone, strict=True))
            for k in ("theta", "v", "tau", "theta_pred")}
    out = summary(pairs, arms, samples, threads, t_single, diff)
    if not quick:
        (HERE / "batch.json").write_text(json.dumps(out, indent=2) + "\n")
        (HERE / "batch.md").write_text(markdown(out))
    print(markdown(out))


def summary(pairs: list[tuple[float, float]], arms: int, samples: int, threads: int,
            t_single: float, diff: dict[str, float]) -> dict:
    per = [(f / (arms * samples) * 1e6, b / (arms * samples) * 1e6) for f, b in pairs]
    return {"machine": f"{platform.machine()}, {threads} threads, Python "
                       f"{platform.python_version()}, pin {pin.__version__}",
            "arms": arms, "samples": samples,
            "floor_us_per_arm_sample": statistics.median(p[0] for p in per),
            "batch_us_per_arm_sample": statistics.median(p[1] for p in per),
            "batch_share_of_floor_speed": statistics.median(f / b for f, b in pairs),
            "batch_real_time_factor": statistics.median(
                arms * samples * H / b for _, b in pairs),
            "single_s_per_loop": t_single,
            "single_us_per_sample": t_single / samples * 1e6,
            "batch_speedup_over_single": statistics.median(
                t_single * arms / b for _, b in pairs),
            "max_difference_batch_vs_single": diff}


def markdown(o: dict) -> str:
    d = o["max_difference_batch_vs_single"]
    return (f"# Batch: {o['arms']} Panda loops on one model, {o['samples']} samples\n\n"
            f"Machine: {o['machine']}. Median of paired runs (floor, batch).\n\n"
            "| loop | us per arm and sample | real-time factor per arm |\n|---|---|---|\n"
            f"| batched floor (4 abaInParallel + 1 rneaInParallel) | "
            f"{o['floor_us_per_arm_sample']:.2f} | {1e3 / o['floor_us_per_arm_sample']:.0f} |\n"
            f"| simulate_batch | {o['batch_us_per_arm_sample']:.2f} | "
            f"{o['batch_real_time_factor']:.0f} |\n"
            f"| simulate, one loop after another | {o['single_us_per_sample']:.2f} | "
            f"{1e3 / o['single_us_per_sample']:.0f} |\n\n"
            f"simulate_batch runs at {100 * o['batch_share_of_floor_speed']:.0f} % of the "
            f"floor's speed, {o['batch_speedup_over_single']:.1f}x the single loop.\n\n"
            f"Largest difference, batch against single loop: theta {d['theta']:.1e} rad, "
            f"v {d['v']:.1e} rad/s, tau {d['tau']:.1e} N m, prediction {d['theta_pred']:.1e} "
            "rad.\n")


if __name__ == "__main__":
    main()

"""ivsrc benchmarks: controller step, closed loop, DOF scaling, memory.

    python benchmarks/run.py            # full run, writes benchmarks/results.{json,md}
    python benchmarks/run.py --quick    # smoke run (CI): every benchmark, few repeats

Every timing is the median of repeated runs after a warm-up, with the
spread (min and max) beside it; ratios compare numbers from the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_H, PAPER_TARGET
from ivsrc.control.baselines import ComputedTorque, PDGravity
from ivsrc.control.jerk_limited import JerkLimitedReference
from ivsrc.control.reference import QuinticReference
from ivsrc.outputs import write_text_atomic

sys.path.insert(0, str(Path(__file__).parent))
from chain import chain_urdf  # noqa: E402

DEG = 180.0 / np.pi
PANDA_MOVES = np.array([0.5, 0.4, -0.6, 0.3, 0.7, -0.5, 0.8])
UR5_MOVES = np.array([0.5, -0.4, 0.6, 0.3, -0.7, 0.8])


def timed(fn, repeats: int, warmup: int = 1) -> dict:
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return {"median": statistics.median(samples), "min": min(samples), "max": max(samples),
            "repeats": repeats}


def controllers(robot: ivsrc.Robot, target: np.ndarray, h: float) -> dict:
    surfaces = ivsrc.surfaces_from_poles(6.0, robot.nv)
    m = np.diag(ivsrc.TimeDelayObserver(robot.model, h).inertia(robot.q_ref))
    start = robot.theta_ref
    waypoints = QuinticReference([0.0, 1.0, 2.0, 3.0], [start, target, start + 0.1, start])
    return {
        "IVSRC (J_N at q, every step)": ivsrc.IVSRC(robot, target, surfaces=surfaces, h=h),
        "IVSRC tracking waypoints": ivsrc.IVSRC(robot, waypoints, surfaces=surfaces, h=h),
        "IVSRC (J_N frozen)": ivsrc.IVSRC(robot, target, surfaces=surfaces, h=h,
                                          frozen_inertia_at=robot.theta_ref),
        "computed torque (one rnea)": ComputedTorque(robot, target, kp=36.0, kd=12.0, h=h),
        "PD + gravity": PDGravity(robot, target, kp=36.0 * m, kd=12.0 * m, h=h),
    }


def step_benchmark(robot: ivsrc.Robot, steps: int, repeats: int) -> dict:
    """Microseconds per controller step on a fixed cycle of measurements."""
    rng = np.random.default_rng(0)
    q0 = robot.q_ref
    qs = [robot.configuration(robot.theta_ref + 0.2 * rng.normal(size=robot.nv))
          for _ in range(64)]
    vs = [0.3 * rng.normal(size=robot.nv) for _ in range(64)]
    target = robot.theta_ref + 0.3
    out = {}
    times = (np.arange(steps) * PAPER_H).tolist()
    for name, ctrl in controllers(robot, target, PAPER_H).items():
        ctrl.reset(q0, np.zeros(robot.nv))

        def run(ctrl=ctrl) -> None:
            # Sample times as a loop gives them: a tracking controller reads its
            # reference at each (regulators ignore t).
            ctrl.reset(q0, np.zeros(robot.nv))
            step = ctrl.step
            for k in range(steps):
                step(times[k], qs[k & 63], vs[k & 63])

        t = timed(run, repeats)
        out[name] = {k: (v / steps * 1e6 if k != "repeats" else v) for k, v in t.items()}
    base = out["computed torque (one rnea)"]["median"]
    for v in out.values():
        v["ratio_to_computed_torque"] = v["median"] / base
    out["IVSRC tracking waypoints"]["ratio_to_regulation"] = (
        out["IVSRC tracking waypoints"]["median"] / out["IVSRC (J_N at q, every step)"]["median"])
    return out


def closed_loop(robot: ivsrc.Robot, q0, target, truth, h: float, duration: float,
                substeps: int, repeats: int, limited: bool = False, sensor=None,
                observer=None) -> dict:
    def run():
        ref = target() if callable(target) else target  # a fresh reference, sampled anew
        obs = None if observer is None else observer(robot.model, h)
        ctrl = ivsrc.IVSRC(robot, ref, surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), h=h,
                           observer=obs)
        actuator = ivsrc.TorqueLimit.from_robot(robot) if limited else None
        return ivsrc.simulate(ivsrc.PinocchioPlant(robot, truth), ctrl, q0, duration,
                              substeps=substeps, actuator=actuator, sensor=sensor)

    res = run()
    t = timed(run, repeats, warmup=0)
    return {"wall_s": t, "real_time_factor": duration / t["median"], "h": h,
            "duration": duration, "substeps": substeps, "torque_limits": limited,
            "saturated": bool(res.saturated.any()),
            "max_deviation_deg": (res.max_deviation * DEG).tolist()}


def floor_loop(robot: ivsrc.Robot, truth: ivsrc.ParameterSet, samples: int) -> float:
    """Wall time [s] of the floor: per sample 4 ``pin.aba`` (RK4) + 1 ``pin.rnea`` (the
    observer), single calls from Python on a state of a motion's size, nothing else."""
    import pinocchio as pin

    plant = ivsrc.PinocchioPlant(robot, truth)
    m, d, aba, rnea = plant.model, plant.data, pin.aba, pin.rnea
    rng = np.random.default_rng(1)
    q = robot.configuration(robot.theta_ref + rng.uniform(0.0, 0.8, robot.nv))
    v, tau = rng.uniform(-1.0, 1.0, robot.nv), rng.uniform(-20.0, 20.0, robot.nv)
    start = time.perf_counter()
    for _ in range(samples):
        aba(m, d, q, v, tau)
        aba(m, d, q, v, tau)
        aba(m, d, q, v, tau)
        aba(m, d, q, v, tau)
        rnea(m, d, q, v, tau)
    return time.perf_counter() - start


def against_floor(robot: ivsrc.Robot, q0, target, truth, h: float, duration: float,
                  repeats: int) -> dict:
    """The single loop against the floor loop, alternated so drift hits both alike."""
    samples = int(round(duration / h))
    floor_loop(robot, truth, 100)
    pairs = []
    for _ in range(repeats):
        f = floor_loop(robot, truth, samples)
        ctrl = ivsrc.IVSRC(robot, target, surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), h=h)
        start = time.perf_counter()
        ivsrc.simulate(ivsrc.PinocchioPlant(robot, truth), ctrl, q0, duration)
        pairs.append((f, time.perf_counter() - start))
    return {"floor_real_time_factor": duration / statistics.median(p[0] for p in pairs),
            "loop_real_time_factor": duration / statistics.median(p[1] for p in pairs),
            "loop_over_floor": statistics.median(b / a for a, b in pairs), "h": h}


def fit_exponent(n: list[int], t: list[float]) -> float:
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def memory_benchmark(quick: bool) -> dict:
    """Peak resident memory [MB] of a 10 s Panda simulation, then of its recording."""
    duration = 1.0 if quick else 10.0
    code = f"""
import resource, sys, numpy as np, ivsrc
from ivsrc.viz.recording import record
p = ivsrc.load_robot("panda"); q0 = p.theta_ref
c = ivsrc.IVSRC(p, q0 + np.array({PANDA_MOVES.tolist()}),
                surfaces=ivsrc.surfaces_from_poles(6, 7), h=0.001)
r = ivsrc.simulate(ivsrc.PinocchioPlant(p, ivsrc.ParameterSet.from_errors(0.1)), c, q0, {duration})
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, flush=True)
if sys.argv[1] == "record":
    record(r, p, sys.argv[2])
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, flush=True)
"""
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([sys.executable, "-c", code, "record", os.path.join(tmp, "r.html")],
                             capture_output=True, text=True, check=True).stdout.split()
        size = os.path.getsize(os.path.join(tmp, "r.html"))
    return {"duration_s": duration, "h": 0.001, "peak_rss_after_simulation_mb": float(out[0]),
            "peak_rss_after_recording_mb": float(out[1]), "recording_mb": size / 1e6}


def markdown(res: dict) -> str:
    m = res["machine"]
    lines = [f"Machine: {m['processor'] or m['machine']}, {m['cpus']} CPUs, Python "
             f"{m['python']}, numpy {m['numpy']}, pin {m['pin']}; {res['date']}"
             f"{' (quick run)' if res['quick'] else ''}.", "",
             "### Controller step [us per step], median (min-max)", "",
             "| robot | " + " | ".join(next(iter(res["step"].values()))) + " |",
             "|---|" + "---|" * len(next(iter(res["step"].values())))]
    for robot, row in res["step"].items():
        cells = [f"{v['median']:.1f} ({v['min']:.1f}-{v['max']:.1f}), "
                 f"x{v['ratio_to_computed_torque']:.2f}" for v in row.values()]
        lines.append(f"| {robot} | " + " | ".join(cells) + " |")
    track = ", ".join(f"{r} x{row['IVSRC tracking waypoints']['ratio_to_regulation']:.2f}"
                      for r, row in res["step"].items())
    lines += ["", "x: ratio to the computed-torque step in the same run. Tracking quintic "
              f"waypoints against regulation, same run: {track}.", "",
              "### Closed loop", "",
              "| case | h [s] | RK4 steps/sample | wall [s] median (min-max) | real-time factor "
              "| max abs(q - q_s*) [deg] | wall / Panda regulation, no limits |",
              "|---|---|---|---|---|---|---|"]
    base = res["closed_loop"]["panda +10 %, 3 s"]["wall_s"]["median"]
    for name, c in res["closed_loop"].items():
        w = c["wall_s"]
        lines.append(f"| {name} | {c['h']} | {c['substeps']} | {w['median']:.4f} "
                     f"({w['min']:.4f}-{w['max']:.4f}) | {c['real_time_factor']:.1f} | "
                     f"{max(c['max_deviation_deg']):.4f} | "
                 + (f"{w['median'] / base:.3f} |" if name.startswith("panda") else "- |"))
    lines += ["", "### The single loop against the floor", "",
              "Floor: per sample 4 `pin.aba` + 1 `pin.rnea`, single calls from Python, nothing "
              "else; paired runs, median.", "",
              "| case | h [s] | floor real-time factor | loop real-time factor "
              "| loop / floor |", "|---|---|---|---|---|"]
    for name, c in res["against_floor"].items():
        lines.append(f"| {name} | {c['h']} | {c['floor_real_time_factor']:.1f} | "
                     f"{c['loop_real_time_factor']:.1f} | {c['loop_over_floor']:.2f} |")
    s = res["scaling"]
    lines += ["", "### Scaling with DOF (generated chains)", "",
              "| DOF | IVSRC step [us] | computed torque step [us] "
              "| closed loop 1 s at 1 ms [s] |",
              "|---|---|---|---|"]
    for i, n in enumerate(s["dof"]):
        lines.append(f"| {n} | {s['ivsrc_step_us'][i]:.1f} | {s['ct_step_us'][i]:.1f} | "
                     f"{s['closed_loop_s'][i]:.4f} |")
    lines += ["", "Fitted exponents (time ~ DOF^p): IVSRC step p = "
              f"{s['exponent_ivsrc_step']:.2f}, "
              f"computed torque step p = {s['exponent_ct_step']:.2f}, closed loop p = "
              f"{s['exponent_closed_loop']:.2f}.", "",
              "### Memory", ""]
    mem = res["memory"]
    lines.append(f"Panda, {mem['duration_s']:g} s at h = 1 ms: peak RSS "
                 f"{mem['peak_rss_after_simulation_mb']:.0f} MB after the simulation, "
                 f"{mem['peak_rss_after_recording_mb']:.0f} MB after recording it "
                 f"({mem['recording_mb']:.1f} MB file).")
    return "\n".join(lines) + "\n"


def main() -> None:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: few steps and repeats")
    parser.add_argument("--out", default=str(Path(__file__).parent), help="output folder")
    args = parser.parse_args()
    quick = args.quick
    steps, reps = (200, 2) if quick else (2000, 9)
    res: dict = {"quick": quick, "date": time.strftime("%Y-%m-%d"),
                 "machine": {"machine": platform.machine(), "processor": platform.processor(),
                             "cpus": os.cpu_count(), "python": platform.python_version(),
                             "numpy": np.__version__,
                             "pin": __import__("pinocchio").__version__}}
    with tempfile.TemporaryDirectory() as tmp:
        chain30 = ivsrc.load_robot(chain_urdf(30, Path(tmp) / "chain30.urdf"))
        robots = {"two_link": ivsrc.load_robot("two_link"), "ur5": ivsrc.load_robot("ur5"),
                  "panda": ivsrc.load_robot("panda"), "chain30": chain30}
        res["step"] = {name: step_benchmark(r, steps, reps) for name, r in robots.items()}

        two, panda = robots["two_link"], robots["panda"]
        dur = 0.5 if quick else 3.0
        res["closed_loop"] = {
            "two_link case 1, 3 s": closed_loop(two, [0, 0], np.array(PAPER_TARGET),
                                                ivsrc.ParameterSet(), PAPER_H, dur, 1, reps),
            "panda +10 %, 3 s": closed_loop(panda, panda.theta_ref,
                                            panda.theta_ref + PANDA_MOVES,
                                            ivsrc.ParameterSet.from_errors(0.1), 0.001, dur, 1,
                                            reps),
            "panda +10 %, 3 s, URDF torque limits (not reached)": closed_loop(
                panda, panda.theta_ref, panda.theta_ref + PANDA_MOVES,
                ivsrc.ParameterSet.from_errors(0.1), 0.001, dur, 1, reps, limited=True),
            "panda +10 %, 3 s, tracking jerk-limited waypoints": closed_loop(
                panda, panda.theta_ref, lambda: JerkLimitedReference.from_robot(
                    panda, [panda.theta_ref, panda.theta_ref + PANDA_MOVES,
                            panda.theta_ref + 0.5 * PANDA_MOVES], 5.0, 50.0),
                ivsrc.ParameterSet.from_errors(0.1), 0.001, dur, 1, reps),
            "panda +10 %, 3 s, 4 RK4 steps": closed_loop(
                panda, panda.theta_ref, panda.theta_ref + PANDA_MOVES,
                ivsrc.ParameterSet.from_errors(0.1), 0.001, dur, 4, max(2, reps // 3)),
            # The URDF's damping (0.003 N m s/rad) is applied by default; this row is without.
            "panda +10 %, 3 s, no friction": closed_loop(
                panda, panda.theta_ref, panda.theta_ref + PANDA_MOVES,
                ivsrc.ParameterSet.from_errors(0.1, viscous=0.0), 0.001, dur, 1, reps),
            "two_link case 2, Coulomb 1 + viscous 0.5, 3 s": closed_loop(
                two, [0, 0], np.array(PAPER_TARGET),
                ivsrc.ParameterSet.from_errors(0.1, viscous=0.5, coulomb=1.0), PAPER_H, dur, 1,
                max(2, reps // 3)),
            "two_link case 2, h = 1 ms, 17-bit encoders, filtered observer, 3 s": closed_loop(
                two, [0, 0], np.array(PAPER_TARGET), ivsrc.ParameterSet.from_errors(0.1), 0.001,
                dur, 1, reps, sensor=ivsrc.JointSensor(two, counts=2**17, velocity="difference"),
                observer=lambda m, h: ivsrc.FilteredTimeDelayObserver(m, h, 20.0)),
        }
        res["against_floor"] = {
            "two_link case 1, 3 s": against_floor(two, np.zeros(2), np.array(PAPER_TARGET),
                                                  ivsrc.ParameterSet(), PAPER_H, dur, reps),
            "panda +10 %, 3 s": against_floor(panda, panda.theta_ref,
                                              panda.theta_ref + PANDA_MOVES,
                                              ivsrc.ParameterSet.from_errors(0.1), 0.001, dur,
                                              reps)}
        dofs = [2, 4, 8, 16, 30]
        scaling = {"dof": dofs, "ivsrc_step_us": [], "ct_step_us": [], "closed_loop_s": []}
        for n in dofs:
            r = ivsrc.load_robot(chain_urdf(n, Path(tmp) / f"chain{n}.urdf"))
            st = step_benchmark(r, steps, reps)
            scaling["ivsrc_step_us"].append(st["IVSRC (J_N at q, every step)"]["median"])
            scaling["ct_step_us"].append(st["computed torque (one rnea)"]["median"])
            # 0.1 rad per joint: with 0.3 rad the 30-link chain diverges (see README).
            cl = closed_loop(r, r.theta_ref, r.theta_ref + 0.1, ivsrc.ParameterSet(),
                             0.001, 0.2 if quick else 1.0, 1, max(2, reps // 3))
            scaling["closed_loop_s"].append(cl["wall_s"]["median"])
        scaling["exponent_ivsrc_step"] = fit_exponent(dofs, scaling["ivsrc_step_us"])
        scaling["exponent_ct_step"] = fit_exponent(dofs, scaling["ct_step_us"])
        scaling["exponent_closed_loop"] = fit_exponent(dofs, scaling["closed_loop_s"])
        res["scaling"] = scaling
    res["memory"] = memory_benchmark(quick)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "results.json", json.dumps(res, indent=2) + "\n")
    write_text_atomic(out / "results.md", markdown(res))
    print(markdown(res))


if __name__ == "__main__":
    main()

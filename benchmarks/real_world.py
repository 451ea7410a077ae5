"""Real joints and real sensors, measured: the numbers behind docs/friction.md and docs/sensors.md.

    python benchmarks/real_world.py     # about a minute; writes real_world.{json,md} here
                                        # and docs/figures/noise_tradeoff.png

1. Friction on two_link case 2 (h = 2 ms): the paper's gains under dry friction
   and under the tanh law, and gains from ``design`` with Coulomb 1 N m and
   viscous 0.5 N m s/rad in the box.
2. The tanh law's sub-steps under stiff Coulomb friction against a reference
   with 40x more of them.
3. The noise trade-off on two_link case 2 with 17-bit encoders and
   backward-difference velocity at h = 1 ms: torque noise and deviation over
   the filtered observer's velocity and disturbance bandwidths, with the
   noise gain's prediction beside the simulation (and a figure).
4. Panda (+10 %, h = 1 ms) picking up 1 kg at 1.0 s of a 3 s motion.
"""

from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

import ivsrc
import ivsrc.sim.plant as plant_module
from ivsrc.constants import (
    PAPER_EPS1,
    PAPER_H,
    PAPER_TARGET,
)
from ivsrc.outputs import write_text_atomic

DEG = 180.0 / math.pi
FRICTION = {"viscous": 0.5, "coulomb": 1.0}
COUNTS = 2**17
PANDA_MOVES = np.array([0.5, 0.4, -0.6, 0.3, 0.7, -0.5, 0.8])
FIGURE = Path(__file__).resolve().parent.parent / "docs" / "figures" / "noise_tradeoff.png"
BANDWIDTHS = [math.inf, 200.0, 100.0, 50.0, 30.0, 20.0, 10.0, 5.0]


def _case2(h: float = PAPER_H, **changes) -> ivsrc.Scenario:
    """two_link case 2 (+10 % masses), the paper's gains, 3 s at ``h``; fields replaced."""
    return replace(ivsrc.Scenario(truth=ivsrc.ParameterSet.from_errors(0.1), h=h), **changes)


def _gains(report: ivsrc.DesignReport) -> ivsrc.IVSRCSpec:
    return ivsrc.IVSRCSpec(kx1=tuple(report.kx1), kx2=tuple(report.kx2),
                           delta=tuple(report.delta))


def friction() -> dict:
    """Coulomb 1 + viscous 0.5 on case 2: the paper's gains under both laws, and a design."""
    truth = ivsrc.ParameterSet.from_errors(0.1, **FRICTION)
    runs = {law: _case2(truth=truth, plant=ivsrc.PinocchioPlantSpec(friction_model=law)).run()
            for law in ("exact", "tanh")}
    report = ivsrc.design(ivsrc.Scenario(), eps1=PAPER_EPS1,
                          uncertainty=ivsrc.UncertaintySet(mass_error=0.1, **FRICTION))
    designed = _case2(truth=truth, controller=_gains(report)).run()
    return {"paper_max_deviation_deg": (runs["exact"].max_deviation * DEG).tolist(),
            "paper_tanh_max_deviation_deg": (runs["tanh"].max_deviation * DEG).tolist(),
            "paper_final_error_deg": (runs["exact"].final_error * DEG).tolist(),
            "paper_tanh_final_error_deg": (runs["tanh"].final_error * DEG).tolist(),
            "designed": {"kx1": report.kx1, "kx2": report.kx2, "delta": report.delta},
            "designed_max_deviation_deg": (designed.max_deviation * DEG).tolist(),
            "plant_substeps": runs["exact"].settings["plant_substeps"],
            "plant_substeps_tanh": runs["tanh"].settings["plant_substeps"]}


def substeps() -> dict:
    """The tanh law's sub-steps on the same run, against 40x more of them."""
    truth = ivsrc.ParameterSet.from_errors(0.1, **FRICTION)
    tanh = ivsrc.PinocchioPlantSpec(friction_model="tanh")
    out, ref, default = {}, None, plant_module.STIFF_STEP
    try:
        for step in (0.05, 0.5, 1.0, 2.0, 2.7):
            plant_module.STIFF_STEP = step
            res = _case2(truth=truth, plant=tanh).run()
            ref = res.theta if ref is None else ref
            out[str(step)] = {"substeps": res.settings["plant_substeps"],
                              "max_abs_theta_minus_finest_deg":
                                  float(np.max(np.abs(res.theta - ref)) * DEG)}
    finally:
        plant_module.STIFF_STEP = default
    return out


def _observer(bandwidth: float, disturbance: float) -> ivsrc.ObserverSpec:
    if math.isinf(bandwidth) and math.isinf(disturbance):
        return ivsrc.TDEObserverSpec()
    return ivsrc.FilteredObserverSpec(bandwidth, disturbance_bandwidth=disturbance)


def tradeoff() -> list[dict]:
    sensor = ivsrc.JointSensorSpec(counts=COUNTS, velocity="difference")
    rows = []
    for disturbance in (math.inf, 50.0):
        for bw in BANDWIDTHS:
            scenario = _case2(0.001, sensor=sensor, observer=_observer(bw, disturbance))
            parts = scenario.build()
            res = scenario.run(parts=parts)
            gain = ivsrc.noise_gain(scenario, PAPER_TARGET)
            rows.append({"bandwidth_hz": bw, "disturbance_bandwidth_hz": disturbance,
                         "torque_noise": res.torque_noise.tolist(),
                         "predicted_torque_noise": gain.for_sensor(parts.sensor).tolist(),
                         "max_deviation_deg": (res.max_deviation * DEG).tolist()})
    return rows


class LowPassVelocity(ivsrc.JointSensor):
    """The encoder's differenced velocity through a plain first-order low-pass (for contrast)."""

    def __init__(self, robot: ivsrc.Robot, bandwidth: float, h: float, **kwargs) -> None:
        super().__init__(robot, **kwargs)
        self.gain = 1.0 - math.exp(-2.0 * math.pi * bandwidth * h)
        self._v: np.ndarray | None = None

    def reset(self) -> None:
        super().reset()
        self._v = None

    def measure(self, t, q, v):
        q_m, v_m = super().measure(t, q, v)
        self._v = v_m.copy() if self._v is None else self._v + self.gain * (v_m - self._v)
        return q_m, self._v.copy()


def plain_low_pass() -> list[dict]:
    robot = ivsrc.load_robot("two_link")
    rows = []
    for bw in (100.0, 50.0, 20.0):
        sensor = LowPassVelocity(robot, bw, 0.001, counts=COUNTS, velocity="difference")
        res = _case2(0.001, sensor=sensor).run()
        rows.append({"bandwidth_hz": bw, "torque_noise": res.torque_noise.tolist(),
                     "max_deviation_deg": (res.max_deviation * DEG).tolist()})
    return rows


def white_noise() -> list[dict]:
    """Gaussian velocity noise 0.01 rad/s (seeds 0-4): the noise gain's prediction and the runs."""
    rows = []
    for bw in (math.inf, 20.0):
        base = _case2(0.001, observer=_observer(bw, math.inf))
        gain = ivsrc.noise_gain(base, PAPER_TARGET)
        sims = [replace(base, sensor=ivsrc.JointSensorSpec(noise_v=0.01), seed=seed).run()
                .torque_noise[0] for seed in range(5)]
        rows.append({"bandwidth_hz": bw, "predicted_joint1": float(gain.torque_noise(
            noise_v=0.01)[0]), "simulated_joint1_seeds_0_4": sims})
    return rows


def panda_payload() -> dict:
    panda = ivsrc.load_robot("panda")
    truth = ivsrc.ParameterSet.from_errors(0.1)
    target = panda.theta_ref + PANDA_MOVES
    base = ivsrc.Scenario(robot=ivsrc.RobotSpec("panda"), theta0=tuple(panda.theta_ref.tolist()),
                          reference=ivsrc.ConstantReference(target), h=0.001)
    out = {}
    for label, schedule in (("no payload", ((0.0, truth),)),
                            ("1 kg from 1.0 s", ((0.0, truth), (1.0, ivsrc.ParameterSet.from_errors(
                                0.1, payload=1.0))))):
        res = replace(base, truth=ivsrc.ParameterSchedule(schedule)).run()
        out[label] = {"max_deviation_deg": (res.max_deviation * DEG).tolist(),
                      "final_error_deg": (res.final_error * DEG).tolist(),
                      "finite": bool(np.isfinite(res.tau).all())}
    return out


def _figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for dist, marker in ((math.inf, "o-"), (50.0, "s--")):
        sel = [r for r in rows if r["disturbance_bandwidth_hz"] == dist]
        ax.plot([max(r["max_deviation_deg"]) for r in sel], [r["torque_noise"][0] for r in sel],
                marker, label="velocity filter only" if math.isinf(dist)
                else "and a 50 Hz disturbance filter")
        for r in sel:
            name = (f"{r['bandwidth_hz']:g} Hz" if not math.isinf(r["bandwidth_hz"])
                    else "paper" if math.isinf(dist) else "no velocity filter")
            ax.annotate(name,
                        (max(r["max_deviation_deg"]), r["torque_noise"][0]), fontsize=7,
                        xytext=(4, 2), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.axhline(0.5, color="0.6", lw=0.8)
    ax.axvline(0.1, color="0.6", lw=0.8)
    ax.set_xlabel("max |q - q_s*| over both joints [deg]")
    ax.set_ylabel("torque noise, joint 1 [N m]")
    ax.set_title("two_link case 2, 17-bit encoders, differenced velocity, h = 1 ms", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(res: dict) -> str:
    f = res["friction"]
    lines = ["# Real joints and sensors, measured (benchmarks/real_world.py)", "",
             "## Friction, two_link case 2, Coulomb 1 N m + viscous 0.5 N m s/rad, h = 2 ms", "",
             f"- paper's gains, dry friction (the default): max |q - q_s*| = "
             f"{f['paper_max_deviation_deg'][0]:.4f}, {f['paper_max_deviation_deg'][1]:.4f} deg, "
             f"final error {f['paper_final_error_deg'][0]:.2g}, "
             f"{f['paper_final_error_deg'][1]:.2g} deg, "
             f"{f['plant_substeps']} plant step(s) per sample",
             f"- paper's gains, tanh law: {f['paper_tanh_max_deviation_deg'][0]:.4f}, "
             f"{f['paper_tanh_max_deviation_deg'][1]:.4f} deg, final error "
             f"{f['paper_tanh_final_error_deg'][0]:.2g}, "
             f"{f['paper_tanh_final_error_deg'][1]:.2g} deg, "
             f"{f['plant_substeps_tanh']} RK4 sub-steps per sample",
             f"- designed (eps1 = 0.2 deg, friction in the box): kx1 = {f['designed']['kx1']}, "
             f"kx2 = {f['designed']['kx2']}, delta = {f['designed']['delta']}: "
             f"{f['designed_max_deviation_deg'][0]:.4f}, {f['designed_max_deviation_deg'][1]:.4f}"
             f" deg", "",
             "## The tanh law's sub-steps under stiff friction (same run)", "",
             "| STIFF_STEP | sub-steps per sample | max abs(q - q_finest) [deg] |", "|---|---|---|"]
    for step, r in res["substeps"].items():
        lines.append(f"| {step} | {r['substeps']} | {r['max_abs_theta_minus_finest_deg']:.2g} |")
    lines += ["", "## Noise trade-off (17-bit encoders, differenced velocity, h = 1 ms)", "",
              "| velocity filter [Hz] | disturbance filter [Hz] | torque noise [N m] | predicted "
              "[N m] | max abs(q - q_s*) [deg] |", "|---|---|---|---|---|"]
    for r in res["tradeoff"]:
        lines.append(f"| {r['bandwidth_hz']:g} | {r['disturbance_bandwidth_hz']:g} | "
                     + ", ".join(f"{x:.3f}" for x in r["torque_noise"]) + " | "
                     + ", ".join(f"{x:.3f}" for x in r["predicted_torque_noise"]) + " | "
                     + ", ".join(f"{x:.4f}" for x in r["max_deviation_deg"]) + " |")
    lines += ["", "Plain low-pass of the differenced velocity in the sensor, paper's observer:", "",
              "| low-pass [Hz] | torque noise [N m] | max abs(q - q_s*) [deg] |", "|---|---|---|"]
    for r in res["plain_low_pass"]:
        lines.append(f"| {r['bandwidth_hz']:g} | "
                     + ", ".join(f"{x:.3f}" for x in r["torque_noise"]) + " | "
                     + ", ".join(f"{x:.4f}" for x in r["max_deviation_deg"]) + " |")
    lines += ["", "White velocity noise 0.01 rad/s, joint 1 (seeds 0-4):", "",
              "| velocity filter [Hz] | predicted [N m] | simulated [N m] |", "|---|---|---|"]
    for r in res["white_noise"]:
        sims = r["simulated_joint1_seeds_0_4"]
        lines.append(f"| {r['bandwidth_hz']:g} | {r['predicted_joint1']:.3f} | "
                     f"{min(sims):.3f} to {max(sims):.3f} |")
    lines += ["", "## Panda +10 %, h = 1 ms, 1 kg picked up at 1.0 s", "",
              "| case | max abs(q - q_s*) [deg] | final error [deg] |", "|---|---|---|"]
    for label, r in res["panda_payload"].items():
        lines.append(f"| {label} | {min(r['max_deviation_deg']):.4f} to "
                     f"{max(r['max_deviation_deg']):.4f} | max {max(r['final_error_deg']):.2g} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent
    res = {"friction": friction(), "substeps": substeps(), "tradeoff": tradeoff(),
           "plain_low_pass": plain_low_pass(), "white_noise": white_noise(),
           "panda_payload": panda_payload()}
    write_text_atomic(out / "real_world.json", json.dumps(res, indent=2) + "\n")
    write_text_atomic(out / "real_world.md", markdown(res))
    _figure(res["tradeoff"], FIGURE)
    print(markdown(res))


if __name__ == "__main__":
    main()

"""What a scenario's run was, in the words of a result's settings (the ``--json`` outputs).

:func:`describe` reads a scenario and its built parts: the robot and joints,
the start and target in degrees (metres for prismatic joints), the
controller's poles and gains, the true arm's mass error, payload, friction
and rotor inertia (the plant's, as it applies them), the sensor, the observer
and the torque limits. Everything here is derived from the scenario
(``settings["scenario"]`` holds the scenario itself, to run it again).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.filtered_observer import FilteredObserverSpec
from ..model.parameters import ParameterSchedule
from ..model.robot import Robot
from ..sim.mujoco_plant import MujocoPlant
from ..sim.plant import PinocchioPlant, Plant
from ..sim.switched import SwitchedPlant

if TYPE_CHECKING:
    from .scenario import Parts, Scenario

__all__ = ["describe", "shown"]


def shown(theta: np.ndarray, robot: Robot) -> list[float]:
    """Coordinates as the command line writes them: degrees, or metres for a prismatic joint."""
    values: list[float] = np.where(robot.prismatic, theta, np.rad2deg(theta)).tolist()
    return values


def _gains(scenario: Scenario) -> dict[str, Any]:
    spec = scenario.controller
    out: dict[str, Any] = {"controller": spec.kind or type(spec).__name__}
    for key, name in (("poles", "pole"), ("kx1", "kx1"), ("kx2", "kx2"), ("delta", "delta")):
        value = getattr(spec, key, None)
        if value is not None:
            out[name] = np.atleast_1d(np.asarray(value, dtype=float)).tolist()
    return out


def _truth(scenario: Scenario, robot: Robot) -> dict[str, Any]:
    first = scenario.truth.first if isinstance(scenario.truth, ParameterSchedule) \
        else scenario.truth
    later = scenario.phases()[1:]
    # mass_scale is 1 + e; e to 12 digits reads as it was given (0.1, not 0.10000000000000009).
    return {"mass_error": float(f"{first.mass_scale - 1.0:.12g}"),
            "payload": float(sum(p.mass for p in first.payloads)),
            "payload_frame": next((p.frame for p in first.payloads if p.frame), None)
            or next((p.frame for _, ps in later for p in ps.payloads if p.frame), None)
            or robot.tip_frame,
            "payload_at": [[t, float(sum(p.mass for p in ps.payloads))] for t, ps in later]}


def _plant(plant: Plant, h: float, substeps: int) -> dict[str, Any]:
    """The friction and rotor inertia the simulated arm has (its first phase's)."""
    first = plant.plants[0] if isinstance(plant, SwitchedPlant) else plant
    if isinstance(first, MujocoPlant):
        return {"plant": "mujoco", "mujoco_integrator": first.integrator,
                "viscous": first.viscous.tolist(), "coulomb": first.frictionloss.tolist(),
                "mujoco_frictionloss": first.frictionloss.tolist(),
                "mujoco_stiffness": first.stiffness.tolist(),
                "armature": first.armature.tolist(), "plant_substeps": first.substeps(h)}
    if isinstance(first, PinocchioPlant):
        return {"plant": "pinocchio", "viscous": first.viscous.tolist(),
                "coulomb": first.coulomb.tolist(),
                "armature": np.asarray(first.model.armature).tolist(),
                "friction_model": first.friction_model,
                "coulomb_velocity": first.coulomb_velocity,
                "plant_substeps": first.substeps(h / substeps)}
    return {"plant": type(first).__name__, "plant_substeps": first.substeps(h / substeps)}


def _measurement(scenario: Scenario) -> dict[str, Any]:
    sensor, observer = scenario.sensor, scenario.observer

    def listed(value: Any) -> Any:
        return None if value is None else np.atleast_1d(np.asarray(value, float)).tolist()

    bandwidth = observer.bandwidth if isinstance(observer, FilteredObserverSpec) else None
    dist = (observer.disturbance_bandwidth if isinstance(observer, FilteredObserverSpec)
            else math.inf)
    return {"sensor": {"encoder_counts": listed(getattr(sensor, "counts", None)),
                       "velocity": getattr(sensor, "velocity", "measured"),
                       "noise_q": listed(getattr(sensor, "noise_q", 0.0)),
                       "noise_v": listed(getattr(sensor, "noise_v", 0.0)),
                       "delay_samples": getattr(sensor, "delay_samples", 0),
                       "dropout": getattr(sensor, "dropout", 0.0), "seed": scenario.seed},
            "observer": {"kind": observer.kind or type(observer).__name__,
                         "bandwidth": bandwidth,
                         "disturbance_bandwidth": dist if math.isfinite(dist) else None},
            "frozen_inertia": getattr(observer, "frozen_at", None) is not None}


def describe(scenario: Scenario, parts: Parts) -> dict[str, Any]:
    """The run's description: robot, motion, gains, true arm, plant, sensor, observer, limits."""
    robot, ref = parts.robot, parts.reference
    limit = parts.actuator.torque_limit
    return {
        "robot": scenario.robot.name, "joint_names": list(robot.joint_names),
        "q0_deg": shown(parts.theta0, robot),
        "target_deg": shown(np.asarray(ref.at(scenario.duration)[0]), robot),
        "reference": type(ref).__name__, **_gains(scenario), "gravity": robot.gravity,
        **_truth(scenario, robot), "welded": list(robot.welded),
        "mimic_locked": list(robot.mimic_locked),
        "torque_limit": [None] * robot.nv if limit is None else
        [None if np.isinf(x) else float(x) for x in limit],
        **_plant(parts.plant, scenario.h, scenario.substeps), **_measurement(scenario)}

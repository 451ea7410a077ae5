"""ivsrc: the Integral Variable Structure Regulation Controller on any URDF arm.

The package is grouped by the roles of the closed loop, imports running one
way only (``docs/architecture.md``)::

    model     robot, parameters              what the arm is (and is believed to be)
    control   surface, reference, loop,      what the controller computes from a
              observer, filtered_observer,   measurement (never the plant)
              prediction, controller,
              baselines
    sim       plant, switched, actuator,     the loop around it, and its record
              sensor, joint_sensor,
              simulate, batch, result,
              mujoco_plant
    analysis  theorems, checks, design,      what can be guaranteed, and gains for it
              feasibility, noise, sweep
    viz       viewer, plots                  what a person looks at
    paper     reproduce, figures             the paper's Section 3

The loop is a chain of replaceable parts, each an abstract base class with
the paper's behaviour as its default: ``Reference -> Controller (loops +
Observer) -> Actuator -> Plant -> Sensor``.

Everything listed in ``__all__`` is importable from here; it is loaded on
first use, so ``import ivsrc`` costs little and ``import
ivsrc.analysis.theorems`` loads neither Pinocchio nor the simulator.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS: dict[str, str] = {
    "IvsrcError": "errors", "ParameterError": "errors", "ShapeError": "errors",
    "PartError": "errors", "NotHurwitzError": "errors", "RobotError": "errors",
    "UnknownRobotError": "errors", "UnknownJointError": "errors", "URDFError": "errors",
    "OutputPathError": "errors",
    "Robot": "model.robot", "load_robot": "model.robot", "robot_names": "model.robot",
    "ParameterSet": "model.parameters", "Payload": "model.parameters",
    "UncertaintySet": "model.parameters", "build_model": "model.parameters",
    "IntegralSlidingSurface": "control.surface",
    "Reference": "control.reference", "ConstantReference": "control.reference",
    "PredictedTrajectory": "control.prediction", "Prediction": "control.prediction",
    "Segment": "control.prediction", "predict_trajectory": "control.prediction",
    "JointLoop": "control.loop",
    "Observer": "control.observer", "TimeDelayObserver": "control.observer",
    "Controller": "control.controller", "IVSRC": "control.controller",
    "surfaces_from_poles": "control.controller",
    "Plant": "sim.plant", "PinocchioPlant": "sim.plant",
    "Actuator": "sim.actuator", "IdealActuator": "sim.actuator",
    "Sensor": "sim.sensor", "PerfectSensor": "sim.sensor",
    "SimulationResult": "sim.result", "simulate": "sim.simulate",
    "simulate_batch": "sim.batch", "MujocoPlant": "sim.mujoco_plant",
    "sweep": "analysis.sweep", "SweepSpec": "analysis.sweep", "Dimension": "analysis.sweep",
    "SweepResult": "analysis.sweep",
    "Theorem1": "analysis.theorems", "Theorem2": "analysis.theorems",
    "theorem1": "analysis.theorems", "theorem2": "analysis.theorems",
    "tight_bounds": "analysis.theorems",
    "observer_check": "analysis.checks", "sampled_loop_check": "analysis.checks",
    "DesignReport": "analysis.design", "JointDesign": "analysis.design",
    "design": "analysis.design",
    "check_feasibility": "analysis.feasibility", "fit_surfaces": "analysis.feasibility",
    "FeasibilityReport": "analysis.feasibility", "FitReport": "analysis.feasibility",
    "TorqueLimit": "sim.actuator", "InfeasibleError": "errors",
    "JointSensor": "sim.joint_sensor", "SwitchedPlant": "sim.switched",
    "FilteredTimeDelayObserver": "control.filtered_observer",
    "NoiseGain": "analysis.noise", "noise_gain": "analysis.noise",
    "MeasurementError": "errors", "StateError": "errors", "MissingParameterError": "errors",
}

__all__ = [
    "Actuator", "ConstantReference", "Controller", "DesignReport", "Dimension",
    "FeasibilityReport",
    "FilteredTimeDelayObserver", "FitReport", "IVSRC", "IdealActuator", "InfeasibleError",
    "IntegralSlidingSurface", "IvsrcError", "JointDesign", "JointLoop", "JointSensor",
    "MeasurementError", "MissingParameterError", "MujocoPlant",
    "NoiseGain", "NotHurwitzError", "Observer", "OutputPathError",
    "ParameterError", "ParameterSet", "PartError", "Payload", "PerfectSensor", "PinocchioPlant",
    "Plant", "PredictedTrajectory", "Prediction", "Reference", "Robot", "RobotError", "Segment",
    "Sensor", "ShapeError", "SimulationResult", "StateError", "SweepResult", "SweepSpec",
    "SwitchedPlant", "Theorem1",
    "Theorem2",
    "TimeDelayObserver",
    "TorqueLimit", "URDFError", "UncertaintySet", "UnknownJointError", "UnknownRobotError",
    "build_model", "check_feasibility", "design", "fit_surfaces", "load_robot", "noise_gain",
    "observer_check",
    "predict_trajectory", "robot_names", "sampled_loop_check", "simulate", "simulate_batch",
    "surfaces_from_poles", "sweep",
    "theorem1", "theorem2", "tight_bounds",
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .analysis.checks import observer_check, sampled_loop_check
    from .analysis.design import DesignReport, JointDesign, design
    from .analysis.feasibility import (
        FeasibilityReport,
        FitReport,
        check_feasibility,
        fit_surfaces,
    )
    from .analysis.noise import NoiseGain, noise_gain
    from .analysis.sweep import Dimension, SweepResult, SweepSpec, sweep
    from .analysis.theorems import Theorem1, Theorem2, theorem1, theorem2, tight_bounds
    from .control.controller import IVSRC, Controller, surfaces_from_poles
    from .control.filtered_observer import FilteredTimeDelayObserver
    from .control.loop import JointLoop
    from .control.observer import Observer, TimeDelayObserver
    from .control.prediction import PredictedTrajectory, Prediction, Segment, predict_trajectory
    from .control.reference import ConstantReference, Reference
    from .control.surface import IntegralSlidingSurface
    from .errors import (
        InfeasibleError,
        IvsrcError,
        MeasurementError,
        NotHurwitzError,
        OutputPathError,
        ParameterError,
        PartError,
        RobotError,
        ShapeError,
        StateError,
        UnknownJointError,
        UnknownRobotError,
        URDFError,
    )
    from .model.parameters import ParameterSet, Payload, UncertaintySet, build_model
    from .model.robot import Robot, load_robot, robot_names
    from .sim.actuator import Actuator, IdealActuator, TorqueLimit
    from .sim.batch import simulate_batch
    from .sim.joint_sensor import JointSensor
    from .sim.mujoco_plant import MujocoPlant
    from .sim.plant import PinocchioPlant, Plant
    from .sim.result import SimulationResult
    from .sim.sensor import PerfectSensor, Sensor
    from .sim.simulate import simulate
    from .sim.switched import SwitchedPlant


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'ivsrc' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

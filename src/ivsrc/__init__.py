"""ivsrc: the Integral Variable Structure Regulation Controller on any URDF arm.

The package is grouped by the roles of the closed loop, imports running one
way only (:doc:`docs/architecture.md </architecture>`)::

    model     robot, registry, parameters    what the arm is (and is believed to be)
    control   surface, reference, loop,      what the controller computes from a
              observer, filtered_observer,   measurement (never the plant)
              prediction, switching, spec,
              controller, baselines, registry
    sim       plant, switched, actuator,     the loop around it, and its record
              sensor, joint_sensor,
              simulate, batch, result,
              mujoco_plant
    analysis  theorems, checks, design,      what can be guaranteed, and gains for it
              feasibility, noise, preflight,
              certificate, sweep
    scenario  scenario, codec, files,        one description of a closed-loop run,
              describe                       the one every tool takes
    viz       scene, recording, server,      what a person looks at
              plots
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
    "IvsrcError": "errors",
    "ParameterError": "errors",
    "ShapeError": "errors",
    "PartError": "errors",
    "NotHurwitzError": "errors",
    "RobotError": "errors",
    "UnknownRobotError": "errors",
    "UnknownJointError": "errors",
    "URDFError": "errors",
    "OutputPathError": "errors",
    "InfeasibleError": "errors",
    "MeasurementError": "errors",
    "StateError": "errors",
    "MissingParameterError": "errors",
    "MissingDependencyError": "errors",
    "DivergedError": "errors",
    "ExecutorError": "errors",
    "Robot": "model.robot",
    "RobotSpec": "model.robot",
    "load_robot": "model.robot",
    "is_mjcf": "model.robot",
    "robot_names": "model.registry",
    "register_robot": "model.registry",
    "RobotEntry": "model.registry",
    "ParameterSet": "model.parameters",
    "ParameterSchedule": "model.parameters",
    "Payload": "model.parameters",
    "UncertaintySet": "model.parameters",
    "build_model": "model.parameters",
    "IntegralSlidingSurface": "control.surface",
    "Reference": "control.reference",
    "ReferenceSpec": "control.reference",
    "ReferenceSample": "control.reference",
    "ConstantReference": "control.reference",
    "QuinticReference": "control.reference",
    "SineReference": "control.reference",
    "SumReference": "control.reference",
    "FunctionReference": "control.reference",
    "JerkLimitedReference": "control.jerk_limited",
    "PredictedTrajectory": "control.prediction",
    "Prediction": "control.prediction",
    "Segment": "control.prediction",
    "predict_trajectory": "control.prediction",
    "JointLoop": "control.loop",
    "SwitchingLaw": "control.switching",
    "PaperSwitching": "control.switching",
    "LinearSwitching": "control.switching",
    "SaturatedSwitching": "control.switching",
    "Observer": "control.observer",
    "TimeDelayObserver": "control.observer",
    "TDEObserverSpec": "control.observer",
    "FilteredTimeDelayObserver": "control.filtered_observer",
    "FilteredObserverSpec": "control.filtered_observer",
    "ControllerSpec": "control.spec",
    "ObserverSpec": "control.spec",
    "Controller": "control.controller",
    "Telemetry": "control.controller",
    "IVSRC": "control.controller",
    "IVSRCSpec": "control.controller",
    "ISMCSpec": "control.controller",
    "surfaces_from_poles": "control.controller",
    "ConventionalSMC": "control.baselines",
    "PDGravity": "control.baselines",
    "ComputedTorque": "control.baselines",
    "integral_smc": "control.baselines",
    "SMCSpec": "control.baselines",
    "PDSpec": "control.baselines",
    "CTSpec": "control.baselines",
    "CONTROLLERS": "control.registry",
    "controller_spec": "control.registry",
    "register_controller": "control.registry",
    "Plant": "sim.plant",
    "PlantState": "sim.plant",
    "PlantSpec": "sim.plant",
    "PinocchioPlant": "sim.plant",
    "PinocchioPlantSpec": "sim.plant",
    "Actuator": "sim.actuator",
    "ActuatorSpec": "sim.actuator",
    "IdealActuator": "sim.actuator",
    "TorqueLimit": "sim.actuator",
    "TorqueLimitSpec": "sim.actuator",
    "Sensor": "sim.sensor",
    "SensorSpec": "sim.sensor",
    "PerfectSensor": "sim.sensor",
    "JointSensor": "sim.joint_sensor",
    "JointSensorSpec": "sim.joint_sensor",
    "SwitchedPlant": "sim.switched",
    "MujocoPlant": "sim.mujoco_plant",
    "MujocoPlantSpec": "sim.mujoco_plant",
    "SimulationResult": "sim.result",
    "simulate": "sim.simulate",
    "simulate_batch": "sim.batch",
    "batch_to_pandas": "sim.batch",
    "Scenario": "scenario.scenario",
    "Parts": "scenario.scenario",
    "read_scenario": "scenario.files",
    "write_scenario": "scenario.files",
    "sweep": "analysis.sweep",
    "SweepSpec": "analysis.sweep",
    "Dimension": "analysis.sweep",
    "SweepResult": "analysis.sweep",
    "Theorem1": "analysis.theorems",
    "Theorem2": "analysis.theorems",
    "theorem1": "analysis.theorems",
    "theorem2": "analysis.theorems",
    "tight_bounds": "analysis.theorems",
    "observer_check": "analysis.checks",
    "sampled_loop_check": "analysis.checks",
    "DesignReport": "analysis.design",
    "JointDesign": "analysis.design",
    "design": "analysis.design",
    "check_feasibility": "analysis.feasibility",
    "fit_surfaces": "analysis.feasibility",
    "fit_and_design": "analysis.feasibility",
    "FeasibilityReport": "analysis.feasibility",
    "FitReport": "analysis.feasibility",
    "NoiseGain": "analysis.noise",
    "Comparison": "analysis.compare",
    "compare": "analysis.compare",
    "tune": "analysis.compare",
    "TDCSpec": "control.time_delay_control",
    "TDCPredSpec": "control.time_delay_control",
    "TimeDelayControl": "control.time_delay_control",
    "IntegralTimeDelayControl": "control.time_delay_control",
    "STASpec": "control.super_twisting",
    "SuperTwisting": "control.super_twisting",
    "ATDESMCSpec": "control.adaptive_tde_smc",
    "AdaptiveTDESMC": "control.adaptive_tde_smc",
    "TDELaw": "control.tde_law",
    "Regulator": "control.regulator",
    "noise_gain": "analysis.noise",
}

__all__ = [
    "ATDESMCSpec", "Actuator", "ActuatorSpec", "AdaptiveTDESMC", "CONTROLLERS", "CTSpec",
    "Comparison", "ComputedTorque", "ConstantReference", "Controller", "ControllerSpec",
    "ConventionalSMC", "DesignReport", "Dimension", "DivergedError", "ExecutorError",
    "FeasibilityReport", "FilteredObserverSpec", "FilteredTimeDelayObserver", "FitReport",
    "FunctionReference", "ISMCSpec", "IVSRC", "IVSRCSpec", "IdealActuator", "InfeasibleError",
    "IntegralSlidingSurface", "IntegralTimeDelayControl", "IvsrcError", "JerkLimitedReference",
    "JointDesign", "JointLoop", "JointSensor", "JointSensorSpec", "LinearSwitching",
    "MeasurementError", "MissingDependencyError", "MissingParameterError", "MujocoPlant",
    "MujocoPlantSpec", "NoiseGain",
    "NotHurwitzError", "Observer", "ObserverSpec", "OutputPathError", "PDGravity", "PDSpec",
    "PaperSwitching", "ParameterError", "ParameterSchedule", "ParameterSet", "PartError", "Parts",
    "Payload", "PerfectSensor", "PinocchioPlant", "PinocchioPlantSpec", "Plant", "PlantSpec",
    "PlantState", "PredictedTrajectory", "Prediction", "QuinticReference", "Reference",
    "ReferenceSample", "ReferenceSpec", "Regulator", "Robot", "RobotEntry", "RobotError",
    "RobotSpec", "SMCSpec", "STASpec", "SaturatedSwitching", "Scenario", "Segment", "Sensor",
    "SensorSpec", "ShapeError", "SimulationResult", "SineReference", "StateError", "SumReference",
    "SuperTwisting", "SweepResult", "SweepSpec", "SwitchedPlant", "SwitchingLaw", "TDCPredSpec",
    "TDCSpec", "TDELaw", "TDEObserverSpec", "Telemetry", "Theorem1", "Theorem2",
    "TimeDelayControl", "TimeDelayObserver", "TorqueLimit", "TorqueLimitSpec", "URDFError",
    "UncertaintySet", "UnknownJointError", "UnknownRobotError", "batch_to_pandas", "build_model",
    "check_feasibility",
    "compare", "controller_spec", "design", "fit_and_design", "fit_surfaces", "integral_smc",
    "is_mjcf", "load_robot", "noise_gain", "observer_check", "predict_trajectory", "read_scenario",
    "register_controller", "register_robot", "robot_names", "sampled_loop_check", "simulate",
    "simulate_batch", "surfaces_from_poles", "sweep", "theorem1", "theorem2", "tight_bounds",
    "tune", "write_scenario",
]


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .analysis.checks import observer_check, sampled_loop_check
    from .analysis.compare import Comparison, compare, tune
    from .analysis.design import DesignReport, JointDesign, design
    from .analysis.feasibility import (
        FeasibilityReport,
        FitReport,
        check_feasibility,
        fit_and_design,
        fit_surfaces,
    )
    from .analysis.noise import NoiseGain, noise_gain
    from .analysis.sweep import Dimension, SweepResult, SweepSpec, sweep
    from .analysis.theorems import Theorem1, Theorem2, theorem1, theorem2, tight_bounds
    from .control.adaptive_tde_smc import AdaptiveTDESMC, ATDESMCSpec
    from .control.baselines import (
        ComputedTorque,
        ConventionalSMC,
        CTSpec,
        PDGravity,
        PDSpec,
        SMCSpec,
        integral_smc,
    )
    from .control.controller import (
        IVSRC,
        Controller,
        ISMCSpec,
        IVSRCSpec,
        Telemetry,
        surfaces_from_poles,
    )
    from .control.filtered_observer import FilteredObserverSpec, FilteredTimeDelayObserver
    from .control.jerk_limited import JerkLimitedReference
    from .control.loop import JointLoop
    from .control.observer import Observer, TDEObserverSpec, TimeDelayObserver
    from .control.prediction import PredictedTrajectory, Prediction, Segment, predict_trajectory
    from .control.reference import (
        ConstantReference,
        FunctionReference,
        QuinticReference,
        Reference,
        ReferenceSample,
        ReferenceSpec,
        SineReference,
        SumReference,
    )
    from .control.registry import CONTROLLERS, controller_spec, register_controller
    from .control.regulator import Regulator
    from .control.spec import ControllerSpec, ObserverSpec
    from .control.super_twisting import STASpec, SuperTwisting
    from .control.surface import IntegralSlidingSurface
    from .control.switching import LinearSwitching, PaperSwitching, SaturatedSwitching, SwitchingLaw
    from .control.tde_law import TDELaw
    from .control.time_delay_control import (
        IntegralTimeDelayControl,
        TDCPredSpec,
        TDCSpec,
        TimeDelayControl,
    )
    from .errors import (
        DivergedError,
        ExecutorError,
        InfeasibleError,
        IvsrcError,
        MeasurementError,
        MissingDependencyError,
        MissingParameterError,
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
    from .model.parameters import (
        ParameterSchedule,
        ParameterSet,
        Payload,
        UncertaintySet,
        build_model,
    )
    from .model.registry import RobotEntry, register_robot, robot_names
    from .model.robot import Robot, RobotSpec, is_mjcf, load_robot
    from .scenario.files import read_scenario, write_scenario
    from .scenario.scenario import Parts, Scenario
    from .sim.actuator import Actuator, ActuatorSpec, IdealActuator, TorqueLimit, TorqueLimitSpec
    from .sim.batch import batch_to_pandas, simulate_batch
    from .sim.joint_sensor import JointSensor, JointSensorSpec
    from .sim.mujoco_plant import MujocoPlant, MujocoPlantSpec
    from .sim.plant import PinocchioPlant, PinocchioPlantSpec, Plant, PlantSpec, PlantState
    from .sim.result import SimulationResult
    from .sim.sensor import PerfectSensor, Sensor, SensorSpec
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

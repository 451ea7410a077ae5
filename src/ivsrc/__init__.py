"""ivsrc: the Integral Variable Structure Regulation Controller on any URDF arm.

The data path runs one way::

    load_robot -> ParameterSet/build_model -> IntegralSlidingSurface -> JointLoop
      -> TimeDelayObserver -> IVSRC -> Plant/simulate -> SimulationResult

and the design tools (theorem1, theorem2, design) sit beside it, using the
same objects.
"""

from .controller import IVSRC, Controller, surfaces_from_poles
from .design import DesignReport, JointDesign, design, observer_check, sampled_loop_check
from .errors import (
    IvsrcError,
    NotHurwitzError,
    OutputPathError,
    ParameterError,
    RobotError,
    ShapeError,
    UnknownJointError,
    UnknownRobotError,
    URDFError,
)
from .loop import JointLoop
from .observer import TimeDelayObserver
from .parameters import ParameterSet, Payload, UncertaintySet, build_model
from .result import SimulationResult
from .robot import Robot, load_robot, robot_names
from .simulate import Plant, simulate
from .surface import IntegralSlidingSurface, PredictedTrajectory, predict_trajectory
from .theorems import Theorem1, Theorem2, theorem1, theorem2, tight_bounds

__version__ = "0.1.0"

__all__ = [
    "IVSRC",
    "Controller",
    "DesignReport",
    "JointDesign",
    "Theorem1",
    "Theorem2",
    "UncertaintySet",
    "design",
    "observer_check",
    "sampled_loop_check",
    "theorem1",
    "theorem2",
    "tight_bounds",
    "IntegralSlidingSurface",
    "IvsrcError",
    "JointLoop",
    "NotHurwitzError",
    "OutputPathError",
    "ParameterError",
    "ParameterSet",
    "Payload",
    "Plant",
    "PredictedTrajectory",
    "Robot",
    "RobotError",
    "ShapeError",
    "SimulationResult",
    "TimeDelayObserver",
    "URDFError",
    "UnknownJointError",
    "UnknownRobotError",
    "build_model",
    "load_robot",
    "predict_trajectory",
    "robot_names",
    "simulate",
    "surfaces_from_poles",
]

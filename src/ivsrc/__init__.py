"""ivsrc: the Integral Variable Structure Regulation Controller on any URDF arm.

The data path runs one way::

    load_robot -> ParameterSet/build_model -> IntegralSlidingSurface -> JointLoop
      -> TimeDelayObserver -> IVSRC -> Plant/simulate -> SimulationResult
"""

from .controller import IVSRC, Controller, surfaces_from_poles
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
from .parameters import ParameterSet, Payload, build_model
from .result import SimulationResult
from .robot import Robot, load_robot, robot_names
from .simulate import Plant, simulate
from .surface import IntegralSlidingSurface, PredictedTrajectory, predict_trajectory

__version__ = "0.1.0"

__all__ = [
    "IVSRC",
    "Controller",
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

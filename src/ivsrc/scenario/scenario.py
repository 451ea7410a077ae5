"""The scenario: one frozen, picklable description of a closed-loop run.

A :class:`Scenario` names every part of the loop by its spec (what it is, not
the object itself): the robot, the start, the reference, the controller and
its observer, what the controller believes of the arm (``nominal``) and what
the arm is (``truth``, or a schedule of it), the plant, the sensor, the
actuator, the sample time, the duration and the noise seed. :meth:`Scenario.build`
makes the parts, :meth:`Scenario.run` runs them and returns the
:class:`~ivsrc.sim.result.SimulationResult`, whose settings record the
scenario, so a run can be made again from its own output. Every tool takes a
scenario: ``simulate``, ``check``, ``design``, ``sweep`` (a scenario plus
dimensions, each a field path changed with ``dataclasses.replace``) and
the reproduction; the command line maps its flags to one.

Defaults: the paper's case 1 (``two_link`` from rest at 0 to (90, -60) deg,
IVSRC with the paper's gains, h = 2 ms, 3 s), with the URDF's torque limits.
Only ``two_link`` by name has a default motion: any other robot needs its
``reference``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from .. import _validate
from ..constants import PAPER_DURATION, PAPER_H, PAPER_Q0, PAPER_ROBOT, PAPER_TARGET
from ..control.controller import Controller, IVSRCSpec
from ..control.observer import TDEObserverSpec
from ..control.reference import ConstantReference, Reference, ReferenceSpec
from ..control.spec import ControllerSpec, ObserverSpec
from ..errors import MissingParameterError, ParameterError, PartError
from ..model.parameters import ParameterSchedule, ParameterSet
from ..model.robot import Robot, RobotSpec
from ..sim.actuator import Actuator, ActuatorSpec, TorqueLimitSpec
from ..sim.plant import PinocchioPlantSpec, Plant, PlantSpec
from ..sim.result import SimulationResult
from ..sim.sensor import PerfectSensor, Sensor, SensorSpec
from ..sim.simulate import check_run_size, simulate
from ..sim.switched import SwitchedPlant
from .codec import decode_scenario, encode
from .describe import describe
from .kinds import PART_FIELDS, import_paths

__all__ = ["Scenario", "Parts"]


@dataclass(frozen=True, eq=False)
class Parts:
    """A scenario's parts, built: what :func:`~ivsrc.sim.simulate.simulate` runs.

    Attributes:
        robot: The robot.
        theta0: Start [rad], one per joint.
        reference: The reference.
        controller: The controller (its observer bound inside).
        plant: The true arm.
        sensor: What the controller measures.
        actuator: What the joints receive of the command.
    """

    robot: Robot
    theta0: np.ndarray
    reference: Reference
    controller: Controller
    plant: Plant
    sensor: Sensor
    actuator: Actuator


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run, described: every part by its spec.

    Attributes:
        robot: The robot (a name or a URDF path, its joints, the locked pose).
        theta0: Start [rad], one per joint (None: the paper's on ``two_link``, else the
            robot's reference configuration).
        reference: The desired motion: any :class:`~ivsrc.control.reference.Reference`
            or :class:`~ivsrc.control.reference.ReferenceSpec` (None: the paper's target
            on ``two_link``; needed on any other robot).
        controller: The controller's spec (default: IVSRC with the paper's gains).
        observer: The observer the controller binds to its nominal model and ``h``.
        nominal: What the controller believes of the arm (default: the URDF's).
        truth: What the arm is: a parameter set, or a schedule of them.
        plant: The engine that simulates the true arm.
        sensor: What the controller measures (default: the exact state).
        actuator: What the joints receive (default: the URDF's torque limits).
        h: Sample time [s], > 0.
        duration: Simulated time [s], > h.
        substeps: Plant steps per sample, >= 1.
        seed: Seed of the sensor's random draws, >= 0.
        settle_tolerance: Final error [rad or m] above which the run did not settle,
            per joint (None: the larger of 0.1 deg and 1 % of the joint's move).
        paths: Folders searched first for the modules of your parts
            (``kind = "module:Class"`` in a scenario file; a sweep's workers too).
    """

    robot: RobotSpec = field(default_factory=RobotSpec)
    theta0: tuple[float, ...] | None = None
    reference: ReferenceSpec | None = None
    controller: ControllerSpec = field(default_factory=IVSRCSpec)
    observer: ObserverSpec = field(default_factory=TDEObserverSpec)
    nominal: ParameterSet = field(default_factory=ParameterSet)
    truth: ParameterSet | ParameterSchedule = field(default_factory=ParameterSet)
    plant: PlantSpec = field(default_factory=PinocchioPlantSpec)
    sensor: SensorSpec = field(default_factory=PerfectSensor)
    actuator: ActuatorSpec = field(default_factory=TorqueLimitSpec)
    h: float = PAPER_H
    duration: float = PAPER_DURATION
    substeps: int = 1
    seed: int = 0
    settle_tolerance: tuple[float, ...] | None = None
    # Where the parts' modules are found, not what the run is: not compared.
    paths: tuple[str, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        _validate.instance("robot", self.robot, RobotSpec, "an ivsrc.RobotSpec")
        for name, base in PART_FIELDS.items():
            value = getattr(self, name)
            if not (value is None and name == "reference") and not isinstance(value, base):
                raise PartError(name, value, f"an ivsrc {base.__name__} (or a part that is "
                                "its own spec)")
        for name in ("nominal", "truth"):
            ok = (ParameterSet,) if name == "nominal" else (ParameterSet, ParameterSchedule)
            _validate.instance(name, getattr(self, name), ok, "an ivsrc.ParameterSet"
                               + ("" if name == "nominal" else " or ParameterSchedule"))
        set_ = object.__setattr__
        set_(self, "h", _validate.scalar("h", self.h, unit="s", low=0.0))
        set_(self, "duration", _validate.scalar("duration", self.duration, unit="s", low=0.0))
        for name, low in (("substeps", 1), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                    or value < low:
                raise ParameterError(name, value, f"an integer >= {low}")
            set_(self, name, int(value))
        for name in ("theta0", "settle_tolerance"):
            value = getattr(self, name)
            if value is not None:
                set_(self, name, tuple(_validate.vector(
                    name, value, int(np.size(value)),
                    low=0.0 if name == "settle_tolerance" else None).tolist()))
        if isinstance(self.paths, str) or not all(isinstance(p, str) for p in self.paths):
            raise PartError("paths", self.paths, "a list of folders")
        set_(self, "paths", tuple(self.paths))

    def paper_motion(self, robot: Robot) -> bool:
        """Whether ``robot`` takes the paper's default start and motion (``two_link`` by name)."""
        return self.robot.name == PAPER_ROBOT and robot.nv == len(PAPER_TARGET)

    def start(self, robot: Robot) -> np.ndarray:
        """The start [rad]: ``theta0``, else the paper's on two_link, else the robot's reference."""
        if self.theta0 is not None:
            return _validate.vector("theta0", self.theta0, robot.nv, unit="rad")
        return np.array(PAPER_Q0) if self.paper_motion(robot) else robot.theta_ref

    def motion(self, robot: Robot, theta0: np.ndarray) -> Reference:
        """The reference, built for ``robot`` from ``theta0`` and checked."""
        if self.reference is None:
            if not self.paper_motion(robot):
                raise MissingParameterError("reference", f"{robot.name} has no default motion "
                                            f"(only {PAPER_ROBOT} has one, the paper's)")
            return ConstantReference(np.array(PAPER_TARGET))
        ref = self.reference.build(robot, theta0)
        _validate.instance("reference", ref, Reference, "a spec whose build() makes an "
                           "ivsrc.Reference")
        return ref

    def phases(self) -> list[tuple[float, ParameterSet]]:
        """The true arm's phases: ``[(0, truth)]``, or the schedule's."""
        if isinstance(self.truth, ParameterSchedule):
            return list(self.truth.phases)
        return [(0.0, self.truth)]

    def make_plant(self, robot: Robot) -> Plant:
        """The plant of the true arm (switched when ``truth`` is a schedule)."""
        plants = [(t, self.plant.build(robot, p)) for t, p in self.phases()]
        for _, plant in plants:
            _validate.instance("plant", plant, Plant, "a spec whose build() makes an ivsrc.Plant")
        if isinstance(self.truth, ParameterSchedule):
            if plants[-1][0] >= self.duration:
                raise ParameterError("truth.phases", plants[-1][0],
                                     f"start times under the duration {self.duration:g} s")
            return SwitchedPlant(plants)
        return plants[0][1]

    def build(self) -> Parts:
        """The parts: robot loaded, reference and plant built, observer bound, all checked."""
        with import_paths(self.paths):
            robot = self.robot.load()
            theta0 = self.start(robot)
            reference = self.motion(robot, theta0)
            plant = self.make_plant(robot)
            controller = self.controller.build(robot, reference, self.h, nominal=self.nominal,
                                               observer=self.observer)
            _validate.instance("controller", controller, Controller,
                               "a spec whose build() makes an ivsrc.Controller")
            sensor = self.sensor.build(robot, self.seed)
            _validate.instance("sensor", sensor, Sensor, "a spec whose build() makes an "
                               "ivsrc.Sensor")
            actuator = self.actuator.build(robot, plant)
            _validate.instance("actuator", actuator, Actuator, "a spec whose build() makes "
                               "an ivsrc.Actuator")
        return Parts(robot, theta0, reference, controller, plant, sensor, actuator)

    def check_size(self, parts: Parts) -> int:
        """The run's samples, after refusing a run too short, too long or too large for memory.

        The plant's own sub-steps (stiff friction) count in its work.
        """
        inner = parts.plant.substeps(self.h / self.substeps)
        return check_run_size(self.duration, self.h, self.substeps * inner, parts.robot.nv)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as JSON-ready data: every field, each part with its ``kind``.

        Raises:
            ParameterError: a part holds what a file cannot (a Python callable).
        """
        return {f.name: encode(getattr(self, f.name), f.name) for f in fields(self)
                if getattr(self, f.name) is not None}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, paths: Sequence[str] = ()) -> Scenario:
        """The scenario :meth:`to_dict` (or a scenario file) describes.

        Args:
            data: The fields; parts as tables with a ``kind``.
            paths: Folders searched for your parts' modules, before the data's own ``paths``.

        Raises:
            ParameterError: an unknown field or kind, or a value its part refuses.
        """
        return decode_scenario(cls, data, paths)

    def recorded(self) -> dict[str, Any] | str:
        """:meth:`to_dict`, or why this scenario cannot be written to a file."""
        try:
            return self.to_dict()
        except ParameterError as exc:
            return f"not recorded: {exc}"

    def run(self, *, parts: Parts | None = None, settings: dict[str, Any] | None = None,
            progress: Callable[[int, int], None] | None = None) -> SimulationResult:
        """Simulate the scenario; the result's settings say what ran (:mod:`.describe`).

        ``settings["scenario"]`` is the scenario itself, to run it again.

        Args:
            parts: Its parts, if built already (:meth:`build`).
            settings: Extra entries of the result's settings.
            progress: Called as ``progress(k, K)`` every hundred samples.
        """
        p = self.build() if parts is None else parts
        extra = {**describe(self, p), "scenario": self.recorded(), **(settings or {})}
        if self.settle_tolerance is not None:
            extra["settle_tolerance"] = list(_validate.vector(
                "settle_tolerance", self.settle_tolerance, p.robot.nv, broadcast=True))
        return simulate(p.plant, p.controller, p.theta0, self.duration, substeps=self.substeps,
                        sensor=p.sensor, actuator=p.actuator, settings=extra, progress=progress)

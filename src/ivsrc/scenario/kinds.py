"""Parts by name: the built-in kinds a scenario file says, and ``module:attribute`` for yours.

A part in a scenario file is a table with a ``kind`` and the part's fields::

    [controller]
    kind = "ivsrc"          # a built-in name, or "my_parts:MyController"
    kx1 = [509.2, 609.2]

A built-in kind is one of :data:`KINDS`; any other is ``module:attribute``,
imported with the scenario's ``paths`` (and the scenario file's folder) first
on ``sys.path``. Either way the named class must be of the part's role.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import Any

from ..control.filtered_observer import FilteredObserverSpec
from ..control.jerk_limited import JerkLimitedReference
from ..control.observer import TDEObserverSpec
from ..control.reference import (
    ConstantReference,
    QuinticReference,
    ReferenceSpec,
    SineReference,
    SumReference,
)
from ..control.registry import CONTROLLERS
from ..control.spec import ControllerSpec, ObserverSpec
from ..control.switching import SWITCHING_LAWS, SwitchingLaw
from ..errors import ParameterError, PartError
from ..sim.actuator import ActuatorSpec, IdealActuator, TorqueLimitSpec
from ..sim.joint_sensor import JointSensorSpec
from ..sim.mujoco_plant import MujocoPlantSpec
from ..sim.plant import PinocchioPlantSpec, PlantSpec
from ..sim.sensor import PerfectSensor, SensorSpec

__all__ = ["KINDS", "ROLES", "PART_FIELDS", "kind_of", "resolve", "import_paths"]

#: Each role of the loop -> the base class its parts are instances of.
ROLES: dict[str, type] = {"reference": ReferenceSpec, "controller": ControllerSpec,
                          "observer": ObserverSpec, "plant": PlantSpec, "sensor": SensorSpec,
                          "actuator": ActuatorSpec, "switching": SwitchingLaw}
#: The scenario's fields that hold a part (every role but the switching law, IVSRC's own).
PART_FIELDS: dict[str, type] = {k: v for k, v in ROLES.items() if k != "switching"}
#: The built-in parts by name.
KINDS: dict[str, type] = {
    "target": ConstantReference, "quintic": QuinticReference,
    "jerk_limited": JerkLimitedReference, "sine": SineReference, "sum": SumReference,
    **CONTROLLERS,
    TDEObserverSpec.kind: TDEObserverSpec, FilteredObserverSpec.kind: FilteredObserverSpec,
    PinocchioPlantSpec.kind: PinocchioPlantSpec, MujocoPlantSpec.kind: MujocoPlantSpec,
    PerfectSensor.kind: PerfectSensor, JointSensorSpec.kind: JointSensorSpec,
    IdealActuator.kind: IdealActuator, TorqueLimitSpec.kind: TorqueLimitSpec,
    **SWITCHING_LAWS,
}


def kind_of(part: object) -> str:
    """The name a scenario file gives ``part``'s class: its built-in kind, or ``module:Class``."""
    cls = type(part)
    for name, known in {**KINDS, **CONTROLLERS}.items():
        if known is cls:
            return name
    return f"{cls.__module__}:{cls.__qualname__}"


class import_paths:  # noqa: N801 - a context manager used like a function
    """``sys.path`` with ``paths`` first, for the block (the user's parts are found there)."""

    def __init__(self, paths: Sequence[str]) -> None:
        self.paths = [p for p in paths if p not in sys.path]

    def __enter__(self) -> None:
        sys.path[:0] = self.paths

    def __exit__(self, *exc: object) -> None:
        for p in self.paths:
            if p in sys.path:
                sys.path.remove(p)


def resolve(kind: object, role: str, paths: Sequence[str] = ()) -> type:
    """The class a part's ``kind`` names, checked to be of ``role``.

    Raises:
        ParameterError: an unknown name, or a ``module:attribute`` that cannot be imported.
        PartError: a class of another role.
    """
    if not isinstance(kind, str) or not kind:
        raise ParameterError(f"{role}.kind", kind, "a part's name or module:attribute")
    base: Any = ROLES.get(role, tuple(ROLES.values()))  # "part": a part of any role
    cls: Any = {**KINDS, **CONTROLLERS}.get(kind)
    if cls is None:
        module, _, attr = kind.partition(":")
        if not module or not attr:
            names = sorted(k for k, c in {**KINDS, **CONTROLLERS}.items()
                           if issubclass(c, base))  # base: a class or a tuple of them
            raise ParameterError(f"{role}.kind", kind, f"one of {', '.join(names)}, or "
                                 "module:attribute naming a part of yours")
        try:
            with import_paths(paths):
                cls = importlib.import_module(module)
                for name in attr.split("."):
                    cls = getattr(cls, name)
        except (ImportError, AttributeError) as exc:
            raise ParameterError(f"{role}.kind", kind, f"an importable module:attribute "
                                 f"({type(exc).__name__}: {exc})") from None
    if not (isinstance(cls, type) and issubclass(cls, base)):
        what = base.__name__ if isinstance(base, type) else "part classes"
        raise PartError(f"{role}.kind", cls, f"a {role} (a subclass of ivsrc's {what})")
    return cls

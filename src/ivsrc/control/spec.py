"""Specs: what a scenario says of a controller and its observer, built into the parts later.

A spec is a small frozen dataclass of settings (numbers, names, other specs)
with a ``build`` (or ``bind``) method that makes the part once the robot,
the reference, the nominal model and the sample time are known. Specs are
values: picklable (a sweep sends them to its workers), comparable, written
to and read from a scenario file field by field, and changed one field at a
time with ``dataclasses.replace`` (a sweep's dimension).

- :class:`ControllerSpec`: ``build(robot, reference, h, nominal=, observer=)``
  -> a :class:`~ivsrc.control.controller.Controller` (IVSRC, the baselines).
- :class:`ObserverSpec`: ``bind(robot, model, h)`` -> an
  :class:`~ivsrc.control.observer.Observer`. The *controller* binds it, to its
  own nominal model and sample time, so an observer of another ``h`` or
  another arm cannot be built by mistake.

A part of your own is one frozen dataclass subclassing the spec of its role;
in a scenario file it is named ``kind = "module:Class"``.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pinocchio as pin

from .. import _validate
from ..errors import ParameterError

if TYPE_CHECKING:
    from ..model.parameters import ParameterSet
    from ..model.robot import Robot
    from .controller import Controller
    from .observer import Observer
    from .reference import Reference
    from .surface import IntegralSlidingSurface

__all__ = ["ControllerSpec", "ObserverSpec", "per_joint", "check_gains"]


def per_joint(name: str, value: object, n: int) -> tuple[float, ...]:
    """A spec's number or per-joint tuple as ``n`` floats (validated as a vector)."""
    return tuple(_validate.vector(name, value, n, broadcast=True).tolist())


def check_gains(spec: object, **low_open: bool) -> None:
    """Check a frozen spec's gains in place: each a finite number or per-joint tuple >= 0.

    Each keyword names a field and says whether 0 is refused (``True``: > 0). A
    field that is None is left alone where None is its default (a gain derived
    from others) and refused where it is not; a number is stored as a float,
    several as a tuple of floats.

    Raises:
        ParameterError: a gain that is not finite or below its bound, named
            ``controller.<field>``.
    """
    defaults = {f.name: f.default for f in dataclasses.fields(spec)}  # type: ignore[arg-type]
    for name, strict in low_open.items():
        value = getattr(spec, name)
        if value is None and defaults.get(name) is None:
            continue
        if value is None:
            raise ParameterError(f"controller.{name}", value, "a number or one per joint")
        size = int(np.size(value)) if not isinstance(value, (str, bytes)) else 1
        arr = _validate.vector(f"controller.{name}", value, max(size, 1), broadcast=True,
                               low=0.0, low_open=strict)
        object.__setattr__(spec, name, float(arr[0]) if np.ndim(value) == 0
                           else tuple(arr.tolist()))


class ObserverSpec(ABC):
    """How to make an observer once its controller is known (an extension point).

    Attributes:
        kind: The observer's name in a scenario file.
    """

    kind: ClassVar[str] = ""

    @abstractmethod
    def bind(self, robot: Robot, model: pin.Model, h: float) -> Observer:
        """The observer of a controller on ``robot``: its nominal ``model``, its ``h`` [s]."""


class ControllerSpec(ABC):
    """A controller's settings, built into the controller for one robot and reference.

    Attributes:
        kind: The controller's name (``--controller``, a scenario file's ``kind``).
        uses_observer: Whether the controller runs an observer (a scenario's
            observer other than the default is refused for one that does not).
    """

    kind: ClassVar[str] = ""
    uses_observer: ClassVar[bool] = True

    @abstractmethod
    def build(self, robot: Robot, reference: Reference, h: float, *,
              nominal: ParameterSet | None = None,
              observer: ObserverSpec | None = None) -> Controller:
        """The controller: on ``robot``, tracking ``reference``, sampled every ``h`` [s].

        Args:
            robot: The robot.
            reference: The desired motion.
            h: Sample time [s].
            nominal: What the controller believes of the arm (default: the URDF's).
            observer: The observer to bind (default: the controller's own).
        """

    def prediction_surfaces(self, n: int) -> list[IntegralSlidingSurface] | None:
        """The surfaces whose ideal trajectory this controller promises (or is scored against).

        None for a controller with no such trajectory: the feasibility check and
        the sampled-loop analysis then have nothing to check.
        """
        return None

    def switching_gains(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(kx1, kx2, delta)`` per joint of its switching term, or None without one."""
        return None


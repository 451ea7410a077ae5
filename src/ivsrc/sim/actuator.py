"""Actuators: the commanded torque -> the torque the joints receive.

Between the controller and the plant sits the drive. The default,
:class:`IdealActuator`, applies the command unchanged (the paper's
assumption); :class:`TorqueLimit` saturates each joint at its effort limit,
as a real drive does. The simulator tells the controller what was applied
(:meth:`ivsrc.control.controller.Controller.applied`), as a real drive's
measured current would, so the time-delay observer remembers the torque the
arm received, not the one it was asked for. Any other drive (rate limits,
quantized current, a motor model) is one subclass of :class:`Actuator`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np

from .. import _validate
from .._equality import FieldEquality
from ..model.robot import MAX_JOINTS, Robot
from . import _kernels

if TYPE_CHECKING:
    from .plant import Plant

__all__ = ["Actuator", "ActuatorSpec", "IdealActuator", "TorqueLimit", "TorqueLimitSpec"]

#: What a torque limit is, for the message that refuses a flag, text or None in one.
_LIMIT = "positive numbers [N m] (inf: no limit), not text, booleans or None"


class ActuatorSpec(ABC):
    """How a scenario makes its actuator once the robot and the plant are known.

    Every :class:`Actuator` is its own spec (:meth:`Actuator.build` returns it);
    :class:`TorqueLimitSpec` reads a robot's (and a plant's) drive limits.

    Attributes:
        kind: The actuator's name in a scenario file.
    """

    kind: ClassVar[str] = ""

    @abstractmethod
    def build(self, robot: Robot, plant: Plant) -> Actuator:
        """The actuator between the controller and ``plant`` on ``robot``."""


class Actuator(ActuatorSpec):
    """Turns a commanded torque into the applied one (an extension point of the loop)."""

    def build(self, robot: Robot, plant: Plant) -> Actuator:
        """The actuator itself (it needs nothing of the robot)."""
        return self

    def reset(self) -> None:  # noqa: B027 - optional hook, no-op default
        """Prepare for a new motion (forget any internal state)."""

    @property
    def torque_limit(self) -> np.ndarray | None:
        """The largest ``|tau|`` applied per joint [N m] (inf where none), or None if unlimited."""
        return None

    @abstractmethod
    def apply(self, t: float, tau: np.ndarray) -> np.ndarray:
        """The torque [N m] applied over the sample starting at ``t`` [s].

        Must not change ``tau`` in place: return it unchanged (the same
        object) or a new array. The simulator and the observer rely on this
        to tell a changed torque from the command at no cost.
        """


@dataclass(frozen=True)
class IdealActuator(Actuator):
    """Applies the command as it is (the paper's assumption)."""

    kind: ClassVar[str] = "ideal"

    def apply(self, t: float, tau: np.ndarray) -> np.ndarray:
        """``tau`` itself."""
        return tau


@dataclass(frozen=True, eq=False)
class TorqueLimit(FieldEquality, Actuator):
    """Saturates each joint's torque at ``+-limit``: what a current-limited drive applies.

    Args:
        limit: Per-joint limit [N m or N], > 0 (``inf`` for none); one value
            or one per joint.
        n: Number of joints, >= 1 (needed when ``limit`` is one value).

    Raises:
        ParameterError: ``limit`` is not positive numbers or ``inf`` (text, flags and None
            refused; a :class:`~ivsrc.errors.ShapeError` for the wrong length), or ``n`` is not an
            integer >= 1.
    """

    limit: np.ndarray
    n: int | None = None

    def __post_init__(self) -> None:
        _validate.numbers("torque_limit", self.limit, _LIMIT)
        if self.n is not None:
            size = _validate.integer("n", self.n, low=1, high=MAX_JOINTS)
        else:
            try:
                # At least one: an empty limit is then refused as not one value.
                size = max(1, np.asarray(self.limit, dtype=float).size)
            except (TypeError, ValueError, OverflowError):
                size = 1  # not numbers: the check below says so
        lim = _validate.vector("torque_limit", self.limit, size, unit="N m", broadcast=True,
                               low=0.0, allow_inf=True)
        lim.flags.writeable = False
        object.__setattr__(self, "limit", lim)
        object.__setattr__(self, "n", size)

    @classmethod
    def from_robot(cls, robot: Robot, limit: _validate.ArrayLike | None = None) -> TorqueLimit:
        """The URDF's effort limits, or ``limit`` (one value or one per joint) instead.

        Raises:
            PartError: ``robot`` is not an :class:`~ivsrc.model.robot.Robot`.
            ParameterError: ``limit`` is refused as by the class.
        """
        _validate.instance("robot", robot, Robot, "an ivsrc.Robot (load_robot)")
        return cls(robot.effort_limits if limit is None else cast(np.ndarray, limit), robot.nv)

    @property
    def torque_limit(self) -> np.ndarray:
        """The per-joint limit [N m] (read-only; inf where none)."""
        return self.limit

    def apply(self, t: float, tau: np.ndarray) -> np.ndarray:
        """``tau`` itself when within the limits, else a new, clipped array."""
        if _kernels.exceeds(tau, self.limit):
            return np.clip(tau, -self.limit, self.limit)
        return tau

    def __repr__(self) -> str:
        return f"TorqueLimit({self.limit.tolist()})"


@dataclass(frozen=True)
class TorqueLimitSpec(ActuatorSpec):
    """The drives' torque limits as a scenario says them (the default actuator).

    Attributes:
        limit: Per-joint limit [N m] (``inf``: none on that joint), one value or one per
            joint; None takes the URDF's effort limits, and a plant's own drive limits
            where it has them (an MJCF's ``actuatorfrcrange``).
    """

    kind: ClassVar[str] = "torque_limit"
    limit: float | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.limit is None:
            return
        given: Any = self.limit
        # A scenario's JSON writes "no limit" as "inf" (JSON has no infinity).
        values = [math.inf if isinstance(x, str) and x == "inf" else x
                  for x in ([given] if np.ndim(given) == 0 else list(given))]
        _validate.numbers("actuator.limit", values, _LIMIT)
        arr = _validate.vector("actuator.limit", values, max(1, len(values)), unit="N m",
                               low=0.0, allow_inf=True)
        object.__setattr__(self, "limit", float(arr[0]) if np.ndim(self.limit) == 0
                           else tuple(arr.tolist()))

    def limits(self, robot: Robot, plant: Plant | None = None) -> np.ndarray:
        """The per-joint limits [N m] (inf where none)."""
        if self.limit is not None:
            return _validate.vector("actuator.limit", self.limit, robot.nv, unit="N m",
                                    broadcast=True, low=0.0, allow_inf=True)
        urdf = robot.effort_limits
        drive = getattr(plant, "effort_limits", None)
        return urdf if drive is None else np.minimum(urdf, drive)

    def build(self, robot: Robot, plant: Plant) -> Actuator:
        """A :class:`TorqueLimit`, or the :class:`IdealActuator` where no joint is limited."""
        limit = self.limits(robot, plant)
        return TorqueLimit(limit, robot.nv) if np.isfinite(limit).any() else IdealActuator()

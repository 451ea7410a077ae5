"""One exception hierarchy for the whole package.

Every error raised on bad input derives from :class:`IvsrcError` and also
from the built-in class that fits (``ValueError`` or ``TypeError``), so
callers can catch either. Subclasses carry the offending data as
attributes; their message names the parameter and what is valid, for
example ``"pole must be > 0 [1/s], got -6.0"``.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "IvsrcError",
    "ParameterError",
    "ShapeError",
    "NotHurwitzError",
    "RobotError",
    "UnknownRobotError",
    "UnknownJointError",
    "URDFError",
    "OutputPathError",
    "PartError",
    "InfeasibleError",
    "MeasurementError",
    "StateError",
    "ExecutorError",
    "DivergedError",
    "MissingParameterError",
    "MissingDependencyError",
    "require_extra",
    "interrupted",
]


class IvsrcError(Exception):
    """Base class of every error raised by :mod:`ivsrc`.

    Every error pickles with its attributes, so one raised in a worker
    process (a design's corner, a sweep's draw) arrives whole.
    """

    def __reduce__(self) -> tuple[Any, ...]:
        # Exception pickles as cls(*args); our constructors take the parts, not the message.
        return (_rebuilt, (type(self), self.args, self.__dict__))

    def message_for(self, name: str) -> str:
        """The message with the parameter called ``name`` (a command line's flag, say).

        Errors that name no parameter say their own message.
        """
        return str(self)


class ParameterError(IvsrcError, ValueError):
    """A parameter has an invalid value.

    Attributes:
        name: The parameter's name as the caller spelled it.
        value: The value that was given.
        valid: A short statement of what is valid, with units.
    """

    def __init__(self, name: str, value: Any, valid: str) -> None:
        self.name = name
        self.value = value
        self.valid = valid
        super().__init__(self.message_for(name))

    def message_for(self, name: str) -> str:
        """``"<name> must be <valid>, got <value>"``."""
        return f"{name} must be {self.valid}, got {_show(self.value)}"


class MissingParameterError(ParameterError):
    """A parameter that has no default here was left out.

    Attributes:
        name: The parameter's name.
        why: Why it has no default, and what to give.
    """

    def __init__(self, name: str, why: str) -> None:
        self.name, self.value, self.valid, self.why = name, None, why, why
        IvsrcError.__init__(self, self.message_for(name))

    def message_for(self, name: str) -> str:
        """``"<name> is needed: <why>"``."""
        return f"{name} is needed: {self.why}"


class PartError(IvsrcError, TypeError):
    """An argument is not of the type the loop needs (a wrong part, a wrong object).

    Attributes:
        name: The argument's name.
        value: What was given.
        expected: What is valid, e.g. ``"an ivsrc.Sensor"``.
    """

    def __init__(self, name: str, value: Any, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(self.message_for(name))

    def message_for(self, name: str) -> str:
        """``"<name> must be <expected>, got <type> <value>"``."""
        return f"{name} must be {self.expected}, got {type(self.value).__name__} " \
               f"{_show(self.value)}"


class ShapeError(ParameterError):
    """An array parameter has the wrong length or shape.

    Attributes:
        expected: The expected shape.
        actual: The shape that was given.
    """

    def __init__(self, name: str, expected: tuple[int, ...], actual: tuple[int, ...]) -> None:
        self.expected = expected
        self.actual = actual
        self.name = name
        self.value = actual
        self.valid = f"of shape {expected}"
        IvsrcError.__init__(self, self.message_for(name))

    def message_for(self, name: str) -> str:
        """``"<name> must have shape <expected>, got shape <actual>"``."""
        return f"{name} must have shape {self.expected}, got shape {self.actual}"


class NotHurwitzError(ParameterError):
    """The sliding-surface coefficients do not give a Hurwitz polynomial.

    Attributes:
        kp: The proportional coefficient ``Kp`` [1/s].
        ki: The integral coefficient ``KI`` [1/s^2].
    """

    def __init__(self, name: str, kp: float, ki: float) -> None:
        self.kp = kp
        self.ki = ki
        self.name = name
        self.value = (kp, ki)
        self.valid = "Hurwitz (Kp > 0 and KI > 0)"
        IvsrcError.__init__(self, self.message_for(name))

    def message_for(self, name: str) -> str:
        """The Hurwitz condition, with ``Kp`` and ``KI``."""
        return (f"{name} must make lambda^2 + Kp*lambda + KI Hurwitz (Kp > 0 and KI > 0), "
                f"got Kp={self.kp!r}, KI={self.ki!r}")


class InfeasibleError(IvsrcError, ValueError):
    """A motion whose predicted trajectory violates a limit of the arm, found before it runs.

    Attributes:
        report: The :class:`~ivsrc.analysis.feasibility.FeasibilityReport` behind it.
    """

    def __init__(self, message: str, report: Any = None) -> None:
        self.report = report
        super().__init__(message)


class MeasurementError(IvsrcError, ValueError):
    """A measurement the controller cannot use: a position or velocity that is not finite.

    Attributes:
        t: Sample time [s].
        quantity: ``"q"`` (configuration) or ``"v"`` (velocity).
        index: The first offending element.
        value: Its value.
    """

    def __init__(self, t: float, quantity: str, index: int, value: float, hint: str) -> None:
        self.t, self.quantity, self.index, self.value = t, quantity, index, value
        super().__init__(f"measurement at t = {t:.6g} s must be finite, got {quantity}[{index}] "
                         f"= {value!r}; {hint}")


class DivergedError(ParameterError):
    """The simulated closed loop diverged (a state became non-finite).

    A :class:`ParameterError` of ``"simulation"``: the sample time, the gains
    or the arm's parameters make the loop unstable. The CLI exits 3 on it.
    """

    def __init__(self, joint: str, t: float, hint: str = "try a smaller h or gains") -> None:
        self.name = "simulation"
        self.value = "non-finite state"
        self.valid = "finite"
        self.joint, self.t, self.hint = joint, t, hint
        IvsrcError.__init__(self, self.message_for(self.name))

    def message_for(self, name: str) -> str:
        """The joint and the time where the state stopped being finite."""
        return (f"the closed loop diverged: joint {self.joint} became non-finite at "
                f"t = {self.t:.6g} s ({self.hint})")


class ExecutorError(IvsrcError, RuntimeError):
    """The machinery running a sweep's draws failed (a worker or the cluster died).

    The draws finished before it are recorded; a sweep started again with
    ``resume=True`` (``--resume``) computes only the missing ones. The CLI exits 4.
    """


class MissingDependencyError(IvsrcError, ImportError):
    """An optional dependency that a call needs is not installed.

    Also an ``ImportError``, so code that already guards an optional import catches it.

    Attributes:
        package: The missing package, as imported (e.g. ``"pandas"``).
        extra: The ivsrc extra that installs it (e.g. ``"pandas"``).
        what: What needs it (e.g. ``"SimulationResult.to_pandas"``).
    """

    def __init__(self, package: str, extra: str, what: str) -> None:
        self.package, self.extra, self.what = package, extra, what
        super().__init__(f"{what} needs {package}, which is not installed: "
                         f"pip install \"ivsrc[{extra}]\" (or pip install {package})")


def require_extra(package: str, extra: str, what: str) -> Any:
    """The module ``package``, imported; a :class:`MissingDependencyError` if it is missing.

    Args:
        package: The module to import (e.g. ``"pandas"``).
        extra: The ivsrc extra that installs it, named in the message.
        what: What needs it, named in the message.
    """
    try:
        return importlib.import_module(package)
    except ImportError:
        raise MissingDependencyError(package, extra, what) from None


class StateError(IvsrcError, RuntimeError):
    """A call out of order, e.g. ``step`` before ``reset``."""


class RobotError(IvsrcError, ValueError):
    """A robot description cannot be loaded or used."""


class UnknownRobotError(RobotError):
    """A robot name is neither a bundled/example-robot-data name nor a file.

    Attributes:
        robot: The name that was given.
        known: The names that are known.
    """

    def __init__(self, robot: str, known: list[str]) -> None:
        self.robot = robot
        self.known = list(known)
        self.name = "robot"
        super().__init__(self.message_for(self.name))

    def message_for(self, name: str) -> str:
        """``"<name> must be a URDF path or one of <known>, got <robot>"``."""
        return (f"{name} must be a URDF path or one of {', '.join(sorted(self.known))}, "
                f"got {self.robot!r}")


class UnknownJointError(RobotError):
    """A joint name is not a controllable joint of the robot.

    Attributes:
        joint: The name that was given.
        available: The joints that can be chosen.
    """

    def __init__(self, joint: str, available: list[str], why: str = "not in the model") -> None:
        self.joint = joint
        self.available = list(available)
        self.why = why
        self.name = "joints"
        super().__init__(self.message_for(self.name))

    def message_for(self, name: str) -> str:
        """``"<name> must name 1-DOF joints of the robot (...); <joint> is <why>"``."""
        return (f"{name} must name 1-DOF joints of the robot ({', '.join(self.available)}); "
                f"{self.joint!r} is {self.why}")


class URDFError(RobotError):
    """A URDF (or MJCF) file is missing or cannot be parsed.

    Attributes:
        path: The path that was given.
        reason: What is wrong with it.
        fmt: ``"URDF"`` or ``"MJCF"``.
    """

    def __init__(self, path: str, reason: str, fmt: str = "URDF") -> None:
        self.path, self.reason, self.fmt = path, reason, fmt
        self.name = "robot"
        super().__init__(f"robot {fmt} {path!r} {reason}")

    def message_for(self, name: str) -> str:
        """``"<name> <URDF|MJCF> '<path>' <reason>"``."""
        return f"{name} {self.fmt} {self.path!r} {self.reason}"


class OutputPathError(IvsrcError, ValueError):
    """An output file cannot be written.

    Attributes:
        path: The path that was given.
    """

    def __init__(self, name: str, path: str, reason: str, what: str = "file path") -> None:
        self.name, self.path, self.reason, self.what = name, path, reason, what
        super().__init__(self.message_for(name))

    def message_for(self, name: str) -> str:
        """``"<name> must be a writable <what>, <path> <reason>"``."""
        return f"{name} must be a writable {self.what}, {self.path!r} {self.reason}"


def _rebuilt(cls: type[IvsrcError], args: tuple[Any, ...], state: dict[str, Any]
             ) -> IvsrcError:
    """An unpickled error: its message and attributes, without its constructor."""
    error = cls.__new__(cls)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error


def interrupted(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is among ``exc``'s causes.

    A Ctrl-C that lands inside a compiled kernel's call surfaces as a SystemError
    whose cause is the KeyboardInterrupt (numba): it is still an interruption, and
    code that turns an Exception into a result (a failed sweep draw) must not
    swallow it.
    """
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


#: Longest value an error message shows; the rest is elided (a message is one line).
MAX_SHOWN = 200


def _show(value: Any) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 256:
        # str() of an int of over 4300 digits raises; its size is what matters here.
        return f"an integer of {value.bit_length()} bits"
    try:
        text = repr(value) if isinstance(value, (float, str)) else str(value)
    except Exception:  # noqa: BLE001 - a value whose own str() fails still gets a message
        text = f"a {type(value).__name__}"
    text = " ".join(text.split())  # one line, whatever the value holds
    return text if len(text) <= MAX_SHOWN else f"{text[:MAX_SHOWN - 3]}..."

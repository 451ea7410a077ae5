"""References: the desired joint motion ``theta_d(t)`` a controller steers to.

A :class:`Reference` gives, at time ``t``, the desired joint coordinates
``theta_d`` [rad or m], velocities ``dtheta_d`` and accelerations
``ddtheta_d`` of every controlled joint. The controller's errors are
``X1 = theta_d - theta`` and ``X2 = dtheta_d - v`` (:doc:`docs/conventions.md </conventions>`,
Symbols) and its command carries the reference acceleration of Eq. (32)
(errata 3), so tracking and regulation are one loop: the paper's regulation
is :class:`ConstantReference`, with ``dtheta_d = ddtheta_d = 0``.

A new reference is one subclass with one method, :meth:`Reference.at`
(``examples/custom_reference.py`` tracks a sine). :meth:`Reference.at` runs
every sample, so it may return arrays it owns; callers must not change them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, is_dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .. import _validate
from .._equality import FieldEquality
from ..errors import ParameterError, PartError, ShapeError

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = ["Reference", "ReferenceSpec", "ReferenceSample", "ConstantReference",
           "FunctionReference", "QuinticReference", "SineReference", "SumReference",
           "check_continuity", "check_sample", "MIN_SEGMENT_TIME", "MAX_REFERENCE_TIME",
           "MAX_COORDINATE", "MAX_FREQUENCY"]

#: Shortest segment of a waypoint reference [s]. A quintic's acceleration grows as
#: ``1 / T^2`` (its samples vanish to NaN as ``T`` underflows); 1 us is the spacing
#: of the continuity probe, below which a segment is a jump to any sampled loop.
MIN_SEGMENT_TIME = 1e-6
#: Longest time a reference's waypoints, segments or dwells may span [s] (11.6 days;
#: a run has at most 1e7 samples). Longer ones overflow a quintic's powers of time.
MAX_REFERENCE_TIME = 1e6
#: Largest joint coordinate or amplitude a reference may name [rad or m]
#: (160 000 turns, or 1000 km): beyond it differences and accelerations overflow.
MAX_COORDINATE = 1e6
#: Highest frequency of a sine reference [Hz], one period per :data:`MIN_SEGMENT_TIME`.
MAX_FREQUENCY = 1.0 / MIN_SEGMENT_TIME


class ReferenceSample(NamedTuple):
    """A reference at one time (arrays of length ``n``) or at many (shape ``(T, n)``).

    ``theta`` are the desired joint coordinates ``theta_d`` [rad or m], ``dtheta``
    the velocities ``dtheta_d`` [rad/s or m/s], ``ddtheta`` the accelerations
    ``ddtheta_d`` [rad/s^2 or m/s^2].
    """

    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray


class ReferenceSpec(ABC):
    """How a scenario makes its reference once the robot and the start are known.

    Every :class:`Reference` is its own spec (:meth:`Reference.build` returns
    it); a spec of your own may build one from the robot (its limits, say).
    """

    @abstractmethod
    def build(self, robot: Robot, theta0: np.ndarray) -> Reference:
        """The reference for ``robot`` starting at joint coordinates ``theta0`` [rad]."""


def _rebuild(cls: type, values: dict[str, Any]) -> Any:
    return cls(**values)


class Reference(FieldEquality, ReferenceSpec):
    """The desired motion of ``n`` joints (an extension point of the loop).

    The built-in references are frozen dataclasses whose fields are their
    arguments: a scenario file writes them field by field, a sweep changes one
    with ``dataclasses.replace``, a pickle carries the arguments only
    (the reference is made again from them on the other side), and two are
    equal when their arguments are.

    Attributes:
        n: Number of joints.
    """

    n: int

    @abstractmethod
    def at(self, t: float) -> ReferenceSample:
        """``(theta_d, dtheta_d, ddtheta_d)`` at time ``t`` [s], each of length ``n``.

        Units: [rad or m], [rad/s or m/s], [rad/s^2 or m/s^2].
        """

    def sample(self, t: np.ndarray) -> ReferenceSample:
        """The reference at every time of ``t`` [s]: three arrays of shape ``(T, n)``.

        The default calls :meth:`at` once per time; a subclass may vectorize.
        """
        rows = [self.at(float(x)) for x in np.asarray(t, dtype=float).reshape(-1)]
        if not rows:
            empty = np.empty((0, self.n))
            return ReferenceSample(empty, empty.copy(), empty.copy())
        return ReferenceSample(*(np.array([r[k] for r in rows], dtype=float) for k in range(3)))

    def build(self, robot: Robot, theta0: np.ndarray) -> Reference:
        """The reference itself (it needs nothing of the robot)."""
        return self

    @property
    def goal(self) -> np.ndarray | None:
        """Where the motion ends [rad or m]; the target or the last waypoint, None for no end."""
        return None

    @property
    def end(self) -> float | None:
        """Time [s] from which the reference rests at its :attr:`goal`; None if it never does.

        A run that stops before it is cut short: it is scored against the goal and
        ``ivsrc simulate`` says so (exit 3).
        """
        return None

    def __add__(self, other: object) -> SumReference:
        """``a + b``: the :class:`SumReference` of the two (e.g. waypoints plus a sine)."""
        if not isinstance(other, Reference):
            return NotImplemented
        return SumReference((self, other))

    def __reduce__(self) -> str | tuple[Any, ...]:
        if is_dataclass(self):  # its fields are its arguments: made again from them
            return _rebuild, (type(self), {f.name: getattr(self, f.name)
                                           for f in fields(self) if f.init})
        return super().__reduce__()


def check_sample(name: str, sample: object, n: int) -> ReferenceSample:
    """A reference's sample, checked: three finite float arrays of length ``n``.

    Raises:
        PartError: naming the reference and what it returned.
    """
    if not isinstance(sample, tuple) or len(sample) != 3:
        raise PartError(name, sample, "a reference whose at(t) is (theta_d, dtheta_d, "
                        "ddtheta_d)")
    rows = []
    for what, arr in zip(("theta_d", "dtheta_d", "ddtheta_d"), sample, strict=True):
        a = np.asarray(arr)
        if a.shape != (n,) or a.dtype.kind not in "fi":
            raise PartError(name, arr, f"a reference whose {what} at t = 0 has {n} numbers "
                            f"(shape ({n},)), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise PartError(name, arr, f"a reference whose {what} at t = 0 is finite")
        rows.append(a)
    return ReferenceSample(*rows)


@dataclass(frozen=True, eq=False)
class ConstantReference(Reference):
    """Regulation to a fixed target: ``theta_d = target``, ``dtheta_d = ddtheta_d = 0``.

    Args:
        target: The target joint coordinates ``qd`` [rad or m].
        n: Number of joints (default: the length of ``target``).

    Raises:
        ParameterError: ``target`` is not ``n`` finite numbers (text, flags and None
            refused), or ``n`` is not an integer >= 1.
    """

    target: np.ndarray
    n: int = None  # type: ignore[assignment]
    _at: ReferenceSample = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.n is not None:
            n = _validate.integer("n", self.n, low=1)
        else:
            try:
                n = int(np.asarray(self.target, dtype=float).size)
            except (TypeError, ValueError):
                n = 1  # not numbers: the check below says so
        value = _validate.vector("target", self.target, n, unit="rad")
        zero = np.zeros(n)
        for arr in (value, zero):
            arr.flags.writeable = False
        object.__setattr__(self, "target", value)  # read-only: at() hands it out every call
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "_at", ReferenceSample(value, zero, zero))

    def at(self, t: float) -> ReferenceSample:
        """The target, zero velocity and zero acceleration (the same arrays every call)."""
        return self._at

    def sample(self, t: np.ndarray) -> ReferenceSample:
        """The target repeated ``len(t)`` times, and zeros."""
        count = np.asarray(t, dtype=float).reshape(-1).size
        theta = np.tile(self.target, (count, 1))
        return ReferenceSample(theta, np.zeros_like(theta), np.zeros_like(theta))

    @property
    def goal(self) -> np.ndarray:
        """The target."""
        return self.target

    @property
    def end(self) -> float:
        """0 [s], since it rests at its target from the start."""
        return 0.0

    def __repr__(self) -> str:
        return f"ConstantReference({self.target.tolist()})"


#: Largest jump of ``theta_d`` or ``dtheta_d`` between two probe times 1 us apart
#: that a reference may show, relative to the motion's scale (continuity check).
CONTINUITY_PROBE = 1e-6


def _check_rows(name: str, rows: tuple[np.ndarray, ...], shape: tuple[int, ...]) -> None:
    for what, arr in zip(("theta_d", "dtheta_d", "ddtheta_d"), rows, strict=True):
        if arr.shape != shape:
            raise ShapeError(f"{name} ({what})", shape, arr.shape)
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"{name} ({what})", "non-finite values", "finite [rad, rad/s, "
                                 "rad/s^2]")


@dataclass(frozen=True, eq=False)
class FunctionReference(Reference):
    """Any callable ``fn(t) -> (theta_d, dtheta_d, ddtheta_d)`` as a reference.

    Args:
        fn: The callable; each of the three arrays has length ``n`` [rad, rad/s, rad/s^2].
        n: Number of joints.
        check_until: The callable is evaluated on a grid up to this time [s] when the
            reference is made: shapes, finite values and continuity of ``theta_d`` and
            ``dtheta_d`` are checked there (a bad callable fails here, not mid-run).
    """

    fn: Callable[[float], tuple[_validate.ArrayLike, ...]]
    n: int
    check_until: float = 1.0

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise PartError("fn", self.fn, "a callable t -> (theta_d, dtheta_d, ddtheta_d)")
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 1:
            raise ParameterError("n", self.n, "an integer >= 1 (the number of joints)")
        object.__setattr__(self, "n", int(self.n))
        t_end = _validate.scalar("check_until", self.check_until, unit="s", low=0.0)
        for t in np.linspace(0.0, t_end, 11):
            self.at(float(t))
        check_continuity(self, np.linspace(0.0, t_end, 101))

    def at(self, t: float) -> ReferenceSample:
        """``fn(t)`` as three float arrays."""
        try:
            out = self.fn(t)
            rows = tuple(np.asarray(x, dtype=float) for x in out)
        except (TypeError, ValueError) as exc:
            raise ParameterError("fn", f"a callable that failed at t = {t:g} ({exc})",
                                 "a callable t -> (theta_d, dtheta_d, ddtheta_d)") from None
        if len(rows) != 3:
            raise ParameterError("fn", f"{len(rows)} arrays", "three arrays (theta_d, "
                                 "dtheta_d, ddtheta_d)")
        _check_rows("fn", rows, (self.n,))
        return ReferenceSample(*rows)


def check_continuity(ref: Reference, t: np.ndarray) -> None:
    """Raise if ``theta_d`` or ``dtheta_d`` jumps at any time of ``t`` (probed 1 us apart).

    Raises:
        ParameterError: naming the time and the joint.
    """
    eps = CONTINUITY_PROBE
    before = ref.sample(np.maximum(t - eps, 0.0))
    after = ref.sample(t + eps)
    for k, what in enumerate(("theta_d", "dtheta_d")):
        # A smooth signal moves by about its derivative times 2 eps; allow 1e3 x that, plus
        # an absolute floor, before calling it a jump.
        scale = np.abs(after[k + 1]) * 2 * eps * 1e3 + 1e-6
        jump = np.abs(after[k] - before[k])
        bad = np.argwhere(jump > scale)
        if bad.size:
            i, j = bad[0]
            raise ParameterError("reference", f"a jump of {jump[i, j]:.3g} in {what} of joint "
                                 f"{j} at t = {t[i]:.6g} s", f"continuous in {what}")


@dataclass(frozen=True, eq=False)
class QuinticReference(Reference):
    """Quintic segments through timed waypoints, at rest (zero velocity and acceleration) at each.

    Args:
        times: Waypoint times [s], strictly increasing, the first 0 or later, the last at
            most :data:`MAX_REFERENCE_TIME`; consecutive ones at least
            :data:`MIN_SEGMENT_TIME` apart.
        waypoints: Joint coordinates [rad], shape ``(len(times), n)``, each within
            ``+-MAX_COORDINATE``.

    Raises:
        ParameterError: ``times`` or ``waypoints`` are not such numbers (text, flags and
            None refused); a :class:`~ivsrc.errors.ShapeError` for waypoints of the wrong shape.
    """

    times: np.ndarray
    waypoints: np.ndarray

    def __post_init__(self) -> None:
        t = _validate.array("times", self.times, "s").reshape(-1)
        if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0) or t[0] < 0:
            raise ParameterError("times", t.tolist(), "at least two finite, strictly "
                                 "increasing times >= 0 [s]")
        if t[-1] > MAX_REFERENCE_TIME:
            raise ParameterError("times", float(t[-1]), f"<= {MAX_REFERENCE_TIME:g} [s] "
                                 "(a reference's time span)")
        short = np.diff(t) < MIN_SEGMENT_TIME
        if short.any():
            k = int(np.argmax(short))
            raise ParameterError("times", f"a segment of {t[k + 1] - t[k]:.3g} s from "
                                 f"t = {t[k]:.6g} s", f"segments of at least "
                                 f"{MIN_SEGMENT_TIME:g} s (shorter ones are a jump)")
        w = _validate.array("waypoints", self.waypoints, "rad")
        if w.ndim != 2 or w.shape[0] != t.size:
            raise ShapeError("waypoints", (t.size, w.shape[-1] if w.ndim else 1), w.shape)
        if not np.all(np.isfinite(w)):
            raise ParameterError("waypoints", "non-finite values", "finite [rad]")
        if np.any(np.abs(w) > MAX_COORDINATE):
            raise ParameterError("waypoints", float(np.max(np.abs(w))),
                                 f"within +-{MAX_COORDINATE:g} [rad or m]")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "waypoints", w)
        object.__setattr__(self, "n", w.shape[1])

    @property
    def goal(self) -> np.ndarray:
        """The last waypoint."""
        return self.waypoints[-1].copy()

    @property
    def end(self) -> float:
        """The time of the last waypoint [s]."""
        return float(self.times[-1])

    def sample(self, t: np.ndarray) -> ReferenceSample:
        """The reference at every time of ``t`` (vectorized)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        seg = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, self.times.size - 2)
        t0, t1 = self.times[seg], self.times[seg + 1]
        d = (t1 - t0)[:, None]
        # Clipped before the division, not after: a time far outside its segment would
        # overflow the ratio (the same x inside it, exactly 0 or 1 outside).
        x = ((np.clip(t, t0, t1) - t0) / (t1 - t0))[:, None]
        a, b = self.waypoints[seg], self.waypoints[seg + 1]
        # Rest-to-rest quintic: 10 x^3 - 15 x^4 + 6 x^5 and its derivatives.
        p = x**3 * (10 - 15 * x + 6 * x**2)
        dp = 30 * x**2 * (1 - x) ** 2 / d
        ddp = 60 * x * (1 - x) * (1 - 2 * x) / d**2
        return ReferenceSample(a + (b - a) * p, (b - a) * dp, (b - a) * ddp)

    def at(self, t: float) -> ReferenceSample:
        """The reference at ``t`` [s] (holds the last waypoint after the last time)."""
        theta, dtheta, ddtheta = self.sample(np.array([t]))
        return ReferenceSample(theta[0], dtheta[0], ddtheta[0])


@dataclass(frozen=True, eq=False)
class SineReference(Reference):
    """``theta_d = center + amplitude sin(2 pi f t)`` per joint.

    Args:
        amplitude: Amplitude [rad], one per joint (0 for a joint that does not move),
            within ``+-MAX_COORDINATE``.
        frequency: Frequency [Hz], > 0 and at most :data:`MAX_FREQUENCY`.
        center: Centre [rad] (default 0: an offset to add to another reference), within
            ``+-MAX_COORDINATE``.

    Raises:
        ParameterError: an argument is not such numbers (text, flags and None refused);
            a :class:`~ivsrc.errors.ShapeError` for a centre of the wrong length.
    """

    amplitude: np.ndarray
    frequency: float
    center: np.ndarray | None = None
    omega: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        amp = np.atleast_1d(_validate.array("amplitude", self.amplitude, "rad"))
        n = amp.size
        if n == 0:
            raise ParameterError("amplitude", [], "one amplitude per joint, at least one [rad]")
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "amplitude", _validate.vector("amplitude", amp, n, unit="rad",
                                                          bound=MAX_COORDINATE))
        object.__setattr__(self, "frequency", _validate.scalar(
            "frequency", self.frequency, unit="Hz", low=0.0, high=MAX_FREQUENCY))
        object.__setattr__(self, "omega", 2 * np.pi * self.frequency)
        object.__setattr__(self, "center", np.zeros(n) if self.center is None else
                           _validate.vector("center", self.center, n, unit="rad",
                                       bound=MAX_COORDINATE))

    @property
    def goal(self) -> np.ndarray:
        """The centre the sine scans about."""
        return np.array(self.center, dtype=float)

    def sample(self, t: np.ndarray) -> ReferenceSample:
        """The sine at every time of ``t`` (vectorized)."""
        w = self.omega
        wt = w * np.asarray(t, dtype=float).reshape(-1, 1)
        a = self.amplitude
        return ReferenceSample(self.center + a * np.sin(wt), a * w * np.cos(wt),
                               -a * w * w * np.sin(wt))

    def at(self, t: float) -> ReferenceSample:
        """The sine at ``t`` [s]."""
        theta, dtheta, ddtheta = self.sample(np.array([t]))
        return ReferenceSample(theta[0], dtheta[0], ddtheta[0])


@dataclass(frozen=True, eq=False)
class SumReference(Reference):
    """The sum of references (e.g. waypoints plus a periodic scan on top): ``a + b``.

    Args:
        parts: Two or more references of the same number of joints.
    """

    parts: tuple[Reference, ...] = field(default=())

    def __post_init__(self) -> None:
        parts = self.parts
        if isinstance(parts, Reference) or not isinstance(parts, Sequence) or len(parts) < 2 \
                or not all(isinstance(p, Reference) for p in parts):
            raise PartError("parts", parts, "a sequence of two or more ivsrc.Reference")
        if len({p.n for p in parts}) != 1:
            raise ParameterError("parts", [p.n for p in parts], "references of one size")
        object.__setattr__(self, "parts", tuple(parts))
        object.__setattr__(self, "n", parts[0].n)

    @property
    def goal(self) -> np.ndarray | None:
        """The sum of the parts' goals (None if one has none)."""
        goals = [p.goal for p in self.parts]
        return None if any(g is None for g in goals) else _added(goals)  # type: ignore[arg-type]

    @property
    def end(self) -> float | None:
        """The latest of the parts' ends (None if one never rests)."""
        ends = [p.end for p in self.parts]
        return None if any(e is None for e in ends) else max(ends)  # type: ignore[type-var]

    def sample(self, t: np.ndarray) -> ReferenceSample:
        """The sum of the parts' samples."""
        rows = [p.sample(t) for p in self.parts]
        return ReferenceSample(*(_added([r[k] for r in rows]) for k in range(3)))

    def at(self, t: float) -> ReferenceSample:
        """The sum of the parts at ``t``."""
        rows = [p.at(t) for p in self.parts]
        return ReferenceSample(*(_added([r[k] for r in rows]) for k in range(3)))


def _added(arrays: list[np.ndarray]) -> np.ndarray:
    """``arrays[0] + arrays[1] + ...``, left to right (as ``sum`` adds them)."""
    out = np.asarray(arrays[0])
    for a in arrays[1:]:
        out = out + a
    return out

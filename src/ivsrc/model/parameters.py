"""Parameter sets: the nominal model the controller believes, the true one the plant is.

Both start from one :class:`~ivsrc.model.robot.Robot`. A :class:`ParameterSet`
scales masses and rotational inertias (globally or per link) and adds point
-mass payloads; :func:`build_model` applies it to a copy of the robot's model.
The paper's "10 % modeling error" is ``ParameterSet(mass_scale=1.1)`` on the
plant, its "1 kg unknown payload" a :class:`Payload` of 1 kg at the tip of
link 2 (:doc:`docs/conventions.md </conventions>`, "What the paper leaves open").

A parameter set also holds the joints' friction (viscous and Coulomb, the
URDF's ``<dynamics damping friction>``) and rotor inertia (Pinocchio's
``armature``): ``None`` keeps the model's value, a number or one value per
joint replaces it. Pinocchio stores them in ``model.damping``,
``model.friction`` and ``model.armature``; its ABA and CRBA include the
armature, and :class:`~ivsrc.sim.plant.PinocchioPlant` applies the friction.

A *link* here is the rigid body one controlled joint moves, with everything
rigidly fixed to it: after locking joints (reduced model) Pinocchio merges
those bodies into one inertia per joint, so a link is named either by its
joint or by the first link the joint carries.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .. import _validate
from ..errors import ParameterError, UnknownJointError
from .robot import Robot

__all__ = ["Payload", "ParameterSet", "ParameterSchedule", "build_model", "MAX_JOINT_VALUE",
           "MAX_MASS_ERROR", "MAX_PAYLOAD", "MAX_PHASES"]


@dataclass(frozen=True)
class Payload:
    """A point mass rigidly attached to a frame.

    Attributes:
        mass: Mass [kg], >= 0.
        frame: Name of the frame it is attached to; ``None`` means the
            robot's tip frame (for ``two_link``: the far end of link 2).
        offset: Position in that frame [m].
    """

    mass: float
    frame: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _validate.scalar(
            "payload mass", self.mass, unit="kg", low=0.0, low_open=False, high=MAX_PAYLOAD))
        object.__setattr__(self, "offset", tuple(_validate.vector(
            "payload offset", self.offset, 3, unit="m").tolist()))


@dataclass(frozen=True)
class ParameterSet:
    """Changes applied to the URDF's inertial parameters.

    Attributes:
        mass_scale: Factor on every link's mass and rotational inertia
            (about its centre of mass); 1.1 is a +10 % error. > 0.
        link_scales: Extra factor per link (joint or link name), applied on
            top of ``mass_scale``.
        payloads: Point masses added after scaling (not scaled).
        viscous: Viscous friction [N m s/rad] (``model.damping``), >= 0: one
            value for every joint or one per joint; ``None`` keeps the URDF's.
        coulomb: Coulomb friction [N m] (``model.friction``), >= 0, likewise.
        armature: Rotor inertia [kg m^2] added to each joint's diagonal of
            the mass matrix (``model.armature``), >= 0, likewise.
    """

    mass_scale: float = 1.0
    link_scales: Mapping[str, float] = field(default_factory=dict)
    payloads: tuple[Payload, ...] = ()
    viscous: float | tuple[float, ...] | None = None
    coulomb: float | tuple[float, ...] | None = None
    armature: float | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass_scale", _validate.scalar(
            "mass_scale", self.mass_scale, low=0.0, high=1.0 + MAX_MASS_ERROR))
        scales = {str(k): _validate.scalar(f"link_scales[{k!r}]", v, low=0.0)
                  for k, v in dict(self.link_scales).items()}
        object.__setattr__(self, "link_scales", scales)
        payloads = tuple(self.payloads)
        for p in payloads:
            if not isinstance(p, Payload):
                raise ParameterError("payloads", p, "a sequence of Payload")
        object.__setattr__(self, "payloads", payloads)
        for name, unit in _JOINT_FIELDS.items():
            object.__setattr__(self, name, _joint_values(name, getattr(self, name), unit))

    @classmethod
    def from_errors(cls, mass_error: float = 0.0, payload: float = 0.0,
                    payload_frame: str | None = None,
                    payload_offset: Sequence[float] = (0.0, 0.0, 0.0), *,
                    viscous: float | Sequence[float] | None = None,
                    coulomb: float | Sequence[float] | None = None,
                    armature: float | Sequence[float] | None = None) -> ParameterSet:
        """The true parameters of a relative mass error, one payload, and joint friction.

        Args:
            mass_error: ``e`` in true = nominal x (1 + e); > -1.
            payload: Payload mass [kg], >= 0 (0 adds none).
            payload_frame: Frame of the payload (default: the tip frame).
            payload_offset: Offset in that frame [m].
            viscous: Viscous friction [N m s/rad] (``None``: the URDF's).
            coulomb: Coulomb friction [N m] (``None``: the URDF's).
            armature: Rotor inertia [kg m^2] (``None``: the model's).
        """
        e = _validate.scalar("mass_error", mass_error, low=-1.0, high=MAX_MASS_ERROR)
        m = _validate.scalar("payload", payload, unit="kg", low=0.0, low_open=False,
                             high=MAX_PAYLOAD)
        offset = _validate.vector("payload_offset", payload_offset, 3, unit="m")
        loads = (Payload(m, payload_frame, (offset[0], offset[1], offset[2])),) if m > 0 else ()
        return cls(mass_scale=1.0 + e, payloads=loads, viscous=viscous,  # type: ignore[arg-type]
                   coulomb=coulomb, armature=armature)  # type: ignore[arg-type]


@dataclass(frozen=True)
class ParameterSchedule:
    """True parameters that change during the motion: ``(start time [s], ParameterSet)`` phases.

    Phase ``i`` is in force from the first sample at or after its start
    (:class:`~ivsrc.sim.switched.SwitchedPlant`); a payload picked up at 1 s is
    ``ParameterSchedule(((0.0, p), (1.0, replace(p, payloads=...))))``.

    Attributes:
        phases: The phases; the first starts at 0, the start times increase.
    """

    phases: tuple[tuple[float, ParameterSet], ...]

    def __post_init__(self) -> None:
        if isinstance(self.phases, (str, bytes)) or not isinstance(self.phases, Sequence) \
                or not self.phases:
            raise ParameterError("truth.phases", self.phases, "a non-empty list of (time [s], "
                                 "ParameterSet) pairs")
        if len(self.phases) > MAX_PHASES:  # each phase is a model built before the run
            raise ParameterError("truth.phases", f"{len(self.phases)} phases",
                                 f"at most {MAX_PHASES} phases")
        phases = []
        for i, item in enumerate(self.phases):
            if not (isinstance(item, Sequence) and len(item) == 2
                    and isinstance(item[1], ParameterSet)):
                raise ParameterError(f"truth.phases[{i}]", item, "a (time [s], ParameterSet) pair")
            phases.append((_validate.scalar(f"truth.phases[{i}] time", item[0], unit="s",
                                            low=0.0, low_open=False), item[1]))
        times = [t for t, _ in phases]
        if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ParameterError("truth.phases", times, "start times from 0, increasing [s]")
        object.__setattr__(self, "phases", tuple(phases))

    @property
    def first(self) -> ParameterSet:
        """The parameters the motion starts with."""
        return self.phases[0][1]


#: The per-joint fields of a ParameterSet -> their unit.
_JOINT_FIELDS = {"viscous": "N m s/rad", "coulomb": "N m", "armature": "kg m^2"}
#: Largest friction (N m s/rad, N m) and rotor inertia (kg m^2) a joint may be given.
MAX_JOINT_VALUE = 1e6
#: Largest relative mass error, true = nominal x (1 + e). An arm 11 times its model.
MAX_MASS_ERROR = 10.0
#: Largest payload [kg].
MAX_PAYLOAD = 1e6
#: Most phases a schedule of true parameters may have (``--payload-at``, ``truth.phases``):
#: each is a Pinocchio model built before the run.
MAX_PHASES = 1000
#: Those fields -> the Pinocchio model attribute they set.
_MODEL_FIELDS = {"viscous": "damping", "coulomb": "friction", "armature": "armature"}


def _joint_values(name: str, value: object, unit: str) -> float | tuple[float, ...] | None:
    """``None``, one number >= 0, or a tuple of them (validated; length checked later)."""
    if value is None:
        return None
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return _validate.scalar(name, value, unit=unit, low=0.0, low_open=False,
                                high=MAX_JOINT_VALUE)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ParameterError(name, value, f"None, a number >= 0 or one per joint [{unit}]")
    arr = _validate.vector(name, value, len(value), unit=unit, low=0.0, low_open=False)
    if np.any(arr > MAX_JOINT_VALUE):
        raise ParameterError(name, float(arr.max()), f"<= {MAX_JOINT_VALUE:g} [{unit}]")
    return tuple(arr.tolist())


def build_model(robot: Robot, parameters: ParameterSet | None = None) -> pin.Model:
    """A copy of ``robot.model`` with ``parameters`` applied.

    Args:
        robot: The robot whose URDF parameters are the starting point.
        parameters: What to change; ``None`` returns an unchanged copy.

    Raises:
        UnknownJointError: a link or payload frame is not in the model.
        ShapeError: a per-joint value (friction, armature) has the wrong length.
    """
    _validate.instance("robot", robot, Robot, "an ivsrc.Robot (load_robot)")
    if parameters is not None:
        _validate.instance("parameters", parameters, ParameterSet, "an ivsrc.ParameterSet")
    model = pin.Model(robot.model)
    p = parameters or ParameterSet()
    for name, attr in _MODEL_FIELDS.items():
        value = getattr(p, name)
        if value is not None:
            setattr(model, attr, _validate.vector(name, value, model.nv, broadcast=True))
    per_joint = np.full(model.njoints, p.mass_scale)
    for key, k in p.link_scales.items():
        per_joint[_joint_of_link(model, key)] *= k
    for j in range(1, model.njoints):
        if per_joint[j] == 1.0:
            continue  # the URDF's inertia, bit for bit
        model.inertias[j] = _scaled(model.inertias[j], float(per_joint[j]))
    for load in p.payloads:
        frame = load.frame or robot.tip_frame
        if not model.existFrame(frame):
            raise ParameterError("payload frame", frame,
                                 "a frame of the model (for example "
                                 f"{robot.tip_frame!r})")
        f = model.frames[model.getFrameId(frame)]
        point = f.placement.act(np.asarray(load.offset))
        model.inertias[f.parentJoint] = model.inertias[f.parentJoint] + pin.Inertia(
            load.mass, point, np.zeros((3, 3)))
    return model


def _scaled(inertia: pin.Inertia, k: float) -> pin.Inertia:
    """``inertia`` with its mass and rotational inertia (about the COM) times ``k``."""
    try:
        return pin.Inertia(inertia.mass * k, inertia.lever, inertia.inertia * k)
    except RuntimeError:
        # pin.Inertia refuses a rotational inertia with a principal value of -1e-20
        # (some URDFs): the dynamic parameters, linear in both at a fixed COM, do not.
        return pin.Inertia.FromDynamicParameters(k * inertia.toDynamicParameters())


def _joint_of_link(model: pin.Model, key: str) -> int:
    if model.existJointName(key):
        return model.getJointId(key)
    if model.existFrame(key, pin.FrameType.BODY):
        j = model.frames[model.getFrameId(key, pin.FrameType.BODY)].parentJoint
        if j > 0:
            return j
    raise UnknownJointError(key, [model.names[j] for j in range(1, model.njoints)],
                            "not a controlled joint or a link it moves")


def _interval(name: str, value: float | tuple[float, float], *, symmetric: bool,
              unit: str, low: float, low_open: bool) -> tuple[float, float]:
    if isinstance(value, (tuple, list)):
        if len(value) != 2:
            raise ParameterError(name, value, f"a number or a (low, high) pair [{unit}]")
        lo = _validate.scalar(name, value[0], unit=unit, low=low, low_open=low_open)
        hi = _validate.scalar(name, value[1], unit=unit, low=low, low_open=low_open)
        if hi < lo:
            raise ParameterError(name, value, f"a (low, high) pair with low <= high [{unit}]")
        return lo, hi
    if symmetric:
        x = abs(_validate.scalar(name, value, unit=unit))
        _validate.scalar(name, -x, unit=unit, low=low, low_open=low_open)
        return -x, x
    return 0.0, _validate.scalar(name, value, unit=unit, low=low, low_open=low_open)


@dataclass(frozen=True)
class UncertaintySet:
    """A box of true parameter sets around the nominal one.

    Attributes:
        mass_error: Relative error ``e`` of every link's mass and rotational
            inertia (true = nominal x (1 + e)): a number ``e`` means
            ``[-|e|, +|e|]`` (so it contains ``ivsrc simulate --mass-error e``),
            a pair ``(low, high)`` that interval, e.g. ``(0.0, 0.1)``; each > -1.
        payload: Unknown payload [kg]: a number ``m`` means ``[0, m]``, a
            pair that interval; each >= 0.
        payload_frame: Frame of the payload (default: the robot's tip frame).
        payload_offset: Offset in that frame [m].
        viscous: Viscous friction [N m s/rad] up to this (one value or one per
            joint): the box has corners without it and with it; ``None``: the
            URDF's, from 0 up to it where the robot's URDF declares any
            (:meth:`corners` given the robot), else in every corner.
        coulomb: Coulomb friction [N m], likewise.
    """

    mass_error: float | tuple[float, float] = 0.0
    payload: float | tuple[float, float] = 0.0
    payload_frame: str | None = None
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    viscous: float | tuple[float, ...] | None = None
    coulomb: float | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("viscous", "coulomb"):
            object.__setattr__(self, name, _joint_values(name, getattr(self, name),
                                                         _JOINT_FIELDS[name]))
        object.__setattr__(self, "mass_error", _interval(
            "mass_error", self.mass_error, symmetric=True, unit="1", low=-1.0, low_open=True))
        object.__setattr__(self, "payload", _interval(
            "payload", self.payload, symmetric=False, unit="kg", low=0.0, low_open=False))

    def corners(self, robot: Robot | None = None) -> list[tuple[str, ParameterSet]]:
        """The box's corners and its nominal point, as ``(label, ParameterSet)``.

        The label reads like the CLI flags, e.g. ``"mass_error=+0.1 payload=1kg"``;
        with friction in the box, `` friction=0`` or `` friction=max`` follows
        (`` friction=urdf`` for the URDF's, spanned from 0 when ``robot``, whose
        URDF declares friction, is given and the box names none: a real joint's
        friction is known no better than its masses).
        """
        out: list[tuple[str, ParameterSet]] = []
        seen: set[tuple[float, float]] = set()
        m_lo, m_hi = self.mass_error  # type: ignore[misc]
        p_lo, p_hi = self.payload  # type: ignore[misc]
        boxed = self.viscous is not None or self.coulomb is not None
        urdf = not boxed and robot is not None and bool(
            np.any(robot.model.damping) or np.any(robot.model.friction))
        levels = [(" friction=0", 0.0, 0.0), (" friction=urdf", None, None)] if urdf else [
            ("", None, None)] if not boxed else [
            (" friction=0", None if self.viscous is None else 0.0,
             None if self.coulomb is None else 0.0),
            (" friction=max", self.viscous, self.coulomb)]
        for e in sorted({0.0 if m_lo <= 0.0 <= m_hi else m_lo, m_lo, m_hi}):
            for m in sorted({p_lo, p_hi}):
                if (e, m) in seen:
                    continue
                seen.add((e, m))
                for suffix, vis, cou in levels:
                    label = f"mass_error={e:+g} payload={m:g}kg{suffix}"
                    out.append((label, ParameterSet.from_errors(
                        e, m, self.payload_frame, self.payload_offset, viscous=vis,
                        coulomb=cou)))
        return out

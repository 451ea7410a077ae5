"""Robots: a URDF or example-robot-data name -> a model of the controlled joints.

The joints that are not controlled are locked at a reference configuration
(Pinocchio reduced model), so every downstream object sees one model whose
velocity coordinates are exactly the controlled joints, in URDF order.

Robot files come from the ``example-robot-data`` wheel (which, from 4.4 on,
ships the files only). ``ivsrc`` finds them itself instead of depending on
``example-robot-data-loaders``, which pins ``example-robot-data`` to 5.0.0:
the registry below names the handful of arms this library supports by name;
any other robot is loaded from its URDF path.

Names used throughout ivsrc: ``q`` is a Pinocchio configuration (length
``nq``), ``theta`` the joint coordinates (length ``nv``: angles [rad] of
revolute and continuous joints, positions [m] of prismatic ones) and ``v``
the joint velocities. They differ only for continuous joints, whose
configuration is ``(cos, sin)``; :meth:`Robot.coordinates` and
:meth:`Robot.configuration` convert, through ``pin.difference`` and
``pin.integrate`` from the neutral configuration.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from .. import _validate
from ..constants import PAPER_ROBOT
from ..errors import ParameterError, PartError, UnknownJointError, UnknownRobotError, URDFError
from .registry import STANDARD_GRAVITY, RobotEntry, entry, robot_names
from .registry import version as _registry_version

__all__ = ["Robot", "RobotSpec", "load_robot", "robot_names", "example_robot_data_dir", "is_mjcf",
           "STANDARD_GRAVITY", "MAX_JOINTS", "MAX_MODEL_BYTES", "MAX_MODEL_DEPTH"]

#: Most joints a model file may declare (a 30-link chain runs; the parsers' memory and
#: Pinocchio's algorithms grow with it, and a file of 30 000 exhausts them).
MAX_JOINTS = 1000
#: Largest URDF or MJCF file read [bytes] (meshes are files of their own).
MAX_MODEL_BYTES = 64 << 20
#: Deepest nesting of XML elements a model file may have (Pinocchio's MJCF parser
#: recurses once per level and crashes the interpreter some 20 000 levels down).
MAX_MODEL_DEPTH = 512


#: Pinocchio's prismatic joint models along an axis (others say "Prismatic").
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ")


def example_robot_data_dir() -> Path:
    """Folder holding example-robot-data's ``robots`` folder (its package dir).

    ``EXAMPLE_ROBOT_DATA_DIR`` overrides the search of ``sys.path`` for the
    wheel's ``cmeel.prefix/share``.

    Raises:
        RobotError: example-robot-data is not installed.
    """
    env = os.environ.get("EXAMPLE_ROBOT_DATA_DIR")
    candidates = [Path(env)] if env else []
    candidates += [Path(p) / "cmeel.prefix" / "share" for p in sys.path if p]
    candidates.append(Path(sys.prefix) / "share")
    for c in candidates:
        if (c / "example-robot-data" / "robots").is_dir():
            return c
    raise URDFError("example-robot-data", "is not installed (pip install example-robot-data)")


@dataclass(frozen=True, eq=False)
class Robot:
    """A robot reduced to its controlled joints.

    Attributes:
        name: Short name or URDF stem.
        model: Pinocchio model of the controlled joints (URDF parameters,
            gravity set), the base every parameter set starts from.
        joint_names: The controlled joints, in model order.
        q_ref: Reference configuration of ``model`` (length nq).
        tip_frame: Default frame for a payload ("the tip").
        urdf_path: The URDF file.
        package_dirs: Folders that resolve ``package://`` mesh URIs.
        gravity: Magnitude of gravity along -z [m/s^2].
        welded: Joints of more than one degree of freedom (floating, planar,
            spherical) that are locked: the arm's base is welded to the world.
        mimic_locked: Joints that mimic another in the URDF, locked at the
            reference (ivsrc controls independent joints only).
    """

    name: str
    model: pin.Model
    joint_names: tuple[str, ...]
    q_ref: np.ndarray
    tip_frame: str
    urdf_path: Path
    package_dirs: tuple[str, ...]
    gravity: float
    _full_model: pin.Model = field(repr=False)
    _locked: tuple[int, ...] = field(repr=False)
    _q_full: np.ndarray = field(repr=False)
    welded: tuple[str, ...] = ()
    mimic_locked: tuple[str, ...] = ()

    @property
    def nv(self) -> int:
        """Number of controlled joints."""
        return self.model.nv

    @cached_property
    def identity(self) -> tuple[object, ...]:
        """What makes two loads the same robot (file, joints, the locked pose and gravity).

        A key for caches of anything computed from the model: two reductions of one
        URDF that lock the other joints at different poses are different arms.
        """
        return (str(self.urdf_path), self.joint_names, tuple(np.asarray(self._q_full).tolist()),
                self.gravity)

    @property
    def continuous(self) -> np.ndarray:
        """Boolean mask of the joints without limits (continuous joints)."""
        return np.array([self.model.nqs[j] == 2 for j in range(1, self.model.njoints)])

    @property
    def prismatic(self) -> np.ndarray:
        """Boolean mask of the prismatic joints (coordinates in metres)."""
        names = [self.model.joints[j].shortname() for j in range(1, self.model.njoints)]
        return np.array([n in _PRISMATIC or "Prismatic" in n for n in names], dtype=bool)

    @cached_property
    def _neutral(self) -> np.ndarray:
        return pin.neutral(self.model)

    def coordinates(self, q: np.ndarray) -> np.ndarray:
        """Joint coordinates ``theta`` [rad or m] (length nv) of a configuration ``q`` (length nq).

        ``theta = pin.difference(model, neutral, q)``: the configuration itself
        for revolute and prismatic joints, ``atan2(sin, cos)`` in (-pi, pi] for
        continuous ones.
        """
        return pin.difference(self.model, self._neutral, np.asarray(q, dtype=float))

    def configuration(self, theta: np.ndarray) -> np.ndarray:
        """Configuration ``q`` (length nq) of joint coordinates ``theta`` (length nv).

        ``q = pin.integrate(model, neutral, theta)``, the inverse of :meth:`coordinates`.
        """
        return pin.integrate(self.model, self._neutral, np.asarray(theta, dtype=float))

    def from_degrees(self, name: str, values: _validate.ArrayLike) -> np.ndarray:
        """Joint coordinates given in degrees (metres for prismatic joints), in SI [rad or m].

        One value is repeated for every joint; errors name the values ``name``.
        """
        x = _validate.vector(name, values, self.nv, unit="deg", broadcast=True)
        return np.where(self.prismatic, x, np.deg2rad(x))

    @property
    def theta_ref(self) -> np.ndarray:
        """Joint coordinates of the reference configuration ``q_ref`` [rad or m]."""
        return self.coordinates(self.q_ref)

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower joint limits [rad or m] (-inf where none)."""
        return self._limits()[0]

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper joint limits [rad or m] (+inf where none)."""
        return self._limits()[1]

    @property
    def effort_limits(self) -> np.ndarray:
        """The URDF's effort limits per joint [N m or N] (+inf where zero or missing)."""
        return _as_limit(self.model.effortLimit)

    @property
    def velocity_limits(self) -> np.ndarray:
        """The URDF's velocity limits per joint [rad/s or m/s] (+inf where zero or missing)."""
        return _as_limit(self.model.velocityLimit)

    def _limits(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for j in range(1, self.model.njoints):
            iq, iv = self.model.idx_qs[j], self.model.idx_vs[j]
            low, high = self.model.lowerPositionLimit[iq], self.model.upperPositionLimit[iq]
            # URDF writes lower = upper = 0 when a joint has no range: no limit.
            if self.model.nqs[j] == 1 and low < high:
                lo[iv], hi[iv] = low, high
        return lo, hi

    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry of the reduced robot (a copy; meshes load on first use).

        Raises:
            URDFError: a mesh cannot be found or read (pass ``package_dirs``).
        """
        return self._visual.copy()

    @cached_property
    def _visual(self) -> pin.GeometryModel:
        try:
            geom = pin.buildGeomFromUrdf(
                self._full_model, str(self.urdf_path), pin.GeometryType.VISUAL,
                package_dirs=list(self.package_dirs),
            )
        except (ValueError, RuntimeError) as exc:
            raise URDFError(str(self.urdf_path),
                            f"has visual meshes that could not be loaded ({str(exc).strip()}); "
                            "pass the folders that resolve package:// URIs "
                            "(package_dirs, --package-dir)") from None
        if not self._locked:
            return geom
        _, reduced = pin.buildReducedModel(self._full_model, geom, list(self._locked), self._q_full)
        return reduced


#: A URDF limit at or beyond this is "no limit" (urdfdom's and Pinocchio's sentinels).
NO_LIMIT = 1e30


def _as_limit(values: np.ndarray) -> np.ndarray:
    # URDF writes 0 (or nothing) for "no limit"; Pinocchio may fill max-float.
    out = np.array(values, dtype=float)
    out[~np.isfinite(out) | (out <= 0.0) | (out >= NO_LIMIT)] = np.inf
    return out


def _bundled_urdf_dir() -> Path:
    # An installed wheel carries urdf/ as package data (ivsrc/urdf); a source
    # checkout (editable install) has it at the top of the repository.
    here = Path(__file__).resolve().parents[1]
    for folder in (here / "urdf", here.parents[1] / "urdf"):
        if (folder / "two_link.urdf").is_file():
            return folder
    raise URDFError(str(here / "urdf" / "two_link.urdf"), "is missing from the installation")


def _resolve(robot: str | os.PathLike[str]) -> tuple[str, Path, RobotEntry | None, list[str]]:
    if not isinstance(robot, (str, os.PathLike)):
        raise PartError("robot", robot, "a robot name (robot_names()) or a URDF path")
    text = os.fspath(robot)
    known = entry(text)
    if known is not None:
        if known.bundled:
            return text, _bundled_urdf_dir() / known.urdf, known, [str(_bundled_urdf_dir())]
        if os.path.isabs(known.urdf):  # a registered robot of the user's
            return text, Path(known.urdf), known, [str(a) for a in
                                                   list(Path(known.urdf).parents)[:4]]
        share = example_robot_data_dir()
        return text, share / "example-robot-data" / "robots" / known.urdf, known, [str(share)]
    path = Path(text)
    if path.suffix.lower() in {".urdf", ".xml"} or path.exists() or os.sep in text:
        if not path.exists():
            raise URDFError(text, "does not exist")
        if not path.is_file():
            raise URDFError(text, "is not a file")
        # package://name/... resolves against a folder that holds name/: the URDF's
        # ancestors (a description package keeps its URDF two levels down), and
        # example-robot-data's share folder for its own files.
        dirs = [str(a) for a in list(path.resolve().parents)[:4]]
        share = example_robot_data_dir()
        if share.is_dir() and share in path.resolve().parents:
            dirs.append(str(share))
        return path.stem, path, None, dirs
    raise UnknownRobotError(text, robot_names())


def load_robot(
    robot: str | os.PathLike[str] = PAPER_ROBOT,
    *,
    joints: Sequence[str] | None = None,
    package_dirs: Sequence[str | os.PathLike[str]] | None = None,
    gravity: float | None = None,
    reference: Sequence[float] | np.ndarray | None = None,
) -> Robot:
    """Load a robot and reduce it to the controlled joints.

    Args:
        robot: A name from :func:`~ivsrc.model.registry.robot_names`, or a path to a URDF file or an
            MJCF file (read by Pinocchio's MJCF parser; no meshes for the viewer).
        joints: Names of the 1-DOF joints to control, in any order (the
            model keeps URDF order). Default: the registry's arm joints, or
            every 1-DOF joint of a URDF.
        package_dirs: Extra folders resolving ``package://`` URIs.
        gravity: Magnitude of gravity along -z [m/s^2]; default 9.8 for
            ``two_link`` (the paper's value) and 9.81 otherwise.
        reference: Configuration of the *full* model (length ``nq``) at
            which the other joints are locked; default the registry's
            reference (an SRDF state or a listed pose), else the neutral one.

    Returns:
        The reduced :class:`Robot`.

    Raises:
        UnknownRobotError: ``robot`` is neither a known name nor a file.
        URDFError: the URDF does not exist or does not parse.
        UnknownJointError: a joint is not in the model or is not 1-DOF.
        ParameterError: ``gravity`` or ``reference`` is invalid.
    """
    name, urdf, known, dirs = _resolve(robot)
    if package_dirs is not None:
        if isinstance(package_dirs, (str, bytes, os.PathLike)) or not all(
                isinstance(d, (str, os.PathLike)) for d in package_dirs):
            raise PartError("package_dirs", package_dirs, "a list of folders, e.g. ['meshes/']")
        dirs = [os.fspath(d) for d in package_dirs] + dirs
    full = _unclash(_parse(urdf))
    g = _validate.scalar("gravity", known.gravity if gravity is None and known else
                         (STANDARD_GRAVITY if gravity is None else gravity), unit="m/s^2",
                         low=0.0,
                         low_open=False)

    mimics = _mimic_joints(urdf)
    chosen = _chosen_joints(full, urdf, known, joints, mimics)
    q_full = _reference(full, urdf, known, reference)
    locked = tuple(full.getJointId(n) for n in full.names[1:] if n not in chosen)
    reduced = pin.buildReducedModel(full, list(locked), q_full) if locked else pin.Model(full)
    reduced.gravity = pin.Motion(np.array([0.0, 0.0, -g]), np.zeros(3))
    q_ref = _reduce_configuration(full, reduced, q_full)
    names = tuple(reduced.names[j] for j in range(1, reduced.njoints))
    _check_physics(reduced, q_ref, urdf)
    tip = (known.tip if known and known.tip else
           _default_tip(reduced, {full.names[j] for j in locked}))
    welded = tuple(full.names[j] for j in range(1, full.njoints) if full.nvs[j] > 1)
    return Robot(name=name, model=reduced, joint_names=names, q_ref=q_ref, tip_frame=tip,
                 urdf_path=Path(urdf), package_dirs=tuple(dirs), gravity=g,
                 _full_model=full, _locked=locked, _q_full=q_full, welded=welded,
                 mimic_locked=tuple(m for m in mimics if m not in chosen))


@dataclass(frozen=True)
class RobotSpec:
    """A robot by description: what :func:`load_robot` is called with (a scenario's robot).

    Attributes:
        name: A registry name (:func:`~ivsrc.model.registry.robot_names`) or a URDF or MJCF path.
        joints: The controlled joints, in any order (None: the registry's or every 1-DOF one).
        package_dirs: Extra folders resolving ``package://`` URIs.
        gravity: Magnitude of gravity along -z [m/s^2] (None: the robot's default).
        locked: Configuration of the *full* model at which the other joints are
            locked (None: the registry's reference).
    """

    name: str = PAPER_ROBOT
    joints: tuple[str, ...] | None = None
    package_dirs: tuple[str, ...] = ()
    gravity: float | None = None
    locked: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, (str, os.PathLike)) or not os.fspath(self.name):
            raise PartError("robot.name", self.name, "a robot name or a URDF path")
        object.__setattr__(self, "name", os.fspath(self.name))
        for key in ("joints", "package_dirs"):
            value = getattr(self, key)
            if value is None:
                continue
            if isinstance(value, (str, bytes)) or not all(isinstance(x, str) for x in value):
                raise PartError(f"robot.{key}", value, "a list of names")
            object.__setattr__(self, key, tuple(value))
        if self.gravity is not None:
            object.__setattr__(self, "gravity", _validate.scalar(
                "robot.gravity", self.gravity, unit="m/s^2", low=0.0, low_open=False))
        if self.locked is not None:
            object.__setattr__(self, "locked", tuple(_validate.vector(
                "robot.locked", self.locked, int(np.size(self.locked))).tolist()))

    def load(self) -> Robot:
        """The robot (loaded once per process for equal specs; a registration reloads)."""
        return _load_cached(self, _registry_version())


@lru_cache(maxsize=16)
def _load_cached(spec: RobotSpec, version: int) -> Robot:
    return load_robot(spec.name, joints=spec.joints, package_dirs=spec.package_dirs or None,
                      gravity=spec.gravity, reference=spec.locked)


def is_mjcf(path: Path) -> bool:
    """Whether ``path`` holds an MJCF model (its root element is ``<mujoco>``), not a URDF."""
    try:
        for _, element in ElementTree.iterparse(path, events=("start",)):
            return bool(element.tag == "mujoco")
    except (ElementTree.ParseError, OSError):
        return False
    return False


def _parse(urdf: Path) -> pin.Model:
    """The model of a URDF or an MJCF file; a failure names the parser's reason.

    urdfdom prints its reason to fd 2, which is captured for the message.
    """
    build = pin.buildModelFromMJCF if is_mjcf(urdf) else pin.buildModelFromUrdf
    fmt = "MJCF" if build is pin.buildModelFromMJCF else "URDF"
    _check_model_size(urdf, fmt)
    with tempfile.TemporaryFile(mode="w+b") as log:
        saved = os.dup(2)
        try:
            sys.stderr.flush()
            os.dup2(log.fileno(), 2)
            try:
                return build(str(urdf))
            finally:
                os.dup2(saved, 2)
        except (RuntimeError, ValueError) as exc:
            log.seek(0)
            said = [ln.strip() for ln in log.read().decode(errors="replace").splitlines()
                    if ln.strip()]
            text = str(exc)
            # Pinocchio's MJCF parser says where it failed first and why after "message:".
            why = text.split("message:", 1)[1].strip().splitlines() if "message:" in text else []
            reason = why[0] if why else said[0] if said else text.splitlines()[0]
            raise URDFError(str(urdf), f"could not be parsed: {reason}", fmt) from None
        finally:
            os.close(saved)


def _check_model_size(path: Path, fmt: str) -> None:
    """Refuse a model file too large, too deep or with too many joints before a parser sees it.

    Read with expat incrementally (it does not recurse), each element dropped once read.
    """
    size = path.stat().st_size
    if size > MAX_MODEL_BYTES:
        raise URDFError(str(path), f"is {size} bytes, over the {MAX_MODEL_BYTES} a model may "
                        "have", fmt)
    depth = joints = 0
    try:
        for event, element in ElementTree.iterparse(path, events=("start", "end")):
            if event == "start":
                depth += 1
                joints += element.tag == "joint"
                if depth > MAX_MODEL_DEPTH or joints > MAX_JOINTS:
                    what = (f"nests elements over {MAX_MODEL_DEPTH} deep" if depth >
                            MAX_MODEL_DEPTH else f"declares over {MAX_JOINTS} joints")
                    raise URDFError(str(path), f"{what} (the most a model may)", fmt)
            else:
                depth -= 1
                element.clear()
    except ElementTree.ParseError as exc:
        raise URDFError(str(path), f"could not be parsed: {exc}", fmt) from None


def _unclash(full: pin.Model) -> pin.Model:
    """Rename a link frame that has its joint's name to ``<name>_link``.

    Pinocchio's reduction cannot tell the two apart (anymal_c names each link after its joint).
    """
    counts = Counter(f.name for f in full.frames)
    for i, frame in enumerate(full.frames):
        if counts[frame.name] > 1 and frame.type == pin.FrameType.BODY:
            frame.name = f"{frame.name}_link"
            full.frames[i] = frame
    return full


def _check_physics(model: pin.Model, q_ref: np.ndarray, urdf: Path) -> None:
    """Masses >= 0, rotational inertias positive semi-definite, a positive-definite mass matrix.

    Raises:
        URDFError: naming the joint whose body is wrong, or the one that moves no mass.
    """
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        rot = np.asarray(inertia.inertia)
        if not (np.isfinite(inertia.mass) and np.isfinite(rot).all()):
            raise URDFError(str(urdf), f"has a non-finite mass or inertia on the body of joint "
                            f"{model.names[j]!r}")
        if inertia.mass < 0 or np.linalg.eigvalsh(0.5 * (rot + rot.T))[0] < -1e-12:
            raise URDFError(str(urdf), f"has a negative mass or a rotational inertia that is not "
                            f"positive semi-definite on the body of joint {model.names[j]!r} "
                            f"(mass {inertia.mass:g} kg)")
    m = pin.crba(model, model.createData(), q_ref)
    values, vectors = np.linalg.eigh(0.5 * (m + m.T))
    if not values[0] > 1e-9 * max(values[-1], 1e-12):
        joint = model.names[1 + int(np.argmax(np.abs(vectors[:, 0])))]
        raise URDFError(str(urdf), f"gives a singular mass matrix at the reference configuration "
                        f"(smallest eigenvalue {values[0]:.3g}): joint {joint!r} moves no mass "
                        "(massless links, or a zero joint axis)")


def _mimic_joints(urdf: Path) -> dict[str, str]:
    """URDF joints with a ``<mimic joint="...">`` tag -> the joint they follow."""
    try:
        root = ElementTree.parse(urdf).getroot()
    except (ElementTree.ParseError, OSError):
        return {}  # Pinocchio parsed it: a file ElementTree cannot read has no mimic to find
    return {j.get("name", ""): m.get("joint", "") for j in root.iter("joint")
            for m in j.findall("mimic")}


def _chosen_joints(full: pin.Model, urdf: Path, known: RobotEntry | None,
                   joints: Sequence[str] | None, mimics: dict[str, str]) -> list[str]:
    """The controlled joints: the given ones (checked), the registry's, or every 1-DOF joint.

    A joint that mimics another is never chosen by default, and refused when named.
    """
    one_dof = [full.names[j] for j in range(1, full.njoints) if full.nvs[j] == 1]
    if not one_dof:
        raise URDFError(str(urdf), "has no 1-DOF joint to control")
    if joints is None:
        if known and known.joints:
            return list(known.joints)
        return [j for j in one_dof if j not in mimics] or one_dof
    if not isinstance(joints, (str, Sequence)):
        raise PartError("joints", joints, "a list of joint names")
    chosen = [joints] if isinstance(joints, str) else list(joints)
    if not chosen:
        raise ParameterError("joints", [], "a non-empty list of joint names")
    for jn in chosen:
        if jn not in one_dof:
            why = "not 1-DOF" if full.existJointName(jn) else "not in the model"
            raise UnknownJointError(jn, one_dof, why)
    if len(set(chosen)) != len(chosen):
        raise ParameterError("joints", chosen, "a list of distinct joint names")
    for jn in chosen:
        if jn in mimics:
            raise ParameterError("joints", jn, f"independent joints; {jn!r} mimics "
                                 f"{mimics[jn]!r} in the URDF (control {mimics[jn]!r}; "
                                 f"{jn!r} is then locked)")
    return chosen


def _reference(full: pin.Model, urdf: Path, known: RobotEntry | None,
               reference: Sequence[float] | np.ndarray | None) -> np.ndarray:
    if reference is not None:
        return _validate.vector("reference", reference, full.nq)
    q = _neutral_in_limits(full)
    if known and known.srdf and known.state:
        srdf = Path(known.srdf) if os.path.isabs(known.srdf) else urdf.parents[2] / known.srdf
        pin.loadReferenceConfigurations(full, str(srdf), False)
        q = _into_limits(full, np.array(full.referenceConfigurations[known.state]))
    elif known and known.reference:
        idx = [full.idx_qs[j] for j in range(1, full.njoints) if full.nqs[j] == 1]
        q[idx[: len(known.reference)]] = known.reference
    return q


def _neutral_in_limits(model: pin.Model) -> np.ndarray:
    """Pinocchio's neutral configuration, with a 1-DOF joint whose range excludes 0 at its centre.

    A URDF's zero can lie outside its own range (Panda's joint 4 spans [-176, -4] deg); a
    default start there would be refused as outside the limits the user never chose.
    """
    q = pin.neutral(model)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for j in range(1, model.njoints):
        if model.nqs[j] != 1:
            continue
        i = model.idx_qs[j]
        if np.isfinite(lo[i]) and np.isfinite(hi[i]) and not lo[i] <= q[i] <= hi[i]:
            q[i] = 0.5 * (lo[i] + hi[i])
    return q


def _into_limits(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Shift 1-DOF revolute angles by 2 pi k into their URDF range where that is possible.

    An SRDF state may write an angle one turn off its range (kinova's arm_up).
    """
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for j in range(1, model.njoints):
        if model.nqs[j] != 1 or "Prismatic" in model.joints[j].shortname():
            continue
        i = model.idx_qs[j]
        if not (np.isfinite(lo[i]) and np.isfinite(hi[i])) or lo[i] <= q[i] <= hi[i]:
            continue
        shifted = q[i] + 2.0 * np.pi * np.ceil((lo[i] - q[i]) / (2.0 * np.pi))
        if lo[i] <= shifted <= hi[i]:
            q[i] = shifted
    return q


def _reduce_configuration(full: pin.Model, reduced: pin.Model, q_full: np.ndarray) -> np.ndarray:
    q = np.empty(reduced.nq)
    for j in range(1, reduced.njoints):
        jf = full.getJointId(reduced.names[j])
        q[reduced.idx_qs[j]: reduced.idx_qs[j] + reduced.nqs[j]] = \
            q_full[full.idx_qs[jf]: full.idx_qs[jf] + full.nqs[jf]]
    return q


#: Frame names that say "tool" (preferred as the default payload frame).
_TOOL = re.compile(r"tool|tcp|eef|end_effector|flange|gripper_frame|(^|_)gripper$|(^|_)ee($|_)",
                   re.I)


def _default_tip(model: pin.Model, locked: set[str]) -> str:
    """The payload's default frame: a tool frame (the deepest, by joints from the base).

    Without one, the deepest frame of the last controlled joint; never a frame behind
    a locked joint (a finger or a wheel).
    """
    def depth(j: int) -> int:
        d = 0
        while j > 0:
            j, d = model.parents[j], d + 1
        return d

    tools = [i for i, f in enumerate(model.frames) if _TOOL.search(f.name) and f.parentJoint > 0]
    if tools:
        return model.frames[max(tools, key=lambda i: (depth(model.frames[i].parentJoint),
                                                      i))].name
    last = model.njoints - 1

    def chain(i: int) -> list[str]:
        names: list[str] = []
        while (model.frames[i].parentJoint == last and model.frames[i].type != pin.FrameType.JOINT
               and len(names) < len(model.frames)):  # a frame may be its own previous one
            names.append(model.frames[i].name)
            i = model.frames[i].parentFrame
        return names

    frames = [i for i, f in enumerate(model.frames) if f.parentJoint == last]
    free = [i for i in frames if not locked.intersection(chain(i))]
    tools = [i for i in free if _TOOL.search(model.frames[i].name)]
    pool = tools or free or frames
    if not pool:
        return model.names[last]
    return model.frames[max(pool, key=lambda i: (len(chain(i)), i))].name

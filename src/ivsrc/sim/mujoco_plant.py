"""A second, independent engine: MuJoCo as the plant.

Every number ivsrc reports otherwise comes from one engine (Pinocchio's ABA
integrated by ivsrc's RK4). :class:`MujocoPlant` integrates the same arm
with MuJoCo (``mj_step``), so a result can be cross-checked, and an arm kept
in MJCF can be driven:

- :meth:`MujocoPlant.from_robot` writes the true model (the robot's
  Pinocchio model with a :class:`~ivsrc.model.parameters.ParameterSet`
  applied, locked joints already fused) as MJCF: one body per joint, its
  placement, axis, mass, centre of mass and full inertia, the joints'
  damping and armature, gravity. Both engines then hold the same numbers
  (``tests/test_mujoco_plant.py`` compares the mass matrices to 1e-9), and
  what differs is only how each computes and integrates the dynamics.
- :meth:`MujocoPlant.from_mjcf` loads any MJCF file and maps the robot's
  joints to its joints by name (a name missing, or a joint that is not a
  hinge or slide, is refused naming it).

The torque is held over the step as ``qfrc_applied`` (zero-order hold, as
:class:`~ivsrc.sim.plant.PinocchioPlant`). Integrators: ``"rk4"`` (MuJoCo's
classic RK4, the same scheme as ivsrc's) for cross-checking, and
``"implicitfast"`` for speed. ``substeps`` MuJoCo steps make one plant step.
MuJoCo is an optional extra: ``pip install "ivsrc[mujoco]"``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin

from .. import _validate
from .._choices import INTEGRATORS as INTEGRATORS
from .._choices import PLANTS as PLANTS
from ..errors import ParameterError, PartError, RobotError
from ..model.parameters import ParameterSet, build_model
from ..model.robot import Robot
from .plant import Plant, PlantSpec, PlantState

__all__ = ["MujocoPlant", "MujocoPlantSpec", "INTEGRATORS", "PLANTS", "mjcf_from_model",
           "NOSLIP_ITERATIONS"]

#: MuJoCo no-slip iterations of an arm with joint friction (``frictionloss``): they make
#: the soft friction constraint hard (5 and 100 give the same z1 run, docs/engines.md).
NOSLIP_ITERATIONS = 20

#: Pinocchio joint types written as MuJoCo joints: (MJCF type, axis or None for unaligned).
_JOINTS = {"JointModelRX": ("hinge", (1, 0, 0)), "JointModelRY": ("hinge", (0, 1, 0)),
           "JointModelRZ": ("hinge", (0, 0, 1)), "JointModelRevoluteUnaligned": ("hinge", None),
           "JointModelPX": ("slide", (1, 0, 0)), "JointModelPY": ("slide", (0, 1, 0)),
           "JointModelPZ": ("slide", (0, 0, 1)), "JointModelPrismaticUnaligned": ("slide", None)}


#: MuJoCo's warnings since the last compile, kept here instead of printed and logged to
#: MUJOCO_LOG.TXT in the working directory (MuJoCo's default).
WARNINGS: list[str] = []


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise ParameterError("plant", "mujoco", "installed with its extra: pip install "
                             "'ivsrc[mujoco]'") from None
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(WARNINGS.append)
    return mujoco


def _vec(x: Any) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def mjcf_from_model(model: pin.Model, name: str = "ivsrc") -> str:
    """MJCF of a Pinocchio model: its joints, placements, inertias, damping, armature, gravity.

    Raises:
        RobotError: a joint MuJoCo cannot take as a hinge or a slide.
    """
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)

    def body(j: int, depth: int) -> str:
        kind = model.joints[j].shortname()
        if kind not in _JOINTS:
            raise RobotError(f"joint {model.names[j]!r} is a {kind}: the MuJoCo plant takes "
                             "revolute and prismatic joints")
        mj_type, axis = _JOINTS[kind]
        if axis is None:
            axis = model.joints[j].extract().axis
        place, inertia = model.jointPlacements[j], model.inertias[j]
        quat = pin.Quaternion(place.rotation)
        i3 = inertia.inertia
        pad = "  " * depth
        lines = [f'{pad}<body name="{model.names[j]}_body" pos="{_vec(place.translation)}" '
                 f'quat="{_vec([quat.w, quat.x, quat.y, quat.z])}">',
                 f'{pad}  <joint name="{model.names[j]}" type="{mj_type}" axis="{_vec(axis)}" '
                 f'damping="{float(model.damping[model.idx_vs[j]])!r}" '
                 f'armature="{float(model.armature[model.idx_vs[j]])!r}" '
                 f'frictionloss="{float(model.friction[model.idx_vs[j]])!r}"/>',
                 f'{pad}  <inertial pos="{_vec(inertia.lever)}" '
                 f'mass="{max(inertia.mass, 1e-9)!r}" fullinertia="'
                 f'{_vec([i3[0, 0], i3[1, 1], i3[2, 2], i3[0, 1], i3[0, 2], i3[1, 2]])}"/>']
        lines += [body(c, depth + 1) for c in children.get(j, [])]
        lines.append(f"{pad}</body>")
        return "\n".join(lines)

    tree = "\n".join(body(j, 2) for j in children.get(0, []))
    # frictionloss is a soft constraint unless MuJoCo's no-slip pass makes it hard: with it,
    # a joint under its friction level sticks, as on the Pinocchio plant (docs/engines.md).
    noslip = f' noslip_iterations="{NOSLIP_ITERATIONS}"' if np.any(model.friction > 0) else ""
    return (f'<mujoco model="{name}">\n'
            '  <compiler angle="radian" inertiafromgeom="false" boundinertia="1e-12"/>\n'
            f'  <option gravity="{_vec(model.gravity.linear)}"{noslip}/>\n'
            f"  <worldbody>\n{tree}\n  </worldbody>\n</mujoco>\n")


class MujocoPlant(Plant):
    """The arm in MuJoCo: ``mj_step`` under a torque held over the step.

    Build it with :meth:`from_robot` or :meth:`from_mjcf`.

    Args:
        robot: The robot whose coordinates the plant's state is.
        mj_model: A ``mujoco.MjModel`` holding a joint for each of the robot's joints.
        integrator: ``"rk4"`` or ``"implicitfast"``.
        substeps: MuJoCo steps per plant step, >= 1.
    """

    def __init__(self, robot: Robot, mj_model: Any, *, integrator: str = "rk4",
                 substeps: int = 1) -> None:
        mujoco = _mujoco()
        _validate.instance("robot", robot, Robot, "an ivsrc.Robot (load_robot)")
        _validate.instance("mj_model", mj_model, mujoco.MjModel, "a mujoco.MjModel")
        if robot.model.nq != robot.nv:
            raise RobotError("the MuJoCo plant takes robots whose configuration is their "
                             "joint coordinates (no continuous joints)")
        if integrator not in INTEGRATORS:
            raise ParameterError("integrator", integrator, f"one of {', '.join(INTEGRATORS)}")
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) \
                or substeps < 1:
            raise ParameterError("substeps", substeps, "an integer >= 1")
        substeps = int(substeps)
        self.robot, self.mj_model, self.integrator = robot, mj_model, integrator
        #: The parameter set the model was written from (None for an MJCF file's model).
        self.parameters: ParameterSet | None = None
        self._substeps = substeps
        mj_model.opt.integrator = (mujoco.mjtIntegrator.mjINT_RK4 if integrator == "rk4"
                                   else mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
        # A state that blows up must stay blown up (MuJoCo would reset it to the start and
        # go on): the simulator then says "diverged", as on the Pinocchio plant. Contacts
        # are off: the controller's model has none (free-space arm motions).
        mj_model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET) | int(
            mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.mj_data = mujoco.MjData(mj_model)
        self._qpos, self._dof = _joint_map(mujoco, mj_model, robot.joint_names)
        n = robot.nv
        # The model written from the robot holds its joints in its order and nothing else:
        # whole-array copies then, not fancy indexing (a third of a step on Panda).
        self._whole = bool(mj_model.nq == mj_model.nv == n
                           and np.array_equal(self._qpos, np.arange(n))
                           and np.array_equal(self._dof, np.arange(n)))
        self._step = mujoco.mj_step
        # MjData's arrays stay where they are: their views, and the step length, are kept
        # (looking each up again cost 0.8 us of a 4.9 us step on Panda, measured).
        self._arrays = (self.mj_data.qpos, self.mj_data.qvel, self.mj_data.qfrc_applied)
        self._bad = self.mj_data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)]
        self._dt = math.nan

    @classmethod
    def from_robot(cls, robot: Robot, parameters: ParameterSet | None = None, *,
                   integrator: str = "rk4", substeps: int = 1) -> MujocoPlant:
        """The robot's true model (``parameters`` applied) written as MJCF and compiled."""
        mujoco = _mujoco()
        params = ParameterSet() if parameters is None else parameters
        _validate.instance("parameters", params, ParameterSet, "an ivsrc.ParameterSet")
        model = build_model(robot, params)
        plant = cls(robot, mujoco.MjModel.from_xml_string(mjcf_from_model(model)),
                    integrator=integrator, substeps=substeps)
        plant.parameters = params
        return plant

    @classmethod
    def from_mjcf(cls, robot: Robot, path: str | Path, *, integrator: str = "rk4",
                  substeps: int = 1, mass_scale: float = 1.0) -> MujocoPlant:
        """An MJCF file's model, its joints found by the robot's joint names.

        ``mass_scale`` multiplies every body's mass and rotational inertia (about its
        centre of mass), as :attr:`.ParameterSet.mass_scale` does on the Pinocchio side.
        """
        mujoco = _mujoco()
        if not isinstance(path, (str, os.PathLike)):
            raise PartError("path", path, "an MJCF file's path (str or pathlib.Path)")
        file = Path(path)
        if not file.is_file():
            raise ParameterError("mjcf", str(path), "an existing MJCF file")
        scale = _validate.scalar("mass_scale", mass_scale, low=0.0, high=MAX_MASS_SCALE)
        WARNINGS.clear()
        try:
            mj_model = mujoco.MjModel.from_xml_path(str(file))
        except ValueError as exc:
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else "no reason given"
            raise ParameterError("mjcf", str(path), f"an MJCF MuJoCo compiles ({reason})") from None
        if WARNINGS or not _finite_model(mj_model):
            raise ParameterError("mjcf", str(path), "an MJCF of finite numbers (no negative "
                                 "damping, armature, friction or stiffness) MuJoCo compiles "
                                 "without a warning (" + (WARNINGS[0].strip() if WARNINGS
                                                           else "a value out of range") + ")")
        plant = cls(robot, mj_model, integrator=integrator, substeps=substeps)
        _same_arm(plant, robot, str(path))
        mj_model.body_mass[1:] *= scale
        mj_model.body_inertia[1:] *= scale
        return plant

    def substeps(self, dt: float) -> int:
        """MuJoCo steps in one plant step."""
        return self._substeps

    @property
    def viscous(self) -> np.ndarray:
        """MuJoCo's joint damping [N m s/rad] of the robot's joints (what the model holds)."""
        return np.array(self.mj_model.dof_damping[self._dof], dtype=float)

    @property
    def armature(self) -> np.ndarray:
        """MuJoCo's rotor inertia [kg m^2] of the robot's joints."""
        return np.array(self.mj_model.dof_armature[self._dof], dtype=float)

    @property
    def stiffness(self) -> np.ndarray:
        """MuJoCo's joint stiffness [N m/rad] of the robot's joints (the controller has none)."""
        return np.array([self.mj_model.jnt_stiffness[self.mj_model.dof_jntid[d]]
                         for d in self._dof], dtype=float)

    @property
    def frictionloss(self) -> np.ndarray:
        """MuJoCo's dry friction (``frictionloss``, a constraint) [N m] of the robot's joints."""
        return np.array(self.mj_model.dof_frictionloss[self._dof], dtype=float)

    @property
    def effort_limits(self) -> np.ndarray:
        """The largest torque [N m] the model lets act on each joint (inf where none).

        The joint's ``actuatorfrcrange`` and the ``forcerange`` of actuators that
        drive it, when limited: what the model's drives can give. The plant applies
        ivsrc's torque directly, so a caller enforces these (``TorqueLimit``).
        """
        m = self.mj_model
        out = np.full(self.robot.nv, np.inf)
        joints = [int(m.dof_jntid[d]) for d in self._dof]
        for i, jid in enumerate(joints):
            if m.jnt_actfrclimited[jid]:
                out[i] = min(out[i], float(np.max(np.abs(m.jnt_actfrcrange[jid]))))
        for a in range(m.nu):
            if int(m.actuator_trntype[a]) == 0 and int(m.actuator_trnid[a, 0]) in joints \
                    and m.actuator_forcelimited[a]:
                i = joints.index(int(m.actuator_trnid[a, 0]))
                # The joint feels gear x the actuator's force.
                out[i] = min(out[i], abs(float(m.actuator_gear[a, 0]))
                             * float(np.max(np.abs(m.actuator_forcerange[a]))))
        return out

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo's joint-space inertia at ``q`` [kg m^2], in the robot's joint order."""
        mujoco = _mujoco()
        d = self.mj_data
        d.qpos[self._qpos] = q
        mujoco.mj_forward(self.mj_model, d)
        full = np.zeros((self.mj_model.nv, self.mj_model.nv))
        mujoco.mj_fullM(self.mj_model, d, full)
        return full[np.ix_(self._dof, self._dof)]

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> PlantState:
        """The state after ``dt`` [s] under constant ``tau``: ``substeps`` calls of ``mj_step``."""
        m, d = self.mj_model, self.mj_data
        if dt != self._dt:
            m.opt.timestep = dt / self._substeps
            self._dt = dt
        qpos, qvel, qfrc = self._arrays
        if self._whole:
            qpos[:], qvel[:], qfrc[:] = q, v, tau
        else:
            qpos[self._qpos], qvel[self._dof], qfrc[self._dof] = q, v, tau
        for _ in range(self._substeps):
            self._step(m, d)
        if self._bad.number:  # MuJoCo found the acceleration not finite or huge
            return PlantState(np.full(self.robot.nv, np.nan), np.full(self.robot.nv, np.nan))
        if self._whole:
            return PlantState(qpos.copy(), qvel.copy())
        return PlantState(qpos[self._qpos], qvel[self._dof])  # fancy indexing copies


@dataclass(frozen=True)
class MujocoPlantSpec(PlantSpec):
    """MuJoCo as the plant: the true model written as MJCF, or an MJCF file of the arm.

    Attributes:
        integrator: MuJoCo's integrator, ``"rk4"`` or ``"implicitfast"``.
        mjcf: An MJCF file that *is* the true arm (None: the robot's true model
            written as MJCF). Of the true parameters, only the mass scale applies
            to a file (its own damping, armature and friction are the arm's).
    """

    kind: ClassVar[str] = "mujoco"
    integrator: str = "rk4"
    mjcf: str | None = None

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise ParameterError("plant.integrator", self.integrator,
                                 " or ".join(f"'{i}'" for i in INTEGRATORS))
        if self.mjcf is not None:
            if not isinstance(self.mjcf, (str, os.PathLike)):
                raise PartError("plant.mjcf", self.mjcf, "an MJCF file's path")
            object.__setattr__(self, "mjcf", os.fspath(self.mjcf))

    def build(self, robot: Robot, truth: ParameterSet) -> MujocoPlant:
        """The :class:`MujocoPlant` of ``truth`` (or of the file, its masses scaled)."""
        if self.mjcf is None:
            return MujocoPlant.from_robot(robot, truth, integrator=self.integrator)
        if truth.payloads or truth.link_scales or any(
                getattr(truth, k) is not None for k in ("viscous", "coulomb", "armature")):
            flag = "payload" if truth.payloads else "viscous, coulomb, armature, link_scales"
            raise ParameterError(f"truth.{flag}", "given", "left out with an MJCF plant (the "
                                 "file is the true arm, its own damping and armature "
                                 "included; truth.mass_scale scales its masses)")
        return MujocoPlant.from_mjcf(robot, self.mjcf, integrator=self.integrator,
                                     mass_scale=truth.mass_scale)


#: Largest mass scale a file's model may be given (ParameterSet's own bound).
MAX_MASS_SCALE = 11.0
#: Relative difference of mass matrix or gravity torque at which two parses are not one arm.
SAME_ARM_RTOL = 1e-6


def _finite_model(m: Any) -> bool:
    """Whether the numbers the dynamics use are finite, and the joints' losses not negative."""
    arrays = (m.body_pos, m.body_quat, m.body_ipos, m.body_iquat, m.body_mass, m.body_inertia,
              m.jnt_axis, m.jnt_pos, m.dof_damping, m.dof_armature, m.dof_frictionloss,
              m.jnt_stiffness, m.opt.gravity)
    losses = (m.dof_damping, m.dof_armature, m.dof_frictionloss, m.jnt_stiffness)
    return (all(np.isfinite(np.asarray(a)).all() for a in arrays)
            and all((np.asarray(a) >= 0).all() for a in losses))


def _same_arm(plant: MujocoPlant, robot: Robot, path: str) -> None:
    """Refuse a file whose MuJoCo model is not the arm the controller's model describes.

    Joints the robot does not control would move freely in MuJoCo; a file that the
    two parsers read differently (a frame, an Euler sequence, a non-unit rotation
    axis) or a gravity that differs would give each side another arm. Compared:
    the mass matrix and the gravity torque at the reference and a second pose.
    """
    m = plant.mj_model
    if m.nv != robot.nv:
        names = [m.joint(j).name for j in range(m.njnt) if m.joint(j).name not in
                 robot.joint_names]
        raise ParameterError("mjcf", path, f"a model with only the robot's joints: {m.nv} "
                             f"degrees of freedom against {robot.nv} (also {names})")
    mujoco, d, data = _mujoco(), plant.mj_data, robot.model.createData()
    for q in (robot.theta_ref, robot.theta_ref + 0.3):
        d.qpos[plant._qpos], d.qvel[:] = q, 0.0
        mujoco.mj_forward(m, d)
        gravity = d.qfrc_bias[plant._dof]
        mass = plant.mass_matrix(q)
        ref_mass = pin.crba(robot.model, data, q)
        ref_mass = np.triu(ref_mass) + np.triu(ref_mass, 1).T
        ref_gravity = pin.rnea(robot.model, data, q, np.zeros(robot.nv), np.zeros(robot.nv))
        scale = 1.0 + np.abs(ref_mass).max() + np.abs(ref_gravity).max()
        gap = max(np.abs(mass - ref_mass).max(), np.abs(gravity - ref_gravity).max())
        if not gap <= SAME_ARM_RTOL * scale:
            raise ParameterError("mjcf", path, "a file Pinocchio and MuJoCo read as one arm "
                                 f"(mass matrix or gravity torque differ by {gap:.3g} at "
                                 f"q = {np.round(q, 3).tolist()}; gravity {m.opt.gravity.tolist()} "
                                 "in the file, "
                                 f"{robot.model.gravity.linear.tolist()} for the controller)")


def _joint_map(mujoco: Any, mj_model: Any, names: tuple[str, ...]
               ) -> tuple[np.ndarray, np.ndarray]:
    """``qpos`` and ``dof`` addresses of the named joints; refuses what does not map."""
    qpos, dof = [], []
    for name in names:
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise ParameterError("mjcf", f"no joint named {name!r}", "a model with a joint for "
                                 "each of the robot's joints, by name")
        if int(mj_model.jnt_type[jid]) not in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                               int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise ParameterError("mjcf", f"joint {name!r} of another type",
                                 "a hinge or slide joint for each of the robot's joints")
        qpos.append(int(mj_model.jnt_qposadr[jid]))
        dof.append(int(mj_model.jnt_dofadr[jid]))
    return np.array(qpos), np.array(dof)

"""The robots known by name: the bundled paper's arm, example-robot-data's arms, and yours.

:func:`~ivsrc.model.robot.load_robot` takes a name from this registry or a
URDF path. A name stands for a URDF, the arm joints to control (the rest are
locked), a reference configuration to lock them at (an SRDF state or a listed
pose), the frame a payload defaults to, and the gravity. :func:`register_robot`
adds a name, so that a scenario file, the command line (``--robot NAME``) and a
sweep's workers can say it (a sweep hands its registrations to every worker).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..constants import PAPER_GRAVITY, PAPER_ROBOT
from ..errors import ParameterError, PartError

__all__ = ["RobotEntry", "register_robot", "robot_names", "entry", "user_entries",
           "version", "STANDARD_GRAVITY"]

#: Gravity of every robot but the paper's arm [m/s^2].
STANDARD_GRAVITY = 9.81


@dataclass(frozen=True)
class RobotEntry:
    """What a robot name stands for.

    Attributes:
        urdf: The URDF (or MJCF) file: relative to example-robot-data's ``robots``
            folder, or an absolute path (a registered robot of yours).
        srdf: An SRDF with the reference state, relative to the description
            package (two folders above the URDF) or absolute.
        state: The SRDF state the other joints are locked at.
        joints: The joints to control by default (None: every 1-DOF joint).
        reference: A reference pose of the 1-DOF joints [rad], in URDF order.
        tip: The default payload frame (None: found from the model).
        gravity: Magnitude of gravity along -z [m/s^2].
        bundled: Whether the file ships with ivsrc (the paper's arm).
    """

    urdf: str
    srdf: str | None = None
    state: str | None = None
    joints: tuple[str, ...] | None = None
    reference: tuple[float, ...] | None = None
    tip: str | None = None
    gravity: float = STANDARD_GRAVITY
    bundled: bool = False


#: The SO-100/101 arm joints (the gripper is locked).
_SO_ARM = ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll")
#: The UR arms' reference pose (elbow up, wrist down).
_UR_POSE = (0.0, -1.2, 1.4, -1.6, -1.57, 0.0)


def _baxter(side: str) -> tuple[str, ...]:
    return tuple(f"{side}_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2"))


def _pr2(side: str) -> tuple[str, ...]:
    return tuple(f"{side}_{j}_joint" for j in ("shoulder_pan", "shoulder_lift", "upper_arm_roll",
                                               "elbow_flex", "forearm_roll", "wrist_flex",
                                               "wrist_roll"))


#: Robots known by name. Paths are relative to example-robot-data's
#: ``robots`` folder, except ``two_link`` which ships with ivsrc.
_BUILT_IN: dict[str, RobotEntry] = {
    PAPER_ROBOT: RobotEntry(urdf="two_link.urdf", tip="tip", gravity=PAPER_GRAVITY,
                            bundled=True),
    "panda": RobotEntry(
        urdf="panda_description/urdf/panda.urdf",
        srdf="panda_description/srdf/panda.srdf",
        state="default",
        joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
        tip="panda_hand_tcp",
    ),
    "ur3": RobotEntry(urdf="ur_description/urdf/ur3_robot.urdf", reference=_UR_POSE,
                      tip="tool0"),
    "ur5": RobotEntry(urdf="ur_description/urdf/ur5_robot.urdf", reference=_UR_POSE,
                      tip="tool0"),
    "ur10": RobotEntry(urdf="ur_description/urdf/ur10_robot.urdf", reference=_UR_POSE,
                       tip="tool0"),
    "z1": RobotEntry(urdf="z1_description/urdf/z1.urdf", srdf="z1_description/srdf/z1.srdf",
                     state="arm_up", joints=tuple(f"joint{i}" for i in range(1, 7))),
    "double_pendulum": RobotEntry(
        urdf="double_pendulum_description/urdf/double_pendulum.urdf"),
    # The other arms of example-robot-data, their arm joints selected (the rest locked).
    "xarm7": RobotEntry(urdf="xarm_description/urdf/xarm7.urdf",
                        joints=tuple(f"joint{i}" for i in range(1, 8)), tip="link_eef"),
    "kinova": RobotEntry(urdf="kinova_description/robots/kinova.urdf",
                         srdf="kinova_description/srdf/kinova.srdf", state="arm_up",
                         joints=tuple(f"j2s6s200_joint_{i}" for i in range(1, 7)),
                         tip="j2s6s200_end_effector"),
    "so100": RobotEntry(urdf="so_arm_description/urdf/so100.urdf", joints=_SO_ARM,
                        tip="gripper"),
    "so101": RobotEntry(urdf="so_arm_description/urdf/so101.urdf", joints=_SO_ARM,
                        tip="gripper_frame_link"),
    "baxter_left": RobotEntry(urdf="baxter_description/urdf/baxter.urdf",
                              srdf="baxter_description/srdf/baxter_manipulation.srdf",
                              state="neutral", joints=_baxter("left"), tip="left_gripper"),
    "baxter_right": RobotEntry(urdf="baxter_description/urdf/baxter.urdf",
                               srdf="baxter_description/srdf/baxter_manipulation.srdf",
                               state="neutral", joints=_baxter("right"), tip="right_gripper"),
    # With its hand (locked, merged into the wrist): the hand-less file's wrist friction
    # on a bare flange needs 2.5e4 plant sub-steps per 2 ms, this one 447.
    "tiago_arm": RobotEntry(urdf="tiago_description/robots/tiago.urdf",
                            joints=tuple(f"arm_{i}_joint" for i in range(1, 8)),
                            tip="hand_tool_link"),
    "pr2_left": RobotEntry(urdf="pr2_description/urdf/pr2.urdf", joints=_pr2("l"),
                           srdf="pr2_description/srdf/pr2.srdf", state="tuck_left_arm",
                           tip="l_gripper_tool_frame"),
    "pr2_right": RobotEntry(urdf="pr2_description/urdf/pr2.urdf", joints=_pr2("r"),
                            srdf="pr2_description/srdf/pr2.srdf", state="tuck_right_arm",
                            tip="r_gripper_tool_frame"),
    "talos_left_arm": RobotEntry(urdf="talos_data/robots/talos_reduced.urdf",
                                 joints=tuple(f"arm_left_{i}_joint" for i in range(1, 8)),
                                 tip="wrist_left_ft_tool_link"),
    "talos_right_arm": RobotEntry(urdf="talos_data/robots/talos_reduced.urdf",
                                  joints=tuple(f"arm_right_{i}_joint" for i in range(1, 8)),
                                  tip="wrist_right_ft_tool_link"),
}
#: Names registered by :func:`register_robot` in this process.
_USER: dict[str, RobotEntry] = {}
#: Registrations so far (a robot cached by name is loaded anew after one).
_VERSION = [0]


def robot_names() -> list[str]:
    """The robot names :func:`~ivsrc.model.robot.load_robot` accepts besides URDF paths."""
    return sorted({**_BUILT_IN, **_USER})


def entry(name: str) -> RobotEntry | None:
    """The entry of ``name`` (a registered one first), or None for an unknown name."""
    return _USER.get(name) or _BUILT_IN.get(name)


def version() -> int:
    """How many registrations this process has made (part of a loaded robot's cache key)."""
    return _VERSION[0]


def user_entries() -> dict[str, RobotEntry]:
    """The names registered in this process (a sweep registers them again in its workers)."""
    return dict(_USER)


def register_robot(name: str, urdf: str | os.PathLike[str], *,
                   joints: Sequence[str] | None = None, srdf: str | os.PathLike[str] | None = None,
                   state: str | None = None, reference: Sequence[float] | None = None,
                   tip: str | None = None, gravity: float = STANDARD_GRAVITY,
                   replace: bool = False) -> RobotEntry:
    """Make ``name`` stand for a robot file of yours, as the built-in names do.

    Args:
        name: The new name (a robot name, not a path: no ``/``).
        urdf: The URDF or MJCF file (stored as an absolute path).
        joints: The joints to control by default.
        srdf: An SRDF whose ``state`` locks the other joints.
        state: That state's name (with ``srdf``).
        reference: Instead, a pose of the 1-DOF joints [rad], in URDF order.
        tip: The default payload frame.
        gravity: Magnitude of gravity along -z [m/s^2], >= 0.
        replace: Allow replacing a name registered before (never a built-in one).

    Raises:
        ParameterError: a bad name, a built-in or taken name, or a file that does not exist.
    """
    if not isinstance(name, str) or not name or os.sep in name or name.strip() != name:
        raise ParameterError("name", name, "a robot name without '/' or surrounding spaces")
    if name in _BUILT_IN or (name in _USER and not replace):
        raise ParameterError("name", name, "a name not taken yet (replace=True replaces one "
                             "you registered)" if name in _USER else "not a built-in name")
    files = {"urdf": urdf} | ({} if srdf is None else {"srdf": srdf})
    for key, path in files.items():
        if not isinstance(path, (str, os.PathLike)) or not os.path.isfile(path):
            raise ParameterError(key, path, "an existing file")
    if (srdf is None) != (state is None):
        raise ParameterError("state", state, "given together with srdf (the SRDF state)")
    if joints is not None and (isinstance(joints, str) or not all(
            isinstance(j, str) for j in joints)):
        raise PartError("joints", joints, "a list of joint names")
    pose = None if reference is None else tuple(
        _validate.vector("reference", reference, int(np.size(reference)), unit="rad").tolist())
    new = RobotEntry(urdf=os.path.abspath(urdf),
                     srdf=None if srdf is None else os.path.abspath(srdf), state=state,
                     joints=None if joints is None else tuple(joints), reference=pose, tip=tip,
                     gravity=_validate.scalar("gravity", gravity, unit="m/s^2", low=0.0,
                                              low_open=False))
    _USER[name] = new
    _VERSION[0] += 1
    return new

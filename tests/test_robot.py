"""Loading robots: names, URDF paths, joint subsets, reference and errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ivsrc
from ivsrc.model.robot import example_robot_data_dir

ERD = example_robot_data_dir() / "example-robot-data" / "robots"


def test_two_link_by_name_has_two_joints(two_link):
    """The short name two_link loads the bundled 2-DOF URDF."""
    assert two_link.joint_names == ("joint1", "joint2")
    assert two_link.urdf_path.is_file()
    assert two_link.tip_frame == "tip"


def test_urdf_path_loads_same_model(two_link):
    """A plain URDF path gives the same dynamics as the short name."""
    robot = ivsrc.load_robot(str(two_link.urdf_path), gravity=9.8)
    assert robot.joint_names == two_link.joint_names
    for a, b in zip(robot.model.inertias, two_link.model.inertias, strict=True):
        np.testing.assert_allclose(a.toDynamicParameters(), b.toDynamicParameters())


def test_panda_default_locks_fingers(panda):
    """panda controls its 7 arm joints; the fingers are locked (reduced model)."""
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.model.nq == panda.model.nv == 7


def test_panda_reference_is_srdf_default(panda):
    """The reference configuration comes from the SRDF's 'default' state."""
    np.testing.assert_allclose(panda.theta_ref[[1, 3]], [-0.785398, -2.35619])


@pytest.mark.parametrize("name,n", [("ur5", 6), ("ur3", 6), ("ur10", 6), ("z1", 6),
                                    ("double_pendulum", 2)])
def test_example_robot_data_names_load(name, n):
    """Registry names resolve to example-robot-data files."""
    assert ivsrc.load_robot(name).nv == n


def test_joint_subset_keeps_urdf_order(ur5):
    """joints=[...] in any order keeps those joints, in model order."""
    robot = ivsrc.load_robot("ur5", joints=["elbow_joint", "shoulder_lift_joint"])
    assert robot.joint_names == ("shoulder_lift_joint", "elbow_joint")


def test_locked_joints_change_dynamics_by_reference():
    """Locked joints sit at the reference: a different reference, a different M."""
    a = ivsrc.load_robot("ur5", joints=["shoulder_lift_joint", "elbow_joint"])
    ref = np.array(a._q_full)
    ref[3] += 1.0  # wrist_1
    b = ivsrc.load_robot("ur5", joints=["shoulder_lift_joint", "elbow_joint"], reference=ref)
    q = a.q_ref
    ma = pin.crba(a.model, a.model.createData(), q)
    mb = pin.crba(b.model, b.model.createData(), q)
    assert not np.allclose(ma, mb)


def test_gravity_is_configurable():
    """gravity=g sets the model's gravity to -g along z."""
    robot = ivsrc.load_robot("two_link", gravity=1.62)
    np.testing.assert_array_equal(robot.model.gravity.linear, [0.0, 0.0, -1.62])


def test_visual_model_of_panda_resolves_package_meshes(panda):
    """Visual meshes with package:// URIs resolve through the package dirs."""
    geom = panda.visual_model()
    assert geom.ngeoms > 0
    assert all(Path(g.meshPath).is_file() for g in geom.geometryObjects)


def test_continuous_joints_angle_round_trip():
    """Continuous joints (cos, sin) convert to angles and back."""
    robot = ivsrc.load_robot(ERD / "double_pendulum_description" / "urdf"
                             / "double_pendulum_continuous.urdf")
    assert robot.model.nq == 4 and robot.nv == 2
    angles = np.array([2.5, -3.0])
    np.testing.assert_allclose(robot.coordinates(robot.configuration(angles)), angles)


def test_unknown_robot_name_is_clear():
    """An unknown name lists the known ones."""
    with pytest.raises(ivsrc.UnknownRobotError, match="must be a URDF path or one of .*panda"):
        ivsrc.load_robot("pandaa")


def test_missing_urdf_is_clear(tmp_path):
    """A URDF path that does not exist is named in the error."""
    with pytest.raises(ivsrc.URDFError, match="does not exist"):
        ivsrc.load_robot(tmp_path / "nope.urdf")


def test_malformed_urdf_is_clear(tmp_path):
    """A file that is not a URDF gives a URDFError, not a RuntimeError."""
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'><joint></robot")
    with pytest.raises(ivsrc.URDFError, match="could not be parsed"):
        ivsrc.load_robot(bad)


def test_urdf_without_joints_is_clear(tmp_path):
    """A URDF with no 1-DOF joint cannot be controlled."""
    one = tmp_path / "one.urdf"
    one.write_text("<robot name='one'><link name='a'/></robot>")
    with pytest.raises(ivsrc.URDFError, match="no 1-DOF joint"):
        ivsrc.load_robot(one)


def test_unknown_joint_is_clear():
    """A joint name not in the model lists the joints that exist."""
    with pytest.raises(ivsrc.UnknownJointError, match="'elbow' is not in the model"):
        ivsrc.load_robot("ur5", joints=["elbow"])


def test_empty_joint_list_is_rejected():
    """joints=[] is rejected rather than controlling nothing."""
    with pytest.raises(ivsrc.ParameterError, match="joints must be a non-empty list"):
        ivsrc.load_robot("two_link", joints=[])


@pytest.mark.parametrize("g", [-9.8, float("nan"), "9.8"])
def test_bad_gravity_is_rejected(g):
    """gravity must be a finite number >= 0."""
    with pytest.raises(ivsrc.ParameterError, match="gravity must be"):
        ivsrc.load_robot("two_link", gravity=g)


def test_reference_of_wrong_length_is_rejected():
    """A reference configuration of the wrong length is a ShapeError."""
    with pytest.raises(ivsrc.ShapeError, match=r"reference must have shape \(2,\)"):
        ivsrc.load_robot("two_link", reference=[0.0, 0.0, 0.0])


def test_errors_are_value_errors():
    """Every robot error is also a ValueError for generic callers."""
    with pytest.raises(ValueError):
        ivsrc.load_robot("nope")


def test_unresolvable_mesh_is_clear(tmp_path):
    """A package:// mesh nobody can resolve is a URDFError telling to pass package dirs."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        "<robot name='arm'><link name='base'/>"
        "<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>"
        "<axis xyz='0 1 0'/><limit lower='-3' upper='3' effort='10' velocity='5'/></joint>"
        "<link name='l1'><inertial><mass value='1'/><inertia ixx='0.01' ixy='0' ixz='0' "
        "iyy='0.01' iyz='0' izz='0.01'/></inertial><visual><geometry>"
        "<mesh filename='package://nowhere/l1.stl'/></geometry></visual></link></robot>")
    robot = ivsrc.load_robot(urdf)
    with pytest.raises(ivsrc.URDFError, match="could not be loaded.*package_dirs"):
        robot.visual_model()


def test_folder_is_not_a_urdf(tmp_path):
    """A folder given as the robot is refused by name."""
    with pytest.raises(ivsrc.URDFError, match="is not a file"):
        ivsrc.load_robot(tmp_path)


ROBOTS_DIR = ERD


@pytest.mark.parametrize("relative, match", [
    ("ur_description/urdf/ur3.urdf", "could not be parsed: Error:   No name given for the robot"),
    ("icub_description/robots/icub.urdf", "singular mass matrix at the reference configuration"),
])
def test_odd_urdfs_are_refused_with_the_reason(relative, match):
    """A URDF urdfdom rejects names urdfdom's own reason; a massless joint is named at load."""
    with pytest.raises(ivsrc.URDFError, match=match):
        ivsrc.load_robot(ROBOTS_DIR / relative)


def test_joint_subsets_load_when_links_are_named_after_joints():
    """anymal_c names each link after its joint: a subset of joints still reduces."""
    robot = ivsrc.load_robot(ROBOTS_DIR / "anymal_c_simple_description" / "urdf" / "anymal.urdf",
                             joints=["LF_HAA", "LF_HFE"])
    assert robot.joint_names == ("LF_HAA", "LF_HFE")


def test_negative_mass_is_refused_naming_the_joint(tmp_path, two_link):
    """A link of -1 kg: a URDFError naming the joint that carries it."""
    text = two_link.urdf_path.read_text()
    bad = tmp_path / "neg.urdf"
    start = text.index('<mass value="', text.index('name="link2"'))
    end = text.index('"', start + len('<mass value="'))
    bad.write_text(text[:start] + '<mass value="-1.0' + text[end:])
    with pytest.raises(ivsrc.URDFError, match="negative mass .* of joint 'joint2'"):
        ivsrc.load_robot(bad)


@pytest.mark.parametrize("name, n", [("xarm7", 7), ("kinova", 6), ("so100", 5), ("so101", 5),
                                     ("baxter_left", 7), ("baxter_right", 7), ("tiago_arm", 7),
                                     ("pr2_left", 7), ("pr2_right", 7), ("talos_left_arm", 7),
                                     ("talos_right_arm", 7)])
def test_the_other_arms_load_by_short_name(name, n):
    """Every arm of example-robot-data loads by name: its arm joints, a tool frame as tip.

    Its reference lies inside its position limits (SRDF states shifted by a turn if needed).
    """
    robot = ivsrc.load_robot(name)
    assert robot.nv == n and robot.model.existFrame(robot.tip_frame)
    assert np.all((robot.theta_ref >= robot.lower_limits - 1e-9)
                  & (robot.theta_ref <= robot.upper_limits + 1e-9))


def test_mimic_joints_are_locked_by_default_and_said():
    """Panda's URDF: panda_finger_joint2 mimics joint1; it is locked, and the robot says so."""
    robot = ivsrc.load_robot(ROBOTS_DIR / "panda_description" / "urdf" / "panda.urdf")
    assert "panda_finger_joint2" not in robot.joint_names
    assert robot.mimic_locked == ("panda_finger_joint2",)


PLANAR = """<robot name="rover">
  <link name="world"/>
  <link name="base"><inertial><mass value="5.0"/><origin xyz="0 0 0"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><mass value="1.0"/><origin xyz="0.3 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="drive" type="planar"><parent link="world"/><child link="base"/></joint>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="50" velocity="5"/></joint>
</robot>"""


def test_a_planar_base_is_welded_and_said(tmp_path):
    """A planar joint at the root: locked (welded to the world), listed in Robot.welded."""
    urdf = tmp_path / "rover.urdf"
    urdf.write_text(PLANAR)
    robot = ivsrc.load_robot(urdf)
    assert robot.joint_names == ("shoulder",) and robot.welded == ("drive",)


def test_example_robot_data_paths_find_their_meshes():
    """Loaded by path, an example-robot-data URDF resolves its package:// meshes itself."""
    robot = ivsrc.load_robot(ROBOTS_DIR / "panda_description" / "urdf" / "panda.urdf")
    assert robot.visual_model().ngeoms > 0


def test_urdf_path_reference_lies_inside_the_ranges():
    """A URDF path's default reference is inside every finite range (Panda's joint 4 excludes 0)."""
    robot = ivsrc.load_robot(ROBOTS_DIR / "panda_description" / "urdf" / "panda.urdf")
    theta = robot.theta_ref
    assert np.all((theta >= robot.lower_limits) & (theta <= robot.upper_limits))
    j4 = robot.joint_names.index("panda_joint4")
    assert theta[j4] == pytest.approx(0.5 * (robot.lower_limits[j4] + robot.upper_limits[j4]))


def _chain_urdf(links: int) -> str:
    inertia = '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'
    body = "".join(f'<link name="l{i}"><inertial><mass value="1"/>{inertia}</inertial></link>'
                   for i in range(links + 1))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child '
                     f'link="l{i + 1}"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" '
                     f'lower="-1" upper="1"/></joint>' for i in range(links))
    return f'<robot name="chain">{body}{joints}</robot>'


@pytest.mark.parametrize("name, text, match", [
    ("deep.xml", "<mujoco><worldbody>" + "<body>" * 20000 + "</body>" * 20000
     + "</worldbody></mujoco>", "robot MJCF .* nests elements over 512 deep"),
    ("deep.urdf", '<robot name="r">' + "<link>" * 600 + "</link>" * 600 + "</robot>",
     "robot URDF .* nests elements over 512 deep"),
    ("many.urdf", _chain_urdf(1001), "robot URDF .* declares over 1000 joints"),
    ("broken.urdf", '<robot name="r"><link', "robot URDF .* could not be parsed"),
])
def test_a_model_file_too_deep_or_too_large_is_refused_before_parsing(tmp_path, name, text,
                                                                      match):
    """Nesting and joint count are bounded before Pinocchio's parser (which crashed on them)."""
    (tmp_path / name).write_text(text)
    with pytest.raises(ivsrc.URDFError, match=match):
        ivsrc.load_robot(tmp_path / name)


def test_a_model_file_over_the_size_bound_is_refused_unread(tmp_path):
    """A sparse 65 MiB file: refused by its size, not read."""
    from ivsrc.model.robot import MAX_MODEL_BYTES

    path = tmp_path / "huge.urdf"
    with path.open("wb") as fh:
        fh.truncate(MAX_MODEL_BYTES + 1)
    with pytest.raises(ivsrc.URDFError, match=f"is {MAX_MODEL_BYTES + 1} bytes, over the"):
        ivsrc.load_robot(path)


def test_a_thirty_link_chain_still_loads(tmp_path):
    """The bounds leave real arms alone: a generated 30-link chain loads with 30 joints."""
    (tmp_path / "chain.urdf").write_text(_chain_urdf(30))
    assert ivsrc.load_robot(tmp_path / "chain.urdf").nv == 30

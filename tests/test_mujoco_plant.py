"""MujocoPlant: a real MuJoCo model of the same arm, cross-checked against Pinocchio's."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import ivsrc
from ivsrc.cli import main
from ivsrc.constants import PAPER_H, PAPER_Q0, PAPER_TARGET
from ivsrc.sim.mujoco_plant import NOSLIP_ITERATIONS, MujocoPlant, mjcf_from_model

TRUTH = ivsrc.ParameterSet(mass_scale=1.1)


def _run(robot, plant, target, h):
    ctrl = ivsrc.IVSRC(robot, target, surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), h=h)
    return ivsrc.simulate(plant, ctrl, robot.theta_ref, 1.0)


@pytest.mark.parametrize("name", ["two_link", "panda", "ur5"])
def test_both_engines_hold_the_same_mass_matrix(name, request):
    """MuJoCo's joint-space inertia equals Pinocchio's CRBA to 1e-9 at random states (+10 %)."""
    robot = request.getfixturevalue(name)
    plant = MujocoPlant.from_robot(robot, TRUTH)
    model = ivsrc.build_model(robot, TRUTH)
    data = model.createData()
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = robot.theta_ref + rng.uniform(-1.0, 1.0, robot.nv)
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        np.testing.assert_allclose(plant.mass_matrix(q), m, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["two_link", "panda", "ur5"])
def test_mujoco_rk4_follows_the_pinocchio_plant(name, request):
    """Driven by the same IVSRC, MuJoCo's RK4 gives Pinocchio's max |q - q_s*|.

    Within 2 % or 1e-4 deg per joint (URDF damping included on Panda).
    """
    robot = request.getfixturevalue(name)
    h = PAPER_H if name == "two_link" else 0.001
    target = robot.theta_ref + np.linspace(0.3, 0.8, robot.nv)
    ref = _run(robot, ivsrc.PinocchioPlant(robot, TRUTH), target, h).max_deviation
    dev = _run(robot, MujocoPlant.from_robot(robot, TRUTH), target, h).max_deviation
    assert np.all(np.abs(dev - ref) <= np.maximum(0.02 * ref, np.deg2rad(1e-4)))


def test_implicitfast_keeps_the_prediction_on_panda(panda):
    """implicitfast (first order in its damping) stays within 0.05 deg of the prediction."""
    target = panda.theta_ref + np.linspace(0.3, 0.8, panda.nv)
    plant = MujocoPlant.from_robot(panda, TRUTH, integrator="implicitfast")
    assert np.rad2deg(_run(panda, plant, target, 0.001).max_deviation).max() <= 0.05


def test_paper_case_runs_on_mujoco_to_the_readme_numbers(two_link):
    """two_link case 1 on MuJoCo RK4: the README's 0.00545 / 0.01193 deg."""
    ctrl = ivsrc.IVSRC(two_link, PAPER_TARGET, surfaces=ivsrc.surfaces_from_poles(6.0, 2))
    res = ivsrc.simulate(MujocoPlant.from_robot(two_link), ctrl, PAPER_Q0, 3.0)
    np.testing.assert_allclose(np.rad2deg(res.max_deviation), [0.00545, 0.01193], atol=5e-6)


def test_an_mjcf_file_is_mapped_by_joint_name(two_link, tmp_path):
    """from_mjcf finds the robot's joints by name, in any order in the file."""
    path = tmp_path / "arm.xml"
    path.write_text(mjcf_from_model(ivsrc.build_model(two_link)))
    plant = MujocoPlant.from_mjcf(two_link, path)
    model = ivsrc.build_model(two_link)
    m = pin.crba(model, model.createData(), np.array([0.3, -0.4]))
    np.testing.assert_allclose(plant.mass_matrix(np.array([0.3, -0.4])),
                               np.triu(m) + np.triu(m, 1).T, atol=1e-12)


@pytest.mark.parametrize(("edit", "match"), [
    (lambda x: x.replace('name="joint2"', 'name="elbow"'), "no joint named 'joint2'"),
    (lambda x: x.replace('name="joint2" type="hinge"', 'name="joint2" type="ball"'),
     "joint 'joint2' of another type"),
    (lambda x: x.replace("<worldbody>", "<worldbody><oops"), "an MJCF MuJoCo compiles"),
])
def test_a_joint_that_does_not_map_is_refused_naming_it(two_link, tmp_path, edit, match):
    """A missing name, a ball joint or a broken file: ParameterError naming it."""
    path = tmp_path / "arm.xml"
    path.write_text(edit(mjcf_from_model(ivsrc.build_model(two_link))))
    with pytest.raises(ivsrc.ParameterError, match=match):
        MujocoPlant.from_mjcf(two_link, path)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"integrator": "euler"}, "integrator must be one of rk4, implicitfast"),
    ({"substeps": 0}, "substeps must be an integer >= 1"),
])
def test_bad_mujoco_plant_settings_are_refused(two_link, kwargs, match):
    """Unknown integrator, no sub-steps: ParameterError naming the setting."""
    with pytest.raises(ivsrc.ParameterError, match=match):
        MujocoPlant.from_robot(two_link, **kwargs)


def test_a_missing_mjcf_file_is_refused(two_link, tmp_path):
    """from_mjcf on a path that is not a file names the path."""
    with pytest.raises(ivsrc.ParameterError, match="mjcf must be an existing MJCF file"):
        MujocoPlant.from_mjcf(two_link, tmp_path / "none.xml")


def test_cli_simulate_on_mujoco_prints_the_readme_table_and_says_so(tmp_path, capsys):
    """ivsrc simulate --plant mujoco: exit 0, the paper's numbers, the engine in the JSON."""
    out = tmp_path / "run.json"
    code = main(["simulate", "--plant", "mujoco", "--json", str(out)])
    text = capsys.readouterr().out
    assert code == 0 and "0.00545" in text and "0.01193" in text
    settings = json.loads(out.read_text())["settings"]
    assert settings["plant"] == "mujoco" and settings["mujoco_integrator"] == "rk4"


@pytest.mark.parametrize(("args", "message"), [
    (["simulate", "--mujoco-integrator", "rk4"],
     "--mujoco-integrator must be given with --plant mujoco"),
    (["design", "--robot", "two_link", "--mujoco-integrator", "implicitfast"],
     "--mujoco-integrator must be given with --plant mujoco"),
    (["sweep", "--mass-uncertainty", "0.1", "--mujoco-integrator", "rk4", "--executor", "serial",
      "--out", "{tmp}"], "--mujoco-integrator must be given with --plant mujoco"),
])
def test_cli_mujoco_flags_the_run_cannot_use_exit_2(capsys, tmp_path, args, message):
    """Flags the MuJoCo plant cannot honour: one line naming them, exit 2."""
    code = main([a.replace("{tmp}", str(tmp_path / "s")) for a in args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) <= 2 and message in err[-1]


ARM3 = Path(__file__).resolve().parent / "arm3.xml"


def test_an_arm_only_in_mjcf_loads_with_both_parsers_agreeing():
    """tests/arm3.xml: Pinocchio's MJCF parser and MuJoCo's compile the same mass matrix."""
    robot = ivsrc.load_robot(ARM3)
    assert robot.joint_names == ("yaw", "shoulder", "elbow")
    plant = MujocoPlant.from_mjcf(robot, ARM3)
    data = robot.model.createData()
    for q in (np.zeros(3), np.array([0.3, -0.5, 0.8]), np.array([-1.0, 1.2, -0.4])):
        m = pin.crba(robot.model, data, q)
        np.testing.assert_allclose(plant.mass_matrix(q), np.triu(m) + np.triu(m, 1).T,
                                   rtol=0, atol=1e-9)


def test_cli_simulate_an_mjcf_arm_end_to_end_holds_the_prediction(tmp_path, capsys):
    """ivsrc simulate --mjcf: max |q - q_s*| <= 0.02 deg on every joint, exit 0.

    The nominal model is Pinocchio's parse, the plant MuJoCo's, with +10 % masses.
    """
    out = tmp_path / "arm3.json"
    code = main(["simulate", "--mjcf", str(ARM3), "--target-deg", "30", "-20", "40",
                 "--mass-error", "0.1", "--h", "0.001", "--json", str(out)])
    capsys.readouterr()
    data = json.loads(out.read_text())
    assert code == 0 and data["settings"]["plant"] == "mujoco"
    assert max(data["max_deviation_deg"]) <= 0.02


@pytest.mark.parametrize(("args", "message"), [
    (["--mjcf", str(ARM3), "--robot", "panda"], "--robot must be left out with --mjcf"),
    (["--mjcf", str(ARM3), "--payload", "1"], "--payload must be left out with an MJCF plant"),
    (["--mjcf", "urdf/two_link.urdf"], "--mjcf must be an MJCF file"),
])
def test_cli_mjcf_conflicts_exit_2(capsys, args, message):
    """--mjcf with another robot, a payload, or a file that is not MJCF: one line, exit 2."""
    code = main(["simulate", *args, "--target-deg", "30", "-20", "40"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and message in err[-1]


def test_a_mujoco_plant_switches_its_parameters_as_pinocchio_does(two_link):
    """A payload picked up at 1 s: MuJoCo's switched plant follows Pinocchio's to 1e-4 deg."""
    truth = ivsrc.ParameterSchedule(((0.0, ivsrc.ParameterSet()),
                                     (1.0, ivsrc.ParameterSet.from_errors(payload=1.0))))
    base = ivsrc.Scenario(truth=truth, duration=2.0)
    mj = dataclasses.replace(base, plant=ivsrc.MujocoPlantSpec()).run()
    pn = base.run()
    np.testing.assert_allclose(np.rad2deg(mj.theta), np.rad2deg(pn.theta), atol=1e-4)
    assert np.rad2deg(pn.max_deviation).max() > 0.01  # the payload was felt


@pytest.mark.slow
def test_design_on_mujoco_corners_finds_the_same_gains(two_link):
    """design(plant=MujocoPlant.from_robot) on case 3's box: Pinocchio's gains and deviations.

    The engines agree on every corner (deviations to 1e-14 rad).
    """
    box = ivsrc.UncertaintySet(mass_error=0.1, payload=1.0)
    eps1 = np.deg2rad(0.2)
    ref = ivsrc.design(ivsrc.Scenario(), eps1=eps1, uncertainty=box)
    mj = ivsrc.design(ivsrc.Scenario(plant=ivsrc.MujocoPlantSpec()), eps1=eps1, uncertainty=box)
    assert mj.ok and mj.kx1 == ref.kx1 and mj.delta == ref.delta
    for corner, dev in ref.deviations.items():
        np.testing.assert_allclose(mj.deviations[corner], dev, rtol=0, atol=1e-14)


def test_a_scenario_refuses_a_plant_that_is_not_a_spec():
    """plant='mujoco' (a string, not a plant's spec): PartError naming plant."""
    with pytest.raises(ivsrc.PartError, match="plant must be an ivsrc PlantSpec"):
        ivsrc.Scenario(plant="mujoco")


def test_a_sweep_on_mujoco_gives_the_pinocchio_rows_and_is_not_batched():
    """SweepSpec(plant='mujoco'): each row within 1e-9 deg of Pinocchio's; no batch tasks."""
    from ivsrc.analysis.sweep import Dimension, SweepSpec, points, sweep, tasks

    args = dict(dimensions=(Dimension("kx1", 10.0, 40.0),), draws=3)
    base = ivsrc.Scenario(duration=0.4, h=PAPER_H)
    mj = SweepSpec(scenario=dataclasses.replace(base, plant=ivsrc.MujocoPlantSpec()), **args)
    pn = SweepSpec(scenario=base, **args)
    assert not any(t.batched for t in tasks(mj, points(mj), range(3)))
    for a, b in zip(sweep(mj).records, sweep(pn).records, strict=True):
        np.testing.assert_allclose(a["max_deviation_deg"], b["max_deviation_deg"], atol=1e-9)
    with pytest.raises(ivsrc.ParameterError, match="plant.integrator must be 'rk4' or"):
        ivsrc.MujocoPlantSpec(integrator="bullet")


def test_without_mujoco_the_plant_says_how_to_install_it(two_link, monkeypatch):
    """mujoco not importable: ParameterError naming the extra (the CLI prints it, exit 2)."""
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(ivsrc.ParameterError, match=r"pip install 'ivsrc\[mujoco\]'"):
        MujocoPlant.from_robot(two_link)


def test_an_mjcf_arms_drive_limits_and_dry_friction_are_read_and_used(tmp_path, capsys):
    """An MJCF elbow with a limited motor and frictionloss: both read, and the limit used.

    effort_limits and frictionloss report them; ivsrc simulate --mjcf keeps the elbow's
    torque inside the motor's range.
    """
    text = ARM3.read_text().replace(
        '<joint name="elbow" type="hinge" axis="0 1 0" damping="0.01"/>',
        '<joint name="elbow" type="hinge" axis="0 1 0" damping="0.01" frictionloss="0.02"/>'
    ).replace("</worldbody>", '</worldbody>\n  <actuator><motor joint="elbow" forcelimited="true"'
              ' forcerange="-0.5 0.5"/></actuator>')
    path = tmp_path / "arm3_motor.xml"
    path.write_text(text)
    robot = ivsrc.load_robot(path)
    plant = MujocoPlant.from_mjcf(robot, path)
    np.testing.assert_array_equal(plant.effort_limits, [np.inf, np.inf, 0.5])
    np.testing.assert_array_equal(plant.frictionloss, [0.0, 0.0, 0.02])
    out = tmp_path / "run.json"
    main(["simulate", "--mjcf", str(path), "--target-deg", "30", "-20", "40", "--h", "0.001",
          "--allow-infeasible", "--json", str(out)])
    capsys.readouterr()
    data = json.loads(out.read_text())
    assert data["settings"]["torque_limit"] == [None, None, 0.5]
    assert data["settings"]["mujoco_frictionloss"] == [0.0, 0.0, 0.02]
    assert data["peak_torque"][2] <= 0.5 + 1e-12



def _arm3(tmp_path, old: str, new: str) -> Path:
    path = tmp_path / "arm3_edited.xml"
    text = ARM3.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize(("old", "new", "match"), [
    ('<joint name="yaw" type="hinge" axis="0 0 1" damping="0.01"/>', '<freejoint name="yaw"/>',
     "of another type"),
    ('<joint name="elbow" type="hinge" axis="0 1 0" damping="0.01"/>',
     '<joint name="elbow" type="hinge" axis="0 1 0" damping="0.01"/>'
     '<joint name="elbow2" type="hinge" axis="1 0 0"/>', "only the robot's joints"),
    ('<compiler angle="radian" inertiafromgeom="false"/>',
     '<compiler angle="radian" inertiafromgeom="false" eulerseq="ZYX"/>\n'
     '  <default><joint damping="0.01"/></default>', None),
    ('damping="0.01"/>\n        <inertial pos="0.15 0 0"', 'damping="nan"/>\n        '
     '<inertial pos="0.15 0 0"', "finite numbers"),
])
def test_an_mjcf_that_is_not_the_controllers_arm_is_refused(tmp_path, old, new, match):
    """An extra degree of freedom, or NaN in the file: --mjcf refuses it (ParameterError)."""
    path = _arm3(tmp_path, old, new)
    robot_path = ARM3 if ("freejoint" in new or "elbow2" in new) else path
    if match is None:  # an edit both parsers read alike is taken
        MujocoPlant.from_mjcf(ivsrc.load_robot(path), path)
        return
    with pytest.raises(ivsrc.ParameterError, match=match):
        MujocoPlant.from_mjcf(ivsrc.load_robot(robot_path), path)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and not Path("MUJOCO_LOG.TXT").exists()


def test_a_gravity_the_controller_does_not_share_is_refused(tmp_path):
    """--gravity 3 on an MJCF arm whose file says 9.81: the two sides are not one arm."""
    with pytest.raises(ivsrc.ParameterError, match="read as one arm.*gravity"):
        MujocoPlant.from_mjcf(ivsrc.load_robot(ARM3, gravity=3.0), ARM3)


def test_a_blown_up_mujoco_state_is_reported_as_diverged(two_link):
    """h = 20 ms and kx1 = 2000 blow the loop up: simulate raises DivergedError.

    MuJoCo does not reset the state; the same error as on the Pinocchio plant.
    """
    ctrl = ivsrc.IVSRC(two_link, PAPER_TARGET, surfaces=ivsrc.surfaces_from_poles(6.0, 2),
                       h=0.02, kx1=2000.0)
    with pytest.raises(ivsrc.IvsrcError, match="diverged"):
        ivsrc.simulate(MujocoPlant.from_robot(two_link), ctrl, PAPER_Q0, 0.5)


def test_a_geared_motor_limits_the_joint_torque_by_gear_times_force(tmp_path):
    """A motor of gear 10 and forcerange 0.5 lets the joint feel 5 N m."""
    path = _arm3(tmp_path, "</worldbody>", '</worldbody>\n  <actuator><motor joint="elbow" '
                 'gear="10" forcelimited="true" forcerange="-0.5 0.5"/></actuator>')
    plant = MujocoPlant.from_mjcf(ivsrc.load_robot(path), path)
    np.testing.assert_array_equal(plant.effort_limits, [np.inf, np.inf, 5.0])


def test_coulomb_friction_is_mujocos_frictionloss_made_hard_by_its_no_slip_pass(two_link):
    """The true arm's Coulomb friction is frictionloss, with no-slip iterations; none without."""
    plant = MujocoPlant.from_robot(two_link, ivsrc.ParameterSet(coulomb=[1.0, 0.4]))
    np.testing.assert_array_equal(plant.frictionloss, [1.0, 0.4])
    assert plant.mj_model.opt.noslip_iterations == NOSLIP_ITERATIONS
    assert MujocoPlant.from_robot(two_link).mj_model.opt.noslip_iterations == 0


def test_the_dry_friction_step_and_mujoco_agree_on_z1_within_two_percent():
    """z1, its URDF friction, the paper's gains: trajectories within 2 % of the deviation.

    Pinocchio's friction step against MuJoCo's frictionloss with its no-slip pass, both
    at 4 plant steps a sample (both first order in the step, they converge to one
    trajectory as it shrinks: docs/engines.md has the table).
    """
    base = ivsrc.Scenario(robot=ivsrc.RobotSpec("z1"), substeps=4,
                          nominal=ivsrc.ParameterSet(viscous=0.0, coulomb=0.0),  # blind to it
                          reference=ivsrc.ConstantReference(
                              np.deg2rad([30.0, 30.0, -30.0, 30.0, 30.0, 30.0])))
    ours = base.run()
    theirs = dataclasses.replace(base, plant=ivsrc.MujocoPlantSpec()).run()
    gap = np.abs(ours.theta - theirs.theta).max(axis=0)
    assert np.all(gap <= 0.02 * ours.max_deviation)
    assert np.rad2deg(ours.max_deviation[-1]) > 1.0  # the wrist does stray: a real check


def test_contacts_are_off_so_a_folding_arm_moves_as_the_controllers_model_says():
    """arm3 folding its elbow to 170 deg (the forearm would touch the base): engines agree.

    MuJoCo's contacts are off (the controller's model has none).
    """
    robot = ivsrc.load_robot(ARM3)
    target = np.deg2rad([0.0, 0.0, 170.0])
    ref = _run(robot, ivsrc.PinocchioPlant(robot), target, 0.001).max_deviation
    dev = _run(robot, MujocoPlant.from_mjcf(robot, ARM3), target, 0.001).max_deviation
    assert np.all(np.abs(dev - ref) <= np.maximum(0.02 * ref, np.deg2rad(1e-4)))


def test_negative_damping_in_an_mjcf_is_refused(tmp_path):
    """damping="-5" on a joint: ParameterError, as --viscous refuses a negative value."""
    path = _arm3(tmp_path, 'axis="0 1 0" damping="0.01"/>\n        <inertial pos="0.15',
                 'axis="0 1 0" damping="-5"/>\n        <inertial pos="0.15')
    with pytest.raises(ivsrc.ParameterError, match="no negative damping"):
        MujocoPlant.from_mjcf(ivsrc.load_robot(path), path)


def test_an_mjcf_with_a_long_leading_comment_is_still_mjcf(tmp_path):
    """A comment of 8 kB before <mujoco>: still read as MJCF, by both parsers."""
    path = tmp_path / "commented.xml"
    path.write_text("<!-- " + "x" * 8000 + " -->\n" + ARM3.read_text())
    assert ivsrc.load_robot(path).joint_names == ("yaw", "shoulder", "elbow")


def test_cli_record_of_an_mjcf_arm_is_refused(tmp_path, capsys):
    """--mjcf with --record: one line saying an MJCF arm has no meshes yet, exit 2."""
    code = main(["simulate", "--mjcf", str(ARM3), "--target-deg", "30", "-20", "40",
                 "--record", str(tmp_path / "a.html")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "--record must be left out with --mjcf" in err[-1]
    assert not (tmp_path / "a.html").exists()


def test_numpy_integers_are_substeps_too(two_link):
    """substeps=np.int64(2) is an integer: taken."""
    assert MujocoPlant.from_robot(two_link, substeps=np.int64(2)).substeps(PAPER_H) == 2

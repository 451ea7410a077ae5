"""The sampled closed loop on the ABA plant, and the paper's acceptance numbers."""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc
from ivsrc.constants import PAPER_H, PAPER_TARGET
from ivsrc.model.robot import example_robot_data_dir

DEG = 180 / np.pi


def run(robot, controller, q0, duration=3.0, truth=None, **kwargs):
    return ivsrc.simulate(ivsrc.PinocchioPlant(robot, truth), controller, q0, duration, **kwargs)


def test_case1_no_reaching_no_overshoot_tight_tracking(two_link, paper_controller):
    """Case 1: s(0) = 0, no overshoot, max |q - q_s*| <= 0.02 deg on both joints."""
    res = run(two_link, paper_controller(two_link), [0.0, 0.0])
    assert np.all(res.s0 <= 1e-9)
    assert np.all(res.overshoot * DEG <= 0.01)
    assert np.all(res.max_deviation * DEG <= 0.02)


def test_case2_mass_error_tracking(two_link, paper_controller):
    """Case 2 (+10 % masses and inertias): deviation <= 0.03 deg, no overshoot."""
    res = run(two_link, paper_controller(two_link), [0.0, 0.0],
              truth=ivsrc.ParameterSet.from_errors(mass_error=0.1))
    assert np.all(res.max_deviation * DEG <= 0.03)
    assert np.all(res.overshoot * DEG <= 0.01)


def test_conventional_integral_surface_has_reaching_phase(two_link):
    """With X0(0) = 0 the surface starts away from zero (the paper's criticism)."""
    surfaces = ivsrc.surfaces_from_poles(6, 2, zero_surface_start=False)
    ctrl = ivsrc.IVSRC(two_link, np.array(PAPER_TARGET), surfaces=surfaces)
    res = run(two_link, ctrl, [0.0, 0.0])
    assert np.all(res.s0 > 1.0)
    assert np.any(res.max_deviation * DEG > 1.0)


@pytest.mark.parametrize("robot_name,moves", [
    ("panda", [0.5, 0.4, -0.6, 0.3, 0.7, -0.5, 0.8]),
    ("ur5", [0.5, -0.4, 0.6, 0.3, -0.7, 0.8]),
])
def test_example_robot_data_arm_tracks_prediction(robot_name, moves, request, paper_controller):
    """Panda and UR5, every joint moving 0.3-0.8 rad, +10 % masses: deviation <= 0.02 deg."""
    robot = request.getfixturevalue(robot_name)
    q0 = robot.theta_ref
    ctrl = paper_controller(robot, target=q0 + np.array(moves),
                            surfaces=ivsrc.surfaces_from_poles(6, robot.nv))
    res = run(robot, ctrl, q0, truth=ivsrc.ParameterSet.from_errors(mass_error=0.1))
    assert np.all(res.max_deviation * DEG <= 0.02)


def test_substeps_agree(two_link, paper_controller):
    """One RK4 step per 2 ms sample is already converged: 4 sub-steps change q < 1e-6 rad."""
    a = run(two_link, paper_controller(two_link), [0.0, 0.0], duration=1.0)
    b = run(two_link, paper_controller(two_link), [0.0, 0.0], duration=1.0, substeps=4)
    assert np.max(np.abs(a.theta - b.theta)) < 1e-6


def test_continuous_joints_take_the_short_way():
    """Continuous joints integrate through pin.integrate and follow the wrapped prediction."""
    urdf = (example_robot_data_dir() / "example-robot-data" / "robots" /
            "double_pendulum_description/urdf/double_pendulum_continuous.urdf")
    robot = ivsrc.load_robot(urdf)
    ctrl = ivsrc.IVSRC(robot, [3.0, -2.5], surfaces=ivsrc.surfaces_from_poles(6, 2))
    res = run(robot, ctrl, [-3.0, 2.5])
    assert np.all(res.max_deviation * DEG < 0.05)
    # -3 -> 3 the short way is down through -pi: about -0.28 rad of travel.
    assert res.theta[-1, 0] == pytest.approx(3.0 - 2 * np.pi, abs=1e-4)


def test_result_shapes_and_sampling(two_link, paper_controller):
    """Samples at k h for k = 0..duration/h, one column per joint."""
    res = run(two_link, paper_controller(two_link), [0.0, 0.0], duration=0.1)
    assert res.t.shape == (51,) and res.theta.shape == (51, 2) and res.tau.shape == (51, 2)
    np.testing.assert_allclose(np.diff(res.t), PAPER_H)
    assert res.joint_names == ("joint1", "joint2")


@pytest.mark.parametrize("duration", [0.0, -1.0, float("nan")])
def test_bad_duration_rejected(two_link, paper_controller, duration):
    """The duration must be > 0."""
    with pytest.raises(ivsrc.ParameterError, match="duration must be"):
        run(two_link, paper_controller(two_link), [0.0, 0.0], duration=duration)


@pytest.mark.parametrize("substeps", [0, 1.5, True])
def test_bad_substeps_rejected(two_link, paper_controller, substeps):
    """substeps must be an integer >= 1."""
    with pytest.raises(ivsrc.ParameterError, match="substeps must be an integer >= 1"):
        run(two_link, paper_controller(two_link), [0.0, 0.0], substeps=substeps)


def test_wrong_length_initial_state_rejected(two_link, paper_controller):
    """q0 must have one angle per joint."""
    with pytest.raises(ivsrc.ShapeError, match=r"theta0 must have shape \(2,\)"):
        run(two_link, paper_controller(two_link), [0.0])


def test_divergence_is_an_error_not_nan(two_link):
    """A sample time far too long for the gains ends in a clear error, not NaN arrays."""
    ctrl = ivsrc.IVSRC(two_link, np.array(PAPER_TARGET), surfaces=ivsrc.surfaces_from_poles(6, 2),
                       kx1=2000.0, h=0.05)
    with pytest.raises(ivsrc.ParameterError, match="diverged"):
        run(two_link, ctrl, [0.0, 0.0], duration=3.0)


@pytest.mark.parametrize("part,value,match", [
    ("sensor", "perfect", "sensor must be an ivsrc.Sensor"),
    ("actuator", 3.0, "actuator must be an ivsrc.Actuator"),
])
def test_wrong_part_is_a_clear_type_error(two_link, paper_controller, part, value, match):
    """A wrong object for a part of the loop is a PartError naming it, before any sample."""
    with pytest.raises(ivsrc.PartError, match=match):
        run(two_link, paper_controller(two_link), [0.0, 0.0], **{part: value})


def test_wrong_controller_or_plant_is_a_clear_type_error(two_link, paper_controller):
    """simulate(controller=None) and a robot passed as the plant name the argument."""
    plant = ivsrc.PinocchioPlant(two_link)
    with pytest.raises(TypeError, match="controller must be an ivsrc.Controller"):
        ivsrc.simulate(plant, None, [0.0, 0.0], 1.0)
    with pytest.raises(TypeError, match="plant must be an ivsrc.Plant"):
        ivsrc.simulate(two_link, paper_controller(two_link), [0.0, 0.0], 1.0)


def test_recorded_reference_is_not_shifted_on_revolute_joints(two_link, paper_controller):
    """A revolute joint moving past pi keeps its reference as given (no 2 pi re-wrap)."""
    res = run(two_link, paper_controller(two_link, target=[3.3, 0.0]), [0.0, 0.0], duration=0.2)
    np.testing.assert_array_equal(res.theta_d[:, 0], 3.3)


def test_a_torque_limit_of_the_wrong_length_is_refused(two_link, paper_controller):
    """A one-joint limit on a two-joint arm is a clear error, not an out-of-bounds read."""
    with pytest.raises(ivsrc.ParameterError, match=r"actuator must be one limit per joint \(2\)"):
        run(two_link, paper_controller(two_link), [0.0, 0.0], actuator=ivsrc.TorqueLimit(5.0))


def _quintic_to(robot, goal_deg, end):
    goal = np.deg2rad(goal_deg)
    return ivsrc.QuinticReference([0.0, end], [np.zeros(robot.nv), goal])


def test_a_run_cut_short_is_scored_against_the_goal(two_link):
    """A 10 s quintic stopped at 1 s: the target is the last waypoint, and it has not settled."""
    ref = _quintic_to(two_link, [10.0, 10.0], 10.0)
    ctrl = ivsrc.IVSRC(two_link, ref, surfaces=ivsrc.surfaces_from_poles(6.0, 2), h=PAPER_H)
    res = run(two_link, ctrl, [0.0, 0.0], duration=1.0)
    assert res.target == pytest.approx(np.deg2rad([10.0, 10.0]), abs=1e-15)
    assert np.all(res.final_error * DEG > 9.0)  # where the arm is, 10 deg short of the goal
    assert not res.settled()
    assert res.settings["reference_end"] == 10.0


def test_a_run_that_outlasts_its_reference_ends_at_the_goal(two_link):
    """The same motion given 3 s over 1 s: the target is where the reference rests."""
    ref = _quintic_to(two_link, [10.0, 10.0], 1.0)
    ctrl = ivsrc.IVSRC(two_link, ref, surfaces=ivsrc.surfaces_from_poles(6.0, 2), h=PAPER_H)
    res = run(two_link, ctrl, [0.0, 0.0], duration=3.0)
    assert res.target == pytest.approx(np.deg2rad([10.0, 10.0]), abs=1e-15)
    assert res.settled() and res.settings["reference_end"] == 1.0


def test_a_reference_that_never_rests_is_scored_where_it_stands(two_link):
    """A sine has no end: the target is the reference at the last sample, not its centre."""
    ref = ivsrc.SineReference(np.deg2rad([5.0, 5.0]), 1.0)
    ctrl = ivsrc.IVSRC(two_link, ref, surfaces=ivsrc.surfaces_from_poles(6.0, 2), h=PAPER_H)
    res = run(two_link, ctrl, [0.0, 0.0], duration=1.25)
    assert res.settings["reference_end"] is None
    assert res.target == pytest.approx(ref.at(float(res.t[-1]))[0], abs=1e-12)

"""FilteredTimeDelayObserver: the paper's observer with filtered velocity and disturbance."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ivsrc
from ivsrc.control.filtered_observer import FilteredTimeDelayObserver, filter_gain
from ivsrc.sim.joint_sensor import JointSensor

H = 0.001


def _run(robot, paper_controller, observer=None, sensor=None, duration=2.0, truth=None):
    ctrl = paper_controller(robot, h=H, observer=observer)
    plant = ivsrc.PinocchioPlant(robot, truth or ivsrc.ParameterSet.from_errors(0.1))
    return ivsrc.simulate(plant, ctrl, robot.theta_ref if robot.name != "two_link" else [0, 0],
                          duration, sensor=sensor)


@pytest.mark.parametrize("robot_name", ["two_link", "panda"])
def test_infinite_bandwidths_are_the_papers_observer_bit_for_bit(request, paper_controller,
                                                                robot_name):
    """Both bandwidths infinite: torques and motion identical to the default observer."""
    robot = request.getfixturevalue(robot_name)
    kwargs = {} if robot_name == "two_link" else {"target": robot.theta_ref + 0.3}
    obs = FilteredTimeDelayObserver(robot.model, H, math.inf, disturbance_bandwidth=math.inf)

    def ctrl(r, **kw):
        return paper_controller(r, **kwargs, **kw)

    a = _run(robot, ctrl, obs, duration=0.5)
    b = _run(robot, ctrl, None, duration=0.5)
    np.testing.assert_array_equal(a.tau, b.tau)
    np.testing.assert_array_equal(a.theta, b.theta)


def test_velocity_filter_cuts_encoder_torque_noise_below_half_a_newton_metre(two_link,
                                                                            paper_controller):
    """17-bit encoders, differenced velocity: 20 Hz gives < 0.5 N m on joint 1 (paper's > 3)."""
    sensor = JointSensor(two_link, counts=2**17, velocity="difference")
    paper = _run(two_link, paper_controller, None, sensor)
    filt = _run(two_link, paper_controller, FilteredTimeDelayObserver(two_link.model, H, 20.0),
                sensor)
    assert paper.torque_noise[0] > 3.0
    assert filt.torque_noise[0] < 0.5
    assert np.all(np.rad2deg(filt.max_deviation) < 0.1)


def test_velocity_filter_does_not_lag_the_commanded_motion(two_link, paper_controller):
    """Exact measurements: at 20 Hz the motion stays within 0.02 deg of the prediction.

    A plain low-pass of the velocity at 20 Hz would lag it by 8 ms and break the
    prediction by tenths of a degree; the acceleration-aided filter follows it.
    """
    res = _run(two_link, paper_controller, FilteredTimeDelayObserver(two_link.model, H, 20.0))
    assert np.all(np.rad2deg(res.max_deviation) < 0.02)


def test_disturbance_filter_lowers_noise_and_costs_accuracy(two_link, paper_controller):
    """Gaussian velocity noise: a 10 Hz disturbance filter halves the noise, adds deviation."""
    sensor = JointSensor(two_link, noise_v=0.01, seed=2)
    paper = _run(two_link, paper_controller, None, sensor)
    slow = _run(two_link, paper_controller, FilteredTimeDelayObserver(
        two_link.model, H, math.inf, disturbance_bandwidth=10.0), sensor)
    assert slow.torque_noise[0] < 0.5 * paper.torque_noise[0]
    assert slow.max_deviation.max() > paper.max_deviation.max()


def test_limited_torque_corrects_the_predicted_acceleration(two_link):
    """When the drive applies less than commanded, the next velocity prediction uses what it got."""
    obs = FilteredTimeDelayObserver(two_link.model, H, 5.0)
    q, v = np.array([0.1, 0.2]), np.zeros(2)
    obs.reset(q, v)
    obs.estimate(q, v)
    tau = obs.torque(q, v, np.array([10.0, 0.0]))
    limited = tau.copy()
    limited[0] -= 1.0
    obs.applied(limited)
    expected = np.array([10.0, 0.0]) + np.linalg.solve(obs.inertia(q), limited - tau)
    np.testing.assert_allclose(obs._a_prev, expected, rtol=1e-12)


def test_filter_gain_is_one_minus_the_decay_per_sample():
    """filter_gain(f, h) = 1 - exp(-2 pi f h); 1 for an infinite bandwidth."""
    assert filter_gain(math.inf, H) == 1.0
    assert filter_gain(20.0, H) == pytest.approx(1 - math.exp(-2 * math.pi * 20 * H))


@pytest.mark.parametrize("kwargs, match", [
    ({"bandwidth": 0.0}, "bandwidth must be > 0"),
    ({"bandwidth": float("nan")}, "bandwidth must be finite"),
    ({"disturbance_bandwidth": -1.0}, "disturbance_bandwidth must be > 0"),
])
def test_bad_bandwidths_are_refused_by_name(two_link, kwargs, match):
    """Bandwidths must be > 0 Hz (or infinite)."""
    with pytest.raises(ivsrc.ParameterError, match=match):
        FilteredTimeDelayObserver(two_link.model, H, **kwargs)


def test_feeding_the_true_friction_forward_cancels_it_through_the_filters():
    """Nominal friction = true friction, both filters at 20 Hz: the joint moves as commanded.

    What the model misses is zero, so the disturbance filter holds zero and the velocity
    prediction is exact: the friction (viscous and Coulomb) is cancelled to 1e-9.
    """
    robot = ivsrc.load_robot("two_link", joints=["joint1"], gravity=0.0)
    arm = ivsrc.ParameterSet(viscous=0.8, coulomb=1.5)
    obs = FilteredTimeDelayObserver(ivsrc.build_model(robot, arm), H, 20.0,
                                    disturbance_bandwidth=20.0)
    plant = ivsrc.PinocchioPlant(robot, arm)
    q, v, a = robot.q_ref.copy(), np.zeros(1), np.array([4.0])
    obs.reset(q, v)
    for k in range(1, 601):
        tau = obs.torque(q, obs.estimate(q, v), a)
        obs.applied(tau)
        q, v = plant.step(q, v, tau, H)
        assert v[0] == pytest.approx(k * H * a[0], abs=1e-9)

"""Noise gain: the torque chatter a measurement's noise makes, predicted before the run."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ivsrc
from ivsrc.analysis.noise import noise_gain
from ivsrc.constants import PAPER_GAINS, PAPER_POLE, PAPER_TARGET
from ivsrc.control.filtered_observer import FilteredTimeDelayObserver
from ivsrc.sim.joint_sensor import JointSensor

H = 0.001


def _factory(bandwidth):
    if math.isinf(bandwidth):
        return None
    return lambda model, h: FilteredTimeDelayObserver(model, h, bandwidth)


def _scenario(bandwidth, velocity="measured", h=H, robot="two_link"):
    """The paper's controller at h, with the filtered observer below an infinite bandwidth."""
    observer = (ivsrc.TDEObserverSpec() if math.isinf(bandwidth)
                else ivsrc.FilteredObserverSpec(bandwidth))
    sensor = ivsrc.PerfectSensor() if velocity == "measured" else ivsrc.JointSensorSpec(
        velocity=velocity)
    return ivsrc.Scenario(robot=ivsrc.RobotSpec(robot), h=h, observer=observer, sensor=sensor,
                          controller=ivsrc.IVSRCSpec(poles=PAPER_POLE, **PAPER_GAINS))


def _gain(robot, bandwidth, velocity="measured"):
    return noise_gain(_scenario(bandwidth, velocity), PAPER_TARGET)


@pytest.mark.parametrize("bandwidth", [math.inf, 20.0])
def test_gain_predicts_simulated_torque_noise_of_white_velocity_noise(two_link,
                                                                      paper_controller,
                                                                      bandwidth):
    """White velocity noise (0.01 rad/s): prediction and simulation agree within 25 %."""
    sensor = JointSensor(two_link, noise_v=0.01, seed=4)
    predicted = _gain(two_link, bandwidth).for_sensor(sensor)
    obs = _factory(bandwidth)
    ctrl = paper_controller(two_link, h=H,
                            observer=None if obs is None else obs(two_link.model, H))
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet.from_errors(0.1)),
                         ctrl, [0, 0], 3.0, sensor=sensor)
    np.testing.assert_allclose(predicted, res.torque_noise, rtol=0.25)


def test_paper_gain_grows_with_the_sample_rate(two_link):
    """The paper's observer differentiates the velocity: halving h about doubles its gain."""
    g1 = _gain(two_link, math.inf).velocity[0, 0]
    g2 = noise_gain(_scenario(math.inf, h=H / 2), PAPER_TARGET).velocity[0, 0]
    assert 1.7 < g2 / g1 < 2.3


def test_filtered_observer_has_a_smaller_gain(two_link):
    """At 20 Hz the velocity-noise gain is under a tenth of the paper's."""
    assert np.all(_gain(two_link, 20.0).velocity < 0.1 * _gain(two_link, math.inf).velocity)


def test_difference_velocity_turns_position_noise_into_torque_noise(two_link):
    """Position noise costs far more when the velocity is its difference (1/h more)."""
    measured = _gain(two_link, math.inf, "measured").position[0, 0]
    diff = _gain(two_link, math.inf, "difference").position[0, 0]
    assert diff > 100 * measured


def test_quantization_counts_as_white_noise_of_resolution_over_root_12(two_link):
    """torque_noise(resolution=r) equals torque_noise(noise_q=r / sqrt(12))."""
    g = _gain(two_link, math.inf, "difference")
    np.testing.assert_allclose(g.torque_noise(resolution=1e-4),
                               g.torque_noise(noise_q=1e-4 / math.sqrt(12)), rtol=1e-12)


def test_bad_velocity_source_is_refused(two_link):
    """velocity must be 'measured' or 'difference'."""
    with pytest.raises(ivsrc.ParameterError, match="velocity must be 'measured'"):
        _gain(two_link, math.inf, "estimated")


def test_continuous_joints_get_the_same_gain_as_revolute_ones():
    """The double pendulum as revolute or continuous joints: one position-noise gain, to 0.1 %.

    The impulse goes through the joint coordinates, not the (cos, sin) configuration.
    """
    erd = (ivsrc.model.robot.example_robot_data_dir() / "example-robot-data" / "robots"
           / "double_pendulum_description" / "urdf")
    gains = []
    for name in ("double_pendulum.urdf", "double_pendulum_continuous.urdf"):
        gains.append(noise_gain(_scenario(math.inf, robot=str(erd / name)), [0.3, -0.2]).position)
    assert gains[0][0, 0] > 0
    np.testing.assert_allclose(gains[1], gains[0], rtol=1e-3)

"""Sensors: what the controller measures of the true state."""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc
from ivsrc.constants import PAPER_TARGET
from ivsrc.sim.sensor import check_measurement


class Biased(ivsrc.Sensor):
    """Reads every angle ``bias`` too high; counts its calls."""

    def __init__(self, bias):
        self.bias = np.asarray(bias, float)
        self.calls = 0
        self.resets = 0

    def reset(self):
        self.resets += 1

    def measure(self, t, q, v):
        self.calls += 1
        return q + self.bias, v


def test_perfect_sensor_returns_the_state_itself():
    """The default sensor hands the true arrays through, untouched."""
    q, v = np.array([0.1, 0.2]), np.array([0.3, 0.4])
    mq, mv = ivsrc.PerfectSensor().measure(0.0, q, v)
    assert mq is q and mv is v


def test_controller_acts_on_the_measurement_not_the_truth(two_link, paper_controller):
    """With angles read 0.01 rad high, the arm settles 0.01 rad short of the target."""
    sensor = Biased([0.01, 0.01])
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link),
                         [0.0, 0.0], 3.0, sensor=sensor)
    np.testing.assert_allclose(res.theta[-1], np.array(PAPER_TARGET) - 0.01, atol=1e-4)


def test_sensor_is_reset_once_and_read_once_per_sample(two_link, paper_controller):
    """One reset per run and one measurement per sample (the first feeds reset and step)."""
    sensor = Biased([0.0, 0.0])
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link),
                         [0.0, 0.0], 0.1, sensor=sensor)
    assert sensor.resets == 1 and sensor.calls == res.t.size


@pytest.mark.parametrize("sample, match", [
    ([np.zeros(2), np.zeros(2)], r"measure returns \(q, v\)"),
    ((np.zeros(2),), r"measure returns \(q, v\)"),
    ((np.zeros(3), np.zeros(2)), r"returns q as a float array of shape \(2,\)"),
    ((np.zeros(2), [0.0, 0.0]), r"returns v as a float array of shape \(2,\)"),
    ((np.zeros(2, dtype=int), np.zeros(2)), r"returns q as a float array"),
    ((np.zeros(2), np.array([True, False])), r"returns v as a float array"),
    ((np.array([0.0, np.nan]), np.zeros(2)), "first measure returns a finite q"),
    ((np.zeros(2), np.array([np.inf, 0.0])), "first measure returns a finite v"),
])
def test_a_sensors_first_measurement_is_checked_by_name(two_link, sample, match):
    """What a sensor's first measure returns is refused naming the sensor, not used."""
    with pytest.raises(ivsrc.PartError, match="^sensor must be a sensor whose .*" + match):
        check_measurement("sensor", sample, two_link)

"""Actuators: the torque the joints receive, and the controller told what was applied."""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc
from ivsrc.control.observer import TimeDelayObserver


class Clip(ivsrc.Actuator):
    """Symmetric torque limits (returns a new array when it changes anything)."""

    def __init__(self, limit):
        self.limit = np.asarray(limit, float)

    def apply(self, t, tau):
        return np.clip(tau, -self.limit, self.limit)


def test_ideal_actuator_applies_the_command_itself():
    """The default actuator returns the very array it was given."""
    tau = np.array([1.0, -2.0])
    assert ivsrc.IdealActuator().apply(0.0, tau) is tau


def test_result_records_the_applied_torque(two_link, paper_controller):
    """With |tau| <= (6, 2) N m the recorded torque never exceeds the limits, and reaches them."""
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link),
                         [0.0, 0.0], 0.5, actuator=Clip([6.0, 2.0]))
    assert np.all(np.abs(res.tau) <= [6.0, 2.0])
    assert np.any(np.abs(res.tau[:, 0]) == 6.0) and np.any(np.abs(res.tau[:, 1]) == 2.0)


def test_observer_remembers_the_applied_torque_not_the_command(two_link):
    """After applied(), the observer's tau(t-h) is the applied torque."""
    obs = TimeDelayObserver(two_link.model, 0.001)
    q, v = np.zeros(2), np.zeros(2)
    obs.reset(q, v)
    command = obs.torque(q, v, np.array([500.0, 500.0]))
    applied = np.clip(command, -1.0, 1.0)
    obs.applied(applied)
    np.testing.assert_array_equal(obs.tau_prev, applied)
    assert not np.array_equal(command, applied)


def test_applied_command_leaves_the_observer_as_it_was(two_link):
    """Telling the observer the command itself (the ideal drive) changes nothing."""
    obs = TimeDelayObserver(two_link.model, 0.001)
    obs.reset(np.zeros(2), np.zeros(2))
    command = obs.torque(np.zeros(2), np.zeros(2), np.array([5.0, 5.0]))
    before = obs.tau_prev.copy()
    obs.applied(command)
    np.testing.assert_array_equal(obs.tau_prev, before)


P, SH, T = ivsrc.ParameterError, ivsrc.ShapeError, ivsrc.PartError
BAD_ACTUATORS = [
    (lambda: ivsrc.TorqueLimit("5"), P, "torque_limit must be positive numbers .*not text"),
    (lambda: ivsrc.TorqueLimit("abc"), P, "torque_limit must be positive numbers .*not text"),
    (lambda: ivsrc.TorqueLimit(["5", "5"]), P, "torque_limit must be .*not text"),
    (lambda: ivsrc.TorqueLimit(True, 2), P, "torque_limit must be .*booleans"),
    (lambda: ivsrc.TorqueLimit([True, 5.0]), P, "torque_limit must be .*booleans"),
    (lambda: ivsrc.TorqueLimit(np.array([True, False])), P, "torque_limit must be .*booleans"),
    (lambda: ivsrc.TorqueLimit(None), P, "torque_limit must be .*or None"),
    (lambda: ivsrc.TorqueLimit([5.0, np.nan]), P, "torque_limit must be finite or \\+inf"),
    (lambda: ivsrc.TorqueLimit([5.0, -np.inf]), P, "torque_limit must be finite or \\+inf"),
    (lambda: ivsrc.TorqueLimit([5.0, 0.0]), P, "torque_limit must be > 0"),
    (lambda: ivsrc.TorqueLimit([]), SH, r"torque_limit must have shape \(1,\)"),
    (lambda: ivsrc.TorqueLimit([1.0, 2.0, 3.0], 2), SH, r"torque_limit must have shape \(2,\)"),
    (lambda: ivsrc.TorqueLimit(5.0, True), P, "n must be an integer from 1 to 1000"),
    (lambda: ivsrc.TorqueLimit(5.0, "2"), P, "n must be an integer from 1 to 1000"),
    (lambda: ivsrc.TorqueLimit(5.0, 1.5), P, "n must be an integer from 1 to 1000"),
    (lambda: ivsrc.TorqueLimit(5.0, 0), P, "n must be an integer from 1 to 1000"),
    (lambda: ivsrc.TorqueLimit(5.0, -2), P, "n must be an integer from 1 to 1000"),
    (lambda: ivsrc.TorqueLimit.from_robot("two_link"), T, "robot must be an ivsrc.Robot"),
    (lambda: ivsrc.TorqueLimitSpec(True), P, "actuator.limit must be .*booleans"),
    (lambda: ivsrc.TorqueLimitSpec((1.0, None)), P, "actuator.limit must be .*or None"),
    (lambda: ivsrc.TorqueLimitSpec("none"), P, "actuator.limit must be .*not text"),
    (lambda: ivsrc.TorqueLimitSpec(np.nan), P, "actuator.limit must be finite or \\+inf"),
    (lambda: ivsrc.TorqueLimitSpec(()), SH, r"actuator.limit must have shape \(1,\)"),
]


@pytest.mark.parametrize("make, error, match", BAD_ACTUATORS,
                         ids=[m for _, _, m in BAD_ACTUATORS])
def test_bad_actuator_arguments_are_refused_by_name(make, error, match):
    """Text, flags, None, NaN, -inf, empty and non-positive limits or counts name the argument."""
    with pytest.raises(error, match=match):
        make()


@pytest.mark.parametrize("make, limit", [
    (lambda: ivsrc.TorqueLimit(5.0, 2), [5.0, 5.0]),
    (lambda: ivsrc.TorqueLimit([np.inf, 3], np.int64(2)), [np.inf, 3.0]),
    (lambda: ivsrc.TorqueLimit(np.array([4, 5]), 2.0), [4.0, 5.0]),
    (lambda: ivsrc.TorqueLimit(ivsrc.TorqueLimitSpec(("inf", 2.0)).limit), [np.inf, 2.0]),
])
def test_good_limits_are_read_as_before(make, limit):
    """Numbers of any numeric type, inf and the scenario's "inf" are still limits."""
    np.testing.assert_array_equal(make().limit, limit)

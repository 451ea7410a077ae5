"""``ivsrc.testing``: one checker per part, passed by every built-in part; and the loop's own.

The loop checks each part's first output when a run starts (``simulate``): a part
that returns the wrong shape, kind or a non-finite number is named in a ``PartError``.
"""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc
from ivsrc import testing
from ivsrc.constants import PAPER_TARGET

TARGET = np.array(PAPER_TARGET)


@pytest.mark.parametrize("make", [
    lambda: ivsrc.ConstantReference(TARGET),
    lambda: ivsrc.QuinticReference([0.0, 1.0], [[0, 0], TARGET]),
    lambda: ivsrc.SineReference([0.1, 0.2], 0.5),
    lambda: ivsrc.SineReference([0.1, 0.2], 0.5) + ivsrc.ConstantReference(TARGET),
    lambda: ivsrc.JerkLimitedReference([[0, 0], TARGET], 2.0, 5.0, 50.0),
    lambda: ivsrc.FunctionReference(lambda t: (TARGET * np.sin(t), TARGET * np.cos(t),
                                               -TARGET * np.sin(t)), 2)])
def test_every_built_in_reference_passes(two_link, make):
    """Each built-in reference passes check_reference."""
    reference = make()
    assert testing.check_reference(reference, two_link) is reference


@pytest.mark.parametrize("spec", [ivsrc.TDEObserverSpec(), ivsrc.TDEObserverSpec((0.1, 0.2)),
                                  ivsrc.FilteredObserverSpec(),
                                  ivsrc.FilteredObserverSpec(disturbance_bandwidth=5.0)])
def test_every_built_in_observer_passes(two_link, spec):
    """Each built-in observer spec binds to an observer that passes check_observer."""
    assert isinstance(testing.check_observer(spec, two_link), ivsrc.Observer)


@pytest.mark.parametrize("spec", [ivsrc.PinocchioPlantSpec(), ivsrc.MujocoPlantSpec()])
def test_every_built_in_plant_passes(two_link, spec):
    """Pinocchio's and MuJoCo's plants pass check_plant, with viscous friction too."""
    testing.check_plant(spec, two_link, ivsrc.ParameterSet(viscous=0.5))
    testing.check_plant(spec, two_link)


@pytest.mark.parametrize("spec", [ivsrc.PerfectSensor(), ivsrc.JointSensorSpec(
    counts=4096, noise_q=1e-4, velocity="difference", delay_samples=2, dropout=0.1)])
def test_every_built_in_sensor_passes(two_link, spec):
    """The exact state and a drive's sensor pass check_sensor."""
    assert isinstance(testing.check_sensor(spec, two_link), ivsrc.Sensor)


@pytest.mark.parametrize("spec", [ivsrc.IdealActuator(), ivsrc.TorqueLimitSpec(),
                                  ivsrc.TorqueLimitSpec((5.0, 2.0))])
def test_every_built_in_actuator_passes(two_link, spec):
    """The ideal drive and torque limits pass check_actuator."""
    assert isinstance(testing.check_actuator(spec, two_link), ivsrc.Actuator)


@pytest.mark.parametrize("name", list(ivsrc.CONTROLLERS))
def test_every_built_in_controller_passes(two_link, name):
    """Each controller by name passes check_controller."""
    made = testing.check_controller(ivsrc.controller_spec(name), two_link,
                                    ivsrc.ConstantReference(TARGET))
    assert isinstance(made, ivsrc.Controller)


class _NoN(ivsrc.Reference):
    def at(self, t):
        return ivsrc.ReferenceSample(TARGET, np.zeros(2), np.zeros(2))


class _Short(_NoN):
    n = 2

    def at(self, t):
        return ivsrc.ReferenceSample(TARGET[:1], np.zeros(1), np.zeros(1))


class _BadObserver(ivsrc.TimeDelayObserver):
    def torque(self, q, v, accel):
        return np.zeros(3)


class _BadPlant(ivsrc.Plant):
    def __init__(self, robot, value):
        self.robot, self.value = robot, value

    def step(self, q, v, tau, dt):
        return self.value(q, v)


class _BadSensor(ivsrc.Sensor):
    def measure(self, t, q, v):
        return q, v[:1]


class _BadActuator(ivsrc.Actuator):
    def apply(self, t, tau):
        return list(tau)


def _run(robot, **parts):
    ctrl = parts.pop("controller", None) or ivsrc.IVSRC(robot, TARGET)
    plant = parts.pop("plant", None) or ivsrc.PinocchioPlant(robot)
    return ivsrc.simulate(plant, ctrl, [0.0, 0.0], 0.1, **parts)


@pytest.mark.parametrize("make, match", [
    (lambda r: _run(r, controller=ivsrc.IVSRC(r, _NoN())), "reference must be a Reference whose "
                                                          "attribute n is its number of joints"),
    (lambda r: _run(r, controller=ivsrc.IVSRC(r, _Short())), r"reference must be a reference "
                                                            r"whose theta_d at t = 0 has 2"),
    (lambda r: _run(r, controller=ivsrc.IVSRC(r, TARGET, observer=_BadObserver(
        r.model, ivsrc.Scenario().h))), r"observer must be a part whose torque is a float array "
                                        r"of shape \(2,\)"),
    (lambda r: _run(r, plant=_BadPlant(r, lambda q, v: (q, v[:1]))),
     r"plant must be a plant whose step returns v as a float array of shape \(2,\)"),
    (lambda r: _run(r, plant=_BadPlant(r, lambda q, v: (q * np.nan, v))),
     "plant must be a plant whose first step returns a finite q"),
    (lambda r: _run(r, plant=_BadPlant(r, lambda q, v: [q, v])),
     r"plant must be a plant whose step returns \(q, v\)"),
    (lambda r: _run(r, sensor=_BadSensor()),
     r"sensor must be a sensor whose measure returns v as a float array"),
    (lambda r: _run(r, actuator=_BadActuator()), "actuator must be a part whose torque is a "
                                                 "float array"),
])
def test_a_part_that_returns_the_wrong_thing_is_named_at_reset(two_link, make, match):
    """The loop checks each part's first output: a PartError names the part and what it gave."""
    with pytest.raises(ivsrc.PartError, match=match):
        make(two_link)


def test_the_checkers_catch_what_the_loop_would(two_link):
    """The checkers refuse the same broken parts before any run."""
    with pytest.raises(ivsrc.PartError, match="reference"):
        testing.check_reference(_Short(), two_link)
    with pytest.raises(ivsrc.PartError, match="plant"):
        testing.check_plant(_BadPlant(two_link, lambda q, v: (q, v[:1])), two_link)
    with pytest.raises(ivsrc.PartError, match="sensor"):
        testing.check_sensor(_BadSensor(), two_link)
    with pytest.raises(ivsrc.PartError, match="actuator"):
        testing.check_actuator(_BadActuator(), two_link)
    with pytest.raises(ivsrc.PartError, match="observer"):
        testing.check_observer(_BadObserver(two_link.model, ivsrc.Scenario().h), two_link)

"""SwitchedPlant: true parameters that change at a sample (a payload picked up or dropped)."""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc
from ivsrc.constants import PAPER_H
from ivsrc.sim.switched import SwitchedPlant

H = PAPER_H


def _run(robot, paper_controller, plant, duration=1.0):
    return ivsrc.simulate(plant, paper_controller(robot), [0.0, 0.0], duration)


def test_payload_switch_happens_at_the_given_sample(two_link, paper_controller):
    """Picked up at 0.5 s: the motion equals the payload-free one up to sample 250, then differs."""
    free = ivsrc.ParameterSet()
    loaded = ivsrc.ParameterSet.from_errors(payload=1.0)
    switched = _run(two_link, paper_controller,
                    SwitchedPlant.from_parameters(two_link, [(0.0, free), (0.5, loaded)]))
    plain = _run(two_link, paper_controller, ivsrc.PinocchioPlant(two_link, free))
    k = 250  # the state at sample 250 is the last one the payload-free plant produced
    np.testing.assert_array_equal(switched.theta[:k + 1], plain.theta[:k + 1])
    assert np.all(switched.theta[k + 1] != plain.theta[k + 1])


def test_off_grid_switch_time_takes_effect_at_the_next_sample(two_link):
    """A switch at 0.0031 s with h = 2 ms is in force from the sample at 0.004 s."""
    plant = SwitchedPlant.from_parameters(two_link, [(0.0, ivsrc.ParameterSet()),
                                                     (0.0031, ivsrc.ParameterSet(mass_scale=2))])
    plant.reset()
    phases = []
    for k in range(4):
        plant.sample(k * H)
        phases.append(plant.active)
    assert phases == [0, 0, 1, 1]


def test_dropping_the_payload_returns_to_the_unloaded_arm(two_link, paper_controller):
    """Picked up at 0.3 s and dropped at 0.6 s: after the drop the plant is the unloaded one."""
    free, loaded = ivsrc.ParameterSet(), ivsrc.ParameterSet.from_errors(payload=1.0)
    plant = SwitchedPlant.from_parameters(two_link, [(0.0, free), (0.3, loaded), (0.6, free)])
    res = _run(two_link, paper_controller, plant)
    assert plant.active == 2 and np.isfinite(res.theta).all()
    assert plant.plants[2].model.inertias[2].mass == pytest.approx(
        two_link.model.inertias[2].mass)


def test_controller_absorbs_a_mid_motion_payload_on_panda(panda, paper_controller):
    """Panda +10 %, h = 1 ms, 1 kg picked up at 1 s of 3 s: the final error is < 0.05 deg."""
    truth = ivsrc.ParameterSet.from_errors(0.1)
    plant = SwitchedPlant.from_parameters(
        panda, [(0.0, truth), (1.0, ivsrc.ParameterSet.from_errors(0.1, payload=1.0))])
    target = panda.theta_ref + np.array([0.5, 0.4, -0.6, 0.3, 0.7, -0.5, 0.8])
    res = ivsrc.simulate(plant, paper_controller(panda, target=target, h=0.001),
                         panda.theta_ref, 3.0)
    assert np.all(np.rad2deg(res.final_error) < 0.05)


@pytest.mark.parametrize("phases, match", [
    ([], "at least one"),
    ([(0.1, None)], r"phases\[0\] plant must be an ivsrc.Plant"),
    ([(0.5, "p")], "plant"),
    ([(0.0, "x")], r"phases\[0\] plant must be"),
    ([3], r"phases\[0\] must be a \(time"),
])
def test_bad_phases_are_refused(phases, match):
    """Empty, malformed or mistyped phases raise an IvsrcError naming the phase."""
    with pytest.raises(ivsrc.IvsrcError, match=match):
        SwitchedPlant(phases)


def test_phases_must_start_at_zero_and_increase(two_link):
    """The first phase starts at 0 and times increase."""
    p = ivsrc.PinocchioPlant(two_link)
    with pytest.raises(ivsrc.ParameterError, match=r"phases\[0\] time must be 0"):
        SwitchedPlant([(0.5, p)])
    with pytest.raises(ivsrc.ParameterError, match="increasing order"):
        SwitchedPlant([(0.0, p), (1.0, p), (1.0, p)])


FREE = ivsrc.ParameterSet()
BAD_SCHEDULES = [
    ("ab", ivsrc.ParameterError, r"schedule must be a list of \(time \[s\], parameters\) pairs"),
    (None, ivsrc.ParameterError, r"schedule must be a list of \(time \[s\], parameters\) pairs"),
    ([], ivsrc.ParameterError, r"schedule must be at least one \(time, parameters\) pair"),
    ([3], ivsrc.ParameterError, r"schedule\[0\] must be a \(time \[s\], parameters\) pair"),
    ([(0.0,)], ivsrc.ParameterError, r"schedule\[0\] must be a \(time"),
    ([(0.0, FREE, 1)], ivsrc.ParameterError, r"schedule\[0\] must be a \(time"),
    ([(0.0, "x")], ivsrc.PartError, r"schedule\[0\] parameters must be an ivsrc.ParameterSet"),
    ([(0.0, FREE), (1.0, None)], ivsrc.PartError, r"schedule\[1\] parameters must be"),
    ([("0", FREE)], ivsrc.ParameterError, r"schedule\[0\] time must be a real number"),
    ([(False, FREE)], ivsrc.ParameterError, r"schedule\[0\] time must be a real number"),
    ([(np.nan, FREE)], ivsrc.ParameterError, r"schedule\[0\] time must be finite"),
    ([(0.0, FREE), (-1.0, FREE)], ivsrc.ParameterError, r"schedule\[1\] time must be >= 0"),
    ([(0.5, FREE)], ivsrc.ParameterError, r"schedule\[0\] time must be 0"),
    ([(0.0, FREE), (0.0, FREE)], ivsrc.ParameterError, "schedule must be start times in incr"),
]


@pytest.mark.parametrize("schedule, error, match", BAD_SCHEDULES,
                         ids=[repr(s)[:40] for s, _, _ in BAD_SCHEDULES])
def test_bad_schedules_are_refused_by_name(two_link, schedule, error, match):
    """from_parameters names the schedule's pair and part (not an unpacking TypeError)."""
    with pytest.raises(error, match=match):
        SwitchedPlant.from_parameters(two_link, schedule)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"robot": "two_link"}, ivsrc.PartError, "robot must be an ivsrc.Robot"),
    ({"coulomb_velocity": 0.0}, ivsrc.ParameterError, "coulomb_velocity must be > 0"),
    ({"coulomb_velocity": True}, ivsrc.ParameterError, "coulomb_velocity must be a real number"),
    ({"friction_model": "ideal"}, ivsrc.ParameterError, "friction_model must be 'exact' or"),
])
def test_bad_plant_settings_of_a_schedule_are_refused_by_name(two_link, kwargs, error, match):
    """The robot and the plants' settings are checked as PinocchioPlant checks them."""
    args = {"robot": two_link, "schedule": [(0.0, FREE)], **kwargs}
    with pytest.raises(error, match=match):
        SwitchedPlant.from_parameters(**args)


def test_a_phase_time_that_is_a_flag_is_refused(two_link):
    """SwitchedPlant([(False, plant)]) is not a phase at t = 0: False is no time."""
    with pytest.raises(ivsrc.ParameterError, match=r"phases\[0\] time must be a real number"):
        SwitchedPlant([(False, ivsrc.PinocchioPlant(two_link))])

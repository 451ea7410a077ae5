"""``ivsrc.analysis.loop_design``: the design for the loop the user runs."""

from __future__ import annotations

import math

import pytest

import ivsrc
from ivsrc.analysis.loop_design import BANDWIDTHS, design_for_loop, noisy

BOX = ivsrc.UncertaintySet(mass_error=0.1)
ENCODER = ivsrc.JointSensorSpec(counts=2**17, velocity="difference")


def encoder_case(**changes) -> ivsrc.Scenario:
    """two_link's case 2 motion on 17-bit encoders, velocity by difference, 1 ms, 1.5 s."""
    return ivsrc.Scenario(sensor=ENCODER, h=0.001, duration=1.5, **changes)


def test_a_sensor_is_noisy_when_it_quantizes_adds_noise_or_differences():
    """Encoders, noise or a differenced velocity are noisy; the exact state is not."""
    assert noisy(encoder_case())
    assert noisy(ivsrc.Scenario(sensor=ivsrc.JointSensorSpec(noise_v=0.01)))
    assert not noisy(ivsrc.Scenario())
    assert not noisy(ivsrc.Scenario(sensor=ivsrc.JointSensorSpec()))


@pytest.mark.slow
def test_under_a_noise_bound_the_fastest_quiet_observer_is_chosen():
    """At most 1 N m of torque noise: the fastest filtered observer under it is chosen.

    The paper's observer (about 4.5 N m) is passed over, and so is every filtered one
    of a higher bandwidth than the chosen: each is over the bound or misses eps1.
    """
    loop = design_for_loop(encoder_case(), BOX, eps1=math.radians(0.2), draws=6,
                           max_torque_noise=1.0, samples=20)
    assert loop.ok and loop.verification is not None and loop.verification.ok
    names = [c["observer"] for c in loop.candidates]
    assert names == ["paper", *(f"filtered {b:g} Hz" for b in BANDWIDTHS)]
    paper = loop.candidates[0]
    assert paper["torque_noise"] > 1.0
    assert isinstance(loop.scenario.observer, ivsrc.FilteredObserverSpec)
    chosen = names.index(f"filtered {loop.scenario.observer.bandwidth:g} Hz")
    assert all(c["torque_noise"] > 1.0 or not c["keeps_eps1_on_corners"]
               for c in loop.candidates[:chosen])
    assert max(loop.report.torque_noise) <= 1.0


@pytest.mark.slow
def test_without_a_bound_the_quietest_observer_that_keeps_eps1_is_chosen():
    """No noise bound: of the observers that keep eps1, the one with the least noise."""
    loop = design_for_loop(encoder_case(), BOX, eps1=math.radians(0.2), draws=0, samples=20)
    kept = [c for c in loop.candidates if c["keeps_eps1_on_corners"]]
    assert loop.ok and kept
    assert max(loop.report.torque_noise) == pytest.approx(min(c["torque_noise"] for c in kept))


@pytest.mark.slow
def test_out_of_reach_it_says_the_smallest_eps1_kept_and_what_binds():
    """A 0.001 deg promise on case 3's box is out of reach: the best reached, and why.

    The best reached is verified over the draws, and each part of the loop is made
    ideal in turn on its worst corner.
    """
    box = ivsrc.UncertaintySet(mass_error=0.1, payload=1.0)
    loop = design_for_loop(ivsrc.Scenario(duration=1.5), box, eps1=math.radians(0.001),
                           draws=6, samples=20, max_rounds=2)
    assert not loop.ok and loop.best_reached_deg is not None
    assert loop.smallest_kept_deg >= loop.best_reached_deg > 0.001
    assert loop.verification is not None and loop.verification.draws == 6
    assert loop.verification.eps1 == pytest.approx(math.radians(loop.best_reached_deg))
    assert set(loop.binding) == {"as designed", "no torque limits", "no friction (arm and model)",
                                 "nominal model = true arm"}
    assert loop.binding["nominal model = true arm"] < loop.binding["as designed"]
    assert loop.binding["as designed"] == pytest.approx(loop.best_reached_deg, rel=1e-9)


@pytest.mark.slow
def test_gains_that_keep_eps1_over_the_noise_bound_are_no_design():
    """Every candidate keeps eps1 but none stays under the torque-noise bound: not ok, said.

    The design does not fall back to a design that breaks the bound, and the
    problem names the quietest candidate's noise and its joint.
    """
    loop = design_for_loop(encoder_case(), BOX, eps1=math.radians(0.2), draws=0, samples=20,
                           max_torque_noise=1e-6)
    assert any(c["keeps_eps1_on_corners"] for c in loop.candidates)
    assert loop.report.ok and not loop.ok
    quietest = min(c["torque_noise"] for c in loop.candidates if c["keeps_eps1_on_corners"])
    noisiest = loop.report.joint_names[loop.report.torque_noise.index(quietest)]
    assert f"is {quietest:.4g} N m on {noisiest}, over the bound of 1e-06 N m" in loop.problem
    assert loop.to_dict()["problem"] == loop.problem


def test_the_cli_exits_1_on_a_noise_bound_it_does_not_meet(capsys):
    """``design --max-torque-noise`` under the noise of a perfect sensor's loop: exit 1."""
    from ivsrc.cli import main

    assert main(["design", "--robot", "two_link", "--duration", "0.5", "--samples", "10",
                 "--max-torque-noise", "0.001"]) == 1
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("no design: eps1 is kept on every corner, but the torque noise")
    assert last.endswith("over the bound of 0.001 N m")

"""``ivsrc.analysis.verify``: a design verified over random draws of its box."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import ClassVar

import numpy as np
import pytest

import ivsrc
from ivsrc.analysis.executors import make_executor
from ivsrc.analysis.verify import box_dimensions, design_verified, has_width, verify
from ivsrc.cli import main

CASE3 = ivsrc.UncertaintySet(mass_error=0.1, payload=1.0)
EPS1 = math.radians(0.2)


def short() -> ivsrc.Scenario:
    """Case 3's motion, 1.5 s: long enough to be scored, short enough for the suite."""
    return ivsrc.Scenario(duration=1.5)


@pytest.mark.slow
def test_the_papers_gains_break_the_promise_in_some_draws_and_the_worst_is_named():
    """Undesigned (the paper's gains) over case 3's box: some draws keep 0.2 deg, some not."""
    checked = verify(short(), CASE3, eps1=EPS1, draws=16)
    assert checked.draws == 16 and 0 < checked.kept < 16 and not checked.ok
    assert max(checked.worst_deviation_deg) == pytest.approx(
        max(b[2] for b in checked.broken) * 0.2)
    assert set(checked.worst_params) == {"mass_error", "payload"}
    assert max(checked.largest_deviation_deg) == max(checked.worst_deviation_deg)
    assert all(big >= w for big, w in zip(checked.largest_deviation_deg,
                                          checked.worst_deviation_deg, strict=True))
    assert checked.broken == sorted(checked.broken, key=lambda b: -b[2])


@pytest.mark.slow
def test_a_verification_is_the_same_on_a_process_pool(tmp_path):
    """The draws on a 2-process pool: the same counts, worst draw and deviations."""
    serial = verify(short(), CASE3, eps1=EPS1, draws=8, seed=3)
    executor, close = make_executor("process", 2)
    try:
        pooled = verify(short(), CASE3, eps1=EPS1, draws=8, seed=3, executor=executor)
    finally:
        close()
    assert pooled.to_dict() == serial.to_dict()


@pytest.mark.slow
def test_a_verified_design_keeps_the_promise_in_every_draw():
    """design_verified on case 3: met on the corners and in every one of 24 draws."""
    report, checked = design_verified(short(), CASE3, eps1=EPS1, draws=24, samples=20)
    assert report.ok and checked is not None and checked.ok and checked.kept == 24


def test_extra_corners_join_the_design():
    """A harsher arm given as an extra corner is designed for.

    Its label is a corner, and the gains grow beyond those the box alone needs.
    """
    box = ivsrc.UncertaintySet(mass_error=0.1)
    plain = ivsrc.design(short(), eps1=EPS1, uncertainty=box, samples=20)
    harsh = ("draw 0", ivsrc.ParameterSet.from_errors(0.1, 1.0))
    grown = ivsrc.design(short(), eps1=EPS1, uncertainty=box, samples=20,
                         extra_corners=(harsh,))
    assert "draw 0" in grown.corners and grown.ok
    assert min(grown.kx1) > max(plain.kx1)


def test_the_box_draws_friction_from_zero_to_the_urdfs():
    """z1's URDF friction is a dimension of the draws (a scale from 0 to 1); two_link's none."""
    z1, two = ivsrc.load_robot("z1"), ivsrc.load_robot("two_link")
    names = [d.name for d in box_dimensions(CASE3, z1)]
    assert names == ["mass_error", "payload", "friction_scale"]
    assert [d.name for d in box_dimensions(CASE3, two)] == ["mass_error", "payload"]
    assert not has_width(ivsrc.UncertaintySet(), two) and has_width(ivsrc.UncertaintySet(), z1)
    scaled = ivsrc.analysis.sweep.apply(
        ivsrc.Scenario(robot=ivsrc.RobotSpec("z1")), "friction_scale", 0.25)
    np.testing.assert_allclose(scaled.truth.coulomb, 0.25 * np.asarray(z1.model.friction))


def test_a_box_without_width_has_nothing_to_verify():
    """verify on a box of one arm: refused, naming what it needs."""
    with pytest.raises(ivsrc.ParameterError, match="uncertainty must be a box with a range"):
        verify(short(), ivsrc.UncertaintySet(), eps1=EPS1, draws=4)


def test_the_cli_says_met_only_after_the_draws(tmp_path, capsys):
    """ivsrc design --verify 4: the verdict names the draws, and the JSON holds them."""
    out = tmp_path / "d.json"
    assert main(["design", "--robot", "two_link", "--mass-uncertainty", "0.1", "--payload", "1",
                 "--duration", "1.5", "--samples", "20", "--verify", "4",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "met in simulation on every corner and in all 4 random draws" in text
    import json

    data = json.loads(out.read_text())
    assert data["verification"]["draws"] == 4 and data["verification"]["ok"]
    assert main(["design", "--robot", "two_link", "--mass-uncertainty", "0.1", "--duration",
                 "1.5", "--samples", "20", "--verify", "0"]) == 0
    assert "not verified over random draws: --verify 0" in capsys.readouterr().out


class _Runaway(ivsrc.Plant):
    """A plant that blows up (its velocity grows tenfold a step): a loop that diverges."""

    def __init__(self, robot: ivsrc.Robot) -> None:
        self.robot = robot

    def step(self, q, v, tau, dt):
        with np.errstate(over="ignore"):  # it is meant to overflow: the loop diverges
            return ivsrc.PlantState(q + dt * v, 10.0 * v + 1.0)


@dataclasses.dataclass(frozen=True)
class RunawayWhenLoaded(ivsrc.PlantSpec):
    """Pinocchio's plant, except an arm carrying a payload runs away."""

    kind: ClassVar[str] = "runaway_when_loaded"

    def build(self, robot: ivsrc.Robot, truth: ivsrc.ParameterSet) -> ivsrc.Plant:
        return _Runaway(robot) if truth.payloads else ivsrc.PinocchioPlant(robot, truth)


def test_a_diverging_corner_is_a_failed_candidate_not_the_end():
    """Corners whose loop diverges: the design goes on to its last round, and says so."""
    scenario = dataclasses.replace(short(), plant=RunawayWhenLoaded())
    report = ivsrc.design(scenario, eps1=EPS1, uncertainty=CASE3, samples=20, max_rounds=3)
    assert not report.ok and report.rounds == 3
    assert any("payload=1kg: the closed loop diverged" in p for p in report.problems)
    assert not any("inf deg" in p for p in report.problems)
    assert report.to_dict()["max_deviation_deg"]["mass_error=+0 payload=1kg"] == [None, None]


@pytest.mark.slow
def test_a_diverging_corner_comes_back_from_a_process_pool():
    """The same design on a 2-process pool: its diverged corners arrive as the serial ones."""
    scenario = dataclasses.replace(short(), plant=RunawayWhenLoaded())
    serial = ivsrc.design(scenario, eps1=EPS1, uncertainty=CASE3, samples=20, max_rounds=2)
    executor, close = make_executor("process", 2)
    try:
        pooled = ivsrc.design(scenario, eps1=EPS1, uncertainty=CASE3, samples=20, max_rounds=2,
                              executor=executor)
    finally:
        close()
    assert any("diverged" in p for p in pooled.problems)
    assert pooled.to_dict() == serial.to_dict()


@pytest.mark.slow
def test_the_cli_verification_is_byte_identical_on_a_process_pool(tmp_path):
    """``design --verify 8``: the JSON of a 2-process pool is the serial one, byte for byte."""
    command = ["design", "--robot", "two_link", "--mass-uncertainty", "0.1", "--duration",
               "1.5", "--samples", "20", "--verify", "8"]
    assert main([*command, "--json", str(tmp_path / "serial.json")]) == 0
    assert main([*command, "--executor", "process", "--workers", "2",
                 "--json", str(tmp_path / "pool.json")]) == 0
    serial = (tmp_path / "serial.json").read_bytes()
    assert json.loads(serial)["verification"]["draws"] == 8
    assert (tmp_path / "pool.json").read_bytes() == serial


def test_a_draw_over_the_noise_bound_breaks_the_promise_and_its_noise_is_kept():
    """A 1e-9 N m bound: every draw is broken by its torque noise, which the result holds."""
    checked = verify(short(), CASE3, eps1=math.radians(90.0), draws=4, max_torque_noise=1e-9)
    assert checked.kept == 0 and max(checked.worst_deviation_deg) < 90.0
    data = checked.to_dict()
    assert data["max_torque_noise"] == 1e-9 and max(data["worst_torque_noise"]) > 1e-9
    assert len(data["worst_torque_noise"]) == 2
    assert all(big >= w for big, w in zip(data["largest_deviation_deg"],
                                          data["worst_deviation_deg"], strict=True))

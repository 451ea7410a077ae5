"""Controllers by name: IVSRC and the baselines, built from a scenario, on every command."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

import ivsrc
from ivsrc._choices import CONTROLLERS as NAMES
from ivsrc.cli import main
from ivsrc.constants import PAPER_H, PAPER_KX1, PAPER_KX2, PAPER_POLE, PAPER_TARGET
from ivsrc.control.baselines import first_order_rate_matching

SHORT = ["--duration", "1.5", "--settle-tol", "30"]


def test_the_registry_names_what_the_parser_offers():
    """--controller's choices are the registry's names, each a spec of that kind."""
    assert tuple(ivsrc.CONTROLLERS) == NAMES
    assert all(ivsrc.CONTROLLERS[n].kind == n for n in NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_every_controller_runs_through_simulate(name, tmp_path):
    """simulate --controller NAME: exit 0, the JSON says which, scored against q_s* of the poles."""
    out = tmp_path / "r.json"
    assert main(["simulate", "--controller", name, *SHORT, "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["settings"]["controller"] == name
    assert data["settings"]["scenario"]["controller"]["kind"] == name
    pred = ivsrc.predict_trajectory(ivsrc.surfaces_from_poles(PAPER_POLE, 2), [0.0, 0.0],
                                    np.array(PAPER_TARGET), np.array([0.0, 0.5]))
    ctrl = ivsrc.Scenario(controller=ivsrc.controller_spec(name), duration=0.5).run()
    np.testing.assert_allclose(ctrl.theta_pred[-1], pred.theta[-1], atol=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_every_controller_is_checked_and_swept(name, tmp_path, capsys):
    """check --controller NAME and sweep --controller NAME run end to end."""
    assert main(["check", "--controller", name]) == 0
    assert main(["sweep", "--controller", name, "--mass-uncertainty", "0.1", "--draws", "2",
                 "--duration", "0.5", "--executor", "serial", "--no-progress", "--out",
                 str(tmp_path / "s")]) == 0
    rows = (tmp_path / "s" / "sweep.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2 and rows[0].endswith(",error")
    assert all(row.endswith(",") for row in rows[1:])  # no draw failed


def test_time_delay_control_is_ivsrc_without_its_switching_term():
    """kx1 = kx2 = 0 runs: the command is the equivalent control alone (TDC on the surface)."""
    tdc = ivsrc.Scenario(controller=ivsrc.IVSRCSpec(kx1=0.0, kx2=0.0), duration=1.0)
    res = tdc.run()
    parts = tdc.build()
    loops = parts.controller.loops
    assert all(loop.kx1 == 0.0 and loop.kx2 == 0.0 for loop in loops)
    ivsrc_run = ivsrc.Scenario(duration=1.0).run()
    assert np.all(res.max_deviation > ivsrc_run.max_deviation)  # the switching term helps
    assert main(["simulate", "--kx1", "0", "--kx2", "0", "--duration", "1",
                 "--settle-tol", "30"]) == 0


def test_no_switching_is_reported_as_a_marginal_loop_not_an_unstable_one(capsys):
    """kx1 = kx2 = 0: the sampled loop has its pole at z = 1; the warning says so, and why."""
    from ivsrc.analysis.preflight import sampled_loop_report

    tdc = ivsrc.Scenario(controller=ivsrc.IVSRCSpec(kx1=(0.0, PAPER_KX1), kx2=(0.0, PAPER_KX2)))
    report = sampled_loop_report(tdc, tdc.build())
    assert report.check is not None and report.check.marginal == (0,)
    assert not report.check.ok and report.check.only_marginal
    assert report.warning is not None and "marginal: kx1 = kx2 = 0 on joint1" in report.warning
    assert "unstable" not in report.warning
    assert report.check.describe().startswith("sampled loop: MARGINAL")
    assert main(["check", "--kx1", "0", "--kx2", "0"]) == 0  # Theorem 2 takes kx2 = 0
    assert "must be > 0" not in capsys.readouterr().err


def test_a_design_from_no_switching_starts_from_a_positive_slope():
    """design from kx1 = kx2 = 0 raises kx1 from 5 % of the cap and says so; it meets eps1."""
    tdc = ivsrc.Scenario(controller=ivsrc.IVSRCSpec(kx1=0.0, kx2=0.0))
    box = ivsrc.UncertaintySet(mass_error=(-0.1, 0.1))
    report = ivsrc.design(tdc, eps1=math.radians(0.2), uncertainty=box)
    assert report.ok and all(k > 0 for k in report.kx1)
    assert any("kx1 = kx2 = 0 given" in c for c in report.choices)


def test_the_baselines_are_tuned_from_the_poles():
    """smc: the settling-matched lambda; pd: p^2 M_ii and 2 p M_ii; ct: p^2 and 2 p."""
    robot = ivsrc.load_robot("two_link")
    ref = ivsrc.ConstantReference(np.array(PAPER_TARGET))
    smc = ivsrc.SMCSpec(poles=8.0).build(robot, ref, PAPER_H)
    surface = ivsrc.IntegralSlidingSurface.from_double_pole(8.0)
    np.testing.assert_allclose(smc.lam, first_order_rate_matching(surface))
    pd = ivsrc.PDSpec(poles=8.0).build(robot, ref, PAPER_H)
    np.testing.assert_allclose(pd.kd / pd.kp, 2 / 8.0)
    ct = ivsrc.CTSpec(poles=8.0).build(robot, ref, PAPER_H)
    np.testing.assert_allclose([ct.kp, ct.kd], [[64.0, 64.0], [16.0, 16.0]])


def test_an_observer_made_for_another_h_is_refused():
    """An observer of h = 1 ms inside a 2 ms IVSRC: refused, saying both sample times."""
    robot = ivsrc.load_robot("two_link")
    wrong = ivsrc.TimeDelayObserver(robot.model, 0.001)
    with pytest.raises(ivsrc.ParameterError, match=r"observer must be one for the controller's "
                                                   r"h = 0.002 s .*made for h = 0.001 s"):
        ivsrc.IVSRC(robot, np.array(PAPER_TARGET), observer=wrong)
    bound = ivsrc.IVSRC(robot, np.array(PAPER_TARGET), h=0.001,
                        observer=ivsrc.TDEObserverSpec())
    assert bound.observer.h == 0.001  # a spec is bound to the controller's own h


def test_ivsrc_has_the_papers_surfaces_by_default():
    """IVSRC(robot, target) works: the paper's double pole at -6 on every joint."""
    robot = ivsrc.load_robot("two_link")
    ctrl = ivsrc.IVSRC(robot, np.array(PAPER_TARGET))
    assert [(s.kp, s.ki) for s in ctrl.surfaces] == [(12.0, 36.0)] * 2


def test_a_baseline_refuses_an_observer_it_would_ignore():
    """pd has no observer: a scenario giving it the filtered one is refused, naming observer."""
    scenario = ivsrc.Scenario(controller=ivsrc.PDSpec(), observer=ivsrc.FilteredObserverSpec())
    with pytest.raises(ivsrc.ParameterError, match="observer must be left out with controller "
                                                   "'pd'"):
        scenario.build()


@dataclass(frozen=True)
class _Zero(ivsrc.ControllerSpec):
    kind: ClassVar[str] = "zero_torque"

    def build(self, robot, reference, h, *, nominal=None, observer=None):
        return _ZeroController(robot, reference, h)


class _ZeroController(ivsrc.Controller):
    def __init__(self, robot, reference, h):
        self.robot, self.reference, self.h = robot, reference, h

    def reset(self, q0, v0):
        pass

    def step(self, t, q, v):
        return np.zeros(self.robot.nv)


def test_a_controller_of_yours_registers_and_runs():
    """register_controller adds a name; the spec runs through a scenario like the built-ins."""
    ivsrc.register_controller(_Zero, replace=True)
    try:
        res = ivsrc.Scenario(controller=ivsrc.controller_spec("zero_torque"),
                             duration=0.2).run()
        assert np.all(res.tau == 0.0) and res.settings["controller"] == "zero_torque"
        with pytest.raises(ivsrc.ParameterError, match="spec.kind must be a name not taken"):
            ivsrc.register_controller(ivsrc.IVSRCSpec)
    finally:
        ivsrc.CONTROLLERS.pop("zero_torque", None)


def test_an_integral_smc_overshoots_where_ivsrc_does_not():
    """ismc (X0(0) = 0) has a reaching phase: s(0) != 0 and overshoot; IVSRC neither."""
    ismc = ivsrc.Scenario(controller=ivsrc.ISMCSpec()).run()
    paper = ivsrc.Scenario().run()
    assert np.all(ismc.s0 > 0.1) and np.all(paper.s0 < 1e-12)
    assert math.degrees(ismc.overshoot.max()) > 1.0 > math.degrees(paper.overshoot.max())

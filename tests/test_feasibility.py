"""Feasibility before the motion: the predicted trajectory against the arm's limits."""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc
from ivsrc.analysis.feasibility import required_torque
from ivsrc.constants import (
    PAPER_DELTA,
    PAPER_GRAVITY,
    PAPER_H,
    PAPER_KX1,
    PAPER_KX2,
    PAPER_POLE,
    PAPER_Q0,
    PAPER_TARGET,
)
from ivsrc.model.robot import example_robot_data_dir

M, L = 0.782, 0.23  # the paper's links (docs/conventions.md, errata 4)
BAXTER_JOINTS = ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1",
                 "right_w2"]


def paper_inverse_dynamics(q, dq, ddq, m1=M, m2=M, length=L, g=PAPER_GRAVITY):
    """Eq. (46) as corrected (conventions, errata 4): M ddq + h + G, written out by hand."""
    l = length  # noqa: E741 - the paper's symbol
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    m11 = (m1 / 3 + 4 * m2 / 3 + m2 * c2) * l**2
    m12 = (m2 / 3 + m2 * c2 / 2) * l**2
    m22 = m2 * l**2 / 3
    h1 = -m2 * s2 * l**2 * (dq[0] * dq[1] + dq[1] ** 2 / 2)
    h2 = m2 * s2 * l**2 * dq[0] ** 2 / 2
    g1 = (m1 / 2 + m2) * g * l * np.cos(q[0]) + m2 * g * l * np.cos(q[0] + q[1]) / 2
    g2 = m2 * g * l * np.cos(q[0] + q[1]) / 2
    return np.array([m11 * ddq[0] + m12 * ddq[1] + h1 + g1, m12 * ddq[0] + m22 * ddq[1] + h2 + g2])


def closed_form(t, q0, qd, p):
    """Double pole at -p from rest: e = e0 (1 + p t) exp(-p t), q_s* = qd - e, by hand."""
    e0 = qd - q0
    t = t[:, None]
    x = np.exp(-p * t)
    return qd - e0 * (1 + p * t) * x, e0 * p**2 * t * x, e0 * p**2 * (1 - p * t) * x


@pytest.fixture(scope="module")
def baxter():
    urdf = (example_robot_data_dir() / "example-robot-data" / "robots" / "baxter_description"
            / "urdf" / "baxter.urdf")
    return ivsrc.load_robot(urdf, joints=BAXTER_JOINTS)


def test_torque_along_prediction_is_the_hand_inverse_dynamics(two_link):
    """rnea along the closed-form prediction equals Eq. (46) on q_s*, dq_s*, ddq_s* by hand."""
    t = np.linspace(0.0, 3.0, 301)
    pred = ivsrc.predict_trajectory(ivsrc.surfaces_from_poles(PAPER_POLE, 2), PAPER_Q0,
                                    PAPER_TARGET, t)
    q, dq, ddq = closed_form(t, np.array(PAPER_Q0), np.array(PAPER_TARGET), PAPER_POLE)
    np.testing.assert_allclose(pred.theta, q, atol=1e-12)
    hand = np.array([paper_inverse_dynamics(*row) for row in zip(q, dq, ddq, strict=True)])
    np.testing.assert_allclose(required_torque(two_link, pred), hand, atol=1e-9)


BAXTER_Q0 = tuple(np.deg2rad([0, 0, 0, 90, 0, 0, 0]))
BAXTER_QD = tuple(np.deg2rad([30, 30, 30, 120, 30, 30, 30]))


def scenario(robot="two_link", q0=PAPER_Q0, target=PAPER_TARGET, *, poles=PAPER_POLE,
             limit=None, kx1=PAPER_KX1, kx2=PAPER_KX2, delta=PAPER_DELTA, **fields):
    """A regulation scenario: IVSRC with these poles and gains, the URDF's or the given limits."""
    controller = ivsrc.IVSRCSpec(poles=tuple(np.atleast_1d(poles)), kx1=kx1, kx2=kx2,
                                 delta=delta)
    return ivsrc.Scenario(robot=ivsrc.RobotSpec(robot), theta0=tuple(q0),
                          reference=ivsrc.ConstantReference(np.asarray(target, dtype=float)),
                          controller=controller, actuator=ivsrc.TorqueLimitSpec(limit), **fields)


def test_check_reports_the_worst_torque_and_when(two_link):
    """With no switching share, the torque margin is the hand peak over the limit, at its time."""
    t = np.arange(1501) * PAPER_H
    q, dq, ddq = closed_form(t, np.array(PAPER_Q0), np.array(PAPER_TARGET), PAPER_POLE)
    hand = np.abs([paper_inverse_dynamics(*row) for row in zip(q, dq, ddq, strict=True)])
    rep = ivsrc.check_feasibility(scenario(kx1=1e-12, kx2=1e-12, limit=(12.0, 5.0)))
    for i, joint in enumerate(rep.joints):
        torque = joint.margins[2]
        assert torque.kind == "torque"
        assert abs(torque.value) == pytest.approx(hand[:, i].max(), rel=1e-9)
        assert torque.time == pytest.approx(t[np.argmax(hand[:, i])])
        assert torque.ratio == pytest.approx(hand[:, i].max() / [12.0, 5.0][i], rel=1e-9)


def test_position_and_velocity_margins(two_link):
    """A double pole from rest peaks in velocity at t = 1/p, e0 p / e, and ends at the target."""
    rep = ivsrc.check_feasibility(scenario(h=1e-4, duration=3.0))
    e0 = np.abs(np.array(PAPER_TARGET))
    for i, joint in enumerate(rep.joints):
        pos, vel, _ = joint.margins
        assert abs(vel.value) == pytest.approx(e0[i] * PAPER_POLE / np.e, rel=1e-6)
        assert vel.time == pytest.approx(1 / PAPER_POLE, abs=1e-4)
        assert vel.ratio == pytest.approx(abs(vel.value) / 20.0)  # urdf/two_link.urdf
        assert pos.ratio == pytest.approx(e0[i] / np.pi, rel=1e-6)  # range [-pi, pi]


def test_baxter_pole_6_is_refused_naming_right_s0(baxter):
    """The issue's Baxter motion needs more than right_s0's 50 N m: infeasible, right_s0 named."""
    rep = ivsrc.check_feasibility(
        scenario("baxter_right", BAXTER_Q0, BAXTER_QD, duration=5.0),
        uncertainty=[("+10 %", ivsrc.ParameterSet.from_errors(0.1))])
    joint, margin = rep.worst
    assert not rep.ok and joint == "right_s0" and margin.kind == "torque"
    assert margin.limit == 50.0 and 1.1 < margin.ratio < 1.4
    assert "joint right_s0: predicted torque" in rep.describe()


def test_fit_is_the_fastest_scale_that_keeps_the_margin(baxter):
    """The fitted poles keep 10 % of every limit; 1 % faster ones do not (the fit binds)."""
    box = [("+10 %", ivsrc.ParameterSet.from_errors(0.1))]
    fit = ivsrc.fit_surfaces(scenario("baxter_right", BAXTER_Q0, BAXTER_QD, duration=5.0),
                             uncertainty=box)
    assert fit.ok and fit.binding == "right_s0: torque"
    faster = ivsrc.check_feasibility(scenario("baxter_right", BAXTER_Q0, BAXTER_QD,
                                              duration=5.0, poles=1.01 * np.array(fit.poles)),
                                     uncertainty=box)
    assert fit.check.feasible(0.1) and not faster.feasible(0.1)


def test_fit_fails_when_a_position_limit_is_in_the_way(two_link):
    """A target beyond a joint's range cannot be made feasible by any pole: the fit says which."""
    fit = ivsrc.fit_surfaces(scenario(target=[3.5, 0.0]))
    assert not fit.ok and fit.binding == "joint1: position"
    assert "no double pole in [0.5, 50] 1/s" in fit.problem


def test_baxter_saturates_without_runaway(baxter):
    """Pole 6 under the URDF's effort limits: |tau| <= limit, no runaway, final error < 0.05 deg."""
    q0, qd = np.deg2rad([0, 0, 0, 90, 0, 0, 0]), np.deg2rad([30, 30, 30, 120, 30, 30, 30])
    ctrl = ivsrc.IVSRC(baxter, qd, surfaces=ivsrc.surfaces_from_poles(PAPER_POLE, 7))
    res = ivsrc.simulate(ivsrc.PinocchioPlant(baxter, ivsrc.ParameterSet.from_errors(0.1)),
                         ctrl, q0, 5.0, actuator=ivsrc.TorqueLimit.from_robot(baxter))
    assert res.saturated.any()
    assert np.all(np.abs(res.tau) <= baxter.effort_limits)
    assert np.all(np.rad2deg(res.final_error) < 0.05)


def test_fit_also_keeps_the_simulated_transient_within_the_margin(two_link):
    """Case 3's cold start overshoots the predicted torque: the fit slows down for it.

    At the fit IVSRC's own simulated torque keeps 10 % of (15, 6) N m; 1 % faster does not.
    """
    from ivsrc.analysis.feasibility import simulated_peak

    gains = dict(kx1=(520, 620), kx2=(10, 10), delta=(0.05, 0.1), limit=(15.0, 6.0))
    box = [("case 3", ivsrc.ParameterSet.from_errors(0.1, 1))]
    fit = ivsrc.fit_surfaces(scenario(**gains), uncertainty=box)
    assert fit.ok and fit.binding.endswith("torque (simulated)")
    assert fit.check.feasible(0.1) and fit.simulated_peak <= 0.9
    faster, _ = simulated_peak(scenario(poles=1.01 * np.array(fit.poles), **gains), box)
    assert faster > 0.9


def test_a_robot_without_ranges_has_no_position_limit():
    """double_pendulum's URDF writes lower = upper = 0: no range, so no position limit."""
    robot = ivsrc.load_robot("double_pendulum")
    rep = ivsrc.check_feasibility(scenario("double_pendulum", [0.0, 0.0], [0.3, 0.2]))
    assert np.all(np.isinf(robot.lower_limits)) and rep.ok
    assert all(j.margins[0].ratio == 0.0 for j in rep.joints)


def test_pole_ratios_beyond_the_range_are_refused(two_link):
    """Poles 1 and 200 cannot be scaled into [0.5, 50] together: the error says so."""
    with pytest.raises(ivsrc.ParameterError, match="poles must be poles whose ratios fit"):
        ivsrc.fit_surfaces(scenario(poles=(1.0, 200.0)))


def test_theorem_1s_factor_is_computed_once_per_surface():
    """The fit asks K/kappa of the same surfaces again and again: it is cached (lru_cache)."""
    from ivsrc.analysis.feasibility import _paper_factor

    _paper_factor.cache_clear()
    for _ in range(3):
        ivsrc.check_feasibility(scenario(duration=0.5))
    info = _paper_factor.cache_info()
    assert info.misses == 1 and info.hits == 5  # one surface (both joints), six asks

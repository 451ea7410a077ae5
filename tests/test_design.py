"""The design procedure and the checks a sampled loop needs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ivsrc
from ivsrc.analysis.checks import (
    estimate_disturbance_bound,
    observer_check,
    sampled_loop_check,
)
from ivsrc.analysis.design import design
from ivsrc.constants import PAPER_DELTA, PAPER_H, PAPER_KX1, PAPER_KX2, PAPER_TARGET
from ivsrc.model.parameters import UncertaintySet

TARGET = np.array(PAPER_TARGET)
PAPER_BOX = UncertaintySet(mass_error=0.1, payload=1.0)


def test_uncertainty_corners_cover_the_box():
    """mass_error=0.1 means [-0.1, 0.1] (plus the nominal), payload=1 means [0, 1] kg."""
    labels = [label for label, _ in PAPER_BOX.corners()]
    assert "mass_error=+0.1 payload=1kg" in labels and "mass_error=-0.1 payload=0kg" in labels
    assert len(labels) == 6


def test_uncertainty_interval_is_validated():
    """A (low, high) pair with low > high is refused."""
    with pytest.raises(ivsrc.ParameterError, match="low <= high"):
        UncertaintySet(mass_error=(0.1, -0.1))


def test_euclidean_condition_fails_needlessly_under_payload(two_link):
    """1 kg on two_link: ||I - J^-1 J_N|| exceeds 2, the inertia-weighted form passes."""
    check = observer_check(two_link, UncertaintySet(payload=1.0), samples=50)
    assert check.euclidean_norm > 2.0 and not check.euclidean_ok
    assert check.weighted_ok and 0 < check.rho_min < check.rho_max <= 1.0 + 1e-12


def test_observer_check_reports_worst_case(two_link):
    """The worst case is reported with its configuration and corner."""
    check = observer_check(two_link, PAPER_BOX, samples=20)
    assert check.weighted_worst_corner.endswith("payload=1kg")
    assert len(check.weighted_worst_q) == 2
    assert check.configurations == 21


def test_observer_fails_when_nominal_is_far_too_heavy(two_link):
    """A nominal 2.5x heavier than the truth has rho = 2.5: the design refuses, saying why."""
    rep = design(ivsrc.Scenario(nominal=ivsrc.ParameterSet(mass_scale=2.5)),
                 eps1=math.radians(0.2), samples=10)
    assert not rep.ok and rep.kx1 is None
    assert "observer condition fails" in rep.problems[0]


def test_equal_slopes_matrix_check_agrees_with_scalar_limit(two_link):
    """J_N = 1.5 J and equal surfaces and slopes: the arm's radius flips at the one-joint limit."""
    nominal = ivsrc.build_model(two_link, ivsrc.ParameterSet(mass_scale=1.5))
    import pinocchio as pin

    q = np.array([0.3, -0.4])
    jn = pin.crba(nominal, nominal.createData(), q)
    jt = pin.crba(two_link.model, two_link.model.createData(), q)
    jn, jt = (np.triu(m) + np.triu(m, 1).T for m in (jn, jt))
    surfaces = ivsrc.surfaces_from_poles(6, 2)
    limit = (4 / 1.5 - 2) - PAPER_H * surfaces[0].kp
    for frac, stable in ((0.98, True), (1.02, False)):
        k = frac * limit / PAPER_H
        check = sampled_loop_check(surfaces, [k, k], [1e-9, 1e-9], [1.0, 1.0], PAPER_H,
                                   rho=1.5, pairs=[("c", q, jn, jt)])
        assert check.ok is stable
        assert check.limit == [pytest.approx(limit, rel=1e-8)] * 2


def test_unequal_slopes_can_be_unstable_where_each_joint_is_not(two_link):
    """Slopes (280, 720) 1/s under 1 kg: each below the equal-slope limit, jointly unstable.

    Inertia coupling makes the spectral radius exceed 1; the simulation agrees.
    """
    box = UncertaintySet(payload=(1.0, 1.0))
    from ivsrc.analysis.checks import inertia_pairs, sample_configurations

    pairs = inertia_pairs(two_link, box, None, sample_configurations(two_link, 0, 0, [[0, 0]]))
    check = sampled_loop_check(ivsrc.surfaces_from_poles(6, 2), [80, 520], [10, 10],
                               [0.05, 0.05], PAPER_H, pairs=pairs)
    assert check.radius > 1.0 and not check.ok
    assert all(s < lim for s, lim in zip(check.slope_h, check.limit, strict=True))
    ctrl = ivsrc.IVSRC(two_link, TARGET, surfaces=ivsrc.surfaces_from_poles(6, 2),
                       kx1=[80, 520], kx2=PAPER_KX2, delta=PAPER_DELTA)
    truth = ivsrc.ParameterSet.from_errors(payload=1.0)
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link, truth), ctrl, [0, 0], 3.0)
    assert np.max(np.rad2deg(res.max_deviation)) > 10.0


def test_disturbance_estimate_recovers_known_n1():
    """With s built from s[k+1] = s[k] + h (n1 - kx1 s - kx2 sigma), the estimate is max |n1|."""
    h, kx1, kx2, delta = PAPER_H, PAPER_KX1, PAPER_KX2, PAPER_DELTA
    n1 = 3.0 * np.sin(np.arange(500) * 0.05)
    s = np.zeros(501)
    for k in range(500):
        s[k + 1] = s[k] + h * (n1[k] - kx1 * s[k] - kx2 * s[k] / (abs(s[k]) + delta))
    z = np.zeros((501, 1))
    res = ivsrc.SimulationResult(t=np.arange(501) * h, theta=z, v=z, tau=z,
                                 s=s.reshape(-1, 1), theta_pred=z, v_pred=z, target=np.zeros(1),
                                 joint_names=("j",))
    est = estimate_disturbance_bound(res, [kx1], [kx2], [delta])
    assert est[0] == pytest.approx(np.max(np.abs(n1)), rel=1e-9)


@pytest.fixture(scope="module")
def paper_design():
    return design(ivsrc.Scenario(), eps1=math.radians(0.2), uncertainty=PAPER_BOX, samples=100)


def test_paper_design_meets_eps1_on_case3(paper_design, two_link):
    """The designed gains keep case 3 (cold start) within 0.2 deg on both joints."""
    rep = paper_design
    assert rep.ok and rep.sampled_loop.ok and rep.observer.weighted_ok
    ctrl = ivsrc.IVSRC(two_link, TARGET, surfaces=ivsrc.surfaces_from_poles(6, 2),
                       kx1=rep.kx1, kx2=rep.kx2, delta=rep.delta)
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet.from_errors(0.1, 1.0)),
                         ctrl, [0, 0], 3.0)
    assert np.all(np.rad2deg(res.max_deviation) <= 0.2)


def test_paper_design_reports_certification(paper_design):
    """The report states per joint whether the theorems certify eps1, with eta and N."""
    for j in paper_design.joints:
        assert j.n_bound > 0 and j.theorem2.eta > 0
        assert j.certified == (j.certified_eps1 <= paper_design.eps1)
        assert j.sampled.eta >= j.theorem2.eta
    assert paper_design.certified == all(j.certified for j in paper_design.joints)


def _sampled_eta_covers_every_corner(robot, rep, surfaces, box, theta0, target, duration=3.0):
    """Max |s| of every corner's run at the designed gains, against the certified eta."""
    for label, params in box.corners():
        ctrl = ivsrc.IVSRC(robot, target, surfaces=surfaces, kx1=rep.kx1, kx2=rep.kx2,
                           delta=rep.delta, h=rep.h)
        res = ivsrc.simulate(ivsrc.PinocchioPlant(robot, params), ctrl, theta0, duration)
        for j, joint in enumerate(rep.joints):
            assert np.max(np.abs(res.s[:, j])) <= joint.sampled.eta, (label, joint.name)


def test_paper_design_certified_eta_covers_every_corner(paper_design, two_link):
    """Case 3's design: the sampled eta bounds the simulated max |s| on every corner."""
    _sampled_eta_covers_every_corner(two_link, paper_design, ivsrc.surfaces_from_poles(6, 2),
                                     PAPER_BOX, [0.0, 0.0], TARGET)
    assert max(j.sampled.slope_h for j in paper_design.joints) > 1.0  # the folding case


@pytest.mark.slow
def test_panda_design_certified_eta_covers_every_corner(panda):
    """A Panda design into the folding regime (h ks = 1.42): eta bounds every corner's max |s|."""
    box = UncertaintySet(mass_error=0.1, payload=1.0)
    target = np.deg2rad([20, -25, 20, -110, 20, 110, 60])
    surfaces = ivsrc.surfaces_from_poles(6, 7)
    scenario = ivsrc.Scenario(robot=ivsrc.RobotSpec("panda"), reference=ivsrc.ConstantReference(
        target), duration=2.0)
    rep = design(scenario, eps1=math.radians(0.015), uncertainty=box, samples=20)
    assert rep.ok and min(j.sampled.slope_h for j in rep.joints) > 1.0
    _sampled_eta_covers_every_corner(panda, rep, surfaces, box, panda.theta_ref, target, 2.0)


def test_paper_gains_miss_case3(paper_design):
    """The starting (paper's printed) gains miss 0.2 deg on link 2 in the payload corners."""
    worst = max(paper_design.start_deviations.values(), key=lambda v: v[1])
    assert math.degrees(worst[1]) > 0.2


def test_infeasible_accuracy_says_what_fails(two_link):
    """An accuracy no gain reaches at this h returns no gains and names joint and remedy."""
    rep = design(ivsrc.Scenario(duration=1.0), eps1=math.radians(0.01),
                 uncertainty=UncertaintySet(payload=(1.0, 1.0)), samples=10)
    assert not rep.ok and rep.kx1 is None
    assert any("smaller h" in p for p in rep.problems)
    assert all(d[1] > math.radians(0.01) for d in rep.deviations.values())


@pytest.mark.parametrize("bad,match", [({"eps1": 0.0}, "eps1 must be > 0"),
                                       ({"bound": "loose"}, "bound must be"),
                                       ({"samples": -1}, "samples must be an integer from 0 to")])
def test_design_rejects_bad_input(bad, match):
    """Bad design inputs raise ParameterError naming the parameter."""
    kwargs = dict(eps1=math.radians(0.2))
    kwargs.update(bad)
    with pytest.raises(ivsrc.ParameterError, match=match):
        design(ivsrc.Scenario(), **kwargs)


@pytest.mark.parametrize("controller, match", [
    (ivsrc.PDSpec(), "controller must be ivsrc"),
    (ivsrc.IVSRCSpec(switching="linear"), "controller.switching must be 'paper'"),
])
def test_design_says_which_controller_it_designs(controller, match):
    """design chooses IVSRC's gains for the paper's law: any other controller is refused."""
    with pytest.raises(ivsrc.ParameterError, match=match):
        design(ivsrc.Scenario(controller=controller), eps1=math.radians(0.2), samples=5)


def test_no_stable_slope_is_said_as_such(two_link):
    """One sample of delay and rho up to 1.11: no slope is stable, and the report says so.

    It does not blame the observer condition, which holds.
    """
    rep = design(ivsrc.Scenario(sensor=ivsrc.JointSensorSpec(delay_samples=1)),
                 eps1=math.radians(0.2), uncertainty=UncertaintySet(mass_error=0.1), samples=10)
    assert not rep.ok and rep.observer.weighted_ok and rep.rounds == 0
    assert any("unstable at every switching slope" in p for p in rep.problems), rep.problems


@pytest.mark.slow
def test_a_design_on_a_process_pool_is_the_serial_design(paper_design):
    """Case 3's design with its corners on a 2-process pool: the same report, number for number."""
    from ivsrc.analysis.executors import make_executor

    executor, close = make_executor("process", 2)
    try:
        pooled = design(ivsrc.Scenario(), eps1=math.radians(0.2), uncertainty=PAPER_BOX,
                        samples=100, executor=executor)
    finally:
        close()
    assert pooled.to_dict() == paper_design.to_dict()


@pytest.mark.slow
def test_progress_is_told_of_every_corner_of_every_round():
    """progress(done, corners, label): 1..K per round, 'round r' labels, then the round's worst."""
    calls: list[tuple[int, int, str]] = []
    rep = design(ivsrc.Scenario(), eps1=math.radians(0.2), uncertainty=PAPER_BOX, samples=20,
                 progress=lambda done, total, label: calls.append((done, total, label)))
    corners = len(PAPER_BOX.corners())
    per_round = [c for c in calls if c[2] == "round 1"]
    assert [c[0] for c in per_round] == list(range(1, corners + 1))
    ends = [c for c in calls if ": kx1" in c[2]]
    assert len(ends) == rep.rounds and ends[-1][2].startswith(f"round {rep.rounds}: ")


def test_the_urdf_friction_is_a_range_in_the_box():
    """z1 declares friction: the box spans it from 0 (friction=0, friction=urdf) unless given."""
    z1 = ivsrc.load_robot("z1")
    box = UncertaintySet(mass_error=0.1)
    labels = [label for label, _ in box.corners(z1)]
    assert len(labels) == 2 * len(box.corners()) and labels[0].endswith("friction=0")
    none, urdf = box.corners(z1)[:2]
    assert none[1].coulomb == 0.0 and none[1].viscous == 0.0 and urdf[1].coulomb is None
    assert not any("friction" in label for label, _ in box.corners(ivsrc.load_robot("two_link")))
    given = UncertaintySet(mass_error=0.1, coulomb=0.5)
    assert [label for label, _ in given.corners(z1)] == [label for label, _ in given.corners()]

"""``ivsrc.sim.dry_friction``: Coulomb friction as a constraint, exact stick and slip."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc.constants import PAPER_H
from ivsrc.sim import _kernels
from ivsrc.sim.dry_friction import MAX_SWEEPS, DryFriction, pinocchio_pgs

COULOMB = 0.8  # [N m]


@pytest.fixture(scope="module")
def one_joint() -> ivsrc.Robot:
    """two_link's shoulder alone, without gravity: a constant inertia about a fixed axis."""
    return ivsrc.load_robot("two_link", joints=["joint1"], gravity=0.0)


def _plant(robot: ivsrc.Robot, **friction: float) -> ivsrc.PinocchioPlant:
    return ivsrc.PinocchioPlant(robot, ivsrc.ParameterSet(**friction))


def _inertia(plant: ivsrc.PinocchioPlant) -> float:
    return float(pin.crba(plant.model, plant.model.createData(), plant.robot.q_ref)[0, 0])


@pytest.mark.parametrize("torque", [0.0, 0.3, -0.79])
def test_a_joint_at_rest_under_its_friction_level_stays_at_rest(one_joint, torque):
    """|tau| < c from rest: v stays exactly 0 and q does not move (to 1e-12 rad) for 1 s."""
    plant = _plant(one_joint, coulomb=COULOMB, viscous=0.0)
    q0 = plant.robot.q_ref.copy()
    q, v = q0, np.zeros(1)
    for _ in range(500):
        q, v = plant.step(q, v, np.array([torque]), PAPER_H)
        assert v[0] == 0.0
    assert abs(q[0] - q0[0]) < 1e-12


@pytest.mark.parametrize("torque", [1.0, -2.5, 5.0])
def test_a_joint_above_its_friction_level_accelerates_at_tau_minus_c_over_j(one_joint, torque):
    """|tau| > c from rest: v = (tau - c sign(tau)) t / J and q = q0 + a t^2 / 2, to 1e-9."""
    plant = _plant(one_joint, coulomb=COULOMB, viscous=0.0)
    a = (torque - COULOMB * np.sign(torque)) / _inertia(plant)
    q0 = plant.robot.q_ref.copy()
    q, v = q0, np.zeros(1)
    steps = 250
    for _ in range(steps):
        q, v = plant.step(q, v, np.array([torque]), PAPER_H)
    t = steps * PAPER_H
    assert v[0] == pytest.approx(a * t, abs=1e-9)
    assert q[0] - q0[0] == pytest.approx(0.5 * a * t * t, abs=1e-9)


def test_a_sliding_joint_stops_and_then_sticks(one_joint):
    """Sliding at 1 rad/s with no torque: it decelerates at c/J, stops, and stays stopped."""
    plant = _plant(one_joint, coulomb=COULOMB, viscous=0.0)
    j = _inertia(plant)
    q, v = plant.robot.q_ref.copy(), np.array([1.0])
    stop = j / COULOMB  # [s]
    velocities = []
    for _ in range(int(2 * stop / PAPER_H)):
        q, v = plant.step(q, v, np.zeros(1), PAPER_H)
        velocities.append(v[0])
    moving = np.flatnonzero(np.array(velocities) > 0)
    assert (moving[-1] + 1) * PAPER_H == pytest.approx(stop, abs=PAPER_H)  # after step k + 1
    assert np.all(np.array(velocities[moving[-1] + 1:]) == 0.0)


def test_two_link_at_rest_under_strong_friction_holds_against_gravity(two_link):
    """Coulomb 20 N m on both joints beats two_link's gravity: unactuated, it does not sag."""
    plant = _plant(two_link, coulomb=20.0)
    q0 = np.array([0.3, -0.4])
    q, v = q0, np.zeros(2)
    for _ in range(500):
        q, v = plant.step(q, v, np.zeros(2), PAPER_H)
    assert np.all(v == 0.0) and np.abs(q - q0).max() < 1e-12


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(-4.0, -0.5), st.floats(0.0, 1.0))
def test_the_kernel_solves_the_box_problem_pinocchios_pgs_solves(panda, seed, log_v, viscous):
    """Random Panda states: the kernel's v+ equals PGSConstraintSolver's to 1e-9 rad/s."""
    rng = np.random.default_rng(seed)
    q1 = panda.configuration(rng.uniform(-1.5, 1.5, 7))
    v1 = rng.normal(0.0, 10.0**log_v, 7)
    coulomb = rng.uniform(0.0, 0.5, 7) * (rng.random(7) < 0.8)
    b = np.full(7, viscous)
    step = DryFriction(panda.model, b, coulomb)
    _, v_kernel = step.after(q1, v1, q1, v1, PAPER_H)
    np.testing.assert_allclose(v_kernel, pinocchio_pgs(panda.model, q1, v1, b, coulomb, PAPER_H),
                               atol=1e-9, rtol=0)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(-4.0, 0.0))
def test_the_step_meets_the_friction_law_exactly(panda, seed, log_v):
    """Stuck joints: v+ = 0 and |f| <= c; slipping ones: f = -b v+ - c sign(v+), to 1e-10."""
    rng = np.random.default_rng(seed)
    q1 = panda.configuration(rng.uniform(-1.5, 1.5, 7))
    v1 = rng.normal(0.0, 10.0**log_v, 7)
    b, c = rng.uniform(0.0, 0.5, 7), rng.uniform(0.01, 0.5, 7)
    m = pin.crba(panda.model, panda.model.createData(), q1)
    _, v, used = _kernels.dry_friction_step(m, q1, q1, v1, v1, b, c, PAPER_H, MAX_SWEEPS)
    assert abs(used) < MAX_SWEEPS
    f = m @ (v - v1) / PAPER_H
    stuck = v == 0.0
    assert np.all(np.abs(f[stuck]) <= c[stuck] * (1 + 1e-9))
    np.testing.assert_allclose(f[~stuck], -b[~stuck] * v[~stuck] - c[~stuck] * np.sign(v[~stuck]),
                               atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_friction_never_adds_kinetic_energy(panda, seed):
    """v+' M v+ <= v1' M v1: the friction step only takes energy out."""
    rng = np.random.default_rng(seed)
    q1 = panda.configuration(rng.uniform(-1.5, 1.5, 7))
    v1 = rng.normal(0.0, 0.1, 7)
    step = DryFriction(panda.model, rng.uniform(0, 1, 7), rng.uniform(0, 1, 7))
    _, v = step.after(q1, v1, q1, v1, PAPER_H)
    m = pin.crba(panda.model, panda.model.createData(), q1)
    assert v @ m @ v <= v1 @ m @ v1 * (1 + 1e-12)


def test_viscous_friction_alone_keeps_the_stage_law_of_either_model(panda):
    """No Coulomb friction: exact and tanh plants take the same step, bit for bit."""
    exact = ivsrc.PinocchioPlant(panda)
    tanh = ivsrc.PinocchioPlant(panda, friction_model="tanh")
    assert exact.dry is None and exact.has_friction
    q, v, tau = panda.q_ref, np.full(7, 0.2), np.ones(7)
    np.testing.assert_array_equal(np.r_[exact.step(q, v, tau, PAPER_H)],
                                  np.r_[tanh.step(q, v, tau, PAPER_H)])


def test_dry_friction_needs_no_sub_steps_however_light_the_link():
    """z1 with its URDF friction: 1 plant step a sample, where the tanh law needs over 100."""
    z1 = ivsrc.load_robot("z1")
    assert ivsrc.PinocchioPlant(z1).substeps(PAPER_H) == 1
    assert ivsrc.PinocchioPlant(z1, friction_model="tanh").substeps(PAPER_H) > 100


def test_continuous_joints_take_the_step_through_pin_integrate():
    """A robot with a continuous joint (nq > nv): the tangent step goes through pin.integrate."""
    robot = ivsrc.load_robot("kinova")  # 6 joints, 3 of them continuous: nq = 9
    assert robot.model.nq > robot.nv
    plant = _plant(robot, coulomb=0.5)
    v0 = np.full(robot.nv, 0.3)
    q, v = plant.step(robot.q_ref, v0, np.zeros(robot.nv), PAPER_H)
    q1, v1 = plant._rk4(robot.q_ref, v0, np.zeros(robot.nv), PAPER_H)
    expected = pin.integrate(robot.model, q1, 0.5 * PAPER_H * (v - v1))
    np.testing.assert_allclose(pin.difference(robot.model, expected, q), 0.0, atol=1e-15)
    assert not np.allclose(v, v1)  # friction acted


def test_an_unknown_friction_model_is_refused(two_link):
    """friction_model names one of the laws."""
    with pytest.raises(ivsrc.ParameterError, match="friction_model must be 'exact' or 'tanh'"):
        ivsrc.PinocchioPlant(two_link, friction_model="stribeck")
    with pytest.raises(ivsrc.ParameterError, match="plant.friction_model must be"):
        ivsrc.PinocchioPlantSpec(friction_model="coulomb")


def _pgs(one_joint, **changes):
    args = dict(model=one_joint.model, q1=one_joint.q_ref, v1=np.zeros(1), viscous=[0.0],
                coulomb=[COULOMB], dt=PAPER_H)
    args.update(changes)
    return pinocchio_pgs(**args)


P, SH, T = ivsrc.ParameterError, ivsrc.ShapeError, ivsrc.PartError
BAD_FRICTION = [
    (lambda r: DryFriction("model", [0.0], [COULOMB]), T, "model must be a pinocchio.Model"),
    (lambda r: DryFriction(r.model, "x", [COULOMB]), P, "viscous must be .*not text"),
    (lambda r: DryFriction(r.model, True, [COULOMB]), P, "viscous must be .*booleans"),
    (lambda r: DryFriction(r.model, None, [COULOMB]), P, "viscous must be .*or None"),
    (lambda r: DryFriction(r.model, [np.nan], [COULOMB]), P, "viscous must be finite"),
    (lambda r: DryFriction(r.model, [np.inf], [COULOMB]), P, "viscous must be finite"),
    (lambda r: DryFriction(r.model, [-0.1], [COULOMB]), P, "viscous must be >= 0"),
    (lambda r: DryFriction(r.model, [0.1, 0.2], [COULOMB]), SH, r"viscous must have shape \(1,\)"),
    (lambda r: DryFriction(r.model, [0.0], [False]), P, "coulomb must be .*booleans"),
    (lambda r: DryFriction(r.model, [0.0], [-1.0]), P, "coulomb must be >= 0"),
    (lambda r: _pgs(r, model=None), T, "model must be a pinocchio.Model"),
    (lambda r: _pgs(r, q1=np.zeros(3)), SH, r"q1 must have shape \(1,\)"),
    (lambda r: _pgs(r, v1="0"), P, "v1 must be .*not text"),
    (lambda r: _pgs(r, v1=[np.nan]), P, "v1 must be finite"),
    (lambda r: _pgs(r, coulomb=[np.inf]), P, "coulomb must be finite"),
    (lambda r: _pgs(r, dt=0.0), P, "dt must be > 0"),
    (lambda r: _pgs(r, dt=True), P, "dt must be a real number"),
    (lambda r: _pgs(r, dt="1ms"), P, "dt must be a real number"),
    (lambda r: _pgs(r, tolerance=-1e-9), P, "tolerance must be > 0"),
    (lambda r: _pgs(r, max_iterations=0), P, "max_iterations must be an integer >= 1"),
    (lambda r: _pgs(r, max_iterations=2.5), P, "max_iterations must be an integer >= 1"),
    (lambda r: _pgs(r, max_iterations=True), P, "max_iterations must be an integer >= 1"),
]


@pytest.mark.parametrize("call, error, match", BAD_FRICTION, ids=[m for _, _, m in BAD_FRICTION])
def test_bad_friction_arguments_are_refused_by_name(one_joint, call, error, match):
    """The friction step and its PGS reference name a wrong model, friction, step or setting."""
    with pytest.raises(error, match=match):
        call(one_joint)


def test_one_friction_value_holds_for_every_joint(two_link):
    """DryFriction(model, b, c) with one number each: every joint's b and c."""
    step = DryFriction(two_link.model, 0.5, COULOMB)
    np.testing.assert_array_equal(step.viscous, [0.5, 0.5])
    np.testing.assert_array_equal(step.coulomb, [COULOMB, COULOMB])

"""The time-delay observer on the nominal inertia J_N."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import ivsrc
from ivsrc import TimeDelayObserver
from ivsrc.constants import PAPER_H

FRICTIONLESS = ivsrc.ParameterSet(viscous=0.0, coulomb=0.0)


def crba_full(model, q):
    m = pin.crba(model, model.createData(), q)
    return np.triu(m) + np.triu(m, 1).T


@pytest.mark.parametrize("robot_name", ["two_link", "panda", "ur5"])
def test_torque_uses_crba_inertia(robot_name, request):
    """tau - tau(t-h) = J_N(q) (v - qdd_est) with J_N the nominal CRBA matrix (no friction)."""
    robot = request.getfixturevalue(robot_name)
    obs = TimeDelayObserver(ivsrc.build_model(robot, FRICTIONLESS), PAPER_H)
    rng = np.random.default_rng(0)
    q = robot.q_ref + 0.2 * rng.normal(size=robot.nv)
    v0, v1, a = (rng.normal(size=robot.nv) for _ in range(3))
    obs.reset(q, v0)
    tau_prev = obs.tau_prev.copy()
    tau = obs.torque(q, v1, a)
    expected = tau_prev + crba_full(robot.model, q) @ (a - (v1 - v0) / PAPER_H)
    np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-10)


def test_first_sample_uses_nominal_generalized_force(two_link):
    """tau(-h) is rnea_N(q0, dq0, 0) and dq(-h) = dq(0): the first torque is M v + nle."""
    nominal = ivsrc.build_model(two_link, ivsrc.ParameterSet(mass_scale=0.9))
    obs = TimeDelayObserver(nominal, PAPER_H)
    q, v, a = np.array([0.2, 0.4]), np.array([0.5, -1.0]), np.array([3.0, -2.0])
    obs.reset(q, v)
    data = nominal.createData()
    expected = crba_full(nominal, q) @ a + pin.nonLinearEffects(nominal, data, q, v)
    np.testing.assert_allclose(obs.torque(q, v, a), expected, rtol=1e-12)


def test_frozen_inertia_does_not_depend_on_q(two_link):
    """With frozen_q, J_N is the CRBA matrix at frozen_q wherever the arm is."""
    frozen = np.array([0.3, 0.3])
    obs = TimeDelayObserver(two_link.model, PAPER_H, frozen_q=frozen)
    np.testing.assert_allclose(obs.inertia(np.array([1.5, -1.0])),
                               crba_full(two_link.model, frozen))


def test_estimate_is_exact_for_constant_disturbance(two_link):
    """Plant = nominal at fixed q and constant D: the realized acceleration equals v."""
    model = two_link.model
    data = model.createData()
    h = PAPER_H
    obs = TimeDelayObserver(model, h, frozen_q=np.zeros(2))
    m = crba_full(model, np.zeros(2))
    d = np.array([1.7, -0.4])  # constant generalized disturbance [N m]
    v_meas = np.zeros(2)
    obs.reset(np.zeros(2), v_meas)
    obs.tau_prev[:] = d  # pretend the first sample knew D
    del data
    for k in range(5):
        cmd = np.array([np.sin(k), np.cos(k)])
        tau = obs.torque(np.zeros(2), v_meas, cmd)
        acc = np.linalg.solve(m, tau - d)
        np.testing.assert_allclose(acc, cmd, atol=1e-9)
        v_meas = v_meas + h * acc


def test_observer_rejects_bad_sample_time(two_link):
    """h must be > 0."""
    with pytest.raises(ivsrc.ParameterError, match=r"h must be > 0 \[s\]"):
        TimeDelayObserver(two_link.model, 0.0)


def test_inertia_is_the_full_symmetric_mass_matrix(panda):
    """J_N(q) is CRBA's full symmetric matrix: each column is rnea(q, 0, e_i) without gravity."""
    obs = TimeDelayObserver(panda.model, PAPER_H)
    model = pin.Model(panda.model)
    model.gravity = pin.Motion.Zero()
    data = model.createData()
    q = panda.configuration(panda.theta_ref + 0.3)
    columns = np.column_stack([pin.rnea(model, data, q, np.zeros(7), e) for e in np.eye(7)])
    np.testing.assert_allclose(obs.inertia(q), columns, atol=1e-12)


def test_nominal_friction_adds_its_change_at_the_commanded_velocity(panda):
    """With b_N, c_N the torque is the frictionless observer's plus f_N(w), w = dq + h v.

    The estimate keeps what the model misses, so given the same measurements the two
    observers differ by the friction at the velocity the command reaches, sample after
    sample: f_N(w) = b_N w + c_N sign(w), to 1e-12.
    """
    b, c = np.linspace(0.1, 0.7, 7), np.linspace(0.5, 1.1, 7)
    nominal = ivsrc.build_model(panda, ivsrc.ParameterSet(viscous=tuple(b), coulomb=tuple(c)))
    bare = TimeDelayObserver(ivsrc.build_model(panda, FRICTIONLESS), PAPER_H)
    rubbed = TimeDelayObserver(nominal, PAPER_H)
    rng = np.random.default_rng(3)
    q, v0 = panda.q_ref, rng.normal(size=7)
    for obs in (bare, rubbed):
        obs.reset(q, v0)
    for _ in range(3):
        v, a = rng.normal(size=7), rng.normal(size=7)
        w = v + PAPER_H * a
        np.testing.assert_allclose(rubbed.torque(q, v, a) - bare.torque(q, v, a),
                                   b * w + c * np.sign(w), atol=1e-12)


def test_feeding_the_true_friction_forward_cancels_it():
    """Nominal friction = true friction: the joint moves as if it had none (1e-9).

    One joint without gravity, viscous and Coulomb friction on the true arm and in the
    nominal model, a constant acceleration command: the joint accelerates exactly as
    commanded, as a frictionless one does.
    """
    robot = ivsrc.load_robot("two_link", joints=["joint1"], gravity=0.0)
    arm = ivsrc.ParameterSet(viscous=0.8, coulomb=1.5)
    obs = TimeDelayObserver(ivsrc.build_model(robot, arm), PAPER_H)
    plant = ivsrc.PinocchioPlant(robot, arm)
    q, v, a = robot.q_ref.copy(), np.zeros(1), np.array([4.0])
    obs.reset(q, v)
    for k in range(1, 301):
        tau = obs.torque(q, v, a)
        q, v = plant.step(q, v, tau, PAPER_H)
        assert v[0] == pytest.approx(k * PAPER_H * a[0], abs=1e-9)
    assert q[0] - robot.q_ref[0] == pytest.approx(0.5 * a[0] * (300 * PAPER_H) ** 2, abs=1e-9)

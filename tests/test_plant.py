"""The plant: Pinocchio's ABA on the true model, integrated by RK4."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import ivsrc
from ivsrc.constants import PAPER_H


def test_rk4_converges_at_fourth_order(two_link):
    """Free motion under constant torque: halving dt cuts the error ~16x (RK4)."""
    plant = ivsrc.PinocchioPlant(two_link)
    q0, v0, tau = np.array([0.3, 0.2]), np.array([1.0, -2.0]), np.array([0.5, 0.1])

    def final(steps: int) -> np.ndarray:
        q, v = q0, v0
        for _ in range(steps):
            q, v = plant.step(q, v, tau, 0.2 / steps)
        return np.concatenate([q, v])

    ref = final(3200)
    e1 = np.linalg.norm(final(50) - ref)
    e2 = np.linalg.norm(final(100) - ref)
    assert 12 < e1 / e2 < 20


def test_zero_torque_pendulum_conserves_energy(two_link):
    """Unforced, the RK4 plant keeps kinetic + potential energy to 1e-7 J over 1 s."""
    plant = ivsrc.PinocchioPlant(two_link)
    model, data = plant.model, plant.data
    q, v = np.array([0.0, 0.5]), np.zeros(2)

    def energy(q, v):
        return pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(
            model, data, q)

    e0 = energy(q, v)
    for _ in range(1000):
        q, v = plant.step(q, v, np.zeros(2), 0.001)
    assert abs(energy(q, v) - e0) < 1e-7


def test_pinocchio_plant_is_a_plant(two_link):
    """The default plant is an ivsrc.Plant and carries its robot and true parameters."""
    truth = ivsrc.ParameterSet.from_errors(mass_error=0.1)
    plant = ivsrc.PinocchioPlant(two_link, truth)
    assert isinstance(plant, ivsrc.Plant)
    assert plant.robot is two_link and plant.parameters is truth


@pytest.mark.parametrize("args,match", [
    (("two_link",), "robot must be an ivsrc.Robot"),
    ((None,), "robot must be an ivsrc.Robot"),
])
def test_plant_refuses_a_robot_that_is_not_one(args, match):
    """A name or None where a Robot belongs is a PartError (a TypeError), not a traceback."""
    with pytest.raises(ivsrc.PartError, match=match):
        ivsrc.PinocchioPlant(*args)


def test_plant_refuses_parameters_that_are_not_a_parameter_set(two_link):
    """Plant(robot, 'x') names the parameters argument."""
    with pytest.raises(TypeError, match="parameters must be an ivsrc.ParameterSet, got str 'x'"):
        ivsrc.PinocchioPlant(two_link, "x")


def test_a_custom_plant_runs_in_the_loop(two_link, paper_controller):
    """A Plant subclass with its own step drives the simulation (here: ABA, one Euler step)."""

    class EulerPlant(ivsrc.Plant):
        def __init__(self, robot):
            self.robot = robot
            self.model = robot.model
            self.data = robot.model.createData()
            self.calls = 0

        def step(self, q, v, tau, dt):
            self.calls += 1
            a = pin.aba(self.model, self.data, q, v, tau)
            return q + dt * v, v + dt * a

    plant = EulerPlant(two_link)
    res = ivsrc.simulate(plant, paper_controller(two_link), [0.0, 0.0], 0.5, substeps=4)
    assert plant.calls == 4 * (res.t.size - 1)
    assert np.all(np.rad2deg(res.max_deviation) < 0.1)


FRICTION = ivsrc.ParameterSet(viscous=[0.5, 0.3], coulomb=[1.0, 0.4])


def test_friction_torque_is_viscous_plus_regularized_coulomb(two_link):
    """friction_torque(v) = b v + c tanh(v / v_c), element by element, opposing v."""
    plant = ivsrc.PinocchioPlant(two_link, FRICTION, coulomb_velocity=0.02, friction_model="tanh")
    v = np.array([0.05, -0.01])
    expected = np.array([0.5 * 0.05 + 1.0 * np.tanh(0.05 / 0.02),
                         0.3 * -0.01 + 0.4 * np.tanh(-0.01 / 0.02)])
    np.testing.assert_allclose(plant.friction_torque(v), expected, rtol=1e-14)


def test_friction_enters_the_dynamics_as_an_opposing_torque(two_link):
    """tanh law, one tiny step: the velocity change is ABA(q, v, tau - friction(v)) dt."""
    plant = ivsrc.PinocchioPlant(two_link, FRICTION, friction_model="tanh")
    q, v, tau, dt = np.array([0.2, 0.3]), np.array([0.4, -0.6]), np.array([1.0, 0.5]), 1e-7
    _, v1 = plant.step(q, v, tau, dt)
    a = pin.aba(plant.model, plant.data, q, v, tau - plant.friction_torque(v))
    np.testing.assert_allclose((v1 - v) / dt, a, rtol=1e-5)


def test_free_pendulum_with_viscous_friction_loses_energy_every_sample(two_link):
    """Unactuated with viscous friction, kinetic + potential energy falls monotonically."""
    plant = ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet(viscous=0.2))
    model, data = plant.model, plant.data
    q, v = np.array([0.0, 1.0]), np.zeros(2)
    energies = []
    for _ in range(1500):
        energies.append(pin.computeKineticEnergy(model, data, q, v)
                        + pin.computePotentialEnergy(model, data, q))
        q, v = plant.step(q, v, np.zeros(2), PAPER_H)
    assert np.all(np.diff(energies) < 0)
    assert energies[-1] < energies[0] - 1.0


def test_stiff_coulomb_friction_is_sub_stepped_to_the_accuracy_of_a_fine_reference(two_link):
    """tanh law, Coulomb 1 N m: the automatic sub-steps match 16x more to 1e-9 rad over 0.5 s."""
    plant = ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet(viscous=0.5, coulomb=1.0),
                                 friction_model="tanh")
    assert plant.substeps(PAPER_H) > 10  # stiff near v = 0 on the light second link
    q0, v0, tau = np.array([0.3, 0.2]), np.array([0.05, -0.02]), np.array([0.3, 0.1])

    def final(pieces: int) -> np.ndarray:
        q, v = q0, v0
        for _ in range(250 * pieces):
            q, v = plant.step(q, v, tau, PAPER_H / pieces)
        return q

    np.testing.assert_allclose(final(1), final(16), atol=1e-9)


def test_a_frictionless_urdf_takes_the_frictionless_path(two_link):
    """two_link has no <dynamics>: no friction, one RK4 step per step, the plain kernel bound."""
    plant = ivsrc.PinocchioPlant(two_link)
    assert not plant.has_friction and plant.substeps(PAPER_H) == 1
    assert plant.step == plant._rk4


def test_the_urdf_damping_is_applied_by_default(panda):
    """Panda's URDF says damping 0.003 N m s/rad: the default plant applies it, viscous=0 not."""
    assert ivsrc.PinocchioPlant(panda).viscous.tolist() == [0.003] * 7
    assert ivsrc.PinocchioPlant(panda).has_friction
    assert not ivsrc.PinocchioPlant(panda, ivsrc.ParameterSet(viscous=0.0)).has_friction


def test_armature_adds_to_the_mass_matrix_diagonal(two_link):
    """With armature I_a, ABA's acceleration is (M + diag(I_a))^-1 (tau - nle)."""
    plant = ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet(armature=[0.2, 0.05]))
    bare = ivsrc.PinocchioPlant(two_link)
    q, v, tau = np.array([0.4, -0.3]), np.zeros(2), np.array([1.0, 0.2])
    m = pin.crba(bare.model, bare.data, q).copy() + np.diag([0.2, 0.05])
    nle = pin.rnea(bare.model, bare.data, q, v, np.zeros(2))
    np.testing.assert_allclose(plant.acceleration(q, v, tau), np.linalg.solve(m, tau - nle),
                               rtol=1e-10)


def test_compiled_friction_step_equals_the_general_one(panda):
    """tanh law on a flat robot: the kernel path and the pin.integrate path agree to rounding."""
    plant = ivsrc.PinocchioPlant(panda, ivsrc.ParameterSet(coulomb=0.5), friction_model="tanh")
    q, v, tau = panda.q_ref, np.full(7, 0.2), np.ones(7)
    qa, va = plant.step(q, v, tau, 1e-4)
    split = plant.substeps(1e-4)
    qb, vb = q, v
    for _ in range(split):
        qb, vb = plant._rk4_general(qb, vb, tau, 1e-4 / split)
    np.testing.assert_allclose(np.r_[qa, va], np.r_[qb, vb], atol=1e-13)


def test_bad_coulomb_velocity_is_refused(two_link):
    """coulomb_velocity must be > 0."""
    with pytest.raises(ivsrc.ParameterError, match="coulomb_velocity must be > 0"):
        ivsrc.PinocchioPlant(two_link, coulomb_velocity=0.0)


def test_the_stiffness_cache_tells_apart_arms_locked_at_other_poses():
    """Two Panda reductions locked at different poses: each plant gets its own arm's rate.

    The cache is keyed by the robot's identity, its locked pose included (a cache keyed by
    the controlled joints' reference alone gave the first arm's rate to the second).
    """
    import ivsrc.sim.plant as plant_module

    full = ivsrc.load_robot("panda")
    joints = ["panda_joint5", "panda_joint7"]  # joint 6, between them, is locked
    a = ivsrc.load_robot("panda", joints=joints)
    pose = np.array(full._q_full, dtype=float)
    pose[full._full_model.idx_qs[full._full_model.getJointId("panda_joint6")]] = 0.3
    b = ivsrc.load_robot("panda", joints=joints, reference=pose)
    assert np.array_equal(a.q_ref, b.q_ref) and a.identity != b.identity
    friction = ivsrc.ParameterSet(coulomb=0.2)
    first, second = (ivsrc.PinocchioPlant(r, friction, friction_model="tanh").stiffness_rate
                     for r in (a, b))
    plant_module._RATES.clear()
    fresh = ivsrc.PinocchioPlant(b, friction, friction_model="tanh").stiffness_rate
    assert second == fresh and first != fresh


#: The three steps a PinocchioPlant binds: frictionless RK4, RK4 then dry friction, the
#: stage-friction law.
STEPS = {"frictionless": (ivsrc.ParameterSet(), "exact"),
         "dry": (ivsrc.ParameterSet(coulomb=0.5), "exact"),
         "tanh": (ivsrc.ParameterSet(viscous=0.1, coulomb=0.5), "tanh")}
GOOD = {"q": np.zeros(2), "v": np.zeros(2), "tau": np.zeros(2), "dt": PAPER_H}
BAD_STEPS = [
    ("q", np.zeros(3), ivsrc.ShapeError, r"q must have shape \(2,\), got shape \(3,\)"),
    ("q", np.zeros((2, 1)), ivsrc.ShapeError, r"q must have shape \(2,\), got shape \(2, 1\)"),
    ("q", [0.0, 0.0], ivsrc.ParameterError, r"q must be a numpy array of shape \(2,\)"),
    ("q", None, ivsrc.ParameterError, r"q must be a numpy array of shape \(2,\)"),
    ("v", np.zeros(1), ivsrc.ShapeError, r"v must have shape \(2,\), got shape \(1,\)"),
    ("v", np.array(0.0), ivsrc.ShapeError, r"v must have shape \(2,\), got shape \(\)"),
    ("tau", np.zeros(3), ivsrc.ShapeError, r"tau must have shape \(2,\), got shape \(3,\)"),
    ("tau", np.zeros(1), ivsrc.ShapeError, r"tau must have shape \(2,\), got shape \(1,\)"),
    ("tau", np.zeros((2, 1)), ivsrc.ShapeError, r"tau must have shape \(2,\)"),
    ("tau", (1.0, 2.0), ivsrc.ParameterError, r"tau must be a numpy array of shape \(2,\)"),
    ("dt", "1ms", ivsrc.ParameterError, "dt must be a real number"),
    ("dt", None, ivsrc.ParameterError, "dt must be a real number"),
    ("dt", 0.0, ivsrc.ParameterError, "dt must be > 0"),
    ("dt", -PAPER_H, ivsrc.ParameterError, "dt must be > 0"),
    ("dt", np.nan, ivsrc.ParameterError, "dt must be finite"),
]


@pytest.fixture(scope="module")
def plants(two_link):
    """One plant per step kind, made once (a plant with friction samples its stiffness)."""
    return {kind: ivsrc.PinocchioPlant(two_link, truth, friction_model=law)
            for kind, (truth, law) in STEPS.items()}


@pytest.mark.parametrize("kind", list(STEPS))
@pytest.mark.parametrize("name, value, error, match", BAD_STEPS,
                         ids=[f"{n}={v!r}" for n, v, _, _ in BAD_STEPS])
def test_a_step_of_wrong_arguments_is_refused_by_name(plants, kind, name, value, error, match):
    """Every step kind names a state or torque of the wrong shape, or a dt that is not > 0.

    (Pinocchio's C++ message, numba's typing error or a silently wrong torque before.)
    """
    with pytest.raises(error, match=match):
        plants[kind].step(**{**GOOD, name: value})


@pytest.mark.parametrize("name, value, error, match", [case for case in BAD_STEPS
                                                       if case[0] != "dt"])
def test_acceleration_of_wrong_arguments_is_refused_by_name(plants, name, value, error, match):
    """acceleration(q, v, tau) names a wrong argument as step does."""
    args = {k: v for k, v in {**GOOD, name: value}.items() if k != "dt"}
    with pytest.raises(error, match=match):
        plants["frictionless"].acceleration(**args)


@pytest.mark.parametrize("dt, match", [("1ms", "a real number"), (True, "a real number"),
                                       (0.0, "> 0"), (np.inf, "finite")])
def test_substeps_of_a_step_that_is_not_one_are_refused(plants, dt, match):
    """substeps(dt), which the simulator asks once per run, refuses a dt that is not > 0."""
    for plant in plants.values():
        with pytest.raises(ivsrc.ParameterError, match="dt must be " + match):
            plant.substeps(dt)


def test_continuous_joints_check_their_configuration_size():
    """kinova (nq = 9 > nv = 6): q has the configuration's size, v and tau the joints'."""
    robot = ivsrc.load_robot("kinova")
    plant = ivsrc.PinocchioPlant(robot, ivsrc.ParameterSet(viscous=0.0))
    zero = np.zeros(robot.nv)
    with pytest.raises(ivsrc.ShapeError, match=r"q must have shape \(9,\), got shape \(6,\)"):
        plant.step(zero, zero, zero, PAPER_H)
    q, v = plant.step(robot.q_ref, zero, zero, PAPER_H)
    assert q.shape == (9,) and v.shape == (6,)

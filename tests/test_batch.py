"""simulate_batch: many loops on one model stepped together, equal to the single loop."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import ivsrc
from ivsrc.constants import PAPER_H
from ivsrc.control.reference import QuinticReference, SineReference, SumReference
from ivsrc.sim import batch as batch_module
from ivsrc.sim.batch import batch_to_pandas, batchable, simulate_batch

#: Pinocchio's parallel ABA uses its WORLD convention, pin.aba its LOCAL one: the
#: trajectories agree to this [rad, rad/s], torques to this relative to their size.
TRAJECTORY_TOL, TORQUE_RTOL = 1e-12, 1e-12


def _loops(robot: ivsrc.Robot, arms: int, reference=None, **kwargs) -> list[ivsrc.IVSRC]:
    rng = np.random.default_rng(3)
    return [ivsrc.IVSRC(robot, reference if reference is not None else
                        robot.theta_ref + rng.uniform(0.2, 0.6, robot.nv),
                        surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), h=PAPER_H,
                        kx1=float(k), **kwargs) for k in np.linspace(10.0, 40.0, arms)]


def _assert_equal_runs(batch, alone) -> None:
    for r, s in zip(batch, alone, strict=True):
        assert np.max(np.abs(r.theta - s.theta)) <= TRAJECTORY_TOL
        assert np.max(np.abs(r.v - s.v)) <= TRAJECTORY_TOL
        scale = max(1.0, float(np.max(np.abs(s.tau))))
        assert np.max(np.abs(r.tau - s.tau)) <= TORQUE_RTOL * scale
        np.testing.assert_array_equal(r.theta_pred, s.theta_pred)
        np.testing.assert_allclose(r.s, s.s, rtol=0, atol=1e-9)


def _alone(plant, ctrls, theta0, duration):
    return [ivsrc.simulate(plant, c, theta0, duration) for c in ctrls]


@pytest.mark.parametrize("name", ["two_link", "ur5", "panda"])
def test_a_batch_equals_the_single_loop_on_every_robot(name, request):
    """Each arm of a batch (gains, targets differ) follows the single loop's trajectory to 1e-12."""
    robot = request.getfixturevalue(name)
    plant = ivsrc.PinocchioPlant(robot, ivsrc.ParameterSet(mass_scale=1.1))
    assert batchable(plant, _loops(robot, 3))
    res = simulate_batch(plant, _loops(robot, 3), robot.theta_ref, 0.6)
    _assert_equal_runs(res, _alone(plant, _loops(robot, 3), robot.theta_ref, 0.6))


def test_dry_friction_runs_arm_by_arm_with_the_single_loops_results(two_link):
    """The dry-friction step is not batched: simulate_batch runs each arm alone, same numbers."""
    plant = ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet(viscous=0.5, coulomb=1.0))
    assert plant.dry is not None and not batchable(plant, _loops(two_link, 2))
    res = simulate_batch(plant, _loops(two_link, 2), two_link.theta_ref, 0.4)
    alone = [ivsrc.simulate(plant, c, two_link.theta_ref, 0.4) for c in _loops(two_link, 2)]
    for a, b in zip(res, alone, strict=True):
        np.testing.assert_array_equal(a.theta, b.theta)


@pytest.mark.slow
def test_a_batch_with_sub_stepped_coulomb_friction_equals_the_single_loop(two_link):
    """tanh law: friction at every RK4 stage and the plant's sub-steps are the single loop's."""
    plant = ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet(viscous=0.5, coulomb=1.0),
                                 friction_model="tanh")
    assert plant.substeps(PAPER_H) > 1
    res = simulate_batch(plant, _loops(two_link, 2), two_link.theta_ref, 0.4, substeps=2)
    alone = [ivsrc.simulate(plant, c, two_link.theta_ref, 0.4, substeps=2)
             for c in _loops(two_link, 2)]
    _assert_equal_runs(res, alone)


def test_a_moving_reference_is_sampled_across_table_chunks_as_the_single_loop_does(two_link):
    """A reference longer than one table chunk gives the single loop's reference and motion."""
    samples = 2 * batch_module.REFERENCE_CHUNK + 40
    duration = samples * PAPER_H
    start = two_link.theta_ref
    ref = SumReference((QuinticReference([0.0, duration], [start, start + 0.4]),
                        SineReference([0.05, 0.02], 2.0)))
    plant = ivsrc.PinocchioPlant(two_link)
    res = simulate_batch(plant, _loops(two_link, 3, ref), start, duration)
    alone = _alone(plant, _loops(two_link, 3, ref), start, duration)
    _assert_equal_runs(res, alone)
    for r, s in zip(res, alone, strict=True):
        np.testing.assert_array_equal(r.theta_d, s.theta_d)


def test_one_start_per_arm_is_each_arms_own(two_link):
    """theta0 of shape (B, n) starts each arm where its row says."""
    starts = two_link.theta_ref + np.array([[0.0, 0.0], [0.1, -0.2]])
    plant = ivsrc.PinocchioPlant(two_link)
    res = simulate_batch(plant, _loops(two_link, 2), starts, 0.2)
    alone = [ivsrc.simulate(plant, c, s, 0.2) for c, s in zip(_loops(two_link, 2), starts,
                                                              strict=True)]
    _assert_equal_runs(res, alone)
    np.testing.assert_array_equal(res[1].theta[0], starts[1])


def test_controllers_are_left_as_their_single_runs_leave_them(two_link):
    """After a batch, each controller's loop states and observer equal a single run's."""
    plant = ivsrc.PinocchioPlant(two_link)
    batch, alone = _loops(two_link, 2), _loops(two_link, 2)
    simulate_batch(plant, batch, two_link.theta_ref, 0.2)
    _alone(plant, alone, two_link.theta_ref, 0.2)
    for b, s in zip(batch, alone, strict=True):
        np.testing.assert_allclose(b.bank.state, s.bank.state, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.observer.tau_prev, s.observer.tau_prev, rtol=1e-12)


def test_loops_the_batch_does_not_cover_run_one_by_one_with_the_single_loops_numbers(two_link):
    """A frozen J_N or a 'hold' policy: each arm is simulate's own run, bit for bit."""
    plant = ivsrc.PinocchioPlant(two_link)
    for kwargs in ({"frozen_inertia_at": two_link.theta_ref}, {"on_bad_sample": "hold"}):
        ctrls = _loops(two_link, 2, **kwargs)
        assert not batchable(plant, ctrls)
        res = simulate_batch(plant, ctrls, two_link.theta_ref, 0.2)
        alone = _alone(plant, _loops(two_link, 2, **kwargs), two_link.theta_ref, 0.2)
        for r, s in zip(res, alone, strict=True):
            np.testing.assert_array_equal(r.theta, s.theta)


def test_a_batch_of_one_loop_is_the_batch_arithmetic_and_equals_the_single_loop(two_link):
    """One controller is batched too (a sweep's draw must not depend on its group's size)."""
    plant = ivsrc.PinocchioPlant(two_link)
    assert batchable(plant, _loops(two_link, 1))
    res = simulate_batch(plant, _loops(two_link, 1), two_link.theta_ref, 0.3)
    _assert_equal_runs(res, _alone(plant, _loops(two_link, 1), two_link.theta_ref, 0.3))


def test_an_arm_that_reaches_its_torque_limit_is_simulates_own_run(two_link):
    """Under a TorqueLimit, a clipped arm is rerun alone: simulate's numbers, saturation too.

    Arms inside the limits keep the batch's numbers, with the limit recorded.
    """
    plant = ivsrc.PinocchioPlant(two_link)
    limit = ivsrc.TorqueLimit([12.0, 6.0])

    def ctrls():
        small = _loops(two_link, 2)
        big = ivsrc.IVSRC(two_link, two_link.theta_ref + 2.0, h=PAPER_H, kx1=40.0,
                          surfaces=ivsrc.surfaces_from_poles(12.0, two_link.nv))
        return [small[0], big, small[1]]

    res = simulate_batch(plant, ctrls(), two_link.theta_ref, 0.5, actuator=limit)
    alone = [ivsrc.simulate(plant, c, two_link.theta_ref, 0.5, actuator=limit) for c in ctrls()]
    assert alone[1].saturated.any() and not alone[0].saturated.any()
    np.testing.assert_array_equal(res[1].theta, alone[1].theta)
    np.testing.assert_array_equal(res[1].saturated, alone[1].saturated)
    _assert_equal_runs([res[0], res[2]], [alone[0], alone[2]])
    np.testing.assert_array_equal(res[0].torque_limit, [12.0, 6.0])


def test_a_diverging_arm_raises_what_simulate_says_and_others_are_kept(two_link):
    """errors='keep': the diverging arm's entry is simulate's own error; the others are results."""
    plant = ivsrc.PinocchioPlant(two_link)

    def ctrls():
        good = _loops(two_link, 2)
        wild = ivsrc.IVSRC(two_link, two_link.theta_ref + 0.5, h=PAPER_H, kx1=4000.0,
                           surfaces=ivsrc.surfaces_from_poles(6.0, two_link.nv))
        return [good[0], wild, good[1]]

    res = simulate_batch(plant, ctrls(), two_link.theta_ref, 1.0, errors="keep")
    with pytest.raises(ivsrc.IvsrcError) as alone:
        ivsrc.simulate(plant, ctrls()[1], two_link.theta_ref, 1.0)
    assert type(res[1]) is type(alone.value) and str(res[1]) == str(alone.value)
    _assert_equal_runs([res[0], res[2]], _alone(plant, [ctrls()[0], ctrls()[2]],
                                                two_link.theta_ref, 1.0))
    with pytest.raises(type(alone.value), match="diverged"):
        simulate_batch(plant, ctrls(), two_link.theta_ref, 1.0)


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"controllers": []}, ivsrc.ParameterError, "controllers.*non-empty list"),
    ({"controllers": ["not a controller"]}, ivsrc.PartError, "controllers.*ivsrc.Controller"),
    ({"plant": "a plant"}, ivsrc.PartError, "plant.*ivsrc.Plant"),
    ({"errors": "ignore"}, ivsrc.ParameterError, "errors.*'raise' or 'keep'"),
    ({"threads": 0}, ivsrc.ParameterError, "threads.*integer >= 1"),
    ({"theta0": np.zeros((3, 2))}, ivsrc.ParameterError, r"theta0.*\(2, 2\)"),
    ({"substeps": 0}, ivsrc.ParameterError, "substeps.*integer >= 1"),
    ({"duration": -1.0}, ivsrc.ParameterError, "duration"),
    ({"actuator": "clip"}, ivsrc.PartError, "actuator.*ivsrc.Actuator"),
    ({"theta0": ["a", "b"]}, ivsrc.ParameterError, "theta0.*real numbers"),
    ({"theta0": [[0.0, 0.0], [0.0]]}, ivsrc.ParameterError, "theta0.*real numbers"),
    ({"theta0": [1j, 0.0]}, ivsrc.ParameterError, "theta0.*real numbers"),
    ({"progress": 5}, ivsrc.PartError, "progress.*callable"),
    ({"errors": np.array(["raise", "keep"])}, ivsrc.ParameterError, "errors.*'raise' or 'keep'"),
    ({"duration": -1.0, "errors": "keep", "frozen": True}, ivsrc.ParameterError, "duration"),
    ({"substeps": 0, "errors": "keep", "frozen": True}, ivsrc.ParameterError, "substeps"),
    ({"ur5": True}, ivsrc.ParameterError, "controllers.*plant's robot \\(2 joints\\)"),
    ({"actuator": ivsrc.TorqueLimit([1.0, 2.0, 3.0])}, ivsrc.ShapeError,
     r"actuator torque_limit must have shape \(2,\)"),
])
def test_bad_batch_input_is_refused_naming_the_parameter(two_link, kwargs, error, match):
    """Each bad argument raises the named error class, naming the argument and what is valid."""
    frozen = kwargs.pop("frozen", False)  # loops run one by one: arguments still raise
    ctrls = (_loops(two_link, 2, frozen_inertia_at=two_link.theta_ref) if frozen
             else _loops(two_link, 2))
    if kwargs.pop("ur5", False):
        ur5 = ivsrc.load_robot("ur5")
        ctrls = [ivsrc.IVSRC(ur5, ur5.theta_ref, surfaces=ivsrc.surfaces_from_poles(6.0, 6))]
    args = {"plant": ivsrc.PinocchioPlant(two_link), "controllers": ctrls,
            "theta0": two_link.theta_ref, "duration": 0.1, **kwargs}
    with pytest.raises(error, match=match):
        simulate_batch(**args)


# --- batch_to_pandas: the runs in one tidy frame -------------------------------------------


@pytest.fixture(scope="module")
def batch_frame():
    """Two two_link runs with a kept error between them, and their frame."""
    robot = ivsrc.load_robot("two_link")
    runs = simulate_batch(ivsrc.PinocchioPlant(robot), _loops(robot, 2), robot.theta_ref, 0.2)
    results = [runs[0], ivsrc.DivergedError("joint2", 0.1), runs[1]]
    return results, batch_to_pandas(results)


def test_batch_frame_has_a_row_per_run_sample_and_joint(batch_frame):
    """Rows: each result's T * n, numbered by its place in the list (the error's has none)."""
    results, frame = batch_frame
    rows = [r.theta.size for r in (results[0], results[2])]
    assert frame.shape == (sum(rows), 9) and list(frame.columns)[:2] == ["run", "time"]
    assert frame["run"].value_counts().to_dict() == {0: rows[0], 2: rows[1]}


def test_batch_frame_columns_are_each_runs_arrays(batch_frame):
    """Run b's rows are results[b]'s own frame: q, q_s_star, tau, ... per joint."""
    results, frame = batch_frame
    for b in (0, 2):
        rows = frame[frame["run"] == b]
        for j, name in enumerate(results[b].joint_names):
            joint = rows[rows["joint"] == name]
            np.testing.assert_array_equal(joint["q"].to_numpy(), results[b].theta[:, j])
            np.testing.assert_array_equal(joint["q_s_star"].to_numpy(),
                                          results[b].promised[:, j])
            np.testing.assert_array_equal(joint["tau"].to_numpy(), results[b].tau[:, j])
            np.testing.assert_array_equal(joint["time"].to_numpy(), results[b].t)


def test_batch_frame_attrs_are_copies_of_each_runs_settings_and_the_errors(batch_frame):
    """attrs: each run's settings in order (None for the failed one), its error by run; copies."""
    results, frame = batch_frame
    before = copy.deepcopy(results[0].settings)
    assert frame.attrs["settings"] == [results[0].settings, None, results[2].settings]
    assert frame.attrs["errors"] == {1: str(results[1])}
    frame.attrs["settings"][0]["q0"].append(99.0)
    assert results[0].settings == before


def test_batch_frame_of_failed_runs_only_is_empty_with_the_columns():
    """Every run failed: no rows, the columns still there, the errors in attrs."""
    error = ivsrc.DivergedError("joint1", 0.3)
    frame = batch_to_pandas([error])
    assert frame.shape == (0, 9) and frame.attrs["errors"] == {0: str(error)}


def test_batch_to_pandas_refuses_what_is_not_a_list_of_results():
    """A number, or a list holding something else: PartError naming results."""
    with pytest.raises(ivsrc.PartError, match="results must be a list of SimulationResult"):
        batch_to_pandas(3)  # type: ignore[arg-type]
    with pytest.raises(ivsrc.PartError, match="results must be a list of SimulationResult"):
        batch_to_pandas([3])  # type: ignore[list-item]


def test_batch_to_pandas_without_pandas_names_pandas_and_its_extra(without_pandas):
    """pandas unimportable: a MissingDependencyError (an ImportError) naming ivsrc[pandas]."""
    out = without_pandas("import ivsrc\nfrom ivsrc.sim.batch import batch_to_pandas\n"
                         "try:\n    batch_to_pandas([ivsrc.DivergedError('joint1', 0.3)])")
    assert out == ('MissingDependencyError batch_to_pandas needs pandas, which is not '
                   'installed: pip install "ivsrc[pandas]" (or pip install pandas)')

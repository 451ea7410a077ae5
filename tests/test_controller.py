"""The arm controller: loops + observer, on sampled measurements only."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import ivsrc
from ivsrc.constants import PAPER_H
from ivsrc.constants import PAPER_TARGET as TARGET

PAPER_TARGET = np.array(TARGET)


def test_first_torque_is_nominal_computed_torque(two_link, paper_controller):
    """At t = 0 (s = 0, qdd_est = 0): tau = M_N (Kp X2 + KI X1) + nle_N (conventions)."""
    ctrl = paper_controller(two_link)
    q0, v0 = np.array([0.1, 0.2]), np.array([0.3, -0.1])
    ctrl.reset(q0, v0)
    tau = ctrl.step(0.0, q0, v0)
    model = two_link.model
    data = model.createData()
    m = pin.crba(model, data, q0)
    m = np.triu(m) + np.triu(m, 1).T
    accel = 12 * -v0 + 36 * (PAPER_TARGET - q0)
    np.testing.assert_allclose(tau, m @ accel + pin.nonLinearEffects(model, data, q0, v0),
                               rtol=1e-12)
    np.testing.assert_allclose(ctrl.surface_values, 0.0, atol=1e-15)


def test_torque_depends_only_on_measurements(two_link, paper_controller):
    """Replaying a run's measurements into a fresh controller reproduces its torques exactly.

    No plant is anywhere near the fresh one: nothing but the measurements reaches the torque.
    """
    truth = ivsrc.ParameterSet.from_errors(0.1, payload=1.0)
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link, truth), paper_controller(two_link),
                         [0.0, 0.0], 0.5)
    fresh = paper_controller(two_link)
    fresh.reset(res.theta[0], res.v[0])
    replayed = [fresh.step(float(t), q, v).copy() for t, q, v in zip(res.t, res.theta, res.v,
                                                                      strict=True)]
    np.testing.assert_array_equal(np.array(replayed), res.tau)


def test_nominal_parameters_change_the_torque(two_link, paper_controller):
    """The controller believes its nominal set: +10 % masses give +10 % first torque."""
    a = paper_controller(two_link)
    b = paper_controller(two_link, nominal=ivsrc.ParameterSet(mass_scale=1.1))
    for c in (a, b):
        c.reset(np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(b.step(0.0, np.zeros(2), np.zeros(2)),
                               1.1 * a.step(0.0, np.zeros(2), np.zeros(2)), rtol=1e-12)


def test_prediction_needs_reset(two_link, paper_controller):
    """Asking for the prediction before reset() is a clear error."""
    with pytest.raises(ivsrc.ParameterError, match="reset"):
        paper_controller(two_link).prediction(np.zeros(3))


def test_surface_count_must_match_joints(two_link):
    """One surface per joint: three surfaces for two joints is refused."""
    with pytest.raises(ivsrc.ParameterError, match="one IntegralSlidingSurface per joint"):
        ivsrc.IVSRC(two_link, PAPER_TARGET, surfaces=ivsrc.surfaces_from_poles(6, 3))


@pytest.mark.parametrize("target", [[1.0], [1.0, float("nan")], [1.0, float("inf")]])
def test_bad_target_rejected(two_link, target):
    """The target must hold one finite angle per joint."""
    with pytest.raises(ivsrc.ParameterError, match="target must"):
        ivsrc.IVSRC(two_link, target, surfaces=ivsrc.surfaces_from_poles(6, 2))


def test_gain_lists_of_wrong_length_rejected(two_link):
    """Per-joint gains must have one value per joint (or one for all)."""
    with pytest.raises(ivsrc.ShapeError, match=r"kx1 must have shape \(2,\)"):
        ivsrc.IVSRC(two_link, PAPER_TARGET, surfaces=ivsrc.surfaces_from_poles(6, 2),
                    kx1=[1, 2, 3])


def test_reset_rejects_nan_state(two_link, paper_controller):
    """A NaN initial state is refused rather than producing NaN torques."""
    with pytest.raises(ivsrc.ParameterError, match="q0 must be finite"):
        paper_controller(two_link).reset(np.array([np.nan, 0.0]), np.zeros(2))


def limited_run(robot, ctrl, limit, duration, truth):
    """The sampled loop by hand, with the controller's integral states and surfaces recorded."""
    plant, actuator = ivsrc.PinocchioPlant(robot, truth), ivsrc.TorqueLimit(limit)
    q, v = np.zeros(2), np.zeros(2)
    ctrl.reset(q, v)
    rows = []
    for k in range(int(round(duration / ctrl.h)) + 1):
        command = ctrl.step(k * ctrl.h, q, v)
        tau = actuator.apply(k * ctrl.h, command)
        ctrl.applied(tau)
        rows.append((np.array([lp.x0 for lp in ctrl.loops]), ctrl.surface_values.copy(),
                     np.asarray(tau) != command, q.copy(), v.copy(), ctrl.observer.tau_prev.copy(),
                     np.array(tau, dtype=float)))
        q, v = plant.step(q, v, tau, ctrl.h)
    return [np.array(x) for x in zip(*rows, strict=True)]


CASE3 = ivsrc.ParameterSet.from_errors(mass_error=0.1, payload=1.0)


def test_observer_remembers_the_applied_torque_in_the_loop(two_link, paper_controller):
    """Every sample, tau(t-h) of the observer is the torque the actuator applied."""
    *_, memory, applied = limited_run(two_link, paper_controller(two_link), [12.0, 5.0], 0.3,
                                      CASE3)
    np.testing.assert_array_equal(memory, applied)


def test_integral_state_does_not_wind_up_while_limited(two_link, paper_controller):
    """On a limited joint, from its second limited sample on, s = 0: X0 follows the state."""
    ctrl = paper_controller(two_link)
    x0, s, limited, q, v, *_ = limited_run(two_link, ctrl, [12.0, 5.0], 0.5, CASE3)
    held = limited[:-1] & limited[1:]  # limited at k and at k + 1: re-seeded at k + 1
    assert held.sum() > 20
    rows, cols = np.nonzero(held)
    np.testing.assert_allclose(s[rows + 1, cols], 0.0, atol=1e-12)
    x1, x2 = np.array(PAPER_TARGET) - q, -v
    kp, ki = ctrl.surfaces[0].kp, ctrl.surfaces[0].ki
    bound = (np.abs(x2) + kp * np.abs(x1)) / ki
    assert np.all(np.abs(x0[rows + 1, cols]) <= bound[rows + 1, cols] + 1e-12)


def test_surface_is_zero_where_a_joint_leaves_saturation(two_link, paper_controller):
    """At the first unlimited sample after a limited one, s = 0 and a prediction segment starts."""
    ctrl = paper_controller(two_link)
    _, s, limited, *_ = limited_run(two_link, ctrl, [12.0, 5.0], 1.0, CASE3)
    for j in range(2):
        leave = np.flatnonzero(limited[:-1, j] & ~limited[1:, j]) + 1
        assert leave.size >= 1
        np.testing.assert_allclose(s[leave, j], 0.0, atol=1e-12)
        np.testing.assert_allclose(ctrl.segment_starts[j][1:], leave * ctrl.h)


def test_case3_under_limits_holds_the_segment_in_force(two_link, paper_controller):
    """Case 3 under (12, 5) N m, designed gains, 5 s: the issue's acceptance numbers.

    Within the limits, final error < 0.01 deg, and within 0.2 deg of the segment in force
    after the last saturation.
    """
    ctrl = paper_controller(two_link, kx1=[520, 620], kx2=[10, 10], delta=[0.05, 0.1])
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link, CASE3), ctrl, [0.0, 0.0], 5.0,
                         actuator=ivsrc.TorqueLimit([12.0, 5.0]))
    assert np.all(np.isfinite(res.theta)) and np.all(np.abs(res.tau) <= [12.0, 5.0])
    assert res.saturated.any() and np.all(res.prediction_segments >= 2)
    assert np.all(np.rad2deg(res.final_error) < 0.01)
    assert np.all(np.rad2deg(res.max_deviation_after_saturation) <= 0.2)


class _NaNAt(ivsrc.Sensor):
    """The exact state, but joint 2's angle (or velocity) is NaN at sample ``k``."""

    def __init__(self, k: int, what: str = "q", value: float = float("nan")) -> None:
        self.k, self.what, self.value, self.i = k, what, value, 0

    def reset(self) -> None:
        self.i = 0

    def measure(self, t, q, v):
        self.i += 1
        if self.i - 1 == self.k:
            q, v = q.copy(), v.copy()
            (q if self.what == "q" else v)[1] = self.value
        return q, v


@pytest.mark.parametrize("what, value", [("q", float("nan")), ("v", float("inf")),
                                         ("q", float("-inf"))])
def test_non_finite_sample_raises_naming_the_sample(two_link, paper_controller, what, value):
    """By default a NaN/inf measurement stops the run with a MeasurementError saying where."""
    with pytest.raises(ivsrc.MeasurementError, match=rf"t = 1 s must be finite, got {what}\[1\]"):
        ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link), [0, 0], 3.0,
                       sensor=_NaNAt(500, what, value))


def test_hold_policy_keeps_the_run_within_0_05_deg_of_the_clean_one(two_link, paper_controller):
    """on_bad_sample='hold': finite torques, one counted sample, within 0.05 deg of clean."""
    clean = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link), [0, 0], 3.0)
    ctrl = paper_controller(two_link, on_bad_sample="hold")
    held = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), ctrl, [0, 0], 3.0, sensor=_NaNAt(500))
    assert ctrl.bad_samples == 1 and np.isfinite(held.tau).all()
    assert np.rad2deg(np.abs(held.theta - clean.theta).max()) < 0.05


def test_a_refused_sample_leaves_the_state_untouched(two_link, paper_controller):
    """After a MeasurementError, good samples give the torques of a controller that never saw it.

    Nothing of the controller's state was written with the bad sample.
    """
    a, b = paper_controller(two_link), paper_controller(two_link)
    q, v = np.array([0.1, 0.2]), np.zeros(2)
    for c in (a, b):
        c.reset(q, v)
        c.step(0.0, q, v)
    with pytest.raises(ivsrc.MeasurementError):
        a.step(PAPER_H, np.array([0.1, np.nan]), v)
    for k in range(1, 5):
        np.testing.assert_array_equal(a.step(k * PAPER_H, q + 0.001 * k, v),
                                      b.step(k * PAPER_H, q + 0.001 * k, v))


def test_hold_without_a_good_sample_yet_raises(two_link, paper_controller):
    """A bad first sample has nothing to hold: MeasurementError, saying so."""
    c = paper_controller(two_link, on_bad_sample="hold")
    c.reset(np.zeros(2), np.zeros(2))
    with pytest.raises(ivsrc.MeasurementError, match="no good sample to hold yet"):
        c.step(0.0, np.array([np.nan, 0.0]), np.zeros(2))


def test_step_before_reset_raises(two_link, paper_controller):
    """step() on a controller never reset is a StateError (also a RuntimeError)."""
    with pytest.raises(ivsrc.StateError, match="must come after reset"):
        paper_controller(two_link).step(0.0, np.zeros(2), np.zeros(2))
    assert issubclass(ivsrc.StateError, RuntimeError)


def test_filtered_observer_path_is_guarded_too(two_link, paper_controller):
    """A NaN velocity does not reach the filtered observer's estimate: the run raises."""
    obs = ivsrc.FilteredTimeDelayObserver(two_link.model, PAPER_H, 20.0)
    with pytest.raises(ivsrc.MeasurementError):
        ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link, observer=obs),
                       [0, 0], 1.0, sensor=_NaNAt(100, "v"))
    assert np.isfinite(obs._v_est).all()


def test_bad_sample_policy_is_checked(two_link, paper_controller):
    """on_bad_sample must be 'raise' or 'hold'."""
    with pytest.raises(ivsrc.ParameterError, match="on_bad_sample must be 'raise' or 'hold'"):
        paper_controller(two_link, on_bad_sample="ignore")

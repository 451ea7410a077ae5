"""References: what the controller steers to, constant or time-varying."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc.constants import PAPER_H, PAPER_POLE, PAPER_TARGET
from ivsrc.control.jerk_limited import JerkLimitedReference
from ivsrc.control.reference import (
    MAX_COORDINATE,
    MAX_FREQUENCY,
    MAX_REFERENCE_TIME,
    MIN_SEGMENT_TIME,
    FunctionReference,
    QuinticReference,
    SineReference,
    SumReference,
)


class Ramp(ivsrc.Reference):
    """theta_d = start + rate t (a test reference with a constant velocity)."""

    def __init__(self, start, rate):
        self.start, self.rate = np.asarray(start, float), np.asarray(rate, float)
        self.n = self.start.size

    def at(self, t):
        return self.start + self.rate * t, self.rate.copy(), np.zeros(self.n)


def test_constant_reference_is_the_target_at_rest():
    """ConstantReference gives the target, zero velocity and zero acceleration at any time."""
    ref = ivsrc.ConstantReference(PAPER_TARGET)
    for t in (0.0, 1.7, 1e3):
        theta, dtheta, ddtheta = ref.at(t)
        np.testing.assert_array_equal(theta, PAPER_TARGET)
        assert not dtheta.any() and not ddtheta.any()


def test_constant_reference_arrays_are_read_only():
    """The arrays at() hands out every sample cannot be changed by a caller by mistake."""
    theta, _, _ = ivsrc.ConstantReference([0.1, 0.2]).at(0.0)
    with pytest.raises(ValueError, match="read-only"):
        theta[0] = 1.0


def test_default_sample_stacks_at():
    """Reference.sample calls at() once per time: rows of (theta_d, dtheta_d, ddtheta_d)."""
    ref = Ramp([0.0, 1.0], [0.5, -0.25])
    t = np.array([0.0, 0.5, 2.0])
    theta, dtheta, ddtheta = ref.sample(t)
    np.testing.assert_allclose(theta, [[0, 1], [0.25, 0.875], [1.0, 0.5]])
    np.testing.assert_allclose(dtheta, [[0.5, -0.25]] * 3)
    assert theta.shape == dtheta.shape == ddtheta.shape == (3, 2)


def test_reference_of_wrong_size_is_refused(two_link):
    """A reference of three joints on a two-joint robot names target and the sizes."""
    with pytest.raises(ivsrc.ParameterError, match="target must be one of 2 joints"):
        ivsrc.IVSRC(two_link, Ramp([0, 0, 0], [1, 1, 1]),
                    surfaces=ivsrc.surfaces_from_poles(6, 2))


def test_constant_reference_rejects_non_numbers():
    """Strings are not a target: the error names target."""
    with pytest.raises(ivsrc.ParameterError, match="target must be"):
        ivsrc.ConstantReference("far")


def test_reference_starting_at_the_arm_is_followed_exactly_as_predicted(two_link,
                                                                        paper_controller):
    """A ramp starting at the arm's state: s(0) = 0 and the prediction is the reference itself."""
    ref = Ramp([0.2, -0.1], [0.3, 0.2])
    ctrl = paper_controller(two_link, target=ref)
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), ctrl, [0.2, -0.1], 1.0, v0=[0.3, 0.2])
    np.testing.assert_allclose(res.theta_pred, ref.sample(res.t)[0], atol=1e-12)
    assert np.all(res.s0 <= 1e-12)
    assert np.all(np.rad2deg(res.max_deviation) < 0.02)


SINE = SineReference(np.deg2rad([20.0, 20.0]), 0.5)


def test_tracking_prediction_is_the_hand_solution_with_a_moving_start(two_link,
                                                                      paper_controller):
    """The tracking prediction equals the hand solution when e'(0) != 0.

    A sine from t = 0 with the arm at rest: e(0) = 0, e'(0) = A w, so for a double pole
    at -p, e*(t) = A w t exp(-p t) and q_s* = q_d - e*.
    """
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link, target=SINE),
                         [0.0, 0.0], 2.0)
    a, w, p = SINE.amplitude, SINE.omega, PAPER_POLE
    t = res.t[:, None]
    hand = a * np.sin(w * t) - a * w * t * np.exp(-p * t)
    np.testing.assert_allclose(res.theta_pred, hand, atol=1e-12)
    assert np.all(np.rad2deg(res.max_deviation) < 0.02)


REFERENCES = {
    "constant": ivsrc.ConstantReference([0.5, -0.3]),
    "quintic": QuinticReference([0.0, 0.8, 1.5], [[0, 0], [0.6, -0.4], [0.2, 0.3]]),
    "sine": SINE,
    "sum": SumReference((QuinticReference([0.0, 1.0], [[0, 0], [1.0, -0.5]]), SINE)),
    "function": FunctionReference(lambda t: (np.array([np.sin(t), t**2]),
                                             np.array([np.cos(t), 2 * t]),
                                             np.array([-np.sin(t), 2.0])), 2),
    "jerk-limited": JerkLimitedReference([[0, 0], [0.6, -0.4], [0.1, 0.2]], 2.0, 5.0, 50.0),
}


@pytest.mark.parametrize("name", list(REFERENCES))
def test_surface_starts_at_zero_for_every_reference_kind(two_link, paper_controller, name):
    """Whatever the reference, X0(0) makes s(0) = 0 and the prediction starts at the arm."""
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link),
                         paper_controller(two_link, target=REFERENCES[name]), [0.1, -0.1], 0.5)
    assert np.all(res.s0 <= 1e-12)
    np.testing.assert_allclose(res.theta_pred[0], [0.1, -0.1], atol=1e-12)


def test_command_carries_the_reference_acceleration():
    """At s = 0 the loop's command is ddq_d + Kp X2 + KI X1 (Eq. 32, errata 3)."""
    loop = ivsrc.JointLoop(ivsrc.IntegralSlidingSurface(12, 36), 1.0, 1.0, 1.0, PAPER_H)
    assert loop.command(0.3, -0.2, 4.5) == pytest.approx(4.5 + 12 * -0.2 + 36 * 0.3)


@pytest.mark.parametrize("times,points,match", [
    ([0.0, 0.0], [[0, 0], [1, 1]], "times must be at least two finite, strictly increasing"),
    ([0.0, 1.0, 0.5], [[0, 0], [1, 1], [2, 2]], "strictly increasing"),
    ([0.0], [[0, 0]], "at least two"),
    ([0.0, 1.0], [[0, 0], [1, 1], [2, 2]], r"waypoints must have shape \(2, 2\)"),
    ([0.0, 1.0], [[0, 0], [1, np.nan]], "waypoints must be finite"),
    ([-1.0, 1.0], [[0, 0], [1, 1]], "times >= 0"),
])
def test_waypoints_are_validated(times, points, match):
    """Bad times or waypoints name the argument and what is valid."""
    with pytest.raises(ivsrc.ParameterError, match=match):
        QuinticReference(times, points)


def test_callable_of_the_wrong_shape_is_refused_when_made():
    """A callable returning three values for two joints fails at construction, naming fn."""
    with pytest.raises(ivsrc.ShapeError, match=r"fn \(theta_d\) must have shape \(2,\)"):
        FunctionReference(lambda t: (np.zeros(3), np.zeros(3), np.zeros(3)), 2)


def test_a_jump_in_the_reference_is_refused():
    """A step in q_d is not a reference the loop can follow: the continuity check names it."""
    step = lambda t: (np.array([1.0 if t >= 0.5 else 0.0]), np.zeros(1), np.zeros(1))  # noqa
    with pytest.raises(ivsrc.ParameterError, match="jump of 1 in theta_d of joint 0"):
        FunctionReference(step, 1)


@settings(max_examples=20, deadline=None)
@given(points=st.lists(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3), min_size=2,
                       max_size=4),
       vmax=st.floats(0.5, 3.0), amax=st.floats(1.0, 10.0), jmax=st.floats(5.0, 100.0))
def test_jerk_limited_reference_respects_its_limits(points, vmax, amax, jmax):
    """Sampled every ms, the velocity and acceleration stay within the limits, ending at rest."""
    ref = JerkLimitedReference(points, vmax, amax, jmax)
    t = np.arange(0.0, ref.duration + 0.1, 1e-3)
    theta, dtheta, ddtheta = ref.sample(t)
    assert np.all(np.abs(dtheta) <= vmax * (1 + 1e-6))
    assert np.all(np.abs(ddtheta) <= amax * (1 + 1e-6))
    np.testing.assert_allclose(theta[-1], points[-1], atol=1e-9)
    assert np.allclose(dtheta[-1], 0.0)


def test_jerk_limited_waypoints_outside_the_range_are_refused(panda):
    """from_robot refuses a waypoint beyond a joint's URDF range, naming it and the range."""
    bad = panda.theta_ref.copy()
    bad[3] = 0.5  # panda_joint4 must stay below -0.0698 rad
    with pytest.raises(ivsrc.ParameterError, match="waypoint 1 at 0.5 rad on panda_joint4"):
        JerkLimitedReference.from_robot(panda, [panda.theta_ref, bad], 5.0, 50.0)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=1, max_size=4),
       st.floats(0.1, 5.0))
def test_references_with_equal_arguments_are_equal(target, time):
    """Two references made from the same arguments are equal and hash alike; others differ."""
    start = np.zeros(len(target))
    a = QuinticReference([0.0, time], [start, target])
    b = QuinticReference((0.0, time), [start.copy(), list(target)])
    assert a == b and hash(a) == hash(b)
    assert a != QuinticReference([0.0, time], [start, np.add(target, 0.5)])
    assert a != ivsrc.ConstantReference(target)


def test_a_reference_that_is_not_a_dataclass_is_equal_only_to_itself():
    """A user's plain Reference subclass keeps identity equality (its fields are unknown)."""
    ramp = Ramp([0.0], [1.0])
    assert ramp == ramp and ramp != Ramp([0.0], [1.0])


# Issue 28: every argument of every reference is checked and named.
P, SH, T = ivsrc.ParameterError, ivsrc.ShapeError, ivsrc.PartError
W2 = [[0.0, 0.0], [0.5, -0.5]]  # two waypoints of two joints
JL = JerkLimitedReference
BAD_REFERENCES = [
    # SineReference: amplitude, frequency, centre
    (lambda: SineReference("a", 1.0), P, "amplitude must be an array of real numbers"),
    (lambda: SineReference("0.1", 1.0), P, "amplitude must be an array of real numbers"),
    (lambda: SineReference([True, 0.1], 1.0), P, "amplitude must be .*not text, booleans"),
    (lambda: SineReference(None, 1.0), P, "amplitude must be .*or None"),
    (lambda: SineReference([0.1, np.nan], 1.0), P, "amplitude must be finite"),
    (lambda: SineReference([0.1, np.inf], 1.0), P, "amplitude must be finite"),
    (lambda: SineReference([2e6], 1.0), P, r"amplitude must be within \+-1e\+06"),
    (lambda: SineReference([], 1.0), P, "amplitude must be one amplitude per joint"),
    (lambda: SineReference([0.1], "1"), P, "frequency must be a real number"),
    (lambda: SineReference([0.1], True), P, "frequency must be a real number"),
    (lambda: SineReference([0.1], None), P, "frequency must be a real number"),
    (lambda: SineReference([0.1], np.nan), P, "frequency must be finite"),
    (lambda: SineReference([0.1], np.inf), P, "frequency must be finite"),
    (lambda: SineReference([0.1], 0.0), P, "frequency must be > 0"),
    (lambda: SineReference([0.1], -1.0), P, "frequency must be > 0"),
    (lambda: SineReference([0.1], 1e300), P, r"frequency must be <= 1e\+06"),
    (lambda: SineReference([0.1], 1.0, center="x"), P, "center must be .*not text"),
    (lambda: SineReference([0.1], 1.0, center=[False]), P, "center must be .*booleans"),
    (lambda: SineReference([0.1], 1.0, center=[0.0, 1.0]), SH, r"center must have shape \(1,\)"),
    (lambda: SineReference([0.1], 1.0, center=[np.nan]), P, "center must be finite"),
    (lambda: SineReference([0.1], 1.0, center=[-3e6]), P, r"center must be within \+-1e\+06"),
    # QuinticReference: times and waypoints
    (lambda: QuinticReference(["0", "1"], W2), P, "times must be an array of real numbers"),
    (lambda: QuinticReference([False, True], W2), P, "times must be .*booleans"),
    (lambda: QuinticReference(None, W2), P, "times must be .*or None"),
    (lambda: QuinticReference([0.0, np.nan], W2), P, "times must be at least two finite"),
    (lambda: QuinticReference([0.0, np.inf], W2), P, "times must be at least two finite"),
    (lambda: QuinticReference([0.0, 1e-300], W2), P, "times must be segments of at least 1e-06 s"),
    (lambda: QuinticReference([0.0, 9e-7], W2), P, "times must be segments of at least 1e-06 s"),
    (lambda: QuinticReference([1.0, 1.0 + 1e-9], W2), P, "times must be segments of at least"),
    (lambda: QuinticReference([0.0, 1e300], W2), P, r"times must be <= 1e\+06 \[s\]"),
    (lambda: QuinticReference([0.0, 1.0 + 1e6], W2), P, r"times must be <= 1e\+06 \[s\]"),
    (lambda: QuinticReference([0.0, 1.0], [["0", "0"], ["1", "1"]]), P,
     "waypoints must be an array of real numbers"),
    (lambda: QuinticReference([0.0, 1.0], [[True, 0.0], [0.0, 1.0]]), P,
     "waypoints must be .*booleans"),
    (lambda: QuinticReference([0.0, 1.0], [[0.0, None], [0.0, 1.0]]), P,
     "waypoints must be .*or None"),
    (lambda: QuinticReference([0.0, 1.0], [[0.0, 0.0], [1.0]]), P,
     "waypoints must be an array of real numbers"),
    (lambda: QuinticReference([0.0, 1.0], [[0.0, 0.0], [-1e300, 1e300]]), P,
     r"waypoints must be within \+-1e\+06"),
    (lambda: QuinticReference([0.0, 1.0], [0.0, 1.0]), SH, "waypoints must have shape"),
    # JerkLimitedReference: waypoints, limits, dwell, the motion's length
    (lambda: JL([["0"], ["1"]], 1, 1, 1), P, "waypoints must be an array of real"),
    (lambda: JL([[True], [False]], 1, 1, 1), P, "waypoints must be .*booleans"),
    (lambda: JL(None, 1, 1, 1), P, "waypoints must be .*or None"),
    (lambda: JL([[0.0]], 1, 1, 1), SH, r"waypoints must have shape \(2, 1\)"),
    (lambda: JL([[0.0], [np.inf]], 1, 1, 1), P, "waypoints must be finite"),
    (lambda: JL([[0.0], [2e6]], 1, 1, 1), P, r"waypoints must be within \+-1e\+06"),
    (lambda: JL(W2, "1", 1, 1), P, "max_velocity must be .*not text"),
    (lambda: JL(W2, True, 1, 1), P, "max_velocity must be .*booleans"),
    (lambda: JL(W2, None, 1, 1), P, "max_velocity must be .*or None"),
    (lambda: JL(W2, [1.0, True], 1, 1), P, "max_velocity must be .*booleans"),
    (lambda: JL(W2, np.nan, 1, 1), P, "max_velocity must be finite"),
    (lambda: JL(W2, np.inf, 1, 1), P, "max_velocity must be finite"),
    (lambda: JL(W2, 0.0, 1, 1), P, "max_velocity must be > 0"),
    (lambda: JL(W2, [1, 2, 3], 1, 1), SH, r"max_velocity must have shape \(2,\)"),
    (lambda: JL(W2, 1, True, 1), P, "max_acceleration must be .*booleans"),
    (lambda: JL(W2, 1, -1.0, 1), P, "max_acceleration must be > 0"),
    (lambda: JL(W2, 1, 1, "5"), P, "max_jerk must be .*not text"),
    (lambda: JL(W2, 1, 1, 1, dwell=True), P, "dwell must be a real number"),
    (lambda: JL(W2, 1, 1, 1, dwell="0"), P, "dwell must be a real number"),
    (lambda: JL(W2, 1, 1, 1, dwell=np.nan), P, "dwell must be finite"),
    (lambda: JL(W2, 1, 1, 1, dwell=-1.0), P, "dwell must be >= 0"),
    (lambda: JL(W2 + [[0.0, 0.0]], 1, 1, 1, dwell=1e308), P,
     r"dwell must be <= 1e\+06"),
    (lambda: JL([[0.0], [1e5]], 1e-2, 1.0, 1.0), P,
     r"waypoints must be at most 1e\+06 s long"),
    (lambda: JerkLimitedReference.from_robot("panda", W2, 1, 1), T, "robot must be an ivsrc.Robot"),
    # ConstantReference: target and n
    (lambda: ivsrc.ConstantReference([True, 0.0]), P, "target must be .*booleans"),
    (lambda: ivsrc.ConstantReference([0.1, None]), P, "target must be .*or None"),
    (lambda: ivsrc.ConstantReference([0.1], n=True), P, "n must be an integer >= 1"),
    (lambda: ivsrc.ConstantReference([0.1], n=1.5), P, "n must be an integer >= 1"),
    (lambda: ivsrc.ConstantReference([], n=0), P, "n must be an integer >= 1"),
]


@pytest.mark.parametrize("make, error, match", BAD_REFERENCES,
                         ids=[m for _, _, m in BAD_REFERENCES])
def test_bad_reference_arguments_are_refused_by_name(make, error, match):
    """Text, flags, None, NaN, inf, wrong lengths and values out of range name the argument."""
    with pytest.raises(error, match=match):
        make()


def test_from_robot_refuses_text_waypoints_by_name(panda):
    """from_robot checks the waypoints before comparing them with the URDF's range."""
    with pytest.raises(ivsrc.ParameterError, match="waypoints must be an array of real numbers"):
        JerkLimitedReference.from_robot(panda, "home", 5.0, 50.0)


def _quiet_samples(ref, t):
    """The reference at ``t``, any numpy warning raised as an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return ref.sample(np.asarray(t, dtype=float))


@settings(max_examples=200, deadline=None)
@example(start=0.0, segment=MIN_SEGMENT_TIME, ends=[0.0, 0.0, 1.0, 1.0], times=[1e303, -1e303])
@given(start=st.floats(0.0, MAX_REFERENCE_TIME / 2),
       segment=st.floats(MIN_SEGMENT_TIME, MAX_REFERENCE_TIME / 2),
       ends=st.lists(st.floats(-MAX_COORDINATE, MAX_COORDINATE), min_size=4, max_size=4),
       times=st.lists(st.floats(allow_nan=False), min_size=1, max_size=5))
def test_an_accepted_quintic_samples_finite_values_without_a_warning(start, segment, ends,
                                                                    times):
    """Any segment time and waypoints the reference accepts sample finite, at any time at all.

    Times far outside the motion (up to +-inf) hold its ends, with no overflow on the way.
    """
    end = start + segment
    assume(end - start >= MIN_SEGMENT_TIME)  # the segment as the sum rounded it
    ref = QuinticReference([start, end], [ends[:2], ends[2:]])
    t = [start, start + segment / 3, start + segment, *times]
    for arr in _quiet_samples(ref, t):
        assert np.all(np.isfinite(arr))


@settings(max_examples=200, deadline=None)
@given(amplitude=st.floats(-MAX_COORDINATE, MAX_COORDINATE),
       center=st.floats(-MAX_COORDINATE, MAX_COORDINATE),
       frequency=st.floats(0.0, MAX_FREQUENCY, exclude_min=True),
       t=st.floats(-MAX_REFERENCE_TIME, MAX_REFERENCE_TIME))
def test_an_accepted_sine_samples_finite_values_without_a_warning(amplitude, center, frequency,
                                                                  t):
    """Any amplitude, centre and frequency the sine accepts sample finite over its time span."""
    ref = SineReference([amplitude], frequency, center=[center])
    for arr in _quiet_samples(ref, [0.0, t]):
        assert np.all(np.isfinite(arr))


@settings(max_examples=40, deadline=None)
@given(limits=st.lists(st.floats(1e-3, 1e4), min_size=3, max_size=3),
       end=st.floats(-1e3, 1e3), dwell=st.floats(0.0, 10.0),
       t=st.floats(allow_nan=False))
def test_an_accepted_jerk_limited_reference_samples_finite_values_without_a_warning(
        limits, end, dwell, t):
    """Whatever limits and waypoints plan a motion, it samples finite, at any time at all."""
    try:
        ref = JerkLimitedReference([[0.0], [end], [0.0]], *limits, dwell=dwell)
    except ivsrc.ParameterError:
        assume(False)  # a motion ruckig cannot plan, or too long: refused, nothing to sample
    grid = np.linspace(0.0, ref.duration, 50)
    for arr in _quiet_samples(ref, [*grid, t]):
        assert np.all(np.isfinite(arr))


@pytest.mark.parametrize("make", [
    lambda: QuinticReference([0.0, MIN_SEGMENT_TIME], [[0.0], [MAX_COORDINATE]]),
    lambda: QuinticReference([0.0, MAX_REFERENCE_TIME], [[-MAX_COORDINATE], [MAX_COORDINATE]]),
    lambda: SineReference([MAX_COORDINATE], MAX_FREQUENCY, center=[-MAX_COORDINATE]),
    lambda: SineReference(np.array([0.1, 0.2]), np.float64(2.0), center=(0, 1)),
    lambda: ivsrc.ConstantReference(np.array([1, 2]), n=np.int64(2)),
])
def test_references_at_their_bounds_are_accepted(make):
    """The bounds are inclusive: a reference on them is made, and samples finite, quietly."""
    ref = make()
    for arr in _quiet_samples(ref, [0.0, 0.5 * MIN_SEGMENT_TIME, 1.0, MAX_REFERENCE_TIME]):
        assert np.all(np.isfinite(arr))

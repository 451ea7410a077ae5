"""The integral sliding surface: gains, s(0) = 0 and the predicted trajectory."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc import IntegralSlidingSurface as Surface

T = np.linspace(0.0, 3.0, 301)


@pytest.mark.parametrize("p,kp,ki", [(6, 12, 36), (8, 16, 64), (12, 24, 144)])
def test_double_pole_gives_paper_surfaces(p, kp, ki):
    """Surfaces 1-3 of Section 3.3 in Eq. (6)'s convention (docs/conventions.md, errata 1)."""
    s = Surface.from_double_pole(p)
    assert (s.kp, s.ki) == (kp, ki)
    np.testing.assert_allclose(s.poles, [-p, -p])


def test_two_real_poles():
    """Poles -2 and -9 give lambda^2 + 11 lambda + 18."""
    s = Surface.from_poles(-2, -9)
    assert (s.kp, s.ki) == (11, 18)


def test_complex_pair():
    """-4 + 3j (and its conjugate) gives lambda^2 + 8 lambda + 25."""
    s = Surface.from_poles(-4 + 3j)
    assert s.kp == pytest.approx(8) and s.ki == pytest.approx(25)


@pytest.mark.parametrize("kp,ki", [(-1, 4), (4, -1), (0, 4), (4, 0), (-3, -2)])
def test_non_hurwitz_coefficients_rejected(kp, ki):
    """Kp <= 0 or KI <= 0 is not Hurwitz and is refused."""
    with pytest.raises(ivsrc.NotHurwitzError, match="Hurwitz"):
        Surface(kp, ki)


@pytest.mark.parametrize("p1,p2", [(2, -3), (-1 + 1j, -1 + 1j), (1j, None), (0, -1)])
def test_right_half_plane_or_unpaired_poles_rejected(p1, p2):
    """Poles must be in the open left half-plane and complex ones conjugate."""
    with pytest.raises(ivsrc.ParameterError, match="p[12] must be"):
        Surface.from_poles(p1, p2)


@pytest.mark.parametrize("pole", [-6.0, 0.0, float("nan")])
def test_bad_pole_message(pole):
    """A non-positive double pole names the parameter and the unit."""
    with pytest.raises(ivsrc.ParameterError, match=r"pole must be .*\[1/s\]"):
        Surface.from_double_pole(pole)


@settings(max_examples=200)
@given(kp=st.floats(0.1, 500), ki=st.floats(0.1, 5e4), x1=st.floats(-10, 10),
       x2=st.floats(-100, 100))
def test_special_initial_integral_zeroes_surface(kp, ki, x1, x2):
    """With X0(0) of Eq. (7), s(0) = 0 for every state and Hurwitz surface."""
    s = Surface(kp, ki)
    assert abs(s.value(s.initial_integral(x1, x2), x1, x2)) <= 1e-12 * (1 + abs(x2) + kp * abs(x1))


def test_conventional_start_has_zero_integral():
    """zero_surface_start=False is the X0(0) = 0 variant (reaching phase)."""
    s = Surface(12, 36, zero_surface_start=False)
    assert s.initial_integral(1.0, 0.0) == 0.0
    assert s.value(0.0, 1.0, 0.0) == 12.0


def test_double_pole_response_hand_derived():
    """e'' + 2p e' + p^2 e = 0: e = (e0 + (de0 + p e0) t) exp(-p t)."""
    p, e0, de0 = 6.0, 1.3, -0.4
    e, de, dde = Surface.from_double_pole(p).error_response(T, e0, de0)
    b = de0 + p * e0
    np.testing.assert_allclose(e, (e0 + b * T) * np.exp(-p * T), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(de, (b - p * e0 - p * b * T) * np.exp(-p * T), atol=1e-12)
    np.testing.assert_allclose(dde, (-2 * p * b + p * p * e0 + p * p * b * T) * np.exp(-p * T),
                               atol=1e-10)


def test_distinct_poles_response_hand_derived():
    """Poles -2, -9 from e0 = 1, de0 = 0: e = (9 e^{-2t} - 2 e^{-9t}) / 7."""
    e, de, _ = Surface.from_poles(-2, -9).error_response(T, 1.0, 0.0)
    np.testing.assert_allclose(e, (9 * np.exp(-2 * T) - 2 * np.exp(-9 * T)) / 7, atol=1e-14)
    np.testing.assert_allclose(de, (-18 * np.exp(-2 * T) + 18 * np.exp(-9 * T)) / 7, atol=1e-13)


def test_complex_poles_response_hand_derived():
    """Poles -4 +- 3j from e0 = 1, de0 = 0: e = e^{-4t} (cos 3t + 4/3 sin 3t)."""
    e, de, _ = Surface.from_poles(-4 + 3j).error_response(T, 1.0, 0.0)
    np.testing.assert_allclose(e, np.exp(-4 * T) * (np.cos(3 * T) + 4 / 3 * np.sin(3 * T)),
                               atol=1e-14)
    np.testing.assert_allclose(de, -25 / 3 * np.exp(-4 * T) * np.sin(3 * T), atol=1e-13)


@settings(max_examples=100)
@given(p=st.floats(0.5, 50), split=st.floats(-1e-5, 1e-5), e0=st.floats(-3, 3),
       de0=st.floats(-10, 10))
def test_response_is_continuous_through_repeated_pole(p, split, e0, de0):
    """Nearly repeated (real or complex) poles give the double-pole answer: no blow-up."""
    near = Surface(2 * p, p * p * (1 + split))
    exact = Surface.from_double_pole(p)
    a = near.error_response(T, e0, de0)[0]
    b = exact.error_response(T, e0, de0)[0]
    np.testing.assert_allclose(a, b, atol=1e-4 * (abs(e0) + abs(de0) / p + 1e-12))


@settings(max_examples=60)
@given(kp=st.floats(0.5, 60), ki=st.floats(0.5, 900), e0=st.floats(-3, 3),
       de0=st.floats(-10, 10))
def test_response_solves_sliding_dynamics(kp, ki, e0, de0):
    """e, e', e'' satisfy Eq. (8) and the initial conditions, for any Hurwitz surface."""
    e, de, dde = Surface(kp, ki).error_response(T, e0, de0)
    scale = abs(e0) * (1 + kp + ki) + abs(de0) * (1 + kp) + 1e-12
    np.testing.assert_allclose(dde + kp * de + ki * e, 0.0, atol=1e-9 * scale * (1 + kp + ki))
    assert e[0] == pytest.approx(e0, abs=1e-12) and de[0] == pytest.approx(de0, abs=1e-12)


def test_derivatives_match_finite_differences():
    """The closed-form velocity is the time derivative of the position."""
    t = np.linspace(0, 2, 20001)
    e, de, dde = Surface.from_poles(-3, -7).error_response(t, 0.8, 0.3)
    np.testing.assert_allclose(np.gradient(e, t)[1:-1], de[1:-1], atol=1e-6)
    np.testing.assert_allclose(np.gradient(de, t)[1:-1], dde[1:-1], atol=1e-5)


def test_response_of_fast_poles_is_finite():
    """Poles of -1000 and -2000 over seconds do not overflow to NaN."""
    e, de, dde = Surface.from_poles(-1000, -2000).error_response(T, 1.0, 0.0)
    assert np.all(np.isfinite(e)) and np.all(np.isfinite(de)) and np.all(np.isfinite(dde))


def test_predicted_trajectory_goes_from_q0_to_target():
    """q_s*(0) = q0, q_s* -> qd, and q_s* = qd - e per joint."""
    surfaces = [Surface.from_double_pole(6), Surface.from_poles(-4 + 3j)]
    q0, qd = np.array([0.0, 0.5]), np.array([1.5, -1.0])
    pred = ivsrc.predict_trajectory(surfaces, q0, qd, np.linspace(0, 10, 11))
    np.testing.assert_allclose(pred.theta[0], q0)
    np.testing.assert_allclose(pred.theta[-1], qd, atol=1e-12)
    e = surfaces[1].error_response(pred.t, qd[1] - q0[1], 0.0)[0]
    np.testing.assert_allclose(pred.theta[:, 1], qd[1] - e)


def test_double_pole_prediction_has_no_overshoot():
    """A double pole from rest never passes the target (critically damped)."""
    pred = ivsrc.predict_trajectory([Surface.from_double_pole(6)], [0.0], [1.0], T)
    assert np.all(pred.theta <= 1.0)


def test_prediction_rejects_wrong_length():
    """q0 of the wrong length is a ShapeError naming q0."""
    with pytest.raises(ivsrc.ShapeError, match="theta0 must have shape"):
        ivsrc.predict_trajectory([Surface(12, 36)], [0.0, 1.0], [1.0], T)


def test_prediction_rejects_negative_times():
    """Times before the start are refused."""
    with pytest.raises(ivsrc.ParameterError, match="t must be"):
        ivsrc.predict_trajectory([Surface(12, 36)], [0.0], [1.0], [-1.0, 0.0])


def test_a_surface_subclass_is_refused_not_silently_reduced(two_link):
    """A subclass overriding the surface would be ignored by the kernel: it is refused."""

    class Scaled(ivsrc.IntegralSlidingSurface):
        def value(self, x0, x1, x2):
            return 2.0 * super().value(x0, x1, x2)

    with pytest.raises(ivsrc.PartError, match="subclasses are not supported"):
        ivsrc.IVSRC(two_link, [0.0, 0.0], surfaces=Scaled(12.0, 36.0))


def test_the_loop_keeps_the_surface_objects_it_was_given(two_link):
    """controller.surfaces are the objects passed in, not rebuilt copies."""
    s1, s2 = ivsrc.IntegralSlidingSurface(12, 36), ivsrc.IntegralSlidingSurface(16, 64, False)
    ctrl = ivsrc.IVSRC(two_link, [0.0, 0.0], surfaces=[s1, s2])
    assert ctrl.surfaces[0] is s1 and ctrl.surfaces[1] is s2


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([(2.0, 3.0), (6.0, 6.0)]), st.floats(-1.0, 1.0),
                          st.sampled_from([3, 40]), st.sampled_from([1.0, 2.0])),
                min_size=2, max_size=6))
def test_kept_basis_never_answers_a_different_question(calls):
    """Error responses are the same numbers whether the last basis is reused or recomputed.

    Calls with other poles, other times or the same ones interleave; each answer equals a
    fresh computation (the basis kept from the previous call is only reused for that call's
    exact times and poles).
    """
    from ivsrc.control import surface as surface_module

    for (p1, p2), e0, size, end in calls:
        kp, ki = np.array([p1 + p2]), np.array([p1 * p2])
        t = np.linspace(0.0, end, size)
        kept = surface_module.error_responses(t, kp, ki, np.array([e0]), np.array([0.3]))
        surface_module._LAST_BASIS.clear()
        fresh = surface_module.error_responses(t, kp, ki, np.array([e0]), np.array([0.3]))
        for a, b in zip(kept, fresh, strict=True):
            np.testing.assert_array_equal(a, b)

"""Theorems 1 and 2, the tight bound and the sampled-loop limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc import IntegralSlidingSurface as Surface
from ivsrc.analysis.theorems import (
    k_for_kappa,
    optimal_kappa,
    theorem1,
    theorem2,
    tight_bounds,
)
from ivsrc.constants import PAPER_DELTA, PAPER_KAPPA, PAPER_KX1, PAPER_KX2

SURFACE_1 = Surface.from_double_pole(6.0)


def expm_2x2(a: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``expm(a t)`` for each t, shape (len(t), 2, 2): the closed form of a 2x2 exponential.

    With ``s = tr(a)/2`` and ``q = sqrt(s^2 - det a)`` (complex when the eigenvalues are),
    ``expm(a t) = exp(s t) (cosh(q t) I + sinh(q t)/q (a - s I))``, ``sinh(q t)/q = t`` at q = 0.
    """
    t = np.asarray(t, dtype=float)
    s = 0.5 * float(np.trace(a))
    q = np.sqrt(complex(s * s - float(np.linalg.det(a))))
    ch = np.cosh(q * t).real
    sh = t if q == 0 else (np.sinh(q * t) / q).real
    eye = np.eye(2)
    return np.exp(s * t)[:, None, None] * (ch[:, None, None] * eye
                                           + sh[:, None, None] * (a - s * eye))


def expm_norms(surface: Surface, t: np.ndarray) -> np.ndarray:
    """``||expm(Lambda t)||`` (spectral norm) for each t, by the closed form and numpy's SVD."""
    return np.linalg.norm(expm_2x2(surface.lambda_matrix, t), 2, axis=(1, 2))


@pytest.mark.parametrize("seed", range(4))
def test_closed_form_expm_2x2_matches_scipy(seed):
    """expm_2x2 equals scipy's expm on random 2x2 matrices and on a repeated eigenvalue."""
    rng = np.random.default_rng(seed)
    mats = [rng.uniform(-5.0, 5.0, (2, 2)) for _ in range(5)] + [SURFACE_1.lambda_matrix]
    t = np.concatenate([[0.0], rng.uniform(0.0, 2.0, 20)])
    for a in mats:
        want = np.array([scipy.linalg.expm(a * x) for x in t])
        scale = np.abs(want).max(axis=(1, 2))[:, None, None]
        assert np.all(np.abs(expm_2x2(a, t) - want) <= 1e-11 * scale)


def test_k_at_paper_kappa_exceeds_papers_four():
    """At kappa = 2.715 the smallest K for the double pole at -6 is about 4.18, not 4."""
    k = k_for_kappa(SURFACE_1, PAPER_KAPPA)
    assert k == pytest.approx(4.18, abs=0.005)
    assert k / PAPER_KAPPA == pytest.approx(1.54, abs=0.005)


def test_k_is_attained_not_just_an_upper_bound():
    """K(kappa) is the supremum: some t reaches it to within 1e-6 (closed-form expm)."""
    k = k_for_kappa(SURFACE_1, PAPER_KAPPA)
    t = np.linspace(0.0, 2.0, 20001)
    assert np.max(expm_norms(SURFACE_1, t[::10]) * np.exp(PAPER_KAPPA * t[::10])) > k * (1 - 1e-6)


@settings(max_examples=25, deadline=None)
@given(p1=st.floats(0.5, 20), ratio=st.floats(1.0, 5.0), imag=st.floats(0.0, 8.0),
       frac=st.floats(0.05, 0.95))
def test_k_bounds_matrix_exponential_on_fine_grid(p1, ratio, imag, frac):
    """For any Hurwitz surface and kappa, ||expm(Lambda t)|| <= K exp(-kappa t) on a fine grid."""
    surface = (Surface.from_poles(complex(-p1, imag)) if imag > 0
               else Surface.from_poles(-p1, -p1 * ratio))
    alpha = -max(p.real for p in surface.poles)
    kappa = frac * alpha
    k = k_for_kappa(surface, kappa)
    t = np.linspace(0.0, 12.0 / alpha, 1500)
    bound = k * np.exp(-kappa * t)
    assert np.all(expm_norms(surface, t) <= bound * (1 + 1e-9) + 1e-300)


def test_optimal_kappa_minimises_k_over_kappa():
    """The reported kappa beats every kappa of a grid on K/kappa."""
    kappa, k = optimal_kappa(SURFACE_1)
    grid = np.linspace(0.3, 5.7, 28)
    assert k / kappa <= min(k_for_kappa(SURFACE_1, g) / g for g in grid) + 1e-9


def test_theorem1_constants_of_surface_1():
    """eps2/gamma = 1 + Z K/kappa with Z = ||[12, 36]||; eps1/gamma = K/kappa."""
    t1 = theorem1(SURFACE_1, PAPER_KAPPA)
    z = math.hypot(12, 36)
    assert t1.eps1_over_gamma == pytest.approx(t1.K / PAPER_KAPPA)
    assert t1.eps2_over_gamma == pytest.approx(1 + z * t1.K / PAPER_KAPPA)
    assert t1.gamma_for(math.radians(0.2)) == pytest.approx(math.radians(0.2) * PAPER_KAPPA / t1.K)


@pytest.mark.parametrize("kappa", [0.0, -1.0, 6.0, 7.5])
def test_kappa_outside_decay_range_rejected(kappa):
    """kappa must lie in (0, 6) for the double pole at -6."""
    with pytest.raises(ivsrc.ParameterError, match="kappa must be"):
        k_for_kappa(SURFACE_1, kappa)


@pytest.mark.parametrize("p", [1.0, 6.0, 8.0, 12.0, 40.0])
def test_tight_bound_double_pole_closed_form(p):
    """Double pole at -p: position factor 2/(e p), velocity factor 2 + 2/e^2 (derived by hand)."""
    pos, vel = tight_bounds(Surface.from_double_pole(p))
    assert pos == pytest.approx(2 / (math.e * p), rel=1e-12)
    assert vel == pytest.approx(2 + 2 / math.e**2, rel=1e-12)


def numerical_l1(surface: Surface) -> tuple[float, float]:
    """L1 norms of the impulse responses s -> position / velocity error, by quadrature."""
    alpha = -max(p.real for p in surface.poles)
    t = np.linspace(0.0, 40.0 / alpha, 400001)
    # Impulse in s: z(0+) = 0, z'(0+) = 1; position error z', velocity error z''.
    tt = t[::100]
    cols = expm_2x2(surface.lambda_matrix, tt)[:, :, 1]
    pos = np.trapezoid(np.abs(cols[:, 1]), tt)
    acc = -surface.ki * cols[:, 0] - surface.kp * cols[:, 1]
    return float(pos), float(1.0 + np.trapezoid(np.abs(acc), tt))


@pytest.mark.parametrize("surface", [Surface.from_double_pole(6.0), Surface.from_poles(-2, -9),
                                     Surface.from_poles(-4 + 3j), Surface.from_poles(-1 + 5j)],
                         ids=["double", "distinct", "complex", "lightly-damped"])
def test_tight_bound_matches_numerical_integration(surface):
    """Closed-form tight factors equal the numerically integrated L1 norms."""
    pos, vel = tight_bounds(surface)
    npos, nvel = numerical_l1(surface)
    assert pos == pytest.approx(npos, rel=2e-3)
    assert vel == pytest.approx(nvel, rel=2e-3)


@settings(max_examples=20, deadline=None)
@given(p1=st.floats(0.5, 30), ratio=st.floats(1.0, 6.0), imag=st.floats(0.0, 10.0))
def test_tight_bound_never_above_papers(p1, ratio, imag):
    """The exact worst case is never above Theorem 1's K/kappa (at the optimal kappa)."""
    surface = (Surface.from_poles(complex(-p1, imag)) if imag > 0
               else Surface.from_poles(-p1, -p1 * ratio))
    t1 = theorem1(surface)
    assert t1.tight_eps1_over_gamma <= t1.eps1_over_gamma * (1 + 1e-9)
    assert t1.tight_eps2_over_gamma <= t1.eps2_over_gamma * (1 + 1e-9)


def test_theorem2_paper_numbers():
    """(kx1, kx2, delta, N) = (20, 10, 0.05, 5): alpha1 0.15, beta1 0.0125, eta 0.0371."""
    t2 = theorem2(PAPER_KX1, PAPER_KX2, PAPER_DELTA, 5)
    assert t2.alpha1 == pytest.approx(0.15)
    assert t2.beta1 == pytest.approx(0.0125)
    assert round(t2.eta, 4) == 0.0371
    assert t2.condition_39


def test_theorem2_eta_is_where_lyapunov_derivative_vanishes():
    """At |s| = eta the bound N - kx1 |s| - kx2 |s|/(|s| + delta) on dV/dt/|s| is zero."""
    kx1, kx2, delta, n = PAPER_KX1, PAPER_KX2, PAPER_DELTA, 5.0
    eta = theorem2(kx1, kx2, delta, n).eta
    assert n - kx1 * eta - kx2 * eta / (eta + delta) == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=100)
@given(kx1=st.floats(0.1, 1e4), factor=st.floats(1.01, 10), kx2=st.floats(0.01, 1e3),
       delta=st.floats(1e-4, 10), n=st.floats(1e-3, 1e4))
def test_eta_decreases_with_kx1(kx1, factor, kx2, delta, n):
    """A larger kx1 never enlarges the ultimate bound eta."""
    assert theorem2(kx1 * factor, kx2, delta, n).eta <= theorem2(kx1, kx2, delta, n).eta * (
        1 + 1e-12)


def test_condition_39_can_fail():
    """kx2 < N - kx1 delta violates (39)."""
    assert not theorem2(20, 1, 0.05, 5).condition_39


@settings(max_examples=60, deadline=None)
@given(st.floats(1e-300, 1e-145), st.floats(0.001, 100.0), st.floats(0.01, 1.0),
       st.floats(0.0, 50.0))
def test_eta_stays_right_where_alpha1_squared_overflows(kx1, kx2, delta, n):
    """For a kx1 so small that alpha1^2 overflows, eta is the root of Eq. (40) all the same.

    Where kx2 > N it tends to delta N / (kx2 - N) (finite, the limit as kx1 -> 0);
    where kx2 < N it is at least (N - kx2) / kx1 (inf when that overflows), never 0.
    """
    eta = theorem2(kx1, kx2, delta, n).eta
    if kx2 > n * (1 + 1e-9):
        assert eta == pytest.approx(delta * n / (kx2 - n), rel=1e-9, abs=1e-300)
    elif kx2 < n * (1 - 1e-9):
        assert eta >= min((n - kx2) / kx1 * (1 - 1e-9), math.inf)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.1, 1e4), st.floats(1e-4, 10.0), st.floats(1e-3, 1e4))
def test_eta_without_a_continuous_term_is_n_over_kx1(kx1, delta, n):
    """kx2 = 0 (a linear switching term only): eta = N / kx1, where kx1 |s| meets N."""
    assert theorem2(kx1, 0.0, delta, n).eta == pytest.approx(n / kx1, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.01, 1e3), st.floats(1e-4, 10.0), st.floats(1e-3, 1e3))
def test_eta_without_a_linear_term_is_finite_only_above_the_disturbance(kx2, delta, n):
    """kx1 = 0: eta = delta N / (kx2 - N) where kx2 > N; no bound (inf) where kx2 <= N."""
    eta = theorem2(0.0, kx2, delta, n).eta
    if kx2 > n:
        assert eta == pytest.approx(delta * n / (kx2 - n), rel=1e-9)
        assert n - kx2 * eta / (eta + delta) == pytest.approx(0.0, abs=1e-9 * n)
    else:
        assert eta == math.inf


def test_no_switching_bounds_nothing_against_a_disturbance():
    """kx1 = kx2 = 0: eta is inf for any N > 0 (and 0 when there is no disturbance)."""
    assert theorem2(0.0, 0.0, PAPER_DELTA, 1e-6).eta == math.inf
    assert theorem2(0.0, 0.0, PAPER_DELTA, 0.0).eta == 0.0

"""``ivsrc.analysis.sampled_loop``: the sampled loop's polynomial, boundary, limit cycle and eta."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc.analysis.checks import sampled_loop_check
from ivsrc.analysis.sampled_loop import (
    boundary,
    boundary_over,
    flip_amplitude,
    loop_matrix,
    sampled_eta,
)
from ivsrc.analysis.theorems import theorem2
from ivsrc.constants import PAPER_DELTA, PAPER_H, PAPER_KX1, PAPER_KX2
from ivsrc.errors import DivergedError

#: The grid of the issue: rho in [0.05, 1.9], h in [0.5, 10] ms, double poles in [4, 16] 1/s.
GRID = list(itertools.product(np.linspace(0.05, 1.9, 10), (5e-4, 1e-3, 2e-3, 5e-3, 1e-2),
                              (4.0, 7.0, 10.0, 13.0, 16.0)))


def issue_polynomial(rho, h, kp, ki, ks):
    """The characteristic polynomial as derived by hand (docs/sampled_loop.md), highest first."""
    z1, zp, z = np.poly1d([1, -1]), np.poly1d([1, 1]), np.poly1d([1, 0])
    return (np.poly1d([1, -(1 - rho)]) * z1 ** 3 + rho * z * (
        (kp + ks) * h * z1 ** 2 + (ki + ks * kp) * h * h / 2 * (z * z - 1)
        + ks * ki * h ** 3 / 4 * zp ** 2)).coeffs


def growth(rho, h, kp, ki, ks, steps, delay=0):
    """Simulate the one-joint loop sample by sample: log of late over early max |s| per point.

    Written from the controller's equations (trapezoidal X0, time-delay estimate on the
    measured acceleration, zero-order-hold double integrator), independent of loop_matrix.
    Homogeneous, so the state is rescaled whenever it grows large; > 0 means unstable.
    """
    m = len(rho)
    theta, v = np.full(m, 1e-3), np.zeros(m)
    e_prev, v_prev, w_prev = -theta, v.copy(), np.zeros(m)
    x0 = -(0.0 + kp * -theta) / ki  # s(0) = 0 (Eq. 7)
    queue = [np.zeros(m) for _ in range(delay)]
    log_scale, early, late = np.zeros(m), np.full(m, -np.inf), np.full(m, -np.inf)
    for k in range(steps):
        e, x2 = -theta, -v
        x0 = x0 + h / 2 * (e_prev + e)
        e_prev = e
        s = x2 + kp * e + ki * x0
        u = kp * x2 + ki * e + ks * s
        w = w_prev + rho * (u - (v - v_prev) / h)
        v_prev, w_prev = v, w
        queue.append(w)
        applied = queue.pop(0)
        theta, v = theta + h * v + h * h / 2 * applied, v + h * applied
        level = np.log(np.abs(s) + 1e-300) + log_scale
        if steps // 3 <= k < steps // 2:
            early = np.maximum(early, level)
        elif k >= steps - steps // 6:
            late = np.maximum(late, level)
        if k % 50 == 0:  # keep the numbers finite: the loop is linear
            c = np.maximum(np.abs(theta) + np.abs(v) + np.abs(x0) + np.abs(w), 1e-300)
            theta, v, x0, e_prev, v_prev, w_prev = (x / c for x in (theta, v, x0, e_prev,
                                                                    v_prev, w_prev))
            queue = [x / c for x in queue]
            log_scale += np.log(c)
    return late - early


@settings(max_examples=60, deadline=None)
@given(st.floats(0.05, 1.95), st.floats(1e-4, 2e-2), st.floats(1.0, 60.0),
       st.floats(1.0, 900.0), st.floats(0.0, 2000.0))
def test_loop_matrix_has_the_derived_polynomial(rho, h, kp, ki, ks):
    """The loop matrix's characteristic polynomial is the hand-derived one, for all parameters."""
    got = np.poly(loop_matrix(rho, kp, ki, ks, h))
    want = issue_polynomial(rho, h, kp, ki, ks)
    assert np.allclose(got, want, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("rho", [0.5, 1.0, 1.11, 1.5, 1.9])
def test_flip_boundary_has_kp_in_it(rho):
    """At moderate rho the loop flips at h (Kp + ks) = 4/rho - 2, Kp included."""
    b = boundary(rho, PAPER_H, 24.0, 144.0)
    assert b.kind == "flip" and b.frequency == pytest.approx(0.5 / PAPER_H)
    assert b.ks_max == pytest.approx((4 / rho - 2) / PAPER_H - 24.0, rel=1e-8)


def test_small_rho_loses_stability_to_a_complex_pair_first():
    """rho = 0.05, h = 5 ms, pole 12: a complex pair, far below the flip slope."""
    b = boundary(0.05, 0.005, 24.0, 144.0)
    assert b.kind == "complex" and 0 < b.ks_max < 0.01 * b.flip_ks


@pytest.mark.slow
def test_boundary_agrees_with_simulation_on_the_grid():
    """250 grid points: simulated stable at 0.97x and 0.99x of ks_max, unstable at 1.01x, 1.03x.

    So the simulated boundary lies within 1 % of the predicted one at every point; where no
    slope is stable, the loop is unstable already at h ks = 1e-3.
    """
    bounds = [boundary(r, h, 2 * p, p * p) for r, h, p in GRID]
    rows = [(r, h, p, b.ks_max * f, f) for (r, h, p), b in zip(GRID, bounds, strict=True)
            for f in (0.97, 0.99, 1.01, 1.03) if b.ks_max > 0]
    none = [(r, h, p, 1e-3 / h, 2.0) for (r, h, p), b in zip(GRID, bounds, strict=True)
            if b.ks_max == 0]
    rows += none
    r, h, p, ks, frac = (np.array(x) for x in zip(*rows, strict=True))
    grown = growth(r, h, 2 * p, p * p, ks, 24000)
    wrong = [(row, g) for row, g in zip(rows, grown, strict=True)
             if (g > 0) != (row[4] > 1.0)]
    assert len(GRID) == 250 and len(rows) >= 900
    assert not wrong, wrong[:5]


def test_a_one_sample_delay_is_modelled():
    """With a one-sample delay, rho = 0.8: the simulated boundary is the predicted one."""
    b = boundary(0.8, 0.001, 12.0, 36.0, delay=1)
    ks = np.array([0.97, 1.03]) * b.ks_max
    grown = growth(np.full(2, 0.8), 0.001, 12.0, 36.0, ks, 24000, delay=1)
    assert grown[0] < 0 < grown[1]


def test_the_issue_example_oscillates_in_the_real_loop(two_link):
    """The issue's example (h = 10 ms, pole 12, rho = 1.11, slope 144.3) oscillates as predicted.

    The check says unstable, and IVSRC on two_link settles into the period-2 cycle of s.
    """
    kx1, kx2, delta, h = 44.3, 10.0, 0.1, 0.01
    surfaces = ivsrc.surfaces_from_poles(12.0, 2)
    check = sampled_loop_check(surfaces, kx1, kx2, delta, h, rho=1.11)
    assert not check.ok and check.kind == ["flip", "flip"]
    assert h * (kx1 + kx2 / delta) < 0.9 * (4 / 1.11 - 2) + 1e-9  # the old check passed it
    ctrl = ivsrc.IVSRC(two_link, [0.3, -0.2], surfaces=surfaces, kx1=kx1, kx2=kx2,
                       delta=delta, h=h, nominal=ivsrc.ParameterSet(mass_scale=1.11))
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), ctrl, [0.0, 0.0], 4.0)
    tail = res.s[-100:]
    assert np.all(np.sign(tail[1:]) == -np.sign(tail[:-1]))  # period 2
    predicted = flip_amplitude(kx1, kx2, delta, 1.11, h, 24.0)
    assert check.limit_cycle == [pytest.approx(predicted)] * 2
    assert np.abs(tail).max(axis=0) == pytest.approx([predicted] * 2, rel=0.05)


@pytest.mark.parametrize("frac,stable", [(0.97, True), (1.03, False)])
def test_real_controller_flips_where_predicted(two_link, frac, stable):
    """IVSRC on two_link with J_N = 1.11 J, h = 10 ms, pole 12: stable just under ks_max only."""
    ks = frac * boundary(1.11, 0.01, 24.0, 144.0).ks_max
    ctrl = ivsrc.IVSRC(two_link, [0.3, -0.2], surfaces=ivsrc.surfaces_from_poles(12.0, 2),
                       kx1=ks - 1e-3, kx2=1e-3, delta=1.0, h=0.01,
                       nominal=ivsrc.ParameterSet(mass_scale=1.11))
    try:
        res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), ctrl, [0.0, 0.0], 2.0)
        late = float(np.max(np.abs(res.s[-50:])))
    except DivergedError:
        late = math.inf
    assert (late < 1e-3) if stable else (late > 1.0)


def test_delay_with_an_overestimated_inertia_is_unstable_at_every_slope(two_link):
    """One sample of delay and rho = 1.11: no slope is stable, and the real loop diverges."""
    assert boundary(1.11, 0.001, 12.0, 36.0, delay=1).kind == "none"
    ctrl = ivsrc.IVSRC(two_link, [0.3, -0.2], surfaces=ivsrc.surfaces_from_poles(6.0, 2),
                       nominal=ivsrc.ParameterSet(mass_scale=1.11))
    with pytest.raises(DivergedError):
        ivsrc.simulate(ivsrc.PinocchioPlant(two_link), ctrl, [0.0, 0.0], 1.0,
                       sensor=ivsrc.JointSensor(two_link, delay_samples=1))


def test_boundary_over_a_range_takes_its_worst_ratio():
    """Over [0.05, 1.9] the smallest boundary is below both ends' (complex pairs at small rho)."""
    b = boundary_over(0.05, 1.9, 0.005, 24.0, 144.0)
    ends = [boundary(r, 0.005, 24.0, 144.0).ks_max for r in (0.05, 1.9)]
    assert b.ks_max <= min(ends) + 1e-9


def test_monotone_map_keeps_the_papers_eta():
    """h ks <= 1: the sampled eta is Theorem 2's (Eq. 40)."""
    got = sampled_eta(PAPER_KX1, PAPER_KX2, PAPER_DELTA, 21.0, 0.001)
    assert got.monotone and got.eta == theorem2(PAPER_KX1, PAPER_KX2, PAPER_DELTA, 21.0).eta


@settings(max_examples=80, deadline=None)
@given(st.floats(1.0, 400.0), st.floats(0.5, 50.0), st.floats(0.01, 0.5),
       st.one_of(st.just(0.0), st.floats(1e-200, 300.0)),
       st.floats(1e-3, 1e-2), st.integers(0, 2 ** 31))
def test_sampled_eta_is_invariant_and_smallest(kx1, kx2, delta, n, h, seed):
    """From s = 0 with any |n1| <= N, |s| never leaves eta; a 1 % smaller eta is not invariant."""
    got = sampled_eta(kx1, kx2, delta, n, h)
    if not got.exists:
        return
    rng = np.random.default_rng(seed)
    s = np.zeros(64)
    for _ in range(400):
        f = kx1 * s + kx2 * s / (np.abs(s) + delta)
        push = np.where(rng.random(64) < 0.5, np.sign(s - h * f), rng.uniform(-1, 1, 64))
        s = s - h * f + h * n * np.clip(push, -1, 1)
        assert np.all(np.abs(s) <= got.eta * (1 + 1e-9) + 1e-15)
    smaller = 0.99 * got.eta
    grid = np.linspace(0.0, smaller, 20001)
    fold = np.max(np.abs(grid - h * (kx1 * grid + kx2 * grid / (grid + delta))))
    assert got.eta == 0 or fold + h * n > smaller


def test_a_folding_map_needs_a_larger_eta():
    """h ks = 1.44 (gains a design reaches): the map folds and eta exceeds Eq. 40's."""
    got = sampled_eta(520.0, PAPER_KX2, PAPER_DELTA, 54.0, PAPER_H)
    assert not got.monotone and got.eta > 1.2 * got.continuous_eta


def test_eta_far_above_eq40_is_found():
    """kx2 h = 2000: the invariant interval lies 1e9 times above Eq. 40's eta, and is found."""
    got = sampled_eta(20.0, 2e5, PAPER_DELTA, 10.0, 0.01)
    assert got.exists and 1900 < got.eta < 2000
    s = 0.0
    for _ in range(2000):  # the worst push, always outward
        g = s - 0.01 * (20.0 * s + 2e5 * s / (abs(s) + PAPER_DELTA))
        s = g + 0.01 * 10.0 * (1 if g >= 0 else -1)
        assert abs(s) <= got.eta * (1 + 1e-12)


def test_a_tiny_disturbance_still_needs_the_fold():
    """h ks = 2.2 (s = 0 repels): any N > 0 ends on the fold, about 0.0056, however small."""
    a, b = (sampled_eta(PAPER_KX1, PAPER_KX2, PAPER_DELTA, n, 0.01) for n in (1e-249, 1e-300))
    assert a.eta == pytest.approx(b.eta, rel=1e-9) and a.eta > 5e-3


def test_a_slow_surface_is_not_flagged_by_rounding():
    """A pole of 1e-6 1/s (three roots at z = 1): the boundary is the flip's, not a rounding."""
    b = boundary(1.0, PAPER_H, 2e-6, 1e-12)
    assert b.kind == "flip" and b.slope_h_max == pytest.approx(2.0, rel=1e-6)


def test_rho_as_a_zero_dimensional_array():
    """rho = np.array(1.0) is a ratio like 1.0."""
    surf = ivsrc.surfaces_from_poles(6.0, 1)
    assert sampled_loop_check(surf, PAPER_KX1, PAPER_KX2, PAPER_DELTA, PAPER_H,
                              rho=np.array(1.0)).ok


def test_unmodelled_damping_on_a_light_joint_is_warned_of():
    """z1 blind to its URDF friction: h b / J = 2.63 on the wrist, warned of.

    With the friction in the nominal model (the default) the estimate is left no
    damping: no warning, a lag of 0.
    """
    from ivsrc.analysis.preflight import DAMPING_LAG, sampled_loop_report

    base = ivsrc.Scenario(robot=ivsrc.RobotSpec("z1"), reference=ivsrc.ConstantReference(
        np.deg2rad([30.0, 30.0, -30.0, 30.0, 30.0, 30.0])))
    blind = dataclasses.replace(base, nominal=ivsrc.ParameterSet(viscous=0.0, coulomb=0.0))
    report = sampled_loop_report(blind, blind.build())
    assert report.damping_lag[-1] > DAMPING_LAG > max(report.damping_lag[:-1])
    assert "joint joint6's viscous friction differs from the nominal model's" in report.warning
    told = sampled_loop_report(base, base.build())
    assert told.warning is None and max(told.damping_lag) == 0.0
    over = dataclasses.replace(base, nominal=ivsrc.ParameterSet(viscous=1e3, coulomb=0.0))
    assert "differs from the nominal model's" in sampled_loop_report(over, over.build()).warning


def test_the_damping_lag_is_h_b_over_the_smallest_inertia():
    """One joint without gravity (constant inertia J): the lag is exactly h b / J."""
    from ivsrc.analysis.preflight import sampled_loop_report

    robot = ivsrc.RobotSpec("two_link", joints=("joint1",), gravity=0.0)
    arm = ivsrc.Scenario(robot=robot, theta0=(0.0,), reference=ivsrc.ConstantReference(
        np.array([0.5])), truth=ivsrc.ParameterSet(viscous=0.3))
    parts = arm.build()
    inertia = pin.crba(parts.robot.model, parts.robot.model.createData(), parts.robot.q_ref)
    report = sampled_loop_report(arm, parts)
    assert report.damping_lag[0] == pytest.approx(PAPER_H * 0.3 / inertia[0, 0], rel=1e-12)

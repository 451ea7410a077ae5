"""Per-joint loops: their command, their integral state and their independence."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc import IntegralSlidingSurface as Surface
from ivsrc import JointLoop
from ivsrc.constants import PAPER_DELTA, PAPER_H, PAPER_KX1, PAPER_KX2, PAPER_TARGET
from ivsrc.control.loop import LoopBank


def test_first_command_is_equivalent_control():
    """At the first sample s = 0, so v = Kp X2 + KI X1 (Eq. 32, errata 3)."""
    loop = JointLoop(Surface(12, 36), PAPER_KX1, PAPER_KX2, PAPER_DELTA, PAPER_H)
    assert loop.command(1.5, -0.2) == pytest.approx(12 * -0.2 + 36 * 1.5)
    assert loop.s == pytest.approx(0.0, abs=1e-15)


def test_switching_term_formula():
    """With s != 0 the command adds kx1 s + kx2 s / (|s| + delta) (Eq. 33)."""
    loop = JointLoop(Surface(12, 36, zero_surface_start=False), PAPER_KX1, PAPER_KX2,
                     PAPER_DELTA, PAPER_H)
    x1, x2 = 0.3, 0.1
    s = x2 + 12 * x1
    expected = 12 * x2 + 36 * x1 + 20 * s + 10 * s / (abs(s) + 0.05)
    assert loop.command(x1, x2) == pytest.approx(expected)


@settings(max_examples=50)
@given(a=st.floats(-5, 5), b=st.floats(-5, 5), h=st.floats(1e-4, 1e-2))
def test_integral_is_exact_for_linear_error(a, b, h):
    """The trapezoidal X0 integrates an error linear in time exactly."""
    loop = JointLoop(Surface(12, 36), PAPER_KX1, PAPER_KX2, PAPER_DELTA, h)
    x0_start = None
    for k in range(50):
        loop.command(a + b * k * h, -b)
        if k == 0:
            x0_start = loop.x0
    t = 49 * h
    assert loop.x0 - x0_start == pytest.approx(a * t + b * t * t / 2, rel=1e-9, abs=1e-12)


def test_reset_restarts_integral():
    """After reset() the next command starts from X0(0) again (s = 0)."""
    loop = JointLoop(Surface(12, 36), PAPER_KX1, PAPER_KX2, PAPER_DELTA, PAPER_H)
    for _ in range(5):
        loop.command(1.0, 0.0)
    loop.reset()
    loop.command(0.5, 0.3)
    assert loop.s == pytest.approx(0.0, abs=1e-15)


def test_changing_one_joint_gains_leaves_other_commands(two_link):
    """Changing joint 2's gains cannot change joint 1's command for the same measurements."""
    measurements = [(np.array([0.1 * k, -0.05 * k]), np.array([0.3, -0.2 + 0.01 * k]))
                    for k in range(20)]

    def run(kx1_2: float, kx2_2: float, delta_2: float, pole_2: float) -> np.ndarray:
        surfaces = [Surface.from_double_pole(6), Surface.from_double_pole(pole_2)]
        bank = LoopBank(surfaces, [20, kx1_2], [10, kx2_2], [0.05, delta_2], PAPER_H)
        out = np.empty(2)
        cmds = []
        for q, v in measurements:
            bank.command(np.array(PAPER_TARGET) - q, -v, np.zeros(2), out)
            cmds.append(out.copy())
        return np.array(cmds)

    a = run(PAPER_KX1, PAPER_KX2, PAPER_DELTA, 6)
    b = run(80, 1, 0.5, 12)
    np.testing.assert_array_equal(a[:, 0], b[:, 0])
    assert not np.allclose(a[:, 1], b[:, 1])


def test_loop_views_set_one_joint(two_link, paper_controller):
    """ctrl.loops[i] is joint i's loop: setting its gain changes that joint only."""
    ctrl = paper_controller(two_link)
    ctrl.loops[1].kx1 = 55.0
    assert [loop.kx1 for loop in ctrl.loops] == [20.0, 55.0]


def test_vector_and_scalar_commands_agree():
    """The bank's vector command equals each joint's own command."""
    surfaces = [Surface(12, 36), Surface(16, 64), Surface(24, 144)]
    bank = LoopBank(surfaces, [20, 30, 40], [10, 5, 1], [0.05, 0.1, 0.2], PAPER_H)
    loops = [JointLoop(s, k1, k2, d, PAPER_H) for s, k1, k2, d in
             zip(surfaces, [20, 30, 40], [10, 5, 1], [0.05, 0.1, 0.2], strict=True)]
    rng = np.random.default_rng(3)
    out = np.empty(3)
    for _ in range(10):
        x1, x2 = rng.normal(size=3), rng.normal(size=3)
        bank.command(x1, x2, np.zeros(3), out)
        each = [lp.command(a, b) for lp, a, b in zip(loops, x1, x2, strict=True)]
        np.testing.assert_allclose(out, each, rtol=1e-12)


@pytest.mark.parametrize("name,value", [("kx1", -1e-9), ("kx2", -1.0), ("delta", 0.0),
                                        ("h", -PAPER_H), ("kx1", float("nan"))])
def test_negative_gains_rejected(name, value):
    """kx1 and kx2 must be >= 0, delta and h > 0, all finite."""
    kwargs = dict(kx1=PAPER_KX1, kx2=PAPER_KX2, delta=PAPER_DELTA, h=PAPER_H)
    kwargs[name] = value
    with pytest.raises(ivsrc.ParameterError, match=f"{name} must be"):
        JointLoop(Surface(12, 36), **kwargs)


def test_setter_validates():
    """Setting a non-positive delta on a loop is refused."""
    loop = JointLoop(Surface(12, 36), PAPER_KX1, PAPER_KX2, PAPER_DELTA, PAPER_H)
    with pytest.raises(ivsrc.ParameterError, match=r"delta must be > 0 \[rad/s\]"):
        loop.delta = -0.1
    assert loop.delta == 0.05

"""Brent's root and bounded minimum (ivsrc._brent) against SciPy's, which they replace."""

from __future__ import annotations

import math

import pytest
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from ivsrc import _brent

SHIFTS = st.floats(-5.0, 5.0, allow_nan=False)
SCALES = st.floats(0.05, 20.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(shift=SHIFTS, scale=SCALES, power=st.sampled_from([1, 3, 5]))
def test_root_is_scipys_brentq(shift: float, scale: float, power: int) -> None:
    """The root of a monotone function is SciPy's brentq's, evaluation for evaluation."""
    seen: list[float] = []

    def f(x: float) -> float:
        seen.append(x)
        return scale * (x - shift) ** power + math.atan(x - shift)

    mine = _brent.root(f, -10.0, 10.0)
    ours = list(seen)
    seen.clear()
    theirs = scipy.optimize.brentq(f, -10.0, 10.0)
    assert mine == theirs
    assert ours == seen


def test_root_tolerances_are_scipys() -> None:
    """With a loose ``xtol`` and ``rtol`` both stop at the same point."""
    def f(x: float) -> float:
        return math.exp(x) - 3.0

    assert _brent.root(f, 0.0, 4.0, xtol=1e-3, rtol=1e-6) == scipy.optimize.brentq(
        f, 0.0, 4.0, xtol=1e-3, rtol=1e-6)


def test_root_refuses_a_bracket_without_a_sign_change() -> None:
    """``f(lo)`` and ``f(hi)`` of one sign bracket no root: an error, not a guess."""
    with pytest.raises(ValueError, match="different signs"):
        _brent.root(lambda x: x * x + 1.0, -1.0, 1.0)


def test_root_at_an_end_is_that_end() -> None:
    """A zero at either end of the bracket is returned as it is."""
    assert _brent.root(lambda x: x - 2.0, 2.0, 5.0) == 2.0
    assert _brent.root(lambda x: x - 5.0, 2.0, 5.0) == 5.0


@settings(max_examples=60, deadline=None)
@given(shift=st.floats(-0.9, 0.9, allow_nan=False), scale=SCALES,
       wiggle=st.floats(0.0, 0.3, allow_nan=False))
def test_minimum_is_scipys_bounded_brent(shift: float, scale: float, wiggle: float) -> None:
    """The bounded minimum is SciPy's ``minimize_scalar(method="bounded")``'s, bit for bit."""
    def f(x: float) -> float:
        return scale * (x - shift) ** 2 + wiggle * math.cos(7.0 * x)

    x, fx = _brent.minimize_bounded(f, -1.0, 1.0, xatol=1e-9)
    res = scipy.optimize.minimize_scalar(f, bounds=(-1.0, 1.0), method="bounded",
                                         options={"xatol": 1e-9})
    assert (x, fx) == (float(res.x), float(res.fun))


def test_minimum_on_the_bound_is_scipys() -> None:
    """A function falling towards a bound: both stop at the same point near it."""
    def f(x: float) -> float:
        return -x

    x, _ = _brent.minimize_bounded(f, 0.0, 1.0, xatol=1e-7)
    res = scipy.optimize.minimize_scalar(f, bounds=(0.0, 1.0), method="bounded",
                                         options={"xatol": 1e-7})
    assert x == float(res.x)
    assert x == pytest.approx(1.0, abs=1e-6)

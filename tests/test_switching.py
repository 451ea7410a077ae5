"""Switching laws: the paper's term and two others, in the compiled kernel or in numpy."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc.constants import PAPER_DELTA, PAPER_H, PAPER_KX1, PAPER_KX2
from ivsrc.control.loop import LoopBank
from ivsrc.control.switching import SWITCHING_LAWS, switching_law

SURF = ivsrc.IntegralSlidingSurface.from_double_pole(6.0)
GAINS = (PAPER_KX1, PAPER_KX2, PAPER_DELTA)


@dataclass(frozen=True)
class CubicSwitching(ivsrc.SwitchingLaw):
    """A law of the user's (no kernel code): ``kx1 s + kx2 (s/delta)^3``, clipped to kx2."""

    kind: ClassVar[str] = "cubic"

    def term(self, s, kx1, kx2, delta):
        return kx1 * s + kx2 * np.clip((s / delta) ** 3, -1.0, 1.0)


def _bank(law, kx1=PAPER_KX1, kx2=PAPER_KX2, delta=PAPER_DELTA):
    return LoopBank([SURF, SURF, SURF], kx1, kx2, delta, PAPER_H, switching=law)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([*SWITCHING_LAWS, "cubic"]),
       st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
       st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3))
def test_the_loop_adds_exactly_the_laws_term(name, x1, x2):
    """Every law, in the kernel or in numpy: the command is the equivalent control + term(s)."""
    law = CubicSwitching() if name == "cubic" else switching_law(name)
    bank, none = _bank(law), _bank(law, kx1=0.0, kx2=0.0)
    out, base = np.empty(3), np.empty(3)
    for b, o in ((bank, out), (none, base)):
        b.command(np.zeros(3), np.zeros(3), np.zeros(3), o)  # start both (s(0) = 0)
        b.command(np.array(x1), np.array(x2), np.zeros(3), o)
        b.command(np.array(x1), np.array(x2), np.zeros(3), o)  # the kernel's path
    expected = law.term(bank.s, bank.kx1, bank.kx2, bank.delta)
    np.testing.assert_allclose(out - base, expected, rtol=1e-9, atol=1e-9)


def test_every_law_has_the_papers_slope_near_zero():
    """Near s = 0 the three built-in laws agree: slope kx1 + kx2/delta."""
    s = np.array([1e-7])
    terms = [switching_law(n).term(s, *GAINS) for n in SWITCHING_LAWS]
    np.testing.assert_allclose(terms, [(PAPER_KX1 + PAPER_KX2 / PAPER_DELTA) * s] * 3, rtol=1e-5)


def test_the_paper_law_far_from_zero_is_bounded_and_the_linear_one_is_not():
    """At |s| >> delta the paper's term grows as kx1 s + kx2; the linear one as its full slope."""
    s = np.array([10.0])
    paper = switching_law("paper").term(s, *GAINS)
    linear = switching_law("linear").term(s, *GAINS)
    assert paper[0] == pytest.approx(PAPER_KX1 * s[0] + PAPER_KX2, rel=1e-2)
    assert linear[0] == pytest.approx((PAPER_KX1 + PAPER_KX2 / PAPER_DELTA) * s[0])


def test_a_law_of_yours_runs_through_a_scenario():
    """IVSRCSpec(switching=CubicSwitching()): runs, its term reaches the torque."""
    paper = ivsrc.Scenario(duration=0.5).run()
    cubic = ivsrc.Scenario(duration=0.5,
                           controller=ivsrc.IVSRCSpec(switching=CubicSwitching())).run()
    assert not np.array_equal(paper.tau, cubic.tau)
    assert np.all(np.rad2deg(cubic.max_deviation) < 0.1)


def test_an_unknown_law_is_refused_by_name():
    """A name that is no law: the error lists the laws."""
    with pytest.raises(ivsrc.ParameterError, match="switching must be 'paper' or 'linear' or "
                                                   "'saturated'"):
        switching_law("bang")

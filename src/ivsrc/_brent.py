"""Brent's scalar methods, a root and a bounded minimum, on plain floats (private).

A run's pre-flight needs one bounded minimisation (Theorem 1's ``kappa``) and
a few bracketed roots; SciPy's ``optimize`` package takes about half a second
to import, longer than the rest of a short run. These are the algorithms of
``scipy.optimize.brentq`` (R. P. Brent, *Algorithms for Minimization Without
Derivatives*, 1973, ch. 4) and ``scipy.optimize.minimize_scalar(method="bounded")``
(ch. 5, as ``fminbound``), step for step; the tests check them against SciPy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

#: Iterations before a search gives up (SciPy's defaults: 100 for a root, 500 for a minimum).
ROOT_ITERATIONS = 100
MINIMUM_ITERATIONS = 500
#: ``(3 - sqrt(5)) / 2``: the golden section's smaller share.
_GOLDEN = 0.5 * (3.0 - math.sqrt(5.0))
#: The relative tolerance of a minimum's abscissa (``fminbound``'s ``sqrt(2.2e-16)``).
_SQRT_EPS = math.sqrt(2.2e-16)


class NoConvergence(ArithmeticError):
    """A search spent its iterations without meeting its tolerance."""


def root(f: Callable[[float], float], lo: float, hi: float, xtol: float = 2e-12,
         rtol: float = 8.881784197001252e-16) -> float:
    """A root of ``f`` in ``[lo, hi]``, where ``f(lo)`` and ``f(hi)`` differ in sign.

    Raises:
        ValueError: ``f(lo)`` and ``f(hi)`` have the same sign.
        NoConvergence: no root within the tolerance in :data:`ROOT_ITERATIONS` steps.
    """
    xpre, xcur = float(lo), float(hi)
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(lo) and f(hi) must have different signs")
    xblk = fblk = spre = scur = 0.0
    for _ in range(ROOT_ITERATIONS):
        if fpre != 0.0 and fcur != 0.0 and (
                math.copysign(1.0, fpre) != math.copysign(1.0, fcur)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        spre, scur = _root_step(xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, sbis, delta)
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = float(f(xcur))
    raise NoConvergence(f"no root within {xtol:g} in {ROOT_ITERATIONS} iterations")


def _root_step(xpre: float, xcur: float, xblk: float, fpre: float, fcur: float, fblk: float,
               spre: float, scur: float, sbis: float, delta: float) -> tuple[float, float]:
    """The next ``(spre, scur)``: an interpolation where it is safe, else a bisection."""
    if abs(spre) > delta and abs(fcur) < abs(fpre):
        if xpre == xblk:  # secant
            stry = -fcur * (xcur - xpre) / (fcur - fpre)
        else:  # inverse quadratic
            dpre = (fpre - fcur) / (xpre - xcur)
            dblk = (fblk - fcur) / (xblk - xcur)
            stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
        if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
            return scur, stry
    return sbis, sbis


def minimize_bounded(f: Callable[[float], float], lo: float, hi: float,
                     xatol: float = 1e-5) -> tuple[float, float]:
    """``(x, f(x))`` at a local minimum of ``f`` on ``[lo, hi]``, ``x`` to within ``xatol``.

    Raises:
        NoConvergence: not within ``xatol`` in :data:`MINIMUM_ITERATIONS` evaluations.
    """
    a, b = float(lo), float(hi)
    # The three best points so far: xf (best), nfc, fulc, and their values.
    fulc = nfc = xf = a + _GOLDEN * (b - a)
    fx = ffulc = fnfc = float(f(xf))
    rat = e = 0.0
    evaluations = 1
    xm = 0.5 * (a + b)
    tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
    while abs(xf - xm) > (2.0 * tol1 - 0.5 * (b - a)):
        rat, e = _minimum_step(a, b, xf, nfc, fulc, fx, fnfc, ffulc, rat, e, xm, tol1)
        x = xf + (math.copysign(1.0, rat) if rat != 0.0 else 1.0) * max(abs(rat), tol1)
        fu = float(f(x))
        evaluations += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc, nfc, fnfc, xf, fx = nfc, fnfc, xf, fx, x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc, nfc, fnfc = nfc, fnfc, x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
        if evaluations >= MINIMUM_ITERATIONS:
            raise NoConvergence(f"no minimum within {xatol:g} in {evaluations} evaluations")
    return xf, fx


def _minimum_step(a: float, b: float, xf: float, nfc: float, fulc: float, fx: float,
                  fnfc: float, ffulc: float, rat: float, e: float, xm: float,
                  tol1: float) -> tuple[float, float]:
    """The next ``(step, e)``: a parabola through the three points where acceptable, else golden."""
    tol2 = 2.0 * tol1
    if abs(e) > tol1:
        r = (xf - nfc) * (fx - ffulc)
        q = (xf - fulc) * (fx - fnfc)
        p = (xf - fulc) * q - (xf - nfc) * r
        q = 2.0 * (q - r)
        if q > 0.0:
            p = -p
        q = abs(q)
        r, e = e, rat
        if abs(p) < abs(0.5 * q * r) and q * (a - xf) < p < q * (b - xf):
            step = (p + 0.0) / q
            x = xf + step
            if (x - a) < tol2 or (b - x) < tol2:
                step = tol1 * (math.copysign(1.0, xm - xf) if xm != xf else 1.0)
            return step, e
    e = (a - xf) if xf >= xm else (b - xf)
    return _GOLDEN * e, e

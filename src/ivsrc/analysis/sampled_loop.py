r"""The sampled IVSRC loop, exactly: linearization, stability boundary, limit cycle, Theorem 2.

Beyond the paper (:doc:`docs/sampled_loop.md </sampled_loop>` derives every formula here).

One joint, as the controller computes it at sample ``k`` with sample time
``h`` (``ivsrc.control._kernels``): the trapezoidal integral state, the
surface :math:`s = X_2 + K_p X_1 + K_I X_0` (Eq. 6), the equivalent acceleration
:math:`u = \ddot\theta_d + K_p X_2 + K_I X_1 + f(s)` with the switching term
:math:`f(s) = k_{x1} s + k_{x2} s / (\lvert s \rvert + \delta)`, and the time-delay estimate
:math:`\tau[k] = \tau[k-1] + J_N \left(u[k] - (v[k] - v[k-1]) / h\right)` (Eq. 25) on a
plant :math:`J \dot v = \tau` held over the sample (zero-order hold). With
:math:`\rho = J_N / J` (for an arm: the generalized eigenvalues of :math:`(J_N, J)`)
and :math:`f` linearized to slope :math:`k_s = k_{x1} + k_{x2}/\delta` (valid for
:math:`\lvert s \rvert \ll \delta`), the loop's characteristic polynomial is

.. math::
   :nowrap:

   \begin{multline*}
   \bigl(z - (1 - \rho)\bigr) (z - 1)^3 + \rho z \Bigl[ (K_p + k_s) h (z - 1)^2 \\
     + (K_I + k_s K_p) \tfrac{h^2}{2} (z^2 - 1) + k_s K_I \tfrac{h^3}{4} (z + 1)^2 \Bigr] = 0
   \end{multline*}

Its value at :math:`z = -1` gives the flip (period-2) boundary
:math:`h (K_p + k_s) = 4/\rho - 2`; for small :math:`\rho` (roughly :math:`\rho < 2 h p`) a
complex pair leaves the unit circle first, so :func:`boundary` finds the
first crossing from the eigenvalues of :func:`loop_matrix` instead of trusting
the closed form. A one-sample computation (or measurement) delay adds
``delay`` blocks of state.

Beyond the flip boundary the loop does not diverge: :math:`f(s)/s` falls from
:math:`k_s` to :math:`k_{x1}` as :math:`\lvert s \rvert` grows, and a period-2 sequence
:math:`s = \pm A` sees the exact gain :math:`k_{x1} + k_{x2}/(A + \delta)`. The period-2
limit cycle therefore has :math:`h (K_p + k_{x1} + k_{x2}/(A + \delta)) = 4/\rho - 2` exactly
(:func:`flip_amplitude`).

:func:`sampled_eta` is Theorem 2 for the sampled surface: with
:math:`s[k+1] = s[k] - h f(s[k]) + h\, n_1[k]` (Eq. 35) and :math:`\lvert n_1 \rvert \le N`,
the smallest :math:`\eta` whose interval :math:`[-\eta, \eta]` the map keeps invariant. For
:math:`h k_s \le 1` the map is monotone and :math:`\eta` is the paper's (Eq. 40); beyond,
the map folds near :math:`s = 0` and :math:`\eta` grows.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .. import _validate
from .._brent import root
from ..errors import ParameterError
from .theorems import theorem2

__all__ = ["loop_matrix", "spectral_radius", "SampledBoundary", "boundary",
           "boundary_over", "flip_amplitude", "SampledEta", "sampled_eta",
           "RHO_GRID", "MAX_DELAY"]

#: Ratios evaluated between ``rho_min`` and ``rho_max`` by :func:`boundary_over`.
RHO_GRID = 48
#: Largest computation delay [samples] the analysis models.
MAX_DELAY = 4
#: ``h ks`` scanned by :func:`boundary` for the first unstable slope: 1e-4 to 1e3.
_SCAN = np.geomspace(1e-4, 1e3, 281)
#: Bisection steps of :func:`sampled_eta` (log space: 2^-200 of a 1e6 bracket).
_BISECTIONS = 200
#: Largest gain, disturbance bound or boundary layer :func:`sampled_eta` takes.
_LARGEST = 1e12
#: Where :func:`sampled_eta`'s search starts when Eq. 40's eta underflows [rad/s].
_TINY = 1e-300
#: Spectral radius the scan counts as unstable. Eigenvalues clustered at z = 1 (a surface
#: pole p with p h << 1, three roots there at ks = 0) carry rounding errors up to eps^(1/3).
_UNSTABLE = 1.0 + 1e-7
#: Longest sample time analysed [s].
MAX_H = 10.0
#: Angle [rad] within which a critical eigenvalue counts as at z = -1 (flip) or z = 1.
_ON_AXIS = 1e-3


def loop_matrix(p: float | np.ndarray, kp: _validate.ArrayLike, ki: _validate.ArrayLike,
                ks: _validate.ArrayLike, h: float, delay: int = 0) -> np.ndarray:
    """The linearized sampled loop ``x[k+1] = A x[k]``, for one joint or an arm.

    Args:
        p: ``rho = J_N/J`` (one joint), or the matrix ``J^-1 J_N`` (an arm, n x n).
        kp: Surface ``Kp`` per joint [1/s].
        ki: Surface ``KI`` per joint [1/s^2].
        ks: Switching slope ``kx1 + kx2/delta`` per joint [1/s].
        h: Sample time [s].
        delay: Samples between measurement and torque (0: none).

    Returns:
        ``A``, of size ``(4 + delay) n``. State: ``theta, v, Y, w[k-1], ..., w[k-1-delay]``
        with ``Y = X0[k-1] + (h/2) X1[k-1]`` and ``w = J^-1 tau`` [rad/s^2].
    """
    pm = _ratio_matrix(p)
    n = pm.shape[0]
    kp, ki = (_validate.vector(name, x, n, unit=unit, broadcast=True, low=0.0)
              for name, x, unit in (("kp", kp, "1/s"), ("ki", ki, "1/s^2")))
    ks = _validate.vector("ks", ks, n, unit="1/s", broadcast=True, low=0.0, low_open=False)
    h = _validate.scalar("h", h, unit="s", low=0.0)
    delay = _delay(delay)
    eye = np.eye(n)
    # s = -(Kp + KI h/2) theta - v + KI Y, and u = -KI theta - Kp v + ks s (X1 = -theta).
    s_row = np.hstack([np.diag(-(kp + ki * h / 2)), -eye, np.diag(ki)])
    u_row = np.hstack([np.diag(-ki), np.diag(-kp), np.zeros((n, n))]) + ks[:, None] * s_row
    blocks = 4 + delay
    a = np.zeros((blocks * n, blocks * n))
    cols = slice(0, 3 * n)
    # w[k] = w[k-1] + P (u[k] - w[k-1-delay]): the estimate measures the last applied sample.
    w_new = np.zeros((n, blocks * n))
    w_new[:, cols] = pm @ u_row
    w_new[:, 3 * n:4 * n] += eye
    w_new[:, (3 + delay) * n:(4 + delay) * n] -= pm
    applied = w_new if delay == 0 else np.eye(blocks * n)[(2 + delay) * n:(3 + delay) * n]
    a[0:n] = np.hstack([eye, h * eye, np.zeros((n, (blocks - 2) * n))]) + h * h / 2 * applied
    a[n:2 * n] = np.hstack([np.zeros((n, n)), eye, np.zeros((n, (blocks - 2) * n))]) \
        + h * applied
    a[2 * n:3 * n, 0:n] = -h * eye  # Y[k+1] = X0[k] + (h/2) X1[k] = Y[k] - h theta[k]
    a[2 * n:3 * n, 2 * n:3 * n] = eye
    a[3 * n:4 * n] = w_new
    for b in range(1, delay + 1):  # the older estimates shift down one block
        a[(3 + b) * n:(4 + b) * n, (2 + b) * n:(3 + b) * n] = eye
    return a


def _ratio_matrix(p: float | np.ndarray) -> np.ndarray:
    """``rho`` as a 1 x 1 matrix, or ``J^-1 J_N`` checked square and finite."""
    try:
        pm = np.atleast_2d(np.asarray(p, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError("p", p, "rho (a real number) or J^-1 J_N (a square matrix)") \
            from None
    if pm.ndim != 2 or pm.shape[0] != pm.shape[1] or not np.isfinite(pm).all():
        raise ParameterError("p", np.shape(pm), "rho (a real number) or J^-1 J_N (a finite "
                             "square matrix)")
    return pm


def _delay(delay: object) -> int:
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or \
            not 0 <= delay <= MAX_DELAY:
        raise ParameterError("delay", delay, f"an integer in [0, {MAX_DELAY}] [samples]")
    return int(delay)


def spectral_radius(a: np.ndarray) -> np.ndarray:
    """Largest eigenvalue modulus of each matrix of a stack ``(..., m, m)``."""
    return np.max(np.abs(np.linalg.eigvals(a)), axis=-1)


@dataclass(frozen=True)
class SampledBoundary:
    """The largest stable switching slope of one joint's sampled loop.

    Attributes:
        rho: ``J_N / J``.
        h: Sample time [s].
        kp: Surface ``Kp`` [1/s].
        ki: Surface ``KI`` [1/s^2].
        delay: Computation delay [samples].
        ks_max: Largest stable ``kx1 + kx2/delta`` [1/s] (0: no slope is stable).
        slope_h_max: ``h ks_max``.
        kind: How stability is lost there: ``"flip"`` (an eigenvalue at
            ``z = -1``, a period-2 oscillation), ``"complex"`` (a complex pair),
            ``"real"`` (at ``z = 1``) or ``"none"`` (unstable at every slope).
        frequency: Oscillation frequency of the critical eigenvalue [Hz].
        flip_ks: The closed-form flip slope ``(4/rho - 2)/h - Kp`` [1/s]
            (``delay = 0`` only; else None).
    """

    rho: float
    h: float
    kp: float
    ki: float
    delay: int
    ks_max: float
    slope_h_max: float
    kind: str
    frequency: float
    flip_ks: float | None


def _radius_at(rho: float, kp: float, ki: float, h: float, delay: int,
               slope_h: np.ndarray) -> np.ndarray:
    # The matrix is affine in ks: two evaluations give the whole scan.
    base = loop_matrix(rho, kp, ki, 0.0, h, delay)
    per = loop_matrix(rho, kp, ki, 1.0 / h, h, delay) - base
    return spectral_radius(base + slope_h[:, None, None] * per)


def boundary(rho: float, h: float, kp: float, ki: float, delay: int = 0) -> SampledBoundary:
    """The first slope ``ks`` at which the linearized one-joint loop loses stability.

    Scans ``h ks`` from 1e-4 to 1e3 and refines the first crossing of spectral
    radius 1 to 1e-10 relative (the stable set is ``(0, ks_max)``).

    Args:
        rho: ``J_N / J`` (> 0).
        h: Sample time [s].
        kp: Surface ``Kp`` [1/s].
        ki: Surface ``KI`` [1/s^2].
        delay: Computation delay [samples], 0 to :data:`MAX_DELAY`.
    """
    rho = _validate.scalar("rho", rho, low=0.0)
    h = _validate.scalar("h", h, unit="s", low=0.0, high=MAX_H)
    kp = _validate.scalar("Kp", kp, unit="1/s", low=0.0)
    ki = _validate.scalar("KI", ki, unit="1/s^2", low=0.0)
    return _boundary(rho, h, kp, ki, _delay(delay))


@functools.lru_cache(maxsize=4096)
def _boundary(rho: float, h: float, kp: float, ki: float, delay: int) -> SampledBoundary:
    radius = _radius_at(rho, kp, ki, h, delay, _SCAN)
    unstable = np.flatnonzero(radius >= _UNSTABLE)
    flip = (4.0 / rho - 2.0) / h - kp if delay == 0 else None
    if unstable.size == 0:
        x = float(_SCAN[-1])
    elif unstable[0] == 0:
        x = 0.0
    else:
        lo, hi = float(_SCAN[unstable[0] - 1]), float(_SCAN[unstable[0]])
        # The exact crossing of 1, unless rounding already lifts the stable end above it.
        level = 1.0 if radius[unstable[0] - 1] < 1.0 else _UNSTABLE
        x = root(lambda y: float(_radius_at(rho, kp, ki, h, delay, np.array([y]))[0]) - level,
                 lo, hi, xtol=1e-14, rtol=1e-10)
    kind, freq = _critical(rho, kp, ki, h, delay, max(x, float(_SCAN[0])))
    return SampledBoundary(rho=rho, h=h, kp=kp, ki=ki, delay=delay, ks_max=x / h,
                           slope_h_max=x, kind="none" if x == 0.0 else kind, frequency=freq,
                           flip_ks=flip)


def _critical(rho: float, kp: float, ki: float, h: float, delay: int,
              slope_h: float) -> tuple[str, float]:
    """The kind and frequency [Hz] of the largest eigenvalue at ``h ks = slope_h``."""
    eig = np.linalg.eigvals(loop_matrix(rho, kp, ki, slope_h / h, h, delay))
    angle = abs(float(np.angle(eig[np.argmax(np.abs(eig))])))
    kind = ("flip" if angle > math.pi - _ON_AXIS else "real" if angle < _ON_AXIS
            else "complex")
    return kind, angle / (2.0 * math.pi * h)


def boundary_over(rho_min: float, rho_max: float, h: float, kp: float, ki: float,
                  delay: int = 0) -> SampledBoundary:
    """The smallest :func:`boundary` over ``RHO_GRID`` ratios spanning ``[rho_min, rho_max]``.

    The boundary is not monotone in ``rho`` (complex pairs at small ``rho``),
    so both ends and the points between are evaluated.
    """
    rho_min = _validate.scalar("rho_min", rho_min, low=0.0)
    rho_max = _validate.scalar("rho_max", rho_max, low=0.0)
    if rho_max < rho_min:
        raise ParameterError("rho_max", rho_max, f">= rho_min = {rho_min:g}")
    rhos = np.unique(np.concatenate([np.linspace(rho_min, rho_max, RHO_GRID),
                                     np.geomspace(rho_min, rho_max, RHO_GRID // 2)]))
    return min((boundary(float(r), h, kp, ki, delay) for r in rhos),
               key=lambda b: b.ks_max)


def flip_amplitude(kx1: float, kx2: float, delta: float, rho: float, h: float,
                   kp: float) -> float | None:
    """Amplitude [rad/s] of the period-2 limit cycle of ``s`` past the flip boundary.

    ``A`` solves ``h (Kp + kx1 + kx2/(A + delta)) = 4/rho - 2`` (no delay): a
    period-2 sequence ``+-A`` meets the exact gain ``f(A)/A``. None when the
    loop is stable at ``s = 0`` (no cycle) or when ``kx1`` alone passes the
    boundary (then ``|s|`` grows without this bound).
    """
    kx1, kx2, delta, rho, h, kp = (
        _validate.scalar(name, x, low=0.0, low_open=name not in ("kx1", "kx2")) for name, x in
        (("kx1", kx1), ("kx2", kx2), ("delta", delta), ("rho", rho), ("h", h), ("Kp", kp)))
    room = (4.0 / rho - 2.0) / h - kp - kx1
    if room <= 0:
        return None
    amplitude = float(kx2 / room - delta)
    return amplitude if amplitude > 0 else None


@dataclass(frozen=True)
class SampledEta:
    """Theorem 2 for the sampled surface.

    Attributes:
        eta: Smallest ``eta`` with ``[-eta, eta]`` invariant [rad/s] (inf: none).
        continuous_eta: The paper's ``eta`` (Eq. 40) [rad/s].
        slope_h: ``h (kx1 + kx2/delta)``.
        monotone: ``slope_h <= 1``: the one-step map is monotone and ``eta``
            equals ``continuous_eta``.
        exists: Whether an invariant interval exists.
    """

    eta: float
    continuous_eta: float
    slope_h: float
    monotone: bool
    exists: bool


def _fold(kx1: float, kx2: float, delta: float, h: float, eta: float) -> float:
    """``max |s - h f(s)|`` over ``0 <= s <= eta``: at ``eta`` or where the map turns."""
    def g(s: float) -> float:
        return abs(s - h * (kx1 * s + kx2 * s / (s + delta)))

    best = g(eta)
    if kx1 * h < 1.0:
        turn = math.sqrt(kx2 * delta / (1.0 / h - kx1)) - delta  # f'(s) = 1/h
        if 0.0 < turn < eta:
            best = max(best, g(turn))
    return best


def sampled_eta(kx1: float, kx2: float, delta: float, n_bound: float, h: float) -> SampledEta:
    """The invariant bound on the sampled ``|s|`` for ``|n1| <= N``.

    ``s[k+1] = s[k] - h f(s[k]) + h n1[k]`` keeps ``[-eta, eta]`` when
    ``max_{|s| <= eta} |s - h f(s)| + h N <= eta``; starting at ``s(0) = 0``
    (Eq. 7), ``|s[k]| <= eta`` at every sample.

    Args:
        kx1: Linear switching gain [1/s].
        kx2: Continuous switching gain [rad/s^2].
        delta: Boundary layer [rad/s].
        n_bound: ``N``, bound on the sampled disturbance ``|n1|`` [rad/s^2].
        h: Sample time [s].
    """
    t2 = theorem2(kx1, kx2, delta, n_bound)
    for name, x in (("kx1", kx1), ("kx2", kx2), ("N", n_bound), ("delta", delta)):
        _validate.scalar(name, x, high=_LARGEST)  # beyond, the products overflow
    kx1, kx2, delta, n_bound = (float(x) for x in (kx1, kx2, delta, n_bound))
    h = _validate.scalar("h", h, unit="s", low=0.0)
    slope_h = h * (kx1 + kx2 / delta)
    if slope_h <= 1.0 or n_bound == 0.0:  # monotone, or s stays at 0
        return SampledEta(t2.eta, t2.eta, slope_h, slope_h <= 1.0, math.isfinite(t2.eta))

    def excess(eta: float) -> float:
        return _fold(kx1, kx2, delta, h, eta) + h * n_bound - eta

    # eta >= Eq. 40's always (where f(eta) < N the map pushes past eta), so search above it,
    # up to where the linear part alone would hold (none when h kx1 >= 2: it flips outward).
    if h * kx1 >= 2.0:
        return SampledEta(math.inf, t2.eta, slope_h, False, False)
    contraction = max(min(h * kx1, 2.0 - h * kx1), 1e-12)
    top = 10.0 * (h * (n_bound + kx2) + delta) / contraction
    start = max(t2.eta, _TINY)  # Eq. 40's eta can underflow
    grid = np.geomspace(start, max(top, start * 10.0), 4000)
    ok = [e for e in grid if excess(float(e)) <= 0.0]
    if not ok:
        return SampledEta(math.inf, t2.eta, slope_h, False, False)
    hi = float(ok[0])
    below = grid[grid < hi]
    lo = float(below[-1]) if below.size else hi
    for _ in range(_BISECTIONS):  # in log space: any scale, relative precision 1e-13
        if hi <= lo * (1 + 1e-13):
            break
        mid = math.exp(0.5 * (math.log(lo) + math.log(hi)))
        lo, hi = (lo, mid) if excess(mid) <= 0.0 else (mid, hi)
    eta = hi
    return SampledEta(eta, t2.eta, slope_h, False, True)


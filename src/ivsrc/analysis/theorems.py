r"""Theorems 1 and 2, and a tight bound beyond them.

These are the numbers that turn an accuracy wish into gains.

All per joint. Conventions and errata: :doc:`docs/conventions.md </conventions>` items 5-7.

Theorem 1 (Eqs. 11, 14). With
:math:`\Lambda = \left[\begin{smallmatrix} 0 & 1 \\ -K_I & -K_p \end{smallmatrix}\right]` and
:math:`\lVert e^{\Lambda t} \rVert \le K e^{-\kappa t}` for all :math:`t \ge 0`, a surface
kept within :math:`\lvert s \rvert \le \gamma` keeps the error to the predicted trajectory
within :math:`\varepsilon_1 = (K / \kappa)\, \gamma` and its derivative within
:math:`\varepsilon_2 = \gamma\, (1 + Z K / \kappa)`,
:math:`Z = \lVert [K_p, K_I] \rVert`. :math:`K` is computed
(the paper's K = 4 at kappa = 2.715 for a double pole at -6 is an
underestimate: the smallest valid K there is 4.176, errata 5).

Tight bound (beyond the paper). The position error ``q_s* - q`` is the
output of ``lambda / (lambda^2 + Kp lambda + KI)`` driven by ``s``; over all
``|s| <= gamma`` its exact worst case is ``gamma`` times the L1 norm of that
impulse response, which is the total variation of the homogeneous solution
``phi`` with ``phi(0) = 0, phi'(0) = 1``. For a double pole at ``-p`` this is
``2 / (e p)`` (0.1226 s at p = 6, against K/kappa = 1.54 s). The velocity
error adds the direct feed-through: ``1 + TV(phi')``, ``2 + 2 / e^2`` for a
double pole. Both are in closed form for every pole pattern.

Theorem 2 (Eqs. 39-40, sign of errata 6). For :math:`\lvert n_1 \rvert \le N`,

.. math::

   \eta = \sqrt{\alpha_1^2 + \beta_1} - \alpha_1, \qquad
   \alpha_1 = \frac{\delta}{2} + \frac{k_{x2} - N}{2 k_{x1}}, \qquad
   \beta_1 = \frac{\delta N}{k_{x1}} \tag{40}

:math:`\dot V < 0` while :math:`\lvert s \rvert > \eta`, so a surface that starts at 0
stays within :math:`\eta`.

Sampled loop (beyond the paper). Both theorems are continuous-time. The
sampled loop's stability boundary
(:math:`h (K_p + k_{x1} + k_{x2}/\delta) < 4/\rho - 2` at the flip, with complex pairs
first at small :math:`\rho`) and Theorem 2's counterpart for the sampled surface are in
:mod:`ivsrc.analysis.sampled_loop`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate
from .._brent import minimize_bounded
from ..control.surface import IntegralSlidingSurface, homogeneous_response
from ..errors import ParameterError

__all__ = [
    "Theorem1",
    "theorem1",
    "k_for_kappa",
    "optimal_kappa",
    "tight_bounds",
    "Theorem2",
    "theorem2",
]


def _decay_rate(surface: IntegralSlidingSurface) -> float:
    return -max(p.real for p in surface.poles)


def _scaled_expm_norm(surface: IntegralSlidingSurface, t: np.ndarray, kappa: float
                      ) -> np.ndarray:
    """``||expm(Lambda t)|| exp(kappa t)`` for each t, from the closed-form columns."""
    kp, ki = np.array([surface.kp]), np.array([surface.ki])

    def col(y0: float, dy0: float) -> np.ndarray:
        return homogeneous_response(t, kp, ki, np.array([y0]), np.array([dy0]), shift=kappa)[:, 0]

    # Columns of expm(Lambda t) are the states (phi, phi') from (1, 0) and
    # (0, 1); their derivatives solve the same ODE from (0, -KI) and (1, -Kp).
    a, b = col(1.0, 0.0), col(0.0, 1.0)
    da, db = col(0.0, -surface.ki), col(1.0, -surface.kp)
    fro = a * a + b * b + da * da + db * db
    # det expm(Lambda t) = exp(trace(Lambda) t), scaled by exp(2 kappa t).
    det = np.exp((2.0 * kappa - surface.kp) * t)
    return np.sqrt(0.5 * (fro + np.sqrt(np.maximum(fro * fro - 4.0 * det * det, 0.0))))


def _k_grid(surface: IntegralSlidingSurface, kappa: float) -> tuple[np.ndarray, np.ndarray]:
    """``f(t) = ||expm(Lambda t)|| exp(kappa t)`` on a grid reaching a ``T`` with ``f(T) < 1``."""
    alpha = _decay_rate(surface)
    step = 0.05 / max(abs(p) for p in surface.poles)
    chunk = 4096
    ts, fs = [], []
    start = 0.0
    while True:
        t = start + step * np.arange(chunk + 1)
        f = _scaled_expm_norm(surface, t, kappa)
        ts.append(t)
        fs.append(f)
        if np.any(f[1:] < 1.0):
            return np.concatenate(ts), np.concatenate(fs)
        start = float(t[-1])
        if start * (alpha - kappa) > 50.0:
            step *= 1.5  # far out the envelope is smooth; the peaks are behind us
        if start * (alpha - kappa) > 1e4:  # pragma: no cover - f < 1 long before
            raise ParameterError("kappa", kappa, "further from the slowest pole's decay rate")


def k_for_kappa(surface: IntegralSlidingSurface, kappa: float) -> float:
    """Smallest ``K`` with ``||expm(Lambda t)|| <= K exp(-kappa t)`` for all t >= 0 (Eq. 11).

    Let ``f(t) = ||expm(Lambda t)|| exp(kappa t)``. It is submultiplicative,
    ``f(t + T) <= f(t) f(T)``, so once ``f(T) < 1`` at some ``T`` the supremum
    over all ``t >= 0`` is the maximum over ``[0, T]``. A grid fine enough for
    the poles' oscillation marches out to such a ``T``; bounded Brent then
    refines the best three local maxima to 1e-12 s, so the result is the
    supremum to round-off, not a grid value.

    Args:
        surface: The joint's surface.
        kappa: Decay rate [1/s], in ``(0, alpha)`` with ``-alpha`` the
            slowest pole's real part.

    Raises:
        ParameterError: ``kappa`` is outside ``(0, alpha)``.
    """
    alpha = _decay_rate(surface)
    kappa = _validate.scalar("kappa", kappa, unit="1/s", low=0.0)
    if kappa >= alpha:
        raise ParameterError("kappa", kappa, f"< {alpha:g} [1/s] (the slowest pole's decay rate)")
    t, f = _k_grid(surface, kappa)
    best = float(np.max(f))
    interior = np.flatnonzero((f[1:-1] >= f[:-2]) & (f[1:-1] >= f[2:])) + 1
    for i in interior[np.argsort(f[interior])[::-1][:3]]:
        _, low = minimize_bounded(
            lambda x: -float(_scaled_expm_norm(surface, np.array([x]), kappa)[0]),
            t[i - 1], t[i + 1], xatol=1e-12)
        best = max(best, -low)
    return best


def optimal_kappa(surface: IntegralSlidingSurface) -> tuple[float, float]:
    """The ``kappa`` minimising ``K(kappa) / kappa``, and that ``K``.

    ``K(kappa)`` has kinks where another local maximum takes over, so a grid
    over ``(0, alpha)`` (on grid values of ``K``) brackets the global minimum
    before Brent refines it on the refined ``K``.

    Returns:
        ``(kappa [1/s], K)``.
    """
    alpha = _decay_rate(surface)
    grid = alpha * np.linspace(0.02, 0.98, 25)
    ratios = [float(np.max(_k_grid(surface, float(k))[1])) / k for k in grid]
    i = int(np.argmin(ratios))
    lo = grid[i - 1] if i > 0 else 1e-6 * alpha
    hi = grid[i + 1] if i + 1 < grid.size else alpha * (1 - 1e-6)
    kappa, _ = minimize_bounded(lambda k: k_for_kappa(surface, k) / k, lo, hi,
                                xatol=1e-7 * alpha)
    return kappa, k_for_kappa(surface, kappa)


def _total_variation(kp: float, ki: float, y0: float, dy0: float) -> float:
    """Integral of |y'| over [0, inf) for y'' + kp y' + ki y = 0 (y -> 0), in closed form."""
    m = -0.5 * kp
    d2 = m * m - ki

    def y(t: float) -> float:
        return float(homogeneous_response(np.array([t]), np.array([kp]), np.array([ki]),
                                  np.array([y0]), np.array([dy0]))[0, 0])

    if abs(d2) <= 1e-12 * m * m:
        c0, c1 = y0, dy0 - m * y0
        t_star = -(c1 + m * c0) / (m * c1) if c1 != 0 else -1.0
        extrema = [t_star] if t_star > 0 else []
    elif d2 > 0:
        d = math.sqrt(d2)
        r1, r2 = m + d, m - d
        a, b = (dy0 - r2 * y0) / (r1 - r2), (r1 * y0 - dy0) / (r1 - r2)
        extrema = []
        if a * r1 != 0:
            ratio = -b * r2 / (a * r1)
            if ratio > 1.0:
                extrema = [math.log(ratio) / (r1 - r2)]
    else:
        w = math.sqrt(-d2)
        c1 = (dy0 - m * y0) / w
        phi = math.atan2(c1, y0)
        beta = math.atan2(w, m)
        k0 = math.ceil((-math.pi / 2 - phi + beta) / math.pi)
        t1 = (math.pi / 2 + k0 * math.pi + phi - beta) / w
        if t1 < 0:  # round-off at the boundary
            t1 += math.pi / w
        y1 = y(t1)
        q = math.exp(m * math.pi / w)
        return abs(y0 - y1) + abs(y1) + 2.0 * abs(y1) * q / (1.0 - q)
    if not extrema:
        return abs(y0)
    ys = y(extrema[0])
    return abs(y0 - ys) + abs(ys)


def tight_bounds(surface: IntegralSlidingSurface) -> tuple[float, float]:
    """Exact worst-case gains from ``|s| <= gamma`` to the position and velocity errors.

    Returns:
        ``(position [s], velocity [1])``: ``max |q - q_s*| = position * gamma``
        and ``max |dq - dq_s*| = velocity * gamma`` over all surface signals
        with ``|s| <= gamma`` (L1 norms of the impulse responses).
    """
    kp, ki = surface.kp, surface.ki
    return (_total_variation(kp, ki, 0.0, 1.0), 1.0 + _total_variation(kp, ki, 1.0, -kp))


@dataclass(frozen=True)
class Theorem1:
    """Theorem 1's constants for one joint.

    Attributes:
        K: Overshoot constant of Eq. (11) at ``kappa``.
        kappa: Decay rate [1/s].
        eps1_over_gamma: ``K / kappa`` [s].
        eps2_over_gamma: ``1 + Z K / kappa``, ``Z = ||[Kp, KI]||``.
        tight_eps1_over_gamma: Exact worst case of ``|q - q_s*| / gamma`` [s].
        tight_eps2_over_gamma: Exact worst case of ``|dq - dq_s*| / gamma``.
    """

    K: float
    kappa: float
    eps1_over_gamma: float
    eps2_over_gamma: float
    tight_eps1_over_gamma: float
    tight_eps2_over_gamma: float

    def gamma_for(self, eps1: float, *, tight: bool = False) -> float:
        """The surface bound ``gamma`` [rad/s] that guarantees ``eps1`` [rad]."""
        eps1 = _validate.scalar("eps1", eps1, unit="rad", low=0.0)
        return eps1 / (self.tight_eps1_over_gamma if tight else self.eps1_over_gamma)

    def eps1_for(self, gamma: float, *, tight: bool = False) -> float:
        """The accuracy ``eps1`` [rad] that ``|s| <= gamma`` [rad/s] guarantees."""
        gamma = _validate.scalar("gamma", gamma, unit="rad/s", low=0.0, low_open=False)
        return gamma * (self.tight_eps1_over_gamma if tight else self.eps1_over_gamma)


def theorem1(surface: IntegralSlidingSurface, kappa: float | None = None) -> Theorem1:
    """Theorem 1 for one joint, at ``kappa`` or at the ``kappa`` minimising ``K/kappa``."""
    if kappa is None:
        kappa, k = optimal_kappa(surface)
    else:
        k = k_for_kappa(surface, kappa)
    z = math.hypot(surface.kp, surface.ki)
    pos, vel = tight_bounds(surface)
    return Theorem1(K=k, kappa=float(kappa), eps1_over_gamma=k / kappa,
                    eps2_over_gamma=1.0 + z * k / kappa, tight_eps1_over_gamma=pos,
                    tight_eps2_over_gamma=vel)


@dataclass(frozen=True)
class Theorem2:
    """Theorem 2's numbers for one joint (Eq. 40, errata 6).

    Attributes:
        alpha1: ``delta/2 + (kx2 - N)/(2 kx1)`` [rad/s] (inf where ``kx1 = 0``).
        beta1: ``delta N / kx1`` [rad^2/s^2] (inf where ``kx1 = 0``).
        eta: Ultimate bound on ``|s|`` [rad/s] (inf: none, e.g. ``kx1 = kx2 = 0``
            against a disturbance).
        condition_39: Whether ``kx2 >= N - kx1 delta`` holds.
    """

    alpha1: float
    beta1: float
    eta: float
    condition_39: bool


def theorem2(kx1: float, kx2: float, delta: float, n_bound: float) -> Theorem2:
    """Theorem 2 for one joint.

    Args:
        kx1: Linear switching gain [1/s], >= 0.
        kx2: Continuous switching gain [rad/s^2], >= 0.
        delta: Boundary layer [rad/s], > 0.
        n_bound: ``N``, bound on the resultant disturbance ``|n1|`` [rad/s^2], >= 0.
    """
    kx1 = _validate.scalar("kx1", kx1, unit="1/s", low=0.0, low_open=False)
    kx2 = _validate.scalar("kx2", kx2, unit="rad/s^2", low=0.0, low_open=False)
    delta = _validate.scalar("delta", delta, unit="rad/s", low=0.0)
    n = _validate.scalar("N", n_bound, unit="rad/s^2", low=0.0, low_open=False)
    if kx1 == 0.0:
        # kx2 s/(|s| + delta) = N at |s| = eta; it saturates at kx2, so kx2 <= N bounds nothing.
        eta = delta * n / (kx2 - n) if kx2 > n else 0.0 if n == 0.0 else math.inf
        return Theorem2(alpha1=math.inf, beta1=math.inf, eta=eta, condition_39=kx2 >= n)
    alpha1 = delta / 2.0 + (kx2 - n) / (2.0 * kx1)
    beta1 = delta * n / kx1
    root = math.sqrt(alpha1 * alpha1 + beta1) if abs(alpha1) < _SQUARE_MAX else math.inf
    if math.isfinite(root):
        # beta1 / (root + alpha1) avoids cancellation when beta1 << alpha1^2.
        eta = beta1 / (root + alpha1) if alpha1 > 0 else root - alpha1
    else:
        eta = _eta_scaled(kx1, kx2, delta, n)
    return Theorem2(alpha1=alpha1, beta1=beta1, eta=eta, condition_39=kx2 >= n - kx1 * delta)


#: Largest |alpha1| whose square a float holds.
_SQUARE_MAX = 1e150


def _eta_scaled(kx1: float, kx2: float, delta: float, n: float) -> float:
    """Eq. (40)'s eta for a tiny kx1, where ``alpha1^2`` overflows.

    The same root, written with ``A = 2 kx1 alpha1`` so that nothing is divided by
    kx1 before it must be (inf: no bound).
    """
    a = delta * kx1 + kx2 - n
    disc = math.hypot(a, 2.0 * math.sqrt(kx1 * delta * n))
    if a > 0:
        return 2.0 * delta * n / (a + disc)
    return (disc - a) / (2.0 * kx1)


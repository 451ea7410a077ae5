r"""The integral sliding surface and its ideal sliding ("predicted") trajectory.

Per joint (:doc:`docs/conventions.md </conventions>`, Symbols; paper Eqs. 6-10), with the
reference :math:`\theta_d(t)` (:mod:`ivsrc.control.reference`; a constant :math:`q_d`
in the paper):

.. math::
   :nowrap:

   \begin{align*}
   & X_1 = \theta_d - \theta, \quad X_2 = \dot\theta_d - \dot\theta, \quad
     X_0 = X_0(0) + \textstyle\int_0^t X_1 \\
   & s = X_2 + K_p X_1 + K_I X_0 \tag{6} \\
   & X_0(0) = -\frac{X_2(0) + K_p X_1(0)}{K_I} \;\Rightarrow\; s(0) = 0 \tag{7} \\
   & \ddot e + K_p \dot e + K_I e = 0, \quad e = \theta_d - q_s^* \tag{8} \\
   & \Lambda = \begin{bmatrix} 0 & 1 \\ -K_I & -K_p \end{bmatrix} \tag{10, errata 1}
   \end{align*}

Eq. (10) as printed swaps ``Kp`` and ``KI``; this module uses the convention
of Eqs. (6) and (8) throughout (errata 1): a double pole at :math:`-p` is
:math:`K_p = 2p`, :math:`K_I = p^2`.

The ideal sliding error is computed in closed form,
:math:`e(t) = e^{m t} \left[e_0 C(t) + (\dot e_0 - m e_0)\, t\, S(t)\right]` with
:math:`m = -K_p/2`, :math:`d^2 = K_p^2/4 - K_I`, :math:`C = \cosh(d t)` and
:math:`S = \sinh(d t)/(d t)` (their trigonometric forms when :math:`d^2 < 0`). :math:`S` is
evaluated by a series near :math:`d t = 0`, so the formula is exact and smooth through the
repeated pole, where an eigen-decomposition of :math:`\Lambda` is defective.
"""

from __future__ import annotations

import cmath
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _validate
from ..errors import NotHurwitzError, ParameterError, PartError

__all__ = ["IntegralSlidingSurface", "per_joint_surfaces", "homogeneous_response",
           "error_responses"]


@dataclass(frozen=True)
class IntegralSlidingSurface:
    """One joint's integral sliding surface ``s = X2 + Kp X1 + KI X0``.

    Attributes:
        kp: Coefficient ``Kp`` of the error [1/s], > 0.
        ki: Coefficient ``KI`` of the integrated error [1/s^2], > 0.
        zero_surface_start: ``True`` (the paper's IVSRC) starts the integral
            state at ``X0(0) = -(X2(0) + Kp X1(0))/KI`` so ``s(0) = 0``
            (Eq. 7); ``False`` is the conventional ``X0(0) = 0`` (reaching
            phase and overshoot, kept for baselines).
    """

    kp: float
    ki: float
    zero_surface_start: bool = True

    def __post_init__(self) -> None:
        kp, ki = self.kp, self.ki
        for name, value in (("Kp", kp), ("KI", ki)):
            _validate.scalar(name, value, unit="1/s" if name == "Kp" else "1/s^2")
        if not (kp > 0 and ki > 0):
            raise NotHurwitzError("surface", float(kp), float(ki))
        object.__setattr__(self, "kp", float(kp))
        object.__setattr__(self, "ki", float(ki))

    @classmethod
    def from_double_pole(cls, pole: float, *, zero_surface_start: bool = True
                         ) -> IntegralSlidingSurface:
        """Surface with a double pole at ``-pole`` (``Kp = 2 pole``, ``KI = pole^2``).

        Args:
            pole: Magnitude of the double pole [1/s], > 0.
            zero_surface_start: See the class attribute.
        """
        p = _validate.scalar("pole", pole, unit="1/s", low=0.0)
        return cls(2.0 * p, p * p, zero_surface_start)

    @classmethod
    def from_poles(cls, p1: complex, p2: complex | None = None, *,
                   zero_surface_start: bool = True) -> IntegralSlidingSurface:
        """Surface with closed-loop poles ``p1`` and ``p2`` (left half-plane).

        Args:
            p1: A pole [1/s], e.g. ``-6`` or ``-4 + 3j``.
            p2: The other pole; ``None`` means ``conj(p1)`` for a complex
                ``p1`` and ``p1`` (double pole) for a real one. Complex poles
                must come as a conjugate pair.
            zero_surface_start: See the class attribute.
        """
        a = complex(p1)
        b = a.conjugate() if p2 is None else complex(p2)
        for name, z in (("p1", a), ("p2", b)):
            if not (cmath.isfinite(z)):
                raise ParameterError(name, z, "a finite pole [1/s]")
            if z.real >= 0:
                raise ParameterError(name, z, "in the open left half-plane (real part < 0) [1/s]")
        if abs(a.imag + b.imag) > 1e-12 * max(1.0, abs(a), abs(b)):
            raise ParameterError("p2", b, f"the complex conjugate of p1={a} [1/s]")
        return cls(-(a + b).real, (a * b).real, zero_surface_start)

    @property
    def poles(self) -> tuple[complex, complex]:
        """The roots of ``lambda^2 + Kp lambda + KI`` [1/s]."""
        m = -0.5 * self.kp
        d = cmath.sqrt(m * m - self.ki)
        return (m + d, m - d)

    @property
    def lambda_matrix(self) -> np.ndarray:
        r"""The state matrix of Eq. (10), as errata 1 reads it.

        .. math:: \Lambda = \begin{bmatrix} 0 & 1 \\ -K_I & -K_p \end{bmatrix}
        """
        return np.array([[0.0, 1.0], [-self.ki, -self.kp]])

    def initial_integral(self, x1: float, x2: float) -> float:
        """Initial integral state ``X0(0)`` [rad s] (Eq. 7, or 0)."""
        if not self.zero_surface_start:
            return 0.0
        return self.zero_integral(x1, x2)

    def zero_integral(self, x1: float, x2: float) -> float:
        """The integral state [rad s] that makes ``s = 0`` at ``(X1, X2)`` (Eq. 7's value)."""
        return -(x2 + self.kp * x1) / self.ki

    def value(self, x0: float, x1: float, x2: float) -> float:
        """Surface value :math:`s = X_2 + K_p X_1 + K_I X_0` [rad/s] (Eq. 6)."""
        return x2 + self.kp * x1 + self.ki * x0

    def error_response(self, t: np.ndarray, e0: float, de0: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ideal sliding error ``e(t)`` and its two derivatives (Eq. 8).

        Args:
            t: Times [s] from the start, >= 0.
            e0: ``e(0) = theta_d(0) - theta(0)`` [rad].
            de0: ``e'(0) = dtheta_d(0) - dtheta(0)`` [rad/s].

        Returns:
            ``(e, de, dde)`` [rad, rad/s, rad/s^2], arrays shaped like ``t``.
        """
        return error_responses(np.asarray(t, dtype=float), np.array([self.kp]),
                               np.array([self.ki]), np.array([e0]), np.array([de0]))


def homogeneous_response(t: np.ndarray, kp: np.ndarray, ki: np.ndarray,
                         y0: np.ndarray, dy0: np.ndarray, shift: float = 0.0) -> np.ndarray:
    """Solution of ``y'' + kp y' + ki y = 0`` at times ``t`` (rows) per joint (columns).

    ``shift`` returns ``y(t) exp(shift t)`` instead, computed inside the
    exponentials so that neither factor under- or overflows on its own.
    """
    return _combine(_basis(t, kp, ki, shift), y0, dy0)


#: The last basis computed, and what it was computed for: a batch, a sweep or a
#: design asks for the same times and poles again and again, one arm after another.
_LAST_BASIS: list[tuple[tuple[object, ...], np.ndarray, tuple[np.ndarray, ...]]] = []


def _basis(t: np.ndarray, kp: np.ndarray, ki: np.ndarray, shift: float
           ) -> tuple[np.ndarray, ...]:
    """``(C, S, m0, t)``: every solution is ``y0 C + (dy0 - m0 y0) t S`` (read-only arrays).

    The costly part (five transcendental arrays), shared by every initial
    condition, and kept for the next call with the same times and poles.
    """
    key = (t.shape, kp.tobytes(), ki.tobytes(), float(shift))
    last = _LAST_BASIS[0] if _LAST_BASIS else None
    if last is not None and last[0] == key and np.array_equal(last[1], t):
        return last[2]
    basis = _compute_basis(t, kp, ki, shift)
    for arr in basis:
        arr.flags.writeable = False
    _LAST_BASIS[:] = [(key, np.array(t), basis)]
    return basis


def _compute_basis(t: np.ndarray, kp: np.ndarray, ki: np.ndarray, shift: float
                   ) -> tuple[np.ndarray, ...]:
    t = t.reshape(-1, 1)
    m0 = -0.5 * kp
    m = m0 + shift
    d2 = m0 * m0 - ki
    x2 = d2 * t * t  # (d t)^2, signed
    ax = np.sqrt(np.abs(x2))
    d = np.sqrt(np.maximum(d2, 0.0))  # only the real branch uses it
    small = ax < 1e-4
    real = (x2 >= 0) & ~small
    # exp(m t) C(t) and exp(m t) S(t); the real branch as two exponentials so
    # that neither cosh nor sinh overflows for fast poles.
    ep = np.exp((m + d) * t)
    em = np.exp((m - d) * t)
    emt = np.exp(m * t)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(real, 0.5 * (ep + em), emt * np.cos(ax))
        s = np.where(real, 0.5 * (ep - em), emt * np.sin(ax)) / np.where(small, 1.0, ax)
    # Series of cosh/cos and sinh(x)/x, sin(x)/x near 0: exact to round-off there.
    c = np.where(small, emt * (1.0 + x2 / 2.0 + x2 * x2 / 24.0), c)
    s = np.where(small, emt * (1.0 + x2 / 6.0 + x2 * x2 / 120.0), s)
    return c, s, np.array(m0, dtype=float), t.copy()


def _combine(basis: tuple[np.ndarray, ...], y0: np.ndarray, dy0: np.ndarray) -> np.ndarray:
    c, s, m0, t = basis
    return y0 * c + (dy0 - m0 * y0) * t * s


def error_responses(t: np.ndarray, kp: np.ndarray, ki: np.ndarray, e0: np.ndarray,
                    de0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(e, de, dde)`` of Eq. (8) at times ``t`` for per-joint ``kp, ki, e0, de0``."""
    # A derivative of a solution solves the same ODE, from the next derivatives.
    dde0 = -kp * de0 - ki * e0
    ddde0 = -kp * dde0 - ki * de0
    shape = t.shape + kp.shape if kp.size > 1 or t.ndim == 0 else t.shape
    basis = _basis(t, kp, ki, 0.0)
    e = _combine(basis, e0, de0).reshape(shape)
    de = _combine(basis, de0, dde0).reshape(shape)
    dde = _combine(basis, dde0, ddde0).reshape(shape)
    return e, de, dde


def per_joint_surfaces(surfaces: IntegralSlidingSurface | Sequence[IntegralSlidingSurface],
                       n: int) -> list[IntegralSlidingSurface]:
    """One surface per joint: a single surface is repeated ``n`` times.

    Subclasses are refused, not silently reduced to ``(Kp, KI)``: the joint
    loops evaluate ``s = X2 + Kp X1 + KI X0`` in a compiled kernel, so an
    overridden method would never run.

    Raises:
        ParameterError: a list of the wrong length.
        PartError: an item that is not exactly an :class:`IntegralSlidingSurface`.
    """
    items = [surfaces] * n if isinstance(surfaces, IntegralSlidingSurface) else None
    if items is None:
        if isinstance(surfaces, (str, bytes)) or not isinstance(surfaces, Sequence):
            raise PartError("surfaces", surfaces,
                            "an IntegralSlidingSurface or a sequence of them")
        items = list(surfaces)
    if len(items) != n:
        raise ParameterError("surfaces", f"{len(items)} items",
                             f"one IntegralSlidingSurface per joint ({n})")
    for item in items:
        if type(item) is not IntegralSlidingSurface:
            raise PartError("surfaces", item, "IntegralSlidingSurface instances (subclasses "
                            "are not supported: the loop computes s = X2 + Kp X1 + KI X0 "
                            "itself, so an overridden method would be ignored)")
    return items

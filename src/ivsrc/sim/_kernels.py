"""Compiled stage arithmetic of the plant's RK4 step (private; numba).

On a flat configuration space (``nq == nv``) ``pin.integrate`` is an
addition, and the dozen numpy operations of an RK4 step cost more than the
arithmetic they do at arm sizes; each kernel is one compiled loop.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def rk4_stage(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray,
              c: float) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """An RK4 stage state on a flat configuration space: ``(q + c dq, v + c a)``."""
    return q + c * dq, v + c * a


@numba.njit(cache=True)
def rk4_stage_into(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray, c: float,
                   q_out: np.ndarray, v_out: np.ndarray) -> None:  # pragma: no cover - compiled
    """:func:`rk4_stage` written into ``q_out``, ``v_out`` (no arrays allocated)."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + c * dq[i]
        v_out[i] = v[i] + c * a[i]


@numba.njit(cache=True)
def rk4_finish(q: np.ndarray, v: np.ndarray, v2: np.ndarray, v3: np.ndarray, v4: np.ndarray,
               a1: np.ndarray, a2: np.ndarray, a3: np.ndarray, a4: np.ndarray,
               sixth: float) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The RK4 update ``q + dt/6 (v + 2 v2 + 2 v3 + v4)``, ``v + dt/6 (a1 + 2 a2 + 2 a3 + a4)``."""
    return (q + sixth * (v + 2.0 * (v2 + v3) + v4),
            v + sixth * (a1 + 2.0 * (a2 + a3) + a4))


@numba.njit(cache=True)
def exceeds(tau: np.ndarray, limit: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether any ``|tau_i| > limit_i``."""
    for i in range(tau.shape[0]):
        if abs(tau[i]) > limit[i]:
            return True
    return False



@numba.njit(cache=True)
def friction_into(tau: np.ndarray, v: np.ndarray, law: np.ndarray,
                  out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out = tau - b v - c tanh(v / v_c)`` with ``law = [b, c, 1/v_c]`` (rows, per joint)."""
    for i in range(tau.shape[0]):
        out[i] = tau[i] - law[0, i] * v[i] - law[1, i] * np.tanh(v[i] * law[2, i])


@numba.njit(cache=True)
def rk4_stage_friction_into(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray,
                            c: float, tau: np.ndarray, law: np.ndarray,
                            out: np.ndarray) -> None:  # pragma: no cover - compiled
    """An RK4 stage and the torque its bodies feel, into the rows of ``out = [q, v, tau]``.

    One call with few arguments: a compiled call's cost grows with its arguments.
    """
    for i in range(q.shape[0]):
        w = v[i] + c * a[i]
        out[0, i] = q[i] + c * dq[i]
        out[1, i] = w
        out[2, i] = tau[i] - law[0, i] * w - law[1, i] * np.tanh(w * law[2, i])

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



@numba.njit(cache=True, inline="always")
def _joint_friction(tau: float, w: float, b: float, c: float,
                    inv_vc: float) -> float:  # pragma: no cover - compiled
    """``tau - b w - c tanh(w / v_c)``, skipping ``tanh`` where ``c = 0``.

    The same number (subtracting ``0 tanh`` changes nothing), and the common case:
    Panda's URDF friction is viscous only. Scalars only: handing the law's array
    to an inlined helper cost 17 ns an element (measured), the arithmetic 1.
    """
    out = tau - b * w
    if c != 0.0:
        out = out - c * np.tanh(w * inv_vc)
    return out


@numba.njit(cache=True)
def friction_into(tau: np.ndarray, v: np.ndarray, law: np.ndarray,
                  out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out = tau - b v - c tanh(v / v_c)`` with ``law = [b, c, 1/v_c]`` (rows, per joint)."""
    for i in range(tau.shape[0]):
        out[i] = _joint_friction(tau[i], v[i], law[0, i], law[1, i], law[2, i])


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
        out[2, i] = _joint_friction(tau[i], w, law[0, i], law[1, i], law[2, i])


@numba.njit(cache=True)
def batch_friction(tau: np.ndarray, v: np.ndarray, law: np.ndarray,
                   out: np.ndarray) -> None:  # pragma: no cover - compiled
    """:func:`friction_into` for a batch: ``(B, n)`` arrays, one arm per row."""
    for b in range(tau.shape[0]):
        for i in range(tau.shape[1]):
            out[b, i] = _joint_friction(tau[b, i], v[b, i], law[0, i], law[1, i], law[2, i])


@numba.njit(cache=True)
def batch_stage_friction(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray,
                         c: float, tau: np.ndarray, law: np.ndarray, q_out: np.ndarray,
                         v_out: np.ndarray, t_out: np.ndarray) -> None:  # pragma: no cover
    """:func:`rk4_stage_friction_into` for a batch (2-D arrays, one arm per row)."""
    for b in range(q.shape[0]):
        for i in range(q.shape[1]):
            w = v[b, i] + c * a[b, i]
            q_out[b, i] = q[b, i] + c * dq[b, i]
            v_out[b, i] = w
            t_out[b, i] = _joint_friction(tau[b, i], w, law[0, i], law[1, i], law[2, i])


@numba.njit(cache=True)
def batch_finish(q: np.ndarray, v: np.ndarray, v2: np.ndarray, v3: np.ndarray,
                 v4: np.ndarray, a1: np.ndarray, a2: np.ndarray, a3: np.ndarray,
                 a4: np.ndarray, sixth: float) -> None:  # pragma: no cover - compiled
    """:func:`rk4_finish` for a batch, written into ``q`` and ``v`` (2-D, one arm per row)."""
    for i in range(q.shape[0]):
        for b in range(q.shape[1]):
            q[i, b] = q[i, b] + sixth * (v[i, b] + 2.0 * (v2[i, b] + v3[i, b]) + v4[i, b])
            v[i, b] = v[i, b] + sixth * (a1[i, b] + 2.0 * (a2[i, b] + a3[i, b]) + a4[i, b])


@numba.njit(cache=True)
def batch_exceeds(tau: np.ndarray, limit: np.ndarray,
                  ok: np.ndarray) -> None:  # pragma: no cover - compiled
    """``ok[b] = False`` for every arm (row of ``tau``) with some ``|tau_i| > limit_i``."""
    for b in range(tau.shape[0]):
        for i in range(tau.shape[1]):
            if abs(tau[b, i]) > limit[i]:
                ok[b] = False

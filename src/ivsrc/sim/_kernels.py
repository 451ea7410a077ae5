"""Stage arithmetic of the plant's RK4 step, compiled by numba once hot (private; ivsrc._jit).

On a flat configuration space (``nq == nv``) ``pin.integrate`` is an
addition, and the dozen numpy operations of an RK4 step cost more than the
arithmetic they do at arm sizes; each kernel is one compiled loop.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel, register


@kernel()
def rk4_stage(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray,
              c: float) -> tuple[np.ndarray, np.ndarray]:
    """An RK4 stage state on a flat configuration space: ``(q + c dq, v + c a)``."""
    return q + c * dq, v + c * a


@kernel()
def rk4_stage_into(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray, c: float,
                   q_out: np.ndarray, v_out: np.ndarray) -> None:
    """:func:`rk4_stage` written into ``q_out``, ``v_out`` (no arrays allocated)."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + c * dq[i]
        v_out[i] = v[i] + c * a[i]


@kernel()
def rk4_finish(q: np.ndarray, v: np.ndarray, v2: np.ndarray, v3: np.ndarray, v4: np.ndarray,
               a1: np.ndarray, a2: np.ndarray, a3: np.ndarray, a4: np.ndarray,
               sixth: float) -> tuple[np.ndarray, np.ndarray]:
    """The RK4 update ``q + dt/6 (v + 2 v2 + 2 v3 + v4)``, ``v + dt/6 (a1 + 2 a2 + 2 a3 + a4)``."""
    return (q + sixth * (v + 2.0 * (v2 + v3) + v4),
            v + sixth * (a1 + 2.0 * (a2 + a3) + a4))


@kernel()
def exceeds(tau: np.ndarray, limit: np.ndarray) -> bool:
    """Whether any ``|tau_i| > limit_i``."""
    for i in range(tau.shape[0]):
        if abs(tau[i]) > limit[i]:
            return True
    return False



@kernel(inline=True)
def _joint_friction(tau: float, w: float, b: float, c: float,
                    inv_vc: float) -> float:
    """``tau - b w - c tanh(w / v_c)``, skipping ``tanh`` where ``c = 0``.

    The same number (subtracting ``0 tanh`` changes nothing), and the common case:
    Panda's URDF friction is viscous only. Scalars only: handing the law's array
    to an inlined helper cost 17 ns an element (measured), the arithmetic 1.
    """
    out = tau - b * w
    if c != 0.0:
        out = out - c * math.tanh(w * inv_vc)  # libm's, as Python's: the same in both forms
    return out


@kernel()
def friction_into(tau: np.ndarray, v: np.ndarray, law: np.ndarray,
                  out: np.ndarray) -> None:
    """``out = tau - b v - c tanh(v / v_c)`` with ``law = [b, c, 1/v_c]`` (rows, per joint)."""
    for i in range(tau.shape[0]):
        out[i] = _joint_friction(tau[i], v[i], law[0, i], law[1, i], law[2, i])


@kernel()
def rk4_stage_friction_into(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray,
                            c: float, tau: np.ndarray, law: np.ndarray,
                            out: np.ndarray) -> None:
    """An RK4 stage and the torque its bodies feel, into the rows of ``out = [q, v, tau]``.

    One call with few arguments: a compiled call's cost grows with its arguments.
    """
    for i in range(q.shape[0]):
        w = v[i] + c * a[i]
        out[0, i] = q[i] + c * dq[i]
        out[1, i] = w
        out[2, i] = _joint_friction(tau[i], w, law[0, i], law[1, i], law[2, i])


@kernel(eager=True)
def batch_friction(tau: np.ndarray, v: np.ndarray, law: np.ndarray,
                   out: np.ndarray) -> None:
    """:func:`friction_into` for a batch: ``(B, n)`` arrays, one arm per row."""
    for b in range(tau.shape[0]):
        for i in range(tau.shape[1]):
            out[b, i] = _joint_friction(tau[b, i], v[b, i], law[0, i], law[1, i], law[2, i])


@kernel(eager=True)
def batch_stage_friction(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray,
                         c: float, tau: np.ndarray, law: np.ndarray, q_out: np.ndarray,
                         v_out: np.ndarray, t_out: np.ndarray) -> None:
    """:func:`rk4_stage_friction_into` for a batch (2-D arrays, one arm per row)."""
    for b in range(q.shape[0]):
        for i in range(q.shape[1]):
            w = v[b, i] + c * a[b, i]
            q_out[b, i] = q[b, i] + c * dq[b, i]
            v_out[b, i] = w
            t_out[b, i] = _joint_friction(tau[b, i], w, law[0, i], law[1, i], law[2, i])


@kernel(eager=True)
def batch_finish(q: np.ndarray, v: np.ndarray, v2: np.ndarray, v3: np.ndarray,
                 v4: np.ndarray, a1: np.ndarray, a2: np.ndarray, a3: np.ndarray,
                 a4: np.ndarray, sixth: float) -> None:
    """:func:`rk4_finish` for a batch, written into ``q`` and ``v`` (2-D, one arm per row)."""
    for i in range(q.shape[0]):
        for b in range(q.shape[1]):
            q[i, b] = q[i, b] + sixth * (v[i, b] + 2.0 * (v2[i, b] + v3[i, b]) + v4[i, b])
            v[i, b] = v[i, b] + sixth * (a1[i, b] + 2.0 * (a2[i, b] + a3[i, b]) + a4[i, b])


@kernel(eager=True)
def batch_exceeds(tau: np.ndarray, limit: np.ndarray,
                  ok: np.ndarray) -> None:
    """``ok[b] = False`` for every arm (row of ``tau``) with some ``|tau_i| > limit_i``."""
    for b in range(tau.shape[0]):
        for i in range(tau.shape[1]):
            if abs(tau[b, i]) > limit[i]:
                ok[b] = False


@kernel()
def _dry_sweep(a: np.ndarray, r: np.ndarray, t: np.ndarray,
               v: np.ndarray) -> float:
    """One coordinate-descent sweep on ``0.5 v'Av - r'v + sum t_i |v_i|``; the largest change.

    Each joint's exact minimizer with the others held is a soft threshold, so a
    joint whose net impulse is under its friction impulse gets exactly 0.
    """
    n = r.shape[0]
    change = 0.0
    for i in range(n):
        p = r[i]
        for j in range(n):
            if j != i:
                p -= a[i, j] * v[j]
        if p > t[i]:
            new = (p - t[i]) / a[i, i]
        elif p < -t[i]:
            new = (p + t[i]) / a[i, i]
        else:
            new = 0.0
        d = abs(new - v[i]) * a[i, i]
        if d > change:
            change = d
        v[i] = new
    return change


@kernel()
def _dry_polish(a: np.ndarray, r: np.ndarray, t: np.ndarray, v: np.ndarray,
                out: np.ndarray) -> bool:
    """The exact minimizer for ``v``'s stick/slip pattern, into ``out``, if it is consistent.

    Slipping joints keep their direction and carry ``-t_i sign(v_i)``; stuck ones
    stay at 0. Consistent: every slipping joint still moves its way, and every
    stuck joint's impulse is within its friction impulse (the optimality conditions).
    """
    n = r.shape[0]
    idx = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        out[i] = 0.0
        if v[i] != 0.0:
            idx[m] = i
            m += 1
    if m > 0:
        sub = np.empty((m, m))
        rhs = np.empty(m)
        for p in range(m):
            i = idx[p]
            rhs[p] = r[i] - t[i] if v[i] > 0.0 else r[i] + t[i]
            for k in range(m):
                sub[p, k] = a[i, idx[k]]
        x = np.linalg.solve(sub, rhs)
        for p in range(m):
            i = idx[p]
            if x[p] == 0.0 or (x[p] > 0.0) != (v[i] > 0.0):
                return False
            out[i] = x[p]
    for i in range(n):
        if v[i] == 0.0:
            f = -r[i]
            for j in range(n):
                f += a[i, j] * out[j]
            if abs(f) > t[i] * (1.0 + 1e-12):
                return False
    return True


@kernel()
def _dry_solve(a: np.ndarray, r: np.ndarray, t: np.ndarray, v: np.ndarray, scale: float,
               max_sweeps: int) -> int:
    """Sweeps from ``v`` (in place), polished after 1, 2, 4, ... sweeps; the sweeps used.

    Negative: the polish found the exact minimizer; else the sweeps stopped changing
    ``v`` (to 1e-15 of ``scale``) or ran out.
    """
    out = np.empty(r.shape[0])
    check = 1
    for k in range(1, max_sweeps + 1):
        change = _dry_sweep(a, r, t, v)
        if k == check:
            check *= 2
            if _dry_polish(a, r, t, v, out):
                v[:] = out
                return -k
        if change <= 1e-15 * scale:
            return k
    return max_sweeps


@kernel(eager=True)
def dry_friction_step(m: np.ndarray, q: np.ndarray, q1: np.ndarray, v0: np.ndarray,
                      v1: np.ndarray, viscous: np.ndarray, coulomb: np.ndarray, dt: float,
                      max_sweeps: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Implicit viscous and exact dry friction over ``dt`` after the smooth step ``(q1, v1)``.

    The friction torque ``f`` is held over the step and taken at the end velocity:
    ``M (v+ - v1) = dt f`` with ``f_i = -b_i v+_i - c_i sign(v+_i)``, and
    ``|f_i| <= c_i`` where ``v+_i = 0`` (stuck). That is the minimizer of
    ``0.5 v'(M + dt B)v - (M v1)'v + dt sum c_i |v_i|``, strictly convex, found by
    coordinate descent from ``v1`` and polished to the exact stick/slip pattern.
    The position takes the held force's share, ``q+ = q1 + dt/2 (v+ - v1)``, except
    that a joint at rest at both ends of the step has not moved (``q+_i = q_i``: the
    friction that held it cancelled the net torque all along, not on average).

    Args:
        m: ``M(q1)`` (armature included).
        q: The step's start (flat), or zeros with ``q1`` the tangent step (else).
        q1: The smooth step's end (flat), or ``difference(q, q1)`` (else).
        v0: The step's start velocity [rad/s].
        v1: The smooth step's end velocity [rad/s].
        viscous: ``b`` per joint [N m s/rad].
        coulomb: ``c`` per joint [N m].
        dt: The step [s].
        max_sweeps: Most coordinate-descent sweeps.

    Returns:
        ``q+`` (flat; the tangent step from the start else), ``v+``, and the sweeps
        used (negative where the polish made it exact).
    """
    n = v1.shape[0]
    a = m.copy()
    r = np.empty(n)
    t = np.empty(n)
    scale = 0.0
    for i in range(n):
        a[i, i] += dt * viscous[i]
        s = 0.0
        for j in range(n):
            s += m[i, j] * v1[j]
        r[i] = s
        t[i] = dt * coulomb[i]
        scale = max(scale, abs(s) + t[i])
    v = v1.copy()
    used = _dry_solve(a, r, t, v, scale, max_sweeps)
    q_out = np.empty(n)
    for i in range(n):
        if v[i] == 0.0 and v0[i] == 0.0:
            q_out[i] = q[i]
        else:
            q_out[i] = q1[i] + 0.5 * dt * (v[i] - v1[i])
    return q_out, v, used


register(globals())

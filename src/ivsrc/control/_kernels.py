"""Element-wise kernels of the control step, compiled by numba once hot (private; ivsrc._jit).

The control step runs every sample, and at the sizes of robot arms (2-30
joints) numpy's per-call overhead, not arithmetic, dominates it: the
per-joint loop is a dozen element-wise operations. numba compiles each
kernel to one loop over the joints, so the IVSRC step costs little more than
its single ``rnea`` call (benchmarks/README.md). Every operation stays
element-wise, so joints cannot couple through these kernels.
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel, register


@kernel()
def loop_command(x1: np.ndarray, x2: np.ndarray, acc_d: np.ndarray, gains: np.ndarray,
                 half_h: float, state: np.ndarray, out: np.ndarray) -> None:
    """One sample of every joint loop (see :class:`ivsrc.control.loop.LoopBank`).

    ``gains`` rows: ``Kp, KI, kx1, kx2, delta`` and the switching law's code;
    ``state`` rows: ``X0, X1[k-1], s``. ``X0 += h (X1[k-1] + X1[k]) / 2``;
    ``s = X2 + Kp X1 + KI X0``; ``out = ddtheta_d + Kp X2 + KI X1 + term(s)``, the
    paper's term ``kx1 s + kx2 s / (|s| + delta)`` for code 0.
    """
    for i in range(x1.shape[0]):
        out[i] = _joint(x1[i], x2[i], acc_d[i], gains, half_h, state, i)


@kernel()
def loop_command_flat(ref: np.ndarray, theta: np.ndarray, v: np.ndarray, gains: np.ndarray,
                      half_h: float, state: np.ndarray, out: np.ndarray,
                      last: np.ndarray) -> bool:
    """:func:`loop_command` with ``X1 = theta_d - theta`` and ``X2 = dtheta_d - v`` fused in.

    ``ref`` rows: ``theta_d, dtheta_d, ddtheta_d``. For a flat configuration
    space (``nq == nv``), where the configuration is the joint coordinates:
    two numpy calls fewer per sample. The measurement guard is fused in too:
    if any ``theta`` or ``v`` is not finite nothing is written and the
    result is False; otherwise the sample is kept in ``last`` (rows
    ``theta, v``: the last good sample) and the result is True.
    """
    n = theta.shape[0]
    for i in range(n):
        if not (np.isfinite(theta[i]) and np.isfinite(v[i])):
            return False
    for i in range(n):
        last[0, i] = theta[i]
        last[1, i] = v[i]
        out[i] = _joint(ref[0, i] - theta[i], ref[1, i] - v[i], ref[2, i], gains, half_h,
                        state, i)
    return True


@kernel(inline=True)
def _joint(e: float, x2: float, acc_d: float, gains: np.ndarray, half_h: float,
           state: np.ndarray, i: int) -> float:
    kp, ki, kx1, kx2, delta = gains[0, i], gains[1, i], gains[2, i], gains[3, i], gains[4, i]
    state[0, i] += half_h * (state[1, i] + e)
    state[1, i] = e
    si = x2 + kp * e + ki * state[0, i]
    state[2, i] = si
    law = gains[5, i]
    if law == 0.0:  # the paper's (ivsrc.control.switching: the codes)
        return acc_d + kp * x2 + ki * e + kx1 * si + kx2 * si / (abs(si) + delta)
    if law == 1.0:
        return acc_d + kp * x2 + ki * e + (kx1 + kx2 / delta) * si
    if law == 2.0:
        return acc_d + kp * x2 + ki * e + kx1 * si + kx2 * min(1.0, max(-1.0, si / delta))
    return acc_d + kp * x2 + ki * e  # a law computed after the kernel


@kernel(eager=True)
def batch_command(ref: np.ndarray, theta: np.ndarray, v: np.ndarray, gains: np.ndarray,
                  half_h: float, state: np.ndarray, v_prev: np.ndarray, inv_h: float,
                  out: np.ndarray, ok: np.ndarray) -> None:
    """:func:`loop_command_flat` then :func:`acceleration_error` for a batch of arms.

    Row ``b`` of every array is arm ``b``, as one arm's arrays are in the single
    loop: ``ref`` ``(B, 3, n)``, ``gains`` ``(B, 6, n)``, ``state`` ``(B, 3, n)``;
    ``theta``, ``v``, ``v_prev``, ``out`` ``(B, n)``. ``out`` receives
    ``v - (dq - dq_prev) / h`` (the observer's acceleration error). An arm whose
    ``theta`` or ``v`` is not finite is left untouched and ``ok[b]`` becomes False.
    """
    arms, n = theta.shape
    for b in range(arms):
        finite = ok[b]
        for i in range(n):
            if not (np.isfinite(theta[b, i]) and np.isfinite(v[b, i])):
                finite = False
        ok[b] = finite
        if not finite:
            continue
        g, st = gains[b], state[b]
        for i in range(n):
            cmd = _joint(ref[b, 0, i] - theta[b, i], ref[b, 1, i] - v[b, i], ref[b, 2, i],
                         g, half_h, st, i)
            out[b, i] = cmd - (v[b, i] - v_prev[b, i]) * inv_h
            v_prev[b, i] = v[b, i]


@kernel()
def acceleration_error(accel: np.ndarray, dq: np.ndarray, dq_prev: np.ndarray, inv_h: float,
                       out: np.ndarray) -> None:
    """``out = accel - (dq - dq_prev) / h``, then ``dq_prev = dq`` (Eqs. 26-27)."""
    for i in range(dq.shape[0]):
        out[i] = accel[i] - (dq[i] - dq_prev[i]) * inv_h
        dq_prev[i] = dq[i]


@kernel()
def accumulate(tau: np.ndarray, tau_prev: np.ndarray) -> None:
    """``tau += tau_prev``, then ``tau_prev = tau`` (Eq. 25's ``tau(t-h) + ...``, remembered)."""
    for i in range(tau.shape[0]):
        tau[i] += tau_prev[i]
        tau_prev[i] = tau[i]


@kernel(eager=True)
def jerk_phases(local: np.ndarray, begin: np.ndarray, end: np.ndarray, jerk: np.ndarray,
                acc: np.ndarray, vel: np.ndarray, pos: np.ndarray,
                out: np.ndarray) -> None:
    """State of seven-phase constant-jerk profiles at times ``local`` (one segment).

    ``begin``, ``end``, ``jerk``, ``acc``, ``vel``, ``pos``: shape ``(n, 7)``, each
    phase's start and end time, jerk, and the state where it starts. ``out``:
    ``(3, T, n)``, position, velocity and acceleration.
    """
    for k in range(local.shape[0]):
        tk = local[k]
        for i in range(begin.shape[0]):
            ph = 0
            while ph < 6 and tk >= end[i, ph]:
                ph += 1
            dt = tk - begin[i, ph]
            j, a, v, p = jerk[i, ph], acc[i, ph], vel[i, ph], pos[i, ph]
            out[0, k, i] = p + dt * (v + dt * (a / 2 + dt * j / 6))
            out[1, k, i] = v + dt * (a + dt * j / 2)
            out[2, k, i] = a + dt * j


register(globals())

"""The plant and the sampled closed loop.

The plant is Pinocchio's ABA on the *true* model. The controller's torque is
held over each sample (zero-order hold) and the state is integrated between
samples by fixed-step Runge-Kutta 4 with ``substeps`` steps per sample; the
configuration moves through ``pin.integrate``, so continuous joints (whose
configuration is ``(cos, sin)``) work. With the torque constant over the
step, ABA is smooth in the state and RK4's error is ``O(dt^5)`` per step.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from . import _kernels, _validate
from .controller import Controller
from .errors import ParameterError
from .parameters import ParameterSet, build_model
from .result import SimulationResult
from .robot import Robot

__all__ = ["Plant", "simulate"]


class Plant:
    """The simulated arm: forward dynamics (ABA) of the true model.

    Args:
        robot: The robot.
        parameters: True parameters (default: the URDF's).
    """

    def __init__(self, robot: Robot, parameters: ParameterSet | None = None) -> None:
        self.robot = robot
        self.parameters = parameters or ParameterSet()
        self.model = build_model(robot, self.parameters)
        self.data = self.model.createData()
        self._flat = self.model.nq == self.model.nv

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Forward dynamics ``ddq = ABA(q, v, tau)`` [rad/s^2]."""
        return pin.aba(self.model, self.data, q, v, tau)

    def rk4(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float
            ) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of length ``dt`` [s] under constant torque ``tau``."""
        m, d, aba = self.model, self.data, pin.aba
        half = 0.5 * dt
        if self._flat:
            # nq == nv: pin.integrate is an addition, and the stage arithmetic
            # runs in compiled kernels (four calls instead of a dozen numpy ops).
            stage = _kernels.rk4_stage
            a1 = aba(m, d, q, v, tau)
            q2, v2 = stage(q, v, v, a1, half)
            a2 = aba(m, d, q2, v2, tau)
            q3, v3 = stage(q, v, v2, a2, half)
            a3 = aba(m, d, q3, v3, tau)
            q4, v4 = stage(q, v, v3, a3, dt)
            a4 = aba(m, d, q4, v4, tau)
            return _kernels.rk4_finish(q, v, v2, v3, v4, a1, a2, a3, a4, dt / 6.0)
        integ = pin.integrate
        a1 = aba(m, d, q, v, tau)
        v2 = v + half * a1
        a2 = aba(m, d, integ(m, q, half * v), v2, tau)
        v3 = v + half * a2
        a3 = aba(m, d, integ(m, q, half * v2), v3, tau)
        v4 = v + dt * a3
        a4 = aba(m, d, integ(m, q, dt * v3), v4, tau)
        sixth = dt / 6.0
        return (integ(m, q, sixth * (v + 2.0 * (v2 + v3) + v4)),
                v + sixth * (a1 + 2.0 * (a2 + a3) + a4))


def simulate(plant: Plant, controller: Controller, q0: _validate.ArrayLike, duration: float,
             *, v0: _validate.ArrayLike | None = None, substeps: int = 1,
             progress: Callable[[int, int], None] | None = None,
             settings: dict | None = None) -> SimulationResult:
    """Run the sampled closed loop.

    Args:
        plant: The true arm.
        controller: Any :class:`~ivsrc.controller.Controller` with sample time ``h``.
        q0: Initial joint coordinates [rad], one per controlled joint.
        duration: Simulated time [s], > 0; rounded to a whole number of samples.
        v0: Initial velocities [rad/s] (default zero).
        substeps: RK4 steps per sample, >= 1.
        progress: Called as ``progress(k, K)`` every 100 samples.
        settings: Extra entries recorded in the result's ``settings``.

    Returns:
        The :class:`~ivsrc.result.SimulationResult`, with ``q_pred`` from
        ``controller.prediction`` (``q_pred = q`` where there is none).
    """
    robot = plant.robot
    n = robot.nv
    angles0 = _validate.vector("q0", q0, n, unit="rad")
    vel0 = np.zeros(n) if v0 is None else _validate.vector("v0", v0, n, unit="rad/s")
    duration = _validate.scalar("duration", duration, unit="s", low=0.0)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ParameterError("substeps", substeps, "an integer >= 1")
    h = controller.h
    samples = max(1, int(round(duration / h)))
    dt = h / substeps

    q = robot.configuration(angles0)
    v = vel0.copy()
    controller.reset(q, v)
    cont = robot.continuous
    flat = robot.model.nq == robot.model.nv

    t = np.arange(samples + 1) * h
    Q = np.empty((samples + 1, n))
    V = np.empty((samples + 1, n))
    TAU = np.empty((samples + 1, n))
    S = np.full((samples + 1, n), np.nan)
    has_s = controller.surface_values is not None
    rk4 = plant.rk4
    ang = angles0.copy()
    for k in range(samples + 1):
        if flat:
            Q[k] = q
        else:
            raw = robot.angles(q)
            # Unwrap continuous joints against the previous sample.
            ang[cont] += (raw[cont] - ang[cont] + math.pi) % (2 * math.pi) - math.pi
            ang[~cont] = raw[~cont]
            Q[k] = ang
        V[k] = v
        tau = controller.step(float(t[k]), q, v)
        TAU[k] = tau
        if has_s:
            S[k] = controller.surface_values
        if k == samples:
            break
        for _ in range(substeps):
            q, v = rk4(q, v, tau, dt)
        if progress is not None and k % 100 == 0:
            progress(k, samples)
    if not (np.all(np.isfinite(Q)) and np.all(np.isfinite(V))):
        raise ParameterError("simulation", "non-finite state",
                             "finite: the closed loop diverged (try a smaller h or gains)")
    pred = controller.prediction(t)
    target = np.array(controller.target, dtype=float)
    if pred is None:
        q_pred, v_pred = Q.copy(), V.copy()
    else:
        q_pred, v_pred, target = pred.q, pred.v, pred.target.copy()
        if cont.any():
            # The prediction lives in atan2's (-pi, pi]; the record starts at q0.
            shift = 2 * math.pi * np.round((Q[0, cont] - q_pred[0, cont]) / (2 * math.pi))
            q_pred[:, cont] += shift
            target[cont] += shift
    info = {"h": h, "duration": float(samples * h), "substeps": substeps,
            "q0": angles0.tolist(), "target": np.asarray(controller.target).tolist()}
    info.update(settings or {})
    return SimulationResult(t=t, q=Q, v=V, tau=TAU, s=S, q_pred=q_pred, v_pred=v_pred,
                            target=target,
                            joint_names=robot.joint_names, settings=info)

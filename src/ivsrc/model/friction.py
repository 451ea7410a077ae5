"""Joint friction as a law of the velocity: viscous ``b v`` plus Coulomb ``c`` (regularised).

The true arm's friction is the plant's business (``ivsrc.sim.dry_friction``
makes Coulomb friction exact); this is the law as a function, for what needs
the friction torque at a given velocity: the feasibility check along the
predicted motion, and the controller feeding its nominal model's friction
forward from the measured velocity.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["friction_torque", "model_friction"]


def friction_torque(viscous: np.ndarray, coulomb: np.ndarray, v: np.ndarray,
                    coulomb_velocity: float) -> np.ndarray:
    """Joint friction ``b v + c tanh(v / v_c)`` [N m] at velocity ``v`` [rad/s] (it opposes ``v``).

    Args:
        viscous: ``b`` [N m s/rad] per joint.
        coulomb: ``c`` [N m] per joint.
        v: Velocities [rad/s], shape ``(nv,)`` or ``(T, nv)``.
        coulomb_velocity: ``v_c`` [rad/s], >= 0; 0 is dry friction's ``c sign(v)``
            (the ``v_c -> 0`` limit, 0 at rest).
    """
    v = np.asarray(v, dtype=float)
    if coulomb_velocity == 0.0:
        return viscous * v + coulomb * np.sign(v)
    return viscous * v + coulomb * np.tanh(v / coulomb_velocity)


def model_friction(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """A Pinocchio model's ``(damping, friction)`` per degree of freedom, as new arrays."""
    return np.array(model.damping, dtype=float), np.array(model.friction, dtype=float)

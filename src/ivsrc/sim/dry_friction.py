"""Dry (Coulomb) friction as a constraint on each joint: exact stick and slip, no stiffness.

The Pinocchio plant's default friction step (``friction_model="exact"``).
After the smooth step (RK4 of the frictionless dynamics over the sample), the
joint friction torque ``f`` is held over the step and taken at its end
velocity, as a time-stepping scheme does with contact (Moreau, Stewart and
Trinkle)::

    M(q1) (v+ - v1) = dt f,   f_i = -b_i v+_i - c_i sign(v+_i),   |f_i| <= c_i where v+_i = 0

with viscous ``b`` [N m s/rad] and Coulomb ``c`` [N m] per joint (the URDF's
``<dynamics damping friction>``, Pinocchio's ``model.damping`` and
``model.friction``), rotor inertia inside ``M`` (``model.armature``, as
Pinocchio's CRBA adds it). A joint at rest whose net torque stays under its
friction level stays exactly at rest; a slipping one feels exactly ``c``;
the viscous part is implicit. Neither has a stiffness limit, so one step per
sample suffices however light the link (the regularised ``tanh`` law needs
up to thousands of RK4 sub-steps there, :doc:`docs/friction.md </friction>`).

``v+`` is the minimizer of the strictly convex
``0.5 v'(M + dt B)v - (M v1)'v + dt sum_i c_i |v_i|``: the primal of the box
problem Pinocchio's joint friction constraints pose
(``JointFrictionConstraintModel``, its impulses boxed in ``[-c, c]``, solved
by ``PGSConstraintSolver`` on the Delassus operator ``dt (M + dt B)^-1``).
It is solved in one compiled kernel (coordinate descent, each step a soft
threshold, then an exact solve for the stick/slip pattern found), because a
sample's Python calls to the Pinocchio solver cost more than the frictionless
sample itself; ``tests/test_dry_friction.py`` checks the two agree to 1e-9 and
``benchmarks/friction_step.py`` measures both.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .. import _validate
from . import _kernels

__all__ = ["DryFriction", "MAX_SWEEPS", "pinocchio_pgs"]

#: Most coordinate-descent sweeps of one friction step (the polish usually ends it
#: after one to a few).
MAX_SWEEPS = 10_000


class DryFriction:
    """The friction step of one true model (viscous ``b``, Coulomb ``c`` per joint).

    Args:
        model: The true model (its CRBA gives ``M``, armature included).
        viscous: ``b`` [N m s/rad] per joint, >= 0 (one value or one per joint).
        coulomb: ``c`` [N m] per joint, >= 0 (one value or one per joint).

    Attributes:
        worst_sweeps: Most sweeps a step has needed so far (a step ended by the
            polish counts its sweeps before it).

    Raises:
        PartError: ``model`` is not a ``pinocchio.Model``.
        ParameterError: ``viscous`` or ``coulomb`` not finite numbers >= 0 (text, flags
            and None refused; a :class:`~ivsrc.errors.ShapeError` for the wrong length).
    """

    def __init__(self, model: pin.Model, viscous: np.ndarray, coulomb: np.ndarray) -> None:
        _validate.instance("model", model, pin.Model, "a pinocchio.Model (the true model)")
        self.model = model
        self.data = model.createData()
        self.viscous, self.coulomb = _friction(model, viscous, coulomb)
        self.flat = model.nq == model.nv
        self.worst_sweeps = 0

    def after(self, q: np.ndarray, v0: np.ndarray, q1: np.ndarray, v1: np.ndarray,
              dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q+, v+)``: friction over ``dt`` [s] after the smooth step ``(q, v0) -> (q1, v1)``."""
        m = pin.crba(self.model, self.data, q1)
        if self.flat:
            out, v, used = _kernels.dry_friction_step(m, q, q1, v0, v1, self.viscous,
                                                      self.coulomb, dt, MAX_SWEEPS)
        else:
            tangent = pin.difference(self.model, q, q1)
            out, v, used = _kernels.dry_friction_step(m, np.zeros_like(v1), tangent, v0, v1,
                                                      self.viscous, self.coulomb, dt, MAX_SWEEPS)
            out = pin.integrate(self.model, q, out)
        if abs(used) > self.worst_sweeps:
            self.worst_sweeps = abs(used)
        return out, v


def pinocchio_pgs(model: pin.Model, q1: np.ndarray, v1: np.ndarray, viscous: np.ndarray,
                  coulomb: np.ndarray, dt: float, *, tolerance: float = 1e-14,
                  max_iterations: int = 100_000) -> np.ndarray:
    """``v+`` of the same step by Pinocchio's joint friction constraint and PGS solver.

    The reference the kernel is checked against (and timed against): the joints
    with ``c > 0`` carry a ``JointFrictionConstraintModel`` boxed in ``[-c, c]``,
    the Delassus operator is ``dt (M + dt B)^-1``, and the free velocity is
    ``(M + dt B)^-1 M v1``.

    Args:
        model: The true model.
        q1: Configuration (length ``nq``) after the smooth step.
        v1: Velocity [rad/s] (length ``nv``) after the smooth step.
        viscous: ``b`` [N m s/rad] per joint, >= 0.
        coulomb: ``c`` [N m] per joint, >= 0.
        dt: Step [s], > 0.
        tolerance: PGS's absolute and relative tolerances, > 0.
        max_iterations: Most PGS iterations, >= 1.

    Raises:
        PartError: ``model`` is not a ``pinocchio.Model``.
        ParameterError: an argument out of its range or of the wrong length.
    """
    _validate.instance("model", model, pin.Model, "a pinocchio.Model (the true model)")
    q1 = _validate.vector("q1", q1, model.nq)
    v1 = _validate.vector("v1", v1, model.nv, unit="rad/s")
    viscous, coulomb = _friction(model, viscous, coulomb)
    dt = _validate.scalar("dt", dt, unit="s", low=0.0)
    tolerance = _validate.scalar("tolerance", tolerance, low=0.0)
    max_iterations = _validate.integer("max_iterations", max_iterations, low=1)
    data = model.createData()
    m = pin.crba(model, data, q1)
    a = m + dt * np.diag(viscous)
    free = np.linalg.solve(a, m @ v1)
    rows = np.flatnonzero(coulomb > 0)
    if rows.size == 0:
        return free
    joints = [j for j in range(1, model.njoints)
              if model.nvs[j] == 1 and model.idx_vs[j] in set(rows.tolist())]
    # The bounds are given for every degree of freedom, the active joints' are used.
    cm = pin.JointFrictionConstraintModel(model, pin.StdVec_Index(joints), -coulomb, coulomb)
    models = pin.StdVec_ConstraintModel()
    models.append(pin.ConstraintModel(cm))
    datas = pin.StdVec_ConstraintData()
    datas.append(pin.ConstraintData(cm.createData()))
    select = np.eye(model.nv)[rows]
    delassus = pin.DelassusOperatorDense(dt * select @ np.linalg.solve(a, select.T))
    settings = pin.PGSSolverSettings()
    settings.max_iterations = max_iterations
    for name in ("absolute_feasibility_tol", "absolute_complementarity_tol",
                 "relative_feasibility_tol", "relative_complementarity_tol"):
        setattr(settings, name, tolerance)
    result = pin.PGSSolverResult()
    pin.PGSConstraintSolver(rows.size).solve(delassus, select @ free, models, datas, settings,
                                             result)
    impulses = np.array(result.retrieveConstraintImpulses(), dtype=float).ravel()
    return free + dt * np.linalg.solve(a, select.T @ impulses)


def _friction(model: pin.Model, viscous: object, coulomb: object) -> tuple[np.ndarray, np.ndarray]:
    """``(b, c)`` per joint: finite, >= 0, one value for all or one per joint."""
    return (_validate.vector("viscous", viscous, model.nv, unit="N m s/rad", broadcast=True,
                        low=0.0, low_open=False),
            _validate.vector("coulomb", coulomb, model.nv, unit="N m", broadcast=True, low=0.0,
                        low_open=False))

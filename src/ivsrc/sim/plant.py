"""The plant: the simulated arm, Pinocchio's ABA on the true model.

The controller's torque is held over each sample (zero-order hold) and the
state is integrated between samples by fixed-step Runge-Kutta 4; the
configuration moves through ``pin.integrate``, so continuous joints (whose
configuration is ``(cos, sin)``) work. With the torque constant over the
step, ABA is smooth in the state and RK4's error is ``O(dt^5)`` per step.

Joint friction (the parameter set's, by default the URDF's ``<dynamics
damping friction>``) has two laws. By default (``friction_model="exact"``)
Coulomb friction is a constraint on each joint, applied after each RK4 step of
the frictionless dynamics with the viscous part implicit in the same step:
exact stick and slip, no stiffness, no sub-steps (:mod:`ivsrc.sim.dry_friction`).
A viscous-only arm, and ``friction_model="tanh"``, act on every RK4 stage::

    tau_joint = tau - b v - c tanh(v / v_c)

with viscous ``b`` [N m s/rad], Coulomb ``c`` [N m] and the regularization
velocity ``v_c`` [rad/s] (:data:`COULOMB_VELOCITY`): ``tanh`` replaces the
sign of ``v``, which has no value at rest, by a smooth curve that reaches
76 % of ``c`` at ``|v| = v_c``. Near rest that is a viscous slope ``c/v_c``,
stiff on a light link, so the plant splits each step into as many RK4
sub-steps as keep ``dt x rate <= STIFF_STEP`` (``rate``: the largest
eigenvalue of ``M^-1 diag(b + c / v_c)``, sampled over the joint ranges);
:doc:`docs/friction.md </friction>` gives the accuracy this buys. Rotor
inertia (``model.armature``) is part of Pinocchio's ABA itself.

A second engine (MuJoCo) is one subclass of :class:`Plant`; a plant whose
parameters change during the motion is :class:`~ivsrc.sim.switched.SwitchedPlant`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np
import pinocchio as pin

from .. import _validate
from .._choices import COULOMB_VELOCITY as COULOMB_VELOCITY
from .._choices import DEFAULT_FRICTION_MODEL, FRICTION_MODELS
from .._linalg import generalized_eigvalsh
from ..errors import ParameterError, ShapeError
from ..model.friction import friction_torque as friction_torque
from ..model.parameters import ParameterSet, build_model
from ..model.robot import Robot
from . import _kernels
from .dry_friction import DryFriction

__all__ = ["Plant", "PlantState", "PlantSpec", "PinocchioPlant", "PinocchioPlantSpec",
           "COULOMB_VELOCITY", "STIFF_STEP", "friction_torque", "check_state"]

#: Largest ``dt x rate`` of one RK4 sub-step on the friction's stiff mode (RK4 is
#: stable to 2.78 on a real eigenvalue; ``rate`` over-estimates the stiff mode, and
#: on two_link at 2.0 the motion differs from one 40x finer by 3e-7 deg, docs/friction.md).
STIFF_STEP = 2.0
#: Most RK4 sub-steps one plant step may need (friction stiffer than this is refused).
MAX_SUBSTEPS = 2000
#: Stiffness rates computed so far, by robot, parameters and v_c (66 mass matrices each:
#: a plant made anew for every run of one arm should not pay for them again).
_RATES: dict[tuple[object, ...], float] = {}
_MAX_RATES = 256
#: Random configurations (and a seed) at which the mass matrix's smallest eigenvalue is sampled.
_INERTIA_SAMPLES, _INERTIA_SEED = 64, 0


def _friction_model(name: str, value: object) -> str:
    if value not in FRICTION_MODELS:
        raise ParameterError(name, value, " or ".join(repr(m) for m in FRICTION_MODELS)
                             + " (dry friction as a constraint, or the regularised tanh law)")
    return str(value)


class PlantState(NamedTuple):
    """A plant's state: the configuration ``q`` (length ``nq``), the velocity ``v`` [rad/s]."""

    q: np.ndarray
    v: np.ndarray


#: ``PlantState`` from a ``(q, v)`` tuple at a tuple's cost (the step's hot path).
_state = tuple.__new__
#: What :meth:`PinocchioPlant._check` is given for ``dt`` where there is no step.
_NO_STEP = object()


def check_state(name: str, state: object, robot: Robot) -> PlantState:
    """A plant's state, checked where it first comes out: ``(q, v)`` of the robot's sizes, finite.

    Raises:
        PartError: naming the plant and what it returned.
    """
    model = robot.model
    return PlantState(*_validate.joint_state(name, state, model.nq, model.nv, "a plant", "step"))


class Plant(ABC):
    """The simulated arm (an extension point of the loop).

    Attributes:
        robot: The robot whose configuration and velocity the plant's state is.
    """

    robot: Robot

    @abstractmethod
    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> PlantState:
        """The state ``(q, v)`` after ``dt`` [s] under the constant torque ``tau`` [N m]."""

    def sample(self, t: float) -> None:  # noqa: B027 - optional hook, no-op default
        """Called at every sample time ``t`` [s], before that sample's steps.

        A plant whose parameters change during the motion switches here (at
        the sample boundary); the simulator calls it only when a subclass
        overrides it.
        """

    def reset(self) -> None:  # noqa: B027 - optional hook, no-op default
        """Prepare for a new motion (called by the simulator before the first sample)."""

    def substeps(self, dt: float) -> int:
        """Integration steps the plant takes inside one ``step`` of ``dt`` [s] (for work bounds)."""
        return 1


class PlantSpec(ABC):
    """How a scenario makes its plant for a true arm (an extension point).

    Attributes:
        kind: The plant's name in a scenario file.
    """

    kind: ClassVar[str] = ""

    @abstractmethod
    def build(self, robot: Robot, truth: ParameterSet) -> Plant:
        """The plant of ``robot`` with the true parameters ``truth``."""


@dataclass(frozen=True)
class PinocchioPlantSpec(PlantSpec):
    """Pinocchio's ABA with ivsrc's RK4 (:class:`PinocchioPlant`), the default plant.

    Attributes:
        coulomb_velocity: Regularization velocity ``v_c`` of the ``tanh`` law [rad/s], > 0.
        friction_model: ``"exact"`` (dry friction as a constraint,
            :mod:`ivsrc.sim.dry_friction`) or ``"tanh"`` (regularised, sub-stepped).
    """

    kind: ClassVar[str] = "pinocchio"
    coulomb_velocity: float = COULOMB_VELOCITY
    friction_model: str = DEFAULT_FRICTION_MODEL

    def __post_init__(self) -> None:
        object.__setattr__(self, "coulomb_velocity", _validate.scalar(
            "plant.coulomb_velocity", self.coulomb_velocity, unit="rad/s", low=0.0))
        _friction_model("plant.friction_model", self.friction_model)

    def build(self, robot: Robot, truth: ParameterSet) -> PinocchioPlant:
        """A :class:`PinocchioPlant`."""
        return PinocchioPlant(robot, truth, coulomb_velocity=self.coulomb_velocity,
                              friction_model=self.friction_model)


class PinocchioPlant(Plant):
    """The simulated arm: forward dynamics (ABA) of the true model, integrated by RK4.

    Args:
        robot: The robot.
        parameters: True parameters (default: the URDF's, friction included).
        coulomb_velocity: Regularization velocity ``v_c`` of the ``tanh`` law [rad/s], > 0.
        friction_model: ``"exact"``: Coulomb friction as a constraint after each RK4
            step (:class:`~ivsrc.sim.dry_friction.DryFriction`, viscous implicit in it);
            ``"tanh"``: ``c tanh(v / v_c)`` and ``b v`` at every RK4 stage, sub-stepped.
            Without Coulomb friction both are the same step.

    Attributes:
        dry: The friction step under dry friction (None: the stage law, or none).
    """

    def __init__(self, robot: Robot, parameters: ParameterSet | None = None, *,
                 coulomb_velocity: float = COULOMB_VELOCITY,
                 friction_model: str = DEFAULT_FRICTION_MODEL) -> None:
        parameters = ParameterSet() if parameters is None else parameters
        _validate.instance("robot", robot, Robot, "an ivsrc.Robot (load_robot)")
        _validate.instance("parameters", parameters, ParameterSet, "an ivsrc.ParameterSet")
        self.robot = robot
        self.parameters = parameters
        self.coulomb_velocity = _validate.scalar("coulomb_velocity", coulomb_velocity,
                                                 unit="rad/s", low=0.0)
        self.friction_model = _friction_model("friction_model", friction_model)
        self.model = build_model(robot, self.parameters)
        self.data = self.model.createData()
        self._flat = self.model.nq == self.model.nv
        nv = self.model.nv
        # The shapes step's arguments must have, compared every step (a tuple compare).
        self._q_shape, self._v_shape = (self.model.nq,), (nv,)
        # The three RK4 stage states, reused every step (the returned state is new).
        self._stages = ([(np.empty(nv), np.empty(nv)) for _ in range(3)]
                        if self._flat else None)
        self.viscous = np.array(self.model.damping, dtype=float)
        self.coulomb = np.array(self.model.friction, dtype=float)
        self._inv_vc = 1.0 / self.coulomb_velocity
        self._has_friction = bool(self.viscous.any() or self.coulomb.any())
        # Friction law rows [b, c, 1/v_c], the first stage's torque, and the three
        # stage states [q, v, tau] (rows), reused by the friction kernels.
        self._law = np.array([self.viscous, self.coulomb, np.full(nv, self._inv_vc)])
        self._tau1 = np.empty(nv)
        self._fstages = [np.empty((3, nv)) for _ in range(3)]
        self._frows = [tuple(buf) for buf in self._fstages]
        self.stiffness_rate = 0.0
        self._splits: dict[float, int] = {}
        self.dry: DryFriction | None = None
        if self.friction_model == "exact" and self.coulomb.any():
            # Dry friction as a constraint: one friction step per plant step, no sub-steps.
            self.dry = DryFriction(self.model, self.viscous, self.coulomb)
            self.step = self._dry_step  # type: ignore[method-assign]
            return
        if self._has_friction:
            # The robot's identity holds the pose the other joints are locked at: two
            # reductions of one URDF locked elsewhere are different arms.
            key = (robot.identity, repr(parameters), self.coulomb_velocity)
            rate = _RATES.get(key)
            if rate is None:
                if len(_RATES) > _MAX_RATES:
                    _RATES.clear()
                rate = _RATES[key] = self._stiffness_rate()
            self.stiffness_rate = rate
        if not self._has_friction:
            # The frictionless step is the hot path: bound here, it costs no extra call.
            self.step = self._rk4  # type: ignore[method-assign]

    @property
    def has_friction(self) -> bool:
        """Whether any joint has viscous or Coulomb friction."""
        return self._has_friction

    @property
    def friction_law(self) -> np.ndarray | None:
        """Rows ``[b, c, 1/v_c]`` per joint of the RK4 stages' friction law, or None.

        None without friction and under dry friction (:attr:`dry`), whose step is not
        a law of the stage state.
        """
        return self._law if self._has_friction and self.dry is None else None

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """Friction torque [N m] of a joint moving at ``v`` [rad/s] (it opposes ``v``).

        ``b v + c tanh(v / v_c)`` under the ``tanh`` law, ``b v + c sign(v)`` under dry
        friction (at rest it is whatever holds the joint, up to ``c``: 0 here).
        """
        vc = 0.0 if self.dry is not None else self.coulomb_velocity
        return friction_torque(self.viscous, self.coulomb, v, vc)

    def _stiffness_rate(self) -> float:
        """The friction's fastest mode [1/s]: the largest eigenvalue of ``M(q)^-1 B`` seen.

        ``B = diag(b + c / v_c)`` is the friction's slope at rest; the generalized
        eigenvalues of ``(B, M)`` over the sampled configurations bound the rate of
        the stiff mode, and friction on a heavy joint does not count as if it sat on
        the lightest one.
        """
        robot, model, data = self.robot, self.model, self.data
        lo = np.maximum(robot.lower_limits, -np.pi)
        hi = np.minimum(robot.upper_limits, np.pi)
        rng = np.random.default_rng(_INERTIA_SEED)
        thetas = [robot.theta_ref, np.zeros(robot.nv),
                  *rng.uniform(lo, hi, size=(_INERTIA_SAMPLES, robot.nv))]
        slope = np.diag(self.viscous + self.coulomb * self._inv_vc)
        rate = 0.0
        for th in thetas:
            m = pin.crba(model, data, robot.configuration(th))
            m = 0.5 * (m + m.T)
            rate = max(rate, float(generalized_eigvalsh(slope, m)[-1]))
        return rate

    def substeps(self, dt: float) -> int:
        """RK4 sub-steps this plant takes in a step of ``dt`` [s] (1 without a stiff law).

        Raises:
            ParameterError: ``dt`` is not a real number > 0, or friction too stiff for
                :data:`MAX_SUBSTEPS` sub-steps.
        """
        dt = _validate.scalar("dt", dt, unit="s", low=0.0)
        if not self._has_friction or self.dry is not None:
            return 1
        split = self._splits.get(dt)
        if split is None:
            need = dt * self.stiffness_rate / STIFF_STEP
            if not need <= MAX_SUBSTEPS:
                raise ParameterError(
                    "friction", f"a stiffness rate of {self.stiffness_rate:.3g} 1/s",
                    f"soft enough for at most {MAX_SUBSTEPS} RK4 sub-steps in a step of {dt:g} s "
                    f"(it needs {need:.3g}): " + (
                        "smaller viscous or coulomb, or a larger coulomb_velocity"
                        if self.coulomb.any() else "a smaller viscous friction or h"))
            split = max(1, int(np.ceil(need)))
            self._splits[dt] = split
        return split

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Forward dynamics ``ddq = ABA(q, v, tau)`` [rad/s^2].

        Raises:
            ParameterError: ``q``, ``v`` or ``tau`` is not a numpy array of the model's
                size (a :class:`~ivsrc.errors.ShapeError` for the wrong shape).
        """
        self._check(q, v, tau)
        return pin.aba(self.model, self.data, q, v, tau)

    def _check(self, q: object, v: object, tau: object, dt: object = _NO_STEP) -> None:
        """Name the first of ``q``, ``v``, ``tau`` that is not an array of its shape, or ``dt``.

        The steps compare the shapes (and ``dt > 0``) inline, about 0.1 us a step;
        only a wrong argument comes here to find which it is (``dt`` if one is given).

        Raises:
            ParameterError: naming it (a :class:`~ivsrc.errors.ShapeError` for an array of
                another shape).
        """
        for name, value, shape, what in (("q", q, self._q_shape, "the configuration"),
                                         ("v", v, self._v_shape, "the velocity [rad/s]"),
                                         ("tau", tau, self._v_shape, "the torque [N m]")):
            if not isinstance(value, np.ndarray):
                raise ParameterError(name, value, f"a numpy array of shape {shape} ({what})")
            if value.shape != shape:
                raise ShapeError(name, shape, value.shape)
        if dt is not _NO_STEP:
            _validate.scalar("dt", dt, unit="s", low=0.0)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> PlantState:
        """The state after ``dt`` [s] under constant ``tau``: RK4, sub-stepped under friction.

        (Without friction, ``__init__`` binds ``_rk4`` here instead, and under dry
        friction ``_dry_step``.)

        Raises:
            ParameterError: ``q``, ``v`` or ``tau`` is not a numpy array of the model's
                size (a :class:`~ivsrc.errors.ShapeError` for the wrong shape), or ``dt``
                is not > 0.
        """
        try:  # inline, not a call (as in _rk4)
            if q.shape != self._q_shape or v.shape != self._v_shape \
                    or tau.shape != self._v_shape or not dt > 0.0:
                self._check(q, v, tau, dt)
        except (AttributeError, TypeError):  # not an array, or dt not a number
            self._check(q, v, tau, dt)
        split = self._splits.get(dt) or self.substeps(dt)
        small = dt / split
        if not self._flat:
            for _ in range(split):
                q, v = self._rk4_general(q, v, tau, small)
            return PlantState(q, v)
        # Friction at every stage, in compiled kernels writing into reused rows.
        m, d, aba = self.model, self.data, pin.aba
        half, sixth = 0.5 * small, small / 6.0
        law, t1, stage, finish = self._law, self._tau1, _kernels.rk4_stage_friction_into, \
            _kernels.rk4_finish
        s2, s3, s4 = self._fstages
        (q2, v2, t2), (q3, v3, t3), (q4, v4, t4) = self._frows
        for _ in range(split):
            _kernels.friction_into(tau, v, law, t1)
            a1 = aba(m, d, q, v, t1)
            stage(q, v, v, a1, half, tau, law, s2)
            a2 = aba(m, d, q2, v2, t2)
            stage(q, v, v2, a2, half, tau, law, s3)
            a3 = aba(m, d, q3, v3, t3)
            stage(q, v, v3, a3, small, tau, law, s4)
            a4 = aba(m, d, q4, v4, t4)
            q, v = finish(q, v, v2, v3, v4, a1, a2, a3, a4, sixth)
        return PlantState(q, v)

    def _dry_step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float
                  ) -> PlantState:
        """RK4 of the frictionless dynamics over ``dt`` [s], then the friction step."""
        q1, v1 = self._rk4(q, v, tau, dt)
        return PlantState(*self.dry.after(q, v, q1, v1, dt))  # type: ignore[union-attr]

    def _rk4(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> PlantState:
        """One RK4 step of length ``dt`` [s] under constant torque ``tau``, no friction.

        The frictionless plant's :meth:`step` (and the dry one's first part): its
        arguments are checked as :meth:`step` checks them.
        """
        try:  # inline, not a call: this is the frictionless plant's whole step
            if q.shape != self._q_shape or v.shape != self._v_shape \
                    or tau.shape != self._v_shape or not dt > 0.0:
                self._check(q, v, tau, dt)
        except (AttributeError, TypeError):  # not an array, or dt not a number
            self._check(q, v, tau, dt)
        m, d, aba = self.model, self.data, pin.aba
        half = 0.5 * dt
        if self._stages is not None:
            # nq == nv: pin.integrate is an addition, and the stage arithmetic
            # runs in compiled kernels writing into reused buffers (an allocating
            # kernel costs 1.2 us a call on Panda, this one 0.5).
            stage = _kernels.rk4_stage_into
            (q2, v2), (q3, v3), (q4, v4) = self._stages
            a1 = aba(m, d, q, v, tau)
            stage(q, v, v, a1, half, q2, v2)
            a2 = aba(m, d, q2, v2, tau)
            stage(q, v, v2, a2, half, q3, v3)
            a3 = aba(m, d, q3, v3, tau)
            stage(q, v, v3, a3, dt, q4, v4)
            a4 = aba(m, d, q4, v4, tau)
            return _state(PlantState, _kernels.rk4_finish(q, v, v2, v3, v4, a1, a2, a3, a4,
                                                          dt / 6.0))
        return self._rk4_general(q, v, tau, dt)

    def _rk4_general(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float
                     ) -> PlantState:
        """One RK4 step through ``pin.integrate`` (any joint), the stage friction law at each."""
        m, d, aba, integ = self.model, self.data, pin.aba, pin.integrate
        half = 0.5 * dt
        f = self.friction_torque if self.friction_law is not None else None
        a1 = aba(m, d, q, v, tau if f is None else tau - f(v))
        v2 = v + half * a1
        a2 = aba(m, d, integ(m, q, half * v), v2, tau if f is None else tau - f(v2))
        v3 = v + half * a2
        a3 = aba(m, d, integ(m, q, half * v2), v3, tau if f is None else tau - f(v3))
        v4 = v + dt * a3
        a4 = aba(m, d, integ(m, q, dt * v3), v4, tau if f is None else tau - f(v4))
        sixth = dt / 6.0
        return PlantState(integ(m, q, sixth * (v + 2.0 * (v2 + v3) + v4)),
                          v + sixth * (a1 + 2.0 * (a2 + a3) + a4))

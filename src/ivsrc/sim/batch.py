"""Many closed loops on one true model, stepped together: a batch.

Draws that differ only in the controller (gains, targets, starts, references)
share the plant's model, so every sample of all of them is four
``pin.abaInParallel`` calls (the RK4 stages) and one ``pin.rneaInParallel``
(the observer's ``J_N x``) on a :class:`pinocchio.ModelPool`, plus compiled
kernels that run every arm's joint loops at once (row ``b`` of each
``(B, n)`` array is arm ``b``). Per arm and sample that costs about what the
five Pinocchio calls cost alone (``benchmarks/batch.py``), instead of a
Python loop per arm.

The arithmetic is the single loop's (:func:`~ivsrc.sim.simulate.simulate`),
operation for operation, with one exception outside ivsrc: Pinocchio's
parallel ABA uses its WORLD convention and ``pin.aba`` its LOCAL one, so
accelerations differ in the last bits (about 1e-14 relative) and
trajectories agree to 1e-12, not bit for bit (``tests/test_batch.py``).

Only what the fast path covers is batched: a :class:`~ivsrc.sim.plant.PinocchioPlant` with
``nq == nv`` and no dry friction, :class:`~ivsrc.control.controller.IVSRC` controllers with the
paper's observer (``J_N`` at the measured configuration, one nominal model
for all), the exact state, and the whole command applied or a
:class:`~ivsrc.sim.actuator.TorqueLimit`. Anything else runs arm by arm
through :func:`~ivsrc.sim.simulate.simulate`, with the same results. An arm whose command
reaches its torque limit (where the limit changes the motion and
anti-windup re-seeds its loops) or whose state stops being finite is run
again on its own: its result or error is exactly :func:`~ivsrc.sim.simulate.simulate`'s.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
import pinocchio as pin

from .. import _validate
from .._cores import default_workers
from ..control import _kernels as _ckernels
from ..control.controller import IVSRC, Controller, Lookahead
from ..control.observer import TimeDelayObserver
from ..errors import IvsrcError, ParameterError, PartError, require_extra
from ..model.friction import friction_torque
from . import _kernels
from .actuator import Actuator, IdealActuator, TorqueLimit
from .plant import PinocchioPlant, Plant
from .result import FRAME_COLUMNS, SimulationResult
from .simulate import PROGRESS_EVERY, Record, check_run_size, make_result, simulate

if TYPE_CHECKING:
    from pandas import DataFrame

__all__ = ["simulate_batch", "batchable", "batch_to_pandas", "BATCH_ERRORS", "REFERENCE_CHUNK"]

#: What ``simulate_batch(errors=...)`` accepts.
BATCH_ERRORS = ("raise", "keep")
#: Samples of a moving reference sampled at a time, for every arm (a table of
#: ``REFERENCE_CHUNK x B x 3 x n`` numbers).
REFERENCE_CHUNK = 256


def batchable(plant: Plant, controllers: Sequence[Controller],
              actuator: Actuator | None = None) -> bool:
    """Whether :func:`simulate_batch` steps these loops together (else one by one)."""
    if type(plant) is not PinocchioPlant or plant.model.nq != plant.model.nv \
            or plant.dry is not None:  # the dry-friction step is the single plant's
        return False
    if actuator is not None and type(actuator) not in (IdealActuator, TorqueLimit):
        return False
    if not controllers or not all(type(c) is IVSRC for c in controllers):
        return False
    first = controllers[0]
    assert isinstance(first, IVSRC)
    for c in controllers:
        assert isinstance(c, IVSRC)
        obs = c.observer
        if (type(obs) is not TimeDelayObserver or obs.frozen or c.on_bad_sample != "raise"
                or c.h != first.h or c.robot.nv != plant.robot.nv
                or obs.friction_velocity != first.observer.friction_velocity):  # type: ignore[attr-defined]
            return False
    model = first.observer.inertial_model  # type: ignore[attr-defined]
    return all(c.observer.inertial_model == model for c in controllers)  # type: ignore[attr-defined]


def simulate_batch(plant: Plant, controllers: Sequence[Controller],
                   theta0: _validate.ArrayLike, duration: float, *,
                   v0: _validate.ArrayLike | None = None, substeps: int = 1,
                   actuator: Actuator | None = None, threads: int | None = None,
                   errors: Literal["raise", "keep"] = "raise",
                   progress: Callable[[int, int], None] | None = None
                   ) -> list[SimulationResult | IvsrcError]:
    """Run one closed loop per controller on copies of ``plant``, stepped together.

    Args:
        plant: The true arm every loop drives (its own copy of the state).
        controllers: One controller per loop (each is reset and stepped).
        theta0: Start [rad]: one for all, shape ``(n,)``, or one per loop ``(B, n)``.
        duration: Simulated time [s], > 0.
        v0: Initial velocities [rad/s], shaped as ``theta0`` (default zero).
        substeps: Plant steps per sample, >= 1.
        actuator: Every loop's drive (default: the whole command applied).
        threads: Threads of the parallel Pinocchio calls (default: one per core).
        errors: ``"raise"`` the first loop's error, or ``"keep"`` it in the list.
        progress: Called as ``progress(k, K)`` every ``PROGRESS_EVERY`` samples.

    Returns:
        One :class:`~ivsrc.sim.result.SimulationResult` per controller, in order; with
        ``errors="keep"``, the :class:`~ivsrc.errors.IvsrcError` a loop raised
        sits in its place. Each equals :func:`~ivsrc.sim.simulate.simulate` on its own to 1e-12
        (a batch of one loop too: the same arithmetic as a larger batch).
    """
    _check_parts(plant, controllers, actuator, errors, progress)
    n, arms = plant.robot.nv, len(controllers)
    starts = _per_arm("theta0", theta0, arms, n, "rad")
    vels = np.zeros((arms, n)) if v0 is None else _per_arm("v0", v0, arms, n, "rad/s")
    workers = default_workers() if threads is None else threads
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError("threads", threads, "an integer >= 1")
    # Arguments are refused here, whatever ``errors`` says: only a loop's own run is kept.
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ParameterError("substeps", substeps, "an integer >= 1")
    duration = _validate.scalar("duration", duration, unit="s", low=0.0)
    for c in controllers:
        check_run_size(duration, c.h, substeps, n)
    if not batchable(plant, controllers, actuator):
        return [_alone(plant, c, starts[b], vels[b], duration, substeps, actuator, errors)
                for b, c in enumerate(controllers)]
    ctrls = [c for c in controllers if isinstance(c, IVSRC)]
    h = ctrls[0].h
    samples = check_run_size(duration, h, substeps * plant.substeps(h / substeps), n * arms)
    assert isinstance(plant, PinocchioPlant)
    t = np.arange(samples + 1) * h
    limit = None if actuator is None else actuator.torque_limit
    recs, ok = _Batch(plant, ctrls, workers).run(starts, vels, t, substeps, limit, progress)
    drive = IdealActuator() if actuator is None else actuator
    out: list[SimulationResult | IvsrcError] = []
    for b, c in enumerate(ctrls):
        if ok[b]:  # every state finite, every command inside its limits
            out.append(make_result(plant.robot, c, drive, t, recs[b], substeps, starts[b],
                                   None))
        else:  # limited or diverged: alone, it does and says what simulate does
            out.append(_alone(plant, c, starts[b], vels[b], duration, substeps, actuator,
                              errors))
    return out


def batch_to_pandas(results: Sequence[SimulationResult | IvsrcError]) -> DataFrame:
    """A batch's time series as one tidy pandas frame: one row per run, sample and joint.

    The frame is each result's :meth:`~ivsrc.sim.result.SimulationResult.to_pandas`
    (same columns, same units: ``time`` [s], ``q``, ``q_s_star``, ``q_d``,
    ``deviation`` [rad], ``tau`` [N m], ``s`` [rad/s]) after a first column ``run``:
    the result's index in ``results`` (the controller's in
    :func:`simulate_batch`'s list), so ``frame.groupby("run")`` gives the runs back.
    A run that failed (an error kept by ``errors="keep"``) has no rows.

    ``DataFrame.attrs`` (deep copies: changing them leaves the results as they were):
    ``"settings"``, each run's :attr:`~ivsrc.sim.result.SimulationResult.settings`
    in order (None for a failed run), and ``"errors"``, ``{run: message}`` of the
    failed runs.

    Args:
        results: What :func:`simulate_batch` returned (or any list of results).

    Raises:
        PartError: ``results`` is not a list of results and errors.
        MissingDependencyError: pandas is not installed (``pip install
            "ivsrc[pandas]"``); it is an ``ImportError`` too.
    """
    if not isinstance(results, Sequence) or isinstance(results, str):
        raise PartError("results", results, "a list of SimulationResult (simulate_batch's)")
    for item in results:
        _validate.instance("results", item, (SimulationResult, IvsrcError),
                           "a list of SimulationResult or IvsrcError (simulate_batch's)")
    pd = require_extra("pandas", "pandas", "batch_to_pandas")
    frames = []
    for run, res in enumerate(results):
        if isinstance(res, SimulationResult):
            frame = res.to_pandas()
            frame.insert(0, "run", np.full(len(frame), run, dtype=np.int64))
            frames.append(frame)
    if frames:
        out = pd.concat(frames, ignore_index=True)
    else:
        out = pd.DataFrame({"run": np.zeros(0, dtype=np.int64),
                            **{c: np.zeros(0, dtype=object if c == "joint" else float)
                               for c in FRAME_COLUMNS}})
    out.attrs = {"settings": [copy.deepcopy(r.settings) if isinstance(r, SimulationResult)
                              else None for r in results],
                 "errors": {run: str(r) for run, r in enumerate(results)
                            if not isinstance(r, SimulationResult)}}
    return out


def _check_parts(plant: Plant, controllers: Sequence[Controller], actuator: Actuator | None,
                 errors: str, progress: Callable[[int, int], None] | None) -> None:
    """Refuse what is not a plant, its robot's controllers, an actuator, a policy, a callback."""
    _validate.instance("plant", plant, Plant, "an ivsrc.Plant (e.g. PinocchioPlant)")
    if not isinstance(controllers, Sequence) or isinstance(controllers, str) or not controllers:
        raise ParameterError("controllers", controllers, "a non-empty list of ivsrc.Controller")
    n = plant.robot.nv
    for c in controllers:
        _validate.instance("controllers", c, Controller, "a list of ivsrc.Controller")
        joints = getattr(c, "robot", plant.robot).nv
        if joints != n:
            raise ParameterError("controllers", f"a controller of {joints} joints",
                                 f"controllers of the plant's robot ({n} joints)")
    if not isinstance(errors, str) or errors not in BATCH_ERRORS:
        raise ParameterError("errors", errors, "'raise' or 'keep'")
    if progress is not None and not callable(progress):
        raise PartError("progress", progress, "a callable progress(k, K), or None")
    if actuator is not None:
        _validate.instance("actuator", actuator, Actuator, "an ivsrc.Actuator (apply(t, tau))")
        limit = actuator.torque_limit
        if limit is not None:
            _validate.vector("actuator torque_limit", limit, n, unit="N m", low=0.0,
                             allow_inf=True)


def _per_arm(name: str, value: _validate.ArrayLike, arms: int, n: int, unit: str) -> np.ndarray:
    """``(arms, n)`` from one vector for all or one row per arm."""
    try:
        arr = None if isinstance(value, str) else np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # not numbers, or ragged: the vector check names it
        arr = None
    if arr is not None and arr.ndim == 2:
        if arr.shape != (arms, n):
            raise ParameterError(name, f"an array of shape {arr.shape}",
                                 f"shape ({n},) or ({arms}, {n}) (one row per controller)")
        return np.array([_validate.vector(name, row, n, unit=unit) for row in arr])
    return np.tile(_validate.vector(name, value, n, unit=unit), (arms, 1))


def _alone(plant: Plant, controller: Controller, theta0: np.ndarray, v0: np.ndarray,
           duration: float, substeps: int, actuator: Actuator | None,
           errors: str) -> SimulationResult | IvsrcError:
    try:
        return simulate(plant, controller, theta0, duration, v0=v0, substeps=substeps,
                        actuator=actuator)
    except IvsrcError as exc:
        if errors == "raise":
            raise
        return exc


class _Batch:
    """The arrays of one batch: every arm's state, loops and observer, one arm per row.

    Rows make each arm's numbers the single loop's own layout (``state[b]`` is
    arm ``b``'s ``(3, n)`` loop state); Pinocchio gets the transposes, which are
    its column-major ``(n, B)`` matrices without a copy.
    """

    def __init__(self, plant: PinocchioPlant, ctrls: list[IVSRC], threads: int) -> None:
        self.plant, self.ctrls, self.threads = plant, ctrls, threads
        arms, n = len(ctrls), plant.robot.nv
        self.pool = pin.ModelPool(plant.model, threads)
        self.inertial = pin.ModelPool(ctrls[0].observer.inertial_model,  # type: ignore[attr-defined]
                                      threads)
        self.zero = np.zeros((arms, n))
        self.q, self.v, self.tau, self.acc, self.t1 = (np.empty((arms, n)) for _ in range(5))
        # RK4 stage states, their torques and accelerations, reused every step.
        self.stage = [tuple(np.empty((arms, n)) for _ in range(3)) for _ in range(3)]
        self.a = [np.empty((arms, n)) for _ in range(4)]
        # Pinocchio's view of each buffer, made once: (n, B), column-major; and the flat
        # view of each, for the single loop's element-wise kernels (the same arithmetic).
        buffers = (self.q, self.v, self.tau, self.t1, *self.a,
                   *(x for st in self.stage for x in st))
        self.cols = {id(x): x.T for x in buffers}
        self.flat = {id(x): x.reshape(-1) for x in buffers}
        self.lookahead = [Lookahead(c.reference, c.h) for c in ctrls]
        self.fixed = all(look.fixed is not None for look in self.lookahead)
        self.ref = np.full((1 if self.fixed else REFERENCE_CHUNK, arms, 3, n), np.nan)
        if self.fixed:
            self.ref[0] = [look.fixed for look in self.lookahead]
        # Where the table starts (a moving reference's is empty: the first look fills it).
        self.ref_first = -self.ref.shape[0]

    def run(self, starts: np.ndarray, vels: np.ndarray, t: np.ndarray, substeps: int,
            limit: np.ndarray | None, progress: Callable[[int, int], None] | None
            ) -> tuple[list[Record], np.ndarray]:
        """Every arm's record (views of one array each), and whether each arm stayed usable.

        Usable: finite, and every command inside ``limit`` (per joint [N m]; None: no limit).
        """
        arms, n = self.q.shape
        rows, samples = t.size, t.size - 1
        th, vr, tq, sr = (np.empty((rows, arms, n)) for _ in range(4))
        self.first_sample(starts, vels, float(t[0]))
        th[0], vr[0], tq[0] = self.q, self.v, self.tau
        gains = np.stack([c.bank.gains for c in self.ctrls])
        state = np.stack([c.bank.state for c in self.ctrls])
        v_prev = np.stack([c.observer.v_prev for c in self.ctrls])  # type: ignore[attr-defined]
        tau_prev = np.stack([c.observer.tau_prev for c in self.ctrls])  # type: ignore[attr-defined]
        friction: tuple[np.ndarray, np.ndarray] | None = \
            self.ctrls[0].observer.friction  # type: ignore[attr-defined]
        friction_velocity = float(self.ctrls[0].observer.friction_velocity)  # type: ignore[attr-defined]
        f_prev = np.stack([c.observer.f_prev for c in self.ctrls])  # type: ignore[attr-defined]
        s_now = state[:, 2]
        sr[0] = s_now
        ok = np.ones(arms, dtype=bool)
        lim = np.full(n, np.inf) if limit is None else limit
        limited = limit is not None
        if limited:
            _kernels.batch_exceeds(self.tau, lim, ok)
        h = float(t[1] - t[0])
        dt, half_h, inv_h = h / substeps, 0.5 * h, 1.0 / h
        split = self.plant.substeps(dt)
        q_t, zero_t, acc_t, tau_t = self.cols[id(self.q)], self.zero.T, self.acc.T, \
            self.cols[id(self.tau)]
        rnea, threads, inertial = pin.rneaInParallel, self.threads, self.inertial
        command, accumulate = _ckernels.batch_command, _ckernels.accumulate
        tau_flat, tau_prev_flat = self.flat[id(self.tau)], tau_prev.reshape(-1)
        v_old = v_prev.copy()
        for k in range(1, rows):
            for _ in range(substeps):
                self.step(dt, split)
            th[k], vr[k] = self.q, self.v
            if friction is not None:
                v_old[:] = v_prev
            command(self.reference(k), self.q, self.v, gains, half_h, state, v_prev, inv_h,
                    self.acc, ok)
            rnea(threads, inertial, q_t, zero_t, acc_t, tau_t)
            accumulate(tau_flat, tau_prev_flat)
            if friction is not None:
                f_prev = self.feed_friction(friction, friction_velocity, v_old, h, f_prev,
                                            tau_prev)
            if limited:
                _kernels.batch_exceeds(self.tau, lim, ok)
            tq[k], sr[k] = self.tau, s_now
            if progress is not None and (k - 1) % PROGRESS_EVERY == 0:
                progress(k - 1, samples)
        self.hand_back(state, v_prev, tau_prev, f_prev)
        return [Record(th[:, b], vr[:, b], tq[:, b], sr[:, b], np.zeros((rows, n), dtype=bool))
                for b in range(arms)], ok

    def feed_friction(self, friction: tuple[np.ndarray, np.ndarray], velocity: float,
                      v_old: np.ndarray, h: float, f_prev: np.ndarray,
                      tau_prev: np.ndarray) -> np.ndarray:
        """The nominal friction's change added to every arm's torque, as the single observer.

        Returns:
            The friction fed forward this sample (the next sample's ``f_prev``).
        """
        # The command is the acceleration error plus the estimate (v - v_old) / h.
        w = self.v + h * (self.acc + (self.v - v_old) * (1.0 / h))
        f = friction_torque(friction[0], friction[1], w, velocity)
        self.tau += f - f_prev
        tau_prev[:] = self.tau
        return f

    def first_sample(self, starts: np.ndarray, vels: np.ndarray, t0: float) -> None:
        """Sample 0 of every arm through its controller (it seeds ``s(0) = 0``, the prediction)."""
        robot = self.plant.robot
        for b, c in enumerate(self.ctrls):
            q, v = robot.configuration(starts[b]), vels[b].copy()
            c.reset(q, v)
            self.tau[b] = c.step(t0, q, v)
            self.q[b], self.v[b] = q, v

    def reference(self, k: int) -> np.ndarray:
        """Every arm's ``[theta_d, dtheta_d, ddtheta_d]`` at sample ``k``, shape ``(B, 3, n)``."""
        if self.fixed:
            return self.ref[0]
        i = k - self.ref_first
        if not 0 <= i < self.ref.shape[0]:
            for b, look in enumerate(self.lookahead):
                self.ref[:, b] = look.rows_from(k, REFERENCE_CHUNK)[1]
            self.ref_first, i = k, 0
        return self.ref[i]

    def step(self, dt: float, split: int) -> None:
        """Every arm's plant over ``dt`` [s]: ``split`` RK4 steps, friction at every stage."""
        pool, threads, aba = self.pool, self.threads, pin.abaInParallel
        small = dt / split
        half, sixth = 0.5 * small, small / 6.0
        q, v, tau = self.q, self.v, self.tau
        (q2, v2, t2), (q3, v3, t3), (q4, v4, t4) = self.stage
        a1, a2, a3, a4 = self.a
        law = self.plant.friction_law
        if law is None:
            t1 = t2 = t3 = t4 = tau
        else:
            t1 = self.t1
        c = self.cols
        cq, cv, c1, ca1 = c[id(q)], c[id(v)], c[id(t1)], c[id(a1)]
        s2 = c[id(q2)], c[id(v2)], c[id(t2)], c[id(a2)]
        s3 = c[id(q3)], c[id(v3)], c[id(t3)], c[id(a3)]
        s4 = c[id(q4)], c[id(v4)], c[id(t4)], c[id(a4)]
        plain, rubbed, f = _kernels.rk4_stage_into, _kernels.batch_stage_friction, self.flat
        for _ in range(split):
            if law is not None:
                _kernels.batch_friction(tau, v, law, t1)
            aba(threads, pool, cq, cv, c1, ca1)
            for (dq, a, coef, out), cols in (((v, a1, half, (q2, v2, t2)), s2),
                                             ((v2, a2, half, (q3, v3, t3)), s3),
                                             ((v3, a3, small, (q4, v4, t4)), s4)):
                if law is None:
                    plain(f[id(q)], f[id(v)], f[id(dq)], f[id(a)], coef, f[id(out[0])],
                          f[id(out[1])])
                else:
                    rubbed(q, v, dq, a, coef, tau, law, *out)
                aba(threads, pool, *cols)
            _kernels.batch_finish(q, v, v2, v3, v4, a1, a2, a3, a4, sixth)

    def hand_back(self, state: np.ndarray, v_prev: np.ndarray, tau_prev: np.ndarray,
                  f_prev: np.ndarray) -> None:
        """Leave each controller's loops and observer as the last sample left them."""
        for b, c in enumerate(self.ctrls):
            c.bank.state[:] = state[b]
            c.observer.v_prev[:] = v_prev[b]  # type: ignore[attr-defined]
            c.observer.tau_prev[:] = tau_prev[b]  # type: ignore[attr-defined]
            c.observer.f_prev = f_prev[b].copy()  # type: ignore[attr-defined]

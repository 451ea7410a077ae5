"""A sweep's draws: each a scenario, simulated in a worker; its record of per-joint metrics.

Draw ``i`` is the sweep's scenario with every dimension at the draw's point
and the noise seed ``seed + i`` (:func:`draw_scenario`). A draw that fails
(a diverged loop, a part that refuses its value) is a record with its error
and does not stop the sweep. Every record says whether the draw's gains
are outside the sampled loop's stability limit for its sample time and
true arm (``outside_sampled_limit``, the check ``ivsrc simulate`` warns
on), decided before the run, so a draw that then diverges says it too.
:func:`record_ok` is the record's schema: what a resumed sweep trusts.
Draws that differ only in the controller's
gains run as one batch (:func:`run_draws`, :mod:`ivsrc.sim.batch`), equal to
the draws run alone to 1e-12.

What a worker receives is a :class:`~ivsrc.analysis.parcel.Parcel`: the
pickled spec with the folders of the user's parts and the robots registered
by name, unpacked there in that order, so a part of yours and a robot you
registered run on any executor, a Dask cluster's spawned workers included.
"""

from __future__ import annotations

import functools
import math
import pickle
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ... import _validate, columns
from ...control.controller import IVSRC
from ...errors import IvsrcError, ParameterError, PartError, ShapeError, interrupted
from ...scenario.scenario import Parts, Scenario
from ...sim.batch import simulate_batch
from ...sim.result import SimulationResult
from ..parcel import Parcel, pack, unpack
from ..preflight import sampled_loop_report
from .spec import SweepSpec, apply

__all__ = ["ship", "run_task", "run_draw", "run_draws", "draw_scenario", "theory_bound",
           "outside_sampled_limit", "record_ok", "PER_JOINT", "COMMON"]

#: The fields of every record (the draw, its point, its error, '' when it ran, and
#: whether its gains are outside the sampled-loop limit, None where not modelled).
COMMON = ("draw", "params", "error", "outside_sampled_limit")
#: A finished draw's per-joint fields (one value per joint, the model's order) beside
#: ``joint_names``, and what each value is: ``finite`` a finite float >= 0, ``number``
#: one >= 0 or NaN (none: a tracking run's overshoot), ``bound`` a finite float >= 0 or
#: None (no finite promise), ``flag`` a bool.
PER_JOINT: dict[str, str] = {
    "max_deviation_deg": "finite", "theory_bound_deg": "bound", "overshoot_deg": "number",
    "final_error_deg": "finite", "peak_torque": "finite", "peak_torque_over_limit": "finite",
    "saturated_fraction": "finite", "settled": "flag", "torque_noise": "number"}
#: Whether one per-joint value is of its kind (type checks exact: JSON's 0 is no 0.0).
_KINDS: dict[str, Callable[[object], bool]] = {
    "finite": lambda x: type(x) is float and 0.0 <= x < math.inf,
    "number": lambda x: type(x) is float and (math.isnan(x) or 0.0 <= x < math.inf),
    "bound": lambda x: x is None or (type(x) is float and 0.0 <= x < math.inf),
    "flag": lambda x: type(x) is bool}


def ship(spec: SweepSpec) -> Parcel:
    """The parcel of ``spec`` for the workers (:mod:`ivsrc.analysis.parcel`).

    Raises:
        ParameterError: named ``scenario``: a part that does not pickle (a class defined
            inside a function, a lambda, an open file), before any folder is made or any
            draw runs.
    """
    try:
        return pack(spec, spec.scenario.paths)
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        raise ParameterError("scenario", str(exc), "made of parts that pickle (classes and "
                             "functions defined at a module's top level), to ship them to "
                             "the workers") from None


def run_task(shipment: Parcel, batched: bool, indices: Sequence[int],
             values: Sequence[Sequence[float]]) -> list[dict[str, Any]]:
    """One task in a worker: its draws as a batch, or one after the other; their records."""
    spec = unpack(shipment)
    assert isinstance(spec, SweepSpec)
    if batched:
        return run_draws(spec, indices, values)
    return [run_draw(spec, i, v) for i, v in zip(indices, values, strict=True)]


def draw_scenario(spec: SweepSpec, index: int, values: Sequence[float]) -> Scenario:
    """Draw ``index``'s scenario: every dimension at its value, the noise seed ``seed + index``."""
    scenario = replace(spec.scenario, seed=spec.seed + index)
    for d, v in zip(spec.dimensions, values, strict=True):
        scenario = apply(scenario, d.name, float(v), spec.payload_frame)
    return scenario


def _params(spec: SweepSpec, values: Sequence[float]) -> dict[str, float]:
    return {d.name: float(v) for d, v in zip(spec.dimensions, values, strict=True)}


def _checked(spec: SweepSpec, indices: Sequence[int], values: Sequence[Sequence[float]]
             ) -> tuple[list[int], list[list[float]]]:
    """The draws' indices and points, refused by name unless they are the sweep's.

    Raises:
        PartError: ``spec`` is not a SweepSpec, or a list is not one.
        ShapeError: ``values`` not one point per index, or a point not one value per dimension.
        ParameterError: an index outside ``[0, count)`` or given twice, a value that is
            not a finite number (one outside its range is the part's to refuse: a row).
    """
    _validate.instance("spec", spec, SweepSpec, "an ivsrc SweepSpec")
    for name, given in (("indices", indices), ("values", values)):
        if isinstance(given, (str, bytes)) or not isinstance(given, (Sequence, np.ndarray)):
            raise PartError(name, given, "a sequence")
    if len(values) != len(indices):
        raise ShapeError("values", (len(indices), len(spec.dimensions)), (len(values),))
    out = [_validate.integer("index", i, low=0, high=spec.count - 1) for i in indices]
    if len(set(out)) != len(out):
        raise ParameterError("indices", list(indices), "each draw once")
    return out, [_validate.vector("values", v, len(spec.dimensions)).tolist() for v in values]


def outside_sampled_limit(scenario: Scenario, parts: Parts) -> bool | None:
    """Whether the draw's gains are outside the sampled loop's stability limit.

    The check ``ivsrc simulate`` warns on
    (:func:`~ivsrc.analysis.preflight.sampled_loop_report`), for the draw's gains,
    sample time and true arm. None where the check does not model the loop
    (another controller, a filtered observer, a differenced velocity).
    """
    report = sampled_loop_report(scenario, parts)
    return None if report.check is None else not report.check.ok


def run_draw(spec: SweepSpec, index: int, values: Sequence[float]) -> dict[str, Any]:
    """Simulate one draw; its record: index, parameters, per-joint metrics (or the error).

    Raises:
        ParameterError: ``index`` or ``values`` not a draw of ``spec`` (see ``_checked``);
            a draw that fails is a record with its error instead.
    """
    (index,), (point,) = _checked(spec, [index], [values])
    params = _params(spec, point)
    outside = None
    try:
        scenario = draw_scenario(spec, index, point)
        parts = scenario.build()
        outside = outside_sampled_limit(scenario, parts)
        res = scenario.run(parts=parts)
        metrics = _metrics(res, parts.robot, parts.controller)
    except Exception as exc:  # a draw that fails does not stop the sweep: it is a row
        if interrupted(exc):
            raise KeyboardInterrupt from exc
        return _failed(index, params, exc, outside)
    return {"draw": index, "params": params, "error": "", "outside_sampled_limit": outside,
            **metrics}


def _failed(index: int, params: dict[str, float], exc: BaseException, outside: bool | None
            ) -> dict[str, Any]:
    """The record of a draw that raised."""
    return {"draw": index, "params": params, "error": _error_text(exc),
            "outside_sampled_limit": outside}


def run_draws(spec: SweepSpec, indices: Sequence[int], values: Sequence[Sequence[float]]
              ) -> list[dict[str, Any]]:
    """Simulate draws that share their true model as one batch; one record per draw.

    The records are :func:`run_draw`'s, from the batch's arithmetic (equal to a
    draw run alone to 1e-12, and the same whichever draws share the batch).
    """
    indices, values = _checked(spec, indices, values)
    out: dict[int, dict[str, Any]] = {}
    parts: dict[int, Any] = {}
    outside: dict[int, bool | None] = {}
    for i, v in zip(indices, values, strict=True):  # a draw that cannot be set up is a row
        try:
            scenario = draw_scenario(spec, i, v)
            parts[i] = scenario.build()
            outside[i] = outside_sampled_limit(scenario, parts[i])
        except Exception as exc:
            if interrupted(exc):
                raise KeyboardInterrupt from exc
            parts.pop(i, None)
            out[i] = _failed(i, _params(spec, v), exc, None)
    good = [i for i in indices if i in parts]
    if good:
        first = parts[good[0]]
        try:
            runs: list[Any] = simulate_batch(
                first.plant, [parts[i].controller for i in good], first.theta0,
                spec.scenario.duration, actuator=first.actuator, errors="keep")
        except Exception as exc:
            if interrupted(exc):
                raise KeyboardInterrupt from exc
            runs = [exc] * len(good)
        by_draw = dict(zip(indices, values, strict=True))
        for i, res in zip(good, runs, strict=True):
            p = _params(spec, by_draw[i])
            out[i] = (_failed(i, p, res, outside[i]) if isinstance(res, Exception) else
                      {"draw": i, "params": p, "error": "", "outside_sampled_limit": outside[i],
                       **_metrics(res, parts[i].robot, parts[i].controller)})
    return [out[i] for i in indices]


def record_ok(rec: object, spec: SweepSpec, pts: np.ndarray, joints: Sequence[str]) -> bool:
    """Whether ``rec`` is a record this sweep's draws write, as a resumed sweep trusts it.

    Its draw an index of the sweep, its point that draw's (bit for bit:
    ``pts[draw]``), its fields :data:`COMMON` (a failed draw) or those and
    :data:`PER_JOINT` and ``joint_names`` (a finished one), no other; its joints
    ``joints``, each per-joint list one value per joint of its kind.

    Args:
        rec: A record as read back (``json.loads`` of one line).
        spec: The sweep.
        pts: Its points (:func:`~ivsrc.analysis.sweep.spec.points`).
        joints: The robot's controlled joints in the model's order.
    """
    if not isinstance(rec, dict):
        return False
    draw, params, error = rec.get("draw"), rec.get("params"), rec.get("error")
    if type(draw) is not int or not 0 <= draw < len(pts) or type(error) is not str:
        return False
    if not error.isprintable() or not _encodes(error):  # one line of the table, in UTF-8
        return False
    if not isinstance(params, dict) or len(params) != len(spec.dimensions) or not all(
            type(params.get(d.name)) is float and params[d.name].hex() == float(x).hex()
            for d, x in zip(spec.dimensions, pts[draw], strict=True)):
        return False
    flag = rec.get("outside_sampled_limit", 0)
    if flag is not None and type(flag) is not bool:
        return False
    if error:
        return rec.keys() == set(COMMON)
    if rec.keys() != {*COMMON, *PER_JOINT, "joint_names"} or rec["joint_names"] != list(joints):
        return False
    n = len(joints)
    return all(type(rec[key]) is list and len(rec[key]) == n and all(map(_KINDS[kind], rec[key]))
               for key, kind in PER_JOINT.items())


def _encodes(text: str) -> bool:
    """Whether ``text`` encodes as UTF-8 (a lone surrogate, which JSON can spell, does not)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _error_text(exc: BaseException) -> str:
    """A draw's error as its row says it: ivsrc's own message, else the type and message.

    One printable line (a cell of the table), as :func:`record_ok` wants it back.
    """
    text = str(exc) if isinstance(exc, IvsrcError) else f"{type(exc).__name__}: {exc}"
    return "".join(c if c.isprintable() else " " for c in " ".join(text.split()))


def theory_bound(result: SimulationResult, controller: Any) -> np.ndarray:
    """Per joint, what Theorems 1 and 2 promise for the disturbance this run met [rad or m].

    ``N`` is the largest ``|n1|`` the sampled loop had to reject (Eq. 35,
    :func:`~ivsrc.analysis.checks.estimate_disturbance_bound`); Theorem 2 turns
    it into ``|s| <= eta`` (Eq. 40), and the tight form of Theorem 1 into
    ``max |q - q_s*| <= P eta`` (``P``: :func:`~ivsrc.analysis.theorems.tight_bounds`).
    A deviation over it means the run left the theory's assumptions (a limit
    reached, a sampled loop far from its continuous model). NaN for a
    controller that is not IVSRC (the theorems are IVSRC's).
    """
    from ..checks import estimate_disturbance_bound
    from ..theorems import theorem2

    if not isinstance(controller, IVSRC):
        return np.full(result.theta.shape[1], math.nan)
    loops = controller.loops
    k1, k2, dl = ([getattr(loop, g) for loop in loops] for g in ("kx1", "kx2", "delta"))
    n_seen = estimate_disturbance_bound(result, k1, k2, dl)
    return np.array([_position_gain(loop.surface.kp, loop.surface.ki)
                     * theorem2(a, b, c, float(n)).eta
                     for loop, a, b, c, n in zip(loops, k1, k2, dl, n_seen, strict=True)])


@functools.lru_cache(maxsize=64)
def _position_gain(kp: float, ki: float) -> float:
    from ...control.surface import IntegralSlidingSurface
    from ..theorems import tight_bounds

    return tight_bounds(IntegralSlidingSurface(kp, ki))[0]


def _metrics(res: SimulationResult, robot: Any, controller: Any) -> dict[str, Any]:
    """A finished draw's per-joint columns."""
    n = robot.nv
    m = res.metrics()
    tol = np.array(m["settle_tolerance_deg"])
    scale = np.where(robot.prismatic, 1.0, 180.0 / math.pi)
    return {key: m[key] for key in columns.RECORDED if key not in (
        "overshoot_deg", "theory_bound_deg", "settled")} | {
        # An infinite or missing bound (no finite promise for this disturbance) is empty.
        "theory_bound_deg": [float(b) if math.isfinite(b) else None
                             for b in theory_bound(res, controller) * scale],
        "overshoot_deg": m["overshoot_deg"] or [math.nan] * n,
        "settled": (np.array(m["final_error_deg"]) <= tol).tolist(),
        "torque_noise": m["torque_noise"], "joint_names": list(robot.joint_names)}

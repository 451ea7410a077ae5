"""A sweep's draws: each a scenario, simulated in a worker; its record of per-joint metrics.

Draw ``i`` is the sweep's scenario with every dimension at the draw's point
and the noise seed ``seed + i`` (:func:`draw_scenario`). A draw that fails
(a diverged loop, a part that refuses its value) is a record with its error
and does not stop the sweep. Draws that differ only in the controller's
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
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ... import columns
from ...control.controller import IVSRC
from ...errors import IvsrcError, interrupted
from ...scenario.scenario import Scenario
from ...sim.batch import simulate_batch
from ...sim.result import SimulationResult
from ..parcel import Parcel, pack, unpack
from .spec import SweepSpec, apply

__all__ = ["ship", "run_task", "run_draw", "run_draws", "draw_scenario", "theory_bound"]


def ship(spec: SweepSpec) -> Parcel:
    """The parcel of ``spec`` for the workers (:mod:`ivsrc.analysis.parcel`)."""
    return pack(spec, spec.scenario.paths)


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


def run_draw(spec: SweepSpec, index: int, values: Sequence[float]) -> dict[str, Any]:
    """Simulate one draw; its record: index, parameters, per-joint metrics (or the error)."""
    params = _params(spec, values)
    try:
        scenario = draw_scenario(spec, index, values)
        parts = scenario.build()
        res = scenario.run(parts=parts)
        metrics = _metrics(res, parts.robot, parts.controller)
    except Exception as exc:  # a draw that fails does not stop the sweep: it is a row
        if interrupted(exc):
            raise KeyboardInterrupt from exc
        return {"draw": index, "params": params, "error": _error_text(exc)}
    return {"draw": index, "params": params, "error": "", **metrics}


def run_draws(spec: SweepSpec, indices: Sequence[int], values: Sequence[Sequence[float]]
              ) -> list[dict[str, Any]]:
    """Simulate draws that share their true model as one batch; one record per draw.

    The records are :func:`run_draw`'s, from the batch's arithmetic (equal to a
    draw run alone to 1e-12, and the same whichever draws share the batch).
    """
    out: dict[int, dict[str, Any]] = {}
    parts: dict[int, Any] = {}
    for i, v in zip(indices, values, strict=True):  # a draw that cannot be set up is a row
        try:
            parts[i] = draw_scenario(spec, i, v).build()
        except Exception as exc:
            if interrupted(exc):
                raise KeyboardInterrupt from exc
            out[i] = {"draw": i, "params": _params(spec, v), "error": _error_text(exc)}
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
            out[i] = ({"draw": i, "params": p, "error": _error_text(res)}
                      if isinstance(res, Exception) else
                      {"draw": i, "params": p, "error": "",
                       **_metrics(res, parts[i].robot, parts[i].controller)})
    return [out[i] for i in indices]


def _error_text(exc: BaseException) -> str:
    """A draw's error as its row says it: ivsrc's own message, else the type and message."""
    return str(exc) if isinstance(exc, IvsrcError) else f"{type(exc).__name__}: {exc}"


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

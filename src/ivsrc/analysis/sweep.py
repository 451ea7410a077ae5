"""Robustness sweeps: many full simulations over an uncertainty box, resumable, on any executor.

The paper promises the same predicted motion for every plant inside a box.
:func:`sweep` measures that promise: ``draws`` seeded points of the box
(uniform or a Latin hypercube) or a grid, each a full closed-loop
simulation, give a tidy table (one row per draw and joint) and a summary
(quantiles of the deviation per joint, the worst draw, how many exceed
``eps1``).

- **Any executor.** Draws are picklable tasks run by a
  :class:`concurrent.futures.Executor` (:mod:`ivsrc.analysis.executors`);
  each draw is deterministic, so the table is bitwise the same whichever
  runs it.
- **Nothing lost.** Each finished draw is appended to ``draws.jsonl`` in the
  output folder as one whole line; a sweep started again with
  ``resume=True`` reads it back and computes only the missing draws. A draw
  that raises is recorded with its error and does not stop the sweep.
- **Tables** are written at the end, whole: ``sweep.csv``, ``sweep.parquet``
  (pyarrow, the optional ``sweep`` extra) and ``summary.json``.
- **Batches.** Draws that differ only in the controller's gains
  (:data:`CONTROLLER_DIMENSIONS`) share the true model and run together,
  up to :data:`BATCH_DRAWS` per task (:mod:`ivsrc.sim.batch`). Whether a
  draw is batched depends on the spec alone (its true model is shared with
  another draw, and no sensor noise is swept), never on which draws are
  missing, so a resumed sweep gives the same table.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .. import _validate
from .._io import check_folder, write_text_atomic
from ..errors import ExecutorError, IvsrcError, ParameterError, interrupted

__all__ = ["Dimension", "SweepSpec", "SweepResult", "sweep", "points", "run_draw", "run_draws",
           "theory_bound", "Task", "tasks", "DIMENSIONS", "CONTROLLER_DIMENSIONS",
           "BATCH_DRAWS", "CHUNK_SHARE", "MAX_CHUNK", "COLUMNS", "METHODS", "MAX_DRAWS",
           "TABLES", "FIGURES", "DEFAULT_DRAWS"]

#: What a sweep can vary, with its unit. ``link:<name>`` scales one link's mass too.
#: ``kx1``, ``kx2`` and ``delta`` set that gain of every joint.
DIMENSIONS = {"mass_error": "", "payload": "kg", "viscous": "N m s/rad", "coulomb": "N m",
              "h": "s", "noise_q": "rad", "kx1": "1/s", "kx2": "rad/s^2", "delta": "rad/s"}
#: Dimensions that change the controller only. Draws equal in every other one share
#: the true model, and run as one batch (:func:`~ivsrc.sim.batch.simulate_batch`).
CONTROLLER_DIMENSIONS = ("kx1", "kx2", "delta")
#: Most draws of one batch (one task). Larger batches cost less per draw, smaller
#: ones lose less work to a killed worker and share the work out more evenly.
BATCH_DRAWS = 32
#: Draws with their own true model go to a worker in tasks of ``count // CHUNK_SHARE``
#: draws, 1 to ``MAX_CHUNK``: fewer round trips through the executor (a Dask scheduler
#: shares the machine with its workers), still about CHUNK_SHARE tasks to share out.
CHUNK_SHARE, MAX_CHUNK = 32, 8
#: How the points of the box are chosen.
METHODS = ("uniform", "lhs", "grid")
#: Most draws one sweep takes.
MAX_DRAWS = 1_000_000
#: Per-joint result columns of the table, after ``draw``, the parameters and ``joint``.
#: ``theory_bound_deg`` is what Theorems 1 and 2 promise for the disturbance the draw met
#: (:func:`theory_bound`).
COLUMNS = ("max_deviation_deg", "theory_bound_deg", "overshoot_deg", "final_error_deg",
           "peak_torque", "peak_torque_over_limit", "saturated_fraction", "settled", "error")
#: The record of finished draws, and the spec it belongs to, in the output folder.
RECORD, SPEC = "draws.jsonl", "spec.json"
#: The tables written at the end, and the figures of ``ivsrc sweep --plot``.
TABLES = ("sweep.csv", "sweep.parquet", "summary.json")
FIGURES = ("sweep_cdf.png", "sweep_scatter.png")
#: Draws when none are asked for.
DEFAULT_DRAWS = 100


@dataclass(frozen=True)
class Dimension:
    """One swept parameter and its range.

    Attributes:
        name: A key of :data:`DIMENSIONS`, or ``link:<link or joint name>``
            (a relative mass error of that link alone).
        low: Lower end.
        high: Upper end (>= low).
    """

    name: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if self.name not in DIMENSIONS and not (self.name.startswith("link:")
                                                and len(self.name) > 5):
            raise ParameterError("dimension", self.name, f"one of {', '.join(DIMENSIONS)} or "
                                 "link:<name>")
        positive = self.name in (*CONTROLLER_DIMENSIONS, "h")
        lo = _validate.scalar(f"{self.name} low", self.low, low=0.0 if positive else None)
        hi = _validate.scalar(f"{self.name} high", self.high, low=0.0 if positive else None)
        if hi < lo:
            raise ParameterError(f"{self.name} high", hi, f">= its low end {lo:g}")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)


@dataclass(frozen=True)
class SweepSpec:
    """Everything a sweep needs; picklable, and stored beside the results to resume.

    Attributes:
        robot: A robot name or URDF path.
        target: Target joint coordinates [rad].
        dimensions: The box.
        joints: Controlled joints (None: the robot's default).
        theta0: Start [rad] (None: the robot's reference).
        duration: Simulated time per draw [s].
        h: Sample time [s] (unless ``h`` is swept).
        poles: Double pole per joint [1/s] (or one for all).
        kx1, kx2, delta: Switching gains, per joint or one for all.
        payload_frame: Frame carrying a swept payload (None: the tip frame).
        draws: Number of points (``uniform``, ``lhs``); a grid has
            ``grid ** len(dimensions)``.
        method: ``"uniform"``, ``"lhs"`` (Latin hypercube) or ``"grid"``.
        grid: Points per dimension of a grid.
        seed: Seed of the points and of each draw's sensor noise.
        eps1: Accuracy [rad] the summary counts against (None: not counted).
        plant: The engine of every draw: ``"pinocchio"`` or ``"mujoco"``
            (:class:`~ivsrc.sim.mujoco_plant.MujocoPlant`; its draws are not batched).
        mujoco_integrator: MuJoCo's integrator, ``"rk4"`` or ``"implicitfast"``.
    """

    robot: str
    target: tuple[float, ...]
    dimensions: tuple[Dimension, ...]
    joints: tuple[str, ...] | None = None
    theta0: tuple[float, ...] | None = None
    duration: float = 3.0
    h: float = 0.001
    poles: tuple[float, ...] = (6.0,)
    kx1: tuple[float, ...] = (20.0,)
    kx2: tuple[float, ...] = (10.0,)
    delta: tuple[float, ...] = (0.05,)
    payload_frame: str | None = None
    draws: int = DEFAULT_DRAWS
    method: str = "lhs"
    grid: int = 3
    seed: int = 0
    eps1: float | None = None
    plant: str = "pinocchio"
    mujoco_integrator: str = "rk4"

    def __post_init__(self) -> None:
        from ..sim.mujoco_plant import INTEGRATORS, PLANTS

        if self.plant not in PLANTS:
            raise ParameterError("plant", self.plant, " or ".join(f"'{p}'" for p in PLANTS))
        if self.mujoco_integrator not in INTEGRATORS:
            raise ParameterError("mujoco_integrator", self.mujoco_integrator,
                                 " or ".join(f"'{i}'" for i in INTEGRATORS))
        if self.plant == "mujoco" and any(d.name == "coulomb" for d in self.dimensions):
            raise ParameterError("coulomb", "swept", "left out with the MuJoCo plant (MuJoCo's "
                                 "frictionloss is another law than ivsrc's tanh one)")
        if self.plant == "pinocchio" and self.mujoco_integrator != "rk4":
            raise ParameterError("mujoco_integrator", self.mujoco_integrator,
                                 "given with plant 'mujoco'")
        if self.method not in METHODS:
            raise ParameterError("method", self.method, f"one of {', '.join(METHODS)}")
        for name, value, low in (("draws", self.draws, 1), ("grid", self.grid, 1),
                                 ("seed", self.seed, 0)):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ParameterError(name, value, f"an integer >= {low}")
        if not self.dimensions:
            raise ParameterError("dimensions", "none", "at least one swept parameter")
        names = [d.name for d in self.dimensions]
        if len(set(names)) != len(names):
            raise ParameterError("dimensions", names, "each parameter swept once")
        count = self.grid ** len(self.dimensions) if self.method == "grid" else self.draws
        if count > MAX_DRAWS:
            raise ParameterError("grid" if self.method == "grid" else "draws", count,
                                 f"at most {MAX_DRAWS} simulations per sweep")
        _validate.scalar("duration", self.duration, unit="s", low=0.0)
        _validate.scalar("h", self.h, unit="s", low=0.0)

    @property
    def count(self) -> int:
        """Number of simulations."""
        return self.grid ** len(self.dimensions) if self.method == "grid" else self.draws

    def to_json(self) -> str:
        """The spec as JSON (what ``resume`` compares)."""
        return json.dumps(asdict(self), sort_keys=True, allow_nan=False)


def points(spec: SweepSpec) -> np.ndarray:
    """The sweep's points, shape ``(count, len(dimensions))``, reproducible from ``seed``."""
    lo = np.array([d.low for d in spec.dimensions])
    hi = np.array([d.high for d in spec.dimensions])
    if spec.method == "grid":
        axes = [np.linspace(a, b, spec.grid) for a, b in zip(lo, hi, strict=True)]
        return np.array(list(itertools.product(*axes)), dtype=float)
    if spec.method == "lhs":
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=len(spec.dimensions), seed=spec.seed).random(spec.draws)
    else:
        unit = np.random.default_rng(spec.seed).random((spec.draws, len(spec.dimensions)))
    return lo + unit * (hi - lo)


@functools.lru_cache(maxsize=8)
def _robot(name: str, joints: tuple[str, ...] | None) -> Any:
    from ..model.robot import load_robot

    return load_robot(name, joints=joints)


def run_draw(spec: SweepSpec, index: int, values: Sequence[float]) -> dict[str, Any]:
    """Simulate one draw; its record: index, parameters, per-joint metrics (or the error).

    Runs in a worker: everything it needs is in its arguments, and the robot is
    loaded once per process.
    """
    params = {d.name: float(v) for d, v in zip(spec.dimensions, values, strict=True)}
    robot = _robot(spec.robot, spec.joints)
    try:
        metrics = _simulate(spec, robot, params, index)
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
    from ..sim.batch import simulate_batch
    from ..sim.plant import PinocchioPlant

    robot = _robot(spec.robot, spec.joints)
    params = [{d.name: float(v) for d, v in zip(spec.dimensions, row, strict=True)}
              for row in values]
    out: dict[int, dict[str, Any]] = {}
    parts: dict[int, tuple[Any, ...]] = {}
    for i, p in zip(indices, params, strict=True):  # a draw that cannot be set up is a row
        try:
            parts[i] = _parts(spec, robot, p, i)
        except Exception as exc:
            out[i] = {"draw": i, "params": p, "error": _error_text(exc)}
    good = [i for i in indices if i in parts]
    if good:
        truth, actuator, _, _, start = parts[good[0]]
        try:
            runs: list[Any] = simulate_batch(
                PinocchioPlant(robot, truth), [parts[i][3] for i in good], start,
                spec.duration, actuator=actuator, errors="keep")
        except Exception as exc:
            if interrupted(exc):
                raise KeyboardInterrupt from exc
            runs = [exc] * len(good)
        by_draw = dict(zip(indices, params, strict=True))
        for i, res in zip(good, runs, strict=True):
            p = by_draw[i]
            out[i] = ({"draw": i, "params": p, "error": _error_text(res)}
                      if isinstance(res, Exception) else
                      {"draw": i, "params": p, "error": "", **_metrics(res, robot, parts[i][3])})
    return [out[i] for i in indices]


def _error_text(exc: BaseException) -> str:
    """A draw's error as its row says it: ivsrc's own message, else the type and message."""
    return str(exc) if isinstance(exc, IvsrcError) else f"{type(exc).__name__}: {exc}"


def _run_each(spec: SweepSpec, indices: Sequence[int], values: Sequence[Sequence[float]]
              ) -> list[dict[str, Any]]:
    """:func:`run_draw` for each draw in turn (one task, one round trip)."""
    return [run_draw(spec, i, v) for i, v in zip(indices, values, strict=True)]


def _parts(spec: SweepSpec, robot: Any, params: dict[str, float], index: int
           ) -> tuple[Any, Any, Any, Any, np.ndarray]:
    """A draw's ``(truth, actuator, sensor, controller, start)``."""
    from ..control.controller import IVSRC, surfaces_from_poles
    from ..sim.actuator import IdealActuator, TorqueLimit
    from ..sim.joint_sensor import JointSensor

    n = robot.nv
    limit = robot.effort_limits
    actuator = TorqueLimit(limit) if np.isfinite(limit).any() else IdealActuator()
    sensor = (JointSensor(robot, noise_q=params["noise_q"], seed=spec.seed + index)
              if params.get("noise_q", 0.0) > 0 else None)
    gains = {k: params.get(k, getattr(spec, k)) for k in CONTROLLER_DIMENSIONS}
    ctrl = IVSRC(robot, np.asarray(spec.target), surfaces=surfaces_from_poles(spec.poles, n),
                 h=params.get("h", spec.h), **gains)
    start = robot.theta_ref if spec.theta0 is None else np.asarray(spec.theta0)
    return _truth(spec, params), actuator, sensor, ctrl, start


def _simulate(spec: SweepSpec, robot: Any, params: dict[str, float], index: int
              ) -> dict[str, Any]:
    from ..sim.plant import PinocchioPlant, Plant
    from ..sim.simulate import simulate

    truth, actuator, sensor, ctrl, start = _parts(spec, robot, params, index)
    plant: Plant
    if spec.plant == "mujoco":
        from ..sim.mujoco_plant import MujocoPlant

        plant = MujocoPlant.from_robot(robot, truth, integrator=spec.mujoco_integrator)
    else:
        plant = PinocchioPlant(robot, truth)
    res = simulate(plant, ctrl, start, spec.duration, actuator=actuator, sensor=sensor)
    return _metrics(res, robot, ctrl)


def theory_bound(result: Any, controller: Any) -> np.ndarray:
    """Per joint, what Theorems 1 and 2 promise for the disturbance this run met [rad or m].

    ``N`` is the largest ``|n1|`` the sampled loop had to reject (Eq. 35,
    :func:`~ivsrc.analysis.checks.estimate_disturbance_bound`); Theorem 2 turns
    it into ``|s| <= eta`` (Eq. 40), and the tight form of Theorem 1 into
    ``max |q - q_s*| <= P eta`` (``P``: :func:`~ivsrc.analysis.theorems.tight_bounds`).
    A deviation over it means the run left the theory's assumptions (a limit
    reached, a sampled loop far from its continuous model).
    """
    from .checks import estimate_disturbance_bound
    from .theorems import theorem2

    loops = controller.loops
    k1, k2, dl = ([getattr(loop, g) for loop in loops] for g in ("kx1", "kx2", "delta"))
    n_seen = estimate_disturbance_bound(result, k1, k2, dl)
    return np.array([_position_gain(loop.surface.kp, loop.surface.ki)
                     * theorem2(a, b, c, float(n)).eta
                     for loop, a, b, c, n in zip(loops, k1, k2, dl, n_seen, strict=True)])


@functools.lru_cache(maxsize=64)
def _position_gain(kp: float, ki: float) -> float:
    from ..control.surface import IntegralSlidingSurface
    from .theorems import tight_bounds

    return tight_bounds(IntegralSlidingSurface(kp, ki))[0]


def _metrics(res: Any, robot: Any, controller: Any) -> dict[str, Any]:
    """A finished draw's per-joint columns."""
    n = robot.nv
    m = res.metrics()
    tol = np.array(m["settle_tolerance_deg"])
    scale = np.where(robot.prismatic, 1.0, 180.0 / math.pi)
    return {key: m[key] for key in COLUMNS[:-2] if key not in ("overshoot_deg",
                                                                 "theory_bound_deg")} | {
        # An infinite bound (no finite promise for this disturbance) is written empty.
        "theory_bound_deg": [float(b) if math.isfinite(b) else None
                             for b in theory_bound(res, controller) * scale],
        "overshoot_deg": m["overshoot_deg"] or [math.nan] * n,
        "settled": (np.array(m["final_error_deg"]) <= tol).tolist(),
        "joint_names": list(robot.joint_names)}


def _truth(spec: SweepSpec, params: dict[str, float]) -> Any:
    from ..model.parameters import ParameterSet, Payload

    links = {k[5:]: 1.0 + v for k, v in params.items() if k.startswith("link:")}
    mass = params.get("payload", 0.0)
    return ParameterSet(
        mass_scale=1.0 + params.get("mass_error", 0.0), link_scales=links,
        payloads=(Payload(mass, spec.payload_frame),) if mass > 0 else (),
        viscous=params.get("viscous"), coulomb=params.get("coulomb"))


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: the tidy table, its summary, and what this call computed.

    Attributes:
        spec: The sweep.
        records: One record per draw, sorted by draw (see :func:`run_draw`).
        computed: Draws this call simulated (the others were read back by resume).
        out: The output folder (None when not written).
    """

    spec: SweepSpec
    records: tuple[dict[str, Any], ...]
    computed: tuple[int, ...]
    out: Path | None = None

    @property
    def joint_names(self) -> list[str]:
        """Controlled joints in the model's order (the records' order)."""
        for rec in self.records:
            if not rec["error"]:
                return list(rec["joint_names"])
        return list(_robot(self.spec.robot, self.spec.joints).joint_names)

    def _shown(self) -> list[tuple[int, str]]:
        """(record index, name) of each joint in the table's order: ``spec.joints`` as given."""
        names = self.joint_names
        order = list(self.spec.joints) if self.spec.joints else names
        return [(names.index(name), name) for name in order]

    def columns(self) -> dict[str, list[Any]]:
        """The tidy table, column by column: one row per draw and joint."""
        dims = [d.name for d in self.spec.dimensions]
        cols: dict[str, list[Any]] = {k: [] for k in ["draw", *dims, "joint", *COLUMNS]}
        for rec in self.records:
            for j, joint in self._shown():
                cols["draw"].append(rec["draw"])
                for d in dims:
                    cols[d].append(rec["params"][d])
                cols["joint"].append(joint)
                for key in COLUMNS[:-2]:
                    cols[key].append(math.nan if rec["error"] else rec[key][j])
                cols["settled"].append(None if rec["error"] else rec["settled"][j])
                cols["error"].append(rec["error"])
        return cols

    def summary(self) -> dict[str, Any]:
        """Per joint: quantiles of ``max |q - q_s*|``, the worst draw, and counts.

        Counted: draws over eps1, over their own theory bound (:func:`theory_bound`),
        and not settled.
        """
        good = [r for r in self.records if not r["error"]]
        out: dict[str, Any] = {"draws": len(self.records), "errors": len(self.records)
                               - len(good), "eps1_deg": None if self.spec.eps1 is None
                               else math.degrees(self.spec.eps1), "joints": {}}
        for j, joint in self._shown():
            dev = np.array([r["max_deviation_deg"][j] for r in good])
            if dev.size == 0:
                out["joints"][joint] = None
                continue
            worst = good[int(np.argmax(dev))]
            q = np.quantile(dev, [0.5, 0.9, 0.99])
            out["joints"][joint] = {
                "median_deg": float(q[0]), "p90_deg": float(q[1]), "p99_deg": float(q[2]),
                "max_deg": float(dev.max()), "worst_draw": worst["draw"],
                "worst_params": worst["params"],
                "over_eps1": None if self.spec.eps1 is None
                else int(np.sum(dev > math.degrees(self.spec.eps1))),
                "theory_bound_max_deg": max((r["theory_bound_deg"][j] for r in good
                                             if r["theory_bound_deg"][j] is not None),
                                            default=None),
                "over_theory_bound": int(sum(r["theory_bound_deg"][j] is not None
                                             and r["max_deviation_deg"][j]
                                             > r["theory_bound_deg"][j] for r in good)),
                "not_settled": int(sum(not r["settled"][j] for r in good))}
        return out

    def write(self, out: str | os.PathLike[str]) -> list[Path]:
        """Write ``sweep.csv``, ``sweep.parquet`` and ``summary.json`` into ``out``, each whole."""
        folder = Path(out)
        cols = self.columns()
        paths = [folder / "sweep.csv", folder / "sweep.parquet", folder / "summary.json"]
        write_text_atomic(paths[0], _csv(cols), name="out")
        _write_parquet(paths[1], cols)
        write_text_atomic(paths[2], json.dumps(self.summary(), indent=2, allow_nan=False) + "\n",
                          name="out")
        return paths


def _csv(cols: dict[str, list[Any]]) -> str:
    keys = list(cols)
    lines = [",".join(keys)]
    for row in zip(*cols.values(), strict=True):
        lines.append(",".join(_cell(x) for x in row))
    return "\n".join(lines) + "\n"


def _cell(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return "" if math.isnan(x) else repr(x)  # repr: every bit, read back exactly
    if isinstance(x, str):
        return '"' + x.replace('"', '""') + '"' if ("," in x or '"' in x or "\n" in x) else x
    return str(x)


def _write_parquet(path: Path, cols: dict[str, list[Any]]) -> None:
    import tempfile

    check_tables()
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .._io import publish

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    types = {"draw": pa.int64(), "joint": pa.string(), "settled": pa.bool_(),
             "error": pa.string()}
    schema = pa.schema([(k, types.get(k, pa.float64())) for k in cols])
    try:
        pq.write_table(pa.table(cols, schema=schema), tmp)
        publish(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def check_tables() -> None:
    """Fail before any draw if the Parquet writer is missing."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise ParameterError("out", "sweep.parquet", "written with pyarrow installed: pip "
                             "install 'ivsrc[sweep]'") from None


def _read_record(folder: Path, spec: SweepSpec) -> dict[int, dict[str, Any]]:
    """The draws already finished in ``folder`` (whole lines only), after checking its spec."""
    stored = folder / SPEC
    if not stored.is_file():
        raise ParameterError("resume", str(folder), f"a folder a sweep wrote (no {SPEC})")
    try:
        same = json.loads(stored.read_text()) == json.loads(spec.to_json())
    except (ValueError, UnicodeDecodeError):
        raise ParameterError("resume", str(folder), f"a folder a sweep wrote (its {SPEC} is "
                             "not JSON)") from None
    if not same:
        raise ParameterError("resume", str(folder), "a sweep of the same settings (its "
                             f"{SPEC} differs: start a new --out instead)")
    done: dict[int, dict[str, Any]] = {}
    record = folder / RECORD
    if record.is_file():
        for line in record.read_text(errors="replace").splitlines(keepends=True):
            rec = _parse_record(line, spec)
            if rec is not None:
                done[rec["draw"]] = rec
    return done


def _parse_record(line: str, spec: SweepSpec) -> dict[str, Any] | None:
    """A whole, well-formed record of this sweep, or None (recomputed: a cut or damaged line)."""
    if not line.endswith("\n"):
        return None
    try:
        rec = json.loads(line)
    except ValueError:
        return None
    dims = {d.name for d in spec.dimensions}
    ok = (isinstance(rec, dict) and isinstance(rec.get("draw"), int)
          and 0 <= rec["draw"] < spec.count and isinstance(rec.get("params"), dict)
          and set(rec["params"]) == dims and isinstance(rec.get("error"), str)
          and (rec["error"] != "" or all(k in rec for k in (*COLUMNS[:-1], "joint_names"))))
    return rec if ok else None


def _start_record(folder: Path, spec: SweepSpec, resume: bool) -> dict[int, dict[str, Any]]:
    check_folder(folder, "out")
    if resume:
        done = _read_record(folder, spec)
        # Rewrite whole lines only, so appends start on a fresh line.
        write_text_atomic(folder / RECORD, "".join(json.dumps(r) + "\n"
                                                   for r in done.values()), name="out")
        return done
    if folder.exists() and any(folder.iterdir()):
        raise ParameterError("out", str(folder), "a new or empty folder (or --resume to "
                             "continue the sweep in it)")
    folder.mkdir(parents=True, exist_ok=True)
    write_text_atomic(folder / SPEC, spec.to_json() + "\n", name="out")
    return {}


def _append(folder: Path, record: dict[str, Any]) -> None:
    """Append one whole line and make it durable before the next."""
    line = (json.dumps(record) + "\n").encode()
    fd = os.open(folder / RECORD, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)


class Task(NamedTuple):
    """Draws run by one call in a worker: one draw alone, or a batch."""

    draws: tuple[int, ...]
    batched: bool


def tasks(spec: SweepSpec, pts: np.ndarray, todo: Sequence[int]) -> list[Task]:
    """The draws of ``todo`` as tasks: batches of draws sharing a true model, or chunks of others.

    A draw is batched when the spec sweeps no sensor noise and another of its
    draws (missing or not) has the same values in every dimension but the
    gains: the grouping follows from the spec, not from what is left to do.
    Batched tasks hold at most :data:`BATCH_DRAWS` draws; a one-draw task of a
    batched draw is still a batch (the same arithmetic). The other draws run
    one by one, a chunk of them per task (:data:`CHUNK_SHARE`).
    """
    names = [d.name for d in spec.dimensions]
    shared = [j for j, name in enumerate(names) if name not in CONTROLLER_DIMENSIONS]
    keys = [tuple(row) for row in pts[:, shared].tolist()]
    counts: dict[tuple[float, ...], int] = {}
    for key in keys:
        counts[key] = counts.get(key, 0) + 1
    batched = "noise_q" not in names and spec.plant == "pinocchio"
    out: list[Task] = []
    groups: dict[tuple[float, ...], list[int]] = {}
    alone = []
    for i in todo:
        if batched and counts[keys[i]] > 1:
            groups.setdefault(keys[i], []).append(i)
        else:
            alone.append(i)
    chunk = max(1, min(MAX_CHUNK, spec.count // CHUNK_SHARE))
    out += [Task(tuple(alone[k:k + chunk]), False) for k in range(0, len(alone), chunk)]
    for members in groups.values():
        out += [Task(tuple(members[k:k + BATCH_DRAWS]), True)
                for k in range(0, len(members), BATCH_DRAWS)]
    return sorted(out, key=lambda task: task.draws[0])


def _submit(pool: Executor, spec: SweepSpec, task: Task, pts: np.ndarray, done: int
            ) -> Future[Any]:
    try:
        if task.batched:
            return pool.submit(run_draws, spec, list(task.draws),
                               [pts[i].tolist() for i in task.draws])
        if len(task.draws) == 1:
            return pool.submit(run_draw, spec, task.draws[0], pts[task.draws[0]].tolist())
        return pool.submit(_run_each, spec, list(task.draws), [pts[i].tolist() for i in task.draws])
    except Exception as exc:  # a broken pool refuses new work
        raise _executor_failed(exc, done, spec.count) from None


def _executor_failed(exc: Exception, done: int, total: int) -> ExecutorError:
    return ExecutorError(f"the sweep's executor failed ({type(exc).__name__}: {exc}) after "
                         f"{done} of {total} draws, which are recorded; resume the sweep "
                         "(--resume) to compute only the missing ones")


def _records_of(fut: Future[Any], done: int, total: int) -> list[dict[str, Any]]:
    """A finished task's records; a failure here is the executor's (the draws catch their own)."""
    try:
        rec: dict[str, Any] | list[dict[str, Any]] = fut.result()
    except Exception as exc:
        raise _executor_failed(exc, done, total) from None
    return rec if isinstance(rec, list) else [rec]


def sweep(spec: SweepSpec, out: str | os.PathLike[str] | None = None, *,
          executor: Executor | None = None, resume: bool = False,
          progress: Callable[[int, int, str], None] | None = None,
          window: int = 64) -> SweepResult:
    """Run every draw of ``spec`` (on ``executor``), recording each as it finishes.

    Args:
        spec: The sweep.
        out: Output folder: the record, then the tables (None: in memory only).
        executor: Runs the draws (default: in this process).
        resume: Continue the sweep recorded in ``out``: only missing draws run.
        progress: Called as ``progress(done, total, label)`` after each draw.
        window: Most tasks in flight at once (a task is one draw or one batch; bounds
            memory and lost work).

    Returns:
        The :class:`SweepResult` (tables written into ``out`` when given).
    """
    from .executors import SerialExecutor

    folder = None if out is None else Path(out)
    if folder is not None:
        check_tables()
    done = {} if folder is None else _start_record(folder, spec, resume)
    pts = points(spec)
    todo = tasks(spec, pts, [i for i in range(spec.count) if i not in done])
    pool = executor or SerialExecutor()
    if isinstance(pool, SerialExecutor):
        # It runs a task at submission: a window of one records each draw as it ends,
        # so a Ctrl-C loses only the draw that was running.
        window = 1
    computed: list[int] = []
    pending: set[Future[Any]] = set()
    it = iter(todo)
    try:
        while True:
            while len(pending) < window and (task := next(it, None)) is not None:
                pending.add(_submit(pool, spec, task, pts, len(done)))
            if not pending:
                break
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                for rec in _records_of(fut, len(done), spec.count):
                    done[rec["draw"]] = rec
                    computed.append(rec["draw"])
                    if folder is not None:
                        _append(folder, rec)
                    if progress is not None:
                        progress(len(done), spec.count, "draws")
    finally:
        for fut in pending:
            fut.cancel()
    result = SweepResult(spec, tuple(done[i] for i in sorted(done)), tuple(sorted(computed)),
                         folder)
    if folder is not None:
        result.write(folder)
    return result

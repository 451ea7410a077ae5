"""What every command shares: the flag each library name is, the error line, JSON, the bar.

The library's errors name its parameters (``kx1``, ``controller.kx1``,
``sensor.delay_samples``); :func:`error_line` names the flag instead, from
the error's own fields (:meth:`ivsrc.IvsrcError.message_for`): no message is
rewritten. A command may say more precise names for one run (:data:`FLAGS`
is the table, ``names`` the run's additions).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Mapping
from typing import Any

from ivsrc.errors import IvsrcError, OutputPathError, ParameterError
from ivsrc.outputs import check_distinct, check_writable, write_text_atomic

__all__ = ["FLAGS", "BOX_FLAGS", "error_line", "number", "write_json", "bar", "check_outputs",
           "input_files",
           "executor_of"]

#: Library parameter (or scenario field path) -> the flag that sets it.
FLAGS: dict[str, str] = {
    "robot": "--robot", "robot.name": "--robot", "joints": "--joints",
    "robot.joints": "--joints", "package_dirs": "--package-dir", "gravity": "--gravity",
    "robot.gravity": "--gravity", "mjcf": "--mjcf", "plant.mjcf": "--mjcf",
    "theta0": "--q0-deg", "target": "--target-deg",
    "reference": "the reference (--via-deg, --target-deg, --sine-deg)", "max_velocity": "--max-vel",
    "max_acceleration": "--max-acc", "max_jerk": "--max-jerk", "frequency": "--sine-hz",
    "controller": "--controller", "pole": "--pole", "poles": "--pole",
    "controller.poles": "--pole", "controller.switching": "--switching",
    **{k: f"--{k}" for k in ("kx1", "kx2", "delta")},
    **{f"controller.{k}": f"--{k}" for k in ("kx1", "kx2", "delta")},
    "h": "--h", "duration": "--duration", "substeps": "--substeps",
    "mass_error": "--mass-error", "mass_scale": "--mass-error", "truth.mass_scale":
    "--mass-error", "payload": "--payload", "payload mass": "--payload",
    "truth.payload": "--payload", "payload frame": "--payload-frame",
    "viscous": "--viscous", "coulomb": "--coulomb", "armature": "--armature",
    "friction": "--viscous/--coulomb (or the URDF's)", "max_torque_noise": "--max-torque-noise",
    "truth.viscous, coulomb, armature, link_scales": "--viscous, --coulomb, --armature",
    "coulomb_velocity": "--coulomb-velocity", "plant.coulomb_velocity": "--coulomb-velocity",
    "friction_model": "--friction-model", "plant.friction_model": "--friction-model",
    "integrator": "--mujoco-integrator", "plant.integrator": "--mujoco-integrator",
    "counts": "--encoder-counts", "noise_q": "--noise-q", "noise_v": "--noise-v",
    "velocity": "--velocity", "sensor.velocity": "--velocity",
    "delay_samples": "--delay-samples", "sensor.delay_samples": "--delay-samples",
    "dropout": "--dropout", "seed": "--seed", "observer": "--observer",
    "bandwidth": "--observer-bandwidth", "observer.bandwidth": "--observer-bandwidth",
    "disturbance_bandwidth": "--disturbance-bandwidth",
    "observer.disturbance_bandwidth": "--disturbance-bandwidth",
    "torque_limit": "--torque-limit", "actuator.limit": "--torque-limit",
    "settle_tolerance": "--settle-tol", "kappa": "--kappa", "N": "--N", "samples": "--samples",
    "margin": "--margin", "bound": "--bound", "out": "--out", "draws": "--draws",
    "grid": "--grid", "workers": "--workers", "executor": "--executor", "dask": "--dask",
    "dask_timeout": "--dask-timeout", "resume": "--resume", "method": "--method", "fps": "--fps",
    "fmt": "--format",
    "dpi": "--dpi", "dimension": "--dimension", "controllers": "--controllers",
    "budget": "--budget", "times": "--segment-time",
    **{f"sensor.{k}": f"--{k.replace('_', '-')}" for k in ("noise_q", "noise_v", "velocity",
                                                             "delay_samples", "dropout")},
    "sensor.counts": "--encoder-counts",
}
#: With --scenario, the names of what the file holds: its own keys, not the flags.
SCENARIO_KEYS: dict[str, str] = {
    **{k: "controller.poles" for k in ("pole", "poles", "controller.poles")},
    **{k: f"controller.{k}" for k in ("kx1", "kx2", "delta", "switching")},
    **{f"controller.{k}": f"controller.{k}" for k in ("kx1", "kx2", "delta", "switching")},
    "controller": "controller", "h": "h", "duration": "duration", "substeps": "substeps",
    "theta0": "theta0", "target": "reference.target", "reference": "reference",
    "truth.mass_scale": "truth.mass_scale", "nominal.mass_scale": "nominal.mass_scale",
    **{k: f"sensor.{k}" for k in ("counts", "noise_q", "noise_v", "velocity", "delay_samples",
                                  "dropout")},
    **{f"sensor.{k}": f"sensor.{k}" for k in ("counts", "noise_q", "noise_v", "velocity",
                                              "delay_samples", "dropout")},
    "seed": "seed", "settle_tolerance": "settle_tolerance",
    "torque_limit": "actuator.limit", "actuator.limit": "actuator.limit",
    "bandwidth": "observer.bandwidth", "observer.bandwidth": "observer.bandwidth",
}
#: Where a command takes a box (design, check) or sweeps (sweep), the mass error is its box.
BOX_FLAGS: dict[str, str] = {"mass_error": "--mass-uncertainty",
                             "mass_scale": "--mass-uncertainty"}


def error_line(exc: IvsrcError, names: Mapping[str, str]) -> str:
    """The one line for ``exc``: its message, with the flag for the library's name."""
    name = getattr(exc, "name", None)
    if isinstance(name, str) and name in names:
        return f"ivsrc: error: {exc.message_for(names[name])}"
    return f"ivsrc: error: {exc}"


def number(flag: str, value: float, *, unit: str = "", low: float | None = None,
           low_open: bool = True, high: float | None = None) -> float:
    """A flag's number inside its bounds (argparse made it a float already)."""
    suffix = f" [{unit}]" if unit else ""
    if not math.isfinite(value):
        raise ParameterError(flag, value, f"finite{suffix}")
    if low is not None and (value <= low if low_open else value < low):
        raise ParameterError(flag, value, f"{'>' if low_open else '>='} {low:g}{suffix}")
    if high is not None and value > high:
        raise ParameterError(flag, value, f"<= {high:g}{suffix}")
    return value


def check_outputs(outputs: Mapping[str, str | None], robot: str | None,
                  inputs: Mapping[str, str | None] | None = None) -> None:
    """Every output writable as a regular file, none equal to an input file or another output.

    Args:
        outputs: Flag -> output path (None: not given).
        robot: ``--robot`` (an input when it is a file).
        inputs: More input files by flag (``--scenario``, ``--mjcf``), None where not given.
    """
    import os

    for name, path in outputs.items():
        if path is not None:
            check_writable(path, name)
    given = {"--robot": robot if robot is not None and os.path.isfile(robot) else None,
             **(inputs or {})}
    check_distinct(outputs, given)


def input_files(args: Any) -> dict[str, str | None]:
    """The input files the flags name besides --robot (--scenario, --mjcf), where they are files."""
    import os

    out: dict[str, str | None] = {}
    for flag, dest in (("--scenario", "scenario"), ("--mjcf", "mjcf")):
        path = getattr(args, dest, None)
        out[flag] = path if isinstance(path, str) and path and os.path.isfile(path) else None
    return out


def write_json(path: str | None, data: dict[str, Any]) -> None:
    """Write ``data`` to ``path`` (``--json``) whole or not at all, and say so."""
    if path:
        try:
            text = json.dumps(data, indent=2, allow_nan=False) + "\n"
        except ValueError as exc:  # a NaN or infinity the library let through
            raise OutputPathError("--json", path, f"cannot hold a number JSON has no name "
                                  f"for ({exc})") from None
        write_text_atomic(path, text, name="--json")
        print(f"wrote {path}")


def bar(disable: bool) -> tuple[Callable[[int, int, str], None], Callable[[], None]]:
    """A progress callback drawing a tqdm bar on stderr, and the function that closes it."""
    from tqdm import tqdm

    bars: list[Any] = []

    def progress(done: int, total: int, label: str) -> None:
        if not bars or bars[-1].n > done:  # a new phase counts from the start
            if bars:
                bars[-1].close()
            bars.append(tqdm(total=total, disable=disable, unit="step", file=sys.stderr,
                             dynamic_ncols=True))
        current = bars[-1]
        current.total = total
        current.set_description(label[:40])
        current.update(done - current.n)

    def close() -> None:
        for b in bars:
            b.close()

    return progress, close


def executor_of(args: Any) -> tuple[Any, Callable[..., None]]:
    """The executor --executor/--workers/--dask name, and the function that shuts it down."""
    from ivsrc.analysis.executors import DASK_TIMEOUT, make_executor

    if args.executor == "serial" and args.workers is not None:
        raise ParameterError("--workers", args.workers, "given with --executor process or dask")
    if args.executor != "dask" and args.dask is not None:
        raise ParameterError("--dask", args.dask, "given with --executor dask")
    if args.dask_timeout is not None and args.dask in (None, "local"):
        raise ParameterError("--dask-timeout", args.dask_timeout, "given with --dask ADDRESS "
                             "(a scheduler to join; a local cluster is started, not joined)")
    timeout = DASK_TIMEOUT if args.dask_timeout is None else args.dask_timeout
    address = "local" if args.dask is None else args.dask
    return make_executor(args.executor, args.workers, address, timeout)


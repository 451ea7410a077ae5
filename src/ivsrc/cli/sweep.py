"""``ivsrc sweep``: the flags' scenario over a box of draws, on an executor; the tables."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ivsrc import (
    Dimension,
    IvsrcError,
    ParameterError,
    ParameterSet,
    ShapeError,
    SweepResult,
    SweepSpec,
    build_model,
    sweep,
)
from ivsrc._parser import EXIT_ALL_FAILED
from ivsrc.analysis.preflight import check_inside_limits, sampled_loop_report
from ivsrc.analysis.sweep import (
    DEFAULT_DRAWS,
    DIMENSIONS,
    DRAW_COLUMNS,
    FIGURES,
    TABLES,
    check_tables,
    draw_scenario,
)
from ivsrc.outputs import check_folder, check_writable
from ivsrc.sim.simulate import check_run_size

from .common import bar, executor_of, number
from .flags import Flags, read

__all__ = ["main", "run", "dimensions", "sampled_limit_warning"]

#: The range flags, the dimension each sweeps.
RANGES = (("--mass-uncertainty", "mass_error"), ("--payload", "payload"),
          ("--viscous", "viscous"), ("--coulomb", "coulomb"), ("--noise-q", "noise_q"),
          ("--h-range", "h"), ("--kx1-range", "kx1"), ("--kx2-range", "kx2"),
          ("--delta-range", "delta"))


def _range(flag: str, name: str, values: list[float]) -> tuple[float, float]:
    """LOW HIGH, or one value: E for [-E, E] (masses), v for [0, v] (the others)."""
    if len(values) == 2:
        if values[1] < values[0]:
            raise ParameterError(flag, f"{values[0]:g} {values[1]:g}", "LOW HIGH with LOW <= "
                                 "HIGH")
        return (values[0], values[1])
    if len(values) != 1:
        raise ShapeError(flag, (2,), (len(values),))
    v = values[0]
    if name == "mass_error":
        if not 0.0 <= v < 1.0:
            raise ParameterError(flag, v, "in [0, 1) as one value E (it sweeps [-E, E]); "
                                 "LOW HIGH for a wider, one-sided range")
        return (-v, v)
    if DIMENSIONS[name][1][:2] == (0.0, True):
        raise ParameterError(flag, v, "LOW HIGH: one value v sweeps [0, v], and this "
                             "parameter must stay above 0")
    return (0.0, v)


def _number(flag: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ParameterError(flag, text, "a number") from None


def dimensions(args: argparse.Namespace) -> tuple[Dimension, ...]:
    """The box the range flags, --link-mass-error and --dimension describe."""
    dims: list[Dimension] = []
    for flag, name in RANGES:
        values = getattr(args, flag[2:].replace("-", "_"))
        if values is not None:
            lo, hi = _range(flag, name, values)
            dims.append(_named(flag, Dimension, name, lo, hi))
    for flag, rows, prefix, what in (("--link-mass-error", args.link_mass_error, "link:", "link"),
                                     ("--dimension", args.dimension, "", "field")):
        for field, lo, hi in rows or []:
            if not field or f"{prefix}{field}" in [d.name for d in dims]:
                raise ParameterError(flag, field or "''", f"a {what} named once")
            dims.append(_named(flag, Dimension, f"{prefix}{field}", _number(flag, lo),
                               _number(flag, hi)))
    if not dims:
        raise ParameterError("--mass-uncertainty", "none", "given, or another swept parameter "
                             "(--payload, --viscous, --coulomb, --noise-q, --h-range, "
                             "--kx1-range, --kx2-range, --delta-range, --link-mass-error, "
                             "--dimension)")
    return tuple(dims)


def _named(flag: str, make: type[Dimension], *values: object) -> Dimension:
    """``make(*values)``, its errors naming ``flag`` (the range's ends are the flag's)."""
    try:
        return make(*values)  # type: ignore[arg-type]
    except ParameterError as exc:
        raise ParameterError(flag, exc.value, exc.valid) from None


def _check_run_flags(args: argparse.Namespace) -> None:
    """Refuse flags the chosen points or executor would ignore."""
    if args.grid is not None:
        if args.grid < 1:
            raise ParameterError("--grid", args.grid, "an integer >= 1")
        for flag, value in (("--draws", args.draws), ("--method", args.method)):
            if value is not None:
                raise ParameterError(flag, value, "left out with --grid (a grid has K points "
                                     "per swept parameter)")
    for key in ("kx1", "kx2", "delta"):
        if getattr(args, key) is not None and getattr(args, f"{key}_range") is not None:
            raise ParameterError(f"--{key}", getattr(args, key), f"left out with --{key}-range "
                                 f"(the range sets {key} of every joint, draw by draw)")


def spec_of(args: argparse.Namespace) -> tuple[SweepSpec, Flags]:
    """The sweep the flags describe: their scenario, the box, the points."""
    flags = read(args)
    scenario = flags.scenario
    _check_run_flags(args)
    dims = dimensions(args)
    for d in dims:
        if d.name == "h" and d.high >= scenario.duration:
            raise ParameterError("--h-range", d.high, f"< --duration = {scenario.duration:g} s")
        if d.name.startswith("link:"):
            try:
                build_model(flags.robot, ParameterSet(link_scales={d.name[5:]: 1.0}))
            except IvsrcError:
                raise ParameterError("--link-mass-error", d.name[5:], "a link or joint the "
                                     "controlled joints move (e.g. "
                                     f"{flags.robot.joint_names[-1]})") from None
    check_run_size(scenario.duration, min([scenario.h] + [d.low for d in dims if d.name == "h"]),
                   1, flags.robot.nv)
    parts = scenario.build()
    if not args.allow_outside_limits:
        check_inside_limits(flags.robot, parts.theta0, parts.reference, scenario.duration)
    eps1 = math.radians(number("--epsilon1-deg", args.epsilon1_deg, unit="deg", low=0.0))
    spec = SweepSpec(scenario=scenario, dimensions=dims,
                     draws=DEFAULT_DRAWS if args.draws is None else args.draws,
                     method="grid" if args.grid is not None else args.method or "lhs",
                     grid=args.grid or 1, seed=args.seed, eps1=eps1,
                     payload_frame=args.payload_frame)
    return spec, flags


def run(args: argparse.Namespace) -> tuple[SweepResult, Flags]:
    """``ivsrc sweep``: check everything, then run the draws on the chosen executor."""
    check_folder(args.out, "--out")
    spec, flags = spec_of(args)
    check_tables()
    outputs = list(TABLES) + (list(FIGURES) if args.plot else [])
    for name in outputs:  # a folder being resumed: every output must be ours to replace
        if Path(args.out).is_dir():
            check_writable(Path(args.out) / name, "--out")
    executor, close = executor_of(args)
    progress, close_bar = bar(args.no_progress)
    try:
        result = sweep(spec, args.out, executor=executor, resume=args.resume,
                       progress=progress)
    except BaseException:
        close_bar()
        close(True)  # Ctrl-C or a failure: stop the workers now, not after their draws
        raise
    close_bar()
    close(False)
    return result, flags


def report(result: SweepResult, given: list[str]) -> str:
    """The summary's table: per joint, quantiles of the deviation, counts, the worst draw."""
    summary = result.summary()
    width = max(5, max(len(j) for j in given))
    eps = summary["eps1_deg"]
    lines = [f"{result.spec.count} draws ({len(result.computed)} simulated now, "
             f"{summary['errors']} failed); max|q-q_s*| [deg] over the draws:",
             f"{'joint':<{width}}  {'median':>9} {'p90':>9} {'p99':>9} {'max':>9}  "
             f"over eps1 = {eps:g} deg  not settled  worst draw"]
    for name in given:
        j = summary["joints"][name]
        if j is None:
            lines.append(f"{name:<{width}}  every draw failed")
            continue
        lines.append(f"{name:<{width}}  {j['median_deg']:9.4g} {j['p90_deg']:9.4g} "
                     f"{j['p99_deg']:9.4g} {j['max_deg']:9.4g}  {j['over_eps1']:>20d}  "
                     f"{j['not_settled']:>11d}  {j['worst_draw']}")
    kept = summary["promise_kept"]
    if kept is not None:
        lines.append(f"promise kept (every joint within eps1 = {eps:g} deg of the trajectory "
                     f"predicted before the motion) in {kept['kept']} of {kept['draws']} "
                     f"draws ({kept['share']:.1%})")
    return "\n".join(lines)


def sampled_limit_warning(result: SweepResult) -> str | None:
    """One line when draws' gains are outside the sampled loop's stability limit, else None.

    How many, and ``ivsrc simulate``'s warning for the first of them (its check
    run again here, for that draw alone).
    """
    outside = result.outside_sampled_limit()
    if not outside:
        return None
    spec = result.spec
    rec = next(r for r in result.records if r["draw"] == outside[0])
    scenario = draw_scenario(spec, outside[0], [rec["params"][d.name] for d in spec.dimensions])
    why = sampled_loop_report(scenario, scenario.build()).warning
    return (f"the gains of {len(outside)} of {len(result.records)} draws are outside the "
            "sampled loop's stability limit (outside_sampled_limit in sweep.csv); draw "
            f"{outside[0]}: {why}")


def main(args: argparse.Namespace) -> int:
    """``ivsrc sweep``: the tables, the summary printed; exit 3 when every draw failed.

    Draws whose gains are outside the sampled loop's stability limit are said once,
    on stderr, as ``ivsrc simulate`` warns (:func:`sampled_limit_warning`).
    """
    result, flags = run(args)
    given = flags.order.to_given(result.joint_names)
    warning = sampled_limit_warning(result)
    if warning is not None:
        print(f"ivsrc: warning: {warning}", file=sys.stderr)
    print(report(result, given))
    for path in TABLES:
        print(f"wrote {Path(args.out) / path}")
    if args.plot:
        from ivsrc.viz.plots import save_figure, sweep_figures

        # The draw's own columns are results, not swept parameters to scatter against.
        table = {k: v for k, v in result.columns().items() if k not in DRAW_COLUMNS}
        for name, fig in sweep_figures(table, given,
                                       eps1_deg=result.summary()["eps1_deg"]).items():
            print(f"wrote {save_figure(fig, Path(args.out) / f'{name}.png')}")
    if not any(not rec["error"] for rec in result.records):
        return EXIT_ALL_FAILED  # every draw failed: the table says why, the status too
    return 0

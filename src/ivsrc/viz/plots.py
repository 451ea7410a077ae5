"""Figures of simulation results, for any number of joints (matplotlib).

Every function takes labelled results, ``[(label, SimulationResult), ...]``,
and returns a ``matplotlib.figure.Figure``; it reads the results only. The
predicted trajectory is drawn beside the simulated one and, where given, the
band of the prescribed accuracy ``eps1`` around it, so the claim and the
result are in one picture. Angles in degrees, labelled.

Figures are built with matplotlib's object API (``Figure``, no ``pyplot``),
so making them touches no global backend state: a notebook's inline backend
is left alone. :func:`save_figure` writes whole or not at all.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .._choices import FIGURE_DPI as DEFAULT_DPI
from .._choices import FIGURE_FORMATS as FORMATS
from ..columns import parameter_columns
from ..errors import ParameterError
from ..outputs import write_atomic
from ..sim.result import SimulationResult

__all__ = ["Run", "Styles", "save_figure", "errors_figure", "phase_figure", "torque_figure",
           "torques_figure", "deviation_grid_figure", "reaching_figure", "sweep_figures",
           "DEFAULT_DPI", "FORMATS"]

DEG = 180.0 / math.pi
#: Highest resolution :func:`save_figure` accepts [dots per inch].
MAX_DPI = 1200
#: A labelled result.
Run = tuple[str, SimulationResult]
#: Label -> (colour, line style).
Styles = Mapping[str, tuple[str, str]]
_FLOOR = 1e-6  # deg: where a log-scale deviation is drawn when it is exactly 0
_CEILING = 1e3  # deg: top of the log-scale deviation axes


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = DEFAULT_DPI,
                fmt: str = "png") -> Path:
    """Save ``fig`` at ``path`` in ``fmt``, whole or not at all.

    Args:
        fig: The figure.
        path: The file.
        dpi: Resolution [dots per inch] of raster output (PNG, and images inside
            SVG or PDF), 10 to :data:`MAX_DPI`.
        fmt: One of :data:`FORMATS`.

    Raises:
        ParameterError: ``fmt`` or ``dpi`` is not valid.
        OutputPathError: the file cannot be written.
    """
    check_figure_format(fmt, dpi)
    suffix = Path(path).suffix.lower()
    if suffix in {f".{f}" for f in FORMATS} and suffix != f".{fmt}":
        raise ParameterError("fmt", fmt, f"the format the path's suffix names ({suffix[1:]})")
    return write_atomic(path, lambda fh: fig.savefig(fh, dpi=dpi, format=fmt,
                                                     metadata=_METADATA[fmt]), name="path")


#: Per format, metadata that keeps the file the same from run to run (no dates).
_METADATA: dict[str, dict[str, object]] = {"png": {"Software": None},
                                           "svg": {"Date": None},
                                           "pdf": {"CreationDate": None}}


def check_figure_format(fmt: object, dpi: object) -> None:
    """Refuse a format outside :data:`FORMATS` or a resolution outside 10 to MAX_DPI."""
    if fmt not in FORMATS:
        raise ParameterError("fmt", fmt, f"one of {', '.join(FORMATS)}")
    if isinstance(dpi, bool) or not isinstance(dpi, (int, np.integer)) \
            or not 10 <= dpi <= MAX_DPI:
        raise ParameterError("dpi", dpi, f"an integer from 10 to {MAX_DPI}")


def _style(label: str, styles: Styles | None, k: int) -> tuple[str, str]:
    if styles and label in styles:
        return styles[label]
    return f"C{k % 10}", "-"


def _joints(runs: Sequence[Run]) -> tuple[str, ...]:
    return runs[0][1].joint_names


def errors_figure(runs: Sequence[Run], *, eps1: float | None = None,
                  styles: Styles | None = None, title: str | None = None,
                  extra: Sequence[Run] = ()) -> Figure:
    """Tracking error ``q - q_d`` (top, with the predicted ``q_s* - q_d``) and ``q - q_s*``.

    One column per joint. ``extra`` runs are drawn in the deviation row only,
    dashed; ``eps1`` [rad] shades the prescribed accuracy there.
    """
    names = _joints(runs)
    fig = Figure(figsize=(5.5 * len(names), 7))
    axes = fig.subplots(2, len(names), sharex=True, squeeze=False)
    for k, (label, r) in enumerate(extra):
        color, _ = _style(label, styles, k)
        for j in range(len(names)):
            axes[1, j].plot(r.t, r.deviation[:, j] * DEG, color=color, lw=1.2, ls="--",
                            label=label)
    for k, (label, r) in enumerate(runs):
        color, _ = _style(label, styles, k)
        ref = r.theta_d if r.theta_d is not None else r.target
        for j in range(len(names)):
            goal = ref[:, j] if ref.ndim == 2 else ref[j]
            axes[0, j].plot(r.t, (r.theta[:, j] - goal) * DEG, color=color, lw=1.6, label=label)
            axes[0, j].plot(r.t, (r.theta_pred[:, j] - goal) * DEG, color="k", lw=0.8, ls="--")
            axes[1, j].plot(r.t, r.deviation[:, j] * DEG, color=color, lw=1.2, label=label)
    for j, name in enumerate(names):
        axes[0, j].plot([], [], color="k", lw=0.8, ls="--", label="predicted q_s* - q_d")
        axes[0, j].set_title(name)
        axes[0, j].set_ylabel("error q - q_d [deg]")
        if eps1 is not None:
            axes[1, j].axhspan(-eps1 * DEG, eps1 * DEG, color="tab:green", alpha=0.12,
                               label=f"prescribed accuracy +-{eps1 * DEG:g} deg")
        axes[1, j].set_ylabel("deviation q - q_s* [deg]")
        axes[1, j].set_xlabel("time [s]")
        axes[0, j].legend(fontsize=8)
        axes[1, j].legend(fontsize=8, loc="upper right")
        axes[0, j].grid(alpha=0.3)
        axes[1, j].grid(alpha=0.3)
    return _finish(fig, title)


def phase_figure(runs: Sequence[Run], *, styles: Styles | None = None,
                 title: str | None = None) -> Figure:
    """Phase portraits: error rate against error, simulated and predicted, per joint."""
    names = _joints(runs)
    fig = Figure(figsize=(5.5 * len(names), 4.5))
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    for k, (label, r) in enumerate(runs):
        color, _ = _style(label, styles, k)
        for j in range(len(names)):
            axes[j].plot((r.theta[:, j] - r.target[j]) * DEG, r.v[:, j] * DEG, color=color,
                         lw=1.6, label=label)
            axes[j].plot((r.theta_pred[:, j] - r.target[j]) * DEG, r.v_pred[:, j] * DEG,
                         color="k", lw=0.8, ls="--")
    for j, name in enumerate(names):
        axes[j].plot([], [], color="k", lw=0.8, ls="--", label="predicted")
        axes[j].set_title(name)
        axes[j].set_xlabel("error q - q_d [deg]")
        axes[j].set_ylabel("its rate d(q - q_d)/dt [deg/s]")
        axes[j].legend(fontsize=8)
        axes[j].grid(alpha=0.3)
    return _finish(fig, title)


def torque_figure(runs: Sequence[Run], joint: int, *, styles: Styles | None = None,
                  title: str | None = None) -> Figure:
    """The applied torque of one joint against time, one line per run."""
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    for k, (label, r) in enumerate(runs):
        color, ls = _style(label, styles, k)
        ax.plot(r.t, r.tau[:, joint], color=color, ls=ls, lw=1.4, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"torque of {_joints(runs)[joint]} [N m]")
    ax.legend()
    ax.grid(alpha=0.3)
    return _finish(fig, title)


def torques_figure(runs: Sequence[Run], *, styles: Styles | None = None,
                   title: str | None = None) -> Figure:
    """Every joint's applied torque against time, one column per joint; limits dashed."""
    names = _joints(runs)
    fig = Figure(figsize=(5.5 * len(names), 4.2))
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    for k, (label, r) in enumerate(runs):
        color, ls = _style(label, styles, k)
        for j in range(len(names)):
            axes[j].plot(r.t, r.tau[:, j], color=color, ls=ls, lw=1.3, label=label)
    limit = runs[0][1].torque_limit
    for j, name in enumerate(names):
        if limit is not None and np.isfinite(limit[j]):
            axes[j].axhline(limit[j], color="k", lw=0.8, ls=":", label="torque limit")
            axes[j].axhline(-limit[j], color="k", lw=0.8, ls=":")
        axes[j].set(title=name, xlabel="time [s]", ylabel=f"torque of {name} [N m]")
        axes[j].grid(alpha=0.3)
    axes[-1].legend(fontsize=7)
    return _finish(fig, title)


def deviation_grid_figure(columns: Mapping[str, Sequence[Run]], *, eps1: float | None = None,
                          styles: Styles | None = None, title: str | None = None) -> Figure:
    """``|q - q_s*|`` on a log scale: one column per entry of ``columns``, one row per joint."""
    first = next(iter(columns.values()))
    names = _joints(first)
    fig = Figure(figsize=(14, 3.5 * len(names)))
    axes = fig.subplots(len(names), len(columns), sharex=True, sharey=True, squeeze=False)
    for c, (heading, runs) in enumerate(columns.items()):
        for k, (label, r) in enumerate(runs):
            color, ls = _style(label, styles, k)
            for j in range(len(names)):
                dev = np.maximum(np.abs(r.deviation[:, j]) * DEG, _FLOOR)
                axes[j, c].semilogy(r.t, dev, color=color, ls=ls, lw=1.2, label=label)
        for j in range(len(names)):
            _say_clipped(axes[j, c], [(label, np.abs(r.deviation[:, j]) * DEG)
                                      for label, r in runs], _FLOOR, _CEILING, "deg")
        for j, name in enumerate(names):
            if eps1 is not None:
                axes[j, c].axhline(eps1 * DEG, color="k", lw=0.8, ls=":")
            axes[j, c].set_title(f"{heading}, {name}")
            axes[j, c].grid(alpha=0.3, which="both")
            axes[j, 0].set_ylabel(f"|q - q_s*| [deg] (0 drawn at {_FLOOR:g})")
        axes[-1, c].set_xlabel("time [s]")
        axes[0, c].set_ylim(_FLOOR, _CEILING)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    return _finish(fig, title)


def reaching_figure(surface_runs: Sequence[Run], approach_runs: Sequence[Run],
                    reference: SimulationResult, *, joint: int, styles: Styles | None = None,
                    zoom: float = 0.12, t_max: float = 1.0) -> Figure:
    """``|s(t)|`` of one joint (reaching phase), and each joint's approach to its target.

    The approach panels zoom on ``zoom`` times the move around the target, so
    travel past 0 is overshoot; ``reference`` gives the dashed prediction.
    """
    names = reference.joint_names
    fig = Figure(figsize=(5 * (1 + len(names)), 4.5))
    axes = fig.subplots(1, 1 + len(names))
    for k, (label, r) in enumerate(surface_runs):
        color, ls = _style(label, styles, k)
        axes[0].semilogy(r.t, np.maximum(np.abs(r.s[:, joint]), 1e-9), color=color, ls=ls,
                         label=label)
    axes[0].set_title(f"reaching phase: |s(t)| of {names[joint]}")
    axes[0].set(xlabel="time [s]", ylabel="|s| [rad/s]", xlim=(0, t_max))
    for j in range(len(names)):
        _approach(axes[j + 1], approach_runs, reference, j, styles, zoom)
    axes[0].legend(fontsize=8)
    axes[0].grid(alpha=0.3, which="both")
    axes[-1].legend(fontsize=7, loc="lower right")
    return _finish(fig, None)


def _approach(ax: Axes, runs: Sequence[Run], reference: SimulationResult, j: int,
              styles: Styles | None, zoom: float) -> None:
    r0 = reference
    ax.plot(r0.t, (r0.theta_pred[:, j] - r0.target[j]) * DEG, color="k", lw=0.8, ls="--",
            label="predicted")
    for k, (label, r) in enumerate(runs):
        color, ls = _style(label, styles, k)
        ax.plot(r.t, (r.theta[:, j] - r.target[j]) * DEG, color=color, ls=ls, lw=1.2,
                label=label)
    ax.axhline(0.0, color="k", lw=0.5)
    span = abs(r0.target[j] - r0.theta[0, j]) * DEG
    ax.set_ylim(-zoom * span, zoom * span)
    # The zoom cuts the start of every approach (it begins a whole move away): say only
    # who leaves the panel after entering it, i.e. who overshoots past the zoom.
    _say_clipped(ax, [(label, np.where(_entered(r, j, zoom * span),
                                       (r.theta[:, j] - r.target[j]) * DEG, 0.0))
                      for label, r in runs], -zoom * span, zoom * span, "deg")
    ax.set_title(f"approach to the target, {r0.joint_names[j]} (zoom)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("q - qd [deg] (past 0 = overshoot)")
    ax.grid(alpha=0.3)


def _entered(r: SimulationResult, j: int, half: float) -> np.ndarray:
    """Per sample, whether joint ``j`` has come within ``half`` [deg] of its target yet."""
    inside = np.abs(r.theta[:, j] - r.target[j]) * DEG <= half
    return np.cumsum(inside) > 0


def _say_clipped(ax: Axes, series: Sequence[tuple[str, np.ndarray]], lo: float, hi: float,
                 unit: str) -> None:
    """Write on ``ax`` which series leave the axis range [lo, hi], and their extreme.

    A value drawn at a floor (``lo`` on a log axis, for exact zeros) is not a clip; a
    value beyond either limit that matplotlib would silently cut off is.
    """
    notes = []
    for label, values in series:
        finite = values[np.isfinite(values)]
        if finite.size and (finite.max() > hi or (ax.get_yscale() == "linear"
                                                  and finite.min() < lo)):
            extreme = finite.max() if finite.max() > hi else finite.min()
            notes.append(f"{label}: off the axis (reaches {extreme:.3g} {unit})")
    if notes:
        ax.text(0.98, 0.98, "\n".join(notes), transform=ax.transAxes, fontsize=6.5,
                va="top", ha="right", color="tab:red",
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})


def _finish(fig: Figure, title: str | None) -> Figure:
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def sweep_figures(columns: Mapping[str, Sequence[object]], joints: Sequence[str], *,
                  eps1_deg: float | None = None) -> dict[str, Figure]:
    """A sweep's distribution of ``max |q - q_s*|`` per joint, and its scatter per swept parameter.

    Args:
        columns: The sweep's tidy table (``SweepResult.columns()``): ``draw``,
            the swept parameters, ``joint``, ``max_deviation_deg``, ``error``, ...
        joints: Joints to draw, in this order.
        eps1_deg: The promised accuracy [deg], marked on both figures. The
            distribution of each draw's ``theory_bound_deg`` (what Theorems 1 and 2
            promise for the disturbance it met) is drawn dotted beside the deviation's.

    Returns:
        ``{"sweep_cdf": ..., "sweep_scatter": ...}``.
    """
    joint = np.asarray(columns["joint"], dtype=object)
    dev = np.asarray(columns["max_deviation_deg"], dtype=float)
    ok = np.asarray([not e for e in columns["error"]])
    bound = np.asarray(columns.get("theory_bound_deg", [np.nan] * dev.size), dtype=float)
    params = parameter_columns(columns)
    cdf = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = cdf.add_subplot()
    for name in joints:
        sel = (joint == name) & ok
        x = np.sort(np.maximum(dev[sel], _FLOOR))
        line = ax.step(x, np.arange(1, x.size + 1) / max(x.size, 1), where="post", label=name)[0]
        b = np.sort(np.maximum(bound[sel], _FLOOR))
        if b.size and np.isfinite(b).all():
            ax.step(b, np.arange(1, b.size + 1) / b.size, where="post", linestyle=":",
                    color=line.get_color(), label=f"{name}: Theorems 1-2 bound")
    if eps1_deg is not None:
        ax.axvline(eps1_deg, color="k", linestyle="--", label=f"eps1 = {eps1_deg:g} deg")
    ax.set(xscale="log", xlabel="max |q - q_s*| [deg]", ylabel="fraction of draws",
           title="Deviation from the predicted trajectory over the sweep")
    ax.legend(fontsize="small")
    scatter = Figure(figsize=(4.0 * max(len(params), 1), 3.6), layout="constrained")
    axes = scatter.subplots(1, max(len(params), 1), squeeze=False)[0]
    for a, param in zip(axes, params, strict=False):
        values = np.asarray(columns[param], dtype=float)
        for name in joints:
            sel = (joint == name) & ok
            a.scatter(values[sel], np.maximum(dev[sel], _FLOOR), s=8, label=name)
        if eps1_deg is not None:
            a.axhline(eps1_deg, color="k", linestyle="--")
        a.set(yscale="log", xlabel=param, ylabel="max |q - q_s*| [deg]")
    axes[0].legend(fontsize="small")
    return {"sweep_cdf": cdf, "sweep_scatter": scatter}

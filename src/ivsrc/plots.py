"""Figures of the reproduction (paper Figs. 3-8 and two it lacks), with matplotlib.

Every figure draws the predicted trajectory next to the simulated one and,
where it applies, the band of the prescribed accuracy ``eps1`` around it, so
the claim and the result are in one picture. Angles in degrees, labelled.
Figures are written through a temporary file and a rename. They are built
with matplotlib's object API (``Figure``, no ``pyplot``), so making them
touches no global backend state: a notebook's inline backend is left alone.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from .result import publish

if TYPE_CHECKING:  # pragma: no cover
    from .reproduce import Reproduction

__all__ = ["paper_figures"]

DEG = 180.0 / math.pi
CASE_COLORS = {"case 1": "tab:blue", "case 2": "tab:orange", "case 3": "tab:green",
               "surface 2": "tab:purple", "surface 3": "tab:red"}
CTRL_STYLES = {
    "IVSRC (paper gains)": ("tab:blue", "-"),
    "IVSRC (designed gains)": ("tab:cyan", "-"),
    "conventional SMC": ("tab:red", "--"),
    "integral SMC, X0(0) = 0": ("tab:orange", "--"),
    "PD + gravity": ("tab:gray", ":"),
    "computed torque": ("tab:green", "-."),
}


def _save(fig: Figure, path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110, format="png")
        publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _label(scen: str, scenarios: list[str]) -> str:
    # In the surfaces figures, case 1 is surface 1.
    return "surface 1" if scen == "case 1" and "surface 2" in scenarios else scen


def _errors(rep: Reproduction, ctrl: str, scenarios: list[str], path: Path, title: str,
            eps1: float, extra: tuple[str, str] | None = None) -> Path:
    fig = Figure(figsize=(11, 7))
    axes = fig.subplots(2, 2, sharex=True)
    if extra is not None and extra in rep.results:
        r = rep.results[extra]
        for j in range(2):
            axes[1, j].plot(r.t, (r.q[:, j] - r.q_pred[:, j]) * DEG, color="tab:cyan", lw=1.2,
                            ls="--", label=f"{extra[1]}, {extra[0]}")
    for scen in scenarios:
        r = rep.results[(ctrl, scen)]
        c = CASE_COLORS[scen]
        for j in range(2):
            axes[0, j].plot(r.t, (r.target[j] - r.q[:, j]) * DEG, color=c, lw=1.6,
                            label=_label(scen, scenarios))
            axes[0, j].plot(r.t, (r.target[j] - r.q_pred[:, j]) * DEG, color="k", lw=0.8,
                            ls="--")
            axes[1, j].plot(r.t, (r.q[:, j] - r.q_pred[:, j]) * DEG, color=c, lw=1.2,
                            label=_label(scen, scenarios))
    for j in range(2):
        axes[0, j].plot([], [], color="k", lw=0.8, ls="--", label="predicted e*(t)")
        axes[0, j].set_title(f"link {j + 1}")
        axes[0, j].set_ylabel("position error qd - q [deg]")
        axes[1, j].axhspan(-eps1 * DEG, eps1 * DEG, color="tab:green", alpha=0.12,
                           label=f"prescribed accuracy +-{eps1 * DEG:g} deg")
        axes[1, j].set_ylabel("deviation q - q_s* [deg]")
        axes[1, j].set_xlabel("time [s]")
        axes[0, j].legend(fontsize=8)
        axes[1, j].legend(fontsize=8, loc="upper right")
        axes[0, j].grid(alpha=0.3)
        axes[1, j].grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def _phase(rep: Reproduction, ctrl: str, scenarios: list[str], path: Path, title: str) -> Path:
    fig = Figure(figsize=(11, 4.5))
    axes = fig.subplots(1, 2)
    for scen in scenarios:
        r = rep.results[(ctrl, scen)]
        for j in range(2):
            axes[j].plot((r.target[j] - r.q[:, j]) * DEG, -r.v[:, j] * DEG,
                         color=CASE_COLORS[scen], lw=1.6, label=_label(scen, scenarios))
            axes[j].plot((r.target[j] - r.q_pred[:, j]) * DEG, -r.v_pred[:, j] * DEG,
                         color="k", lw=0.8, ls="--")
    for j in range(2):
        axes[j].plot([], [], color="k", lw=0.8, ls="--", label="predicted")
        axes[j].set_title(f"link {j + 1}")
        axes[j].set_xlabel("position error e [deg]")
        axes[j].set_ylabel("error rate de/dt [deg/s]")
        axes[j].legend(fontsize=8)
        axes[j].grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def _torque(rep: Reproduction, link: int, path: Path) -> Path:
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    for scen in ("case 1", "case 2", "case 3"):
        r = rep.results[("IVSRC (paper gains)", scen)]
        ax.plot(r.t, r.tau[:, link], color=CASE_COLORS[scen], lw=1.4, label=scen)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"torque of link {link + 1} [N m]")
    ax.set_title(f"Fig. {5 + link}: control input of link {link + 1}, IVSRC, cases 1-3")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def _deviation_all(rep: Reproduction, path: Path, eps1: float) -> Path:
    fig = Figure(figsize=(14, 7))
    axes = fig.subplots(2, 3, sharex=True, sharey=True)
    for k, scen in enumerate(("case 1", "case 2", "case 3")):
        for ctrl, (color, ls) in CTRL_STYLES.items():
            r = rep.results.get((ctrl, scen))
            if r is None:
                continue
            for j in range(2):
                dev = np.maximum(np.abs(r.q[:, j] - r.q_pred[:, j]) * DEG, 1e-6)
                axes[j, k].semilogy(r.t, dev, color=color, ls=ls, lw=1.2, label=ctrl)
        for j in range(2):
            axes[j, k].axhline(eps1 * DEG, color="k", lw=0.8, ls=":")
            axes[j, k].set_title(f"{scen}, link {j + 1}")
            axes[j, k].grid(alpha=0.3, which="both")
            axes[1, k].set_xlabel("time [s]")
        axes[0, k].set_ylim(1e-6, 1e3)
    axes[0, 0].set_ylabel("|q - q_s*| [deg]")
    axes[1, 0].set_ylabel("|q - q_s*| [deg]")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"Deviation from the IVSRC predicted trajectory (surface 1); dotted: "
                 f"eps1 = {eps1 * DEG:g} deg")
    fig.tight_layout()
    return _save(fig, path)


def _reaching(rep: Reproduction, path: Path) -> Path:
    fig = Figure(figsize=(15, 4.5))
    axes = fig.subplots(1, 3)
    ctrls = ("IVSRC (paper gains)", "conventional SMC", "integral SMC, X0(0) = 0")
    for ctrl in ctrls:
        r = rep.results[(ctrl, "case 1")]
        color, ls = CTRL_STYLES[ctrl]
        axes[0].semilogy(r.t, np.maximum(np.abs(r.s[:, 1]), 1e-9), color=color, ls=ls,
                         label=ctrl)
    axes[0].set_title("reaching phase: |s(t)| of link 2, case 1")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("|s| [rad/s]")
    axes[0].set_xlim(0, 1.0)
    for j in range(2):
        ax = axes[j + 1]
        r0 = rep.results[("IVSRC (paper gains)", "case 1")]
        ax.plot(r0.t, (r0.q_pred[:, j] - r0.target[j]) * DEG, color="k", lw=0.8, ls="--",
                label="predicted")
        for ctrl, (color, ls) in CTRL_STYLES.items():
            run = rep.results.get((ctrl, "case 1"))
            if run is not None:
                ax.plot(run.t, (run.q[:, j] - run.target[j]) * DEG, color=color, ls=ls, lw=1.2,
                        label=ctrl)
        ax.axhline(0.0, color="k", lw=0.5)
        span = abs(r0.target[j] - r0.q[0, j]) * DEG
        ax.set_ylim(-0.12 * span, 0.12 * span)
        ax.set_title(f"approach to the target, link {j + 1}, case 1 (zoom)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("q - qd [deg] (past 0 = overshoot)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].grid(alpha=0.3, which="both")
    axes[2].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return _save(fig, path)


def paper_figures(rep: Reproduction, folder: Path,
                  progress: Callable[[str], None] | None = None) -> list[Path]:
    """Write every figure of the reproduction into ``folder``; returns their paths."""
    say = progress or (lambda _m: None)
    eps1 = math.radians(0.2)
    cases = ["case 1", "case 2", "case 3"]
    surfaces = ["case 1", "surface 2", "surface 3"]
    ivsrc = "IVSRC (paper gains)"
    jobs = [
        ("fig3_position_errors.png", lambda p: _errors(
            rep, ivsrc, cases, p, "Fig. 3: position errors, IVSRC (surface 1), cases 1-3", eps1,
            extra=("IVSRC (designed gains)", "case 3"))),
        ("fig4_phase.png", lambda p: _phase(
            rep, ivsrc, cases, p, "Fig. 4: phase trajectories, IVSRC, cases 1-3")),
        ("fig5_torque_link1.png", lambda p: _torque(rep, 0, p)),
        ("fig6_torque_link2.png", lambda p: _torque(rep, 1, p)),
        ("fig7_surfaces.png", lambda p: _errors(
            rep, ivsrc, surfaces, p, "Fig. 7: position errors, surfaces 1-3 (double poles -6, "
            "-8, -12), case 1", eps1)),
        ("fig8_surfaces_phase.png", lambda p: _phase(
            rep, ivsrc, surfaces, p, "Fig. 8: phase trajectories, surfaces 1-3, case 1")),
        ("fig_deviation_all.png", lambda p: _deviation_all(rep, p, eps1)),
        ("fig_reaching_overshoot.png", lambda p: _reaching(rep, p)),
    ]
    out = []
    for name, job in jobs:
        say(name)
        out.append(job(folder / name))
    return out

"""The reproduction's figures: the paper's Figs. 3-8 and two it lacks.

This module only chooses which results go into which figure, with the
paper's labels and colours; the drawing is :mod:`ivsrc.viz.plots`, which
reads results only.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from matplotlib.figure import Figure

from .._progress import Progress, silent
from ..constants import PAPER_EPS1
from ..viz import plots
from .reproduce import TRACKERS, Reproduction

__all__ = ["paper_figures", "FIGURES"]

CASES = ("case 1", "case 2", "case 3")
SURFACES = ("case 1", "surface 2", "surface 3")
IVSRC = "IVSRC (paper gains)"
DESIGNED = "IVSRC (designed gains)"
STYLES: dict[str, tuple[str, str]] = {
    "case 1": ("tab:blue", "-"), "surface 1": ("tab:blue", "-"),
    "case 2": ("tab:orange", "-"), "case 3": ("tab:green", "-"),
    "surface 2": ("tab:purple", "-"), "surface 3": ("tab:red", "-"),
    IVSRC: ("tab:blue", "-"),
    DESIGNED: ("tab:cyan", "-"),
    "case 3, IVSRC (designed gains)": ("tab:cyan", "--"),
    "conventional SMC": ("tab:red", "--"),
    "integral SMC, X0(0) = 0": ("tab:orange", "--"),
    "PD + gravity": ("tab:gray", ":"),
    "computed torque": ("tab:green", "-."),
}


def _runs(rep: Reproduction, ctrl: str, scenarios: tuple[str, ...]) -> list[plots.Run]:
    # In the surfaces figures, case 1 is surface 1.
    relabel = {"case 1": "surface 1"} if "surface 2" in scenarios else {}
    return [(relabel.get(s, s), rep.results[(ctrl, s)]) for s in scenarios]


def _fig3(rep: Reproduction) -> Figure:
    extra = [("case 3, " + DESIGNED, rep.results[(DESIGNED, "case 3")])] \
        if (DESIGNED, "case 3") in rep.results else []
    return plots.errors_figure(_runs(rep, IVSRC, CASES), eps1=PAPER_EPS1, styles=STYLES,
                               extra=extra)


def _deviation_all(rep: Reproduction) -> Figure:
    columns = {scen: [(ctrl, r) for (ctrl, s), r in rep.results.items() if s == scen]
               for scen in CASES}
    return plots.deviation_grid_figure(columns, eps1=PAPER_EPS1, styles=STYLES)


def _reaching(rep: Reproduction) -> Figure:
    case1 = [(ctrl, r) for (ctrl, s), r in rep.results.items() if s == "case 1"]
    surface = [(c, r) for c, r in case1
               if c in (IVSRC, "conventional SMC", "integral SMC, X0(0) = 0")]
    return plots.reaching_figure(surface, case1, rep.results[(IVSRC, "case 1")], joint=1,
                                 styles=STYLES)


def _tracking(rep: Reproduction) -> Figure:
    runs = [(ctrl, rep.results[(ctrl, "tracking, case 3")]) for ctrl in TRACKERS
            if (ctrl, "tracking, case 3") in rep.results]
    return plots.errors_figure(runs, eps1=PAPER_EPS1, styles=STYLES)


def _designed_torques(rep: Reproduction) -> Figure:
    runs = [(f"{scen}, {ctrl}", rep.results[(ctrl, scen)]) for ctrl in (IVSRC, DESIGNED)
            for scen in CASES if (ctrl, scen) in rep.results]
    styles = {f"{scen}, {ctrl}": (STYLES[scen][0], "-" if ctrl == IVSRC else "--")
              for ctrl in (IVSRC, DESIGNED) for scen in CASES}
    return plots.torques_figure(runs, styles=styles)


#: File stem -> (caption, what draws it). The captions are the figures' titles; they go
#: into results.md and the docs, not into the images.
FIGURES: dict[str, tuple[str, Callable[[Reproduction], Figure]]] = {
    "fig3_position_errors": (
        "Fig. 3: position errors q - q_d (top, dashed: the predicted q_s* - q_d) and "
        "deviations q - q_s* (bottom, shaded: eps1), IVSRC with surface 1, cases 1-3; "
        "dashed below: case 3 with the designed gains.", _fig3),
    "fig4_phase": (
        "Fig. 4: phase trajectories (error q - q_d against its rate), IVSRC, cases 1-3; "
        "dashed: predicted.",
        lambda rep: plots.phase_figure(_runs(rep, IVSRC, CASES), styles=STYLES)),
    "fig5_torque_link1": (
        "Fig. 5: control input of link 1, IVSRC (paper gains), cases 1-3.",
        lambda rep: plots.torque_figure(_runs(rep, IVSRC, CASES), 0, styles=STYLES)),
    "fig6_torque_link2": (
        "Fig. 6: control input of link 2, IVSRC (paper gains), cases 1-3.",
        lambda rep: plots.torque_figure(_runs(rep, IVSRC, CASES), 1, styles=STYLES)),
    "fig7_surfaces": (
        "Fig. 7: position errors q - q_d and deviations q - q_s*, surfaces 1-3 (double "
        "poles -6, -8, -12), case 1.",
        lambda rep: plots.errors_figure(_runs(rep, IVSRC, SURFACES), eps1=PAPER_EPS1,
                                        styles=STYLES)),
    "fig8_surfaces_phase": (
        "Fig. 8: phase trajectories, surfaces 1-3, case 1; dashed: predicted.",
        lambda rep: plots.phase_figure(_runs(rep, IVSRC, SURFACES), styles=STYLES)),
    "fig_torque_designed": (
        "Beyond the paper: the torques of the designed gains (dashed) against the paper's "
        "(solid), both joints, cases 1-3.", _designed_torques),
    "fig_deviation_all": (
        f"Deviation |q - q_s*| from the IVSRC predicted trajectory (surface 1) of every "
        f"controller, cases 1-3, log scale; dotted: eps1 = {PAPER_EPS1 * plots.DEG:g} deg.",
        _deviation_all),
    "fig_reaching_overshoot": (
        "Reaching phase |s(t)| of link 2 (left), and each joint's approach q - q_d to "
        "the target (zoom; past 0 is overshoot), case 1.", _reaching),
    "fig_tracking": (
        "Tracking (beyond the paper): a quintic to (90, -60) deg in 1 s plus a 0.5 Hz, "
        "20 deg sine, case 3; errors q - q_d and deviations from IVSRC's prediction.",
        _tracking),
}


def paper_figures(rep: Reproduction, folder: Path, progress: Progress | None = None, *,
                  fmt: str = "png", dpi: int = plots.DEFAULT_DPI) -> list[Path]:
    """Write every figure of the reproduction into ``folder``; returns their paths.

    Args:
        rep: The runs.
        folder: Where the files go (``<stem>.<fmt>``).
        progress: Called as ``progress(done, total, label)`` after each figure.
        fmt: File format, one of :data:`ivsrc.viz.plots.FORMATS`.
        dpi: Resolution of raster output [dots per inch].
    """
    say = progress or silent
    out = []
    for k, (stem, (_caption, draw)) in enumerate(FIGURES.items(), 1):
        out.append(plots.save_figure(draw(rep), folder / f"{stem}.{fmt}", dpi=dpi, fmt=fmt))
        say(k, len(FIGURES), f"{stem}.{fmt}")
    return out

"""The reproduction written out: results.json, results.md and the figures, whole files only."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .._progress import Progress
from ..constants import PAPER_DURATION, PAPER_EPS1, PAPER_H, PAPER_Q0, PAPER_ROBOT, PAPER_TARGET
from ..errors import OutputPathError
from ..outputs import check_folder, check_writable, write_text_atomic
from ..viz.plots import DEFAULT_DPI, check_figure_format
from .figures import FIGURES, paper_figures
from .reproduce import Reproduction

__all__ = ["results_markdown", "write_reproduction", "check_reproduction_out"]


def _fmt(values: list[float | None] | None, digits: int = 3) -> str:
    if values is None:
        return "-"
    return ", ".join("never" if v is None else f"{v:.{digits}g}" for v in values)


def results_markdown(rep: Reproduction, fmt: str = "png") -> str:
    """The results table as Markdown (per-joint values "link 1, link 2"), then the figures.

    Two deviations per run: from IVSRC's prediction ``q_s*`` (the promise every
    controller is held to here), and from the controller's own ideal (what it
    promises itself: IVSRC's ``q_s*``, a baseline's nominal closed loop).
    """
    lines = [
        "| controller | scenario | max \\|q - q_s*\\| [deg] | own ideal | max \\|q - own "
        "ideal\\| [deg] | overshoot [deg] | \\|s(0)\\| [rad/s] | 2 % settling [s] | peak "
        "\\|tau\\| [N m] | RMS tau [N m] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rep.table():
        lines.append(
            f"| {row['controller']} | {row['scenario']} | {_fmt(row['max_deviation_deg'])} | "
            f"{row['own_ideal']} | {_fmt(row['max_deviation_own_ideal_deg'])} | "
            f"{_fmt(row['overshoot_deg'])} | {_fmt(row['abs_s0'])} | "
            f"{_fmt(row['settling_time_2pct'])} | {_fmt(row['peak_torque'])} | "
            f"{_fmt(row['rms_torque'])} |")
    if rep.design is None or not rep.design.ok:
        lines.append("")
        lines.append("IVSRC (designed gains): not run (" + (
            "; ".join(rep.design.problems) if rep.design else "design not requested") + ").")
    lines += ["", "## Figures", ""]
    for stem, (caption, _draw) in FIGURES.items():
        lines += [f"![{stem}]({stem}.{fmt})", "", caption, ""]
    return "\n".join(lines)


def check_reproduction_out(out: str | os.PathLike[str], fmt: str = "png",
                           dpi: int = DEFAULT_DPI) -> Path:
    """Refuse, before any run, an ``out`` the reproduction could not fill whole.

    Every file it will write (results.json, results.md, one per figure) must be a
    new path or a regular file: a symlink, a folder or a device at one of those
    names would only be found after the runs, with some files already moved in.

    Raises:
        OutputPathError: ``out`` or one of its files cannot be written.
        ParameterError: ``fmt`` or ``dpi`` is not valid.
    """
    check_figure_format(fmt, dpi)
    folder = check_folder(out, "out")
    for name in ("results.json", "results.md", *(f"{stem}.{fmt}" for stem in FIGURES)):
        if folder.is_dir():
            check_writable(folder / name, "out")
    return folder


def write_reproduction(rep: Reproduction, out: str | os.PathLike[str],
                       progress: Progress | None = None, *, fmt: str = "png",
                       dpi: int = DEFAULT_DPI) -> list[Path]:
    """Write ``results.json``, ``results.md`` and the figures into ``out``.

    Everything is written into a temporary folder beside ``out`` first; only
    when every file is complete are they moved into ``out``, each by a rename.
    A failure or a Ctrl-C before then leaves ``out`` as it was. Returns the
    paths written.

    Args:
        rep: The runs.
        out: The folder (created if missing).
        progress: Called as ``progress(done, total, label)`` after each figure.
        fmt: The figures' file format (png, svg or pdf).
        dpi: The figures' resolution [dots per inch].

    Raises:
        OutputPathError: ``out`` cannot be created or written.
        ParameterError: ``fmt`` or ``dpi`` is not valid.
    """
    folder = check_reproduction_out(out, fmt, dpi)
    parent = folder.parent if str(folder.parent) else Path(".")
    with tempfile.TemporaryDirectory(prefix=f".{folder.name}.", dir=parent) as tmp:
        staged = _write_all(rep, Path(tmp), progress, fmt, dpi)
        try:
            folder.mkdir(exist_ok=True)
        except OSError as exc:
            raise OutputPathError("out", str(out), f"cannot be created: {exc.strerror}") from None
        written = []
        for path in staged:
            target = folder / path.name
            check_writable(target, "out")
            os.replace(path, target)
            written.append(target)
    return written


def _write_all(rep: Reproduction, folder: Path, progress: Progress | None, fmt: str,
               dpi: int) -> list[Path]:
    """Every file of the reproduction, into ``folder``."""
    data = {
        "scenario": {"robot": PAPER_ROBOT, "q0_deg": np.rad2deg(PAPER_Q0).tolist(),
                     "target_deg": np.rad2deg(PAPER_TARGET).tolist(), "h": PAPER_H,
                     "duration": PAPER_DURATION, "eps1_deg": math.degrees(PAPER_EPS1)},
        "baseline_tuning": rep.baseline_tuning,
        "design": rep.design.to_dict() if rep.design else None,
        "runs": rep.table(),
    }
    written = []
    path = folder / "results.json"
    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n", name="out")
    written.append(path)
    path = folder / "results.md"
    write_text_atomic(path, results_markdown(rep, fmt), name="out")
    written.append(path)
    written += paper_figures(rep, folder, progress=progress, fmt=fmt, dpi=dpi)
    return written

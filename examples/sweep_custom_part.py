"""Sweeping a part of your own
===========================

The chirp's amplitude, through the Python API and the CLI.
``custom_scenario.toml`` holds a scenario made of parts defined here, outside
ivsrc (``my_parts.py``, ``custom_plant.py``, ``custom_actuator.py``,
``custom_observer.py``). A sweep's dimension is a field path of the scenario,
``reference.amplitude``: each draw is the scenario with that field replaced
(``dataclasses.replace``), run on any executor (the workers find the modules
through the scenario's paths). ``ivsrc sweep --scenario`` does the same from
the command line. Run: ``python examples/sweep_custom_part.py``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import ivsrc
from ivsrc.analysis.executors import make_executor
from ivsrc.cli import main as cli
from ivsrc.constants import PAPER_EPS1

# This script's folder (sphinx-gallery, which runs it for the docs, sets no __file__ but runs
# it in its folder).
HERE = Path(globals().get("__file__", "sweep_custom_part.py")).resolve().parent
SCENARIO = HERE / "custom_scenario.toml"
#: The chirp's amplitude [rad] over the sweep.
AMPLITUDE = ("reference.amplitude", 0.05, 0.2)


def python_sweep(out: Path | None = None, executor: str = "serial",
                 draws: int = 4) -> ivsrc.SweepResult:
    """The sweep through the Python API, on ``executor`` (serial, process or dask)."""
    # eps1: the accuracy the summary counts against (the command line's default).
    spec = ivsrc.SweepSpec(ivsrc.read_scenario(SCENARIO),
                           (ivsrc.Dimension(*AMPLITUDE),), draws=draws, eps1=PAPER_EPS1)
    pool, close = make_executor(executor, 2)
    try:
        return ivsrc.sweep(spec, out, executor=pool)
    finally:
        close()


def cli_sweep(out: Path, draws: int = 4) -> int:
    """The same sweep through ``ivsrc sweep --scenario``; its exit status."""
    name, low, high = AMPLITUDE
    return cli(["sweep", "--scenario", str(SCENARIO), "--dimension", name, str(low), str(high),
                "--draws", str(draws), "--executor", "serial", "--no-progress", "--out",
                str(out)])


def main() -> None:
    """Both sweeps into a temporary folder; the same table, said."""
    with tempfile.TemporaryDirectory() as tmp:
        python_sweep(Path(tmp) / "api")
        cli_sweep(Path(tmp) / "cli")
        same = (Path(tmp) / "api" / "sweep.csv").read_text() == \
            (Path(tmp) / "cli" / "sweep.csv").read_text()
        print(f"the Python API and the CLI wrote {'the same' if same else 'DIFFERENT'} tables")
        if not same:
            sys.exit(1)


if __name__ == "__main__":
    main()

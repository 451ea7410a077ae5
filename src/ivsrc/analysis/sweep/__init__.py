"""Robustness sweeps: many full simulations of one scenario over a box, resumable, on any executor.

The paper promises the same predicted motion for every plant inside a box.
:func:`~ivsrc.analysis.sweep.engine.sweep` measures that promise: ``draws`` seeded points of the box
(uniform or a Latin hypercube) or a grid, each a full closed-loop simulation
of the scenario with the point's values, give a tidy table (one row per draw
and joint) and a summary (quantiles of the deviation per joint, the worst
draw, how many exceed ``eps1``).

- :mod:`~ivsrc.analysis.sweep.spec`: the scenario plus dimensions, and the points;
- :mod:`~ivsrc.analysis.sweep.draw`: one draw (or a batch of them) in a worker;
- :mod:`~ivsrc.analysis.sweep.engine`: tasks on an executor, the record, resume;
- :mod:`~ivsrc.analysis.sweep.tables`: the tables and the summary.
"""

from __future__ import annotations

from .draw import draw_scenario, run_draw, run_draws, theory_bound
from .engine import BATCH_DRAWS, CHUNK_SHARE, MAX_CHUNK, Task, batchable_spec, sweep, tasks
from .spec import (
    CONTROLLER_DIMENSIONS,
    DEFAULT_DRAWS,
    DIMENSIONS,
    MAX_DRAWS,
    METHODS,
    Dimension,
    SweepSpec,
    apply,
    points,
    replace_path,
)
from .tables import FIGURES, TABLES, SweepResult, check_tables

__all__ = ["Dimension", "SweepSpec", "SweepResult", "sweep", "points", "apply", "replace_path",
           "run_draw", "run_draws", "draw_scenario", "theory_bound", "Task", "tasks",
           "batchable_spec", "DIMENSIONS", "CONTROLLER_DIMENSIONS", "BATCH_DRAWS",
           "CHUNK_SHARE", "MAX_CHUNK", "METHODS", "MAX_DRAWS", "TABLES", "FIGURES",
           "DEFAULT_DRAWS", "check_tables"]

"""Robustness sweeps: many full simulations of one scenario over a box, resumable, on any executor.

The paper promises the same predicted motion for every plant inside a box.
:func:`~ivsrc.analysis.sweep.engine.sweep` measures that promise: ``draws`` seeded points of the box
(uniform or a Latin hypercube) or a grid, each a full closed-loop simulation
of the scenario with the point's values, give a tidy table (one row per draw
and joint) and a summary (quantiles of the deviation per joint, the worst
draw, how many exceed ``eps1``).

- :mod:`~ivsrc.analysis.sweep.spec`: the scenario plus dimensions, and the points;
- :mod:`~ivsrc.analysis.sweep.draw`: one draw (or a batch of them) in a worker, and
  the schema of its record;
- :mod:`~ivsrc.analysis.sweep.engine`: tasks on an executor, the record, resume (which
  trusts only records that check);
- :mod:`~ivsrc.analysis.sweep.tables`: the tables and the summary.
"""

from __future__ import annotations

from .draw import (
    draw_scenario,
    outside_sampled_limit,
    record_ok,
    run_draw,
    run_draws,
    theory_bound,
)
from .engine import (
    BATCH_DRAWS,
    CHUNK_SHARE,
    MAX_CHUNK,
    MAX_LINE_BYTES,
    MAX_WINDOW,
    Task,
    batchable_spec,
    sweep,
    tasks,
)
from .spec import (
    CONTROLLER_DIMENSIONS,
    DEFAULT_DRAWS,
    DIMENSIONS,
    LINK_DOMAIN,
    MAX_DIMENSIONS,
    MAX_DRAWS,
    METHODS,
    Dimension,
    SweepSpec,
    apply,
    points,
    replace_path,
)
from .tables import DRAW_COLUMNS, FIGURES, TABLES, SweepResult, check_tables

__all__ = ["Dimension", "SweepSpec", "SweepResult", "sweep", "points", "apply", "replace_path",
           "run_draw", "run_draws", "draw_scenario", "theory_bound", "outside_sampled_limit",
           "record_ok", "Task", "tasks", "batchable_spec", "DIMENSIONS", "LINK_DOMAIN",
           "CONTROLLER_DIMENSIONS", "BATCH_DRAWS", "CHUNK_SHARE", "MAX_CHUNK", "MAX_LINE_BYTES",
           "MAX_WINDOW", "METHODS", "MAX_DRAWS", "MAX_DIMENSIONS", "TABLES", "FIGURES",
           "DRAW_COLUMNS", "DEFAULT_DRAWS", "check_tables"]

"""The columns of a sweep's tidy table, defined once for the tables and the plots.

A sweep's table (:mod:`ivsrc.analysis.sweep.tables`) has one row per draw and
joint: ``draw``, then one column per swept dimension, then ``joint``, then
:data:`RESULTS`. The plots (:func:`ivsrc.viz.plots.sweep_figures`) read the
swept dimensions as :func:`parameter_columns`, so a new result column is
never mistaken for a swept parameter. Ground floor: this module imports nothing.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["KEYS", "RESULTS", "RECORDED", "parameter_columns"]

#: The columns that name a row (the draw and the joint).
KEYS = ("draw", "joint")
#: Per-joint result columns, after the keys and the parameters. ``theory_bound_deg`` is
#: what Theorems 1 and 2 promise for the disturbance the draw met; ``promise_kept``
#: whether the joint stayed within the sweep's eps1 of the prediction made before the
#: motion (empty without an eps1); ``outside_sampled_limit`` whether the draw's gains
#: are outside the sampled loop's stability limit (``ivsrc simulate``'s warning).
RESULTS = ("max_deviation_deg", "theory_bound_deg", "overshoot_deg", "final_error_deg",
           "peak_torque", "peak_torque_over_limit", "saturated_fraction", "settled",
           "promise_kept", "outside_sampled_limit", "error")
#: The per-joint result columns a draw's record holds (the others the table derives).
RECORDED = ("max_deviation_deg", "theory_bound_deg", "overshoot_deg", "final_error_deg",
            "peak_torque", "peak_torque_over_limit", "saturated_fraction", "settled")


def parameter_columns(columns: Iterable[str]) -> list[str]:
    """The swept dimensions among a table's columns, in the table's order."""
    fixed = {*KEYS, *RESULTS}
    return [c for c in columns if c not in fixed]

"""The order of ``--joints`` as the user gave it, against the model's order.

Pinocchio keeps a model's joints in kinematic-tree order (parent before
child), and the whole library follows it. The command line lets the user
name the joints in any order: per-joint values are read in the given order,
put into model order before the library sees them, and every table and JSON
document is written back in the given order. This module does the two
permutations; it knows the JSON documents' per-joint keys by name, never by
a list's length (a box of two corners on a two-joint arm looks the same).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

#: Keys whose value is one entry per joint (a list, or a dict of such lists by corner).
PER_JOINT_KEYS = frozenset({
    # simulate: metrics and settings
    "joint_names", "units", "max_deviation_deg", "s0", "max_abs_s", "overshoot_deg",
    "peak_torque", "rms_torque", "torque_noise", "final_error_deg", "settle_tolerance_deg",
    "peak_torque_over_limit", "saturated_fraction", "prediction_segments",
    "max_tracking_error_deg", "max_deviation_after_saturation_deg", "q0", "target", "q0_deg",
    "target_deg", "pole", "kx1", "kx2", "delta", "torque_limit",
    "reference_velocity_over_limit", "viscous", "coulomb", "armature", "settle_tolerance",
    "encoder_counts", "noise_q", "noise_v", "torque_noise_moving", "peak_torque_step",
    "max_deviation_from_segments_deg", "reseed_times", "eps1_deg",
    # design: report, corners' deviations, noise gains
    "start_max_deviation_deg", "slope_h", "poles", "per_joint_position",
    "per_joint_velocity", "predicted_torque_noise", "limit", "kind", "limit_cycle",
    "damping_lag",
    # design: the verification's worst draw and its largest deviations
    "worst_deviation_deg", "worst_torque_noise", "largest_deviation_deg",
})
#: Keys whose value is a joint-by-joint matrix (both axes permute).
PER_JOINT_MATRICES = frozenset({"position", "velocity"})
#: Keys whose value is a list of per-joint records, each with a ``name``.
PER_JOINT_RECORDS = frozenset({"joints"})
#: The object holding :data:`PER_JOINT_MATRICES` (elsewhere the names mean limit margins).
MATRIX_HOLDER = "noise_gain"

#: Keys left as they are: a scenario is in the model's order, to be run again as it is.
VERBATIM = frozenset({"scenario"})


class JointOrder:
    """The permutation between the given joint order and the model's.

    Args:
        given: Joint names in the user's order.
        model: The same names in the model's order.
    """

    def __init__(self, given: Sequence[str], model: Sequence[str]) -> None:
        #: ``shown[i]``: the model index of the i-th given joint.
        self.shown = [list(model).index(name) for name in given]
        #: ``inverse[j]``: the given position of the model's j-th joint.
        self.inverse = [self.shown.index(j) for j in range(len(model))]
        self.n = len(model)
        self.model = tuple(model)

    @property
    def identity(self) -> bool:
        """Whether the given order is the model's."""
        return self.shown == list(range(self.n))

    def to_model(self, values: Sequence[Any]) -> list[Any]:
        """Given-order values in model order; another length is left for validation."""
        if len(values) != self.n:
            return list(values)
        return [values[i] for i in self.inverse]

    def to_given(self, values: Sequence[Any]) -> list[Any]:
        """Model-order values in the given order; another length is left as it is."""
        if len(values) != self.n:
            return list(values)
        return [values[j] for j in self.shown]

    def document(self, data: dict[str, Any]) -> dict[str, Any]:
        """A copy of a JSON document with every per-joint entry in the given order.

        Configurations (keys ending in ``_q``) stay Pinocchio configurations; when
        the orders differ, ``model_joint_names`` gives the model's order they follow.
        """
        out: dict[str, Any] = self._walk(data, "")
        if not self.identity:
            out["model_joint_names"] = list(self.model)
        return out

    def rows(self, items: Iterable[Any]) -> list[Any]:
        """Per-joint rows (model order) in the given order."""
        return self.to_given(list(items))

    def _walk(self, data: Any, holder: str) -> Any:
        if isinstance(data, list):
            return [self._walk(x, holder) for x in data]
        if not isinstance(data, dict):
            return data
        out: dict[str, Any] = {}
        for key, value in data.items():
            if key in VERBATIM:
                pass
            elif key in PER_JOINT_MATRICES and holder == MATRIX_HOLDER:
                value = [self.to_given(row) for row in self.to_given(value)]
            elif key in PER_JOINT_RECORDS and isinstance(value, list):
                value = self.to_given([self._walk(x, key) for x in value])
            elif key in PER_JOINT_KEYS and isinstance(value, list):
                value = self.to_given(value)
            elif key in PER_JOINT_KEYS and isinstance(value, dict):
                value = {k: self.to_given(v) if isinstance(v, list) else v
                         for k, v in value.items()}
            else:
                value = self._walk(value, key)
            out[key] = value
        return out

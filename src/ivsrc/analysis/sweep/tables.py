"""A sweep's tables: the tidy table (one row per draw and joint), its summary, the files.

Written at the end of a sweep, each whole: ``sweep.csv`` (every float at full
precision, read back exactly), ``sweep.parquet`` (pyarrow, the optional
``sweep`` extra) and ``summary.json``. The columns are
:mod:`ivsrc.columns`'s: ``draw``, the swept dimensions, ``joint`` and the results,
with :data:`DRAW_COLUMNS` (the draw's, on each of its rows) before ``error``.
"""

from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...columns import RECORDED, RESULTS
from ...errors import ParameterError, require_extra
from ...outputs import write_text_atomic
from .spec import SweepSpec

if TYPE_CHECKING:
    from pandas import DataFrame

__all__ = ["SweepResult", "check_tables", "TABLES", "FIGURES", "DRAW_COLUMNS",
           "FRAME_DTYPES", "table_columns"]

#: The tables written at the end, and the figures of ``ivsrc sweep --plot``.
TABLES = ("sweep.csv", "sweep.parquet", "summary.json")
FIGURES = ("sweep_cdf.png", "sweep_scatter.png")
#: The pandas dtypes of :meth:`SweepResult.to_pandas`'s columns; every other column
#: (the swept dimensions, the per-joint numbers) is ``float64``.
FRAME_DTYPES = {"draw": "int64", "joint": "str", "settled": "boolean",
                "promise_kept": "boolean", "outside_sampled_limit": "boolean",
                "error": "str"}
#: Result columns of the draw rather than of a joint, repeated on each of its rows:
#: ``outside_sampled_limit``, whether its gains are outside the sampled loop's stability
#: limit (what ``ivsrc simulate`` warns on; empty where the check does not model the loop).
DRAW_COLUMNS = ("outside_sampled_limit",)


def table_columns(dimensions: list[str]) -> list[str]:
    """The table's columns: the keys, the swept ``dimensions``, the results, ``error`` last."""
    extra = [c for c in DRAW_COLUMNS if c not in RESULTS]
    return ["draw", *dimensions, "joint", *RESULTS[:-1], *extra, RESULTS[-1]]


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: the tidy table, its summary, and what this call computed.

    Attributes:
        spec: The sweep.
        records: One record per draw, sorted by draw (see
            :func:`~ivsrc.analysis.sweep.draw.run_draw`).
        computed: Draws this call simulated (the others were read back by resume).
        out: The output folder (None when not written).
    """

    spec: SweepSpec
    records: tuple[dict[str, Any], ...]
    computed: tuple[int, ...]
    out: Path | None = None

    @property
    def joint_names(self) -> list[str]:
        """Controlled joints in the model's order (the records' order)."""
        for rec in self.records:
            if not rec["error"]:
                return list(rec["joint_names"])
        return list(self.spec.scenario.robot.load().joint_names)

    def _shown(self) -> list[tuple[int, str]]:
        """(record index, name) of each joint in the table's order: ``spec.joints`` as given."""
        names = self.joint_names
        given = self.spec.scenario.robot.joints
        order = list(given) if given else names
        return [(names.index(name), name) for name in order]

    def columns(self) -> dict[str, list[Any]]:
        """The tidy table, column by column: one row per draw and joint."""
        dims = [d.name for d in self.spec.dimensions]
        cols: dict[str, list[Any]] = {k: [] for k in table_columns(dims)}
        for rec in self.records:
            for j, joint in self._shown():
                cols["draw"].append(rec["draw"])
                for d in dims:
                    cols[d].append(rec["params"][d])
                cols["joint"].append(joint)
                for key in RECORDED[:-1]:
                    cols[key].append(math.nan if rec["error"] else rec[key][j])
                cols["settled"].append(None if rec["error"] else rec["settled"][j])
                cols["promise_kept"].append(self._kept(rec, j))
                for key in DRAW_COLUMNS:
                    cols[key].append(rec[key])
                cols["error"].append(rec["error"])
        return cols

    def to_pandas(self) -> DataFrame:
        """The tidy table as a pandas frame: one row per draw and joint.

        The columns are exactly those of ``sweep.csv`` and ``sweep.parquet``
        (:meth:`columns`, :func:`table_columns`): ``draw``, the swept dimensions,
        ``joint``, the results of :data:`ivsrc.columns.RESULTS` (angles in
        degrees, ``*_deg``; ``peak_torque`` [N m]) with ``outside_sampled_limit``
        before ``error``. Types are :data:`FRAME_DTYPES`: the yes/no columns are
        pandas' nullable ``boolean`` (``<NA>`` where the CSV has an empty cell),
        every number ``float64`` (NaN for an empty cell), ``error`` ``""`` for a
        draw that ran.

        ``DataFrame.attrs`` holds the sweep's settings, a deep copy of
        :meth:`SweepSpec.to_dict() <ivsrc.analysis.sweep.spec.SweepSpec.to_dict>`:
        changing one leaves the other as it was.

        Raises:
            MissingDependencyError: pandas is not installed (``pip install
                "ivsrc[pandas]"``); it is an ``ImportError`` too.
        """
        pd = require_extra("pandas", "pandas", "SweepResult.to_pandas")
        frame = pd.DataFrame({k: pd.Series(v, dtype=FRAME_DTYPES.get(k, "float64"))
                              for k, v in self.columns().items()})
        frame.attrs = copy.deepcopy(self.spec.to_dict())
        return frame

    def _kept(self, rec: dict[str, Any], j: int) -> bool | None:
        """Whether joint ``j`` of a draw stayed within eps1 (None: an error, or no eps1)."""
        if rec["error"] or self.spec.eps1 is None:
            return None
        return bool(rec["max_deviation_deg"][j] <= math.degrees(self.spec.eps1))

    def outside_sampled_limit(self) -> list[int]:
        """The draws whose gains are outside the sampled loop's stability limit, in order."""
        return [r["draw"] for r in self.records if r["outside_sampled_limit"]]

    def promise(self) -> dict[str, Any] | None:
        """Draws that kept eps1 on every joint: their count and share (None without eps1).

        A draw that failed (its row's error) did not keep it.
        """
        if self.spec.eps1 is None:
            return None
        kept = sum(not r["error"] and all(self._kept(r, j) for j, _ in self._shown())
                   for r in self.records)
        total = len(self.records)
        return {"kept": int(kept), "draws": total, "share": kept / total if total else 0.0}

    def summary(self) -> dict[str, Any]:
        """Per joint: quantiles of ``max |q - q_s*|``, the worst draw, and counts.

        Counted: draws over eps1, over their own theory bound
        (:func:`~ivsrc.analysis.sweep.draw.theory_bound`), and not settled; and
        over all joints, the failed draws and those whose gains are outside the
        sampled loop's stability limit.
        """
        good = [r for r in self.records if not r["error"]]
        out: dict[str, Any] = {"draws": len(self.records), "errors": len(self.records)
                               - len(good), "eps1_deg": None if self.spec.eps1 is None
                               else math.degrees(self.spec.eps1),
                               "promise_kept": self.promise(),
                               "outside_sampled_limit": len(self.outside_sampled_limit()),
                               "joints": {}}
        for j, joint in self._shown():
            dev = np.array([r["max_deviation_deg"][j] for r in good])
            if dev.size == 0:
                out["joints"][joint] = None
                continue
            worst = good[int(np.argmax(dev))]
            q = np.quantile(dev, [0.5, 0.9, 0.99])
            out["joints"][joint] = {
                "median_deg": float(q[0]), "p90_deg": float(q[1]), "p99_deg": float(q[2]),
                "max_deg": float(dev.max()), "worst_draw": worst["draw"],
                "worst_params": worst["params"],
                "over_eps1": None if self.spec.eps1 is None
                else int(np.sum(dev > math.degrees(self.spec.eps1))),
                "theory_bound_max_deg": max((r["theory_bound_deg"][j] for r in good
                                             if r["theory_bound_deg"][j] is not None),
                                            default=None),
                "over_theory_bound": int(sum(r["theory_bound_deg"][j] is not None
                                             and r["max_deviation_deg"][j]
                                             > r["theory_bound_deg"][j] for r in good)),
                "not_settled": int(sum(not r["settled"][j] for r in good))}
        return out

    def write(self, out: str | os.PathLike[str]) -> list[Path]:
        """Write ``sweep.csv``, ``sweep.parquet`` and ``summary.json`` into ``out``, each whole."""
        folder = Path(out)
        cols = self.columns()
        paths = [folder / "sweep.csv", folder / "sweep.parquet", folder / "summary.json"]
        write_text_atomic(paths[0], _csv(cols), name="out")
        _write_parquet(paths[1], cols)
        write_text_atomic(paths[2], json.dumps(self.summary(), indent=2, allow_nan=False) + "\n",
                          name="out")
        return paths


def _csv(cols: dict[str, list[Any]]) -> str:
    keys = list(cols)
    lines = [",".join(keys)]
    for row in zip(*cols.values(), strict=True):
        lines.append(",".join(_cell(x) for x in row))
    return "\n".join(lines) + "\n"


def _cell(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return "" if math.isnan(x) else repr(x)  # repr: every bit, read back exactly
    if isinstance(x, str):
        return '"' + x.replace('"', '""') + '"' if ("," in x or '"' in x or "\n" in x) else x
    return str(x)


def _write_parquet(path: Path, cols: dict[str, list[Any]]) -> None:
    import tempfile

    check_tables()
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ...outputs import publish

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    types = {"draw": pa.int64(), "joint": pa.string(), "settled": pa.bool_(),
             "outside_sampled_limit": pa.bool_(),
             "error": pa.string()}
    schema = pa.schema([(k, types.get(k, pa.float64())) for k in cols])
    try:
        pq.write_table(pa.table(cols, schema=schema), tmp)
        publish(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def check_tables() -> None:
    """Fail before any draw if the Parquet writer is missing."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise ParameterError("out", "sweep.parquet", "written with pyarrow installed: pip "
                             "install 'ivsrc[sweep]'") from None

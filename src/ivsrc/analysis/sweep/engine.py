"""The sweep's engine: tasks on an executor, each finished draw recorded at once, resume.

- **Any executor.** Draws are picklable tasks run by a
  :class:`concurrent.futures.Executor` (:mod:`ivsrc.analysis.executors`);
  each draw is deterministic, so the table is bitwise the same whichever
  runs it.
- **Nothing lost.** Each finished draw is appended to ``draws.jsonl`` in the
  output folder as one whole line; a sweep started again with
  ``resume=True`` reads it back and computes only the missing draws.
- **Nothing trusted unchecked.** A line read back is a record only if it is whole,
  UTF-8, at most :data:`MAX_LINE_BYTES`, nested at most
  ``ivsrc._validate.MAX_JSON_DEPTH`` (32) deep, and one the sweep's draws
  write (:func:`~ivsrc.analysis.sweep.draw.record_ok`: its point bit for
  bit, its joints, every value of its type); a draw recorded twice counts as
  neither. Anything else is recomputed, so the table is the one an
  undamaged record gives (a well-formed line edited to other values cannot
  be told from the sweep's own). A ``spec.json`` of other settings, or one that
  cannot be read, is refused.
- **Batches.** Draws that differ only in the controller's gains
  (:data:`~ivsrc.analysis.sweep.spec.CONTROLLER_DIMENSIONS`) share the true
  model and run together, up to :data:`BATCH_DRAWS` per task. Whether a draw
  is batched depends on the spec alone (its true model is shared with another
  draw, and its loop is one a batch steps), never on which draws are missing,
  so a resumed sweep gives the same table.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ... import _validate
from ...control.controller import IVSRCSpec
from ...control.observer import TDEObserverSpec
from ...errors import ExecutorError, ParameterError, PartError
from ...model.parameters import ParameterSet
from ...outputs import check_folder, write_text_atomic
from ...sim.plant import PinocchioPlantSpec
from ...sim.sensor import PerfectSensor
from ..parcel import Parcel
from .draw import record_ok, run_task, ship
from .spec import CONTROLLER_DIMENSIONS, SweepSpec, points
from .tables import SweepResult, check_tables

__all__ = ["sweep", "Task", "tasks", "batchable_spec", "BATCH_DRAWS", "CHUNK_SHARE",
           "MAX_CHUNK", "RECORD", "SPEC", "MAX_LINE_BYTES", "MAX_SPEC_BYTES", "MAX_WINDOW"]

#: Most draws of one batch (one task). Larger batches cost less per draw, smaller
#: ones lose less work to a killed worker and share the work out more evenly.
BATCH_DRAWS = 32
#: Draws with their own true model go to a worker in tasks of ``count // CHUNK_SHARE``
#: draws, 1 to ``MAX_CHUNK``: fewer round trips through the executor (a Dask scheduler
#: shares the machine with its workers), still about CHUNK_SHARE tasks to share out.
CHUNK_SHARE, MAX_CHUNK = 32, 8
#: The record of finished draws, and the spec it belongs to, in the output folder.
RECORD, SPEC = "draws.jsonl", "spec.json"
#: Longest record line read back [bytes]; a draw's line is a few kB (its error's
#: message included); a longer one is damage, skipped without holding it in memory.
MAX_LINE_BYTES = 1 << 20
#: Largest ``spec.json`` read back [bytes] (a scenario with a long tabulated reference
#: is a few MB).
MAX_SPEC_BYTES = 64 << 20
#: Most tasks in flight at once (``window``): each holds its draws' arrays in a worker.
MAX_WINDOW = 4096


def _refuse(folder: Path, why: str) -> ParameterError:
    return ParameterError("resume", str(folder), f"a folder a sweep wrote ({why})")


def _shallow(text: str) -> bool:
    """Whether ``text`` nests at most MAX_JSON_DEPTH deep, so json.loads cannot recurse out.

    Its nesting is at most the brackets it opens, counted fast (in C); only a text
    with more is scanned (:func:`~ivsrc._validate.json_depth_ok`).
    """
    return (text.count("[") + text.count("{") <= _validate.MAX_JSON_DEPTH
            or _validate.json_depth_ok(text))


def _check_stored_spec(folder: Path, spec: SweepSpec) -> None:
    """The folder's ``spec.json`` is ``spec``'s, or the resume is refused naming ``resume``."""
    stored = folder / SPEC
    if not stored.is_file():
        raise _refuse(folder, f"no {SPEC}")
    try:
        with open(stored, "rb") as fh:
            data = fh.read(MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise _refuse(folder, f"its {SPEC} cannot be read: {exc.strerror}") from None
    if len(data) > MAX_SPEC_BYTES:
        raise _refuse(folder, f"its {SPEC} is over {MAX_SPEC_BYTES >> 20} MiB")
    mine = spec.to_json()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise _refuse(folder, f"its {SPEC} is not JSON (not UTF-8)") from None
    if text.strip() == mine:  # the text we wrote
        return
    # Another text is parsed (its nesting bounded first: json.loads recurses) and compared.
    if not _shallow(text):
        raise _refuse(folder, f"its {SPEC} is not JSON (nested over "
                      f"{_validate.MAX_JSON_DEPTH} deep)")
    try:
        theirs = json.loads(text)
    except ValueError:
        raise _refuse(folder, f"its {SPEC} is not JSON") from None
    if theirs != json.loads(mine):
        raise ParameterError("resume", str(folder), "a sweep of the same settings (its "
                             f"{SPEC} differs: start a new --out instead)")


def _lines(path: Path) -> Iterator[bytes | None]:
    """The record's lines, each whole; None for one over MAX_LINE_BYTES or cut at the end.

    A long line is read past in pieces of MAX_LINE_BYTES, never held whole.
    """
    with open(path, "rb") as fh:
        while line := fh.readline(MAX_LINE_BYTES + 1):
            if line.endswith(b"\n"):
                yield line
                continue
            yield None
            while line and not line.endswith(b"\n"):
                line = fh.readline(MAX_LINE_BYTES)


def _read_record(folder: Path, spec: SweepSpec, pts: np.ndarray) -> dict[int, dict[str, Any]]:
    """The draws already finished in ``folder`` that it can trust, after checking its spec.

    A draw recorded twice is trusted in neither copy (the engine writes each once).
    """
    _check_stored_spec(folder, spec)
    record = folder / RECORD
    if not record.is_file():
        return {}
    joints = list(spec.scenario.robot.load().joint_names)
    done: dict[int, dict[str, Any]] = {}
    twice: set[int] = set()
    try:
        for line in _lines(record):
            rec = _parse_record(line, spec, pts, joints)
            if rec is not None:
                if rec["draw"] in done:
                    twice.add(rec["draw"])
                done[rec["draw"]] = rec
    except OSError as exc:
        raise _refuse(folder, f"its {RECORD} cannot be read: {exc.strerror}") from None
    for i in twice:
        del done[i]
    return done


def _parse_record(line: bytes | None, spec: SweepSpec, pts: np.ndarray, joints: list[str]
                  ) -> dict[str, Any] | None:
    """A whole, well-formed record of this sweep, or None (recomputed: a cut or damaged line)."""
    if line is None:
        return None
    try:
        text = line.decode("utf-8")
    except UnicodeDecodeError:
        return None
    if not _shallow(text):
        return None
    try:
        rec = json.loads(text)
    except ValueError:
        return None
    return rec if record_ok(rec, spec, pts, joints) else None


def _start_record(folder: Path, spec: SweepSpec, resume: bool, pts: np.ndarray
                  ) -> dict[int, dict[str, Any]]:
    check_folder(folder, "out")
    if resume:
        done = _read_record(folder, spec, pts)
        # Rewrite whole lines only, so appends start on a fresh line.
        write_text_atomic(folder / RECORD, "".join(json.dumps(r) + "\n"
                                                   for r in done.values()), name="out")
        return done
    if folder.exists() and any(folder.iterdir()):
        raise ParameterError("out", str(folder), "a new or empty folder (or --resume to "
                             "continue the sweep in it)")
    folder.mkdir(parents=True, exist_ok=True)
    write_text_atomic(folder / SPEC, spec.to_json() + "\n", name="out")
    return {}


def _append(folder: Path, record: dict[str, Any]) -> None:
    """Append one whole line and make it durable before the next."""
    line = (json.dumps(record) + "\n").encode()
    fd = os.open(folder / RECORD, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)


class Task(NamedTuple):
    """Draws run by one call in a worker: one draw alone, or a batch."""

    draws: tuple[int, ...]
    batched: bool


def tasks(spec: SweepSpec, pts: np.ndarray, todo: Sequence[int]) -> list[Task]:
    """The draws of ``todo`` as tasks: batches of draws sharing a true model, or chunks of others.

    A draw is batched when the spec sweeps no sensor noise and another of its
    draws (missing or not) has the same values in every dimension but the
    gains: the grouping follows from the spec, not from what is left to do.
    Batched tasks hold at most :data:`BATCH_DRAWS` draws; a one-draw task of a
    batched draw is still a batch (the same arithmetic). The other draws run
    one by one, a chunk of them per task (:data:`CHUNK_SHARE`).
    """
    names = [d.name for d in spec.dimensions]
    shared = [j for j, name in enumerate(names)
              if name not in CONTROLLER_DIMENSIONS and not name.startswith("controller.")]
    keys = [tuple(row) for row in pts[:, shared].tolist()]
    counts: dict[tuple[float, ...], int] = {}
    for key in keys:
        counts[key] = counts.get(key, 0) + 1
    batched = batchable_spec(spec)
    out: list[Task] = []
    groups: dict[tuple[float, ...], list[int]] = {}
    alone = []
    for i in todo:
        if batched and counts[keys[i]] > 1:
            groups.setdefault(keys[i], []).append(i)
        else:
            alone.append(i)
    chunk = max(1, min(MAX_CHUNK, spec.count // CHUNK_SHARE))
    out += [Task(tuple(alone[k:k + chunk]), False) for k in range(0, len(alone), chunk)]
    for members in groups.values():
        out += [Task(tuple(members[k:k + BATCH_DRAWS]), True)
                for k in range(0, len(members), BATCH_DRAWS)]
    return sorted(out, key=lambda task: task.draws[0])


def batchable_spec(spec: SweepSpec) -> bool:
    """Whether the spec's draws that share a true model run as batches.

    The batch steps IVSRC with the paper's observer on Pinocchio's plant, the
    exact state and one parameter set; the sweep's noise is no dimension.
    """
    sc = spec.scenario
    return (type(sc.controller) is IVSRCSpec and sc.observer == TDEObserverSpec()
            and type(sc.plant) is PinocchioPlantSpec and sc.sensor == PerfectSensor()
            and isinstance(sc.truth, ParameterSet) and sc.substeps == 1
            and all(d.name != "noise_q" and (d.name in CONTROLLER_DIMENSIONS
                                             or not d.name.startswith("controller."))
                    for d in spec.dimensions))


def _submit(pool: Executor, shipment: Parcel, task: Task, pts: np.ndarray, done: int,
            total: int) -> Future[Any]:
    try:
        return pool.submit(run_task, shipment, task.batched, list(task.draws),
                           [pts[i].tolist() for i in task.draws])
    except Exception as exc:  # a broken pool refuses new work
        raise _executor_failed(exc, done, total) from None


def _executor_failed(exc: Exception, done: int, total: int) -> ExecutorError:
    return ExecutorError(f"the sweep's executor failed ({type(exc).__name__}: {exc}) after "
                         f"{done} of {total} draws, which are recorded; resume the sweep "
                         "(--resume) to compute only the missing ones")


def _records_of(fut: Future[Any], done: int, total: int) -> list[dict[str, Any]]:
    """A finished task's records; a failure here is the executor's (the draws catch their own)."""
    try:
        rec: dict[str, Any] | list[dict[str, Any]] = fut.result()
    except Exception as exc:
        raise _executor_failed(exc, done, total) from None
    return rec if isinstance(rec, list) else [rec]


def _run(pool: Executor, shipment: Parcel, todo: list[Task], pts: np.ndarray,
         done: dict[int, dict[str, Any]], folder: Path | None,
         progress: Callable[[int, int, str], None] | None, window: int) -> list[int]:
    """Run the tasks, ``window`` at a time, each record into ``done`` and the record file.

    Returns:
        The draws computed, in the order they finished.
    """
    total = len(pts)
    computed: list[int] = []
    pending: set[Future[Any]] = set()
    it = iter(todo)
    try:
        while True:
            while len(pending) < window and (task := next(it, None)) is not None:
                pending.add(_submit(pool, shipment, task, pts, len(done), total))
            if not pending:
                break
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                for rec in _records_of(fut, len(done), total):
                    done[rec["draw"]] = rec
                    computed.append(rec["draw"])
                    if folder is not None:
                        _append(folder, rec)
                    if progress is not None:
                        progress(len(done), total, "draws")
    finally:
        for fut in pending:
            fut.cancel()
    return computed


def _check_call(spec: SweepSpec, executor: Executor | None, resume: bool,
                progress: Callable[[int, int, str], None] | None, window: int) -> int:
    """:func:`sweep`'s arguments, refused by name before any folder is made; the window."""
    _validate.instance("spec", spec, SweepSpec, "an ivsrc SweepSpec")
    if executor is not None:
        _validate.instance("executor", executor, Executor, "a concurrent.futures.Executor")
    if not isinstance(resume, bool):
        raise ParameterError("resume", resume, "True or False")
    if progress is not None and not callable(progress):
        raise PartError("progress", progress, "a function progress(done, total, label)")
    return _validate.integer("window", window, low=1, high=MAX_WINDOW)


def sweep(spec: SweepSpec, out: str | os.PathLike[str] | None = None, *,
          executor: Executor | None = None, resume: bool = False,
          progress: Callable[[int, int, str], None] | None = None,
          window: int = 64) -> SweepResult:
    """Run every draw of ``spec`` (on ``executor``), recording each as it finishes.

    Args:
        spec: The sweep.
        out: Output folder: the record, then the tables (None: in memory only).
        executor: Runs the draws (default: in this process).
        resume: Continue the sweep recorded in ``out``: only missing draws run.
        progress: Called as ``progress(done, total, label)`` after each draw.
        window: Most tasks in flight at once, 1 to :data:`MAX_WINDOW` (a task is one
            draw or one batch; bounds memory and lost work).

    Returns:
        The :class:`~ivsrc.analysis.sweep.tables.SweepResult` (tables written into
        ``out`` when given).

    Raises:
        ParameterError: a bad argument (before any folder is made), or ``resume`` into a
            folder whose ``spec.json`` is another sweep's or cannot be read.
        PartError: a part that does not pickle.
        ExecutorError: the executor failed; the finished draws are recorded.
    """
    from ..executors import SerialExecutor

    window = _check_call(spec, executor, resume, progress, window)
    folder = None if out is None else Path(out)
    pts = points(spec)
    shipment = ship(spec)  # a part that does not pickle fails before the folder is made
    if folder is not None:
        check_tables()
    done = {} if folder is None else _start_record(folder, spec, resume, pts)
    todo = tasks(spec, pts, [i for i in range(spec.count) if i not in done])
    pool = executor or SerialExecutor()
    if isinstance(pool, SerialExecutor):
        # It runs a task at submission: a window of one records each draw as it ends,
        # so a Ctrl-C loses only the draw that was running.
        window = 1
    computed = _run(pool, shipment, todo, pts, done, folder, progress, window)
    result = SweepResult(spec, tuple(done[i] for i in sorted(done)), tuple(sorted(computed)),
                         folder)
    if folder is not None:
        result.write(folder)
    return result

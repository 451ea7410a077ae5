"""``ivsrc.analysis.sweep``: points, executors, resume, errors as rows, tables, the CLI."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import interruptible
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc.analysis.executors import make_executor
from ivsrc.analysis.preflight import sampled_loop_report
from ivsrc.analysis.sweep import (
    BATCH_DRAWS,
    MAX_CHUNK,
    MAX_DIMENSIONS,
    MAX_DRAWS,
    MAX_WINDOW,
    Dimension,
    SweepSpec,
    draw_scenario,
    points,
    record_ok,
    run_draw,
    run_draws,
    sweep,
    tasks,
)
from ivsrc.analysis.sweep.draw import COMMON, PER_JOINT
from ivsrc.analysis.sweep.engine import MAX_SPEC_BYTES
from ivsrc.cli import main
from ivsrc.columns import RECORDED
from ivsrc.constants import PAPER_H, PAPER_TARGET
from ivsrc.errors import ParameterError, PartError, RobotError, ShapeError

BOX = (Dimension("mass_error", -0.1, 0.1), Dimension("payload", 0.0, 1.0))
ROOT = Path(__file__).resolve().parents[1]


#: What ``spec(...)`` passes to the SweepSpec itself, and to its scenario's controller.
SWEEP_FIELDS = ("dimensions", "draws", "method", "grid", "seed", "eps1", "payload_frame")
CONTROLLER_FIELDS = ("poles", "kx1", "kx2", "delta")


def spec(**kw) -> SweepSpec:
    """A small two_link sweep of case 3's box: short runs, so the suite stays fast.

    Keywords are the sweep's, its controller's, or its scenario's (``robot`` a name).
    """
    sweep_args: dict = dict(dimensions=BOX, draws=6, eps1=math.radians(0.2))
    controller: dict = {}
    scenario: dict = dict(theta0=(0.0, 0.0), duration=0.4, h=PAPER_H,
                          reference=ivsrc.ConstantReference(np.array(PAPER_TARGET)))
    for key, value in kw.items():
        target = (sweep_args if key in SWEEP_FIELDS else controller if key in CONTROLLER_FIELDS
                  else scenario)
        target[key] = ivsrc.RobotSpec(value) if key == "robot" else value
    scenario["controller"] = ivsrc.IVSRCSpec(**controller)
    return SweepSpec(scenario=ivsrc.Scenario(**scenario), **sweep_args)


@pytest.mark.parametrize("method", ["uniform", "lhs"])
def test_points_are_reproducible_and_in_the_box(method):
    """The same seed gives the same points, another seed others; all inside the box."""
    a, b = points(spec(method=method, draws=50)), points(spec(method=method, draws=50))
    c = points(spec(method=method, draws=50, seed=1))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.all((a >= [-0.1, 0.0]) & (a <= [0.1, 1.0]))


def test_latin_hypercube_fills_every_stratum():
    """A Latin hypercube of N draws has exactly one point in each of the N bins per parameter."""
    pts = points(spec(method="lhs", draws=40))
    for k, d in enumerate(BOX):
        bins = np.floor((pts[:, k] - d.low) / (d.high - d.low) * 40).astype(int)
        assert sorted(bins.tolist()) == list(range(40))


def test_grid_has_every_combination():
    """A grid of 3 points per parameter: 9 points, the box's corners among them."""
    pts = points(spec(method="grid", grid=3))
    assert pts.shape == (9, 2)
    assert {(-0.1, 0.0), (0.1, 1.0), (-0.1, 1.0), (0.1, 0.0)} <= set(map(tuple, pts.tolist()))


@pytest.mark.slow
def test_tables_are_bitwise_identical_on_every_executor(tmp_path):
    """Serial, a 2-process pool and a real Dask LocalCluster of 2 workers: the same CSV."""
    texts = {}
    for kind in ("serial", "process", "dask"):
        executor, close = make_executor(kind, 2)
        try:
            sweep(spec(), tmp_path / kind, executor=executor)
        finally:
            close()
        texts[kind] = (tmp_path / kind / "sweep.csv").read_text()
    assert texts["serial"] == texts["process"] == texts["dask"]
    assert texts["serial"].count("\n") == 1 + 6 * 2


#: A grid of 3 masses x 3 gains: three batches of three draws, one per true model.
GAINS = (Dimension("mass_error", -0.1, 0.1), Dimension("kx1", 10.0, 40.0))


def test_draws_that_differ_only_in_gains_are_batched_by_true_model():
    """Tasks group draws by true model, at most BATCH_DRAWS each, whatever is left to do.

    A mass draw is alone; sensor noise swept means no batches.
    """
    grid = spec(dimensions=GAINS, method="grid", grid=3)
    pts = points(grid)
    groups = tasks(grid, pts, range(9))
    assert [t.draws for t in groups] == [(0, 1, 2), (3, 4, 5), (6, 7, 8)]
    assert all(t.batched for t in groups)
    assert {len({pts[i][0] for i in t.draws}) for t in groups} == {1}
    assert [t.draws for t in tasks(grid, pts, [1, 5, 7, 8])] == [(1,), (5,), (7, 8)]
    assert all(t.batched for t in tasks(grid, pts, [1, 5, 7, 8]))
    assert not any(t.batched for t in tasks(spec(), points(spec()), range(6)))
    noisy = spec(dimensions=(*GAINS, Dimension("noise_q", 0.0, 1e-4)), method="grid", grid=2)
    assert not any(t.batched for t in tasks(noisy, points(noisy), range(8)))
    gains_only = spec(dimensions=(Dimension("kx1", 10.0, 40.0),), draws=BATCH_DRAWS + 3)
    assert [len(t.draws) for t in tasks(gains_only, points(gains_only),
                                        range(BATCH_DRAWS + 3))] == [BATCH_DRAWS, 3]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["lhs", "grid"]), st.integers(1, 300), st.integers(1, 4),
       st.sets(st.integers(0, 299)))
def test_tasks_share_out_exactly_the_draws_left_to_do(method, draws, grid, removed):
    """Whatever is left to do, the tasks hold each of those draws once and no other.

    A batch's draws share their true model; no task is larger than its limit.
    """
    box = spec(dimensions=GAINS, method=method, draws=draws, grid=grid)
    pts = points(box)
    todo = [i for i in range(box.count) if i not in removed]
    out = tasks(box, pts, todo)
    assert sorted(i for t in out for i in t.draws) == todo
    for t in out:
        assert len(t.draws) <= (BATCH_DRAWS if t.batched else MAX_CHUNK)
        if t.batched:
            assert len({pts[i][0] for i in t.draws}) == 1


def test_batched_draws_equal_the_same_draws_run_alone():
    """run_draws (one batch) gives run_draw's records to 1e-9 in every column, flags equal."""
    grid = spec(dimensions=GAINS, method="grid", grid=3)
    pts = points(grid)
    batch = run_draws(grid, [3, 4, 5], [pts[i].tolist() for i in (3, 4, 5)])
    for rec, i in zip(batch, (3, 4, 5), strict=True):
        alone = run_draw(grid, i, pts[i].tolist())
        assert rec["draw"] == i and rec["params"] == alone["params"] and rec["error"] == ""
        for key in ("max_deviation_deg", "final_error_deg", "peak_torque"):
            np.testing.assert_allclose(rec[key], alone[key], rtol=0, atol=1e-9)
        assert rec["settled"] == alone["settled"]
        assert rec["outside_sampled_limit"] is alone["outside_sampled_limit"] is False


@pytest.mark.slow
def test_batched_tables_are_bitwise_identical_on_every_executor(tmp_path):
    """Batched tasks on serial, a 2-process pool and a real Dask LocalCluster: the same CSV."""
    grid = spec(dimensions=GAINS, method="grid", grid=3)
    texts = {}
    for kind in ("serial", "process", "dask"):
        executor, close = make_executor(kind, 2)
        try:
            sweep(grid, tmp_path / kind, executor=executor)
        finally:
            close()
        texts[kind] = (tmp_path / kind / "sweep.csv").read_text()
    assert texts["serial"] == texts["process"] == texts["dask"]
    assert texts["serial"].count("\n") == 1 + 9 * 2


def test_a_resumed_batched_sweep_gives_the_uninterrupted_table(tmp_path):
    """Stopped inside a batch, then resumed: the CSV is byte for byte the uninterrupted one."""
    grid = spec(dimensions=GAINS, method="grid", grid=3)

    def stop_after_four(done, total, label):
        if done == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(grid, tmp_path / "cut", progress=stop_after_four)
    lines = (tmp_path / "cut" / "draws.jsonl").read_text().splitlines()
    kept = {json.loads(line)["draw"] for line in lines}
    resumed = sweep(grid, tmp_path / "cut", resume=True)
    assert len(kept) == 4 and set(resumed.computed) == set(range(9)) - kept
    assert any(0 < len(set(t.draws) - kept) < 3 for t in tasks(grid, points(grid), range(9)))
    sweep(grid, tmp_path / "whole")
    assert ((tmp_path / "cut" / "sweep.csv").read_text()
            == (tmp_path / "whole" / "sweep.csv").read_text())


def test_cli_gain_sweep_runs_its_draws_as_batches(tmp_path, capsys):
    """ivsrc sweep --kx1-range: each draw's kx1 is its own (in the table), exit 0."""
    out = tmp_path / "g"
    code = main(["sweep", "--kx1-range", "10", "40", "--draws", "3", "--duration", "0.4",
                 "--executor", "serial", "--out", str(out), "--no-progress"])
    capsys.readouterr()
    rows = (out / "sweep.csv").read_text().splitlines()
    assert code == 0 and rows[0].split(",")[1] == "kx1"
    kx1 = sorted({float(r.split(",")[1]) for r in rows[1:]})
    assert len(kx1) == 3 and 10.0 <= kx1[0] < kx1[-1] <= 40.0


def test_parquet_holds_the_csv_table(tmp_path):
    """sweep.parquet has the CSV's columns and values, bit for bit."""
    result = sweep(spec(), tmp_path / "out")
    table = pq.read_table(tmp_path / "out" / "sweep.parquet").to_pydict()
    cols = result.columns()
    assert list(table) == list(cols)
    assert table["max_deviation_deg"] == cols["max_deviation_deg"]
    header = (tmp_path / "out" / "sweep.csv").read_text().splitlines()[0]
    assert header.split(",") == list(cols)


class _Stop(Exception):
    pass


def test_an_interrupted_sweep_resumes_with_only_the_missing_draws(tmp_path):
    """Stopped after 3 of 6 draws: resume computes the other 3 only; the table is the full one."""
    def stop_after_three(done, total, label):
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(spec(), tmp_path / "cut", progress=stop_after_three)
    lines = (tmp_path / "cut" / "draws.jsonl").read_text().splitlines()
    assert len(lines) == 3 and not (tmp_path / "cut" / "sweep.csv").exists()
    kept = {json.loads(line)["draw"] for line in lines}
    resumed = sweep(spec(), tmp_path / "cut", resume=True)
    assert set(resumed.computed) == set(range(6)) - kept and len(resumed.computed) == 3
    sweep(spec(), tmp_path / "whole")
    assert ((tmp_path / "cut" / "sweep.csv").read_text()
            == (tmp_path / "whole" / "sweep.csv").read_text())


def test_a_line_cut_by_a_kill_is_recomputed(tmp_path):
    """A record whose last line was cut mid-write: that draw is computed again, nothing else."""
    sweep(spec(), tmp_path / "out")
    record = tmp_path / "out" / "draws.jsonl"
    text = record.read_text()
    cut = text.rindex("\n", 0, len(text) - 1) + 1
    last = json.loads(text[cut:])["draw"]
    record.write_text(text[: cut + 40])  # the last line, cut in the middle
    assert sweep(spec(), tmp_path / "out", resume=True).computed == (last,)


@pytest.mark.slow
def test_a_killed_worker_stops_the_sweep_and_resume_finishes_it(tmp_path):
    """SIGKILL to a pool worker mid-sweep: an ExecutorError; the recorded draws are kept."""
    from ivsrc.errors import ExecutorError

    executor, close = make_executor("process", 2)
    killed = []

    def kill_one(done, total, label):
        if not killed:
            pid = next(iter(executor._processes))  # a real worker of the pool
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    try:
        with pytest.raises(ExecutorError, match="resume the sweep"):
            sweep(spec(draws=12), tmp_path / "out", executor=executor, progress=kill_one,
                  window=2)
    finally:
        close()
    kept = len((tmp_path / "out" / "draws.jsonl").read_text().splitlines())
    assert 1 <= kept < 12
    resumed = sweep(spec(draws=12), tmp_path / "out", resume=True)
    assert len(resumed.computed) == 12 - kept and len(resumed.records) == 12


def test_a_draw_that_raises_is_a_row_with_its_error(tmp_path):
    """A sample time at which the loop diverges: that draw's rows carry the error, the rest run."""
    s = spec(dimensions=(Dimension("h", PAPER_H, 0.05),), method="grid", grid=2,
             kx1=(2000.0,))
    result = sweep(s, tmp_path / "out")
    errors = result.columns()["error"]
    assert errors[:2] == ["", ""] and all("diverged" in e for e in errors[2:])
    assert math.isnan(result.columns()["max_deviation_deg"][2])
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["errors"] == 1


def test_resume_refuses_another_sweep(tmp_path):
    """--resume into a folder of different settings is refused, naming the parameter."""
    from ivsrc.errors import ParameterError

    sweep(spec(), tmp_path / "out")
    with pytest.raises(ParameterError, match="resume must be a sweep of the same settings"):
        sweep(spec(seed=3), tmp_path / "out", resume=True)
    with pytest.raises(ParameterError, match="out must be a new or empty folder"):
        sweep(spec(), tmp_path / "out")


def test_summary_counts_against_eps1(tmp_path):
    """The summary's over-eps1 count is the number of draws whose deviation exceeds it."""
    result = sweep(spec(duration=1.0), tmp_path / "out")
    cols = result.columns()
    dev = np.array(cols["max_deviation_deg"])[1::2]  # joint2
    assert result.summary()["joints"]["joint2"]["over_eps1"] == int(np.sum(dev > 0.2))
    assert result.summary()["joints"]["joint2"]["max_deg"] == dev.max()


def test_promise_kept_is_every_joint_within_eps1_draw_by_draw(tmp_path):
    """promise_kept per row: the joint within eps1; the summary's share: draws kept on all."""
    result = sweep(spec(duration=1.0), tmp_path / "out")
    cols = result.columns()
    dev, kept = np.array(cols["max_deviation_deg"]), np.array(cols["promise_kept"])
    np.testing.assert_array_equal(kept, dev <= 0.2)
    by_draw = kept.reshape(-1, 2).all(axis=1)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())["promise_kept"]
    assert summary["kept"] == int(by_draw.sum()) and summary["draws"] == 6
    assert 0 < summary["kept"] < 6  # case 3's box: some draws keep 0.2 deg, some do not
    assert summary["share"] == pytest.approx(by_draw.mean())
    assert sweep(spec(duration=1.0, eps1=None)).summary()["promise_kept"] is None


def test_cli_sweep_writes_tables_and_plots(tmp_path, capsys):
    """ivsrc sweep: exit 0, a summary row per joint, the tables and both figures."""
    out = tmp_path / "s"
    code = main(["sweep", "--mass-uncertainty", "0.1", "--payload", "0", "1", "--draws", "4",
                 "--duration", "0.4", "--executor", "serial", "--out", str(out), "--plot",
                 "--no-progress"])
    text = capsys.readouterr().out
    assert code == 0 and re.search(r"^joint2\s+[\d.e-]+", text, re.M)
    for name in ("sweep.csv", "sweep.parquet", "summary.json", "sweep_cdf.png",
                 "sweep_scatter.png"):
        assert (out / name).stat().st_size > 0


#: The smallest sweep: every link's mass within +-10 %.
MU_BOX = ["--mass-uncertainty", "0.1"]

BAD = [
    (["--mass-uncertainty", "0.2", "0.1"], "--mass-uncertainty must be LOW HIGH with LOW <= HIGH"),
    (["--mass-uncertainty", "0", "11"], "--mass-uncertainty must be <= 10"),
    (["--payload", "-1", "1"], "--payload must be >= 0"),
    (["--h-range", "0", "0.01"], "--h-range must be > 0"),
    (["--kx1-range", "-1", "40"], "--kx1-range must be >= 0"),
    (["--delta-range", "0.1"], "--delta-range must be LOW HIGH: one value v sweeps [0, v]"),
    (["--kx1-range", "10", "30", "--kx1", "99"], "--kx1 must be left out with --kx1-range"),
    (["--mass-uncertainty", "0.1", "--payload", "0", "1", "--viscous", "0", "1", "--coulomb", "0",
      "1", "--grid", "40"], "--grid must be at most 1000000"),
    (["--delta-range", "0.1", "0.01"], "--delta-range must be LOW HIGH with LOW <= HIGH"),
    (["--link-mass-error", "link1", "0", "x"], "--link-mass-error must be a number"),
    (["--mass-uncertainty", "0.1", "--draws", "0"], "--draws must be an integer >= 1"),
    (["--mass-uncertainty", "0.1", "--grid", "0"], "--grid must be an integer >= 1"),
    (["--mass-uncertainty", "0.1", "--workers", "0", "--executor", "process"],
     "--workers must be an integer from 1 to 1024"),
    (["--draws", "3"], "--mass-uncertainty must be given, or another swept parameter"),
    (["--mass-uncertainty", "1.5"], "--mass-uncertainty must be in [0, 1) as one value"),
    (["--link-mass-error", "link1", "0", "0.1", "--link-mass-error", "link1", "0", "0.2"],
     "--link-mass-error must be a link named once"),
    (["--link-mass-error", "nolink", "0", "0.1"], "--link-mass-error must be a link or joint"),
    (["--h-range", "0.001", "0.9", "--duration", "0.5"], "--h-range must be < --duration"),
    ([*MU_BOX, "--target-deg", "1000", "0"], "--target-deg must be inside joint"),
    (["--mass-uncertainty", "0.1", "--grid", "2", "--draws", "5"],
     "--draws must be left out with --grid"),
    ([*MU_BOX, "--workers", "2"], "--workers must be given with --executor process"),
    (["--mass-uncertainty", "0.1", "--dask", "local"], "--dask must be given with --executor dask"),
    (["--mass-uncertainty", "0.1", "--joints", "nope"], "--joints must name 1-DOF joints"),
    (["--mass-uncertainty", "0.1", "--resume"], "--resume must be a folder a sweep wrote"),
    ([*MU_BOX, "--epsilon1-deg", "nan"], "--epsilon1-deg must be finite"),
    ([*MU_BOX, "--draws", str(MAX_DRAWS + 1)], "--draws must be at most 1000000 simulations"),
    (["--payload", "0", "1", "--payload-frame", "nope"], "--payload-frame must be a frame of"),
    (["--mass-uncertainty", "0.1", "--executor", "dask", "--dask", "tcp://127.0.0.1:9",
      "--dask-timeout", "1"], "--dask must be the address of a Dask scheduler that answers"),
]


@pytest.mark.parametrize("extra,message", BAD)
def test_cli_sweep_bad_input_exits_2(tmp_path, capsys, extra, message):
    """Bad sweep flags: exit 2 and one line naming the flag, before any draw."""
    out = tmp_path / "s"
    serial = [] if "--executor" in extra else ["--executor", "serial"]
    code = main(["sweep", *extra, "--out", str(out), "--no-progress", *serial])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not out.exists()  # refused before the folder is made


@pytest.mark.slow
def test_cli_sweep_ctrl_c_exits_130_and_resumes(tmp_path):
    """SIGINT mid-sweep: exit 130, one line; --resume then finishes it."""
    import time

    out = tmp_path / "s"
    # 40 draws of about 0.2 s each: long enough that the signal lands mid-sweep.
    cmd = [sys.executable, "-m", "ivsrc", "sweep", "--mass-uncertainty", "0.1", "--draws", "40",
           "--duration", "2", "--h", "0.0005", "--executor", "serial", "--out", str(out),
           "--no-progress"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible)
    record = out / "draws.jsonl"
    for _ in range(600):
        if record.exists() and record.read_text().count("\n") >= 2:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().splitlines() == ["ivsrc: interrupted"], err
    kept = record.read_text().count("\n")
    done = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"40 draws ({40 - kept} simulated now" in done.stdout


def test_damaged_record_lines_are_recomputed(tmp_path):
    """Damaged record lines (garbage, no params, a draw out of range) are recomputed.

    The table afterwards is the undamaged sweep's.
    """
    sweep(spec(), tmp_path / "out")
    whole = (tmp_path / "out" / "sweep.csv").read_text()
    record = tmp_path / "out" / "draws.jsonl"
    lines = record.read_text().splitlines(keepends=True)
    lost = {json.loads(lines[0])["draw"], json.loads(lines[1])["draw"]}
    record.write_text("garbage\n" + json.dumps({"draw": min(lost)}) + "\n" + "".join(lines[2:])
                      + '{"draw": 99, "params": {}, "error": ""}\n')
    assert set(sweep(spec(), tmp_path / "out", resume=True).computed) == lost
    assert (tmp_path / "out" / "sweep.csv").read_text() == whole


def test_a_damaged_spec_is_refused(tmp_path, capsys):
    """A spec.json that is not JSON: exit 2 naming --resume, nothing run."""
    out = tmp_path / "s"
    args = ["sweep", "--mass-uncertainty", "0.1", "--draws", "2", "--duration", "0.3", "--out",
            str(out), "--no-progress", "--executor", "serial"]
    assert main(args) == 0
    (out / "spec.json").write_text("{not json")
    assert main([*args, "--resume"]) == 2
    assert "--resume must be a folder a sweep wrote (its spec.json is not JSON)" in \
        capsys.readouterr().err


def test_outputs_are_checked_before_the_draws(tmp_path, capsys):
    """A FIFO where a table goes, in a folder being resumed: exit 2 before any draw runs."""
    out = tmp_path / "s"
    args = ["sweep", "--mass-uncertainty", "0.1", "--draws", "3", "--duration", "0.3", "--out",
            str(out), "--no-progress", "--executor", "serial"]
    assert main(args) == 0
    record = out / "draws.jsonl"
    record.write_text(record.read_text().splitlines(keepends=True)[0])
    (out / "sweep.parquet").unlink()
    os.mkfifo(out / "sweep.parquet")
    assert main([*args, "--resume"]) == 2
    assert "--out must be a writable file path" in capsys.readouterr().err
    assert record.read_text().count("\n") == 1


def test_tables_follow_the_joints_as_given(tmp_path):
    """--joints out of URDF order: the CSV, Parquet and summary list them in the given order."""
    out = tmp_path / "u"
    assert main(["sweep", "--robot", "ur5", "--joints", "elbow_joint", "shoulder_pan_joint",
                 "--target-deg", "30", "-10", "--mass-uncertainty", "0.1", "--draws", "2",
                 "--duration", "0.3", "--out", str(out), "--no-progress",
                 "--executor", "serial"]) == 0
    lines = (out / "sweep.csv").read_text().splitlines()
    col = lines[0].split(",").index("joint")
    rows = [ln.split(",")[col] for ln in lines[1:3]]
    assert rows == ["elbow_joint", "shoulder_pan_joint"]
    assert list(json.loads((out / "summary.json").read_text())["joints"]) == rows
    assert pq.read_table(out / "sweep.parquet").to_pydict()["joint"][:2] == rows


def test_parquet_types_hold_when_every_draw_fails(tmp_path):
    """Every draw failing: settled is still a boolean column (all null), error a string."""
    result = sweep(spec(dimensions=(Dimension("h", 0.05, 0.06),), kx1=(2000.0,), draws=2),
                   tmp_path / "out")
    assert all(result.columns()["error"])
    schema = pq.read_table(tmp_path / "out" / "sweep.parquet").schema
    assert str(schema.field("settled").type) == "bool"
    assert str(schema.field("error").type) == "string"


def test_every_draw_keeps_within_its_own_theory_bound(tmp_path):
    """Case 3's box: each draw's max |q - q_s*| is within its Theorems 1-2 bound.

    The bound (for the disturbance the draw met) is finite and positive, and the
    summary counts no draw over it.
    """
    res = sweep(spec(duration=1.0), tmp_path / "t")
    for rec in res.records:
        assert rec["error"] == ""
        for dev, bound in zip(rec["max_deviation_deg"], rec["theory_bound_deg"], strict=True):
            assert 0 < dev <= bound < math.inf
    assert all(v["over_theory_bound"] == 0 for v in res.summary()["joints"].values())
    assert "theory_bound_deg" in (tmp_path / "t" / "sweep.csv").read_text().splitlines()[0]


def test_gain_dimensions_must_stay_in_their_domain():
    """kx1 and kx2 may reach 0 (time-delay control), delta and h must stay above it."""
    for name, bound in (("kx1", ">= 0"), ("kx2", ">= 0"), ("delta", "> 0"), ("h", "> 0")):
        with pytest.raises(ivsrc.ParameterError, match=f"{name} low must be {bound}"):
            Dimension(name, -1.0, 1.0)
    assert Dimension("kx1", 0.0, 1.0).low == 0.0


def test_a_batch_whose_start_is_wrong_gives_each_draw_its_row():
    """A batch that cannot run (a start of the wrong length): a row per draw, with the reason.

    The sweep goes on instead of stopping.
    """
    grid = spec(dimensions=GAINS, method="grid", grid=2, theta0=(0.0, 0.0, 0.0))
    pts = points(grid)
    recs = run_draws(grid, [0, 1], [pts[0].tolist(), pts[1].tolist()])
    assert [r["draw"] for r in recs] == [0, 1]
    assert all("theta0" in r["error"] for r in recs)


def test_a_tiny_kx1_keeps_a_finite_theory_bound_and_the_tables_whole(tmp_path):
    """kx1 = 1e-200 (alpha1^2 would overflow): a finite bound, above the deviation.

    Every table is written.
    """
    tiny = spec(dimensions=(Dimension("kx1", 1e-200, 1e-200),), draws=2, kx2=(0.001,))
    res = sweep(tiny, tmp_path / "t")
    for rec in res.records:
        for dev, bound in zip(rec["max_deviation_deg"], rec["theory_bound_deg"], strict=True):
            assert dev <= bound < math.inf
    assert json.loads((tmp_path / "t" / "summary.json").read_text())["draws"] == 2


def test_a_draw_without_a_finite_bound_is_an_empty_cell_and_not_counted(tmp_path):
    """A record whose bound is None (an infinite bound, as written): an empty CSV cell.

    The summary's largest bound skips it, and it is not counted as over its bound.
    """
    res = sweep(spec(draws=2), None)
    records = [dict(r) for r in res.records]
    records[0]["theory_bound_deg"] = [None, records[0]["theory_bound_deg"][1]]
    edited = replace(res, records=tuple(records))
    edited.write(tmp_path)
    rows = (tmp_path / "sweep.csv").read_text().splitlines()
    column = rows[0].split(",").index("theory_bound_deg")
    assert rows[1].split(",")[column] == ""
    joint1 = json.loads((tmp_path / "summary.json").read_text())["joints"]["joint1"]
    assert joint1["theory_bound_max_deg"] == records[1]["theory_bound_deg"][0]
    assert joint1["over_theory_bound"] == 0


def test_cli_sweep_where_every_draw_fails_exits_3(tmp_path, capsys):
    """Every draw fails (drives without limits, gains at which the loop diverges): exit 3."""
    urdf = tmp_path / "strong.urdf"
    urdf.write_text((ROOT / "urdf" / "two_link.urdf").read_text().replace('effort="50"',
                                                                           'effort="1e12"'))
    code = main(["sweep", "--robot", str(urdf), "--kx1-range", "5000", "6000", "--draws", "2",
                 "--duration", "0.2", "--q0-deg", "0", "0", "--target-deg", "90", "-60",
                 "--executor", "serial", "--out", str(tmp_path / "f"), "--no-progress"])
    out = capsys.readouterr().out
    assert code == 3 and "every draw failed" in out


def test_a_ctrl_c_inside_a_draw_stops_the_sweep_instead_of_becoming_a_row(monkeypatch):
    """A KeyboardInterrupt wrapped in a SystemError (numba's) is re-raised, not recorded."""
    import ivsrc.analysis.sweep.draw as draw_module

    def interrupted_draw(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("a compiled kernel returned a result with an error set") from exc

    monkeypatch.setattr(draw_module, "_metrics", interrupted_draw)
    s = spec()
    with pytest.raises(KeyboardInterrupt):
        draw_module.run_draw(s, 0, points(s)[0].tolist())


# --- Resume trusts no record it has not checked --------------------------------------------


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """An undamaged sweep of spec(): its folder, its sweep.csv and its record's lines."""
    folder = tmp_path_factory.mktemp("finished") / "out"
    sweep(spec(), folder)
    lines = (folder / "draws.jsonl").read_text().splitlines(keepends=True)
    return folder, (folder / "sweep.csv").read_text(), lines


def _copy(finished, tmp_path) -> Path:
    folder = tmp_path / "out"
    shutil.copytree(finished[0], folder)
    return folder


def _edit(change, k=0):
    """A tampering: line ``k``'s record changed in place by ``change``; that draw is lost."""
    def tamper(lines):
        rec = json.loads(lines[k])
        lost = {rec["draw"]}
        change(rec)
        return "".join([*lines[:k], json.dumps(rec) + "\n", *lines[k + 1:]]), lost
    return tamper


def _replace_line(make, k=0):
    """A tampering: line ``k`` replaced by ``make(record)`` (text or bytes); that draw is lost."""
    def tamper(lines):
        rec = json.loads(lines[k])
        new = make(rec)
        rest = [ln.encode() for ln in lines]
        rest[k] = new if isinstance(new, bytes) else new.encode()
        return b"".join(rest), {rec["draw"]}
    return tamper


def _twice(lines):
    """Line 1 recorded again with another deviation: which copy is right is unknown."""
    rec = json.loads(lines[1])
    rec["max_deviation_deg"] = [0.0, 0.0]
    return "".join(lines) + json.dumps(rec) + "\n", {rec["draw"]}


def _cut_last(lines):
    """The last line cut in the middle of its write (a kill)."""
    return "".join(lines[:-1]) + lines[-1][:40], {json.loads(lines[-1])["draw"]}


def _nested(rec):
    return (f'{{"draw": {rec["draw"]}, "params": ' + "[" * 100_000 + "]" * 100_000
            + ', "error": ""}\n')


def _huge(rec):
    """A record that would pass, but for its size: a failed draw's 2 MiB message."""
    return json.dumps({"draw": rec["draw"], "params": rec["params"], "error": "x" * (2 << 20),
                       "outside_sampled_limit": None}) + "\n"


def _set(key, index, value):
    def change(rec):
        rec[key][index] = value
    return change


#: Each kind of damage to draws.jsonl: it is recomputed, never trusted.
TAMPERED = {
    "strings for numbers": _edit(lambda r: r.update(
        max_deviation_deg=[str(x) for x in r["max_deviation_deg"]])),
    "a bool for a number": _edit(_set("peak_torque", 0, True)),
    "an integer for a parameter": _edit(lambda r: r["params"].update(payload=0)),
    "one joint's metrics missing": _edit(lambda r: r.update(
        final_error_deg=r["final_error_deg"][:1])),
    "NaN for a deviation": _edit(_set("max_deviation_deg", 1, math.nan)),
    "infinity for a torque": _edit(_set("peak_torque", 1, math.inf)),
    "null for a number": _edit(_set("saturated_fraction", 0, None)),
    "a number for settled": _edit(_set("settled", 0, 1)),
    "a field missing": _edit(lambda r: r.pop("settled")),
    "a field more": _edit(lambda r: r.update(extra=[1, 2])),
    "a text for the flag": _edit(lambda r: r.update(outside_sampled_limit="no")),
    "nested 100 000 brackets deep": _replace_line(_nested),
    "another robot's joint names": _edit(lambda r: r.update(
        joint_names=["shoulder_pan_joint", "elbow_joint"])),
    "a draw out of range": _edit(lambda r: r.update(draw=6)),
    "a negative draw": _edit(lambda r: r.update(draw=-1)),
    "a bool for the draw": _edit(lambda r: r.update(draw=True)),
    "a draw recorded twice": _twice,
    "a line over 1 MiB": _replace_line(_huge),
    "wrong params keys": _edit(lambda r: r.update(
        params={"mass_error": r["params"]["mass_error"], "viscous": 0.5})),
    "params outside the range": _edit(lambda r: r["params"].update(payload=5.0)),
    "params of another point of the box": _edit(lambda r: r["params"].update(
        payload=r["params"]["payload"] / 2)),
    "a line not UTF-8": _replace_line(lambda r: json.dumps(
        {"draw": r["draw"], "params": r["params"], "error": "@", "outside_sampled_limit": None}
    ).encode().replace(b"@", b"\xff") + b"\n"),
    "a truncated last line": _cut_last,
    "a lone surrogate in an error": _replace_line(lambda r: json.dumps(
        {"draw": r["draw"], "params": r["params"], "error": "@", "outside_sampled_limit": None}
    ).replace("@", "\\ud800") + "\n"),
    "a line break in an error": _replace_line(lambda r: json.dumps(
        {"draw": r["draw"], "params": r["params"], "error": "a\nb",
         "outside_sampled_limit": None}) + "\n"),
}


@pytest.mark.parametrize("tamper", TAMPERED.values(), ids=TAMPERED.keys())
def test_a_tampered_record_is_recomputed_to_the_undamaged_table(finished, tmp_path, tamper):
    """A damaged line of draws.jsonl is not trusted: its draw runs again and nothing else.

    sweep.csv is then byte for byte the undamaged sweep's.
    """
    folder = _copy(finished, tmp_path)
    content, lost = tamper(finished[2])
    record = folder / "draws.jsonl"
    record.write_bytes(content if isinstance(content, bytes) else content.encode())
    resumed = sweep(spec(), folder, resume=True)
    assert set(resumed.computed) == lost
    assert (folder / "sweep.csv").read_text() == finished[1]


def test_an_undamaged_record_is_trusted_whole(finished, tmp_path):
    """Resumed over its own untouched record, a finished sweep computes nothing, same table."""
    folder = _copy(finished, tmp_path)
    assert sweep(spec(), folder, resume=True).computed == ()
    assert (folder / "sweep.csv").read_text() == finished[1]


#: Sweeps whose records hold what a plain one's do not, and how to see it: a failed draw,
#: NaN overshoots (a tracking run), no sampled-loop check (a PD controller: empty flags).
UNUSUAL = {
    "failed draws": (lambda: spec(dimensions=(Dimension("h", PAPER_H, 0.05),), method="grid",
                                  grid=2, kx1=(2000.0,)),
                     lambda r: r["error"] != ""),
    "a tracking run": (lambda: spec(reference=ivsrc.SineReference(np.array([0.1, 0.1]), 1.0),
                                    draws=2),
                       lambda r: math.isnan(r["overshoot_deg"][0])),
    "a PD controller": (lambda: SweepSpec(replace(spec().scenario, controller=ivsrc.PDSpec()),
                                          BOX, draws=2),
                        lambda r: r["outside_sampled_limit"] is None),
}


@pytest.mark.parametrize("make,unusual", UNUSUAL.values(), ids=UNUSUAL.keys())
def test_every_kind_of_record_a_sweep_writes_is_trusted_on_resume(tmp_path, make, unusual):
    """Failed draws, NaN overshoots and empty flags are the sweep's own records: none rerun."""
    s = make()
    assert any(unusual(r) for r in sweep(s, tmp_path / "out").records)
    table = (tmp_path / "out" / "sweep.csv").read_text()
    assert sweep(s, tmp_path / "out", resume=True).computed == ()
    assert (tmp_path / "out" / "sweep.csv").read_text() == table


def test_a_finished_draw_writes_exactly_the_fields_resume_checks():
    """run_draw's record: COMMON, PER_JOINT and joint_names, no other; record_ok passes it.

    Every result column the table reads is among the checked ones.
    """
    s = spec(draws=2)
    pts = points(s)
    rec = run_draw(s, 1, pts[1].tolist())
    assert rec.keys() == {*COMMON, *PER_JOINT, "joint_names"}
    assert set(RECORDED) <= set(PER_JOINT)
    assert record_ok(json.loads(json.dumps(rec)), s, pts, ["joint1", "joint2"])


def _write(name, content):
    def damage(folder):
        path = folder / name
        path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return damage


def _spec_folder(folder):
    (folder / "spec.json").unlink()
    (folder / "spec.json").mkdir()


def _spec_huge(folder):
    with open(folder / "spec.json", "r+b") as fh:  # sparse: no 64 MiB written
        fh.truncate(MAX_SPEC_BYTES + 1)


#: Damage to spec.json, and the refusal naming resume.
SPEC_DAMAGE = {
    "another spec": (_write("spec.json", spec(seed=3).to_json() + "\n"),
                     r"resume must be a sweep of the same settings \(its spec.json differs"),
    "another shape of JSON": (_write("spec.json", "[1, 2]\n"),
                              "resume must be a sweep of the same settings"),
    "garbage": (_write("spec.json", "{not json"),
                r"resume must be a folder a sweep wrote \(its spec.json is not JSON\)"),
    "empty": (_write("spec.json", ""), r"\(its spec.json is not JSON\)"),
    "nested 100 000 deep": (_write("spec.json", "[" * 100_000 + "]" * 100_000),
                            r"its spec.json is not JSON \(nested over 32 deep\)"),
    "not UTF-8": (_write("spec.json", b'{"draws": "\xff"}'),
                  r"its spec.json is not JSON \(not UTF-8\)"),
    "over 64 MiB": (_spec_huge, r"its spec.json is over 64 MiB"),
    "missing": (lambda folder: (folder / "spec.json").unlink(),
                r"resume must be a folder a sweep wrote \(no spec.json\)"),
    "a folder": (_spec_folder, r"\(no spec.json\)"),
}


@pytest.mark.parametrize("damage,message", SPEC_DAMAGE.values(), ids=SPEC_DAMAGE.keys())
def test_a_resume_whose_spec_json_is_not_this_sweeps_is_refused(finished, tmp_path, damage,
                                                                message):
    """spec.json of other settings, or not readable as ours: ParameterError naming resume.

    Nothing runs and the record is left as it was.
    """
    folder = _copy(finished, tmp_path)
    damage(folder)
    before = (folder / "draws.jsonl").read_bytes()
    with pytest.raises(ParameterError, match=message):
        sweep(spec(), folder, resume=True)
    assert (folder / "draws.jsonl").read_bytes() == before


CLI_SWEEP = ["sweep", "--mass-uncertainty", "0.1", "--draws", "2", "--duration", "0.3",
             "--no-progress", "--executor", "serial"]


def test_cli_resume_over_a_tampered_record_recomputes_to_the_same_table(tmp_path, capsys):
    """ivsrc sweep --resume over a line nested 100 000 deep and a NaN: exit 0, no traceback.

    The damaged draws run again and sweep.csv is byte for byte the undamaged one.
    """
    out = tmp_path / "s"
    assert main([*CLI_SWEEP, "--out", str(out)]) == 0
    whole = (out / "sweep.csv").read_text()
    lines = (out / "draws.jsonl").read_text().splitlines(keepends=True)
    rec = json.loads(lines[1])
    rec["max_deviation_deg"][0] = math.nan
    (out / "draws.jsonl").write_text(_nested(json.loads(lines[0])) + json.dumps(rec) + "\n")
    capsys.readouterr()
    assert main([*CLI_SWEEP, "--out", str(out), "--resume"]) == 0
    captured = capsys.readouterr()
    assert "2 draws (2 simulated now" in captured.out and captured.err == ""
    assert (out / "sweep.csv").read_text() == whole


def test_cli_resume_refuses_a_deeply_nested_spec_in_one_line(tmp_path, capsys):
    """A spec.json nested 100 000 deep: exit 2, one line naming --resume, no RecursionError."""
    out = tmp_path / "s"
    assert main([*CLI_SWEEP, "--out", str(out)]) == 0
    (out / "spec.json").write_text("[" * 100_000 + "]" * 100_000)
    capsys.readouterr()
    assert main([*CLI_SWEEP, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ivsrc: error: --resume must be a folder a "
                                               "sweep wrote (its spec.json is not JSON"), err


# --- The sampled loop's stability limit, draw by draw ----------------------------------------


#: kx1 from the paper's range to past the sampled-loop limit at h = 2 ms
#: (h kx1 = 6 against a limit about 2): draw 0 inside, draw 1 outside.
ACROSS_LIMIT = dict(dimensions=(Dimension("kx1", 10.0, 3000.0),), method="grid", grid=2)


def test_each_draw_records_whether_its_gains_are_outside_the_sampled_limit(tmp_path):
    """The flag per draw, as simulate's check says for that draw; in the CSV, Parquet, summary."""
    s = spec(**ACROSS_LIMIT)
    result = sweep(s, tmp_path / "out")
    flags = [r["outside_sampled_limit"] for r in result.records]
    assert flags == [False, True]
    for i, flag in enumerate(flags):
        scenario = draw_scenario(s, i, points(s)[i].tolist())
        assert (not sampled_loop_report(scenario, scenario.build()).check.ok) is flag
    rows = (tmp_path / "out" / "sweep.csv").read_text().splitlines()
    column = rows[0].split(",").index("outside_sampled_limit")
    assert [r.split(",")[column] for r in rows[1:]] == ["False", "False", "True", "True"]
    table = pq.read_table(tmp_path / "out" / "sweep.parquet")
    assert str(table.schema.field("outside_sampled_limit").type) == "bool"
    assert json.loads((tmp_path / "out" / "summary.json").read_text())[
        "outside_sampled_limit"] == 1


def test_a_draw_that_diverges_still_says_its_gains_were_outside_the_limit():
    """The flag is decided before the run: a diverged draw's error row carries it."""
    s = spec(dimensions=(Dimension("h", PAPER_H, 0.05),), method="grid", grid=2, kx1=(2000.0,))
    rec = run_draw(s, 1, points(s)[1].tolist())
    assert "diverged" in rec["error"] and rec["outside_sampled_limit"] is True


@pytest.mark.parametrize("kx1,warned", [(("10", "3000"), 1), (("10", "40"), 0)])
def test_cli_sweep_warns_once_when_gains_are_outside_the_sampled_limit(tmp_path, capsys,
                                                                       recwarn, kx1, warned):
    """One stderr line in the CLI's format (not a Python warning) when draws are outside.

    It says how many and simulate's warning for the first; none when every draw is inside.
    """
    code = main(["sweep", "--kx1-range", *kx1, "--grid", "2", "--duration", "0.3",
                 "--executor", "serial", "--out", str(tmp_path / "s"), "--no-progress"])
    err = capsys.readouterr().err.splitlines()
    assert code == 0 and len(err) == warned, err
    if warned:
        assert err[0].startswith("ivsrc: warning: the gains of 1 of 2 draws are outside the "
                                 "sampled loop's stability limit (outside_sampled_limit in "
                                 "sweep.csv); draw 1: the sampled loop is unstable"), err
    assert not [w for w in recwarn.list if "sampled" in str(w.message)]


# --- The Python API refuses by name, before any folder or work -------------------------------


#: SweepSpec's bad arguments (on spec()'s), the error and its message.
BAD_SPECS = [
    (dict(scenario=123), PartError, "scenario must be an ivsrc.Scenario"),
    (dict(robot="nope"), RobotError, "robot must be a URDF path or one of"),
    (dict(eps1=math.nan), ParameterError, r"eps1 must be finite \[rad\], got nan"),
    (dict(eps1="0.1"), ParameterError, "eps1 must be a real number"),
    (dict(eps1=-0.1), ParameterError, "eps1 must be > 0"),
    (dict(draws=1.5), ParameterError, "draws must be an integer >= 1, got 1.5"),
    (dict(draws=-3), ParameterError, "draws must be an integer >= 1"),
    (dict(draws="6"), ParameterError, "draws must be an integer >= 1"),
    (dict(draws=True), ParameterError, "draws must be an integer >= 1"),
    (dict(draws=MAX_DRAWS + 1), ParameterError, "draws must be at most 1000000 simulations"),
    (dict(method="grid", grid=0), ParameterError, "grid must be an integer >= 1"),
    (dict(method="grid", grid=2.5), ParameterError, "grid must be an integer >= 1"),
    (dict(method="grid", grid=10**7), ParameterError, "grid must be at most 1000000"),
    (dict(method="grid", grid=10**30), ParameterError, "grid must be at most 1000000 sim"),
    (dict(seed=-1), ParameterError, "seed must be an integer from 0 to"),
    (dict(seed="0"), ParameterError, "seed must be an integer from 0 to"),
    (dict(seed=10**5000), ParameterError, "seed must be an integer from 0 to .* bits"),
    (dict(draws=10**5000), ParameterError, "draws must be at most .*, got an integer of 16610 bit"),
    (dict(method="sobol"), ParameterError, "method must be one of uniform, lhs, grid"),
    (dict(method=1), ParameterError, "method must be one of uniform, lhs, grid"),
    (dict(method=np.array([1, 2])), ParameterError, "method must be one of"),
    (dict(dimensions=()), PartError, "dimensions must be a non-empty tuple of Dimension"),
    (dict(dimensions=iter(BOX)), PartError, "dimensions must be a non-empty tuple"),
    (dict(dimensions=("mass_error",)), PartError, "dimensions must be a non-empty tuple"),
    (dict(dimensions=BOX * 2), ParameterError, "dimensions must be each parameter swept once"),
    (dict(dimensions=tuple(Dimension(f"link:l{i}", 0.0, 0.1)
                           for i in range(MAX_DIMENSIONS + 1))),
     ParameterError, "dimensions must be at most 32 swept parameters"),
    (dict(dimensions=(Dimension("link:nolink", 0.0, 0.1),)), ParameterError,
     "dimension must be link:<a link or joint the controlled joints move>"),
    (dict(dimensions=(Dimension("payload", 0.0, 1.0),), payload_frame=3), PartError,
     "payload_frame must be a frame's name, or None"),
    (dict(dimensions=(Dimension("payload", 0.0, 1.0),), payload_frame="nope"),
     ParameterError, "payload_frame must be a frame of the model"),
    (dict(dimensions=(Dimension("h", 0.001, 0.5),)), ParameterError, "h must be < duration"),
    (dict(duration=500.0, h=1e-5), ParameterError, "duration must be <="),
    (dict(dimensions=(Dimension("controller.kx1", -5.0, 1.0),)), ParameterError,
     "controller.kx1 must be >= 0"),
]


@pytest.mark.parametrize("kw,error,message", BAD_SPECS)
def test_a_bad_sweep_spec_is_refused_naming_the_argument(kw, error, message):
    """SweepSpec refuses wrong types, values and sizes with the package's errors, by name."""
    kw = dict(kw)
    with pytest.raises(error, match=message):
        if "scenario" in kw:
            SweepSpec(kw.pop("scenario"), BOX)
        else:
            spec(**kw)


#: Dimensions outside their physical domain, or not numbers, and the message.
BAD_DIMENSIONS = [
    (("payload", -5, -1), r"payload low must be >= 0 \[kg\], got -5.0"),
    (("noise_q", -1e-3, 0.0), r"noise_q low must be >= 0 \[rad\]"),
    (("noise_q", 0.0, 4.0), r"noise_q high must be <= 3.14159 \[rad\]"),
    (("mass_error", -2.0, 0.0), "mass_error low must be > -1"),
    (("mass_error", 0.0, 11.0), "mass_error high must be <= 10"),
    (("link:link1", -1.5, 0.0), "link:link1 low must be > -1"),
    (("viscous", -1.0, 1.0), r"viscous low must be >= 0 \[N m s/rad\]"),
    (("coulomb", -1.0, 1.0), r"coulomb low must be >= 0 \[N m\]"),
    (("friction_scale", -0.5, 1.0), "friction_scale low must be >= 0"),
    (("h", 0.0, 0.01), r"h low must be > 0 \[s\]"),
    (("delta", 0.0, 1.0), r"delta low must be > 0 \[rad/s\]"),
    (("kx2", -1.0, 1.0), r"kx2 low must be >= 0 \[rad/s\^2\]"),
    (("payload", "0", 1.0), "payload low must be a real number"),
    (("payload", None, 1.0), "payload low must be a real number"),
    (("payload", 0.0, math.nan), "payload high must be finite"),
    (("payload", 0.0, math.inf), "payload high must be finite"),
    (("payload", True, 1.0), "payload low must be a real number"),
    (("payload", 1.0, 0.5), "payload high must be >= its low end 1"),
    ((3, 0.0, 1.0), "dimension must be one of mass_error"),
    (("link:", 0.0, 1.0), "dimension must be one of mass_error"),
    (("x." + "y" * 500, 0.0, 1.0), r"at most 200 characters, got 'x.yyy"),
]


@pytest.mark.parametrize("args,message", BAD_DIMENSIONS)
def test_a_dimension_outside_its_domain_is_refused(args, message):
    """Each kind of dimension has its physical domain; its ends are finite numbers in it."""
    with pytest.raises(ParameterError, match=message):
        Dimension(*args)


#: run_draw's bad arguments (on a 6-draw spec() of two dimensions).
BAD_DRAWS = [
    (("x", 0, [0.0, 0.5]), PartError, "spec must be an ivsrc SweepSpec"),
    ((None, 0, [0.0]), ShapeError, r"values must have shape \(2,\), got shape \(1,\)"),
    ((None, 0, [0.0, 0.5, 1.0]), ShapeError, r"values must have shape \(2,\)"),
    ((None, 0, 0.5), ShapeError, r"values must have shape \(2,\)"),
    ((None, 0, "ab"), ParameterError, "values must be an array of 2 real numbers, not text"),
    ((None, 0, [0.0, "x"]), ParameterError, "values must be an array of 2 real numbers"),
    ((None, 0, [0.0, None]), ParameterError, "values must be .* not text, booleans or None"),
    ((None, 0, [math.nan, 0.5]), ParameterError, "values must be finite"),
    ((None, 6, [0.0, 0.5]), ParameterError, "index must be an integer from 0 to 5, got 6"),
    ((None, -1, [0.0, 0.5]), ParameterError, "index must be an integer from 0 to 5"),
    ((None, 1.5, [0.0, 0.5]), ParameterError, "index must be an integer from 0 to 5"),
    ((None, True, [0.0, 0.5]), ParameterError, "index must be an integer from 0 to 5"),
    ((None, "0", [0.0, 0.5]), ParameterError, "index must be an integer from 0 to 5"),
]


@pytest.mark.parametrize("args,error,message", BAD_DRAWS)
def test_run_draw_refuses_what_is_not_a_draw_of_its_sweep(args, error, message):
    """A point of the wrong length or type, an index outside the sweep: refused by name."""
    s, index, values = args
    with pytest.raises(error, match=message):
        run_draw(spec() if s is None else s, index, values)


def test_run_draws_refuses_indices_and_points_that_do_not_pair():
    """Points not one per index, or a draw twice: ShapeError and ParameterError by name."""
    s = spec(dimensions=GAINS, method="grid", grid=3)
    with pytest.raises(ShapeError, match=r"values must have shape \(2, 2\), got shape \(1,\)"):
        run_draws(s, [0, 1], [[0.0, 10.0]])
    with pytest.raises(ParameterError, match=r"indices must be each draw once, got \[1, 1\]"):
        run_draws(s, [1, 1], [[0.0, 10.0], [0.0, 10.0]])


#: sweep()'s bad arguments, and the error.
BAD_CALLS = [
    (dict(sweep_spec=object()), PartError, "spec must be an ivsrc SweepSpec"),
    (dict(window=0), ParameterError, f"window must be an integer from 1 to {MAX_WINDOW}"),
    (dict(window=1.5), ParameterError, "window must be an integer from 1 to"),
    (dict(window=10**9), ParameterError, "window must be an integer from 1 to"),
    (dict(executor="serial"), PartError, "executor must be a concurrent.futures.Executor"),
    (dict(resume="yes"), ParameterError, "resume must be True or False"),
    (dict(progress=3), PartError, r"progress must be a function progress\(done, total"),
]


@pytest.mark.parametrize("kw,error,message", BAD_CALLS)
def test_sweep_refuses_bad_arguments_before_making_its_folder(tmp_path, kw, error, message):
    """sweep(...) with a bad argument: the package's error by name, and no folder left."""
    kw = dict(kw)
    with pytest.raises(error, match=message):
        sweep(kw.pop("sweep_spec", spec(draws=2)), tmp_path / "out", **kw)
    assert not (tmp_path / "out").exists()


class _Local:
    """Holder of a reference class made inside a function (pickle cannot find it)."""

    @staticmethod
    def reference():
        class Target(ivsrc.ConstantReference):
            pass

        return Target(np.array(PAPER_TARGET))


def test_a_part_that_does_not_pickle_is_refused_before_the_folder(tmp_path):
    """A part pickle cannot ship to the workers: ParameterError naming scenario, no folder."""
    s = spec(reference=_Local.reference(), draws=2)
    with pytest.raises(ParameterError, match="scenario must be made of parts that pickle"):
        sweep(s, tmp_path / "out")
    assert not (tmp_path / "out").exists()


# --- SweepResult.to_pandas: the tidy table as a frame --------------------------------------


@pytest.fixture(scope="module")
def swept(finished, tmp_path_factory):
    """spec()'s finished sweep read back (nothing recomputed), its frame and its folder."""
    folder = tmp_path_factory.mktemp("swept") / "out"
    shutil.copytree(finished[0], folder)
    result = sweep(spec(), folder, resume=True)
    return result, result.to_pandas(), folder


def test_sweep_frame_has_the_tables_columns_and_a_row_per_draw_and_joint(swept):
    """The columns of sweep.csv and sweep.parquet, in order; draws * joints rows."""
    result, frame, folder = swept
    header = (folder / "sweep.csv").read_text().splitlines()[0].split(",")
    assert list(frame.columns) == header == pq.read_table(folder / "sweep.parquet").column_names
    assert frame.shape == (len(result.records) * len(result.joint_names), len(header))


def test_sweep_frame_values_are_the_tables(swept):
    """Each column holds columns()'s values (floats bit for bit, flags as booleans)."""
    result, frame, _ = swept
    for key, values in result.columns().items():
        assert frame[key].tolist() == values, key
    assert str(frame["settled"].dtype) == "boolean" and str(frame["draw"].dtype) == "int64"


def test_sweep_frame_attrs_are_a_copy_of_the_spec(swept):
    """attrs are the spec's to_dict(); changing them leaves the spec's as it was."""
    result, frame, _ = swept
    assert frame.attrs == result.spec.to_dict()
    frame.attrs["dimensions"].append(["kx1", 1.0, 2.0])
    assert result.to_pandas().attrs == result.spec.to_dict()
    assert len(result.spec.to_dict()["dimensions"]) == len(BOX)


def test_a_failed_draws_rows_are_nan_and_na_with_its_error(tmp_path):
    """Every draw failing: NaN numbers, <NA> flags (nullable booleans) and the error text."""
    result = sweep(spec(dimensions=(Dimension("h", 0.05, 0.06),), kx1=(2000.0,), draws=2),
                   tmp_path / "out")
    frame = result.to_pandas()
    assert frame["max_deviation_deg"].isna().all() and frame["settled"].isna().all()
    assert frame["error"].tolist() == result.columns()["error"]
    assert all(frame["error"])


def test_sweep_to_pandas_without_pandas_names_pandas_and_its_extra(without_pandas):
    """pandas unimportable: a MissingDependencyError (an ImportError) naming ivsrc[pandas]."""
    out = without_pandas(
        "import ivsrc\nfrom ivsrc.analysis.sweep import SweepResult, SweepSpec\n"
        "s = SweepSpec(ivsrc.Scenario(robot=ivsrc.RobotSpec('two_link'), duration=0.1),\n"
        "              (ivsrc.Dimension('payload', 0.0, 1.0),), draws=1)\n"
        "try:\n    SweepResult(s, (), ()).to_pandas()")
    assert out == ('MissingDependencyError SweepResult.to_pandas needs pandas, which is not '
                   'installed: pip install "ivsrc[pandas]" (or pip install pandas)')

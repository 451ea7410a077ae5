"""``ivsrc.analysis.sweep``: points, executors, resume, errors as rows, tables, the CLI."""

from __future__ import annotations

import json
import math
import os
import re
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
from ivsrc.analysis.sweep import (
    BATCH_DRAWS,
    MAX_CHUNK,
    Dimension,
    SweepSpec,
    points,
    run_draw,
    run_draws,
    sweep,
    tasks,
)
from ivsrc.cli import main
from ivsrc.constants import PAPER_H, PAPER_TARGET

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
    """run_draws (one batch) gives run_draw's records to 1e-9 in every column."""
    grid = spec(dimensions=GAINS, method="grid", grid=3)
    pts = points(grid)
    batch = run_draws(grid, [3, 4, 5], [pts[i].tolist() for i in (3, 4, 5)])
    for rec, i in zip(batch, (3, 4, 5), strict=True):
        alone = run_draw(grid, i, pts[i].tolist())
        assert rec["draw"] == i and rec["params"] == alone["params"] and rec["error"] == ""
        for key in ("max_deviation_deg", "final_error_deg", "peak_torque"):
            np.testing.assert_allclose(rec[key], alone[key], rtol=0, atol=1e-9)
        assert rec["settled"] == alone["settled"]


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
    (["--mass-uncertainty", "0.1", "--executor", "dask", "--dask", "tcp://127.0.0.1:9"],
     "--dask must be the address of a reachable Dask scheduler"),
]


@pytest.mark.parametrize("extra,message", BAD)
def test_cli_sweep_bad_input_exits_2(tmp_path, capsys, extra, message):
    """Bad sweep flags: exit 2 and one line naming the flag, before any draw."""
    out = tmp_path / "s"
    serial = [] if "--executor" in extra else ["--executor", "serial"]
    code = main(["sweep", *extra, "--out", str(out), "--no-progress", *serial])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not (out / "draws.jsonl").exists()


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

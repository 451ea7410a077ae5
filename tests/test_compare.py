"""IVSRC beside its rivals: fair tuning under a shared budget, the same table on every executor."""

import dataclasses
import json
import math

import numpy as np
import pytest

import ivsrc
from ivsrc.analysis.compare import BUDGET_TOLERANCE, TUNING_GRID, budget_of
from ivsrc.analysis.executors import make_executor
from ivsrc.cli import main


@pytest.fixture(scope="module")
def case2() -> ivsrc.Scenario:
    """The paper's case 2 (+10 % masses), one second of it."""
    return ivsrc.Scenario(truth=ivsrc.ParameterSet(mass_scale=1.1), duration=1.0)


@pytest.mark.slow
def test_the_table_is_the_same_on_every_executor(case2):
    """Serial, a 2-process pool and a real Dask LocalCluster: identical tables and numbers."""
    texts = {}
    for kind in ("serial", "process", "dask"):
        executor, close = make_executor(kind, 2)
        try:
            result = ivsrc.compare(case2, ("tdc", "sta"), "peak", executor=executor)
        finally:
            close()
        texts[kind] = (result.to_csv(), json.dumps(result.to_dict()["rows"]))
    assert texts["serial"] == texts["process"] == texts["dask"]
    assert texts["serial"][0].count("\n") == 1 + 3


@pytest.mark.parametrize("budget", ["peak", "rms", "noise"])
def test_a_tuned_rival_keeps_ivsrcs_budget_on_every_joint(case2, budget):
    """The kept run spends at most IVSRC's budget (within the tolerance) on each joint."""
    base = case2.run()
    tuning, run = ivsrc.tune(case2, "tdc-pred", budget, baseline=base)
    assert tuning.within_budget
    limit = budget_of(base, budget) * (1.0 + BUDGET_TOLERANCE)
    assert np.all(budget_of(run, budget) <= limit)


def test_the_tuning_keeps_the_best_candidate_inside_the_budget(case2):
    """Among the grid's candidates inside the budget, the kept one deviates least from its ideal."""
    tuning, run = ivsrc.tune(case2, "sta", "peak")
    assert len(tuning.values) == len(TUNING_GRID)
    inside = [k for k, r in enumerate(tuning.ratios) if r <= 1.0 + BUDGET_TOLERANCE]
    assert tuning.chosen in inside
    assert tuning.scores[tuning.chosen] == min(tuning.scores[k] for k in inside)
    assert tuning.scores[tuning.chosen] == pytest.approx(float(np.max(run.max_deviation)))
    assert len(set(tuning.scores)) > 1  # the grid changes something


def test_every_row_is_scored_against_ivsrcs_prediction_made_before_the_motion(case2):
    """'from q_s*' is max |q - q_s*| of IVSRC's promise; a TDC of its own slower pole differs."""
    result = ivsrc.compare(case2, ("tdc",), "peak")
    base = result.results["ivsrc"]
    for row in result.rows:
        run = result.results[row.controller]
        expected = np.degrees(np.max(np.abs(run.theta - base.promised), axis=0))
        assert np.allclose(row.qs_deg, expected, rtol=0, atol=1e-12)
    ivsrc_row = result.rows[0]
    assert ivsrc_row.controller == "ivsrc" and ivsrc_row.own_ideal_deg == ivsrc_row.qs_deg


def test_a_rival_that_cannot_keep_the_budget_says_so(case2):
    """Super-twisting against an IVSRC without switching, on noise: over budget, and says so.

    Pure TDE on the surface chatters less than super-twisting at every grid value, so
    the row keeps the closest candidate and marks it.
    """
    smooth = dataclasses.replace(case2, controller=ivsrc.IVSRCSpec(kx1=0.0, kx2=0.0))
    result = ivsrc.compare(smooth, ("sta",), "noise")
    row, tuning = result.rows[1], result.tunings["sta"]
    assert row.within_budget is False
    assert row.budget_ratio == min(tuning.ratios) > 1.0 + BUDGET_TOLERANCE
    assert "(over budget)" in result.to_markdown()


@pytest.mark.parametrize(("call", "match"), [
    (lambda s: ivsrc.compare(s, ("tdc",), "energy"), "budget"),
    (lambda s: ivsrc.compare(s, ("nope",)), "controllers"),
    (lambda s: ivsrc.compare(s, ("tdc", "tdc")), "given once"),
    (lambda s: ivsrc.compare(dataclasses.replace(s, controller=ivsrc.TDCSpec())), "ivsrc"),
    (lambda s: ivsrc.tune(s, "sta", "peak ").__class__, "budget"),
])
def test_bad_comparisons_are_refused_by_name(case2, call, match):
    """An unknown budget or controller, a repeated name, a scenario not of IVSRC: refused."""
    with pytest.raises(ivsrc.ParameterError, match=match):
        call(case2)


def test_the_command_prints_and_writes_the_table_and_figures(tmp_path, capsys):
    """ivsrc compare --out: exit 0, the table printed, CSV/MD/JSON and three figures written."""
    out = tmp_path / "cmp"
    status = main(["compare", "--mass-error", "0.1", "--controllers",
                   "ivsrc", "tdc", "--executor", "serial", "--no-progress", "--out", str(out)])
    printed = capsys.readouterr().out
    assert status == 0
    assert "| tdc | poles = " in printed
    assert sorted(p.name for p in out.iterdir()) == [
        "chatter.png", "comparison.csv", "comparison.json", "comparison.md", "deviation.png",
        "torque.png"]
    data = json.loads((out / "comparison.json").read_text())
    assert [r["controller"] for r in data["rows"]] == ["ivsrc", "tdc"]
    assert data["budget"] == "peak" and math.isfinite(data["rows"][1]["budget_ratio"])


def test_a_comparison_of_a_motion_cut_short_exits_3(capsys):
    """IVSRC's own run not settled (0.3 s of a 3 s motion): the table, then exit 3 and one line."""
    status = main(["compare", "--duration", "0.3", "--controllers", "tdc", "--no-progress"])
    captured = capsys.readouterr()
    assert status == 3 and "| tdc |" in captured.out
    assert captured.err.count("\n") == 1 and "did not settle" in captured.err


@pytest.mark.parametrize(("argv", "match"), [
    (["--budget", "energy"], "invalid choice"),
    (["--controllers", "tdc", "nope"], "invalid choice"),
    (["--out", "/dev/null"], "--out"),
    (["--executor", "serial", "--workers", "2"], "--workers"),
])
def test_bad_command_lines_exit_2_with_one_line(argv, match, capsys):
    """A bad budget, controller, output folder or executor flag: exit 2, one line naming it."""
    with pytest.raises(SystemExit) as stop:
        status = main(["compare", "--duration", "0.2", *argv])
        raise SystemExit(status)
    err = capsys.readouterr().err.strip().splitlines()
    assert stop.value.code == 2 and len(err) == 1 and match in err[0]


@pytest.mark.parametrize(("call", "match"), [
    (lambda s: ivsrc.tune(s, "ivsrc"), "a rival's name"),
    (lambda s: ivsrc.compare(s, "tdc"), "not one"),
    (lambda s: ivsrc.compare(None), "scenario"),
    (lambda s: ivsrc.compare(s, ["tdc"], executor="process"), "executor"),
    (lambda s: ivsrc.compare(s, ["tdc"], progress=5), "progress"),
    (lambda s: ivsrc.tune(s, "sta", baseline="x"), "baseline"),
    (lambda s: ivsrc.tune(s, "sta", baseline=dataclasses.replace(s, duration=0.5).run()),
     "baseline"),
])
def test_wrong_arguments_are_refused_by_name(case2, call, match):
    """IVSRC as a rival, a string for the list, wrong types, another run as the baseline."""
    with pytest.raises(ivsrc.IvsrcError, match=match):
        call(case2)


def test_a_budget_ivsrc_does_not_spend_is_refused(case2):
    """Under a 0.5 N m limit IVSRC's torque never changes: a noise budget of 0 is refused."""
    limited = dataclasses.replace(case2, duration=0.3,
                                  actuator=ivsrc.TorqueLimitSpec((0.5, 0.5)))
    with pytest.raises(ivsrc.ParameterError, match="budget.*spends on every joint"):
        ivsrc.compare(limited, ("tdc",), "noise")


def test_the_kept_candidate_settles_when_one_inside_the_budget_does(case2):
    """A run cut short deviates little from its ideal, but one that settles is kept over it."""
    from ivsrc.analysis.compare import _pick

    specs = [ivsrc.TDCSpec(poles=6.0), ivsrc.TDCSpec(poles=1.5)]
    settled = dataclasses.replace(case2, duration=1.2, controller=specs[0]).run()
    short = dataclasses.replace(case2, duration=0.05, controller=specs[1]).run()
    assert settled.settled() and not short.settled()
    assert np.max(short.max_deviation) < np.max(settled.max_deviation)
    tuning = _pick("tdc", "poles", specs, [settled, short], np.full(2, np.inf), "peak")
    assert tuning.chosen == 0 and tuning.within_budget


def test_write_refuses_what_is_not_a_folder_of_ours(case2, tmp_path):
    """A symlinked folder, a file, a non-path; a symlink among the files: nothing written."""
    result = ivsrc.compare(case2, ("tdc",), "peak")
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    (tmp_path / "file").write_text("x")
    for folder in (tmp_path / "link", tmp_path / "file", None, ""):
        with pytest.raises(ivsrc.OutputPathError):
            result.write(folder)
    guarded = tmp_path / "guarded"
    guarded.mkdir()
    (guarded / "comparison.md").symlink_to(tmp_path / "file")
    with pytest.raises(ivsrc.OutputPathError):
        result.write(guarded)
    assert sorted(p.name for p in guarded.iterdir()) == ["comparison.md"]
    assert (tmp_path / "file").read_text() == "x" and not list((tmp_path / "real").iterdir())


@pytest.mark.parametrize("case", ["json in out", "json is the scenario", "out holds the input"])
def test_no_output_replaces_an_input_or_another_output(tmp_path, capsys, case):
    """--json inside --out, --json on --scenario, --out over the scenario file: exit 2 first."""
    scenario = tmp_path / "o" / "comparison.json"
    scenario.parent.mkdir()
    ivsrc.write_scenario(ivsrc.Scenario(duration=0.3), scenario)
    before = scenario.read_bytes()
    (tmp_path / "new").mkdir()
    argv = {"json in out": ["--duration", "0.3", "--out", str(tmp_path / "new"), "--json",
                            str(tmp_path / "new" / "comparison.csv")],
            "json is the scenario": ["--scenario", str(scenario), "--json", str(scenario)],
            "out holds the input": ["--scenario", str(scenario), "--out", str(scenario.parent)]}
    status = main(["compare", "--controllers", "tdc", "--no-progress", *argv[case]])
    assert status == 2 and "would be overwritten" in capsys.readouterr().err
    assert scenario.read_bytes() == before and not list((tmp_path / "new").iterdir())


def test_an_infeasible_yardstick_is_refused_as_simulate_refuses_it(capsys):
    """--pole 200 drives IVSRC past the torque limit: exit 2 naming --allow-infeasible."""
    status = main(["compare", "--pole", "200", "--duration", "0.3", "--controllers", "tdc",
                   "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2 and "infeasible motion" in err and "--allow-infeasible" in err


def test_the_json_follows_the_joints_as_given(tmp_path):
    """--joints joint2 joint1: the JSON's per-joint values in that order, as simulate's are."""
    outs = {}
    for name, joints in (("model", []), ("given", ["--joints", "joint2", "joint1",
                                                   "--target-deg", "-60", "90"])):
        path = tmp_path / f"{name}.json"
        assert main(["compare", "--mass-error", "0.1", "--controllers", "tdc", "--no-progress",
                     *joints, "--json", str(path)]) == 0
        outs[name] = json.loads(path.read_text())
    assert outs["given"]["joint_names"] == ["joint2", "joint1"]
    for a, b in zip(outs["model"]["rows"], outs["given"]["rows"], strict=True):
        assert b["qs_deg"] == a["qs_deg"][::-1] and b["peak_torque"] == a["peak_torque"][::-1]

"""``ivsrc simulate``: defaults, JSON output, per-joint flags and bad input."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import interruptible

import ivsrc
from ivsrc.cli import main
from ivsrc.constants import PAPER_H, PAPER_TARGET
from ivsrc.model.robot import example_robot_data_dir


def run_json(tmp_path, *args: str, status: int = 0) -> dict:
    """``ivsrc simulate ARGS --json``: its JSON, after checking the exit status (3: not settled)."""
    out = tmp_path / "out.json"
    assert main(["simulate", *args, "--json", str(out)]) == status
    return json.loads(out.read_text())


def test_defaults_reproduce_paper_case1(tmp_path):
    """Defaults are case 1 on two_link and meet its acceptance numbers."""
    data = run_json(tmp_path)
    assert data["joint_names"] == ["joint1", "joint2"]
    assert data["settings"]["target_deg"] == pytest.approx(np.rad2deg(PAPER_TARGET))
    assert data["settings"]["h"] == PAPER_H and data["settings"]["duration"] == pytest.approx(3.0)
    assert max(data["s0"]) <= 1e-9
    assert max(data["overshoot_deg"]) <= 0.01
    assert max(data["max_deviation_deg"]) <= 0.02


def test_mass_error_flag_case2(tmp_path):
    """--mass-error 0.1 (case 2): deviation <= 0.03 deg and no overshoot."""
    data = run_json(tmp_path, "--mass-error", "0.1")
    assert max(data["max_deviation_deg"]) <= 0.03
    assert max(data["overshoot_deg"]) <= 0.01
    assert data["settings"]["mass_error"] == 0.1


def test_payload_changes_the_plant(tmp_path):
    """--payload 1 puts 1 kg at the tip: the peak torque of joint 1 rises."""
    base = run_json(tmp_path, "--duration", "0.5", status=3)
    loaded = run_json(tmp_path, "--duration", "0.5", "--payload", "1", status=3)
    assert loaded["peak_torque"][0] > base["peak_torque"][0] + 2.0
    assert loaded["settings"]["payload_frame"] == "tip"


def test_per_joint_lists_are_accepted(tmp_path):
    """--pole/--kx1/--kx2/--delta take one value per joint, in joint order."""
    data = run_json(tmp_path, "--pole", "6", "12", "--kx1", "20", "30", "--kx2", "10", "5",
                    "--delta", "0.05", "0.1", "--duration", "0.5", status=3)
    assert data["settings"]["pole"] == [6.0, 12.0]
    assert data["settings"]["kx1"] == [20.0, 30.0]


def test_joint_subset_on_panda(tmp_path):
    """--joints selects a subset; the JSON reports those joints."""
    data = run_json(tmp_path, "--robot", "panda", "--joints", "panda_joint2", "panda_joint4",
                    "--target-deg", "10", "-100", "--duration", "0.5", "--settle-tol", "90")
    assert data["joint_names"] == ["panda_joint2", "panda_joint4"]
    assert data["settings"]["target_deg"] == pytest.approx([10, -100])


UR5_ARM = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
#: Per-joint flags with a different value on each joint, in UR5_ARM's order.
PER_JOINT = {"--target-deg": [10, 20, 30], "--pole": [4, 4.5, 5], "--kx1": [20, 21, 22],
             "--viscous": [0.1, 0.2, 0.3]}
SHUFFLE = [2, 0, 1]


def _ordered_run(tmp_path, capsys, command: str, shuffle: list[int]) -> tuple[dict, list[str]]:
    """``ivsrc COMMAND`` on three UR5 joints in the order ``shuffle``: its JSON and table rows."""
    args = [command, "--robot", "ur5", "--duration", "0.5", "--joints",
            *[UR5_ARM[i] for i in shuffle]]
    for flag, values in PER_JOINT.items():
        args += [flag, *[str(values[i]) for i in shuffle]]
    if command == "design":  # the corners only: the draws' order is test_verify's
        args += ["--samples", "10", "--mass-uncertainty", "0.1", "--verify", "0"]
    out = tmp_path / f"{command}{shuffle}.json"
    capsys.readouterr()
    assert main([*args, "--json", str(out)]) in (0, 3)
    rows = [ln.split()[0] for ln in capsys.readouterr().out.splitlines()
            if ln.split() and ln.split()[0] in UR5_ARM]
    return json.loads(out.read_text()), rows


@pytest.mark.parametrize("command", ["simulate", "check", "design"])
def test_joints_in_any_order(tmp_path, capsys, command):
    """--joints out of URDF order: each value reaches its joint; table and JSON follow the order."""
    plain, plain_rows = _ordered_run(tmp_path, capsys, command, [0, 1, 2])
    shuffled, rows = _ordered_run(tmp_path, capsys, command, SHUFFLE)
    given = [UR5_ARM[i] for i in SHUFFLE]
    assert plain_rows == UR5_ARM and rows == given
    assert shuffled["model_joint_names"] == UR5_ARM
    if command == "check":
        assert [j["name"] for j in shuffled["joints"]] == given
        assert shuffled["joints"] == [plain["joints"][i] for i in SHUFFLE]
        return
    per_joint = [k for k, v in plain.items() if isinstance(v, list) and len(v) == 3
                 and k not in ("corners",)]
    measured = "kx1" if command == "design" else "max_deviation_deg"
    assert {"joint_names", "torque_noise", measured} <= set(per_joint)
    for key in per_joint:
        assert shuffled[key] == [plain[key][i] for i in SHUFFLE], key
    if command == "design":
        assert [j["name"] for j in shuffled["joints"]] == given
        for corner, dev in plain["max_deviation_deg"].items():
            assert shuffled["max_deviation_deg"][corner] == [dev[i] for i in SHUFFLE]
    settings = plain["settings"]
    assert shuffled["settings"]["target_deg"] == [settings["target_deg"][i] for i in SHUFFLE]
    assert shuffled["settings"]["pole"] == [settings["pole"][i] for i in SHUFFLE]


def test_prints_table(capsys):
    """Without --json it prints one row per joint."""
    assert main(["simulate", "--duration", "0.2"]) == 3
    out = capsys.readouterr().out
    assert "joint1" in out and "joint2" in out


BAD = [
    (["--pole", "-6"], "pole must be > 0"),
    (["--pole", "0"], "pole must be > 0"),
    (["--kx1", "-1"], "kx1 must be >= 0"),
    (["--delta", "-0.05"], "delta must be > 0"),
    (["--h", "0"], "h must be > 0"),
    (["--h", "nan"], "h must be finite"),
    (["--duration", "-1"], "duration must be > 0"),
    (["--mass-error", "-1"], "--mass-error must be > -1"),
    (["--payload", "-1"], "payload must be >= 0"),
    (["--target-deg", "90", "0", "0"], r"--target-deg must have shape \(2,\)"),
    (["--target-deg", "90", "nan"], "--target-deg must be finite"),
    (["--kx1", "1", "2", "3"], r"--kx1 must have shape \(2,\)"),
    (["--robot", "nope"], "robot must be a URDF path or one of"),
    (["--robot", "/no/such.urdf"], "does not exist"),
    (["--robot", "ur5", "--joints", "elbow"], "'elbow' is not in the model"),
    (["--payload", "1", "--payload-frame", "hand"], "--payload-frame must be a frame"),
    (["--json", "/no/such/dir/x.json"], "--json must be a writable file path"),
    (["--h", "abc"], "invalid float value"),
]


def exit_code(argv: list[str]) -> int:
    """main()'s status, whether returned or raised by argparse as SystemExit."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


@pytest.mark.parametrize("args,message", BAD)
def test_bad_input_exits_2_with_one_line(args, message, capsys):
    """Bad input prints one line naming the parameter to stderr and exits 2."""
    assert exit_code(["simulate", *args]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert re.search(message, lines[0]), lines[0]


@pytest.mark.parametrize("args", [["--pole", "-6"], ["--robot", "nope"], ["--h", "abc"]])
def test_process_prints_no_traceback(args):
    """As a process, bad input exits 2 with one stderr line and no traceback."""
    proc = subprocess.run([sys.executable, "-m", "ivsrc", "simulate", *args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("flag", ["--json", "--record"])
def test_unwritable_output_fails_before_simulating(tmp_path, monkeypatch, flag):
    """An output into a missing folder fails before the simulation is even built."""
    import ivsrc.cli.simulate

    def no_scenario(*args, **kwargs):
        raise AssertionError("read the scenario before checking the output path")

    monkeypatch.setattr(ivsrc.cli.simulate, "read", no_scenario)
    assert main(["simulate", flag, str(tmp_path / "a" / "b.out")]) == 2


def test_json_matches_python_api(tmp_path, two_link, paper_controller):
    """The CLI's deviation equals the library's on the same scenario."""
    import ivsrc

    data = run_json(tmp_path, "--duration", "1", status=3)
    res = ivsrc.simulate(ivsrc.PinocchioPlant(two_link), paper_controller(two_link), [0.0, 0.0],
                         1.0)
    np.testing.assert_allclose(data["max_deviation_deg"], np.rad2deg(res.max_deviation))


def design_json(tmp_path, *args: str) -> tuple[int, dict]:
    out = tmp_path / "design.json"
    code = main(["design", *args, "--json", str(out)])
    return code, json.loads(out.read_text())


def test_design_without_robot_has_documented_keys(tmp_path):
    """ivsrc design --json holds the theorems' numbers under the documented keys."""
    code, data = design_json(tmp_path, "--kappa", "2.715")
    assert code == 0
    for key in ("K", "kappa", "eps1_over_gamma", "eps2_over_gamma", "gamma",
                "tight_eps1_over_gamma", "eta", "alpha1", "beta1", "condition_39",
                "sampled_loop_ok"):
        assert key in data
    assert data["K"] == pytest.approx(4.18, abs=0.005)
    assert round(data["eta"], 4) == 0.0371
    assert data["condition_39"] is True and data["sampled_loop_ok"] is True
    assert data["tight_eps1_over_gamma"] == pytest.approx(2 / (np.e * 6))


def test_design_sampled_loop_flag_follows_h(tmp_path):
    """h (kx1 + kx2/delta) = 0.01 * 220 = 2.2 > 2: the sampled loop is reported unstable."""
    _, data = design_json(tmp_path, "--h", "0.01")
    assert data["sampled_loop_ok"] is False


@pytest.mark.slow
def test_design_for_robot_then_simulate_case3(tmp_path):
    """Designed gains (0.2 deg, 10 %, 1 kg) fed to ivsrc simulate keep case 3 within 0.2 deg.

    Case 3 is a corner of the box, so the corners suffice (--verify 0: the draws are
    test_verify's).
    """
    code, data = design_json(tmp_path, "--robot", "two_link", "--mass-uncertainty", "0.1",
                             "--payload", "1", "--epsilon1-deg", "0.2", "--samples", "50",
                             "--verify", "0")
    assert code == 0 and data["ok"]
    assert data["sampled_loop_ok"] and data["observer_ok"]
    assert isinstance(data["certified"], bool)
    gains = [str(x) for k in ("kx1", "kx2", "delta") for x in data[k]]
    sim = run_json(tmp_path, "--mass-error", "0.1", "--payload", "1",
                   "--kx1", *gains[0:2], "--kx2", *gains[2:4], "--delta", *gains[4:6])
    assert max(sim["max_deviation_deg"]) <= 0.2


def test_design_without_solution_exits_1(tmp_path, capsys):
    """No gains for 0.01 deg under a 1 kg payload: exit status 1 and the reason printed."""
    code, data = design_json(tmp_path, "--robot", "two_link", "--payload", "1", "1",
                             "--epsilon1-deg", "0.01", "--duration", "1", "--samples", "10")
    assert code == 1 and data["ok"] is False and data["kx1"] is None
    assert "no design" in capsys.readouterr().out


DESIGN_BAD = [
    (["--kappa", "7"], "kappa must be < 6"),
    (["--epsilon1-deg", "0"], "--epsilon1-deg must be > 0"),
    (["--N", "-1"], "N must be >= 0"),
    (["--pole", "6", "8"], r"--pole must have shape \(1,\)"),
    (["--robot", "two_link", "--mass-uncertainty", "0.1", "0.2", "0.3"],
     r"--mass-uncertainty must have shape \(2,\)"),
    (["--robot", "two_link", "--payload", "-1"], "payload must be >= 0"),
]


@pytest.mark.parametrize("args,message", DESIGN_BAD)
def test_design_bad_input_exits_2(args, message, capsys):
    """Bad design input: one line naming the parameter, exit status 2."""
    assert exit_code(["design", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert re.search(message, err[0]), err[0]


def test_library_parameter_is_named_as_its_flag(tmp_path, capsys):
    """The library names ``out``; the CLI's line names the flag ``--out`` instead."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = exit_code(["reproduce", "--out", str(blocker / "sub"), "--no-design",
                      "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("ivsrc: error: --out must be a writable folder"), err[0]


LIMIT_BAD = [
    (["--torque-limit", "-1"], r"--torque-limit must be > 0 \[N m\], got -1.0"),
    (["--torque-limit", "nan"], "--torque-limit must be finite"),
    (["--torque-limit", "1", "2", "3"], r"--torque-limit must have shape \(2,\)"),
    (["--torque-limit", "5", "--no-torque-limit"], "not allowed with argument --torque-limit"),
]


@pytest.mark.parametrize("args,message", LIMIT_BAD)
@pytest.mark.parametrize("command", ["simulate", "check"])
def test_bad_torque_limit_exits_2_naming_the_flag(command, args, message, capsys):
    """A negative, non-finite, wrong-length or contradictory torque limit: one line, exit 2."""
    assert exit_code([command, *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(message, err[0]), err


def test_infeasible_motion_is_refused_before_it_runs(tmp_path, capsys):
    """|tau| <= 5 N m cannot lift the paper's arm: refused before it runs.

    Exit 2, one line naming joint, limit, value and time; no JSON, as nothing ran.
    """
    out = tmp_path / "r.json"
    assert exit_code(["simulate", "--torque-limit", "5", "5", "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert re.search(r"infeasible motion: joint joint1: predicted torque [\d.]+ N m against the "
                     r"limit 5 N m \(\d+% of it\) at t = [\d.]+ s", err[0]), err[0]
    assert not out.exists()


def test_allow_infeasible_runs_within_the_limits(tmp_path):
    """--allow-infeasible runs it: the torque stays within the limit, the JSON says how often."""
    data = run_json(tmp_path, "--torque-limit", "5", "5", "--allow-infeasible")
    assert max(data["peak_torque"]) <= 5.0
    assert data["peak_torque_over_limit"][0] == pytest.approx(1.0)
    assert 0 < data["saturated_fraction"][0] < 1
    assert data["settings"]["torque_limit"] == [5.0, 5.0]


def test_default_limits_are_the_urdfs_and_unreached(tmp_path):
    """By default the URDF's 50 N m apply; the paper's case 1 stays under them, unsaturated."""
    data = run_json(tmp_path)
    assert data["settings"]["torque_limit"] == [50.0, 50.0]
    assert data["saturated_fraction"] == [0.0, 0.0] and data["prediction_segments"] == [1, 1]
    assert data["peak_torque_over_limit"] == pytest.approx(np.array(data["peak_torque"]) / 50)


def test_check_exits_1_on_an_infeasible_motion_and_writes_json(tmp_path, capsys):
    """ivsrc check prints a margins table, exits 1 when a limit is exceeded, writes --json."""
    out = tmp_path / "check.json"
    assert exit_code(["check", "--torque-limit", "12", "5", "--mass-uncertainty", "0.1",
                      "--payload", "1", "--json", str(out)]) == 1
    text = capsys.readouterr().out
    assert "infeasible: joint joint1: predicted torque" in text
    data = json.loads(out.read_text())
    assert data["ok"] is False and data["worst"]["joint"] == "joint1"
    assert data["joints"][0]["torque"]["ratio"] > 1
    assert exit_code(["check"]) == 0


@pytest.mark.slow
def test_design_fit_limits_keeps_the_margin(tmp_path, capsys):
    """--fit-limits on case 3 under (15, 6) N m keeps 10 % of the limits, and designs gains.

    Both the predicted and the simulated torque keep the margin at the fitted poles (the
    gains designed on the corners: --verify 0, the draws are test_verify's).
    """
    out = tmp_path / "d.json"
    code = exit_code(["design", "--robot", "two_link", "--torque-limit", "15", "6",
                      "--mass-uncertainty", "0.1", "--payload", "1", "--fit-limits",
                      "--verify", "0", "--json", str(out)])
    data = json.loads(out.read_text())
    fit = data["fit"]
    assert code == 0 and data["ok"] and fit["ok"] and "torque" in fit["binding"]
    assert fit["check"]["worst"]["ratio"] <= 0.9 and fit["simulated_peak_over_limit"] <= 0.9
    assert data["settings"]["pole"] == fit["poles"]
    assert "fitted double poles" in capsys.readouterr().out


def test_design_fit_limits_without_a_feasible_pole_exits_1(capsys):
    """A target beyond joint1's range: no pole helps; exit 1 naming the joint and the limit."""
    assert exit_code(["design", "--robot", "two_link", "--target-deg", "200", "0",
                      "--fit-limits", "--allow-outside-limits"]) == 1
    text = capsys.readouterr().out
    assert "no feasible surface" in text and "joint joint1: predicted position" in text


def test_fit_limits_on_a_robot_without_limits_exits_2(capsys):
    """No position, velocity or effort limit anywhere and none given: one line, exit 2."""
    urdf = (example_robot_data_dir() / "example-robot-data" / "robots" /
            "double_pendulum_description/urdf/double_pendulum_continuous.urdf")
    assert exit_code(["design", "--robot", str(urdf), "--target-deg", "10", "10",
                      "--fit-limits"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ivsrc: error: --fit-limits must be used on a")


TRACK_BAD = [
    (["--via-deg", "90", "0", "0"], r"--via-deg must have shape \(2,\)"),
    (["--via-deg", "90", "-60"], "--via-deg must be given with --segment-time S"),
    (["--via-deg", "90", "-60", "--segment-time", "0"], "--segment-time must be >= 1e-06"),
    (["--via-deg", "90", "inf", "--segment-time", "1"], "--via-deg must be finite"),
    (["--via-deg", "90", "-60", "--limits", "--max-acc", "0"], "--max-acc must be > 0"),
    (["--sine-deg", "20", "--sine-hz", "0"], "--sine-hz must be > 0"),
    (["--via-deg", "200", "0", "--segment-time", "1"],
     r"reference \(--via-deg, --target-deg, --sine-deg\) must be inside joint joint1's URDF "
     r"range \[-180, 180\] \(at t = 0.765 s\)"),
    (["--via-deg", "200", "0", "--segment-time", "1", "--allow-outside-limits"],
     "infeasible motion: joint joint1: predicted position"),
]


@pytest.mark.parametrize("args,message", TRACK_BAD)
def test_bad_reference_flags_exit_2_naming_the_flag(args, message, capsys):
    """Waypoints of the wrong size, without timing, bad times or limits, out of range: exit 2."""
    assert exit_code(["simulate", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(message, err[0]), err


def test_tracking_run_reports_tracking_metrics(tmp_path):
    """A quintic to (90, -60) deg in 1 s plus a sine: the JSON has max |q - q_d| and the limits."""
    data = run_json(tmp_path, "--h", "0.001", "--duration", "2", "--via-deg", "90", "-60",
                    "--segment-time", "1", "--sine-deg", "20")
    assert max(data["max_deviation_deg"]) < 0.02
    assert len(data["max_tracking_error_deg"]) == 2
    assert data["settings"]["reference"] == "SumReference"
    assert data["settings"]["reference_within_limits"] is True


@pytest.mark.parametrize("args,message", [
    (["--segment-time", "1", "--limits", "--via-deg", "10", "10"],
     "--segment-time must be left out with --limits"),
    (["--limits"], "--limits must be given with --via-deg"),
    (["--segment-time", "1"], "--segment-time must be given with --via-deg"),
    (["--via-deg", "10", "10", "--limits", "--max-vel", "0"], "--max-vel must be > 0"),
])
def test_contradictory_or_orphan_timing_flags_exit_2(args, message, capsys):
    """Two timings at once, or a timing without waypoints, is refused rather than ignored."""
    assert exit_code(["simulate", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


REAL_BAD = [
    (["design", "--robot", "two_link", "--workers", "2"],
     "--workers must be given with --executor process or dask"),
    (["design", "--robot", "two_link", "--dask", "local"],
     "--dask must be given with --executor dask"),
    (["design", "--executor", "process"], "--executor must be used with --robot"),
    (["simulate", "--plant", "mujoco", "--friction-model", "tanh"],
     "--friction-model must be left out with --plant mujoco"),
    (["simulate", "--viscous", "-1"], "--viscous must be >= 0"),
    (["simulate", "--coulomb", "1", "2", "3"], r"--coulomb must have shape \(2,\)"),
    (["simulate", "--armature", "nan"], "--armature must be finite"),
    (["simulate", "--friction-model", "tanh", "--coulomb-velocity", "0"],
     "--coulomb-velocity must be > 0"),
    (["simulate", "--payload-at", "5", "1"], r"--payload-at T must be in \(0, 3\)"),
    (["simulate", "--payload-at", "1", "-1"], "--payload-at KG must be >= 0"),
    (["simulate", "--payload-at", "1", "1", "--payload-at", "1", "0"], "one change per time"),
    (["simulate", "--encoder-counts", "0"], "--encoder-counts must be >= 1"),
    (["simulate", "--noise-q", "-1"], "--noise-q must be >= 0"),
    (["simulate", "--velocity", "difference", "--noise-v", "0.1"],
     "--noise-v must be 0 with velocity='difference'"),
    (["simulate", "--dropout", "1"], r"--dropout must be in \[0, 1\)"),
    (["simulate", "--delay-samples", "-1"], "--delay-samples must be an integer >= 0"),
    (["simulate", "--seed", "-1"], "--seed must be an integer >= 0"),
    (["simulate", "--observer-bandwidth", "5"],
     "--observer-bandwidth must be given with --observer filtered"),
    (["simulate", "--observer", "filtered", "--observer-bandwidth", "0"],
     "--observer-bandwidth must be > 0"),
    (["simulate", "--observer", "filtered", "--disturbance-bandwidth", "-2"],
     "--disturbance-bandwidth must be > 0"),
    (["simulate", "--velocity", "guess"], "invalid choice"),
    (["design", "--robot", "two_link", "--armature", "0.1"], "--armature must be left out"),
    (["check", "--viscous", "-0.5"], "--viscous must be >= 0"),
]


@pytest.mark.parametrize("args,message", REAL_BAD)
def test_bad_friction_sensor_and_observer_flags_exit_2(args, message, capsys):
    """Bad friction, schedule, sensor and observer flags: one line naming the flag, exit 2."""
    assert exit_code(args) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert re.search(message, lines[0]), lines[0]


def test_friction_and_sensor_settings_reach_the_json(tmp_path):
    """--coulomb/--viscous/--encoder-counts are recorded and torque_noise is reported."""
    data = run_json(tmp_path, "--duration", "0.3", "--coulomb", "1", "--viscous", "0.5",
                    "--encoder-counts", "131072", "--velocity", "difference", status=3)
    s = data["settings"]
    assert s["coulomb"] == [1.0, 1.0] and s["viscous"] == [0.5, 0.5]
    assert s["sensor"]["velocity"] == "difference"
    assert s["friction_model"] == "exact" and s["plant_substeps"] == 1
    assert len(data["torque_noise"]) == 2 and min(data["torque_noise"]) > 0


def test_filtered_observer_flag_lowers_the_reported_torque_noise(tmp_path):
    """--observer filtered on the encoder: joint 1's torque_noise drops below 0.5 N m."""
    common = ["--mass-error", "0.1", "--h", "0.001", "--duration", "2", "--encoder-counts",
              "131072", "--velocity", "difference"]
    paper = run_json(tmp_path, *common)
    filtered = run_json(tmp_path, *common, "--observer", "filtered")
    assert paper["torque_noise"][0] > 3.0 > 0.5 > filtered["torque_noise"][0]
    assert filtered["settings"]["observer"]["bandwidth"] == 20.0


def test_payload_at_changes_the_arm_mid_motion(tmp_path):
    """--payload-at 0.5 1: the unknown kilogram makes link 2 stray over 10x further."""
    base = run_json(tmp_path, "--duration", "1", status=3)
    picked = run_json(tmp_path, "--duration", "1", "--payload-at", "0.5", "1", status=3)
    assert picked["max_deviation_deg"][1] > 10 * base["max_deviation_deg"][1]
    assert picked["settings"]["payload_at"] == [[0.5, 1.0]]


def test_design_puts_friction_in_the_box(tmp_path):
    """design --coulomb 1: every corner is simulated without and with the friction."""
    out = tmp_path / "d.json"
    status = main(["design", "--robot", "two_link", "--mass-uncertainty", "0.1", "--coulomb", "1",
                   "--duration", "1", "--verify", "0", "--json", str(out)])
    data = json.loads(out.read_text())
    assert status == 0 and len(data["corners"]) == 6
    assert sum("friction=max" in c for c in data["corners"]) == 3
    assert data["noise_gain"]["per_joint_velocity"][0] > 0


def test_a_run_that_does_not_settle_exits_3_with_one_line(tmp_path, capsys):
    """0.2 s of a 3 s move: the table and JSON, then one line naming the joint, exit 3."""
    data = run_json(tmp_path, "--duration", "0.2", status=3)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ivsrc: not settled: joint joint1 ends")
    assert data["settled"] is False and data["settle_tolerance_deg"][0] == pytest.approx(0.9)


def test_settle_tolerance_flag_decides_what_settled_means(tmp_path):
    """The 1 s run stops 1.56 deg short on joint 1: --settle-tol 2 accepts it, exit 0."""
    data = run_json(tmp_path, "--duration", "1", "--settle-tol", "2", status=0)
    assert data["settled"] is True and data["settle_tolerance_deg"] == [2.0, 2.0]


def test_divergence_exits_3_naming_the_joint(capsys):
    """A sample time far too long for the gains: exit 3, one line saying which joint and when."""
    assert main(["simulate", "--h", "0.05", "--kx1", "2000", "--allow-infeasible"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    errors = [ln for ln in err if ln.startswith("ivsrc: error:")]
    assert len(errors) == 1 and re.search(r"diverged: joint joint\d became non-finite at t = ",
                                          errors[0]), err
    assert err[0].startswith("ivsrc: warning: the sampled loop is unstable")  # said before


@pytest.fixture(scope="module")
def warm_command():
    """Run the command once, so bytecode and compiled kernels are cached before a test times it.

    In a new environment the first run spends seconds compiling; a library import there may
    swallow a KeyboardInterrupt (its own bare except), which no handler of ours can see.
    """
    subprocess.run([sys.executable, "-m", "ivsrc", "simulate", "--duration", "0.05"],
                   capture_output=True, timeout=600, check=False)


@pytest.mark.slow
def test_ctrl_c_exits_130_with_one_line_and_no_partial_file(tmp_path, warm_command):
    """SIGINT during a long run: exit 130, one line on stderr, no JSON (whole or nothing)."""
    import signal
    import time

    import psutil

    out = tmp_path / "r.json"
    proc = subprocess.Popen([sys.executable, "-m", "ivsrc", "simulate", "--duration", "600",
                             "--allow-infeasible", "--json", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible)
    # Past the imports and into the simulation however loaded the machine is: the
    # process has run for 4 s of CPU time (imports and kernel loading take about 2).
    child = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    while child.cpu_times().user < 4.0 and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["ivsrc: interrupted"]
    assert not out.exists() and not list(tmp_path.iterdir())


def test_entry_point_exit_status_is_the_clis():
    """The entry point's Ctrl-C status is the CLI's."""
    from ivsrc.__main__ import INTERRUPTED
    from ivsrc.cli import EXIT_INTERRUPTED

    assert INTERRUPTED == EXIT_INTERRUPTED


SLIDER = """<robot name="slider">
  <link name="base"/>
  <link name="carriage"><inertial><mass value="2.0"/><origin xyz="0 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><mass value="1.0"/><origin xyz="0.2 0 0"/>
    <inertia ixx="0.005" iyy="0.005" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="carriage"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="500" velocity="2"/></joint>
  <joint name="turn" type="revolute"><parent link="carriage"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="5"/></joint>
</robot>"""


def test_prismatic_joints_take_and_report_metres(tmp_path, capsys):
    """A slider: --target-deg 0.1 30 moves 0.1 m and 30 deg; JSON and table say which is which."""
    urdf = tmp_path / "slider.urdf"
    urdf.write_text(SLIDER)
    data = run_json(tmp_path, "--robot", str(urdf), "--target-deg", "0.1", "30",
                    "--q0-deg", "0", "0")
    assert data["units"] == ["m", "deg"]
    assert data["settings"]["target_deg"] == pytest.approx([0.1, 30.0])
    assert data["final_error_deg"][0] < 1e-4  # [m]
    assert data["settle_tolerance_deg"][0] == pytest.approx(1e-3)  # 1 % of the 0.1 m move
    assert "prismatic joints lift in m" in capsys.readouterr().out


def test_long_sample_time_warns_before_running(tmp_path, capsys):
    """--h 0.05 with the paper's gains: one warning line on stderr and in the JSON, then the run."""
    out = tmp_path / "w.json"
    code = main(["simulate", "--h", "0.05", "--json", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code in (0, 3)
    assert len(err) >= 1 and re.match(r"ivsrc: warning: the sampled loop is unstable: h \(kx1 "
                                      r"\+ kx2/delta\) = 11 on joint joint1", err[0]), err
    loop = json.loads(out.read_text())["settings"]["sampled_loop"]
    assert loop["analysed"] and not loop["ok"] and loop["warning"] in err[0]


def test_strict_refuses_what_it_would_warn_of(tmp_path, capsys):
    """--strict turns the sampled-loop warning into exit 2, one line, nothing written."""
    out = tmp_path / "w.json"
    assert main(["simulate", "--h", "0.05", "--strict", "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.match(r"ivsrc: error: --h must be a sample time the gains are "
                                      r"stable at \(--strict\)", err[0]), err
    assert not out.exists()


def test_paper_defaults_do_not_warn(capsys):
    """The paper's h and gains (h ks = 0.44 of the limit 1.976): no warning."""
    assert main(["simulate", "--duration", "0.3", "--strict"]) == 3  # too short to settle
    assert "warning" not in capsys.readouterr().err


def test_gains_near_the_limit_warn(capsys):
    """h (Kp + ks) at 95 % of 4/rho - 2: the warning says the margin is under 10 %."""
    ks = 0.95 * (2.0 - PAPER_H * 12.0) / PAPER_H
    main(["simulate", "--duration", "0.3", "--kx1", f"{ks - 200.0:.6f}", "--allow-infeasible"])
    err = capsys.readouterr().err
    assert "ivsrc: warning: the sampled loop is within 10% of its stability limit" in err


def test_no_stable_slope_still_writes_valid_json(tmp_path, capsys):
    """One sample of delay at rho = 1 (no stable slope): a warning, exit 3, valid JSON."""
    out = tmp_path / "d.json"
    assert main(["simulate", "--delay-samples", "1", "--duration", "0.5", "--json",
                 str(out)]) == 3
    assert "unstable at every switching slope" in capsys.readouterr().err
    loop = json.loads(out.read_text())["settings"]["sampled_loop"]
    assert loop["limit"] == [0.0, 0.0] and not loop["ok"] and loop["radius"] > 1.0


@pytest.mark.parametrize("mass_error,code", [("-0.3", 2), ("0.3", 0)])
def test_warning_uses_the_simulated_arms_inertia(capsys, mass_error, code):
    """h = 5 / 9 ms: rho = 1/0.7 flips (refused under --strict), rho = 1/1.3 is stable."""
    h = "0.005" if mass_error == "-0.3" else "0.009"
    assert main(["simulate", "--h", h, "--mass-error", mass_error, "--strict",
                 "--duration", "2"]) == code
    err = capsys.readouterr().err
    assert ("rho in [1.43, 1.43]" in err) == (code == 2)


def test_differenced_velocity_is_not_analysed(tmp_path):
    """--velocity difference adds a lag the check does not model: the JSON says so."""
    out = tmp_path / "v.json"
    main(["simulate", "--velocity", "difference", "--duration", "0.3", "--json", str(out)])
    loop = json.loads(out.read_text())["settings"]["sampled_loop"]
    assert loop == {"analysed": False, "why": "a differenced velocity adds a lag the check "
                    "does not model", "warning": None}


def test_theorems_without_an_invariant_interval_certify_nothing(tmp_path):
    """design --h 0.2 (h kx1 = 4): no invariant interval; exit 0, certified false, no bound."""
    out = tmp_path / "t.json"
    assert main(["design", "--h", "0.2", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["certified"] is False and data["certified_eps1_deg"] is None
    assert data["sampled_eta"] is None and data["sampled_loop_ok"] is False


def test_a_broken_promise_exits_3_and_says_so(tmp_path, capsys):
    """--epsilon1-deg: the JSON's promise block; kept: exit 0, broken (case 3): exit 3."""
    kept = tmp_path / "kept.json"
    assert main(["simulate", "--epsilon1-deg", "0.2", "--json", str(kept)]) == 0
    assert json.loads(kept.read_text())["promise"]["kept"] is True
    assert "promise kept" in capsys.readouterr().out
    broken = tmp_path / "broken.json"
    assert main(["simulate", "--mass-error", "0.1", "--payload", "1", "--epsilon1-deg", "0.2",
                 "--json", str(broken)]) == 3
    promise = json.loads(broken.read_text())["promise"]
    assert not promise["kept"] and promise["worst_joint"] == "joint2"
    captured = capsys.readouterr()
    assert "promise broken: joint2 strays 1.442 deg" in captured.out
    assert captured.err.strip() == "ivsrc: promise broken (see above)"


def test_a_run_limited_to_its_end_says_so_instead_of_scoring_nothing(capsys):
    """1 N m drives against gravity: limited to the last sample, so no after-limits score."""
    assert main(["simulate", "--duration", "0.3", "--torque-limit", "1", "1",
                 "--allow-infeasible"]) == 3
    out = capsys.readouterr().out
    assert "torque limited to the end of the run (t = 0.300 s)" in out
    assert "torque limited until" not in out


@pytest.mark.parametrize("command", ["simulate", "check"])
def test_json_on_the_scenario_file_is_refused_before_the_run(tmp_path, capsys, command):
    """--json naming the --scenario file would replace the input: exit 2, the file intact."""
    path = tmp_path / "s.toml"
    ivsrc.write_scenario(ivsrc.Scenario(duration=0.2), path)
    before = path.read_bytes()
    assert main([command, "--scenario", str(path), "--json", str(path)]) == 2
    assert "would be overwritten" in capsys.readouterr().err and path.read_bytes() == before


WARNING_REFERENCE = '''
from dataclasses import dataclass
import numpy as np
from ivsrc import Reference, ReferenceSample


@dataclass(frozen=True, eq=False)
class Overflowing(Reference):
    """Holds the start; overflows a float (numpy's RuntimeWarning) on every call."""

    n: int = 2

    def at(self, t):
        big = np.float64(1e308) * np.float64(10.0)
        return ReferenceSample(np.zeros(2) * (big > 0), np.zeros(2), np.zeros(2))
'''


def test_a_numpy_warning_during_a_run_is_one_line_of_ours(tmp_path, capfd):
    """A user's part that overflows: no Python warning block on stderr, one ivsrc line per kind.

    Run in a fresh interpreter so that stderr is exactly what a user sees.
    """
    (tmp_path / "overflowing.py").write_text(WARNING_REFERENCE)
    (tmp_path / "run.toml").write_text('duration = 0.1\n[reference]\nkind = '
                                       '"overflowing:Overflowing"\n')
    proc = subprocess.run([sys.executable, "-m", "ivsrc", "simulate", "--scenario",
                           str(tmp_path / "run.toml")], capture_output=True, text=True,
                          timeout=120)
    lines = proc.stderr.strip().splitlines()
    said = [ln for ln in lines if "overflow" in ln]
    assert len(said) == 1, lines
    assert said[0].startswith("ivsrc: warning: overflow encountered")
    assert "RuntimeWarning" in said[0]
    assert not any("Warning:" in ln and not ln.startswith("ivsrc:") for ln in lines), lines
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("motion, end", [
    (["--via-deg", "10", "10", "--segment-time", "10"], "10"),
    (["--via-deg", "10", "10", "--limits", "--max-vel", "0.05"], r"\d+\.\d+"),
])
def test_a_run_cut_short_by_duration_exits_3_saying_so(tmp_path, motion, end, capsys):
    """A motion longer than --duration: exit 3, one line naming both ends, errors to the goal."""
    code = main(["simulate", "--duration", "1", *motion, "--json", str(tmp_path / "o.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3 and len(err) == 1, err
    assert re.fullmatch(rf"ivsrc: cut short: the run ends at t = 1 s, before its reference "
                        rf"does \(t = {end} s\).*a --duration of at least {end} s .*", err[0])
    data = json.loads((tmp_path / "o.json").read_text())
    assert min(data["final_error_deg"]) > 5.0 and data["settled"] is False  # 10 deg to go


def test_a_run_that_lets_the_motion_finish_exits_0(capsys):
    """The same waypoint with time to spare: no cut-short line, exit 0."""
    code = main(["simulate", "--duration", "2", "--via-deg", "10", "10", "--segment-time", "1"])
    assert code == 0 and "cut short" not in capsys.readouterr().err

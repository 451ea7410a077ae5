"""The command line's first contact: usage, --version, plain help, and refusals before work."""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from ivsrc._parser import GAIN_HELP, build_parser
from ivsrc.cli import main
from ivsrc.constants import PAPER_GRAVITY, PAPER_TARGET
from ivsrc.model.robot import STANDARD_GRAVITY

COMMANDS = ("simulate", "design", "check", "reproduce", "sweep")
#: Modules a parse must not import (each costs a tenth of a second or more cold).
HEAVY = ("numpy", "scipy", "numba", "pinocchio", "meshcat", "matplotlib")
#: The bundled two-link URDF, as a path (not the registry name).
TWO_LINK_PATH = "urdf/two_link.urdf"


def ivsrc(*args: str) -> subprocess.CompletedProcess[str]:
    """The installed entry point, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "ivsrc", *args], capture_output=True,
                          text=True, timeout=120)


def test_bare_ivsrc_prints_the_usage_and_every_command_and_exits_2():
    """A bare ``ivsrc`` names no command: it prints the usage and the commands, exit 2."""
    run = ivsrc()
    assert run.returncode == 2
    assert run.stderr.startswith("usage: ivsrc")
    assert all(f"    {c}" in run.stderr for c in COMMANDS), run.stderr
    assert run.stderr.strip().splitlines()[-1].startswith("ivsrc: error: name a command")


def test_version_prints_the_installed_version():
    """``ivsrc --version`` prints the distribution's version and exits 0."""
    run = ivsrc("--version")
    assert run.returncode == 0
    assert run.stdout.strip() == f"ivsrc {importlib.metadata.version('ivsrc')}"


@pytest.mark.parametrize("argv", [["--help"], ["--version"], *[[c, "--help"] for c in COMMANDS],
                                  ["simulate", "--no-such-flag"]])
def test_parsing_imports_nothing_heavy(argv):
    """Help, version and a bad flag answer before numpy, SciPy, numba or Pinocchio load."""
    code = ("import sys\nfrom ivsrc.__main__ import run\n"
            f"sys.argv = ['ivsrc', *{argv!r}]\n"
            "try:\n    run()\nexcept SystemExit:\n    pass\n"
            f"print('LOADED', [m for m in {HEAVY!r} if m in sys.modules], file=sys.stderr)\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert run.stderr.strip().splitlines()[-1] == "LOADED []", run.stderr


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_is_plain_text(command):
    """No reStructuredText markup (double backticks, :func:) in any --help."""
    parser = build_parser()
    text = parser.format_help() if command is None else \
        parser._subparsers._group_actions[0].choices[command].format_help()
    assert "``" not in text and ":func:" not in text and ":class:" not in text


def test_top_help_points_to_the_design_guide():
    """``ivsrc --help`` says where the gains are explained (docs/design.md)."""
    assert "docs/design.md" in build_parser().format_help()


@pytest.mark.parametrize("command", ["simulate", "design", "check", "sweep"])
def test_each_gain_says_what_it_does(command):
    """Every gain flag's help line carries its one-line role, not only its unit."""
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    helps = {a.option_strings[0]: a.help for a in sub._actions if a.option_strings}
    for gain, role in GAIN_HELP.items():
        assert role in helps[f"--{gain}"]


@pytest.mark.parametrize("command", ["simulate", "design", "check", "sweep"])
@pytest.mark.parametrize("robot", ["panda", "ur5", TWO_LINK_PATH])
def test_a_robot_other_than_the_papers_needs_a_motion(command, robot, tmp_path, capsys):
    """Without --target-deg (or waypoints, or a sine) every robot but two_link exits 2."""
    extra = ["--out", str(tmp_path / "s"), "--mass-uncertainty", "0.1"] if command == "sweep" \
        else []
    assert main([command, "--robot", robot, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ivsrc: error: --target-deg is needed: {robot} has no default motion "
                   "(only two_link has one, the paper's); give --target-deg, --via-deg "
                   "waypoints or a --sine-deg scan"]
    assert not (tmp_path / "s").exists()


def test_a_sine_or_waypoints_is_a_motion(tmp_path, capsys):
    """--sine-deg alone is an explicit motion on a robot without a default one."""
    out = tmp_path / "sine.json"
    assert main(["simulate", "--robot", TWO_LINK_PATH, "--sine-deg", "5", "--duration", "0.3",
                 "--settle-tol", "10", "--json", str(out)]) == 0
    assert "tracking SumReference" in capsys.readouterr().out


def test_a_path_loads_like_any_urdf_and_the_name_gets_the_papers_defaults(tmp_path, capsys):
    """two_link by name: the paper's motion and 9.8 m/s^2; by path: 9.81 and its own motion."""
    by_name, by_path = tmp_path / "name.json", tmp_path / "path.json"
    assert main(["simulate", "--duration", "0.2", "--settle-tol", "90",
                 "--json", str(by_name)]) == 0
    paper = [f"{math.degrees(q):g}" for q in PAPER_TARGET]
    assert main(["simulate", "--robot", TWO_LINK_PATH, "--target-deg", *paper,
                 "--duration", "0.2", "--settle-tol", "90", "--json", str(by_path)]) == 0
    name, path = (json.loads(p.read_text())["settings"] for p in (by_name, by_path))
    assert name["target_deg"] == path["target_deg"] == pytest.approx(np.degrees(PAPER_TARGET))
    assert (name["gravity"], path["gravity"]) == (PAPER_GRAVITY, STANDARD_GRAVITY)


@pytest.mark.parametrize("flag", ["--q0-deg", "--target-deg"])
def test_one_position_is_broadcast_to_every_joint(flag, tmp_path, capsys):
    """``--target-deg 45`` (or ``--q0-deg 5``) sets every joint, as the README says."""
    out = tmp_path / "one.json"
    assert main(["simulate", flag, "5", "--duration", "0.2", "--settle-tol", "90",
                 "--json", str(out)]) == 0
    key = "q0_deg" if flag == "--q0-deg" else "target_deg"
    assert json.loads(out.read_text())["settings"][key] == pytest.approx([5.0, 5.0])


@pytest.mark.parametrize("command", ["design", "check", "sweep"])
def test_mass_error_where_a_box_is_meant_names_mass_uncertainty(command, capsys):
    """--mass-error means one true error (simulate); a box command points to --mass-uncertainty."""
    with pytest.raises(SystemExit) as exc:
        main([command, "--robot", "two_link", "--mass-error", "0.1"])
    assert exc.value.code == 2
    assert "--mass-uncertainty E for [-E, +E]" in capsys.readouterr().err


def test_mass_uncertainty_is_the_design_box(tmp_path, capsys):
    """design --mass-uncertainty 0.1 spans masses x [0.9, 1.1] (the JSON's box)."""
    out = tmp_path / "d.json"
    main(["design", "--robot", "two_link", "--mass-uncertainty", "0.1", "--samples", "10",
          "--duration", "1", "--verify", "0", "--json", str(out)])
    data = json.loads(out.read_text())
    assert data["settings"]["mass_uncertainty"] == [0.1] and "mass_error" not in data["settings"]
    assert [c.split()[0] for c in data["corners"]] == ["mass_error=-0.1", "mass_error=+0",
                                                      "mass_error=+0.1"]


def test_a_joint_subset_of_two_link_needs_a_motion(capsys):
    """two_link's default motion moves both joints: a --joints subset needs its own."""
    assert main(["simulate", "--joints", "joint2"]) == 2
    assert "two_link's default motion (the paper's) moves both its joints, not a --joints " \
           "subset" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["--mass-uncertainty", "0.1"], ["--target-deg", "5"],
                                  ["--duration", "2"], ["--payload", "1"]])
def test_design_without_a_robot_refuses_what_it_would_ignore(argv, capsys):
    """design evaluates the theorems only without --robot: robot and motion flags exit 2."""
    assert main(["design", *argv]) == 2
    assert f"{argv[0]} must be used with --robot" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["design", "check"])
@pytest.mark.parametrize("values, message", [
    (["-0.1"], r"--mass-uncertainty must be in \[0, 1\) as one value E"),
    (["1e9"], r"--mass-uncertainty must be in \[0, 1\) as one value E"),
    (["0.2", "0.1"], "--mass-uncertainty must be a \\(low, high\\) pair with low <= high"),
    (["0", "1e300"], "--mass-uncertainty must be <= 10"),
])
def test_a_bad_box_names_mass_uncertainty(command, values, message, capsys):
    """A bad box is refused naming --mass-uncertainty, never the library's --mass-error."""
    assert main([command, "--robot", "two_link", "--mass-uncertainty", *values]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and "--mass-error" not in err, err


def _options(command: str) -> set[str]:
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    return {o for a in sub._actions for o in a.option_strings if a.help != argparse.SUPPRESS}


@pytest.mark.parametrize("command", ["design", "check", "sweep"])
def test_every_command_takes_simulates_flags_or_says_why_not(command):
    """Each scenario command has every flag of simulate, or NOT_ON states why it lacks it."""
    from ivsrc._parser import NOT_ON

    mine, reasons = _options(command), NOT_ON.get(command, {})
    lacking = sorted(f for f in _options("simulate") - mine if f not in reasons)
    assert not lacking, f"{command} lacks {lacking} without a stated reason"
    stale = sorted(f for f in reasons if f in mine or f not in _options("simulate"))
    assert not stale, f"NOT_ON says {command} lacks {stale}, but it has them (or simulate not)"


def _dependent_flags() -> list[tuple[str, str, str, list[str]]]:
    """(command, flag, the flag it needs, argv) for every flag whose help starts 'with --X'."""
    from ivsrc._parser import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = []
    for command, sub in commands.choices.items():
        for action in sub._actions:
            match = re.match(r"with (--[a-z0-9-]+)", action.help or "")
            if not match or not action.option_strings:
                continue
            flag = action.option_strings[0]
            value = ([] if action.nargs == 0 else
                     [action.choices[-1]] if action.choices else ["local"] if flag == "--dask"
                     else ["3"])
            out.append((command, flag, match.group(1), [flag, *value]))
    return out


@pytest.mark.parametrize(("command", "flag", "needed", "argv"), _dependent_flags(),
                         ids=[f"{c} {f}" for c, f, _, _ in _dependent_flags()])
def test_a_flag_that_needs_another_is_refused_without_it(command, flag, needed, argv, capsys,
                                                          tmp_path):
    """Every flag whose help says 'with --X' is refused alone: exit 2, one line naming both."""
    extra = (["--out", str(tmp_path / "out"), "--mass-uncertainty", "0.1"]
             if command == "sweep" else [])
    if command in ("design",) and flag not in ("--margin",):
        extra += ["--robot", "two_link"]
    status = main([command, *argv, *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2, (command, flag, err)
    assert len(err) == 1 and flag in err[0] and needed in err[0], err


def test_the_dependent_flags_are_found():
    """The test above is not vacuous: the parser has the issue's dependent flags."""
    found = {(c, f) for c, f, _, _ in _dependent_flags()}
    assert {("simulate", "--sine-hz"), ("check", "--max-jerk"), ("design", "--margin"),
            ("simulate", "--fps"), ("sweep", "--max-vel")} <= found

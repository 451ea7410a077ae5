"""``ivsrc.Scenario``: one description of a run, written and read, and every tool taking it."""

from __future__ import annotations

import dataclasses
import json
import math
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

import ivsrc
from ivsrc.analysis.executors import make_executor
from ivsrc.cli import main
from ivsrc.constants import PAPER_TARGET

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CUSTOM = EXAMPLES / "custom_scenario.toml"


@pytest.fixture
def custom():
    """The examples' scenario of user parts (a chirp, a low-pass observer, springs, a drive)."""
    scenario = ivsrc.read_scenario(CUSTOM)
    yield dataclasses.replace(scenario, duration=1.0)
    for name in ("my_parts", "custom_plant", "custom_actuator", "custom_observer"):
        sys.modules.pop(name, None)


def test_the_default_scenario_is_the_papers_case_1():
    """Scenario() runs two_link from 0 to (90, -60) deg: the README's case 1 numbers."""
    res = ivsrc.Scenario().run()
    np.testing.assert_allclose(np.rad2deg(res.max_deviation), [0.00544998, 0.01193134],
                               rtol=1e-6)
    np.testing.assert_allclose(res.target, PAPER_TARGET)


def test_a_scenario_round_trips_through_toml_and_json(tmp_path, custom):
    """write_scenario then read_scenario, and to_dict through JSON, give the same scenario."""
    schedule = ivsrc.ParameterSchedule(((0.0, ivsrc.ParameterSet(mass_scale=1.1)),
                                        (0.5, ivsrc.ParameterSet.from_errors(payload=1.0))))
    runs = [ivsrc.Scenario(truth=schedule, sensor=ivsrc.JointSensorSpec(counts=2**17),
                           observer=ivsrc.FilteredObserverSpec(disturbance_bandwidth=5.0),
                           actuator=ivsrc.TorqueLimitSpec((math.inf, 5.0))), custom]
    for scenario in runs:
        path = tmp_path / "s.toml"
        ivsrc.write_scenario(scenario, path)
        back = ivsrc.read_scenario(path)
        data = json.loads(json.dumps(scenario.to_dict(), allow_nan=False))
        again = ivsrc.Scenario.from_dict(data, paths=scenario.paths)
        assert back.to_dict() | {"paths": []} == again.to_dict() | {"paths": []}
        np.testing.assert_array_equal(back.run().theta, scenario.run().theta)


def test_a_scenario_read_back_from_its_file_equals_the_one_written(tmp_path):
    """read_scenario(write_scenario(s)) == s, with array-valued parts (reference, limit)."""
    scenario = ivsrc.Scenario(
        theta0=(0.0, 0.0), reference=ivsrc.ConstantReference(PAPER_TARGET),
        controller=ivsrc.IVSRCSpec(kx1=(20.0, 30.0)), actuator=ivsrc.TorqueLimit([12.0, 5.0]),
        truth=ivsrc.ParameterSet.from_errors(mass_error=0.1))
    ivsrc.write_scenario(scenario, tmp_path / "s.toml")
    back = ivsrc.read_scenario(tmp_path / "s.toml")
    assert back == scenario
    assert back != dataclasses.replace(
        scenario, reference=ivsrc.ConstantReference(np.add(PAPER_TARGET, [0.0, 0.01])))


def test_every_json_records_the_scenario_and_reruns_it_exactly(tmp_path):
    """simulate --json's scenario, given back with --scenario, gives the same numbers."""
    first, again = tmp_path / "a.json", tmp_path / "b.json"
    flags = ["--mass-error", "0.1", "--payload", "1", "--via-deg", "45", "-30", "--segment-time",
             "1", "--sine-deg", "5", "--encoder-counts", "131072", "--torque-limit", "40", "20"]
    assert main(["simulate", *flags, "--json", str(first)]) == 0
    assert main(["simulate", "--scenario", str(first), "--json", str(again)]) == 0
    a, b = (json.loads(p.read_text()) for p in (first, again))
    assert a["settings"]["scenario"] == b["settings"]["scenario"]
    for key in ("max_deviation_deg", "peak_torque", "torque_noise", "final_error_deg"):
        assert a[key] == b[key]


@pytest.mark.parametrize("command", ["design", "check"])
def test_design_and_check_record_their_scenario(tmp_path, command):
    """design and check write the scenario they judged into their JSON too."""
    out = tmp_path / "o.json"
    extra = ["--samples", "5", "--duration", "1"] if command == "design" else []
    main([command, "--robot", "two_link", *extra, "--json", str(out)])
    scenario = ivsrc.Scenario.from_dict(json.loads(out.read_text())["scenario"])
    assert scenario.robot.name == "two_link" and scenario.h == ivsrc.Scenario().h


def test_user_parts_run_through_simulate_design_and_the_cli(tmp_path, custom, capsys):
    """A reference, observer, plant and drive of the user's: run, designed, and from a file."""
    res = custom.run()
    assert res.settings["reference"] == "Chirp" and np.all(np.rad2deg(res.max_deviation) < 0.1)
    box = ivsrc.UncertaintySet(mass_error=0.1)
    report = ivsrc.design(custom, eps1=math.radians(0.2), samples=5, uncertainty=box)
    assert report.ok and max(report.deviations["mass_error=+0.1 payload=0kg"]) < math.radians(0.2)
    # The corners run the user's slew-limited drive: 0.05 deg, met on an ideal one, is not.
    tight = math.radians(0.05)
    ideal = dataclasses.replace(custom, actuator=ivsrc.IdealActuator())
    assert ivsrc.design(ideal, eps1=tight, samples=5, uncertainty=box).ok
    assert not ivsrc.design(custom, eps1=tight, samples=5, uncertainty=box).ok
    out = tmp_path / "c.json"
    assert main(["simulate", "--scenario", str(CUSTOM), "--duration", "1"]) == 2  # not both
    assert main(["simulate", "--scenario", str(CUSTOM), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["settings"]["plant"] == "SpringPlant"


@pytest.mark.slow
def test_a_user_part_sweeps_byte_identically_on_every_executor(tmp_path, custom):
    """The chirp's amplitude swept: serial, a process pool, a Dask LocalCluster, the same CSV."""
    spec = ivsrc.SweepSpec(custom, (ivsrc.Dimension("reference.amplitude", 0.05, 0.2),),
                           draws=4)
    texts = {}
    for kind in ("serial", "process", "dask"):
        pool, close = make_executor(kind, 2)
        try:
            ivsrc.sweep(spec, tmp_path / kind, executor=pool)
        finally:
            close()
        texts[kind] = (tmp_path / kind / "sweep.csv").read_text()
    assert texts["serial"] == texts["process"] == texts["dask"]
    amplitudes = {line.split(",")[1] for line in texts["serial"].splitlines()[1:]}
    assert len(amplitudes) == 4  # every draw its own chirp


@pytest.mark.slow
def test_a_user_part_sweeps_from_the_cli_as_from_python(tmp_path, capsys):
    """ivsrc sweep --scenario FILE --dimension reference.amplitude: the Python API's table."""
    sys.path.insert(0, str(EXAMPLES))
    try:
        from sweep_custom_part import cli_sweep, python_sweep
    finally:
        sys.path.remove(str(EXAMPLES))
    python_sweep(tmp_path / "api", draws=3)
    assert cli_sweep(tmp_path / "cli", draws=3) == 0
    assert (tmp_path / "api" / "sweep.csv").read_text() == \
        (tmp_path / "cli" / "sweep.csv").read_text()


def test_a_sweep_dimension_is_any_field_path():
    """Dimension('controller.kx1') sets the spec's field; a path that names nothing is refused."""
    spec = ivsrc.SweepSpec(ivsrc.Scenario(duration=0.3), (ivsrc.Dimension("controller.kx1", 5.0,
                                                                          10.0),), draws=2)
    from ivsrc.analysis.sweep import draw_scenario

    assert draw_scenario(spec, 0, [7.5]).controller.kx1 == 7.5
    with pytest.raises(ivsrc.ParameterError, match="dimension must be a field path of the "
                                                   "scenario: at controller., one of poles"):
        ivsrc.SweepSpec(ivsrc.Scenario(), (ivsrc.Dimension("controller.nope", 1.0, 2.0),))


def test_a_scenario_is_picklable_and_frozen(custom):
    """A scenario (parts of the user's included) pickles to an equal one, and cannot be changed."""
    sys.path.insert(0, str(EXAMPLES))
    try:
        back = pickle.loads(pickle.dumps(custom))
    finally:
        sys.path.remove(str(EXAMPLES))
    assert back.to_dict() == custom.to_dict()
    with pytest.raises(dataclasses.FrozenInstanceError):
        custom.h = 0.001  # type: ignore[misc]


def test_scenario_flags_are_refused_beside_a_scenario_file(tmp_path, capsys):
    """--scenario with a flag that describes the run: exit 2, naming the flag."""
    assert main(["simulate", "--scenario", str(CUSTOM), "--kx1", "5"]) == 2
    assert "--kx1 must be left out with --scenario" in capsys.readouterr().err

"""The scripts in examples/ run, each extending the loop with a part defined outside src/."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

import ivsrc
from ivsrc import testing

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: The loop's part classes (and their specs) an example may extend.
PART_BASES = (ivsrc.Reference, ivsrc.ReferenceSpec, ivsrc.Observer, ivsrc.ObserverSpec,
              ivsrc.Plant, ivsrc.PlantSpec, ivsrc.Sensor, ivsrc.SensorSpec, ivsrc.Actuator,
              ivsrc.ActuatorSpec, ivsrc.Controller, ivsrc.ControllerSpec)
#: Scripts that use the parts the others define (they define none of their own).
USERS = {"sweep_custom_part"}


def load(name: str) -> dict:
    sys.path.insert(0, str(EXAMPLES))  # the examples import one another, as a user's folder does
    try:
        return runpy.run_path(str(EXAMPLES / f"{name}.py"))
    finally:
        sys.path.remove(str(EXAMPLES))


def parts_of(name: str) -> list[type]:
    """The part classes an example script defines itself (not ivsrc's, not imported)."""
    found = load(name)
    return [v for v in found.values() if isinstance(v, type) and issubclass(v, PART_BASES)
            and v.__module__ == "<run_path>"]


@pytest.mark.parametrize("name", sorted(p.stem for p in EXAMPLES.glob("*.py")))
def test_each_example_defines_its_parts_outside_the_package(name):
    """Every example script defines at least one part of the loop itself (or uses the others')."""
    if name in USERS:
        assert not parts_of(name)
    else:
        assert parts_of(name), f"{name}.py defines no part"


@pytest.mark.parametrize("kind, check", [
    ("reference", lambda part, robot: testing.check_reference(part, robot)),
    ("observer", lambda part, robot: testing.check_observer(part, robot)),
    ("plant", lambda part, robot: testing.check_plant(part, robot)),
    ("actuator", lambda part, robot: testing.check_actuator(part, robot)),
])
def test_the_examples_parts_pass_their_checkers(two_link, kind, check):
    """The example scenario's own reference, observer, plant and drive pass ivsrc.testing."""
    scenario = ivsrc.read_scenario(EXAMPLES / "custom_scenario.toml")
    assert check(getattr(scenario, kind), two_link) is not None


def test_custom_reference_is_tracked_as_predicted(capsys):
    """A 0.5 Hz, 20 deg sine from rest off the reference: within 0.02 deg of q_s* throughout."""
    res = load("custom_reference")["main"]()
    assert np.all(np.rad2deg(res.max_deviation) < 0.02)
    assert np.ptp(res.theta[:, 0]) > np.deg2rad(30)  # it really moved
    assert "max |q - q_s*|" in capsys.readouterr().out


def test_custom_sensor_is_what_the_controller_sees():
    """Encoder quantization reaches the torque: its increments spread by over 1 N m on joint 1."""
    res = load("custom_sensor")["main"]()
    late = res.t >= 2.0
    assert np.std(np.diff(res.tau[late], axis=0), axis=0)[0] > 1.0
    assert np.all(np.rad2deg(res.max_deviation) < 0.2)


def test_custom_observer_at_infinite_bandwidth_is_the_papers(two_link):
    """The filtered observer with an infinite bandwidth reproduces the default IVSRC run."""
    mod = load("custom_observer")
    mine = mod["run"](np.inf, duration=1.0)
    ctrl = ivsrc.IVSRC(two_link, mod["PAPER_TARGET"], surfaces=ivsrc.surfaces_from_poles(6, 2))
    paper = ivsrc.simulate(ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet.from_errors(0.1)),
                           ctrl, [0.0, 0.0], 1.0)
    np.testing.assert_allclose(mine.theta, paper.theta, atol=1e-9)
    np.testing.assert_allclose(mine.tau, paper.tau, atol=1e-6)


@pytest.mark.parametrize("bandwidth", [10.0])
def test_custom_observer_filter_trades_lag_for_smoothness(bandwidth):
    """A 10 Hz filter lags: the deviation from the prediction grows against the paper's."""
    mod = load("custom_observer")
    slow, fast = mod["run"](bandwidth, duration=1.0), mod["run"](np.inf, duration=1.0)
    assert np.all(slow.max_deviation > 2 * fast.max_deviation)


def test_custom_plant_is_felt_and_followed(two_link):
    """Springs of 1 N m/rad move the torque; the arm still keeps within 0.05 deg of q_s*."""
    spring = load("custom_plant")["main"]()
    plain = ivsrc.Scenario(truth=ivsrc.ParameterSet.from_errors(mass_error=0.1)).run()
    assert np.max(np.abs(spring.tau - plain.tau)) > 0.5
    assert np.all(np.rad2deg(spring.max_deviation) < 0.05)


def test_custom_actuator_limits_the_slew_rate():
    """The drive limits the cold start (some samples limited); no step exceeds rate x h."""
    mod = load("custom_actuator")
    res = mod["main"]()
    rate = mod["SlewLimitSpec"]().rate
    assert res.saturated.any()
    assert np.all(np.abs(np.diff(res.tau, axis=0)) <= rate * (res.t[1] - res.t[0]) + 1e-9)


def test_the_readme_python_example_runs_and_gives_the_numbers_it_states(tmp_path, monkeypatch,
                                                                       capsys):
    """The README's Python block runs as written and prints the deviations its comment states."""
    text = (EXAMPLES.parent / "README.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    assert blocks, "the README has a Python block"
    monkeypatch.chdir(tmp_path)  # it writes case2.toml
    found: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), found)
    line = next(x for x in blocks[0].splitlines() if x.startswith('print("max |q - q_s*|'))
    stated = [float(x) for x in line.split("# ", 1)[1].split(", ")]
    np.testing.assert_allclose(np.rad2deg(found["result"].max_deviation), stated, atol=5e-5)
    printed = capsys.readouterr().out.splitlines()[0]
    assert printed.startswith("max |q - q_s*| [deg]: [")
    shown = [float(x) for x in printed.split("[", 2)[2].rstrip("]").split()]
    np.testing.assert_allclose(shown, stated, atol=5e-5)
    assert ivsrc.read_scenario(tmp_path / "case2.toml") == found["scenario"]
    assert np.all(found["smc"].max_deviation > found["result"].max_deviation)

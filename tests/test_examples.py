"""The scripts in examples/ run, each extending the loop with a part defined outside src/."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

import ivsrc

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name: str) -> dict:
    return runpy.run_path(str(EXAMPLES / f"{name}.py"))


def test_examples_define_their_parts_outside_the_package():
    """Each example subclasses one of the loop's parts in its own file, not in ivsrc."""
    parts = {"custom_sensor": ("EncoderSensor", ivsrc.Sensor),
             "custom_reference": ("SineReference", ivsrc.Reference),
             "custom_observer": ("LowPassTimeDelayObserver", ivsrc.Observer)}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == set(parts)
    for name, (cls, base) in parts.items():
        defined = load(name)[cls]
        assert issubclass(defined, base) and not defined.__module__.startswith("ivsrc")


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

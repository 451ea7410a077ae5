"""JointSensor: encoders, noise, backward-difference velocity, delay and dropouts."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ivsrc
from ivsrc.sim.joint_sensor import JointSensor

COUNTS = 2**17
RES = 2 * np.pi / COUNTS


def _stream(sensor, qs, vs, h=0.001):
    sensor.reset()
    return [sensor.measure(k * h, q, v) for k, (q, v) in enumerate(zip(qs, vs, strict=True))]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2))
def test_quantized_angle_is_a_whole_count_within_half_a_count(two_link, angles):
    """For any angle: the reading is a multiple of 2 pi / counts, less than half a count away."""
    sensor = JointSensor(two_link, counts=COUNTS)
    theta = np.array(angles)
    q_m, _ = sensor.measure(0.0, theta, np.zeros(2))
    counts = q_m / RES
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.all(np.abs(q_m - theta) <= RES / 2 + 1e-12)


def test_per_joint_counts_give_per_joint_steps(two_link):
    """One count per joint: joint 2 with 4 counts per revolution reads in quarter turns."""
    sensor = JointSensor(two_link, counts=[COUNTS, 4])
    q_m, _ = sensor.measure(0.0, np.array([0.3, 1.0]), np.zeros(2))
    assert q_m[1] == pytest.approx(np.pi / 2)


def test_backward_difference_velocity_is_the_count_change_over_h(two_link):
    """velocity='difference': (theta_m[k] - theta_m[k-1]) / h of the quantized angles; 0 first."""
    sensor = JointSensor(two_link, counts=COUNTS, velocity="difference")
    qs = [np.array([0.1, -0.2]) + 0.0123 * k for k in range(4)]
    out = _stream(sensor, qs, [np.full(2, 99.0)] * 4)
    np.testing.assert_array_equal(out[0][1], np.zeros(2))
    for k in range(1, 4):
        expected = (out[k][0] - out[k - 1][0]) / 0.001
        np.testing.assert_allclose(out[k][1], expected, rtol=1e-12)


def test_seeded_noise_is_reproducible_and_the_seed_matters(two_link):
    """Two runs with one seed read the same; another seed reads otherwise."""
    qs, vs = [np.zeros(2)] * 5, [np.zeros(2)] * 5

    def read(seed):
        s = JointSensor(two_link, noise_q=1e-3, noise_v=1e-2, seed=seed)
        return np.array([np.r_[q, v] for q, v in _stream(s, qs, vs)])

    np.testing.assert_array_equal(read(7), read(7))
    assert not np.array_equal(read(7), read(8))


def test_noise_has_the_given_standard_deviation(two_link):
    """Over 4000 samples the position noise's spread is within 5 % of noise_q."""
    s = JointSensor(two_link, noise_q=2e-3, seed=1)
    reads = np.array([q for q, _ in _stream(s, [np.zeros(2)] * 4000, [np.zeros(2)] * 4000)])
    np.testing.assert_allclose(np.std(reads, axis=0), 2e-3, rtol=0.05)


def test_dropout_holds_the_last_delivered_sample(two_link):
    """A lost sample repeats the one before it exactly; with rate 0.5 about half are lost."""
    s = JointSensor(two_link, dropout=0.5, seed=3)
    qs = [np.full(2, 0.001 * k) for k in range(400)]
    out = np.array([q for q, _ in _stream(s, qs, [np.zeros(2)] * 400)])
    fresh = np.isclose(out[:, 0], 0.001 * np.arange(400))
    held = ~fresh
    assert 0.4 < held.mean() < 0.6
    for k in np.flatnonzero(held):
        np.testing.assert_array_equal(out[k], out[k - 1])


def test_delay_hands_over_the_sample_from_k_samples_before(two_link):
    """delay_samples=2: the reading at k is the state at k - 2 (the first one until then)."""
    s = JointSensor(two_link, delay_samples=2)
    qs = [np.full(2, float(k)) for k in range(6)]
    out = [q[0] for q, _ in _stream(s, qs, [np.zeros(2)] * 6)]
    assert out == [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]


def test_reset_makes_a_second_run_identical(two_link, paper_controller):
    """Simulating twice with one sensor object gives the same torques (reset reseeds)."""
    sensor = JointSensor(two_link, counts=COUNTS, noise_q=1e-4, dropout=0.1, seed=5)
    plant = ivsrc.PinocchioPlant(two_link)
    runs = [ivsrc.simulate(plant, paper_controller(two_link), [0, 0], 0.2, sensor=sensor)
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0].tau, runs[1].tau)


def test_encoder_makes_torque_noise_the_perfect_sensor_does_not(two_link, paper_controller):
    """Case 2 at 1 ms: a 17-bit encoder with differenced velocity gives > 1 N m torque noise."""
    plant = ivsrc.PinocchioPlant(two_link, ivsrc.ParameterSet.from_errors(0.1))
    noisy = ivsrc.simulate(plant, paper_controller(two_link, h=0.001), [0, 0], 2.0,
                           sensor=JointSensor(two_link, counts=COUNTS, velocity="difference"))
    clean = ivsrc.simulate(plant, paper_controller(two_link, h=0.001), [0, 0], 2.0)
    # The clean run's increments are its smooth motion's own (about 0.01 N m a sample).
    assert noisy.torque_noise[0] > 1.0 and noisy.torque_noise[0] > 100 * clean.torque_noise[0]


@pytest.mark.parametrize("kwargs, match", [
    ({"counts": 0}, "counts must be >= 1"),
    ({"noise_q": -1.0}, "noise_q must be >= 0"),
    ({"noise_v": [0.1, 0.1, 0.1]}, "noise_v must have shape"),
    ({"velocity": "guess"}, "velocity must be 'measured' or 'difference'"),
    ({"velocity": "difference", "noise_v": 0.1}, "noise_v must be 0 with velocity='difference'"),
    ({"delay_samples": 1.5}, "delay_samples must be an integer >= 0"),
    ({"dropout": 1.0}, r"dropout must be in \[0, 1\)"),
    ({"dropout": -0.1}, "dropout must be >= 0"),
    ({"seed": -2}, "seed must be an integer >= 0"),
])
def test_bad_settings_are_refused_by_name(two_link, kwargs, match):
    """Every bad setting raises a ParameterError that names it and what is valid."""
    with pytest.raises(ivsrc.ParameterError, match=match):
        JointSensor(two_link, **kwargs)


P, SH, T = ivsrc.ParameterError, ivsrc.ShapeError, ivsrc.PartError
BAD_SENSORS = [
    ({"counts": True}, P, "counts must be .*booleans"),
    ({"counts": [4096, True]}, P, "counts must be .*booleans"),
    ({"counts": 1.5}, P, "counts must be an integer from 1 to"),
    ({"counts": [4096, 2.5]}, P, "counts must be an integer from 1 to"),
    ({"counts": "4096"}, P, "counts must be .*not text"),
    ({"counts": [4096, None]}, P, "counts must be .*or None"),
    ({"counts": np.nan}, P, "counts must be finite"),
    ({"counts": np.inf}, P, "counts must be finite"),
    ({"counts": -4}, P, "counts must be >= 1"),
    ({"counts": 1e13}, P, "counts must be an integer from 1 to 1000000000000"),
    ({"counts": [4096] * 3}, SH, r"counts must have shape \(2,\)"),
    ({"noise_q": True}, P, "noise_q must be .*booleans"),
    ({"noise_q": "0.1"}, P, "noise_q must be .*not text"),
    ({"noise_q": None}, P, "noise_q must be .*or None"),
    ({"noise_q": np.nan}, P, "noise_q must be finite"),
    ({"noise_q": np.inf}, P, "noise_q must be finite"),
    ({"noise_q": 4.0}, P, "noise_q must be <= 3.14159"),
    ({"noise_v": [0.1, False]}, P, "noise_v must be .*booleans"),
    ({"noise_v": -0.1}, P, "noise_v must be >= 0"),
    ({"noise_v": 2e3}, P, "noise_v must be <= 1000"),
    ({"velocity": 3}, P, "velocity must be 'measured' or 'difference'"),
    ({"velocity": None}, P, "velocity must be 'measured' or 'difference'"),
    ({"velocity": ["measured"]}, P, "velocity must be 'measured' or 'difference'"),
    ({"delay_samples": True}, P, "delay_samples must be an integer >= 0"),
    ({"delay_samples": "1"}, P, "delay_samples must be an integer >= 0"),
    ({"delay_samples": None}, P, "delay_samples must be an integer >= 0"),
    ({"delay_samples": np.inf}, P, "delay_samples must be an integer >= 0"),
    ({"dropout": True}, P, "dropout must be a real number"),
    ({"dropout": None}, P, "dropout must be a real number"),
    ({"dropout": np.nan}, P, "dropout must be finite"),
    ({"seed": True}, P, "seed must be an integer >= 0"),
    ({"seed": "7"}, P, "seed must be an integer >= 0"),
    ({"seed": None}, P, "seed must be an integer >= 0"),
]


@pytest.mark.parametrize("kwargs, error, match", BAD_SENSORS,
                         ids=[f"{next(iter(k))}={next(iter(k.values()))!r}"
                              for k, _, _ in BAD_SENSORS])
def test_bad_sensor_arguments_are_refused_by_name(two_link, kwargs, error, match):
    """Flags, text, None, NaN, inf, fractions of a count and wrong lengths name the argument."""
    with pytest.raises(error, match=match):
        JointSensor(two_link, **kwargs)


@pytest.mark.parametrize("kwargs, match", [
    ({"counts": True}, "sensor.counts must be .*booleans"),
    ({"counts": (4096, 1.5)}, "sensor.counts must be an integer from 1"),
    ({"noise_q": "x"}, "sensor.noise_q must be .*not text"),
    ({"noise_v": -1.0}, "sensor.noise_v must be >= 0"),
    ({"velocity": 3}, "sensor.velocity must be 'measured' or 'difference'"),
    ({"delay_samples": True}, "sensor.delay_samples must be an integer >= 0"),
    ({"dropout": 1.0}, r"sensor.dropout must be in \[0, 1\)"),
    ({"dropout": "0.1"}, "sensor.dropout must be a real number"),
])
def test_a_scenario_sensor_is_checked_when_it_is_made(kwargs, match):
    """JointSensorSpec refuses what JointSensor would, at once, named sensor.<field>."""
    with pytest.raises(ivsrc.ParameterError, match=match):
        ivsrc.JointSensorSpec(**kwargs)


@pytest.mark.parametrize("counts", [4096.0, np.int64(4096), [4096, np.float64(1024.0)]])
def test_whole_counts_of_any_numeric_type_are_encoders(two_link, counts):
    """A count given as a float with no fraction, or a numpy integer, quantizes as the int."""
    expected = 2 * np.pi / np.broadcast_to(np.asarray(counts, dtype=float), (2,))
    np.testing.assert_array_equal(JointSensor(two_link, counts=counts).resolution, expected)

"""SimulationResult metrics and file output."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

import ivsrc
from ivsrc.outputs import write_text_atomic


def synthetic(q: np.ndarray, target: np.ndarray) -> ivsrc.SimulationResult:
    n = q.shape[1]
    t = np.arange(q.shape[0]) * 0.1
    zeros = np.zeros_like(q)
    return ivsrc.SimulationResult(t=t, theta=q, v=zeros, tau=zeros + 1.0, s=zeros,
                                  theta_pred=q * 0.5,
                                  v_pred=zeros, target=target,
                                  joint_names=tuple(f"j{i}" for i in range(n)))


def test_overshoot_is_travel_past_target_in_direction_of_motion():
    """Rising to 1 and reaching 1.2 overshoots by 0.2; falling to -1 and reaching -1.1, by 0.1."""
    q = np.array([[0.0, 0.0], [0.8, -0.7], [1.2, -1.1], [1.0, -1.0]])
    res = synthetic(q, np.array([1.0, -1.0]))
    np.testing.assert_allclose(res.overshoot, [0.2, 0.1])


def test_no_overshoot_is_zero():
    """A monotone approach that stops short has zero overshoot, not a negative one."""
    q = np.array([[0.0], [0.5], [0.9]])
    assert synthetic(q, np.array([1.0])).overshoot[0] == 0.0


def test_max_deviation_is_max_abs_difference():
    """max_deviation is max_k |q - q_pred| per joint."""
    q = np.array([[0.0, 2.0], [-4.0, 1.0]])
    np.testing.assert_allclose(synthetic(q, np.zeros(2)).max_deviation, [2.0, 1.0])


def test_json_is_written_whole(tmp_path):
    """write_json gives valid JSON with the per-joint keys."""
    res = synthetic(np.array([[0.0], [1.0]]), np.array([1.0]))
    path = tmp_path / "r.json"
    res.write_json(path)
    data = json.loads(path.read_text())
    assert set(data) >= {"max_deviation_deg", "s0", "max_abs_s", "overshoot_deg", "peak_torque",
                         "joint_names", "settings"}


def test_failed_write_leaves_no_file(tmp_path):
    """If writing fails midway, neither the target nor a temporary file is left."""
    path = tmp_path / "out.txt"
    with pytest.raises(TypeError):
        write_text_atomic(path, b"not text")  # type: ignore[arg-type]
    assert os.listdir(tmp_path) == []


def test_failed_rename_is_clear_and_clean(tmp_path, monkeypatch):
    """An OS error at the final rename is an OutputPathError and leaves nothing behind."""
    def refuse(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(ivsrc.OutputPathError, match="No space left on device"):
        write_text_atomic(tmp_path / "out.txt", "{}")
    assert os.listdir(tmp_path) == []


def test_unwritable_folder_is_clear(tmp_path):
    """A path in a missing folder is an OutputPathError naming the parameter."""
    with pytest.raises(ivsrc.OutputPathError, match="json must be a writable file path"):
        write_text_atomic(tmp_path / "missing" / "x.json", "{}", name="json")


def _run_with_everything(robot: ivsrc.Robot) -> ivsrc.SimulationResult:
    """A short tracking run under a torque limit: every optional array is set."""
    from ivsrc.control.reference import SineReference

    ctrl = ivsrc.IVSRC(robot, SineReference(np.radians([10.0, 5.0]), 1.0),
                       surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv))
    return ivsrc.simulate(ivsrc.PinocchioPlant(robot), ctrl, np.zeros(robot.nv), 0.3,
                          actuator=ivsrc.TorqueLimit([50.0, 50.0]))


def test_npz_round_trip_keeps_every_array_and_the_settings(two_link, tmp_path):
    """from_npz(to_npz(r)) equals r: every array bit for bit, settings, segments, metrics."""
    r = _run_with_everything(two_link)
    r.to_npz(tmp_path / "r.npz")
    back = ivsrc.SimulationResult.from_npz(tmp_path / "r.npz")
    for name in ("t", "theta", "v", "tau", "s", "theta_pred", "v_pred", "target", "saturated",
                 "torque_limit", "theta_d"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name), err_msg=name)
    assert back.joint_names == r.joint_names and back.settings == r.settings
    assert back.segment_starts == r.segment_starts
    assert back.metrics() == r.metrics()


def test_npz_keeps_absent_optional_arrays_absent(tmp_path):
    """A result without a reference or a limit reads back with None, not an empty array."""
    r = synthetic(np.array([[0.0], [0.5]]), np.array([1.0]))
    r.to_npz(tmp_path / "r.npz")
    back = ivsrc.SimulationResult.from_npz(tmp_path / "r.npz")
    assert back.theta_d is None and back.torque_limit is None and back.prismatic is None


@pytest.mark.parametrize("content", [b"", b"not a zip", b"PK\x03\x04truncated", None])
def test_from_npz_of_a_file_it_did_not_write_is_a_parameter_error(tmp_path, content):
    """A missing file, an empty one or another format: ParameterError naming ``path``."""
    path = tmp_path / "x.npz"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ivsrc.ParameterError, match="path must be an .npz file that "
                                                   "SimulationResult.to_npz wrote"):
        ivsrc.SimulationResult.from_npz(path)


def _npz_with(tmp_path, two_link, change):
    """A result's npz with entries replaced by ``change(arrays)`` (to_npz wrote no such file)."""
    _run_with_everything(two_link).to_npz(tmp_path / "good.npz")
    with np.load(tmp_path / "good.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(change(arrays))
    np.savez(tmp_path / "bad.npz", **arrays)
    return tmp_path / "bad.npz"


@pytest.mark.parametrize("change, message", [
    (lambda a: {"theta": a["theta"][:5]}, r"theta has shape \(5, 2\)"),
    (lambda a: {"theta": np.full_like(a["theta"], np.nan)}, "theta is not finite"),
    (lambda a: {"t": a["t"].astype(str)}, "t is not numeric"),
    (lambda a: {"t": np.zeros_like(a["t"])}, "time axis t is not finite and increasing"),
    (lambda a: {"meta": np.array("[1, 2]")}, "its format is None"),
    (lambda a: {"meta": np.array('{"format": 2}')}, "its format is 2"),
], ids=["rows", "nan", "strings", "time", "meta-list", "format"])
def test_from_npz_refuses_inconsistent_contents(tmp_path, two_link, change, message):
    """Arrays that disagree in shape, kind or finiteness, or another format: ParameterError."""
    with pytest.raises(ivsrc.ParameterError, match=message):
        ivsrc.SimulationResult.from_npz(_npz_with(tmp_path, two_link, change))


def test_from_npz_of_a_single_array_file_is_a_parameter_error(tmp_path):
    """An .npy (one array, not an archive) is refused, not a TypeError."""
    np.save(tmp_path / "one.npy", np.zeros(3))
    with pytest.raises(ivsrc.ParameterError, match="a single array"):
        ivsrc.SimulationResult.from_npz(tmp_path / "one.npy")


def test_from_npz_of_another_npz_names_what_is_missing(tmp_path):
    """An .npz of other arrays is refused, naming the missing entry."""
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(ivsrc.ParameterError, match="meta"):
        ivsrc.SimulationResult.from_npz(tmp_path / "other.npz")


def test_to_npz_does_not_replace_a_symlink(tmp_path):
    """The file is written only as a regular file of ours: a symlink there is refused."""
    target = tmp_path / "keep.txt"
    target.write_text("keep")
    (tmp_path / "link.npz").symlink_to(target)
    with pytest.raises(ivsrc.OutputPathError):
        synthetic(np.array([[0.0]]), np.array([1.0])).to_npz(tmp_path / "link.npz")
    assert target.read_text() == "keep"


def test_plot_draws_the_results_own_arrays(two_link):
    """plot(): 3 rows x n joints; the deviation row is q - q_s* in degrees, tau in N m."""
    r = _run_with_everything(two_link)
    fig = r.plot()
    axes = np.array(fig.axes).reshape(3, two_link.nv)
    for j in range(two_link.nv):
        np.testing.assert_allclose(axes[1, j].lines[0].get_ydata(), np.degrees(r.deviation[:, j]))
        np.testing.assert_allclose(axes[2, j].lines[0].get_ydata(), r.tau[:, j])
        assert "q - q_s*" in axes[1, j].get_ylabel()
        assert len(axes[2, j].lines) == 3  # the torque and the limit at +- 50 N m


def _torques(tau: np.ndarray, v: np.ndarray | None = None) -> ivsrc.SimulationResult:
    zeros = np.zeros_like(tau)
    return ivsrc.SimulationResult(t=np.arange(tau.shape[0]) * 0.01, theta=zeros,
                                  v=zeros if v is None else v, tau=tau, s=zeros,
                                  theta_pred=zeros, v_pred=zeros, target=np.zeros(tau.shape[1]),
                                  joint_names=tuple(f"j{i}" for i in range(tau.shape[1])))


def test_torque_noise_spans_the_whole_run():
    """Chatter in the first half only (an encoder moving, then still): it counts in full."""
    rng = np.random.default_rng(1)
    tau = np.zeros((2000, 1))
    tau[:1000, 0] = rng.normal(0.0, 1.0, 1000)
    res = _torques(tau)
    expected = np.std(np.diff(tau, axis=0))
    assert res.torque_noise[0] == pytest.approx(expected, rel=1e-12)
    assert res.torque_noise[0] > 0.9  # the second half's silence does not hide it


def test_torque_noise_while_moving_counts_only_the_moving_samples():
    """Noise where the arm moves, silence where it rests: the moving figure is the noise's."""
    rng = np.random.default_rng(2)
    tau = np.zeros((3001, 1))
    tau[:1001, 0] = rng.normal(0.0, 1.0, 1001)
    v = np.zeros_like(tau)
    v[:1001] = 0.5  # moving for the first 1001 samples, then at rest
    res = _torques(tau, v)
    moving = np.std(np.diff(tau[:1002, 0]))  # the increments from each moving sample
    assert res.torque_noise_moving[0] == pytest.approx(moving, rel=1e-12)
    assert res.torque_noise_moving[0] > 1.5 * res.torque_noise[0]


def test_peak_torque_step_is_the_largest_increment():
    """peak_torque_step is max_k |tau[k+1] - tau[k]| per joint."""
    tau = np.array([[0.0, 1.0], [3.0, 1.5], [2.0, -1.0], [2.5, -1.0]])
    np.testing.assert_allclose(_torques(tau).peak_torque_step, [3.0, 2.5])


def test_a_re_seeded_run_is_scored_against_the_prediction_made_before_it_moved():
    """Limits re-seed joint 1: the score is against the first segment, not the re-seeded ones.

    The re-seeded segments give the smaller max_deviation_from_segments.
    """
    scenario = ivsrc.Scenario(truth=ivsrc.ParameterSet.from_errors(0.1, 1.0),
                              actuator=ivsrc.TorqueLimit([12.0, 5.0]))
    res = scenario.run()
    assert res.prediction_segments[0] > 1 and res.theta_promised is not None
    first = ivsrc.predict_trajectory(ivsrc.surfaces_from_poles(6.0, 2), res.theta[0],
                                     res.target, res.t)
    np.testing.assert_allclose(res.promised, first.theta, atol=1e-12)
    np.testing.assert_allclose(res.max_deviation, np.max(np.abs(res.theta - first.theta), 0))
    assert res.max_deviation[0] > res.max_deviation_from_segments[0]
    assert res.reseed_times[0] and res.reseed_times[0][0] == res.segment_starts[0][1]


def test_the_promise_names_the_worst_joint_and_when():
    """promise(eps1): kept iff every joint stays within eps1; the worst joint and its time."""
    q = np.array([[0.0, 0.0], [0.3, 0.05], [0.1, 0.2]])
    res = synthetic(q, np.zeros(2))  # deviation = q / 2
    broken = res.promise(0.1)
    assert not broken["kept"] and broken["worst_joint"] == "j0"
    assert broken["worst_time"] == pytest.approx(0.1) and broken["worst_deg"] == pytest.approx(
        np.rad2deg(0.15))
    assert res.promise([0.2, 0.2])["kept"]
    with pytest.raises(ivsrc.ShapeError, match="eps1 must have shape"):
        res.promise([0.1, 0.1, 0.1])


@pytest.fixture(scope="module")
def good_npz(two_link, tmp_path_factory):
    """A result's .npz entries as to_npz wrote them, and its meta as a dict (read once)."""
    path = tmp_path_factory.mktemp("npz") / "good.npz"
    _run_with_everything(two_link).to_npz(path)
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    return arrays, json.loads(str(arrays["meta"]))


def _written(tmp_path, good_npz, arrays=None, meta=None, text=None):
    """The good archive with entries replaced: ``arrays``, ``meta`` (a dict) or its ``text``."""
    entries = {**good_npz[0], **(arrays or {})}
    if meta is not None or text is not None:
        entries["meta"] = np.array(text if text is not None else json.dumps(
            {**good_npz[1], **meta}))
    path = tmp_path / "bad.npz"
    np.savez(path, **entries)
    return path


def _rows(good_npz, rows):
    """Every per-sample entry cut to ``rows`` samples."""
    per_sample = [k for k, v in good_npz[0].items() if v.ndim >= 1 and k not in (
        "target", "torque_limit", "prismatic")]
    return {k: good_npz[0][k][:rows] for k in per_sample}


def _deep(depth):
    return "[" * depth + "]" * depth


BAD_CONTENTS = [
    # the arrays: kinds, shapes, samples, values
    ({"arrays": lambda a: {"theta": a["theta"] > 0}}, "theta is not numeric"),
    ({"arrays": lambda a: {"t": a["t"] + 0j}}, "t is not numeric"),
    ({"arrays": lambda a: {"saturated": a["saturated"] * 1.0}}, "saturated is not booleans"),
    ({"arrays": lambda a: {"prismatic": a["prismatic"] * 1.0}}, "prismatic is not booleans"),
    ({"arrays": lambda a: {"prismatic": np.zeros(3, dtype=bool)}}, r"prismatic has shape \(3,\)"),
    ({"rows": 0}, "it holds no samples"),
    ({"arrays": lambda a: {"t": a["t"] + np.inf}}, "time axis t is not finite and increasing"),
    ({"arrays": lambda a: {"v": a["v"] + np.inf}}, "v is not finite"),
    ({"arrays": lambda a: {"target": np.array([np.inf, 0.0])}}, "target is not finite"),
    ({"arrays": lambda a: {"theta_d": a["theta_d"] - np.inf}}, "theta_d is not finite"),
    ({"arrays": lambda a: {"theta_promised": a["theta"] * np.nan}}, "theta_promised is not finite"),
    ({"arrays": lambda a: {"s": a["s"] + np.inf}}, "s is infinite"),
    ({"arrays": lambda a: {"torque_limit": np.array([np.nan, 1.0])}}, r"torque_limit is not > 0"),
    ({"arrays": lambda a: {"torque_limit": np.array([0.0, 1.0])}}, r"torque_limit is not > 0"),
    # the meta: a JSON object of bounded nesting, of this format
    ({"text": _deep(100_000)}, "its meta nests deeper than 32"),
    ({"text": '{"format": 1, "x": NaN}'}, "its meta is not JSON .*NaN"),
    ({"text": "{not json"}, "its meta is not JSON"),
    ({"text": "1" * 5000}, "its meta is not JSON"),
    ({"arrays": lambda a: {"meta": np.zeros(3)}}, "its meta is not a JSON text"),
    ({"meta": {"format": True}}, "its format is True"),
    ({"meta": {"format": 1.0}}, "its format is 1.0"),
    ({"meta": {"joint_names": []}}, "its joint_names are not a list of names"),
    ({"meta": {"joint_names": ["joint1", 2]}}, "its joint_names are not a list of names"),
    ({"meta": {"joint_names": ["joint1", ""]}}, "its joint_names are not a list of names"),
    ({"meta": {"joint_names": ["joint1", "joint1"]}}, "its joint_names name a joint twice"),
    ({"meta": {"settings": ["h", 1e-3]}}, "its settings are not a JSON object"),
    ({"meta": {"settings": {"settle_tolerance": "tight"}}}, "settle_tolerance must be"),
    ({"meta": {"settings": {"settle_tolerance": [True, 0.1]}}}, "settle_tolerance must be"),
    ({"meta": {"settings": {"settle_tolerance": [-0.1, 0.1]}}}, "settle_tolerance must be > 0"),
    ({"meta": {"settings": {"settle_tolerance": [0.1, 0.1, 0.1]}}}, "settle_tolerance must have"),
    ({"meta": {"segment_starts": [[0.0]] * 3}}, r"segment_starts are not one list per joint \(2\)"),
    ({"meta": {"segment_starts": "0.0"}}, "its segment_starts are not one list per joint"),
    ({"meta": {"segment_starts": [[0.0], "x"]}}, r"segment_starts\[1\] is not a list of times"),
    ({"meta": {"segment_starts": [[0.0], [True]]}}, r"segment_starts\[1\] is not a list of times"),
    ({"meta": {"segment_starts": [[0.0], [None]]}}, r"segment_starts\[1\] is not a list of times"),
    ({"meta": {"segment_starts": [[0.0, 0.2, 0.1], [0.0]]}},
     r"segment_starts\[0\] are not increasing times within the time axis \[0, 0.3\]"),
    ({"meta": {"segment_starts": [[-1.0], [0.0]]}}, r"segment_starts\[0\] are not increasing"),
    ({"meta": {"segment_starts": [[0.0], [0.0, 99.0]]}}, r"segment_starts\[1\] are not incr"),
    ({"text": '{"format": 1, "joint_names": ["joint1", "joint2"], "settings": {}, '
              '"segment_starts": [[0.0, 1e999], [0.0]]}'}, r"segment_starts\[0\] are not"),
]


@pytest.mark.parametrize("change, message", BAD_CONTENTS, ids=[m for _, m in BAD_CONTENTS])
def test_from_npz_refuses_what_to_npz_never_writes(tmp_path, good_npz, change, message):
    """Each entry is checked as it is read: a bad kind, shape, value or meta names path and why."""
    arrays = (_rows(good_npz, change["rows"]) if "rows" in change
              else change["arrays"](good_npz[0]) if "arrays" in change else None)
    path = _written(tmp_path, good_npz, arrays, change.get("meta"), change.get("text"))
    with pytest.raises(ivsrc.ParameterError, match="^path must be an .npz file that "
                                                   f"SimulationResult.to_npz wrote.*{message}"):
        ivsrc.SimulationResult.from_npz(path)


def test_from_npz_reads_back_what_the_checks_let_through(tmp_path, good_npz):
    """The good archive, NaN in s (no surface) and no segments at all read back as written."""
    arrays = {"s": np.full_like(good_npz[0]["s"], np.nan)}
    back = ivsrc.SimulationResult.from_npz(_written(tmp_path, good_npz, arrays,
                                                    {"segment_starts": []}))
    assert np.isnan(back.s).all() and back.segment_starts == ()
    np.testing.assert_array_equal(back.theta, good_npz[0]["theta"])


class _NoPath:
    def __fspath__(self):
        return 3


@pytest.mark.parametrize("path", [123, None, True, 1.5, ["r.npz"], _NoPath()],
                         ids=["int", "None", "bool", "float", "list", "bad-fspath"])
def test_from_npz_of_something_that_is_no_path_names_path(path):
    """A number, None or a list where a path belongs is a ParameterError naming path."""
    with pytest.raises(ivsrc.ParameterError, match=r"^path must be a path \(str or os.PathLike\)"):
        ivsrc.SimulationResult.from_npz(path)


def _refused_within(path, seconds=10.0):
    """The error from_npz(path) raises, from a thread that must end within ``seconds``.

    A FIFO opened for reading blocks until a writer comes: if the read hangs, a writer is
    opened (which releases it) and the test fails instead of hanging.
    """
    import threading

    out = {}

    def read():
        try:
            ivsrc.SimulationResult.from_npz(path)
        except Exception as exc:  # noqa: BLE001 - handed to the test, which checks it
            out["error"] = exc

    worker = threading.Thread(target=read, daemon=True)
    worker.start()
    worker.join(seconds)
    if worker.is_alive():
        with open(path, "wb"):  # releases a reader blocked in open()
            pass
        worker.join(seconds)
        pytest.fail(f"from_npz({path}) blocked")
    return out.get("error")


def test_from_npz_of_a_fifo_is_refused_before_it_is_opened(tmp_path):
    """A FIFO (whose open blocks until a writer comes) is refused at once, named a FIFO."""
    fifo = tmp_path / "r.npz"
    os.mkfifo(fifo)
    error = _refused_within(fifo)
    assert isinstance(error, ivsrc.ParameterError)
    assert "it is a FIFO, not a regular file" in str(error) and error.name == "path"


@pytest.mark.parametrize("path, kind", [("/dev/zero", "a device"), ("/dev/null", "a device"),
                                        ("{tmp}", "a directory")])
def test_from_npz_of_what_is_not_a_regular_file_is_refused(tmp_path, path, kind):
    """A device (which may never end) or a directory is refused, named for what it is."""
    path = path.replace("{tmp}", str(tmp_path))
    with pytest.raises(ivsrc.ParameterError, match=f"path must be .*it is {kind}, not a regular"):
        ivsrc.SimulationResult.from_npz(path)


def test_from_npz_of_a_symlink_to_a_fifo_is_refused(tmp_path):
    """The stat follows links: a link to a FIFO is a FIFO."""
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "r.npz").symlink_to(tmp_path / "fifo")
    error = _refused_within(tmp_path / "r.npz")
    assert isinstance(error, ivsrc.ParameterError) and "it is a FIFO" in str(error)


def test_from_npz_of_a_file_over_the_size_bound_is_refused_unread(tmp_path):
    """A file larger than MAX_NPZ_BYTES (a sparse one: no disk used) is refused by its size."""
    from ivsrc.sim.result import MAX_NPZ_BYTES

    path = tmp_path / "big.npz"
    with open(path, "wb") as fh:
        fh.truncate(MAX_NPZ_BYTES + 1)
    with pytest.raises(ivsrc.ParameterError, match=r"it has 8e\+09 bytes, over 8e\+09"):
        ivsrc.SimulationResult.from_npz(path)


def _claiming(path, size):
    """Rewrite the zip's central directory so its entries claim ``size`` bytes unpacked in all.

    What a zip bomb looks like to a reader that trusts it; the data itself is unchanged.
    """
    import struct

    data = bytearray(path.read_bytes())
    end = data.rindex(b"PK\x05\x06")
    count, _, start = struct.unpack_from("<HII", data, end + 10)
    each = min(0xFFFFFFF0, -(-size // count))  # ceil, below zip64's marker
    offset = start
    for _ in range(count):
        assert data[offset:offset + 4] == b"PK\x01\x02"
        struct.pack_into("<I", data, offset + 24, each)
        name, extra, comment = struct.unpack_from("<HHH", data, offset + 28)
        offset += 46 + name + extra + comment
    path.write_bytes(bytes(data))
    return path


def test_from_npz_of_an_archive_that_unpacks_over_the_bound_is_refused_unread(tmp_path,
                                                                                good_npz):
    """An archive whose entries claim more than MAX_NPZ_BYTES unpacked is refused before reading."""
    from ivsrc.sim.result import MAX_NPZ_BYTES

    path = _claiming(_written(tmp_path, good_npz), MAX_NPZ_BYTES + 1)
    with pytest.raises(ivsrc.ParameterError, match="its arrays unpack to .* bytes, over 8e"):
        ivsrc.SimulationResult.from_npz(path)


def test_from_npz_takes_a_bytes_path_and_a_symlink_to_a_file(tmp_path, good_npz):
    """A bytes path and a symlink to a regular file are paths to one: they read."""
    path = _written(tmp_path, good_npz)
    (tmp_path / "link.npz").symlink_to(path)
    for name in (os.fsencode(path), tmp_path / "link.npz"):
        assert ivsrc.SimulationResult.from_npz(name).joint_names == ("joint1", "joint2")


# --- to_pandas: one tidy frame ------------------------------------------------------------


@pytest.fixture(scope="module")
def tracked():
    """A tracking run under a torque limit (every optional array set) and its frame."""
    r = _run_with_everything(ivsrc.load_robot("two_link"))
    return r, r.to_pandas()


def test_frame_has_one_row_per_sample_and_joint(tracked):
    """T * n rows, the FRAME_COLUMNS in order; rows sample by sample, joints in their order."""
    from ivsrc.sim.result import FRAME_COLUMNS

    r, frame = tracked
    samples, n = r.theta.shape
    assert frame.shape == (samples * n, len(FRAME_COLUMNS))
    assert tuple(frame.columns) == FRAME_COLUMNS
    assert list(frame["joint"][:2 * n]) == list(r.joint_names) * 2
    np.testing.assert_array_equal(frame["time"].to_numpy()[::n], r.t)


def test_frame_columns_are_the_results_arrays(tracked):
    """Per joint, each column is the result's own array: t, theta, promised, theta_d, ..."""
    r, frame = tracked
    arrays = {"q": r.theta, "q_s_star": r.promised, "q_d": r.theta_d,
              "deviation": r.deviation, "tau": r.tau, "s": r.s}
    for j, name in enumerate(r.joint_names):
        rows = frame[frame["joint"] == name]
        np.testing.assert_array_equal(rows["time"].to_numpy(), r.t)
        for column, values in arrays.items():
            np.testing.assert_array_equal(rows[column].to_numpy(), values[:, j],
                                          err_msg=column)


def test_frame_q_d_is_nan_without_a_reference():
    """A result without theta_d has a q_d column of NaN (and its other columns as given)."""
    r = synthetic(np.array([[0.0, 1.0], [0.5, 2.0]]), np.zeros(2))
    frame = r.to_pandas()
    assert frame["q_d"].isna().all()
    np.testing.assert_array_equal(frame["q"].to_numpy(), r.theta.reshape(-1))


def test_frame_attrs_are_a_copy_of_the_settings(tracked):
    """attrs equal settings; changing them (nested too) leaves the result's settings unchanged."""
    r, _ = tracked
    frame = r.to_pandas()
    assert frame.attrs == r.settings and frame.attrs["h"] == r.settings["h"]
    before = json.dumps(r.settings)
    frame.attrs["q0"].append(99.0)
    frame.attrs["h"] = -1.0
    assert json.dumps(r.settings) == before


def test_changing_the_frame_leaves_the_result_as_it_was(tracked):
    """The frame holds copies: writing a cell does not write the result's array."""
    r, _ = tracked
    frame = r.to_pandas()
    first = float(r.theta[0, 0])
    frame.loc[0, "q"] = first + 1.0
    assert r.theta[0, 0] == first


def test_to_pandas_without_pandas_names_pandas_and_its_extra(without_pandas):
    """pandas missing: a MissingDependencyError (an ImportError and an IvsrcError)."""
    out = without_pandas(
        "import numpy as np\nimport ivsrc\nq = np.zeros((2, 1))\n"
        "r = ivsrc.SimulationResult(t=np.arange(2.0), theta=q, v=q, tau=q, s=q, theta_pred=q,\n"
        "                           v_pred=q, target=np.zeros(1), joint_names=('j',))\n"
        "assert issubclass(ivsrc.MissingDependencyError, ivsrc.IvsrcError)\n"
        "try:\n    r.to_pandas()")
    assert out == ('MissingDependencyError SimulationResult.to_pandas needs pandas, which '
                   'is not installed: pip install "ivsrc[pandas]" (or pip install pandas)')

"""The simulation result: arrays and metrics, the hand-off to everything downstream.

Metrics, plots, viewer and reports read a :class:`SimulationResult`; nothing
downstream re-simulates, and nothing rewrites one.
"""

from __future__ import annotations

import copy
import json
import math
import os
import stat
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, BinaryIO

import numpy as np

from .. import _validate
from ..errors import ParameterError, require_extra
from ..outputs import write_atomic, write_text_atomic

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from pandas import DataFrame

__all__ = ["SimulationResult", "SETTLE_TOLERANCE", "SETTLE_FRACTION", "NPZ_FORMAT",
           "MOVING_SPEED", "MAX_NPZ_BYTES", "FRAME_COLUMNS"]

#: The columns of :meth:`SimulationResult.to_pandas`, one row per sample and joint.
FRAME_COLUMNS = ("time", "joint", "q", "q_s_star", "q_d", "deviation", "tau", "s")
#: Version of the ``.npz`` layout :meth:`SimulationResult.to_npz` writes.
NPZ_FORMAT = 1
#: The arrays of a result, always present.
_ARRAYS = ("t", "theta", "v", "tau", "s", "theta_pred", "v_pred", "target", "saturated")
#: The arrays a result may lack (None).
_OPTIONAL = ("torque_limit", "theta_d", "prismatic", "theta_promised")
_DEG = 180.0 / math.pi
#: Largest .npz file :meth:`SimulationResult.from_npz` reads, and the most its arrays may
#: unpack to [bytes]: the longest run :func:`~ivsrc.sim.simulate.simulate` makes (1e7 samples) of a
#: 7-joint arm, every array present, is 4.6 GB.
MAX_NPZ_BYTES = 8_000_000_000
#: The arrays that are the motion itself: finite wherever a result holds them.
_FINITE = ("theta", "v", "tau", "theta_pred", "v_pred", "target", "theta_d", "theta_promised")
#: The arrays of booleans (per sample and joint, per joint).
_MASKS = ("saturated", "prismatic")
#: What reading an archive that is not one of ours raises (a corrupt deflate stream: zlib).
_UNREADABLE = (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error)
#: How the file is opened: never blocking (a FIFO swapped in after the stat), binary.
_OPEN_FLAGS = getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)

#: Smallest default final-error tolerance of :meth:`SimulationResult.settled` [rad] (0.1 deg).
SETTLE_TOLERANCE = math.radians(0.1)
#: Smallest default final-error tolerance of a prismatic joint [m] (0.1 mm).
SETTLE_TOLERANCE_M = 1e-4
#: Default tolerance as a fraction of each joint's move ``|target - q(0)|``.
SETTLE_FRACTION = 0.01
#: True joint speed above which the arm counts as moving [rad/s or m/s] (0.057 deg/s).
MOVING_SPEED = 1e-3


def _increment_spread(tau: np.ndarray, keep: np.ndarray | None = None) -> np.ndarray:
    """Standard deviation of ``tau``'s sample-to-sample increments (those ``keep`` marks)."""
    steps = np.diff(tau, axis=0)
    if keep is not None:
        steps = steps[keep]
    if steps.shape[0] < 2:
        return np.zeros(tau.shape[1])
    return np.std(steps, axis=0)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A sampled closed-loop motion and its predicted trajectory.

    All arrays have one row per sample ``t[k] = k h`` and one column per
    controlled joint, in the order of ``joint_names``. ``tau[k]`` is the
    torque applied from ``t[k]`` to ``t[k+1]``; ``s[k]`` the sampled surface.
    Joint coordinates (``theta``) are the true ones, not the measured ones;
    continuous joints are unwrapped from their first sample.

    Attributes:
        t: Sample times [s], shape ``(T,)``.
        theta: Joint coordinates ``q(t)`` [rad], shape ``(T, n)``.
        v: Joint velocities [rad/s].
        tau: Applied torques [N m].
        s: Sliding-surface values [rad/s] (NaN for controllers without one).
        theta_pred: Predicted (ideal sliding) coordinates ``q_s*`` [rad], as
            the controller predicted them, segment by segment where it
            re-seeded its prediction on the way (``theta`` itself for a
            controller that predicts nothing).
        v_pred: Predicted velocities [rad/s].
        target: Reference at the end [rad], shape ``(n,)`` (the target ``qd``).
        joint_names: Controlled joints.
        settings: What produced the run (robot, gains, h, ...), JSON-ready.
        segment_starts: Per joint, the start times [s] of its prediction
            segments (``()`` for a controller that predicts nothing).
        saturated: Per sample and joint, whether the actuator applied less
            than the command (``(T, n)`` bool; all False when nothing limits).
        torque_limit: The actuator's per-joint limit [N m] (inf where none),
            or None for an unlimited actuator.
        prismatic: Per joint, whether it is prismatic: its coordinates are in
            metres, and the metrics' ``*_deg`` values for it are in metres too.
        theta_d: The reference ``q_d(t)`` [rad], shape ``(T, n)`` (the target
            repeated for regulation), or None.
        theta_promised: The trajectory predicted before the motion [rad] where
            the prediction was re-seeded on the way (None: it was not, and the
            promise is ``theta_pred``). The run is scored against it.
    """

    t: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    s: np.ndarray
    theta_pred: np.ndarray
    v_pred: np.ndarray
    target: np.ndarray
    joint_names: tuple[str, ...]
    settings: dict[str, Any] = field(default_factory=dict)
    segment_starts: tuple[tuple[float, ...], ...] = ()
    saturated: np.ndarray | None = None
    torque_limit: np.ndarray | None = None
    theta_d: np.ndarray | None = None
    prismatic: np.ndarray | None = None
    theta_promised: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.saturated is None:
            object.__setattr__(self, "saturated", np.zeros(self.theta.shape, dtype=bool))

    @property
    def promised(self) -> np.ndarray:
        """``q_s*`` as predicted before the motion [rad], shape ``(T, n)``: the yardstick."""
        return self.theta_pred if self.theta_promised is None else self.theta_promised

    @property
    def deviation(self) -> np.ndarray:
        """``q - q_s*`` [rad], shape ``(T, n)``, against the prediction made before the motion."""
        return self.theta - self.promised

    @property
    def max_deviation(self) -> np.ndarray:
        """Max over samples of ``|q - q_s*|`` per joint [rad] (the promise's score)."""
        return np.max(np.abs(self.deviation), axis=0)

    @property
    def deviation_from_segments(self) -> np.ndarray:
        """``q - q_s*`` [rad] against the prediction segment in force (re-seeded on the way)."""
        return self.theta - self.theta_pred

    @property
    def max_deviation_from_segments(self) -> np.ndarray:
        """Max over samples of ``|q - q_s*|`` against the segments in force, per joint [rad]."""
        return np.max(np.abs(self.deviation_from_segments), axis=0)

    @property
    def reseed_times(self) -> tuple[tuple[float, ...], ...]:
        """Per joint, the times [s] its prediction was re-seeded (every segment but the first)."""
        if not self.segment_starts:
            return tuple(() for _ in self.joint_names)
        return tuple(tuple(starts[1:]) for starts in self.segment_starts)

    def promise(self, eps1: _validate.ArrayLike) -> dict[str, Any]:
        """Whether the arm stayed within ``eps1`` [rad] of the prediction made before it moved.

        Args:
            eps1: Accuracy [rad], one value or one per joint, > 0.

        Returns:
            JSON-ready ``{eps1_deg, kept, worst_joint, worst_time, worst_deg}``: the
            joint furthest over (or nearest to) its ``eps1`` and when.
        """
        n = self.theta.shape[1]
        eps = _validate.vector("eps1", eps1, n, unit="rad", broadcast=True, low=0.0)
        dev = np.abs(self.deviation)
        share = np.max(dev, axis=0) / eps
        j = int(np.argmax(share))
        k = int(np.argmax(dev[:, j]))
        return {"eps1_deg": (eps * _DEG).tolist(), "kept": bool(np.all(share <= 1.0)),
                "worst_joint": self.joint_names[j], "worst_time": float(self.t[k]),
                "worst_deg": float(dev[k, j] * _DEG)}

    @property
    def s0(self) -> np.ndarray:
        """``|s(0)|`` per joint [rad/s]."""
        return np.abs(self.s[0])

    @property
    def max_abs_s(self) -> np.ndarray:
        """Max over samples of ``|s|`` per joint [rad/s]."""
        return np.max(np.abs(self.s), axis=0)

    @property
    def overshoot(self) -> np.ndarray:
        """Largest travel past the target per joint [rad], 0 if none.

        "Past" is beyond ``target`` in the direction of travel from ``q[0]``;
        for a joint that starts on its target, any excursion counts.
        """
        direction = np.sign(self.target - self.theta[0])
        past = (self.theta - self.target) * direction
        still = direction == 0
        past[:, still] = np.abs(self.theta[:, still] - self.target[still])
        return np.maximum(np.max(past, axis=0), 0.0)

    @property
    def peak_torque(self) -> np.ndarray:
        """Max over samples of ``|tau|`` per joint [N m]."""
        return np.max(np.abs(self.tau), axis=0)

    @property
    def tracking(self) -> bool:
        """Whether the reference moved (``theta_d`` not constant over the run)."""
        return self.theta_d is not None and bool(np.ptp(self.theta_d, axis=0).max() > 0)

    @property
    def max_tracking_error(self) -> np.ndarray:
        """Max over samples of ``|q - q_d|`` per joint [rad] (NaN without a reference)."""
        if self.theta_d is None:
            return np.full(self.theta.shape[1], np.nan)
        return np.max(np.abs(self.theta - self.theta_d), axis=0)

    @property
    def saturated_fraction(self) -> np.ndarray:
        """Fraction of the samples in which each joint's torque was limited."""
        assert self.saturated is not None
        return np.mean(self.saturated, axis=0)

    @property
    def peak_torque_over_limit(self) -> np.ndarray:
        """Peak ``|tau|`` over the torque limit per joint (0 where there is no limit)."""
        if self.torque_limit is None:
            return np.zeros(self.theta.shape[1])
        return self.peak_torque / self.torque_limit

    def settle_tolerance(self) -> np.ndarray:
        """Default final-error tolerance per joint [rad or m]: max(0.1 deg, 1 % of the move).

        A prismatic joint's floor is 0.1 mm (:data:`SETTLE_TOLERANCE_M`).
        """
        move = np.abs(self.target - self.theta[0])
        floor = np.full(move.shape, SETTLE_TOLERANCE)
        if self.prismatic is not None:
            floor[self.prismatic] = SETTLE_TOLERANCE_M
        return np.maximum(floor, SETTLE_FRACTION * move)

    def settled(self, tolerance: _validate.ArrayLike | None = None) -> bool:
        """Whether every joint ends within ``tolerance`` [rad] of the target.

        Args:
            tolerance: One value or one per joint [rad], > 0 (default:
                :meth:`settle_tolerance`).
        """
        n = self.theta.shape[1]
        tol = (self.settle_tolerance() if tolerance is None else
               _validate.vector("tolerance", tolerance, n, unit="rad", broadcast=True, low=0.0))
        return bool(np.all(self.final_error <= tol))

    def _tolerance(self) -> np.ndarray:
        """The run's tolerance [rad]: ``settings["settle_tolerance"]``, else the default."""
        given = self.settings.get("settle_tolerance")
        return self.settle_tolerance() if given is None else np.asarray(given, dtype=float)

    @property
    def final_error(self) -> np.ndarray:
        """``|target - q|`` at the last sample per joint [rad]."""
        return np.abs(self.target - self.theta[-1])

    @property
    def prediction_segments(self) -> np.ndarray:
        """Number of prediction segments per joint (0 for a controller without one)."""
        if not self.segment_starts:
            return np.zeros(self.theta.shape[1], dtype=int)
        return np.array([len(x) for x in self.segment_starts])

    @property
    def last_saturation(self) -> float | None:
        """Time [s] of the last sample in which any joint was limited, or None."""
        assert self.saturated is not None
        rows = np.flatnonzero(self.saturated.any(axis=1))
        return float(self.t[rows[-1]]) if rows.size else None

    @property
    def max_deviation_after_saturation(self) -> np.ndarray:
        """Max ``|q - q_s*|`` after the last limited sample of any joint [rad] (all if none).

        The prediction is the segment in force: a joint re-seeded when it left
        saturation is measured against its new segment.
        """
        last = self.last_saturation
        rows = self.t > last if last is not None else slice(None)
        dev = np.abs(self.deviation_from_segments[rows])
        return np.max(dev, axis=0) if dev.size else np.zeros(self.theta.shape[1])

    @property
    def torque_noise(self) -> np.ndarray:
        """Standard deviation of the sample-to-sample torque increment per joint [N m].

        Over the whole run, the motion included: chatter, the noise the measurement
        puts into the torque (:doc:`docs/sensors.md </sensors>`), with the smooth motion's own
        rate of change in quadrature (0.011 N m on two_link's case 1 at 1 ms, exact
        measurements). What :func:`~ivsrc.analysis.noise.noise_gain` predicts.
        """
        return _increment_spread(self.tau)

    @property
    def moving(self) -> np.ndarray:
        """Per sample, whether the reference or the arm moves (any joint), shape ``(T,)``.

        The arm moves where a joint's true speed exceeds :data:`MOVING_SPEED`; the
        reference where ``q_d`` changes from one sample to the next.
        """
        arm = np.any(np.abs(self.v) > MOVING_SPEED, axis=1)
        if self.theta_d is None:
            return arm
        steps = np.any(np.diff(self.theta_d, axis=0) != 0.0, axis=1)
        return arm | np.r_[steps, False] | np.r_[False, steps]

    @property
    def torque_noise_moving(self) -> np.ndarray:
        """:attr:`torque_noise` over the samples where the reference or the arm moves [N m]."""
        return _increment_spread(self.tau, self.moving[:-1])

    @property
    def peak_torque_step(self) -> np.ndarray:
        """Largest sample-to-sample change of the torque per joint [N m]."""
        if self.tau.shape[0] < 2:
            return np.zeros(self.tau.shape[1])
        return np.max(np.abs(np.diff(self.tau, axis=0)), axis=0)

    @property
    def rms_torque(self) -> np.ndarray:
        """Root mean square of ``tau`` per joint [N m]."""
        return np.sqrt(np.mean(self.tau**2, axis=0))

    def metrics(self) -> dict[str, Any]:
        """Per-joint metrics, JSON-ready: angles in degrees, as labelled.

        A prismatic joint's ``*_deg`` values are in metres (``units`` says ``"m"``).
        """
        n = self.theta.shape[1]
        slide = np.zeros(n, dtype=bool) if self.prismatic is None else self.prismatic
        deg = np.where(slide, 1.0, 180.0 / math.pi)
        surface = bool(np.all(np.isfinite(self.s)))
        return {
            "joint_names": list(self.joint_names),
            "units": ["m" if p else "deg" for p in slide],
            "max_deviation_deg": (self.max_deviation * deg).tolist(),
            # A controller without a sliding surface has none to report (not NaN).
            "s0": self.s0.tolist() if surface else None,
            "max_abs_s": self.max_abs_s.tolist() if surface else None,
            # Travel past the target means nothing for a moving reference.
            "overshoot_deg": (self.overshoot * deg).tolist() if not self.tracking else None,
            "peak_torque": self.peak_torque.tolist(),
            "rms_torque": self.rms_torque.tolist(),
            "torque_noise": self.torque_noise.tolist(),
            "torque_noise_moving": self.torque_noise_moving.tolist(),
            "peak_torque_step": self.peak_torque_step.tolist(),
            "final_error_deg": (self.final_error * deg).tolist(),
            "settle_tolerance_deg": (self._tolerance() * deg).tolist(),
            "settled": self.settled(self._tolerance()),
            "peak_torque_over_limit": self.peak_torque_over_limit.tolist(),
            "saturated_fraction": self.saturated_fraction.tolist(),
            "prediction_segments": self.prediction_segments.tolist(),
            "max_deviation_from_segments_deg":
                (self.max_deviation_from_segments * deg).tolist(),
            "reseed_times": [list(x) for x in self.reseed_times],
            "max_tracking_error_deg": None if self.theta_d is None
            else (self.max_tracking_error * deg).tolist(),
            "max_deviation_after_saturation_deg":
                (self.max_deviation_after_saturation * deg).tolist(),
        }

    def to_dict(self) -> dict[str, Any]:
        """Metrics plus ``settings`` (no time series)."""
        return {**self.metrics(), "settings": self.settings}

    def write_json(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_dict` as JSON, whole or not at all."""
        write_text_atomic(path, json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n",
                          name="json")

    def to_npz(self, path: str | os.PathLike[str]) -> None:
        """Write the time series, settings and prediction segments to ``path`` (``.npz``).

        Whole or not at all; :meth:`from_npz` reads it back equal, array for array.
        """
        arrays: dict[str, np.ndarray] = {k: np.asarray(getattr(self, k)) for k in _ARRAYS}
        arrays.update({k: np.asarray(getattr(self, k)) for k in _OPTIONAL
                       if getattr(self, k) is not None})
        meta = {"format": NPZ_FORMAT, "joint_names": list(self.joint_names),
                "settings": self.settings,
                "segment_starts": [list(x) for x in self.segment_starts]}
        arrays["meta"] = np.array(json.dumps(meta, allow_nan=False))
        save: Any = np.savez_compressed  # numpy's stubs cannot type **arrays
        write_atomic(path, lambda fh: save(fh, **arrays), name="path")

    def to_pandas(self) -> DataFrame:
        """The time series as one tidy (long) pandas frame: one row per sample and joint.

        Rows run sample by sample, the joints in the order of ``joint_names`` within
        each sample, so the frame has ``T * n`` rows and the columns
        :data:`FRAME_COLUMNS`:

        - ``time``: the sample time ``t`` [s];
        - ``joint``: the joint's name;
        - ``q``: the joint coordinate ``theta`` [rad] (m for a prismatic joint);
        - ``q_s_star``: the ideal sliding trajectory ``q_s*`` predicted before the
          motion, :attr:`promised` [rad];
        - ``q_d``: the reference ``theta_d`` [rad] (NaN if the result has none);
        - ``deviation``: ``q - q_s*``, :attr:`deviation` [rad];
        - ``tau``: the applied torque [N m] (N for a prismatic joint);
        - ``s``: the sliding surface [rad/s] (NaN for a controller without one).

        ``DataFrame.attrs`` holds a deep copy of :attr:`settings`: changing one
        leaves the other as it was. ``frame.pivot(index="time", columns="joint",
        values="q")`` gives back the wide ``(T, n)`` layout.

        Raises:
            MissingDependencyError: pandas is not installed (``pip install
                "ivsrc[pandas]"``); it is an ``ImportError`` too.
        """
        pd = require_extra("pandas", "pandas", "SimulationResult.to_pandas")
        samples, n = self.theta.shape
        ref = np.full(self.theta.shape, np.nan) if self.theta_d is None else self.theta_d
        frame = pd.DataFrame({
            "time": np.repeat(np.asarray(self.t, dtype=float), n),
            "joint": np.tile(np.array(self.joint_names, dtype=object), samples),
            **{name: np.asarray(values, dtype=float).reshape(-1) for name, values in (
                ("q", self.theta), ("q_s_star", self.promised), ("q_d", ref),
                ("deviation", self.deviation), ("tau", self.tau), ("s", self.s))}})
        frame.attrs = copy.deepcopy(self.settings)
        return frame

    @classmethod
    def from_npz(cls, path: str | os.PathLike[str]) -> SimulationResult:
        """Read a result :meth:`to_npz` wrote, checking everything it holds.

        Raises:
            ParameterError: ``path`` is not a path, or not such a file: missing, not a
                regular file (a FIFO, a directory, a device; refused before it is
                opened), over :data:`MAX_NPZ_BYTES` packed or unpacked, not an ``.npz``
                archive, an entry or the format version missing, or contents that are
                out of range or disagree: arrays of other kinds or shapes, no samples,
                a time axis that is not finite and increasing, a motion that is not
                finite, joint names that are not distinct names, settings that are not
                a JSON object (nested at most 32 deep), or segment starts that are not
                increasing times within the time axis, one list per joint.
        """
        name = _npz_path(path)

        def refuse(why: str) -> ParameterError:
            return ParameterError("path", name, "an .npz file that "
                                  f"SimulationResult.to_npz wrote (format {NPZ_FORMAT}); {why}")
        with _open_regular(name, refuse) as fh:
            try:
                data = np.load(fh, allow_pickle=False)
            except _UNREADABLE as exc:
                raise refuse(f"it cannot be read as one ({type(exc).__name__})") from None
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise refuse("it holds a single array (.npy), not an archive")
            with data:
                meta, fields = _npz_entries(data, refuse)
        problem = _npz_problem(fields, meta)
        if problem:
            raise refuse(problem)
        return cls(joint_names=tuple(meta["joint_names"]), settings=meta["settings"],
                   segment_starts=tuple(tuple(x) for x in meta["segment_starts"]), **fields)

    def plot(self) -> Figure:
        """A quick look: per joint, q with q_s* (and q_d), the deviation q - q_s*, and tau.

        Degrees for angles (metres for a prismatic joint), N m for torques; the torque
        limit is drawn dashed where there is one. Built with matplotlib's object API, so
        no global backend state changes; in Jupyter the figure displays as a cell's value
        once the inline backend is on (``%matplotlib inline``, or any ``pyplot`` import).
        """
        from matplotlib.figure import Figure

        n = self.theta.shape[1]
        scale = np.where(self.prismatic if self.prismatic is not None else np.zeros(n, bool),
                         1.0, _DEG)
        fig = Figure(figsize=(4.2 * n, 7.5), layout="constrained")
        axes = fig.subplots(3, n, sharex=True, squeeze=False)
        for j, name in enumerate(self.joint_names):
            unit = "m" if scale[j] == 1.0 else "deg"
            top, mid, low = axes[:, j]
            top.plot(self.t, self.theta[:, j] * scale[j], label="q (simulated)")
            top.plot(self.t, self.theta_pred[:, j] * scale[j], "k--", lw=0.9,
                     label="q_s* (predicted)")
            if self.theta_d is not None:
                top.plot(self.t, self.theta_d[:, j] * scale[j], ":", color="gray",
                         label="q_d (reference)")
            top.set(title=name, ylabel=f"position [{unit}]")
            mid.plot(self.t, self.deviation[:, j] * scale[j], color="tab:red")
            mid.set(ylabel=f"deviation q - q_s* [{unit}]")
            low.plot(self.t, self.tau[:, j], color="tab:green")
            if self.torque_limit is not None and np.isfinite(self.torque_limit[j]):
                for sign in (-1.0, 1.0):
                    low.axhline(sign * self.torque_limit[j], color="k", ls="--", lw=0.8)
            low.set(xlabel="time [s]", ylabel="torque [N m]")
            for ax in axes[:, j]:
                ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize="small")
        return fig


def _npz_path(path: object) -> str | bytes:
    """``path`` as a file system path (str or bytes), or a ParameterError naming ``path``."""
    if isinstance(path, (str, bytes, os.PathLike)):
        try:
            return os.fspath(path)
        except TypeError:  # a PathLike whose __fspath__ returns no path
            pass
    raise ParameterError("path", path, "a path (str or os.PathLike) to an .npz file")


def _file_problem(info: os.stat_result) -> str:
    """What makes the file ``info`` describes unfit to read ('' if nothing)."""
    mode = info.st_mode
    if not stat.S_ISREG(mode):
        kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "not a file")
        return f"it is {kind}, not a regular file"
    if info.st_size > MAX_NPZ_BYTES:
        return f"it has {info.st_size:.4g} bytes, over {MAX_NPZ_BYTES:.4g}"
    return ""


def _open_regular(path: str | bytes, refuse: Callable[[str], ParameterError]) -> BinaryIO:
    """``path`` opened for reading, once it is known to be a regular file of bounded size.

    Opening a FIFO blocks until a writer comes, and a device such as ``/dev/zero``
    never ends: both are refused from ``os.stat`` before the open. The open itself
    cannot block (``O_NONBLOCK``, no effect on a regular file), and ``fstat`` of what
    was opened catches a file swapped for a FIFO in between.
    """
    try:
        problem = _file_problem(os.stat(path))
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        raise refuse(f"it cannot be read as one ({type(exc).__name__})") from None
    if problem:
        raise refuse(problem)
    try:
        fd = os.open(path, os.O_RDONLY | _OPEN_FLAGS)
    except OSError as exc:
        raise refuse(f"it cannot be read as one ({type(exc).__name__})") from None
    fh = os.fdopen(fd, "rb")
    problem = _file_problem(os.fstat(fd))
    if problem:
        fh.close()
        raise refuse(problem)
    return fh


def _no_constant(word: str) -> None:
    """Refuse JSON's ``NaN`` and ``Infinity`` (``to_npz`` writes none)."""
    raise ValueError(f"{word} is not a JSON number")


def _npz_entries(data: Any, refuse: Callable[[str], ParameterError]
                 ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The archive's meta (a JSON object) and arrays, read once their sizes are bounded.

    Raises:
        ParameterError: by ``refuse``: too large unpacked, an entry missing or unreadable,
            a meta that is not JSON, nests too deep, or is of another format.
    """
    unpacked = sum(info.file_size for info in data.zip.infolist())
    if unpacked > MAX_NPZ_BYTES:  # a small archive may unpack to anything (a zip bomb)
        raise refuse(f"its arrays unpack to {unpacked:.4g} bytes, over {MAX_NPZ_BYTES:.4g}")
    missing = [k for k in ("meta", *_ARRAYS) if k not in data.files]
    if missing:
        raise refuse(f"it has no {', '.join(missing)}")
    try:
        entry = data["meta"]
        fields: dict[str, Any] = {k: data[k] for k in _ARRAYS}
        fields.update({k: data[k] if k in data.files else None for k in _OPTIONAL})
    except (*_UNREADABLE, TypeError) as exc:
        raise refuse(f"an entry does not read ({exc.__class__.__name__})") from None
    meta = _meta(entry, refuse)
    if not isinstance(meta, dict) or type(meta.get("format")) is not int \
            or meta["format"] != NPZ_FORMAT:
        got = meta.get("format") if isinstance(meta, dict) else None
        raise refuse(f"its format is {got!r}")
    return meta, fields


def _meta(entry: np.ndarray, refuse: Callable[[str], ParameterError]) -> Any:
    """The meta entry's JSON, read once it is known to be a text of bounded nesting."""
    if entry.dtype.kind != "U" or entry.ndim != 0:
        raise refuse(f"its meta is not a JSON text (dtype {entry.dtype}, shape {entry.shape})")
    text = str(entry[()])
    if not _validate.json_depth_ok(text):
        raise refuse(f"its meta nests deeper than {_validate.MAX_JSON_DEPTH}")
    try:
        return json.loads(text, parse_constant=_no_constant)
    except ValueError as exc:  # not JSON, NaN or Infinity, an integer of 4300+ digits
        raise refuse(f"its meta is not JSON ({exc})") from None


def _npz_problem(fields: dict[str, Any], meta: dict[str, Any]) -> str:
    """What is wrong with a read result ('' if nothing): names, arrays, values, meta."""
    names = meta.get("joint_names")
    if not isinstance(names, list) or not names or not all(
            isinstance(n, str) and n for n in names):
        return "its joint_names are not a list of names"
    if len(set(names)) != len(names):
        return f"its joint_names name a joint twice ({names})"
    if not all(k in meta for k in ("settings", "segment_starts")):
        return "its meta lacks settings or segment_starts"
    return (_arrays_problem(fields, len(names)) or _values_problem(fields)
            or _settings_problem(meta["settings"], len(names))
            or _segments_problem(meta["segment_starts"], len(names), fields["t"]))


def _arrays_problem(fields: dict[str, Any], n: int) -> str:
    """Kinds and shapes: numbers (booleans for the masks), one row per sample, ``n`` columns."""
    t = fields["t"]
    rows = t.shape[0] if t.ndim == 1 else -1
    shapes = {"t": (rows,), "target": (n,), "torque_limit": (n,), "prismatic": (n,)}
    for key, value in fields.items():
        if value is None:
            continue
        if key in _MASKS and value.dtype.kind != "b":
            return f"{key} is not booleans (dtype {value.dtype})"
        if key not in _MASKS and value.dtype.kind not in "fiu":
            return f"{key} is not numeric (dtype {value.dtype})"
        want = shapes.get(key, (rows, n))
        if value.shape != want:
            return f"{key} has shape {value.shape}, not {want} (samples x joints)"
    if t.size == 0:
        return "it holds no samples"
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        return "its time axis t is not finite and increasing"
    return ""


def _values_problem(fields: dict[str, Any]) -> str:
    """The motion finite, ``s`` finite or NaN (no surface), torque limits > 0 or inf."""
    for key in _FINITE:
        if fields[key] is not None and not np.all(np.isfinite(fields[key])):
            return f"{key} is not finite"
    if np.any(np.isinf(fields["s"])):
        return "s is infinite (NaN marks a controller without a surface)"
    limit = fields["torque_limit"]
    if limit is not None and not np.all(limit > 0):  # NaN fails the compare too
        return "torque_limit is not > 0 (inf: no limit)"
    return ""


def _settings_problem(settings: object, n: int) -> str:
    """A JSON object; its ``settle_tolerance``, if any, one value or ``n`` values > 0."""
    if not isinstance(settings, dict):
        return "its settings are not a JSON object"
    tol = settings.get("settle_tolerance")
    if tol is None:
        return ""
    try:
        _validate.numbers("settle_tolerance", tol, "numbers")
        _validate.vector("settle_tolerance", tol, n, broadcast=True, low=0.0)
    except ParameterError as exc:
        return f"its settings' {exc}"
    return ""


def _segments_problem(starts: object, n: int, t: np.ndarray) -> str:
    """Per joint (or none at all), prediction segment starts: increasing times within ``t``."""
    if not isinstance(starts, list) or (starts and len(starts) != n):
        return f"its segment_starts are not one list per joint ({n}) or none"
    for j, joint in enumerate(starts):
        if not isinstance(joint, list) or any(
                isinstance(x, bool) or not isinstance(x, (int, float)) for x in joint):
            return f"its segment_starts[{j}] is not a list of times [s]"
        times = np.array(joint, dtype=float)
        if times.size and not (np.all(np.isfinite(times)) and np.all(np.diff(times) >= 0)
                               and t[0] <= times[0] and times[-1] <= t[-1]):
            return (f"its segment_starts[{j}] are not increasing times within the time axis "
                    f"[{t[0]:g}, {t[-1]:g}] s")
    return ""

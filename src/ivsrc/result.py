"""The simulation result: arrays and metrics, the hand-off to everything downstream.

Metrics, plots, viewer and reports read a :class:`SimulationResult`; nothing
downstream re-simulates.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import OutputPathError

__all__ = ["SimulationResult", "write_text_atomic", "check_writable", "publish"]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A sampled closed-loop motion and its predicted trajectory.

    All arrays have one row per sample ``t[k] = k h`` and one column per
    controlled joint, in the order of ``joint_names``. ``tau[k]`` is the
    torque held from ``t[k]`` to ``t[k+1]``; ``s[k]`` the sampled surface.

    Attributes:
        t: Sample times [s], shape ``(T,)``.
        q: Joint coordinates [rad], shape ``(T, n)``.
        v: Joint velocities [rad/s].
        tau: Torques [N m].
        s: Sliding-surface values [rad/s] (NaN for controllers without one).
        q_pred: Predicted (ideal sliding) coordinates ``q_s*`` [rad].
        v_pred: Predicted velocities [rad/s].
        target: Reference ``qd`` [rad], shape ``(n,)``.
        joint_names: Controlled joints.
        settings: What produced the run (robot, gains, h, ...), JSON-ready.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    s: np.ndarray
    q_pred: np.ndarray
    v_pred: np.ndarray
    target: np.ndarray
    joint_names: tuple[str, ...]
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def deviation(self) -> np.ndarray:
        """``q - q_s*`` [rad], shape ``(T, n)``."""
        return self.q - self.q_pred

    @property
    def max_deviation(self) -> np.ndarray:
        """Max over samples of ``|q - q_s*|`` per joint [rad]."""
        return np.max(np.abs(self.deviation), axis=0)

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
        direction = np.sign(self.target - self.q[0])
        past = (self.q - self.target) * direction
        still = direction == 0
        past[:, still] = np.abs(self.q[:, still] - self.target[still])
        return np.maximum(np.max(past, axis=0), 0.0)

    @property
    def peak_torque(self) -> np.ndarray:
        """Max over samples of ``|tau|`` per joint [N m]."""
        return np.max(np.abs(self.tau), axis=0)

    @property
    def rms_torque(self) -> np.ndarray:
        """Root mean square of ``tau`` per joint [N m]."""
        return np.sqrt(np.mean(self.tau**2, axis=0))

    def metrics(self) -> dict[str, Any]:
        """Per-joint metrics, JSON-ready (angles in degrees, as labelled)."""
        deg = 180.0 / math.pi
        return {
            "joint_names": list(self.joint_names),
            "max_deviation_deg": (self.max_deviation * deg).tolist(),
            "s0": self.s0.tolist(),
            "max_abs_s": self.max_abs_s.tolist(),
            "overshoot_deg": (self.overshoot * deg).tolist(),
            "peak_torque": self.peak_torque.tolist(),
            "rms_torque": self.rms_torque.tolist(),
            "final_error_deg": (np.abs(self.target - self.q[-1]) * deg).tolist(),
        }

    def to_dict(self) -> dict[str, Any]:
        """Metrics plus ``settings`` (no time series)."""
        return {**self.metrics(), "settings": self.settings}

    def write_json(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_dict` as JSON, whole or not at all."""
        write_text_atomic(path, json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n",
                          name="json")


def check_writable(path: str | os.PathLike[str], name: str) -> Path:
    """Fail early if ``path`` cannot be created (its folder must exist and be writable).

    Raises:
        OutputPathError: the folder is missing, not writable, or ``path`` is a folder.
    """
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise OutputPathError(name, str(path), "is a folder")
    if not folder.is_dir():
        raise OutputPathError(name, str(path), f"is in a folder that does not exist ({folder})")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputPathError(name, str(path), f"is in a folder that is not writable ({folder})")
    return p


def publish(tmp: str, path: str | os.PathLike[str]) -> None:
    """Give a finished temporary file the usual permissions and rename it into place.

    ``mkstemp`` creates files readable by their owner only; a result file
    should get what any new file gets (0666 less the umask).
    """
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)
    os.replace(tmp, path)


def write_text_atomic(path: str | os.PathLike[str], text: str, *, name: str = "path") -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename.

    Raises:
        OutputPathError: the file cannot be written.
    """
    p = check_writable(path, name)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent or ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        publish(tmp, p)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OutputPathError(name, str(path),
                                  f"could not be written: {exc.strerror}") from None
        raise

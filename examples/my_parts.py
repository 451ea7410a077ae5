"""Parts of your own in a scenario file
====================================

Parts of your own as a scenario names them: a module of frozen dataclasses, importable.
A scenario file names a part of yours ``kind = "module:Class"`` and gives its
fields; the module is found on the scenario's ``paths`` and in the file's own
folder (a sweep's workers get both), so it runs from the command line, in a
sweep on every executor and in a design. Each part here is a frozen
dataclass whose fields are its settings, so a sweep changes one with
``dataclasses.replace`` (``--dimension reference.amplitude 0.05 0.2``):

- ``Chirp``: a reference whose frequency rises from ``f0`` to ``f1``;
- ``LowPassObserverSpec``: the low-pass time-delay observer of
  ``custom_observer.py``, bound by the controller to its model and ``h``.

``custom_plant.SpringPlantSpec`` and ``custom_actuator.SlewLimitSpec`` are the
plant and the drive; ``custom_scenario.toml`` puts the four together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pinocchio as pin
from custom_observer import LowPassTimeDelayObserver

import ivsrc


@dataclass(frozen=True, eq=False)
class Chirp(ivsrc.Reference):
    """``theta_d = center + amplitude sin(phi(t))``, the frequency rising from f0 to f1.

    ``phi' = 2 pi (f0 + (f1 - f0) t / sweep_time)``: f1 is reached at ``sweep_time`` and the
    rise goes on after it.

    Args:
        center: The centre [rad], one per joint.
        amplitude: The amplitude [rad], every joint.
        f0: The starting frequency [Hz].
        f1: The frequency at ``sweep_time`` [Hz].
        sweep_time: When the frequency is f1 [s].
    """

    center: tuple[float, ...]
    amplitude: float = 0.1
    f0: float = 0.2
    f1: float = 1.0
    sweep_time: float = 2.0
    n: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", tuple(float(x) for x in self.center))
        object.__setattr__(self, "n", len(self.center))
        if not (self.sweep_time > 0 and math.isfinite(self.amplitude)):
            raise ivsrc.ParameterError("reference", self, "a positive sweep_time and a finite "
                                       "amplitude")

    def sample(self, t: np.ndarray) -> ivsrc.ReferenceSample:
        """The chirp at every time of ``t`` [s] (vectorized)."""
        t = np.asarray(t, dtype=float).reshape(-1, 1)
        rise = (self.f1 - self.f0) / self.sweep_time
        phi = 2 * np.pi * (self.f0 * t + 0.5 * rise * t**2)
        dphi, ddphi = 2 * np.pi * (self.f0 + rise * t), 2 * np.pi * rise
        a, c = self.amplitude, np.array(self.center)
        return ivsrc.ReferenceSample(c + a * np.sin(phi), np.tile(a * np.cos(phi) * dphi,
                                                                  (1, self.n)),
                                     np.tile(a * (np.cos(phi) * ddphi - np.sin(phi) * dphi**2),
                                             (1, self.n)))

    def at(self, t: float) -> ivsrc.ReferenceSample:
        """The chirp at ``t`` [s]."""
        theta, dtheta, ddtheta = self.sample(np.array([t]))
        return ivsrc.ReferenceSample(theta[0], dtheta[0], ddtheta[0])


@dataclass(frozen=True)
class LowPassObserverSpec(ivsrc.ObserverSpec):
    """``LowPassTimeDelayObserver`` (custom_observer.py) at ``bandwidth`` [Hz], bound for you."""

    kind: ClassVar[str] = "low_pass"
    bandwidth: float = 50.0

    def bind(self, robot: ivsrc.Robot, model: pin.Model, h: float) -> LowPassTimeDelayObserver:
        """The observer on the controller's nominal ``model`` at its ``h`` [s]."""
        return LowPassTimeDelayObserver(model, h, self.bandwidth)

"""A plant whose true parameters change during the motion (a payload picked up or dropped).

:class:`SwitchedPlant` holds one plant per phase and hands the state from
one to the next at the sample boundary: phase ``i`` starts at the first
sample ``t_k = k h >= T_i``. The controller is not told; it sees the change
only through the measurements (the time-delay observer's estimate absorbs
it within a sample or two, ``docs/friction.md``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import _validate
from .._choices import DEFAULT_FRICTION_MODEL
from ..errors import ParameterError
from ..model.parameters import ParameterSet
from ..model.robot import Robot
from .plant import COULOMB_VELOCITY, PinocchioPlant, Plant, PlantState

__all__ = ["SwitchedPlant"]

#: Relative tolerance on a switch time that falls on a sample (float grids).
_ON_GRID = 1e-9


class SwitchedPlant(Plant):
    """Phases ``(T_i, plant_i)``: from the first sample at or after ``T_i``, ``plant_i`` runs.

    Args:
        phases: ``(start time [s], plant)`` pairs; the first starts at 0, the
            times increase, and every plant simulates the same robot.
    """

    def __init__(self, phases: Sequence[tuple[float, Plant]]) -> None:
        if isinstance(phases, (str, bytes)) or not isinstance(phases, (list, tuple)):
            raise ParameterError("phases", phases, "a list of (time [s], plant) pairs")
        phases = list(phases)
        if not phases:
            raise ParameterError("phases", phases, "at least one (time, plant) pair")
        times = []
        for i, item in enumerate(phases):
            if not (isinstance(item, (tuple, list)) and len(item) == 2):
                raise ParameterError(f"phases[{i}]", item, "a (time [s], plant) pair")
            times.append(_validate.scalar(f"phases[{i}] time", item[0], unit="s", low=0.0,
                                          low_open=False))
            _validate.instance(f"phases[{i}] plant", item[1], Plant, "an ivsrc.Plant")
        if times[0] != 0.0:
            raise ParameterError("phases[0] time", times[0], "0 (the first phase starts the run)")
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ParameterError("phases", times, "start times in increasing order [s]")
        self.plants: tuple[Plant, ...] = tuple(p for _, p in phases)
        self.robot = self.plants[0].robot
        if any(p.robot is not self.robot for p in self.plants):
            raise ParameterError("phases", "plants of different robots", "plants of one robot")
        self.times = tuple(times)
        self.reset()

    @classmethod
    def from_parameters(cls, robot: Robot, schedule: Sequence[tuple[float, ParameterSet]], *,
                        coulomb_velocity: float = COULOMB_VELOCITY,
                        friction_model: str = DEFAULT_FRICTION_MODEL) -> SwitchedPlant:
        """One :class:`~ivsrc.sim.plant.PinocchioPlant` per ``(time [s], parameters)`` phase."""
        return cls([(t, PinocchioPlant(robot, p, coulomb_velocity=coulomb_velocity,
                                       friction_model=friction_model))
                    for t, p in schedule])

    @property
    def active(self) -> int:
        """Index of the phase in force."""
        return self._active

    def reset(self) -> None:
        """Back to the first phase (and reset every plant)."""
        self._active = 0
        self._step = self.plants[0].step
        for plant in self.plants:
            plant.reset()

    def sample(self, t: float) -> None:
        """Switch to the last phase whose start time is at or before ``t`` [s]."""
        nxt = self._active + 1
        while nxt < len(self.times) and t >= self.times[nxt] * (1.0 - _ON_GRID) - _ON_GRID:
            self._active = nxt
            nxt += 1
        self._step = self.plants[self._active].step

    def substeps(self, dt: float) -> int:
        """The most sub-steps any phase takes in a step of ``dt`` [s]."""
        return max(p.substeps(dt) for p in self.plants)

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> PlantState:
        """The phase in force's step."""
        return self._step(q, v, tau, dt)

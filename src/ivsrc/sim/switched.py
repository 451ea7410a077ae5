"""A plant whose true parameters change during the motion (a payload picked up or dropped).

:class:`SwitchedPlant` holds one plant per phase and hands the state from
one to the next at the sample boundary: phase ``i`` starts at the first
sample ``t_k = k h >= T_i``. The controller is not told; it sees the change
only through the measurements (the time-delay observer's estimate absorbs
it within a sample or two, :doc:`docs/friction.md </friction>`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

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

    Raises:
        ParameterError: ``phases`` is not such a list (naming the phase and its part).
        PartError: a phase's plant is not an :class:`~ivsrc.sim.plant.Plant`.
    """

    def __init__(self, phases: Sequence[tuple[float, Plant]]) -> None:
        times, parts = _phases("phases", phases, "plant", Plant, "an ivsrc.Plant")
        self.plants: tuple[Plant, ...] = tuple(parts)
        self.robot = self.plants[0].robot
        if any(p.robot is not self.robot for p in self.plants):
            raise ParameterError("phases", "plants of different robots", "plants of one robot")
        self.times = tuple(times)
        self.reset()

    @classmethod
    def from_parameters(cls, robot: Robot, schedule: Sequence[tuple[float, ParameterSet]], *,
                        coulomb_velocity: float = COULOMB_VELOCITY,
                        friction_model: str = DEFAULT_FRICTION_MODEL) -> SwitchedPlant:
        """One :class:`~ivsrc.sim.plant.PinocchioPlant` per ``(time [s], parameters)`` phase.

        Raises:
            ParameterError: ``schedule`` is not a list of such pairs, the first at 0 and
                the times increasing (naming the pair and its part), or a plant's
                setting is refused.
            PartError: ``robot`` is not an :class:`~ivsrc.model.robot.Robot`, or a phase's
                parameters are not an :class:`~ivsrc.model.parameters.ParameterSet`.
        """
        # Checked before any plant is made: each costs its friction's stiffness rate (the
        # robot and the settings are checked by the first).
        times, sets = _phases("schedule", schedule, "parameters", ParameterSet,
                              "an ivsrc.ParameterSet")
        return cls([(t, PinocchioPlant(robot, p, coulomb_velocity=coulomb_velocity,
                                       friction_model=friction_model))
                    for t, p in zip(times, sets, strict=True)])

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


def _phases(name: str, pairs: object, part: str, cls: type, expected: str
            ) -> tuple[list[float], list[Any]]:
    """The start times [s] and the parts of ``(time, part)`` pairs, checked.

    The first time is 0, the times increase, every part is a ``cls``.

    Raises:
        ParameterError: naming ``name``, or ``name[i] time`` / ``name[i]``.
        PartError: naming ``name[i] <part>``.
    """
    if isinstance(pairs, (str, bytes)) or not isinstance(pairs, (list, tuple)):
        raise ParameterError(name, pairs, f"a list of (time [s], {part}) pairs")
    if not pairs:
        raise ParameterError(name, pairs, f"at least one (time, {part}) pair")
    times, parts = [], []
    for i, item in enumerate(pairs):
        if not (isinstance(item, (tuple, list)) and len(item) == 2):
            raise ParameterError(f"{name}[{i}]", item, f"a (time [s], {part}) pair")
        times.append(_validate.scalar(f"{name}[{i}] time", item[0], unit="s", low=0.0,
                                      low_open=False))
        _validate.instance(f"{name}[{i}] {part}", item[1], cls, expected)
        parts.append(item[1])
    if times[0] != 0.0:
        raise ParameterError(f"{name}[0] time", times[0], "0 (the first phase starts the run)")
    if any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise ParameterError(name, times, "start times in increasing order [s]")
    return times, parts

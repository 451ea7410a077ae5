"""A sweep: a scenario plus the dimensions its draws vary, and the points of the box.

A :class:`Dimension` is a range of one field of the scenario: a field path
(``"controller.kx1"``, ``"truth.mass_scale"``, ``"reference.frequency"``, ...;
any part's field, yours included, changed with ``dataclasses.replace``)
or one of the named dimensions of :data:`DIMENSIONS` (``mass_error`` is
``truth.mass_scale = 1 + e``, ``payload`` a point mass at ``payload_frame``,
``noise_q`` the sensor's position noise, ``link:<name>`` one link's mass
error, ...). :class:`SweepSpec` is picklable and stored beside the results,
so a sweep can be resumed; both ends of every range are applied to the
scenario when the spec is made, so a value the part refuses fails before
any draw, naming the field.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, fields, is_dataclass, replace
from typing import Any

import numpy as np

from ... import _validate
from ...errors import ParameterError, PartError
from ...model.parameters import MAX_MASS_ERROR, MAX_PAYLOAD, ParameterSet, Payload, build_model
from ...scenario.scenario import Scenario
from ...sim.joint_sensor import JointSensorSpec
from ...sim.mujoco_plant import MujocoPlantSpec
from ...sim.sensor import PerfectSensor

__all__ = ["Dimension", "SweepSpec", "points", "apply", "replace_path", "DIMENSIONS",
           "CONTROLLER_DIMENSIONS", "METHODS", "MAX_DRAWS", "DEFAULT_DRAWS"]

#: The named dimensions, with their unit and range (low, low excluded, high).
#: ``kx1``, ``kx2`` and ``delta`` set that gain of every joint; ``friction_scale``
#: multiplies the true arm's joint friction (the truth's, else the URDF's).
DIMENSIONS: dict[str, tuple[str, tuple[float, bool, float]]] = {
    "mass_error": ("", (-1.0, True, MAX_MASS_ERROR)), "payload": ("kg", (0.0, False, MAX_PAYLOAD)),
    "viscous": ("N m s/rad", (0.0, False, 1e6)), "coulomb": ("N m", (0.0, False, 1e6)),
    "h": ("s", (0.0, True, 1.0)), "noise_q": ("rad", (0.0, False, math.pi)),
    "kx1": ("1/s", (0.0, False, 1e6)), "kx2": ("rad/s^2", (0.0, False, 1e6)),
    "delta": ("rad/s", (0.0, True, 1e6)),
    "friction_scale": ("", (0.0, False, 1e3))}
#: Dimensions that change the controller only. Draws equal in every other one share
#: the true model, and run as one batch (:func:`~ivsrc.sim.batch.simulate_batch`).
CONTROLLER_DIMENSIONS = ("kx1", "kx2", "delta", "controller.kx1", "controller.kx2",
                         "controller.delta")
#: How the points of the box are chosen.
METHODS = ("uniform", "lhs", "grid")
#: Most draws one sweep takes.
MAX_DRAWS = 1_000_000
#: Draws when none are asked for.
DEFAULT_DRAWS = 100


def replace_path(obj: Any, path: str, value: Any, *, where: str = "") -> Any:
    """``obj`` with the field at ``path`` (``"a.b.c"``) set to ``value`` (``dataclasses.replace``).

    Raises:
        ParameterError: a path that names no field (every part on the way a dataclass).
    """
    head, _, rest = path.partition(".")
    names = [f.name for f in fields(obj) if f.init] if is_dataclass(obj) else []
    if head not in names:
        raise ParameterError("dimension", where + path, f"a field path of the scenario: at "
                             f"{where or 'the scenario'}, one of {', '.join(names) or 'none'}")
    new = value if not rest else replace_path(getattr(obj, head), rest, value,
                                              where=f"{where}{head}.")
    return replace(obj, **{head: new})


@dataclass(frozen=True)
class Dimension:
    """One swept parameter and its range.

    Attributes:
        name: A named dimension (:data:`DIMENSIONS`), ``link:<link or joint name>``
            (a relative mass error of that link alone), or a field path of the
            scenario (``"controller.kx1"``, ``"reference.frequency"``).
        low: Lower end.
        high: Upper end (>= low).
    """

    name: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not (
                self.name in DIMENSIONS or "." in self.name
                or (self.name.startswith("link:") and len(self.name) > 5)):
            raise ParameterError("dimension", self.name, f"one of {', '.join(DIMENSIONS)}, "
                                 "link:<name> or a field path (controller.kx1)")
        bounds = DIMENSIONS.get(self.name, ("", (-1.0, True, MAX_MASS_ERROR)))[1] \
            if "." not in self.name else (None, True, None)
        lo_b, excluded, hi_b = bounds
        values = [_validate.scalar(f"{self.name} {end}", getattr(self, end), low=lo_b,
                                   low_open=excluded, high=hi_b) for end in ("low", "high")]
        if values[1] < values[0]:
            raise ParameterError(f"{self.name} high", values[1], f">= its low end {values[0]:g}")
        object.__setattr__(self, "low", values[0])
        object.__setattr__(self, "high", values[1])


def apply(scenario: Scenario, name: str, value: float, payload_frame: str | None = None
          ) -> Scenario:
    """The scenario with one dimension at ``value`` (a draw's coordinate)."""
    if "." in name:
        changed: Scenario = replace_path(scenario, name, value)
        return changed
    truth = scenario.truth
    if name in ("h",):
        return replace(scenario, h=value)
    if name in ("kx1", "kx2", "delta"):
        return replace(scenario, controller=replace_path(scenario.controller, name, value,
                                                         where="controller."))
    if name == "noise_q":
        sensor = scenario.sensor
        if isinstance(sensor, JointSensorSpec):
            return replace(scenario, sensor=replace(sensor, noise_q=value))
        return replace(scenario, sensor=JointSensorSpec(noise_q=value) if value > 0
                       else PerfectSensor())
    if not isinstance(truth, ParameterSet):
        raise ParameterError("dimension", name, "a dimension of a scenario whose truth is one "
                             "parameter set (not a schedule)")
    if name == "mass_error":
        return replace(scenario, truth=replace(truth, mass_scale=1.0 + value))
    if name == "payload":
        loads = (Payload(value, payload_frame),) if value > 0 else ()
        return replace(scenario, truth=replace(truth, payloads=loads))
    if name == "friction_scale":
        # The true arm's friction (the truth's, else the URDF's) times the value.
        model = build_model(scenario.robot.load(), truth)
        return replace(scenario, truth=replace(
            truth, viscous=tuple((value * np.asarray(model.damping)).tolist()),
            coulomb=tuple((value * np.asarray(model.friction)).tolist())))
    if name == "viscous":
        return replace(scenario, truth=replace(truth, viscous=value))
    if name == "coulomb":
        return replace(scenario, truth=replace(truth, coulomb=value))
    links = {**truth.link_scales, name[5:]: 1.0 + value}
    return replace(scenario, truth=replace(truth, link_scales=links))


@dataclass(frozen=True)
class SweepSpec:
    """Everything a sweep needs; picklable, and stored beside the results to resume.

    Attributes:
        scenario: The run every draw starts from.
        dimensions: The box.
        draws: Number of points (``uniform``, ``lhs``); a grid has
            ``grid ** len(dimensions)``.
        method: ``"uniform"``, ``"lhs"`` (Latin hypercube) or ``"grid"``.
        grid: Points per dimension of a grid.
        seed: Seed of the points; draw ``i`` runs with the scenario's noise seed ``seed + i``.
        eps1: Accuracy [rad] the summary counts against (None: not counted).
        payload_frame: Frame carrying a swept ``payload`` (None: the tip frame).
    """

    scenario: Scenario
    dimensions: tuple[Dimension, ...]
    draws: int = DEFAULT_DRAWS
    method: str = "lhs"
    grid: int = 3
    seed: int = 0
    eps1: float | None = None
    payload_frame: str | None = None

    def __post_init__(self) -> None:
        _validate.instance("scenario", self.scenario, Scenario, "an ivsrc.Scenario")
        if self.method not in METHODS:
            raise ParameterError("method", self.method, f"one of {', '.join(METHODS)}")
        for name, value, low in (("draws", self.draws, 1), ("grid", self.grid, 1),
                                 ("seed", self.seed, 0)):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ParameterError(name, value, f"an integer >= {low}")
        if isinstance(self.dimensions, (str, Dimension)) or not self.dimensions or not all(
                isinstance(d, Dimension) for d in self.dimensions):
            raise PartError("dimensions", self.dimensions, "a non-empty tuple of Dimension")
        object.__setattr__(self, "dimensions", tuple(self.dimensions))
        names = [d.name for d in self.dimensions]
        if len(set(names)) != len(names):
            raise ParameterError("dimensions", names, "each parameter swept once")
        if self.count > MAX_DRAWS:
            raise ParameterError("grid" if self.method == "grid" else "draws", self.count,
                                 f"at most {MAX_DRAWS} simulations per sweep")
        if self.eps1 is not None:
            eps1: float = _validate.scalar("eps1", self.eps1, unit="rad", low=0.0)
            object.__setattr__(self, "eps1", eps1)
        if isinstance(self.scenario.plant, MujocoPlantSpec) and "coulomb" in names:
            raise ParameterError("coulomb", "swept", "left out with the MuJoCo plant (MuJoCo's "
                                 "frictionloss is another law than ivsrc's tanh one)")
        for d in self.dimensions:  # both ends through the parts' own checks, before any draw
            for end in (d.low, d.high):
                apply(self.scenario, d.name, end, self.payload_frame)

    @property
    def count(self) -> int:
        """Number of simulations."""
        return self.grid ** len(self.dimensions) if self.method == "grid" else self.draws

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-ready data (what ``spec.json`` holds and ``resume`` compares)."""
        return {"scenario": self.scenario.to_dict(),
                "dimensions": [[d.name, d.low, d.high] for d in self.dimensions],
                "draws": self.draws, "method": self.method, "grid": self.grid,
                "seed": self.seed, "eps1": self.eps1, "payload_frame": self.payload_frame}

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON."""
        return json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)


def points(spec: SweepSpec) -> np.ndarray:
    """The sweep's points, shape ``(count, len(dimensions))``, reproducible from ``seed``."""
    lo = np.array([d.low for d in spec.dimensions])
    hi = np.array([d.high for d in spec.dimensions])
    if spec.method == "grid":
        axes = [np.linspace(a, b, spec.grid) for a, b in zip(lo, hi, strict=True)]
        return np.array(list(itertools.product(*axes)), dtype=float)
    if spec.method == "lhs":
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=len(spec.dimensions), seed=spec.seed).random(spec.draws)
    else:
        unit = np.random.default_rng(spec.seed).random((spec.draws, len(spec.dimensions)))
    return lo + unit * (hi - lo)

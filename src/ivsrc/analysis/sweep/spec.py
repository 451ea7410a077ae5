"""A sweep: a scenario plus the dimensions its draws vary, and the points of the box.

A :class:`Dimension` is a range of one field of the scenario: a field path
(``"controller.kx1"``, ``"truth.mass_scale"``, ``"reference.frequency"``, ...;
any part's field, yours included, changed with ``dataclasses.replace``)
or one of the named dimensions of :data:`DIMENSIONS` (``mass_error`` is
``truth.mass_scale = 1 + e``, ``payload`` a point mass at ``payload_frame``,
``noise_q`` the sensor's position noise, ``link:<name>`` one link's mass
error, ...). :class:`SweepSpec` is picklable and stored beside the results,
so a sweep can be resumed; both ends of every range are applied to the
scenario when the spec is made (and a changed true arm built), so a value
the part refuses, a link or a payload frame the robot does not have, or a
run too large fails before any draw and before any folder is made, naming
the field.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, fields, is_dataclass, replace
from typing import Any

import numpy as np

from ... import _validate
from ...errors import IvsrcError, ParameterError, PartError
from ...model.parameters import MAX_MASS_ERROR, MAX_PAYLOAD, ParameterSet, Payload, build_model
from ...model.robot import Robot
from ...scenario.scenario import Scenario
from ...sim.joint_sensor import JointSensorSpec
from ...sim.mujoco_plant import MujocoPlantSpec
from ...sim.sensor import PerfectSensor
from ...sim.simulate import check_run_size

__all__ = ["Dimension", "SweepSpec", "points", "apply", "replace_path", "DIMENSIONS",
           "LINK_DOMAIN", "CONTROLLER_DIMENSIONS", "METHODS", "MAX_DRAWS", "DEFAULT_DRAWS",
           "MAX_DIMENSIONS", "MAX_NAME", "MAX_SEED"]

#: Every kind of dimension by name, with its unit and physical domain (low, low excluded,
#: high): a mass error above -1 (no negative mass), a payload, friction and noise std
#: from 0, a sample time and a boundary layer above 0, gains from 0 (0: time-delay control).
#: ``kx1``, ``kx2`` and ``delta`` set that gain of every joint; ``friction_scale``
#: multiplies the true arm's joint friction (the truth's, else the URDF's). A
#: ``link:<name>`` dimension has :data:`LINK_DOMAIN`; a field path the domain its
#: part checks (both ends applied when the spec is made).
DIMENSIONS: dict[str, tuple[str, tuple[float, bool, float]]] = {
    "mass_error": ("", (-1.0, True, MAX_MASS_ERROR)), "payload": ("kg", (0.0, False, MAX_PAYLOAD)),
    "viscous": ("N m s/rad", (0.0, False, 1e6)), "coulomb": ("N m", (0.0, False, 1e6)),
    "h": ("s", (0.0, True, 1.0)), "noise_q": ("rad", (0.0, False, math.pi)),
    "kx1": ("1/s", (0.0, False, 1e6)), "kx2": ("rad/s^2", (0.0, False, 1e6)),
    "delta": ("rad/s", (0.0, True, 1e6)),
    "friction_scale": ("", (0.0, False, 1e3))}
#: The domain of ``link:<name>``: one link's relative mass error, as ``mass_error``'s.
LINK_DOMAIN = DIMENSIONS["mass_error"]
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
#: Most parameters one sweep varies; each is a column of the table and of the points
#: (``count x dimensions`` floats in memory); a grid of two values over more already
#: has more than MAX_DRAWS points.
MAX_DIMENSIONS = 32
#: Longest name of a dimension [characters] (a field path is a few dozen).
MAX_NAME = 200
#: Largest seed, so that every draw's noise seed ``seed + i`` stays a 64-bit integer (and a
#: number spec.json reads back; JSON readers refuse integers of thousands of digits).
MAX_SEED = 2**63 - 1 - MAX_DRAWS


def _whole(name: str, value: object, low: int, high: int | None) -> int:
    """:func:`~ivsrc._validate.integer` (an integer too long to print is said by its size)."""
    return _validate.integer(name, value, low=low, high=high)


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
        if not isinstance(self.name, str) or len(self.name) > MAX_NAME or not (
                self.name in DIMENSIONS or "." in self.name
                or (self.name.startswith("link:") and len(self.name) > 5)):
            shown = self.name if not isinstance(self.name, str) or len(self.name) <= MAX_NAME \
                else f"{self.name[:MAX_NAME]}... ({len(self.name)} characters)"
            raise ParameterError("dimension", shown, f"one of {', '.join(DIMENSIONS)}, "
                                 "link:<name> or a field path (controller.kx1), at most "
                                 f"{MAX_NAME} characters")
        unit, bounds = DIMENSIONS.get(self.name, LINK_DOMAIN) if "." not in self.name \
            else ("", (None, True, None))
        lo_b, excluded, hi_b = bounds
        values = [_validate.scalar(f"{self.name} {end}", getattr(self, end), unit=unit,
                                   low=lo_b, low_open=excluded, high=hi_b)
                  for end in ("low", "high")]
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
        if not isinstance(self.method, str) or self.method not in METHODS:
            raise ParameterError("method", self.method, f"one of {', '.join(METHODS)}")
        set_ = object.__setattr__
        for name, low, high in (("draws", 1, None), ("grid", 1, None), ("seed", 0, MAX_SEED)):
            set_(self, name, _whole(name, getattr(self, name), low, high))
        self._check_dimensions()
        if self.eps1 is not None:
            set_(self, "eps1", _validate.scalar("eps1", self.eps1, unit="rad", low=0.0))
        if self.payload_frame is not None and (not isinstance(self.payload_frame, str)
                                               or not self.payload_frame):
            raise PartError("payload_frame", self.payload_frame, "a frame's name, or None "
                            "(the tip frame)")
        names = [d.name for d in self.dimensions]
        if isinstance(self.scenario.plant, MujocoPlantSpec) and "coulomb" in names:
            raise ParameterError("coulomb", "swept", "left out with the MuJoCo plant (MuJoCo's "
                                 "frictionloss is another law than ivsrc's tanh one)")
        robot = self.scenario.robot.load()  # a robot that cannot load fails here, not per draw
        if self.payload_frame is not None and not robot.model.existFrame(self.payload_frame):
            raise ParameterError("payload_frame", self.payload_frame,
                                 f"a frame of the model (for example {robot.tip_frame!r})")
        self._check_ends(robot)

    def _check_dimensions(self) -> None:
        """The box: a non-empty tuple of distinct dimensions, not too many, not too many points."""
        dims = self.dimensions
        if not isinstance(dims, (tuple, list)) or not dims or not all(
                isinstance(d, Dimension) for d in dims):
            raise PartError("dimensions", dims, "a non-empty tuple of Dimension")
        if len(dims) > MAX_DIMENSIONS:
            raise ParameterError("dimensions", f"{len(dims)} parameters",
                                 f"at most {MAX_DIMENSIONS} swept parameters")
        object.__setattr__(self, "dimensions", tuple(dims))
        names = [d.name for d in dims]
        if len(set(names)) != len(names):
            raise ParameterError("dimensions", names, "each parameter swept once")
        if self.method == "grid" and self.grid > MAX_DRAWS:  # before grid ** d, however large
            raise ParameterError("grid", self.grid, f"at most {MAX_DRAWS} simulations per sweep")
        if self.count > MAX_DRAWS:
            raise ParameterError("grid" if self.method == "grid" else "draws", self.count,
                                 f"at most {MAX_DRAWS} simulations per sweep")

    def _check_ends(self, robot: Robot) -> None:
        """Both ends of every range through the parts' own checks, and the run's size.

        A changed true arm is built (a link or a payload frame the robot does not
        have fails here); the run at the smallest and largest swept sample time
        must fit (:func:`~ivsrc.sim.simulate.check_run_size`).
        """
        sc = self.scenario
        swept = [end for d in self.dimensions if d.name == "h" for end in (d.low, d.high)]
        for h in swept or [sc.h]:  # a swept h replaces the scenario's in every draw
            check_run_size(sc.duration, h, sc.substeps, robot.nv)
        for d in self.dimensions:
            for end in (d.low, d.high):
                changed = apply(sc, d.name, end, self.payload_frame)
                if changed.truth is sc.truth or not isinstance(changed.truth, ParameterSet):
                    continue
                try:
                    build_model(robot, changed.truth)
                except IvsrcError:
                    if not d.name.startswith("link:"):
                        raise
                    raise ParameterError("dimension", d.name, "link:<a link or joint the "
                                         "controlled joints move> (for example "
                                         f"link:{robot.joint_names[-1]})") from None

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

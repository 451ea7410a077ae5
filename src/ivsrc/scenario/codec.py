"""A scenario as data and back: what a scenario file and every ``--json`` output hold.

Encoding walks the scenario's fields: numbers, names and lists as they are,
a part as a table of its fields plus its ``kind``
(:mod:`ivsrc.scenario.kinds`), an infinite number as the text ``"inf"``
(JSON has no infinity), and a field that is None left out (TOML has no
null: a missing field takes its default). A value a file cannot hold (a
Python callable) is refused, naming its field. Decoding makes each part
from its table with its class's own constructor, which checks every field:
a bad value fails naming its field, and an unknown field or kind naming it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from ..errors import IvsrcError, ParameterError, PartError
from ..model.parameters import MAX_PHASES, ParameterSchedule, ParameterSet, Payload
from ..model.robot import RobotSpec
from .kinds import PART_FIELDS, ROLES, kind_of, resolve

__all__ = ["encode", "decode_scenario", "decode_part", "PARTS"]

#: Every role's base class; a dataclass of one of these is written with its kind.
PARTS = tuple(ROLES.values())


def encode(value: Any, path: str) -> Any:
    """``value`` as JSON- and TOML-ready data (see the module); ``path`` names it in errors."""
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if isinstance(value, float):
        if math.isnan(value):
            raise ParameterError(path, value, "a number (not NaN)")
        return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, np.generic):
        return encode(value.item(), path)
    if isinstance(value, np.ndarray):
        return encode(value.tolist(), path)
    if isinstance(value, (list, tuple)):
        return [encode(x, f"{path}[{i}]") for i, x in enumerate(value)]
    if isinstance(value, Mapping):
        return {str(k): encode(v, f"{path}.{k}") for k, v in value.items() if v is not None}
    if isinstance(value, ParameterSchedule):
        return {"phases": [{"time": t, **encode(p, f"{path}.phases[{i}]")}
                           for i, (t, p) in enumerate(value.phases)]}
    if is_dataclass(value) and not isinstance(value, type):
        out = {"kind": kind_of(value)} if isinstance(value, PARTS) else {}
        for f in fields(value):
            item = getattr(value, f.name)
            if f.init and item is not None:
                out[f.name] = encode(item, f"{path}.{f.name}")
        return out
    raise ParameterError(path, type(value).__name__, "what a scenario file can hold: numbers, "
                         "names, lists and parts (dataclasses), not a Python object such as "
                         "a callable")


def decode_part(data: Any, role: str, paths: Sequence[str]) -> Any:
    """The part a table describes: its ``kind``'s class made from its fields.

    Raises:
        ParameterError: not a table with a kind, an unknown kind or field, a bad value.
    """
    if not isinstance(data, Mapping) or "kind" not in data:
        raise ParameterError(role, data, "a table with a kind (a part's name or "
                             "module:attribute) and the part's fields")
    cls = resolve(data["kind"], role, paths)
    values = {k: _value(v, f"{role}.{k}", paths) for k, v in data.items() if k != "kind"}
    return _make(cls, values, role)


def _value(data: Any, path: str, paths: Sequence[str]) -> Any:
    if isinstance(data, Mapping):
        if "kind" in data:
            return decode_part(data, "part", paths)
        return {k: _value(v, f"{path}.{k}", paths) for k, v in data.items()}
    if isinstance(data, list):
        return [_value(x, f"{path}[{i}]", paths) for i, x in enumerate(data)]
    return data


def _make(cls: type, values: dict[str, Any], name: str) -> Any:
    """``cls(**values)``, an unknown or missing field said as the package's error."""
    try:
        return cls(**values)
    except TypeError as exc:
        if isinstance(exc, IvsrcError):
            raise
        known = [f.name for f in fields(cls) if f.init] if is_dataclass(cls) else []
        raise ParameterError(name, sorted(values), f"the fields of {cls.__name__}"
                             + (f" ({', '.join(known)})" if known else "")
                             + f": {exc}") from None


def _parameters(data: Any, name: str) -> ParameterSet | ParameterSchedule:
    """A parameter set's table (payloads as tables), or a schedule's ``phases``."""
    if not isinstance(data, Mapping):
        raise ParameterError(name, data, "a table of parameters (mass_scale, payloads, ...)")
    if "phases" in data:
        if set(data) != {"phases"} or not isinstance(data["phases"], list):
            raise ParameterError(name, sorted(data), "a table with phases only (a list of "
                                 "tables, each a time and its parameters)")
        if len(data["phases"]) > MAX_PHASES:  # refused before any is made
            raise ParameterError(f"{name}.phases", f"{len(data['phases'])} phases",
                                 f"at most {MAX_PHASES} phases")
        phases = []
        for i, ph in enumerate(data["phases"]):
            if not isinstance(ph, Mapping) or "time" not in ph:
                raise ParameterError(f"{name}.phases[{i}]", ph, "a table with a time [s]")
            rest = {k: v for k, v in ph.items() if k != "time"}
            phases.append((ph["time"], _parameters(rest, f"{name}.phases[{i}]")))
        return ParameterSchedule(tuple(phases))  # type: ignore[arg-type]
    values = dict(data)
    loads = values.get("payloads", [])
    if not isinstance(loads, list) or not all(isinstance(p, Mapping) for p in loads):
        raise ParameterError(f"{name}.payloads", loads, "a list of tables (mass, frame, offset)")
    values["payloads"] = tuple(_make(Payload, dict(p), f"{name}.payloads") for p in loads)
    made: ParameterSet = _make(ParameterSet, values, name)
    return made


def _names_modules(data: Any) -> bool:
    """Whether a part anywhere in ``data`` is named ``module:attribute`` (one of yours)."""
    if isinstance(data, Mapping):
        kind = data.get("kind")
        return (isinstance(kind, str) and ":" in kind) or any(
            _names_modules(v) for v in data.values())
    return isinstance(data, list) and any(_names_modules(v) for v in data)


def decode_scenario(cls: type, data: Any, paths: Sequence[str]) -> Any:
    """The scenario ``data`` describes (:meth:`ivsrc.scenario.scenario.Scenario.from_dict`)."""
    if not isinstance(data, Mapping):
        raise ParameterError("scenario", type(data).__name__, "a table of the scenario's fields")
    known = [f.name for f in fields(cls)]
    for key in data:
        if key not in known:
            raise ParameterError(f"scenario.{key}", key, f"one of {', '.join(known)}")
    own = data.get("paths", [])
    if isinstance(own, str) or not isinstance(own, list):
        raise PartError("paths", own, "a list of folders")
    every = tuple(dict.fromkeys([*paths, *own]))
    # The scenario keeps the folders it was found with only where a part of yours needs them.
    values: dict[str, Any] = {"paths": every if _names_modules(data) else tuple(own)}
    for key, value in data.items():
        if key in PART_FIELDS:
            values[key] = decode_part(value, key, every)
        elif key == "robot":
            values[key] = _make(RobotSpec, dict(value) if isinstance(value, Mapping)
                                else {"name": value}, "robot")
        elif key in ("nominal", "truth"):
            values[key] = _parameters(value, key)
        elif key != "paths":
            values[key] = tuple(value) if isinstance(value, list) else value
    return _make(cls, values, "scenario")

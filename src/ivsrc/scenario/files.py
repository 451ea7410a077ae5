"""Scenario files: TOML written and read, and the scenario inside a ``--json`` output.

A scenario file is TOML (read with the standard library's ``tomllib``,
``tomli`` on Python 3.10; written with ``tomli-w``): the scenario's fields at
the top level, each part a table with its ``kind``. :func:`read_scenario`
also reads JSON: a file :meth:`~ivsrc.scenario.scenario.Scenario.to_dict`
wrote, or the output of ``ivsrc simulate --json`` (whose ``settings`` hold
the scenario it ran), so any run can be made again from its own output. A
``module:attribute`` part is looked up with the file's folder first on
``sys.path``.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..outputs import write_text_atomic
from .scenario import Scenario

__all__ = ["read_scenario", "write_scenario", "scenario_toml", "MAX_SCENARIO_BYTES"]

#: Largest scenario file read [bytes] (a scenario is a few kB).
MAX_SCENARIO_BYTES = 10_000_000


def _toml() -> Any:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    return tomllib


def scenario_toml(scenario: Scenario) -> str:
    """The scenario as TOML text."""
    import tomli_w

    return str(tomli_w.dumps(scenario.to_dict()))


def write_scenario(scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """Write the scenario as TOML to ``path``, whole or not at all (never over a non-file)."""
    write_text_atomic(path, scenario_toml(scenario), name="path")


def read_scenario(path: str | os.PathLike[str], *, name: str = "scenario") -> Scenario:
    """The scenario a TOML file, a scenario JSON or an ``ivsrc ... --json`` output holds.

    Args:
        path: The file (``.toml``, else read as JSON).
        name: How errors name the file (``--scenario`` on the command line).

    Raises:
        ParameterError: not a regular readable file, not TOML or JSON, or no scenario in it.
    """
    file = Path(path)
    if not file.is_file():
        raise ParameterError(name, os.fspath(path), "an existing scenario file (.toml, or "
                             "the JSON an ivsrc --json wrote)")
    if file.stat().st_size > MAX_SCENARIO_BYTES:
        raise ParameterError(name, os.fspath(path), f"a file under {MAX_SCENARIO_BYTES} bytes")
    try:
        text = file.read_text()
        data = (_toml().loads(text) if file.suffix.lower() == ".toml" else json.loads(text))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ParameterError(name, os.fspath(path), f"a readable TOML or JSON scenario "
                             f"({type(exc).__name__}: {str(exc).splitlines()[0][:200]})") from None
    if isinstance(data, dict) and isinstance(data.get("settings"), dict) \
            and "scenario" in data["settings"]:
        data = data["settings"]["scenario"]  # an ivsrc simulate --json output
    elif isinstance(data, dict) and isinstance(data.get("scenario"), dict):
        data = data["scenario"]  # a design, check or sweep output
    if not isinstance(data, dict):
        raise ParameterError(name, os.fspath(path), "a file holding a scenario (a table of its "
                             f"fields), not {data!r:.80}")
    return Scenario.from_dict(data, paths=(str(file.resolve().parent),))

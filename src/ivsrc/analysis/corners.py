"""The corners of an uncertainty box, simulated: here, on a process pool or on a cluster.

A design simulates every corner of its box each round, and the feasibility
fit every corner at each time scale it tries. The corners are independent
runs, so they go to any :class:`concurrent.futures.Executor`
(:mod:`ivsrc.analysis.executors`), each as a
:class:`~ivsrc.analysis.parcel.Parcel` (a part of yours travels with it); the
results are the same numbers whichever executor ran them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import Executor

from ..errors import DivergedError
from ..scenario.scenario import Scenario
from ..sim.result import SimulationResult
from .parcel import Parcel, pack, unpack

__all__ = ["simulate_all"]


def _run(parcel: Parcel) -> SimulationResult | DivergedError:
    scenario = unpack(parcel)
    assert isinstance(scenario, Scenario)
    return _one(scenario)


def _one(scenario: Scenario) -> SimulationResult | DivergedError:
    """The run, or the error of a loop that diverged (a failed candidate, not the end)."""
    try:
        return scenario.run()
    except DivergedError as exc:
        return exc


def simulate_all(runs: Sequence[tuple[str, Scenario]], executor: Executor | None = None, *,
                 progress: Callable[[int, int, str], None] | None = None,
                 label: str = "") -> dict[str, SimulationResult | DivergedError]:
    """Each ``(name, scenario)`` simulated; the results by name, in the given order.

    A run whose closed loop diverged is its :class:`~ivsrc.errors.DivergedError`
    (the gains tried fail there); any other error stops everything.

    Args:
        runs: The scenarios, each with its name (a corner's label).
        executor: Where they run (None: one after the other in this process).
        progress: Called as ``progress(done, len(runs), label)`` as each finishes.
        label: The progress line's text.
    """
    total = len(runs)
    out: dict[str, SimulationResult | DivergedError] = {}
    if executor is None:
        for k, (name, scenario) in enumerate(runs):
            out[name] = _one(scenario)
            if progress is not None:
                progress(k + 1, total, label)
        return out
    futures = [executor.submit(_run, pack(scenario, scenario.paths)) for _, scenario in runs]
    for k, ((name, _), future) in enumerate(zip(runs, futures, strict=True)):
        out[name] = future.result()
        if progress is not None:
            progress(k + 1, total, label)
    return out

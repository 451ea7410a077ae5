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
from concurrent.futures import Executor, Future

from ..errors import DivergedError, ExecutorError, IvsrcError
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
    (the gains tried fail there); any other error of ivsrc stops everything, as
    raised in the worker, and an executor that fails (a worker killed, a pool
    broken, a cluster gone) is an :class:`~ivsrc.errors.ExecutorError`.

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
    futures = [_submit(executor, scenario, total) for _, scenario in runs]
    for k, ((name, _), future) in enumerate(zip(runs, futures, strict=True)):
        out[name] = _result(future, k, total)
        if progress is not None:
            progress(k + 1, total, label)
    return out


def _submit(executor: Executor, scenario: Scenario, total: int
            ) -> Future[SimulationResult | DivergedError]:
    """The run sent to the executor as a parcel; a pool that refuses it has failed."""
    try:
        return executor.submit(_run, pack(scenario, scenario.paths))
    except Exception as exc:  # a broken pool refuses new work
        raise _failed(exc, 0, total) from None


def _result(future: Future[SimulationResult | DivergedError], done: int, total: int
            ) -> SimulationResult | DivergedError:
    """A run's result; an error of ivsrc as the worker raised it, anything else the executor's."""
    try:
        return future.result()
    except IvsrcError:
        raise
    except Exception as exc:
        raise _failed(exc, done, total) from None


def _failed(exc: Exception, done: int, total: int) -> ExecutorError:
    # A part's own bug surfaces here too (its type and message are kept): run serially to
    # see its traceback.
    return ExecutorError(f"the corners' executor failed ({type(exc).__name__}: {exc}) after "
                         f"{done} of {total} runs; run again, or serially to see where")

"""``ivsrc.analysis.corners``: the corners of a box simulated on any executor."""

from __future__ import annotations

import dataclasses
import os
from typing import ClassVar

import pytest

import ivsrc
from ivsrc.analysis.corners import simulate_all
from ivsrc.analysis.executors import make_executor
from ivsrc.errors import ExecutorError, PartError

SHORT = ivsrc.Scenario(duration=0.2)


class _Dies(ivsrc.Plant):
    """A plant whose process dies at its first step (a worker killed under a design)."""

    def __init__(self, robot: ivsrc.Robot) -> None:
        self.robot = robot

    def step(self, q, v, tau, dt):
        os._exit(3)


@dataclasses.dataclass(frozen=True)
class DiesSpec(ivsrc.PlantSpec):
    kind: ClassVar[str] = "dies"

    def build(self, robot: ivsrc.Robot, truth: ivsrc.ParameterSet) -> ivsrc.Plant:
        return _Dies(robot)


class _NaNSensor(ivsrc.Sensor):
    """A sensor that measures NaN: the loop refuses it with a PartError."""

    def measure(self, t, q, v):
        return q * float("nan"), v


def test_a_pool_gives_the_serial_runs_in_the_given_order():
    """Three corners on a 2-process pool: the same names, order and trajectories."""
    runs = [(f"m{k}", dataclasses.replace(SHORT, truth=ivsrc.ParameterSet.from_errors(e)))
            for k, e in enumerate((-0.1, 0.0, 0.1))]
    serial = simulate_all(runs)
    executor, close = make_executor("process", 2)
    try:
        pooled = simulate_all(runs, executor)
    finally:
        close()
    assert list(pooled) == ["m0", "m1", "m2"]
    for name in serial:
        assert (pooled[name].theta == serial[name].theta).all()


def test_a_worker_that_dies_is_an_executor_error():
    """A worker killed mid-run: an ExecutorError naming the pool's failure, not a traceback."""
    executor, close = make_executor("process", 2)
    try:
        with pytest.raises(ExecutorError, match=r"corners' executor failed \(BrokenProcessPool"):
            simulate_all([("dies", dataclasses.replace(SHORT, plant=DiesSpec()))], executor)
    finally:
        close()


def test_an_error_of_the_loop_in_a_worker_arrives_as_raised():
    """A sensor measuring NaN on the pool: the caller gets the loop's PartError itself."""
    executor, close = make_executor("process", 1)
    try:
        with pytest.raises(PartError, match="first measure returns a finite q"):
            simulate_all([("nan", dataclasses.replace(SHORT, sensor=_NaNSensor()))], executor)
    finally:
        close()

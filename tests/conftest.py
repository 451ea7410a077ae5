"""Shared fixtures: real robots, loaded once per session."""

from __future__ import annotations

import numpy as np
import pytest

import ivsrc

PAPER_TARGET = np.deg2rad([90.0, -60.0])


@pytest.fixture(scope="session")
def two_link() -> ivsrc.Robot:
    return ivsrc.load_robot("two_link")


@pytest.fixture(scope="session")
def panda() -> ivsrc.Robot:
    return ivsrc.load_robot("panda")


@pytest.fixture(scope="session")
def ur5() -> ivsrc.Robot:
    return ivsrc.load_robot("ur5")


def _paper_controller(robot: ivsrc.Robot, **kwargs) -> ivsrc.IVSRC:
    options = dict(surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), kx1=20.0, kx2=10.0,
                   delta=0.05, h=0.002)
    options.update(kwargs)
    target = options.pop("target", PAPER_TARGET)
    return ivsrc.IVSRC(robot, target, **options)


@pytest.fixture
def paper_controller():
    """Factory: IVSRC with the paper's surface 1 and gains on a robot."""
    return _paper_controller

"""Shared fixtures: real robots, loaded once per session."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable

import numpy as np
import pytest

import ivsrc
from ivsrc.constants import PAPER_DELTA, PAPER_H, PAPER_KX1, PAPER_KX2, PAPER_TARGET


@pytest.fixture
def without_pandas() -> Callable[[str], str]:
    """Runs Python code in a fresh interpreter where ``import pandas`` fails; its stdout.

    (None in ``sys.modules`` makes ``import pandas`` an ImportError.) The code prints
    the ImportError it catches as ``<type name> <message>``.
    """
    def run(code: str) -> str:
        script = ("import sys\nsys.modules['pandas'] = None\n" + code
                  + "\nexcept ImportError as exc:\n    print(type(exc).__name__, exc)\n")
        return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              check=True, timeout=120).stdout.strip()

    return run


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
    options = dict(surfaces=ivsrc.surfaces_from_poles(6.0, robot.nv), kx1=PAPER_KX1, kx2=PAPER_KX2,
                   delta=PAPER_DELTA, h=PAPER_H)
    options.update(kwargs)
    target = options.pop("target", np.array(PAPER_TARGET))
    return ivsrc.IVSRC(robot, target, **options)


@pytest.fixture
def paper_controller():
    """Factory: IVSRC with the paper's surface 1 and gains on a robot."""
    return _paper_controller


CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


@pytest.fixture(scope="session")
def browser():
    """A real headless Chromium (Debian's package) driven by Selenium.

    Skips with the reason when no browser is installed; under CI (CI=true)
    a missing browser fails instead, since .ci/run installs it.
    """
    import os
    import shutil

    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not shutil.which(p)]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing.append("the selenium package")
    if missing:
        reason = (f"browser tests need {', '.join(missing)} "
                  "(apt-get install chromium chromium-driver; pip install '.[test]')")
        if os.environ.get("CI") == "true":
            pytest.fail(reason)
        pytest.skip(reason)
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--window-size=900,640"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    yield driver
    driver.quit()


@pytest.fixture(scope="session", autouse=True)
def no_leftover_processes():
    """After the whole suite, no meshcat server or browser started by it is alive."""
    yield
    import time

    import psutil

    deadline = time.monotonic() + 10
    while True:
        left = [p for p in psutil.Process().children(recursive=True)
                if _is_viewer_or_browser(p)]
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert not left, f"processes left behind: {[(p.pid, p.name()) for p in left]}"


def _is_viewer_or_browser(proc) -> bool:
    try:
        cmd = " ".join(proc.cmdline())
    except Exception:  # noqa: BLE001 - a process that vanished is not left over
        return False
    return "meshcat" in cmd or "chrom" in cmd


def interruptible() -> None:
    """``preexec_fn`` for a child that a test interrupts: SIGINT back to its default.

    A test suite started as a background job of a shell without job control inherits an
    ignored SIGINT, and so would the child; Python then installs no KeyboardInterrupt.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)

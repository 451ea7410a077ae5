"""The kernels' two forms (ivsrc._jit): the same numbers, a cold run without numba, the cache.

Each run is a fresh interpreter, since the form is a property of the process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ivsrc

#: Runs the scenario named by argv[1] and saves its arrays to argv[2]; prints what it loaded.
SCRIPT = r'''
import json, sys
import numpy as np
import ivsrc, ivsrc._jit as jit

if len(sys.argv) > 3:
    jit.COMPILE_AFTER = int(sys.argv[3])
name, out = sys.argv[1], sys.argv[2]
two = ivsrc.RobotSpec("two_link")
target = ivsrc.ConstantReference(np.deg2rad([90.0, -60.0]))
base = dict(robot=two, theta0=(0.0, 0.0), reference=target, h=0.002, duration=0.6)
scenarios = {
    "paper": ivsrc.Scenario(**base, truth=ivsrc.ParameterSet.from_errors(mass_error=0.1)),
    "coulomb": ivsrc.Scenario(**base, truth=ivsrc.ParameterSet.from_errors(
        viscous=0.3, coulomb=0.5), plant=ivsrc.PinocchioPlantSpec(friction_model="tanh")),
    "dry": ivsrc.Scenario(**base, truth=ivsrc.ParameterSet.from_errors(coulomb=0.5)),
    "limited": ivsrc.Scenario(**base, actuator=ivsrc.TorqueLimitSpec(limit=20.0)),
    "panda": ivsrc.Scenario(robot=ivsrc.RobotSpec("panda"), duration=0.3, h=0.002,
                            theta0=(0.0, 0.0, 0.0, -0.7, 0.0, 0.7, 0.0),
                            reference=ivsrc.ConstantReference(
                                np.array([0.2, -0.2, 0.1, -0.5, 0.1, 0.5, 0.1]))),
}
r = scenarios[name].run()
np.savez(out, t=r.t, theta=r.theta, v=r.v, tau=r.tau, s=r.s, theta_pred=r.theta_pred)
print(json.dumps({"numba": "numba" in sys.modules, "compiled": jit._compiled,
                  "scipy.optimize": "scipy.optimize" in sys.modules,
                  "scipy.linalg": "scipy.linalg" in sys.modules}))
'''


def _run(tmp_path: Path, name: str, mode: str, *extra: str,
         env: dict[str, str] | None = None) -> tuple[dict[str, np.ndarray], dict[str, bool]]:
    out = tmp_path / f"{name}-{mode}-{'-'.join(extra)}.npz"
    environment = {**os.environ, "IVSRC_JIT": mode, **(env or {})}
    done = subprocess.run([sys.executable, "-c", SCRIPT, name, str(out), *extra],
                          env=environment, capture_output=True, text=True, check=False,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    with np.load(out) as arrays:
        return dict(arrays), json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize("name", ["paper", *(pytest.param(name, marks=pytest.mark.slow) for name
                                             in ("coulomb", "dry", "limited", "panda"))])
def test_python_and_compiled_kernels_give_the_same_run(tmp_path: Path, name: str) -> None:
    """A run with every kernel as Python equals the compiled run bit for bit."""
    python, loaded = _run(tmp_path, name, "never")
    compiled, _ = _run(tmp_path, name, "always")
    assert not loaded["numba"]
    for key, value in python.items():
        assert np.array_equal(value, compiled[key]), key


@pytest.mark.slow
def test_switching_forms_mid_run_changes_no_number(tmp_path: Path) -> None:
    """Kernels compiled after the run's first hundred calls leave its numbers as they were."""
    python, _ = _run(tmp_path, "coulomb", "never")
    switched, loaded = _run(tmp_path, "coulomb", "auto", "100")
    assert loaded["compiled"]
    for key, value in python.items():
        assert np.array_equal(value, switched[key]), key


def test_a_short_run_loads_neither_numba_nor_scipys_solvers(tmp_path: Path) -> None:
    """A cold short run imports no numba, SciPy ``optimize`` or ``linalg`` (the start-up cost)."""
    _, loaded = _run(tmp_path, "panda", "auto")
    assert loaded == {"numba": False, "compiled": False, "scipy.optimize": False,
                      "scipy.linalg": False}


def _caches(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc")}


@pytest.mark.slow  # compiles every kernel afresh; tests/test_install.py too
def test_the_cache_goes_to_the_user_folder_not_the_package(tmp_path: Path) -> None:
    """Compiled kernels are cached under ``IVSRC_CACHE_DIR``; the package's folder gets none."""
    package = Path(ivsrc.__file__).parent
    before = _caches(package)
    cache = tmp_path / "cache"
    env = {"IVSRC_CACHE_DIR": str(cache)}
    env.pop("NUMBA_CACHE_DIR", None)
    _run(tmp_path, "paper", "always", env={**env, "NUMBA_CACHE_DIR": ""})
    assert any(p.suffix == ".nbi" for p in _caches(cache))
    assert _caches(package) <= before


@pytest.mark.slow
def test_numba_cache_dir_wins(tmp_path: Path) -> None:
    """A user's ``NUMBA_CACHE_DIR`` is where the kernels' cache goes."""
    chosen, ours = tmp_path / "numba", tmp_path / "ours"
    _run(tmp_path, "paper", "always",
         env={"NUMBA_CACHE_DIR": str(chosen), "IVSRC_CACHE_DIR": str(ours)})
    assert _caches(chosen)
    assert not ours.exists()


@pytest.mark.slow
def test_an_unusable_cache_folder_caches_nothing(tmp_path: Path) -> None:
    """A cache folder that cannot be made: the run compiles without caching, not beside the code."""
    package = Path(ivsrc.__file__).parent
    before = _caches(package)
    python, _ = _run(tmp_path, "paper", "never")
    compiled, _ = _run(tmp_path, "paper", "always",
                       env={"IVSRC_CACHE_DIR": "/proc/ivsrc-no-such-folder", "NUMBA_CACHE_DIR": ""})
    assert np.array_equal(python["theta"], compiled["theta"])
    assert _caches(package) <= before


def test_a_bad_mode_is_refused_by_name() -> None:
    """``IVSRC_JIT=fast`` is one error line naming the variable and its values, exit 2."""
    done = subprocess.run([sys.executable, "-m", "ivsrc", "simulate", "--duration", "0.1"],
                          env={**os.environ, "IVSRC_JIT": "fast"}, capture_output=True,
                          text=True, check=False, timeout=300)
    assert done.returncode == 2
    assert done.stderr.strip() == ("ivsrc: error: IVSRC_JIT must be auto, always or never, "
                                   "got 'fast'")

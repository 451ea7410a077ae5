"""Installing the package: a plain install, runs, then an editable one over it (issue 29).

numba used to cache compiled kernels beside the installed sources; those files
outlived ``pip uninstall`` and turned ``site-packages/ivsrc`` into a namespace
package that hid the editable install. The temporary environment here sees this
environment's dependencies (linked, every one but ivsrc) and installs ivsrc itself.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: What the build needs of the repository.
SOURCES = ("pyproject.toml", "README.md", "src", "urdf")
JUNK = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.egg-info", "build")


def _environment(tmp_path: Path) -> tuple[Path, Path]:
    """A venv without ivsrc that sees this one's other packages; its python and site folder."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig."
                                "get_paths()['purelib'])"], check=True, capture_output=True,
                               text=True).stdout.strip())
    deps = tmp_path / "deps"
    deps.mkdir()
    for entry in Path(sysconfig.get_paths()["purelib"]).iterdir():
        if not entry.name.lower().startswith(("ivsrc", "__editable__")):
            (deps / entry.name).symlink_to(entry)
    # addsitedir also reads the dependencies' own .pth files (Pinocchio's cmeel prefix).
    (site / "_deps.pth").write_text(f"import site; site.addsitedir({str(deps)!r})\n")
    return python, site


def _pip(python: Path, *args: str) -> None:
    done = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                           "--quiet", "--no-deps", "--no-build-isolation", *args],
                          capture_output=True, text=True, check=False, timeout=600)
    assert done.returncode == 0, done.stderr


def _simulate(python: Path, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "IVSRC_CACHE_DIR", "PYTHONPATH")}
    env.update(XDG_CACHE_HOME=str(tmp_path / "cache"), IVSRC_JIT="always")
    return subprocess.run([str(python), "-m", "ivsrc", "simulate"],
                          env=env, cwd=tmp_path, capture_output=True, text=True, check=False,
                          timeout=900)


@pytest.mark.slow
def test_plain_install_then_editable_install_both_run(tmp_path: Path) -> None:
    """Installed, run (compiling), reinstalled editable, run again: no cache in the package."""
    copy = tmp_path / "repo"  # not "ivsrc": a folder of that name in the cwd shadows the install
    copy.mkdir()
    for name in SOURCES:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, copy / name, ignore=JUNK)
        else:
            shutil.copy2(source, copy / name)
    python, site = _environment(tmp_path)
    _pip(python, str(copy))
    first = _simulate(python, tmp_path)
    assert first.returncode == 0, first.stderr
    assert not [p for p in (site / "ivsrc").rglob("*") if p.suffix in (".nbi", ".nbc")]
    assert list((tmp_path / "cache" / "ivsrc" / "numba").rglob("*.nbi"))
    _pip(python, "--editable", str(copy))
    assert not (site / "ivsrc").exists()  # the plain install left nothing behind
    second = _simulate(python, tmp_path)
    assert second.returncode == 0, second.stderr
    where = subprocess.run([str(python), "-c", "import ivsrc; print(ivsrc.__file__, "
                            "ivsrc.__version__)"], capture_output=True, text=True, check=True,
                           cwd=tmp_path).stdout.split()
    assert Path(where[0]).is_relative_to(copy / "src")
    assert first.stdout == second.stdout

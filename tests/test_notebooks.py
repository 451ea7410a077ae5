"""The notebooks run top to bottom headless, and are stored without outputs."""

from __future__ import annotations

import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from traitlets.config import Config

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
#: The kernel manager gives the kernel CurveZMQ keys (its kernelspec declares Curve support), so
#: the kernel's channels are encrypted and it does not log "running over TCP without encryption"
#: (jupyter_client's default, "disabled", leaves them plain). docs/conf.py does the same.
ENCRYPTED = Config({"KernelManager": {"transport_encryption": "auto"}})


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path):
    """Outputs are stripped in git: no outputs, no execution counts."""
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)


@pytest.mark.slow  # the documentation build (.ci/run) executes them too
@pytest.mark.notebooks
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs_headless(path, tmp_path, monkeypatch):
    """Every cell runs without error, with no display and no network, in under two minutes."""
    monkeypatch.delenv("IVSRC_LIVE", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    nb = nbformat.read(path, as_version=4)
    start = time.monotonic()
    # allow_errors: every cell runs and its errors are collected here, named.
    NotebookClient(nb, timeout=120, kernel_name="python3", allow_errors=True, config=ENCRYPTED,
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    assert time.monotonic() - start < 120
    errors = [f"{o.ename}: {o.evalue}" for c in nb.cells if c.cell_type == "code"
              for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    assert list((tmp_path / "notebook_output").glob("*.html"))


@pytest.mark.notebooks
def test_notebook_kernel_runs_encrypted_and_says_no_warning(tmp_path, capfd):
    """The kernel the tests start talks over CurveZMQ: it prints no "without encryption" warning."""
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("print(6 * 7)")])
    NotebookClient(nb, timeout=60, kernel_name="python3", config=ENCRYPTED,
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    assert nb.cells[0].outputs[0]["text"] == "42\n"
    assert "without encryption" not in capfd.readouterr().err

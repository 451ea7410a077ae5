"""The benchmark suite runs (a smoke run: CI does not time anything)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "run.py"


@pytest.mark.slow
def test_quick_benchmark_run_writes_its_tables(tmp_path):
    """`benchmarks/run.py --quick` executes every benchmark and writes JSON and Markdown."""
    subprocess.run([sys.executable, str(BENCH), "--quick", "--out", str(tmp_path)], check=True,
                   capture_output=True, text=True, timeout=600)
    data = json.loads((tmp_path / "results.json").read_text())
    assert set(data) >= {"step", "closed_loop", "scaling", "memory", "machine"}
    assert set(data["step"]) == {"two_link", "ur5", "panda", "chain30"}
    for row in data["step"].values():
        assert all(v["median"] > 0 for v in row.values())
    assert "Controller step" in (tmp_path / "results.md").read_text()


@pytest.mark.slow
def test_quick_batch_benchmark_runs_and_compares_against_the_single_loop():
    """`benchmarks/batch.py --quick` runs the floor, the batch and the single loops it checks."""
    out = subprocess.run([sys.executable, str(BENCH.parent / "batch.py"), "--quick"],
                         check=True, capture_output=True, text=True, timeout=600).stdout
    assert "simulate_batch runs at" in out
    theta = float(out.split("theta ")[1].split(" rad")[0])
    assert theta <= 1e-12


@pytest.mark.slow
def test_startup_benchmark_measures_every_command(tmp_path):
    """`benchmarks/startup.py --repeats 1` times every command, each ending as it must."""
    subprocess.run([sys.executable, str(BENCH.parent / "startup.py"), "--repeats", "1", "--out",
                    str(tmp_path)], check=True, capture_output=True, text=True, timeout=300)
    rows = json.loads((tmp_path / "startup.json").read_text())["rows"]
    assert set(rows) == {"import ivsrc", "ivsrc --help", "ivsrc simulate (cold, two_link, 3 s)",
                         "simulate --robot panda --target-deg 30 --duration 1",
                         "simulate --robot panda (1 s of motion)"}
    assert all(0 < r["best_s"] <= r["median_s"] for r in rows.values())
    assert rows["simulate --robot panda --target-deg 30 --duration 1"]["exit"] == 2
    assert rows["ivsrc --help"]["ceiling_s"] == 0.3

"""Behaviour unchanged: the README's six scenarios and ``ivsrc reproduce``, against a revision.

    python benchmarks/unchanged.py --baseline REV

Runs each README scenario with ``ivsrc simulate ... --json`` on this checkout
and on revision REV (checked out into a temporary worktree, first on
``PYTHONPATH``), and once more on this checkout from the scenario file the
run's own JSON recorded (``--scenario``, written as TOML); then
``ivsrc reproduce`` on both. Every number of the baseline's JSON is compared
with the same key of the new ones: the table gives how many numbers, how
many differ at all and the largest relative difference. The ceiling is 1e-12.

Writes benchmarks/unchanged.json and benchmarks/unchanged.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
#: The README's table of scenarios: name -> simulate flags.
SCENARIOS = {
    "two_link, case 1": [],
    "two_link, case 2": ["--mass-error", "0.1"],
    "two_link, case 3, paper's gains": ["--mass-error", "0.1", "--payload", "1"],
    "two_link, case 3, designed gains": ["--mass-error", "0.1", "--payload", "1", "--kx1",
                                         "509.2", "609.2", "--kx2", "10", "10", "--delta",
                                         "0.05", "0.1"],
    "panda, +10 %": ["--robot", "panda", "--target-deg", "30", "-20", "-35", "-115", "40",
                     "60", "90", "--mass-error", "0.1"],
    "ur5, +10 %": ["--robot", "ur5", "--target-deg", "30", "-90", "110", "-70", "-130", "45",
                   "--mass-error", "0.1"],
}
CEILING = 1e-12


def ivsrc(args: list[str], src: Path | None, cwd: Path) -> int:
    """Run ``python -m ivsrc ARGS`` (``src`` first on the path); its exit status."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    return subprocess.run([sys.executable, "-m", "ivsrc", *args], env=env, cwd=cwd,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode


def numbers(data: Any, path: str = "") -> dict[str, float]:
    """Every number of a JSON document by its path (the recorded scenario left out)."""
    out: dict[str, float] = {}
    if isinstance(data, dict):
        for k, v in data.items():
            if k != "scenario":
                out.update(numbers(v, f"{path}/{k}"))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.update(numbers(v, f"{path}[{i}]"))
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        out[path] = float(data)
    return out


def compare(old: dict[str, float], new: dict[str, float]) -> dict[str, Any]:
    """How many of the baseline's numbers the new run has, differ, and by how much at most."""
    missing = sorted(set(old) - set(new))
    diffs, keys = [], set()
    for key, a in old.items():
        if key in new:
            b = new[key]
            same = a == b or (math.isnan(a) and math.isnan(b))
            diffs.append(0.0 if same else abs(a - b) / max(abs(a), abs(b), 1e-300))
            if not same:
                keys.add(re.sub(r"\[\d+\]", "", key))  # the metric, not the joint
    return {"numbers": len(diffs), "differ": sum(d > 0 for d in diffs),
            "max_relative": max(diffs, default=0.0), "missing": missing[:5],
            "keys": sorted(keys)}


def scenario_file(run_json: Path, folder: Path) -> Path:
    """The scenario a run's JSON recorded, written as TOML (what --scenario reads)."""
    sys.path.insert(0, str(REPO / "src"))
    from ivsrc import Scenario, write_scenario

    data = json.loads(run_json.read_text())["settings"]["scenario"]
    path = folder / (run_json.stem + ".toml")
    write_scenario(Scenario.from_dict(data), path)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="git revision to compare with")
    parser.add_argument("--no-reproduce", action="store_true", help="skip ivsrc reproduce")
    opts = parser.parse_args()
    rows: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        tree = root / "baseline"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree),
                        opts.baseline], check=True, capture_output=True)
        try:
            for k, (name, flags) in enumerate(SCENARIOS.items()):
                rows[name] = _scenario(k, flags, tree / "src", root)
                print(name, rows[name], flush=True)
            if not opts.no_reproduce:
                rows["ivsrc reproduce"] = _reproduce(tree / "src", root)
                print("reproduce", rows["ivsrc reproduce"], flush=True)
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)],
                           check=True, capture_output=True)
    (HERE / "unchanged.json").write_text(json.dumps({"baseline": opts.baseline, "rows": rows},
                                                    indent=2) + "\n")
    (HERE / "unchanged.md").write_text(_markdown(opts.baseline, rows))


def _scenario(k: int, flags: list[str], baseline: Path, root: Path) -> dict[str, Any]:
    old, new, again = (root / f"{tag}{k}.json" for tag in ("old", "new", "file"))
    codes = [ivsrc(["simulate", *flags, "--json", str(old)], baseline, root),
             ivsrc(["simulate", *flags, "--json", str(new)], None, root)]
    toml = scenario_file(new, root)
    codes.append(ivsrc(["simulate", "--scenario", str(toml), "--json", str(again)], None, root))
    base = numbers(json.loads(old.read_text()))
    return {"exit": codes, "flags": compare(base, numbers(json.loads(new.read_text()))),
            "scenario_file": compare(base, numbers(json.loads(again.read_text())))}


def _reproduce(baseline: Path, root: Path) -> dict[str, Any]:
    old, new = root / "rep_old", root / "rep_new"
    codes = [ivsrc(["reproduce", "--out", str(old), "--no-progress"], baseline, root),
             ivsrc(["reproduce", "--out", str(new), "--no-progress"], None, root)]
    base = numbers(json.loads((old / "results.json").read_text()))
    return {"exit": codes, "flags": compare(base, numbers(json.loads(
        (new / "results.json").read_text())))}


def _markdown(baseline: str, rows: dict[str, Any]) -> str:
    lines = [f"# Behaviour unchanged against {baseline}", "",
             "Every number of the baseline's `--json` (or `results.json`) against the same key "
             f"now, by the flags and by the recorded scenario file (ceiling {CEILING:g}).", "",
             "| run | numbers | differ (flags) | max rel. (flags) | differ (file) "
             "| max rel. (file) | the numbers that differ |", "|---|---|---|---|---|---|---|"]
    for name, row in rows.items():
        f, s = row["flags"], row.get("scenario_file")
        keys = sorted(set(f["keys"]) | set(s["keys"] if s else ()))
        lines.append(f"| {name} | {f['numbers']} | {f['differ']} | {f['max_relative']:.3g} | "
                     + (f"{s['differ']} | {s['max_relative']:.3g} |" if s else "- | - |")
                     + f" {', '.join(f'`{k}`' for k in keys) or '-'} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()

"""``ivsrc compare`` on six scenarios: the time it takes, and the same tables on two executors.

    python benchmarks/compare_speed.py            # about 2 minutes on 2 cores

The paper's case 2 (+10 % masses) and case 3 (1 kg payload) on two_link, and
Panda (+10 % masses, every joint moving 30 to 60 deg from its reference pose),
each as it is and with realism (Coulomb 1 N m + viscous 0.5 N m s/rad on every
joint, a 2^17-count encoder with the velocity by difference, the URDF's torque
limits, which the default actuator applies). Each command runs ``--budget
peak`` with the default controllers in a fresh interpreter, serially and on a
process pool of one worker per core; its table (``--out``) must be byte for
byte the same on both. The issue asks for the six to take at most 3 minutes on
2 cores.

Writes compare_speed.json and compare_speed.md here, and each scenario's
comparison.md under compare_speed/ (docs/comparison.md shows them).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ivsrc.outputs import write_text_atomic

HERE = Path(__file__).resolve().parent
#: The 30-60 deg move: Panda's reference pose (0, -45, 0, -135, 0, 90, 45) deg plus these.
PANDA = ["--robot", "panda", "--mass-error", "0.1", "--target-deg",
         "30", "-10", "40", "-90", "50", "145", "105"]
REALISM = ["--coulomb", "1", "--viscous", "0.5", "--encoder-counts", "131072",
           "--velocity", "difference"]
SCENARIOS = {
    "case 2": ["--mass-error", "0.1"],
    "case 3": ["--payload", "1"],
    "Panda": PANDA,
    "case 2, realism": ["--mass-error", "0.1", *REALISM],
    "case 3, realism": ["--payload", "1", *REALISM],
    "Panda, realism": [*PANDA, *REALISM],
}
#: The issue's ceiling for the six scenarios on 2 cores [s].
CEILING_S = 180.0


def _compare(args: list[str], executor: str, out: Path) -> float:
    """Wall time [s] of one ``ivsrc compare`` in a fresh interpreter."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ivsrc", "compare", *args, "--budget", "peak",
                    "--executor", executor, "--no-progress", "--out", str(out)],
                   check=True, capture_output=True, text=True, timeout=1800)
    return time.perf_counter() - start


def main() -> None:
    """Run the six scenarios on both executors; write the tables and the timing."""
    os.environ.setdefault("IVSRC_JIT", "always")  # compiled from the first step (ivsrc._jit)
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=HERE)
    out = parser.parse_args().out
    rows: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in SCENARIOS.items():
            tables = {}
            row: dict = {"command": "ivsrc compare " + " ".join(args) + " --budget peak"}
            for executor in ("serial", "process"):
                folder = Path(tmp) / f"{name}-{executor}".replace(" ", "_").replace(",", "")
                row[f"{executor}_s"] = round(_compare(args, executor, folder), 2)
                tables[executor] = (folder / "comparison.csv").read_text()
            row["identical"] = tables["serial"] == tables["process"]
            keep = out / "compare_speed" / (name.replace(" ", "_").replace(",", "") + ".md")
            keep.parent.mkdir(exist_ok=True)
            write_text_atomic(keep, (folder / "comparison.md").read_text())
            rows[name] = row
            print(name, row, flush=True)
    totals = {k: round(sum(r[f"{k}_s"] for r in rows.values()), 1) for k in ("serial", "process")}
    data = {"rows": rows, "total_s": totals, "ceiling_s": CEILING_S,
            "all_identical": all(r["identical"] for r in rows.values())}
    write_text_atomic(out / "compare_speed.json", json.dumps(data, indent=2) + "\n")
    lines = ["| scenario | serial [s] | process pool [s] | same table |", "|---|---|---|---|"]
    lines += [f"| {k} | {r['serial_s']:.1f} | {r['process_s']:.1f} | "
              f"{'yes' if r['identical'] else 'NO'} |" for k, r in rows.items()]
    lines.append(f"| **six scenarios** | **{totals['serial']:.1f}** | **{totals['process']:.1f}**"
                 f" | ceiling {CEILING_S:.0f} s |")
    write_text_atomic(out / "compare_speed.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

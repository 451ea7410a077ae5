"""``ivsrc design --fit-limits`` on the README's case, against a baseline revision, paired.

    python benchmarks/fit_limits.py --baseline REV [--repeats 5]

The README's command (two_link, torque limits 15 / 6 N m, masses +-10 %, a
0-1 kg payload) runs in a fresh interpreter, alternated with the same command
on revision REV (checked out into a temporary worktree, first on
``PYTHONPATH``), so that the machine's drift hits both alike. Both must print
the same design. Reported: the median wall time of each and the median of
the paired ratios. Writes benchmarks/fit_limits.json and benchmarks/fit_limits.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
COMMAND = ["design", "--robot", "two_link", "--torque-limit", "15", "6", "--mass-uncertainty",
           "0.1", "--payload", "1", "--fit-limits"]


def timed(src: Path | None) -> tuple[float, str]:
    """Wall time [s] and output of the command, fresh interpreter (``src`` first on the path)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "ivsrc", *COMMAND], env=env, check=True,
                         capture_output=True, text=True, cwd=tempfile.gettempdir())
    return time.perf_counter() - start, run.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="git revision to compare with")
    parser.add_argument("--repeats", type=int, default=5)
    opts = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree),
                        opts.baseline], check=True, capture_output=True)
        try:
            timed(None), timed(tree / "src")  # warm numba's cache and the page cache
            now, base, ratios, same = [], [], [], True
            for _ in range(opts.repeats):
                (t_new, out_new), (t_old, out_old) = timed(None), timed(tree / "src")
                now.append(t_new)
                base.append(t_old)
                ratios.append(t_new / t_old)
                same &= out_new == out_old
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)],
                           check=True, capture_output=True)
    row = {"baseline": opts.baseline, "repeats": opts.repeats, "command": "ivsrc " +
           " ".join(COMMAND), "now_s": statistics.median(now),
           "baseline_s": statistics.median(base), "paired_ratio": statistics.median(ratios),
           "same_output": same, "runs_now": now, "runs_baseline": base}
    (HERE / "fit_limits.json").write_text(json.dumps(row, indent=2) + "\n")
    (HERE / "fit_limits.md").write_text(
        f"# `design --fit-limits` against {opts.baseline}\n\n`{row['command']}`, "
        f"{opts.repeats} alternated runs in fresh interpreters.\n\n"
        "| now [s] | baseline [s] | paired ratio | same output |\n|---|---|---|---|\n"
        f"| {row['now_s']:.2f} | {row['baseline_s']:.2f} | {row['paired_ratio']:.3f} | "
        f"{'yes' if same else 'NO'} |\n")
    print(json.dumps({k: v for k, v in row.items() if not k.startswith("runs")}, indent=2))


if __name__ == "__main__":
    main()

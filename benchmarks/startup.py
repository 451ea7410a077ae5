"""First contact: wall time of `import ivsrc`, `ivsrc --help` and a cold `ivsrc simulate`.

Each command runs in a fresh interpreter (what a user's shell does), alternated
with the same command on a baseline checkout (``--baseline REF``: a git
revision, checked out into a temporary worktree and put first on
``PYTHONPATH``), so that the machine's drift hits both alike. Reported: the
median of ``--repeats`` runs and the median of the paired ratios. The first
run of each is discarded (it fills the OS page cache and numba's on-disk cache).

    python benchmarks/startup.py --baseline 4365f73 --repeats 9

Writes benchmarks/startup.json and benchmarks/startup.md.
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
#: The issue's ceilings [s] on this machine.
CEILINGS = {"import ivsrc": 0.5, "ivsrc --help": 0.3}
COMMANDS = {
    "import ivsrc": ["-c", "import ivsrc"],
    "ivsrc --help": ["-m", "ivsrc", "--help"],
    "ivsrc simulate (cold)": ["-m", "ivsrc", "simulate"],
}


def timed(args: list[str], src: Path | None) -> float:
    """Wall time [s] of ``python ARGS`` in a fresh process (``src`` first on the path)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], env=env, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, cwd=tempfile.gettempdir())
    return time.perf_counter() - start


def measure(repeats: int, baseline: Path | None) -> dict[str, dict[str, object]]:
    """Median wall times, alternated with the baseline when there is one."""
    rows: dict[str, dict[str, object]] = {}
    for name, args in COMMANDS.items():
        timed(args, None)
        if baseline is not None:
            timed(args, baseline)
        now, base = [], []
        for _ in range(repeats):
            now.append(timed(args, None))
            if baseline is not None:
                base.append(timed(args, baseline))
        row: dict[str, object] = {"median_s": statistics.median(now), "runs_s": now}
        if base:
            row["baseline_median_s"] = statistics.median(base)
            ratios = [a / b for a, b in zip(now, base, strict=True)]
            row["ratio_to_baseline"] = statistics.median(ratios)
        if name in CEILINGS:
            row["ceiling_s"] = CEILINGS[name]
        rows[name] = row
    return rows


def table(rows: dict[str, dict[str, object]], ref: str | None) -> str:
    """The Markdown table of ``rows``."""
    out = ["| command | median [s] | ceiling [s] | baseline " + (f"{ref} " if ref else "")
           + "median [s] | ratio (paired median) |", "|---|---|---|---|---|"]
    for name, r in rows.items():
        base = r.get("baseline_median_s")
        out.append(f"| `{name}` | {r['median_s']:.3f} | {r.get('ceiling_s', '-')} | "
                   + (f"{base:.3f} | {r['ratio_to_baseline']:.2f} |" if base is not None
                      else "- | - |"))
    return "\n".join(out)


def main() -> None:
    """Measure, print and write the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--baseline", metavar="REF", help="git revision to compare against")
    parser.add_argument("--out", type=Path, default=HERE, help="folder for startup.json/.md")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        src = None
        if args.baseline:
            tree = Path(tmp) / "baseline"
            subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", "-q",
                            str(tree), args.baseline], check=True)
            src = tree / "src"
        try:
            rows = measure(args.repeats, src)
        finally:
            if args.baseline:
                subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force",
                                str(tree)], check=True)
    text = table(rows, args.baseline)
    print(text)
    (args.out / "startup.json").write_text(json.dumps({"baseline": args.baseline,
                                                   "repeats": args.repeats, "rows": rows},
                                                  indent=2) + "\n")
    (args.out / "startup.md").write_text(f"# Start-up times\n\n`python benchmarks/startup.py "
                                     f"--baseline {args.baseline} --repeats {args.repeats}`"
                                     f" (2 cores, fresh interpreter per run).\n\n{text}\n")


if __name__ == "__main__":
    main()

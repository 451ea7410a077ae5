"""First contact: wall time of `import ivsrc`, `ivsrc --help` and cold `ivsrc simulate` runs.

Each command runs in a fresh interpreter (what a user's shell does), alternated
with the same command on a baseline checkout (``--baseline REF``: a git
revision, checked out into a temporary worktree and put first on
``PYTHONPATH``), so that the machine's drift hits both alike. Reported: the
best and the median of ``--repeats`` runs and the median of the paired ratios.
The first run of each is discarded (it fills the OS page cache and numba's
on-disk cache).

The two Panda commands are issue 29's: the one it names (refused: panda_joint4's
URDF range is [-176, -4] deg, so a 30 deg target for every joint is bad input,
exit 2) and a Panda run that moves for 1 s and settles (exit 0).

    python benchmarks/startup.py --baseline ac3088d --repeats 9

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
PANDA = ["-m", "ivsrc", "simulate", "--robot", "panda", "--duration", "1"]
#: The issues' ceilings [s] on this machine.
CEILINGS = {"import ivsrc": 0.5, "ivsrc --help": 0.3,
            "simulate --robot panda --target-deg 30 --duration 1": 1.0,
            "simulate --robot panda (1 s of motion)": 1.0}
#: name: (arguments, the exit status the command must end with).
COMMANDS: dict[str, tuple[list[str], int]] = {
    "import ivsrc": (["-c", "import ivsrc"], 0),
    "ivsrc --help": (["-m", "ivsrc", "--help"], 0),
    "simulate --robot panda --target-deg 30 --duration 1": ([*PANDA, "--target-deg", "30"], 2),
    "simulate --robot panda (1 s of motion)": (
        [*PANDA, "--q0-deg", "0", "0", "0", "-40", "0", "40", "0", "--target-deg", "0", "0", "0",
         "-30", "0", "30", "0", "--settle-tol", "0.5"], 0),
    "ivsrc simulate (cold, two_link, 3 s)": (["-m", "ivsrc", "simulate"], 0),
}


def timed(args: list[str], status: int, src: Path | None) -> float:
    """Wall time [s] of ``python ARGS`` in a fresh process (``src`` first on the path)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], env=env, check=False,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          cwd=tempfile.gettempdir())
    took = time.perf_counter() - start
    if done.returncode != status:
        raise SystemExit(f"{args}: exit {done.returncode}, expected {status}: "
                         f"{done.stderr.decode()[-300:]}")
    return took


def measure(repeats: int, baseline: Path | None) -> dict[str, dict[str, object]]:
    """Best and median wall times, alternated with the baseline when there is one."""
    rows: dict[str, dict[str, object]] = {}
    for name, (args, status) in COMMANDS.items():
        timed(args, status, None)
        if baseline is not None:
            timed(args, status, baseline)
        now, base = [], []
        for _ in range(repeats):
            now.append(timed(args, status, None))
            if baseline is not None:
                base.append(timed(args, status, baseline))
        row: dict[str, object] = {"best_s": min(now), "median_s": statistics.median(now),
                                  "runs_s": now, "exit": status}
        if base:
            row["baseline_best_s"] = min(base)
            row["baseline_median_s"] = statistics.median(base)
            row["baseline_runs_s"] = base
            ratios = [a / b for a, b in zip(now, base, strict=True)]
            row["ratio_to_baseline"] = statistics.median(ratios)
        if name in CEILINGS:
            row["ceiling_s"] = CEILINGS[name]
        rows[name] = row
    return rows


def table(rows: dict[str, dict[str, object]], ref: str | None) -> str:
    """The Markdown table of ``rows``."""
    base = f"baseline {ref} " if ref else "baseline "
    out = [f"| command | exit | best [s] | median [s] | ceiling [s] | {base}best [s] | "
           f"{base}median [s] | ratio (paired median) |", "|---|---|---|---|---|---|---|---|"]
    for name, r in rows.items():
        cells = [f"`{name}`", str(r["exit"]), f"{r['best_s']:.3f}", f"{r['median_s']:.3f}",
                 str(r.get("ceiling_s", "-"))]
        if "baseline_best_s" in r:
            cells += [f"{r['baseline_best_s']:.3f}", f"{r['baseline_median_s']:.3f}",
                      f"{r['ratio_to_baseline']:.2f}"]
        else:
            cells += ["-", "-", "-"]
        out.append("| " + " | ".join(cells) + " |")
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

"""``ivsrc design`` on an arm with URDF friction: now against a baseline revision, and verified.

    python benchmarks/design_speed.py --baseline 8495437    # about 6 minutes on 2 cores

z1 (URDF friction 1-2 N m and 1-2 N m s/rad), ``--target-deg 30 30 -30 30 30 30``,
masses +-10 %, a 0-0.5 kg payload, eps1 = 0.2 deg, at h = 2 ms (the default) and
1 ms. Each command runs in a fresh interpreter, on this checkout (serial and on a
2-process pool, the corners only as REV does; then with the default 200-draw
verification, and with the nominal friction off) and on revision REV (a
temporary git worktree first on ``PYTHONPATH``, serial: it has no executor).
The designed gains are then simulated on every corner of the box (friction
from 0 to the URDF's).

Writes design_speed.json and design_speed.md here.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import ivsrc
from ivsrc.constants import PAPER_H
from ivsrc.outputs import write_text_atomic

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
TARGET_DEG = (30.0, 30.0, -30.0, 30.0, 30.0, 30.0)
COMMAND = ["design", "--robot", "z1", "--target-deg", *map(str, TARGET_DEG),
           "--mass-uncertainty", "0.1", "--payload", "0.5", "--epsilon1-deg", "0.2"]
EPS1_DEG = 0.2


def _design(path: str | None, extra: list[str], out: Path) -> dict:
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = path + os.pathsep + env.get("PYTHONPATH", "")
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "ivsrc", *COMMAND, *extra, "--json", str(out)],
                         capture_output=True, text=True, env=env, timeout=7200)
    wall = time.perf_counter() - start
    data = json.loads(out.read_text()) if out.exists() else {}
    return {"wall_s": wall, "exit": run.returncode, "ok": data.get("ok"),
            "kx1": data.get("kx1"), "kx2": data.get("kx2"), "delta": data.get("delta"),
            "corners": len(data.get("corners", [])), "rounds": data.get("rounds"),
            "problems": data.get("problems", []), "best_reached_deg": data.get("best_reached_deg"),
            "best_corner": data.get("best_corner"), "draws": (data.get("verification") or {}
                                                              ).get("draws")}


def _warm(path: str | None) -> None:
    """One short z1 run, so no timed command pays for compiling the friction kernels."""
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = path + os.pathsep + env.get("PYTHONPATH", "")
    subprocess.run([sys.executable, "-m", "ivsrc", "simulate", "--robot", "z1", "--target-deg",
                    *map(str, TARGET_DEG), "--duration", "0.1", "--settle-tol", "90"],
                   capture_output=True, env=env, timeout=600, check=False)


def verify(h: float, row: dict) -> dict:
    """The designed gains simulated on every corner of the box: the worst deviation."""
    z1 = ivsrc.load_robot("z1")
    box = ivsrc.UncertaintySet(mass_error=0.1, payload=0.5)
    base = ivsrc.Scenario(robot=ivsrc.RobotSpec("z1"), h=h, controller=ivsrc.IVSRCSpec(
        kx1=tuple(row["kx1"]), kx2=tuple(row["kx2"]), delta=tuple(row["delta"])),
        reference=ivsrc.ConstantReference(np.deg2rad(TARGET_DEG)),
        actuator=ivsrc.IdealActuator())
    worst = np.zeros(z1.nv)
    for _, params in box.corners(z1):
        worst = np.maximum(worst, replace(base, truth=params).run().max_deviation)
    return {"worst_max_deviation_deg": np.rad2deg(worst).tolist(),
            "kept": bool(np.all(np.rad2deg(worst) <= EPS1_DEG))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="git revision to compare against")
    args = parser.parse_args()
    res: dict = {"baseline": args.baseline, "command": "ivsrc " + " ".join(COMMAND), "rows": {}}
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree),
                        args.baseline], check=True, capture_output=True)
        try:
            for path in (None, str(tree / "src")):  # compile (and cache) the kernels first
                _warm(path)
            # This checkout's runs first: they read its source, which may then change.
            for label, path, extra in (
                    ("now, serial, --verify 0", None, ["--verify", "0"]),
                    ("now, 2-process pool, --verify 0", None,
                     ["--executor", "process", "--workers", "2", "--verify", "0"]),
                    ("now, serial, --verify 200 (the default)", None, []),
                    ("now, serial, --nominal-friction none --verify 0", None,
                     ["--nominal-friction", "none", "--verify", "0"]),
                    (f"baseline {args.baseline}", str(tree / "src"), [])):
                for h in (PAPER_H, PAPER_H / 2):
                    flag = [] if h == PAPER_H else ["--h", str(h)]
                    row = _design(path, flag + extra,
                                  Path(tmp) / f"{h}-{len(res['rows'])}.json")
                    if row["ok"] and label == "now, serial, --verify 0":
                        row["verified"] = verify(h, row)
                    res["rows"][f"h = {h * 1e3:g} ms, {label}"] = row
                    print(f"h = {h}", label, {k: row[k] for k in ("wall_s", "ok", "corners")},
                          flush=True)
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)],
                           check=False, capture_output=True)
    write_text_atomic(HERE / "design_speed.json", json.dumps(res, indent=2) + "\n")
    write_text_atomic(HERE / "design_speed.md", markdown(res))
    print(markdown(res))
    return 0


def markdown(res: dict) -> str:
    lines = ["# `ivsrc design` on z1 with its URDF friction (benchmarks/design_speed.py)", "",
             f"`{res['command']}` (and `--h 0.001`), fresh interpreters, 2 cores.", "",
             "| run | wall [s] | corners | rounds | design | verified on every corner |",
             "|---|---|---|---|---|---|"]
    for name, r in res["rows"].items():
        reached = r.get("best_reached_deg")
        verdict = (f"kx1 = {r['kx1'][0]:g}" if r["ok"] else
                   f"none; smallest reached {reached:.4f} deg ({r['best_corner']})"
                   if reached is not None else
                   "none: " + (r["problems"][0][:70] if r["problems"] else f"exit {r['exit']}"))
        if r.get("draws"):
            verdict += f", verified over {r['draws']} draws"
        check = r.get("verified")
        shown = ("-" if check is None else
                 f"{'yes' if check['kept'] else 'NO'}, worst "
                 f"{max(check['worst_max_deviation_deg']):.4f} deg")
        lines.append(f"| {name} | {r['wall_s']:.1f} | {r['corners']} | {r['rounds']} | "
                     f"{verdict} | {shown} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())

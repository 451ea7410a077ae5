"""How often simpler stability conditions misjudge the sampled loop (docs/sampled_loop.md).

Random draws of rho in [0.05, 1.9], h in [0.5, 10] ms, a double pole p in [4, 16] 1/s and
h ks in [0, 2.5]; the exact label is the spectral radius of the linearized one-joint loop
(``ivsrc.analysis.sampled_loop.boundary``, itself checked against simulation in the tests).
Counts the draws that the old condition ``h ks < 4/rho - 2`` and the flip formula
``h (Kp + ks) < 4/rho - 2`` label wrongly, and what the flip formula misses.

Run: ``python benchmarks/sampled_boundary.py`` (about 20 s); writes sampled_boundary.md.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np

from ivsrc.analysis.sampled_loop import boundary

HERE = Path(__file__).resolve().parent
DRAWS = 4000
SEED = 0


def main() -> int:
    rng = np.random.default_rng(SEED)
    wrong: Counter[str] = Counter()
    for _ in range(DRAWS):
        rho, h, p = rng.uniform(0.05, 1.9), rng.uniform(5e-4, 1e-2), rng.uniform(4.0, 16.0)
        ks = rng.uniform(0.0, 2.5) / h
        b = boundary(rho, h, 2 * p, p * p)
        stable = ks < b.ks_max
        if (h * ks < 4 / rho - 2) != stable:
            wrong["old"] += 1
        if (h * (2 * p + ks) < 4 / rho - 2) != stable:
            wrong["flip"] += 1
            wrong[f"flip misses: {b.kind}"] += 1
    lines = ["# Simpler conditions against the exact sampled-loop boundary", "",
             f"{DRAWS} random draws (seed {SEED}; `benchmarks/sampled_boundary.py`):", "",
             "| condition | draws labelled wrongly |", "|---|---|",
             f"| `h ks < 4/rho - 2` (the earlier docs) | {wrong['old']} |",
             f"| `h (Kp + ks) < 4/rho - 2` (the flip alone) | {wrong['flip']} |", ""]
    lines += [f"- {k}: {v}" for k, v in sorted(wrong.items()) if k.startswith("flip misses")]
    (HERE / "sampled_boundary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

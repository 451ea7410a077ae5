"""The paper's numbers, in one place.

Section 3 of the IVSRC paper (:doc:`docs/conventions.md </conventions>` gives the citation,
the symbols and the errata) fixes a scenario: the two-link
arm from rest at ``q = 0`` to ``(90, -60) deg``, sampled every 2 ms for 3 s,
with the switching gains ``kx1 = 20``, ``kx2 = 10``, ``delta = 0.05`` and the
prescribed accuracy ``eps1 = 0.2 deg``. Every default of the library that is
one of these numbers (the controller's gains, the CLI's defaults, the design's
starting point), the reproduction, the tests and the benchmarks import it
from here; ``tests/test_layout.py`` checks that none is typed elsewhere.

This module sits on the ground floor (it imports nothing), so that every
layer may default to the paper's numbers without importing the reproduction.
All values SI: rad, s, 1/s (the paper's degrees converted here, once).
"""

from __future__ import annotations

import math

__all__ = [
    "PAPER_ROBOT",
    "PAPER_Q0",
    "PAPER_TARGET",
    "PAPER_H",
    "PAPER_DURATION",
    "PAPER_POLE",
    "PAPER_SURFACE_POLES",
    "PAPER_KX1",
    "PAPER_KX2",
    "PAPER_DELTA",
    "PAPER_GAINS",
    "PAPER_EPS1",
    "PAPER_N",
    "PAPER_KAPPA",
    "PAPER_GRAVITY",
    "PAPER_MASS_ERROR",
    "PAPER_PAYLOAD",
]

#: The paper's arm (bundled as ``urdf/two_link.urdf``).
PAPER_ROBOT = "two_link"
#: Initial joint coordinates [rad] (the paper starts at rest at 0).
PAPER_Q0 = (0.0, 0.0)
#: Reference ``qd`` [rad]: (90, -60) deg.
PAPER_TARGET = (math.radians(90.0), math.radians(-60.0))
#: Sample time ``h`` [s].
PAPER_H = 0.002
#: Simulated time of Section 3's figures [s].
PAPER_DURATION = 3.0
#: Double pole of surface 1 [1/s] (``Kp = 12``, ``KI = 36``; errata 1).
PAPER_POLE = 6.0
#: Double poles of surfaces 1-3 of Section 3.3 [1/s].
PAPER_SURFACE_POLES = (6.0, 8.0, 12.0)
#: Linear switching gain ``kx1`` [1/s].
PAPER_KX1 = 20.0
#: Continuous switching gain ``kx2`` [rad/s^2].
PAPER_KX2 = 10.0
#: Boundary layer ``delta`` [rad/s].
PAPER_DELTA = 0.05
#: The three switching gains as keyword arguments.
PAPER_GAINS: dict[str, float] = {"kx1": PAPER_KX1, "kx2": PAPER_KX2, "delta": PAPER_DELTA}
#: Prescribed accuracy ``eps1`` [rad]: 0.2 deg.
PAPER_EPS1 = math.radians(0.2)
#: The paper's bound ``N`` on the resultant disturbance (printed unit-less; errata 7).
PAPER_N = 5.0
#: The paper's decay rate ``kappa`` for surface 1 [1/s] (errata 5).
PAPER_KAPPA = 2.715
#: Gravity of the paper's arm [m/s^2].
PAPER_GRAVITY = 9.8
#: Case 2's relative mass and inertia error (true = nominal x 1.1).
PAPER_MASS_ERROR = 0.1
#: Case 3's unknown payload at the tip of link 2 [kg].
PAPER_PAYLOAD = 1.0

"""What Theorems 1 and 2 certify for given numbers: a surface's pole, gains, ``N`` and ``h``.

``ivsrc design`` without a robot prints this: Theorem 1's constants for a
double pole, Theorem 2's invariant bound for the switching gains and a bound
``N`` on the disturbance, the sampled loop's counterpart at ``h`` (its
stability limit and invariant ``eta``), and the accuracy they certify.
"""

from __future__ import annotations

import math
from typing import Any

from ..control.surface import IntegralSlidingSurface
from .checks import sampled_loop_check
from .sampled_loop import sampled_eta
from .theorems import theorem1, theorem2

__all__ = ["certificate"]


def certificate(pole: float, kx1: float, kx2: float, delta: float, n_bound: float, h: float,
                eps1: float, kappa: float | None = None) -> dict[str, Any]:
    """Theorems 1 and 2 (and their sampled forms) for one joint's numbers, JSON-ready.

    Args:
        pole: Double pole of the surface [1/s].
        kx1: Linear switching gain [1/s].
        kx2: Continuous switching gain [rad/s^2].
        delta: Boundary layer [rad/s].
        n_bound: Bound ``N`` on the resultant disturbance [rad/s^2].
        h: Sample time [s].
        eps1: Prescribed accuracy [rad].
        kappa: Theorem 1's decay rate [1/s] (None: the one minimising ``K/kappa``).
    """
    surface = IntegralSlidingSurface.from_double_pole(pole)
    t1 = theorem1(surface, kappa)
    t2 = theorem2(kx1, kx2, delta, n_bound)
    loop = sampled_loop_check([surface], [kx1], [kx2], [delta], h)
    sampled = sampled_eta(kx1, kx2, delta, n_bound, h)
    gamma, tight_gamma = t1.gamma_for(eps1), t1.gamma_for(eps1, tight=True)
    return {
        "pole": pole, "Kp": surface.kp, "KI": surface.ki,
        "K": t1.K, "kappa": t1.kappa, "kappa_optimal": kappa is None,
        "eps1_over_gamma": t1.eps1_over_gamma, "eps2_over_gamma": t1.eps2_over_gamma,
        "epsilon1": eps1, "epsilon1_deg": math.degrees(eps1), "gamma": gamma,
        "tight_eps1_over_gamma": t1.tight_eps1_over_gamma,
        "tight_eps2_over_gamma": t1.tight_eps2_over_gamma, "tight_gamma": tight_gamma,
        "kx1": kx1, "kx2": kx2, "delta": delta, "N": n_bound,
        "eta": t2.eta, "alpha1": t2.alpha1, "beta1": t2.beta1,
        "condition_39": t2.condition_39,
        "sampled_eta": sampled.eta if sampled.exists else None,
        "sampled_map_monotone": sampled.monotone,
        "certified": bool(loop.ok and sampled.exists and sampled.eta <= gamma),
        "certified_tight": bool(loop.ok and sampled.exists and sampled.eta <= tight_gamma),
        # No invariant interval (e.g. h kx1 >= 2): nothing to certify.
        "certified_eps1_deg": math.degrees(t1.eps1_for(sampled.eta)) if sampled.exists
        else None,
        "tight_certified_eps1_deg": math.degrees(t1.eps1_for(sampled.eta, tight=True))
        if sampled.exists else None,
        "h": h, "sampled_loop_slope_h": loop.slope_h[0],
        "sampled_loop_limit": loop.limit[0], "sampled_loop_kind": loop.kind[0],
        "sampled_loop_ok": loop.ok, "sampled_loop_limit_cycle": loop.limit_cycle[0],
    }

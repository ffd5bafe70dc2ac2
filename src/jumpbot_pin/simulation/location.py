"""Event location: where inside an accepted step a guard reached zero, by Brent's method on the dense output.

For a step t₀ → t₀ + h with dense output y(θ) (θ ∈ [0, 1], 4th order) and a guard g_i that is ≤ 0 at the
step end, θ_i is the root of θ ↦ g_i(t₀ + θh, y(θ)) (``brentq``, xtol = rtol = 1e-15); θ_i = 0 when g_i is
already ≤ 0 at the step start, and θ_i = 1 when the dense output stays above zero (the guard is ≤ 0 only
at the step end) or the guard's family says the onset belongs to the step end. The event is the earliest
θ; every guard within ``SAME_TIME`` of it fires with it.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .phases import HybridPhase

__all__ = ["SAME_TIME", "locate"]

#: s; events this close are handled together.
SAME_TIME = 1e-12


def locate(
    phase: HybridPhase, t0: float, y0: np.ndarray, h: float, onsets: list[int]
) -> tuple[float, list[int]]:
    """Earliest θ in [0, 1] (time t0 + θh) at which one of the ``onsets`` guards reaches 0, and which.

    Uses the stages of the step just taken by ``phase.stepper`` from (t0, y0) over h.
    """
    stepper = phase.stepper

    def value(theta: float, i: int) -> float:
        return phase.guard_value(i, t0 + theta * h, stepper.dense(y0, h, theta))

    roots = []
    for i in onsets:
        if phase.ends_step(i):
            roots.append((1.0, i))
            continue
        if value(0.0, i) <= 0.0:
            theta = 0.0
        elif value(1.0, i) > 0.0:  # the dense output stays above: take the step end, where the guard is ≤ 0
            theta = 1.0
        else:
            theta = brentq(value, 0.0, 1.0, args=(i,), xtol=1e-15, rtol=1e-15, maxiter=200)
        roots.append((theta, i))
    first = min(theta for theta, _ in roots)
    return first, [i for theta, i in roots if (theta - first) * h <= SAME_TIME]

"""Event location: where inside an accepted step a guard reached zero, by Brent's method on the dense output.

For a step t₀ → t₀ + h with dense output y(θ) (θ ∈ [0, 1], 4th order) and a guard g_i that is ≤ 0 at the
step end, θ_i is the root of θ ↦ g_i(t₀ + θh, y(θ)) (``brentq``, xtol = rtol = 1e-15); θ_i = 1 when the
dense output stays above zero (the guard is ≤ 0 only at the step end) or the guard's family says the onset
belongs to the step end. A guard already ≤ 0 at the step start is a latched one (a point that has just left
the floor starts at 0; its family fires it below −ε): located where it comes back after rising above
round-off within the step, else where g_i + ε reaches 0, its firing level. The event is the earliest θ;
every guard within ``SAME_TIME`` of it fires with it; :func:`refine` then finds the first root again on the
5th-order solution the event state is computed with.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..dynamics.contact_mode import GUARD_OFFSET
from .phases import HybridPhase

__all__ = ["SAME_TIME", "earlier_crossings", "locate", "refine", "state_only"]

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
            theta = _latched_root(value, i)
        elif value(1.0, i) > 0.0:  # the dense output stays above: take the step end, where the guard is ≤ 0
            theta = 1.0
        else:
            theta = _right_of_jump(
                value,
                i,
                brentq(value, 0.0, 1.0, args=(i,), xtol=1e-15, rtol=1e-15, maxiter=200),
                not phase.sampled,
            )
        roots.append((theta, i))
    first = min(theta for theta, _ in roots)
    return first, [i for theta, i in roots if (theta - first) * h <= SAME_TIME]


#: points of the dense output scanned for a latched guard's excursion above zero: geometric near the start
#: (a point leaving with a tiny speed comes back within nanoseconds), then uniform
SCAN = np.unique(np.concatenate((2.0 ** np.arange(-40.0, -5.0), np.linspace(0.0, 1.0, 33)[1:])))
#: a latched guard's excursion counts when it rises above this (round-off of a height such as q2 + r_z(q3))
ROUND_OFF = 1e-15


def _latched_root(value, i: int) -> float:
    """θ of a latched guard (≤ 0 at the step start: it started at 0), whose family found it below −ε.

    If it rose above round-off within the step and came back (a point let go that strikes again), the
    event is where it comes back, bracketed by the first clearly positive point of a scan of the dense
    output; otherwise (it sank at once) where it reaches −ε, its firing level (Brent's method on g + ε).
    """
    rising = None
    for theta in SCAN:
        g = value(float(theta), i)
        if rising is None:
            if g > ROUND_OFF:
                rising = float(theta)
        elif g <= 0.0:
            return brentq(value, rising, float(theta), args=(i,), xtol=1e-15, rtol=1e-15, maxiter=200)

    def shifted(theta: float, j: int) -> float:
        return value(theta, j) + GUARD_OFFSET

    if shifted(0.0, i) <= 0.0 or shifted(1.0, i) > 0.0:
        return 0.0 if shifted(0.0, i) <= 0.0 else 1.0
    return brentq(shifted, 0.0, 1.0, args=(i,), xtol=1e-15, rtol=1e-15, maxiter=200)


def refine(
    phase: HybridPhase, t0: float, y0: np.ndarray, h: float, k1: np.ndarray, theta: float, i: int
) -> float:
    """θ of guard i's root found again on the 5th-order solution (the state the event is taken at).

    The dense output is 4th order: its root can leave the recomputed state a little past the guard (a
    force of −1e-7 N where the guard is at −ε). Brent's method on θ ↦ g_i(y(t0 + θh)) with y the
    Runge–Kutta solution over θh, in a bracket of 1e-3 around θ; θ unchanged if that bracket has no sign
    change. (Each evaluation is one step of the stepper: its stages are overwritten.)
    """
    stepper = phase.stepper

    def value(theta_: float) -> float:
        return phase.guard_value(i, t0 + theta_ * h, stepper.solution(t0, y0, theta_ * h, k1))

    low, high = max(theta - 1e-3, 0.0), min(theta + 1e-3, 1.0)
    try:
        if value(low) > 0.0 >= value(high):
            root = brentq(value, low, high, xtol=1e-15, rtol=1e-15, maxiter=100)
            return _right_of_jump(lambda x, _: value(x), i, root, not phase.sampled)
    except ValueError:
        pass
    return theta


#: ulps of θ tried one by one right of a root before the steps double (see :func:`_right_of_jump`)
RIGHT_ULPS = 16
#: doubling steps tried after that: enough to pass one ulp of t whatever the step (θ's ulp × h ≪ t's ulp)
RIGHT_DOUBLINGS = 64


def _right_of_jump(value, i: int, theta: float, live: bool) -> float:
    """θ itself, or the nearest θ above it where the guard is ≤ 0 when the guard jumps there.

    (A controller that switches its law at that instant, e.g. at the end of a planned push-off: the value
    there is still > 0, the law of the instant before.) The next :data:`RIGHT_ULPS` floats; then, for a
    controller asked at every evaluation (``live``: only its law can make a guard jump), steps that
    double from there: in a step much shorter than the run so far an ulp of θ moves t = t₀ + θh by less
    than t's own ulp, so t (and the controller's law) would not change at all, the event would be taken
    at the instant before the jump, where nothing fires, and the switch would repeat at that time.
    """
    for _ in range(RIGHT_ULPS):
        if theta >= 1.0 or value(theta, i) <= 0.0:
            return theta
        theta = float(np.nextafter(theta, 2.0))
    if not live:
        return theta
    start, step = theta, float(np.spacing(theta))
    for _ in range(RIGHT_DOUBLINGS):
        if theta >= 1.0 or value(theta, i) <= 0.0:
            return theta
        theta = min(start + step, 1.0)
        step *= 2.0
    return start


def earlier_crossings(
    phase: HybridPhase, t0: float, y0: np.ndarray, h: float, k1: np.ndarray, theta: float
) -> tuple[list[int], float]:
    """Guards below −ε at the event state y(θ) that crossed zero before it, and the θ of the earliest.

    ([], θ) when there is none. A joint can pass its stop and come back inside one step, unseen at the step
    ends; if another guard's event falls inside that dip, the state there is past the stop. A guard not
    latched and below −ε at the event state (heights, margins, slip speeds: not forces, which a controller's
    law switch can make jump) is located on [0, θ] by Brent's method.
    """
    stepper = phase.stepper
    y = stepper.solution(t0, y0, theta * h, k1)
    values = phase.guard_values(y, stepper.rhs(t0 + theta * h, y))
    below = np.flatnonzero(values < -GUARD_OFFSET).tolist()
    past = [i for i in below if not phase.active[i] and state_only(phase, i)]
    if not past:
        return [], theta

    def value(theta_: float, i: int) -> float:
        return phase.guard_value(i, t0 + theta_ * h, stepper.solution(t0, y0, theta_ * h, k1))

    roots = []
    for i in past:
        if value(0.0, i) > 0.0:
            root = brentq(value, 0.0, theta, args=(i,), xtol=1e-15, rtol=1e-15, maxiter=100)
            roots.append((_right_of_jump(value, i, root, not phase.sampled), i))
    if not roots:
        return [], theta
    first = min(r for r, _ in roots)
    return [i for r, i in roots if (r - first) * h <= SAME_TIME], first


def state_only(phase: HybridPhase, i: int) -> bool:
    """Whether guard i is a function of the state alone (a height, a margin, a slip speed), not of a force."""
    family, j = phase.family_of(i)
    return not family.needs_derivative or j in getattr(family, "geometric", ())

"""Progress in simulated time: a run that cannot advance is stopped after a fixed amount of work.

The step budget (:class:`~.settings.WorkBudget`, ``MAX_STEPS_PER_SAMPLE`` steps per sample) grows with
t_final: 200 000 steps for a 2 s run at 1 kHz, minutes of wall time when every step is an event. A run
that is stuck needs no such budget to be recognised: its simulated time stops moving while the work goes
on. Two windows over the recent work, independent of t_final, say so:

- chatter (:class:`ChatterWatch`): :data:`CHATTER_SWITCHES` event instants (switches of the contacts or the
  stops, or any other event the loop fires and logs; the events of one instant count once) within
  :data:`CHATTER_SPAN` of simulated time, or within one sample period if that is shorter. A contact
  model that switches back and forth (two joints pressed into their stops, each impact releasing the
  other) repeats its events microseconds apart without end; the legitimate runs of the test campaigns
  (drops, jumps, landings) have at most 7 event instants within 0.1 ms and 13 within 1 ms. Event
  location and a switch cost milliseconds of Python each, so 20 instants are a fraction of a second.
  A *converging* accumulation is not chatter: a leg in flight pressed into three stops, each plastic impact
  throwing the other two off, strikes them in turn with speeds falling by about 0.5 per cycle, ~3 instants
  a cycle, microseconds apart (issue 23: 20 instants within 0.1 ms at strike speeds 0.03 → 2e-4 rad/s);
  with the Zeno cut-off (``ZENO_VELOCITY`` in :mod:`~jumpbot_pin.dynamics.contact_mode`) it ends in
  finitely many impacts, log(v0 / V_ZENO) / log(1 / r). A full window is therefore let through when it
  converges: every constraint struck in its later half (:data:`CHATTER_SWITCHES` / 2 instants) was struck
  in its earlier half too, at a speed at least 1 / :data:`CHATTER_FALL` higher. A repeating cycle (the
  same speeds again, or no strike at all: releases and engagements only) is stopped at its first full
  window, as before. Windows let through in a row (each instant within the span of its window's first)
  are capped at :data:`CHATTER_CONVERGING` instants: the speeds then fell by at least
  CHATTER_FALL^(CHATTER_CONVERGING / (CHATTER_SWITCHES / 2)), more than from 10 m/s to round-off.
  (Events in a row at one instant have their own, older cap, ``MAX_SAME_TIME_EVENTS`` in the simulator;
  a guard that fires with no event — the mode chosen again is the one it was in — is not counted here:
  near Painlevé's paradox hundreds such come within a microsecond, and the run then goes on.)
- stall (:class:`StallWatch`): :data:`STALL_STEPS` accepted steps advancing simulated time by less than
  :data:`STALL_SPAN` (a mean step below 1e-7 s, 100 times below the step budget's mean at 1 kHz), whether
  the steps collapse or each is cut short by an event; the legitimate runs' 1000 steps span at least
  0.15 s. It is checked where the step budget is (:meth:`~.settings.WorkBudget.check`), so on both
  engines: the compiled loop returns to it at its checkpoints.

Both raise :class:`~jumpbot_pin.errors.SimulationError` at the simulated time reached, naming what repeats
(the event kinds with their joints or points), the interval and the step size.
"""

from __future__ import annotations

from collections import Counter, deque

from ..errors import SimulationError
from .location import SAME_TIME

__all__ = [
    "CHATTER_CONVERGING",
    "CHATTER_FALL",
    "CHATTER_SPAN",
    "CHATTER_SWITCHES",
    "STALL_SPAN",
    "STALL_STEPS",
    "ChatterWatch",
    "StallWatch",
]

#: event instants within CHATTER_SPAN (or one sample period, if shorter) that stop the run
CHATTER_SWITCHES = 20
#: s of simulated time
CHATTER_SPAN = 1e-4
#: a window converges when each constraint's strikes in its later half are below this × those of its earlier
CHATTER_FALL = 0.9
#: event instants of converging windows in a row that stop the run all the same (a speed fall of 0.9^50)
CHATTER_CONVERGING = 500
#: accepted steps of the stall window
STALL_STEPS = 1000
#: s of simulated time: the least that STALL_STEPS steps must advance
STALL_SPAN = 1e-4


def _label(event) -> str:
    """The event's kind with what it concerns: "joint_stop ankle upper", "slip tip", "touchdown"."""
    details = event.details
    parts = [str(event.kind)]
    if details is not None:
        for key in ("joint", "point", "bound"):
            value = details.get(key)
            if value is not None:
                parts.append(str(value))
    return " ".join(parts)


def _strike(event) -> float | None:
    """The speed into its constraint of an impact event (m/s, rad/s; 0 if not recorded); None for others."""
    details = event.details
    if details is None:
        return None
    kind = str(event.kind)
    if kind == "joint_stop":
        velocity = details.get("velocity")
    elif kind == "touchdown":
        velocity = details.get("tip_velocity")
    elif kind == "heel_strike":
        velocity = details.get("velocity")
    else:
        return None
    if velocity is None:
        return 0.0
    return abs(float(velocity if kind == "joint_stop" else velocity[1]))


class ChatterWatch:
    """The chatter window (see the module): the times and events of the last event instants.

    Args:
        sample_period: the run's sample (or log) period, s; the window is at most this long.
    """

    def __init__(self, sample_period: float) -> None:
        self.span = min(CHATTER_SPAN, sample_period)
        self.times: deque[float] = deque(maxlen=CHATTER_SWITCHES)
        self.labels: deque[list[str]] = deque(maxlen=CHATTER_SWITCHES)
        #: per instant, the strike speed of each constraint struck at it (label → m/s or rad/s)
        self.strikes: deque[dict[str, float]] = deque(maxlen=CHATTER_SWITCHES)
        #: instants of converging windows in a row (see the module)
        self.converging = 0

    def _converges(self) -> bool:
        """The full window converges: each constraint struck later struck earlier, CHATTER_FALL × faster."""
        half = CHATTER_SWITCHES // 2
        earlier: dict[str, float] = {}
        later: dict[str, float] = {}
        for k, strikes in enumerate(self.strikes):
            into = earlier if k < half else later
            for label, speed in strikes.items():
                into[label] = max(into.get(label, 0.0), speed)
        return bool(later) and all(
            label in earlier and speed < CHATTER_FALL * earlier[label] for label, speed in later.items()
        )

    def logged(self, t: float, events: list, start: int, step: float) -> None:
        """After an event instant at t: ``events[start:]`` were logged by it (hs = ``step``, s).

        Raises:
            SimulationError: CHATTER_SWITCHES instants within the window's span.
        """
        new = [_label(e) for e in events[start:]]
        if not new:
            return
        strikes = {}
        for event, label in zip(events[start:], new, strict=True):
            speed = _strike(event)
            if speed is not None:
                strikes[label] = max(strikes.get(label, 0.0), speed)
        if self.times and t - self.times[-1] <= SAME_TIME:  # the same instant (a switch and its entry)
            self.labels[-1].extend(new)
            for label, speed in strikes.items():
                self.strikes[-1][label] = max(self.strikes[-1].get(label, 0.0), speed)
            return
        self.times.append(t)
        self.labels.append(new)
        self.strikes.append(strikes)
        if len(self.times) < CHATTER_SWITCHES:
            return
        span = self.times[-1] - self.times[0]
        if span >= self.span:
            self.converging = 0
            return
        if self._converges():
            self.converging += 1
            if self.converging < CHATTER_CONVERGING:
                return
        counts = Counter(label for labels in self.labels for label in labels)
        repeated = ", ".join(f"{label} ×{n}" for label, n in counts.most_common(4))
        if self.converging >= CHATTER_CONVERGING:
            raise SimulationError(
                f"the contacts chatter: {self.converging} event instants in converging windows in a row "
                f"({repeated} in the last {CHATTER_SWITCHES}), the last step {step:.3g} s; the run cannot "
                f"progress (the cap: {CHATTER_CONVERGING} instants of an accumulation)",
                t,
            )
        raise SimulationError(
            f"the contacts chatter: {CHATTER_SWITCHES} event instants within {span:.3g} s of simulated time "
            f"({repeated}), one every {span / (CHATTER_SWITCHES - 1):.3g} s, the last step {step:.3g} s; "
            f"the run cannot progress (the cap: {CHATTER_SWITCHES} within {self.span:g} s)",
            t,
        )


class StallWatch:
    """The stall window (see the module): the step count and time of the window's start.

    :attr:`mark` is the step count at which :meth:`check` is due next.
    """

    def __init__(self) -> None:
        self.start_steps, self.start_t = 0, 0.0
        self.mark = STALL_STEPS

    def check(self, steps: int, t: float, hs: float) -> None:
        """At ``steps`` accepted steps, time t (s), step hs (s): a new window once this one is full.

        Raises:
            SimulationError: the window's STALL_STEPS steps advanced less than STALL_SPAN.
        """
        if steps < self.mark:
            return
        advanced = t - self.start_t
        if advanced < STALL_SPAN:
            n = steps - self.start_steps
            raise SimulationError(
                f"the integration stalls: {n} steps advanced {advanced:.3g} s of simulated time (a mean step "
                f"of {advanced / n:.3g} s, the last {hs:.3g} s); the run cannot progress "
                f"(the cap: {STALL_STEPS} steps must advance {STALL_SPAN:g} s)",
                t,
            )
        self.start_steps, self.start_t = steps, t
        self.mark = steps + STALL_STEPS

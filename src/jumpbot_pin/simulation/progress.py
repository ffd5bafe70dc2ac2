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

__all__ = ["CHATTER_SPAN", "CHATTER_SWITCHES", "STALL_SPAN", "STALL_STEPS", "ChatterWatch", "StallWatch"]

#: event instants within CHATTER_SPAN (or one sample period, if shorter) that stop the run
CHATTER_SWITCHES = 20
#: s of simulated time
CHATTER_SPAN = 1e-4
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


class ChatterWatch:
    """The chatter window (see the module): the times and events of the last event instants.

    Args:
        sample_period: the run's sample (or log) period, s; the window is at most this long.
    """

    def __init__(self, sample_period: float) -> None:
        self.span = min(CHATTER_SPAN, sample_period)
        self.times: deque[float] = deque(maxlen=CHATTER_SWITCHES)
        self.labels: deque[list[str]] = deque(maxlen=CHATTER_SWITCHES)

    def logged(self, t: float, events: list, start: int, step: float) -> None:
        """After an event instant at t: ``events[start:]`` were logged by it (hs = ``step``, s).

        Raises:
            SimulationError: CHATTER_SWITCHES instants within the window's span.
        """
        new = [_label(e) for e in events[start:]]
        if not new:
            return
        if self.times and t - self.times[-1] <= SAME_TIME:  # the same instant (a switch and its entry)
            self.labels[-1].extend(new)
            return
        self.times.append(t)
        self.labels.append(new)
        if len(self.times) < CHATTER_SWITCHES:
            return
        span = self.times[-1] - self.times[0]
        if span >= self.span:
            return
        counts = Counter(label for labels in self.labels for label in labels)
        repeated = ", ".join(f"{label} ×{n}" for label, n in counts.most_common(4))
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

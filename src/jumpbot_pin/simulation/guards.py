"""Guards: the scalar functions of the state whose crossing of zero is an event (scipy's event functions).

A :class:`Guard` is a name, an event kind, a crossing direction and a reset map (None: the event is only
logged). Guards come in :class:`GuardFamily` objects that evaluate several values from one computation
(e.g. one forward-kinematics pass for every point height) into a slice of their phase's guard vector:

    g(y, ẏ) ∈ ℝᵐ,   stored so that g_i > 0 means "nothing happening" and the event is g_i reaching ≤ 0
    (a guard with ``Crossing.UP`` is stored negated).

Each stored value fires once when it becomes ≤ 0 and is then latched until it is > 0 again (re-armed); the
phase keeps the latches (a boolean vector). A family may refine that rule through its hooks:

    enter(entry, offset)                   the phase begins: set the family's latches, fire at once
    watch(y, g, bad, latch, offset, out)   every step end (after the latch rule): extra onsets
    after_sample(q, y, ẏ, latch, offset)   right after a new torque sample (``torque_dependent`` only)
    ends_step(j)                           location: take the step end as the event time

A reset map is called as ``reset(t, y, ẏ, log, at_sample=, latched=, final=)`` and returns the
:class:`Transition` (the next phase and its state), after logging the rows and events it makes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, NamedTuple, Protocol

import numpy as np

from ..dynamics.jumpbot import Phase
from .events import EventDetails, EventKind

__all__ = ["Crossing", "Entry", "Guard", "GuardFamily", "ResetMap", "Transition"]


class Crossing(IntEnum):
    """Which way a guard's function crosses zero at its event (scipy's ``direction``)."""

    DOWN = -1  # from > 0 to ≤ 0
    UP = 1  # from < 0 to ≥ 0


class Transition(NamedTuple):
    """The outcome of a reset map: the phase to enter and its state.

    Attributes:
        phase: the next phase. y: its state. forced: the ground phase is entered by a touchdown of a tip
        that had just left the floor (the foot is then held on it). released: the air phase is entered with
        the tip on the floor (the touchdown guard starts disarmed). target: the phase object to enter
        (None: the simulator's phase of ``phase``).
    """

    phase: Phase
    y: np.ndarray
    forced: bool = False
    released: bool = False
    target: Any = None


class ResetMap(Protocol):
    """``reset(t, y, dy, log, *, at_sample, latched, final) -> Transition`` (see the module docstring).

    ``latched``: the guard was latched when it fired; ``final``: the run ends at this instant (no search
    for what would follow).
    """

    def __call__(
        self,
        t: float,
        y: np.ndarray,
        dy: np.ndarray,
        log: Any,
        *,
        at_sample: bool,
        latched: bool,
        final: bool,
    ) -> Transition:
        """Log what the reset does at (t, y) and return where the run goes on."""
        ...


@dataclass(frozen=True)
class Guard:
    """One guard: a name, the kind of its event, its crossing direction and its reset map.

    Attributes:
        name: e.g. "knee_point", "knee.upper". kind: the :class:`EventKind` logged.
        direction: the crossing that is the event. reset: the reset map, None: the event is only logged.
    """

    name: str
    kind: EventKind
    direction: Crossing = Crossing.DOWN
    reset: ResetMap | None = None


class Entry(NamedTuple):
    """What a family sees when its phase begins at (t, y) with ẏ = dy.

    Attributes:
        values, bad: the phase's guard vector there and ``values <= 0``.
        latch: the phase's new latches (carried over for families watched in the previous phase too);
            families set theirs in place.
        stale: the latches this phase had when it was last left (zeros before it was first entered).
        forced, released: from the :class:`Transition`.
    """

    t: float
    y: np.ndarray
    dy: np.ndarray
    values: np.ndarray
    bad: np.ndarray
    latch: np.ndarray
    stale: np.ndarray
    forced: bool
    released: bool


class GuardFamily:
    """Guards evaluated together; subclasses set ``guards`` and implement :meth:`evaluate`, :meth:`details`.

    Class attributes:
        needs_derivative: the values read ẏ (then locating one of them evaluates the right-hand side).
        torque_dependent: the values change when the held torque does (re-checked after each sample).
        watches: :meth:`watch` does something (it is called at every step end).
    """

    guards: Sequence[Guard] = ()
    needs_derivative = False
    torque_dependent = False
    watches = False

    @property
    def size(self) -> int:
        """How many values the family writes."""
        return len(self.guards)

    def evaluate(self, q: np.ndarray, y: np.ndarray, dy: np.ndarray | None, out: np.ndarray, offset: int):
        """Write the family's values at the phase state y (air coordinates q (6,)) into out[offset:]."""
        raise NotImplementedError

    def details(
        self, j: int, phase: Phase, q: np.ndarray, y: np.ndarray, dy: np.ndarray, at_sample: bool
    ) -> EventDetails:
        """The details of the event of guard ``j`` (of this family) at the phase state y (air q (6,))."""
        raise NotImplementedError

    def enter(self, entry: Entry, offset: int) -> list[int]:
        """The phase begins: a value already ≤ 0 is latched without an event. Returns onsets (indices)."""
        stop = offset + self.size
        entry.latch[offset:stop] |= entry.bad[offset:stop]
        return []

    def watch(self, y, values, bad, latch, offset: int, onsets: list[int]) -> None:
        """At a step end, after the latch rule: append further onsets (phase indices) to ``onsets``."""

    def after_sample(self, q, y, dy, latch, offset: int) -> list[int]:
        """Right after a new torque sample: the values that are now ≤ 0 and not latched."""
        out = np.empty(offset + self.size)
        self.evaluate(q, y, dy, out, offset)
        return [
            offset + j
            for j, guard in enumerate(self.guards)
            if -guard.direction * out[offset + j] <= 0.0 and not latch[offset + j]
        ]

    def ends_step(self, j: int) -> bool:
        """Whether the onset of guard ``j`` in this step is at the step end (no root search)."""
        return False

"""What a contact mode is: each foot point's state, the engaged joint stops, and the outcome of its solve.

A point (the foot tip, the heel) is ``off``, ``stick`` or sliding (``slide_forward``: slipping towards +x,
``slide_back``); a :class:`ContactMode` is the two points' states and the engaged :class:`Stop` s, and names
its :class:`~jumpbot_pin.dynamics.phase.Phase`. :class:`ContactSolution` is what solving a mode gives
(:mod:`~jumpbot_pin.dynamics.foot_contact`): accelerations or velocities after an impact, the floor's and
the stops' forces, and how far the mode breaks Signorini and Coulomb there. The tolerances here are the
ones the mode choice uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from .phase import Phase

__all__ = [
    "FORCE_TOLERANCE",
    "GAP_TOLERANCE",
    "GUARD_OFFSET",
    "POINTS",
    "VELOCITY_TOLERANCE",
    "ZENO_VELOCITY",
    "ContactMode",
    "ContactSolution",
    "PointContact",
    "Stop",
]

#: m; a point this close to the floor touches it.
GAP_TOLERANCE = 1e-9
#: m/s; a normal or slip speed this small is zero (the point rests or sticks).
VELOCITY_TOLERANCE = 1e-7
#: N, N s, m/s², m/s: how far a complementarity condition may be broken by round-off in a consistent mode.
FORCE_TOLERANCE = 1e-10
#: N, m, rad, m/s: the contact guards' offset — five times the tolerance, so that a mode the switch accepts
#: starts with its force guards > 0, and a guard's event breaks its condition by this much
GUARD_OFFSET = 5.0 * FORCE_TOLERANCE

#: m/s (rad/s for a stop): the Zeno cut-off. A constraint touching the floor (at its stop) that separates
#: slower than this after an impact, or at any switch, is made persistent: its velocity is projected to zero
#: with the mass metric. sqrt(2 g GAP_TOLERANCE), g = 9.81 m/s²: a row leaving this slowly under gravity
#: rises less than the gap tolerance before it comes back, so it cannot be told apart from one at rest, and
#: letting it go would only start an accumulation of ever smaller impacts (about 1.4e-4).
ZENO_VELOCITY = (2.0 * 9.81 * GAP_TOLERANCE) ** 0.5

POINTS = ("tip", "heel")


class PointContact(StrEnum):
    """The state of one contact point."""

    OFF = "off"
    STICK = "stick"
    SLIDE_FORWARD = "slide_forward"
    SLIDE_BACK = "slide_back"

    @property
    def down(self) -> bool:
        """Whether the point is held on the floor."""
        return self is not PointContact.OFF

    @property
    def slip_direction(self) -> int:
        """+1 sliding forward, −1 back, 0 otherwise."""
        return {PointContact.SLIDE_FORWARD: 1, PointContact.SLIDE_BACK: -1}.get(self, 0)


@dataclass(frozen=True, order=True)
class Stop:
    """An engaged hard stop: coordinate k of q (3, 4, 5: ankle, knee, hip) at ``bound`` (−1 lower, +1 up)."""

    coordinate: int
    bound: int


@dataclass(frozen=True)
class ContactMode:
    """Which constraints act: the tip's and the heel's state and the engaged stops (sorted)."""

    tip: PointContact = PointContact.OFF
    heel: PointContact = PointContact.OFF
    stops: tuple[Stop, ...] = ()

    @property
    def phase(self) -> Phase:
        """The phase this mode is (the stops do not change it)."""
        tip, heel = self.tip, self.heel
        if not tip.down and not heel.down:
            return Phase.AIR
        if tip.down and heel.down:
            return Phase.FLAT if tip is PointContact.STICK else Phase.FLAT_SLIDE
        if tip.down:
            return Phase.GROUND if tip is PointContact.STICK else Phase.TIP_SLIDE
        return Phase.HEEL if heel is PointContact.STICK else Phase.HEEL_SLIDE

    def point(self, name: str) -> PointContact:
        """The state of point ``name`` ("tip" or "heel")."""
        return self.tip if name == "tip" else self.heel

    def __str__(self) -> str:
        stops = "".join(
            f"+{'lower' if s.bound < 0 else 'upper'} stop q{s.coordinate + 1}" for s in self.stops
        )
        return f"tip {self.tip.value}, heel {self.heel.value}{stops}"


@dataclass(frozen=True)
class ContactSolution:
    """The outcome of one mode's solve.

    Attributes:
        mode: the mode solved.
        result: (6,) accelerations (m/s², rad/s²) or, for an impact, velocities after it.
        tip_force, heel_force: (2,) (F_x, F_z) of the floor on the point, N (impact: N s).
        stop_forces: generalized force of each engaged stop (its order in ``mode.stops``), N m (N m s).
        violation: the largest amount by which a complementarity condition is broken (0: consistent).
    """

    mode: ContactMode
    result: np.ndarray
    tip_force: np.ndarray
    heel_force: np.ndarray
    stop_forces: np.ndarray = field(default_factory=lambda: np.zeros(0))
    violation: float = 0.0

    @property
    def consistent(self) -> bool:
        """The mode obeys Signorini and Coulomb here (to round-off)."""
        return self.violation <= FORCE_TOLERANCE

"""What a simulation logs at an event: its kind (:class:`EventKind`) and typed details, one class per kind.

Every details class is a frozen dataclass and a read-only :class:`~collections.abc.Mapping` over its JSON
object, so ``event.details["Fz"]``, ``.get("at_sample")`` and ``.items()`` read it like the plain dict that
is saved, and two details are equal when their JSON objects are. ``to_json()`` gives that dict: the fields
in declaration order (tuples as lists, enums as their string values), then the flags (``at_sample``,
``immediate``, ``forced``) that are true; a false flag is left out (and ``energy_gain``, J, unless > 0).
``details_from_json(kind, dict)`` is the
inverse (``SimulationResult.load`` uses it, also for files written before the details were typed: their JSON
is the same).

    kind          class               JSON keys                                       units
    liftoff       LiftoffDetails      Fx, Fz, x [, at_sample] [, immediate] [, impact]  N, N, m (the tip)
                                      [, painleve]
    touchdown     TouchdownDetails    x, tip_velocity [vx, vz], impulse [Px, Pz],     m, m/s, N s, J
                                      energy_loss [, forced]
    heel_strike   ImpactDetails       point, x, velocity [vx, vz], impulse [Px, Pz],  m, m/s, N s, J
                                      energy_loss
    tip_lift      ContactDetails      point, x, phase [, at_sample]                   x of the point, m
    heel_lift     ContactDetails      point, x, phase [, at_sample]
    stick         ContactDetails      point, x, phase [, at_sample] [, jam]
    heel_contact  ContactDetails      point, x, phase [, at_sample]  (files before 0.3: the heel touched)
    fall          ContactDetails      point, x, phase [, at_sample]
    joint_limit   JointLimitDetails   joint, bound ("lower"/"upper"), limit, value    m or rad
                                      [, at_sample]
    joint_stop    StopDetails         joint, bound, limit, velocity, impulse,         rad, rad/s, N m s, J
                                      energy_loss
    stop_release  JointLimitDetails   joint, bound, limit, value [, at_sample]
    slip          SlipDetails         Fx, Fz, ratio = |Fx|/Fz, mu, point [, at_sample] N, N, -, -
                                      (point "tip", "heel", or "foot": the flat foot as one body)
    torque_limit  TorqueLimitDetails  joint, requested, limit                         N m
    end           EndDetails          reason ("t_final" or the kind that stopped the run)

Every kind but ``end`` and ``torque_limit`` may carry ``energy_gain`` (J ≥ 0): what the contact switch of that
instant added to T + V and could not give back, plus what earlier switches that logged no event added (carried
to the next event a switch logs; see :meth:`~.contact_switch.ContactSwitch.settle`); absent, 0. A gain is
reported there only: the ``energy_loss`` of an event (J) is never negative.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from enum import Enum, StrEnum
from typing import Any, NamedTuple

from ..dynamics.jumpbot import Phase

__all__ = [
    "EVENT_KINDS",
    "ContactDetails",
    "EndDetails",
    "Event",
    "EventDetails",
    "EventKind",
    "GuardDetails",
    "ImpactDetails",
    "JointLimitDetails",
    "StopDetails",
    "LiftoffDetails",
    "SlipDetails",
    "TorqueLimitDetails",
    "TouchdownDetails",
    "details_from_json",
]


class EventKind(StrEnum):
    """The kinds of event a simulation logs (a ``str``: ``EventKind.LIFTOFF == "liftoff"``)."""

    LIFTOFF = "liftoff"
    TOUCHDOWN = "touchdown"
    SLIP = "slip"
    STICK = "stick"
    HEEL_STRIKE = "heel_strike"
    TIP_LIFT = "tip_lift"
    HEEL_LIFT = "heel_lift"
    JOINT_STOP = "joint_stop"
    STOP_RELEASE = "stop_release"
    HEEL_CONTACT = "heel_contact"
    FALL = "fall"
    JOINT_LIMIT = "joint_limit"
    TORQUE_LIMIT = "torque_limit"
    END = "end"


#: Every kind of event a simulation can log, as plain strings.
EVENT_KINDS = frozenset(kind.value for kind in EventKind)


def flag() -> Any:
    """A boolean field, keyword-only, written to JSON (after the other fields) only when it is true."""
    return field(default=False, kw_only=True, metadata={"flag": True})


def gain() -> Any:
    """The energy a switch added that it could not give back (J, ≥ 0; keyword-only), written only when > 0.

    (A switch puts points on the floor and joints on their stops, moving q by at most the gap tolerance; the
    contact switch gives the potential energy that adds back from the kinetic energy, and reports here what
    a robot nearly at rest could not give back.)
    """
    return field(default=0.0, kw_only=True, metadata={"optional": True})


def _json_value(value: Any) -> Any:
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, tuple):
        return list(value)
    return value


class EventDetails(Mapping):
    """Base of the typed details: a read-only mapping over :meth:`to_json` (same keys, same order)."""

    __slots__ = ()

    def to_json(self) -> dict:
        """The details as the JSON object written to files: the fields in order, then the true flags."""
        out, flags = {}, {}
        for f in fields(self):  # type: ignore[arg-type]  (every subclass is a dataclass)
            value = getattr(self, f.name)
            if f.metadata.get("optional"):
                if value:
                    flags[f.name] = value
            elif not f.metadata.get("flag"):
                out[f.name] = _json_value(value)
            elif value:
                flags[f.name] = True
        out.update(flags)
        return out

    @classmethod
    def from_json(cls, data: Mapping) -> EventDetails:
        """The details from their JSON object (lists become tuples)."""
        return cls(**{key: tuple(v) if isinstance(v, list) else v for key, v in data.items()})

    def __getitem__(self, key: str) -> Any:
        return self.to_json()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_json())

    def __len__(self) -> int:
        return len(self.to_json())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.to_json()})"


#: the decorator of every details class: frozen, compared (and printed) through its JSON object
details = dataclass(frozen=True, eq=False, repr=False)


@details
class GuardDetails(EventDetails):
    """Details of an event found by a guard; ``at_sample``: found right after a new torque sample."""

    at_sample: bool = flag()
    energy_gain: float = gain()


@details
class LiftoffDetails(GuardDetails):
    """The foot leaves the floor.

    Attributes:
        Fx, Fz: the floor's force on the whole foot (tip and heel) just before, N.
        x: where the tip was, m.
        immediate: at once after a touchdown (Fz ≤ 0 right after the impact).
        impact: thrown off by an impact at that instant (a joint striking its stop, the other point
            striking the floor): the plastic impact over every touching constraint left the foot separating
            faster than ``ZENO_VELOCITY``; Fx, Fz are the force before that impulse.
        painleve: the foot stuck at its friction cone's edge and the slide its friction calls for is in
            Painlevé's region (:meth:`~jumpbot_pin.dynamics.foot_contact.FloorContacts.painleve`): no
            slide is consistent, the free foot leaves the floor, and the normal force Fz > 0 drops to zero
            without an impact (the one consistent mode of Signorini–Coulomb there).
    """

    Fx: float
    Fz: float
    x: float
    immediate: bool = flag()
    impact: bool = flag()
    painleve: bool = flag()


@details
class TouchdownDetails(EventDetails):
    """The foot tip reaches the floor.

    Tip x m, its velocity (vx, vz) m/s just before, the impulse of the floor (Px, Pz) N s, the kinetic
    energy lost in the plastic impact J; ``forced``: the tip went into the floor right after leaving it
    (the foot is then held on the floor).
    """

    x: float
    tip_velocity: tuple[float, float]
    impulse: tuple[float, float]
    energy_loss: float
    forced: bool = flag()
    energy_gain: float = gain()


@details
class ImpactDetails(EventDetails):
    """A point strikes the floor (the heel: "heel_strike").

    The point, its x m and velocity (vx, vz) m/s just before, the impulse of the floor on it (Px, Pz) N s and
    the kinetic energy the whole impact lost, J.
    """

    point: str
    x: float
    velocity: tuple[float, float]
    impulse: tuple[float, float]
    energy_loss: float
    energy_gain: float = gain()


@details
class StopDetails(EventDetails):
    """A joint strikes its hard stop ("joint_stop").

    The joint, its bound ("lower"/"upper") and limit (rad), its velocity just before (rad/s), the stop's
    impulse (N m s) and the kinetic energy the whole impact lost (J).
    """

    joint: str
    bound: str
    limit: float
    velocity: float
    impulse: float
    energy_loss: float
    energy_gain: float = gain()


@details
class ContactDetails(GuardDetails):
    """A contact changes without an impact, or another named point reaches the floor.

    Kinds: "tip_lift", "heel_lift", "stick" (``jam``: a slip stopped by an impulse), "fall";
    files before 0.3 also have "heel_contact".

    The point's name ("tip", "heel", "foot" for the flat foot, or a fall point), its x (m) and the phase it
    happened in.
    """

    point: str
    x: float
    phase: Phase
    jam: bool = flag()

    def __post_init__(self) -> None:
        object.__setattr__(self, "phase", Phase(self.phase))


@details
class JointLimitDetails(GuardDetails):
    """A coordinate reaches a URDF limit.

    Its name (``AIR_JOINTS``), which bound ("lower" or "upper"), the bound and the coordinate's value there
    (m for q1, q2; rad for the angles).
    """

    joint: str
    bound: str
    limit: float
    value: float


@details
class SlipDetails(GuardDetails):
    """Friction is exceeded, |Fx| > μ Fz while Fz carries load: (Fx, Fz) N, |Fx|/Fz (inf if Fz ≤ 0), μ."""

    Fx: float
    Fz: float
    ratio: float
    mu: float
    point: str = "tip"


@details
class TorqueLimitDetails(EventDetails):
    """A motor's command starts being clipped: the joint, the requested torque and the limit, N m."""

    joint: str
    requested: float
    limit: float


@details
class EndDetails(EventDetails):
    """The run is over: "t_final", or the kind of the event that stopped it."""

    reason: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "reason", str(_json_value(self.reason)))


_DETAILS: dict[EventKind, type[EventDetails]] = {
    EventKind.LIFTOFF: LiftoffDetails,
    EventKind.TOUCHDOWN: TouchdownDetails,
    EventKind.SLIP: SlipDetails,
    EventKind.STICK: ContactDetails,
    EventKind.HEEL_STRIKE: ImpactDetails,
    EventKind.TIP_LIFT: ContactDetails,
    EventKind.HEEL_LIFT: ContactDetails,
    EventKind.JOINT_STOP: StopDetails,
    EventKind.STOP_RELEASE: JointLimitDetails,
    EventKind.HEEL_CONTACT: ContactDetails,
    EventKind.FALL: ContactDetails,
    EventKind.JOINT_LIMIT: JointLimitDetails,
    EventKind.TORQUE_LIMIT: TorqueLimitDetails,
    EventKind.END: EndDetails,
}


def details_from_json(kind: str, data: Mapping) -> EventDetails:
    """Typed details of an event of ``kind`` from its JSON object (as written by ``to_json``).

    Raises:
        ValueError: unknown kind; TypeError: keys that do not belong to the kind.
    """
    return _DETAILS[EventKind(kind)].from_json(data)


class Event(NamedTuple):
    """One event of a simulation: ``t, kind, details = event``.

    Attributes:
        time: when it happened, s (located by root finding to ~1e-12 s for crossings of the state).
        kind: an :class:`EventKind` (a ``str``, one of :data:`EVENT_KINDS`).
        details: what happened, an :class:`EventDetails` of the kind (read like a dict, by key).
    """

    time: float
    kind: str
    details: Mapping

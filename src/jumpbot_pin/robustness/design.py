"""A design of the robot: the shipped one with other gears, supply, trunk mass or link lengths.

A design is what a sweep varies and what the controller then knows (its model); perturbations are drawn
around it. Changing the gear ratio changes the motors as seen at the joint (:mod:`jumpbot_pin.motors`):
torque × N, speed ÷ N, reflected rotor inertia × N². The trunk's mass is set with its inertia about the COG
scaled alike (a denser trunk of the same shape); a length scales the link as in
:mod:`jumpbot_pin.description.variants`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, fields

from ..checks import is_real
from ..description import DescriptionChanges, vary_description
from ..dynamics.jumpbot import Jumpbot, load
from ..errors import InvalidArgumentError

__all__ = ["DESIGN_PARAMETERS", "Design", "design_robot"]

#: what a design may set, with its unit (the names of ``jumpbot sweep NAME=LOW:HIGH:N``)
DESIGN_PARAMETERS = {
    "gear_ratio": "",
    "supply_voltage": "V",
    "trunk_mass": "kg",
    "shank_length": "m",
    "thigh_length": "m",
    "trunk_length": "m",
}

_LENGTHS = {"shank_length": "shank", "thigh_length": "thigh", "trunk_length": "trunk"}


@dataclass(frozen=True)
class Design:
    """The robot's design; None keeps the shipped figure (SI units, see :data:`DESIGN_PARAMETERS`)."""

    gear_ratio: float | None = None
    supply_voltage: float | None = None
    trunk_mass: float | None = None
    shank_length: float | None = None
    thigh_length: float | None = None
    trunk_length: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None and (not is_real(value) or not math.isfinite(value) or value <= 0):
                raise InvalidArgumentError(f.name, "expected a finite positive figure", value)
            if value is not None:
                object.__setattr__(self, f.name, float(value))

    def to_dict(self) -> dict:
        """The figures that are set (plain data)."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    @classmethod
    def from_dict(cls, data: dict) -> Design:
        """From plain figures; unknown names are refused by name."""
        unknown = sorted(set(data) - set(DESIGN_PARAMETERS))
        if unknown:
            raise InvalidArgumentError(
                "design", f"unknown parameter(s) {unknown}; known: {sorted(DESIGN_PARAMETERS)}", unknown[0]
            )
        return cls(**data)


@functools.lru_cache(maxsize=32)
def _shipped(actuators: str) -> Jumpbot:
    return load(actuators=actuators)


@functools.lru_cache(maxsize=256)
def design_robot(design: Design = Design(), actuators: str = "re40") -> Jumpbot:  # noqa: B008 - frozen
    """The robot of ``design`` (cached per process: a design's robot is built once).

    Raises:
        InvalidArgumentError: a motor figure with ideal actuators (gear ratio, supply voltage).
        DescriptionError: the changed description is not a valid robot.
    """
    shipped = _shipped(actuators)
    if design == Design():
        return shipped
    if actuators == "ideal" and (design.gear_ratio is not None or design.supply_voltage is not None):
        name = "gear_ratio" if design.gear_ratio is not None else "supply_voltage"
        raise InvalidArgumentError(name, "applies to geared motors only, not to ideal actuators", actuators)
    description = shipped.description
    mass = {}
    if design.trunk_mass is not None:
        mass["trunk"] = design.trunk_mass / description.inertials["trunk"].mass
    lengths = {
        link: getattr(design, name) / shipped.link_lengths[link]
        for name, link in _LENGTHS.items()
        if getattr(design, name) is not None
    }
    changes = DescriptionChanges(mass_scale=mass, length_scale=lengths, gear_ratio=design.gear_ratio)
    varied = vary_description(description, changes)
    kwargs = {} if actuators == "ideal" else {"supply_voltage": design.supply_voltage}
    return load(varied.xml, actuators=actuators, **kwargs)

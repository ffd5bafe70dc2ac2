"""Variants of a robot description: the same robot with other masses, COGs, inertias, lengths or gears.

A perturbed plant (robustness studies) and a design sweep both start from the checked description and
change figures of its URDF text; the result is read and checked again like any other file, so every model
built from a variant is a valid robot:

    mass        m ← s_m m                      (the COG and the inertia about it scaled alike: I ← s_m I)
    COG         c ← c + (dx, dz)               (link frame: x along the link, z across it), m
    inertia     I ← s_I I                      (about the COG)
    length      ℓ ← s_ℓ ℓ   the next joint (or the trunk top) moves out along the link; the COG's along-link
                            coordinate and the link's mass distribution stretch with it: c_x ← s_ℓ c_x,
                            I ← s_ℓ² I (a slender link of the same mass)
    gear ratio  N ← N'                         (every ``<transmission>``'s mechanicalReduction)

Figures are written with ``repr`` (exact round trip). Only the four links of the robot can change.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field

from ..checks import is_real
from ..errors import DescriptionError, InvalidArgumentError
from .urdf import JUMPBOT_LINKS, RobotDescription, load_description

__all__ = ["DescriptionChanges", "vary_description"]

#: The element that ends each link (the next joint, or the trunk's top frame), whose origin a length moves.
_LINK_END = {"foot": "ankle", "shank": "knee", "thigh": "hip", "trunk": "trunk_top_fixed"}


@dataclass(frozen=True)
class DescriptionChanges:
    """Changes to a description, link by link (links: foot, shank, thigh, trunk); empty: no change.

    Attributes:
        mass_scale: link → s_m > 0 (mass and inertia scaled together; the COG stays).
        com_shift: link → (dx, dz), m, in the link frame (x along the link).
        inertia_scale: link → s_I > 0 (the rotational inertia about the COG only).
        length_scale: link → s_ℓ > 0 (see the module docstring); the foot's length is its tip-to-ankle line
            and moves the heel with it.
        gear_ratio: the reduction N of every motor's gear, or None to keep the file's.
    """

    mass_scale: Mapping[str, float] = field(default_factory=dict)
    com_shift: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    inertia_scale: Mapping[str, float] = field(default_factory=dict)
    length_scale: Mapping[str, float] = field(default_factory=dict)
    gear_ratio: float | None = None

    def __post_init__(self) -> None:
        for name in ("mass_scale", "inertia_scale", "length_scale"):
            for link, value in getattr(self, name).items():
                _check_link(name, link)
                if not is_real(value) or not math.isfinite(value) or value <= 0:
                    raise InvalidArgumentError(f"{name}[{link}]", "expected a finite positive factor", value)
        for link, shift in self.com_shift.items():
            _check_link("com_shift", link)
            if len(shift) != 2 or not all(is_real(s) and math.isfinite(s) for s in shift):
                raise InvalidArgumentError(f"com_shift[{link}]", "expected (dx, dz) in m", shift)
        ratio = self.gear_ratio
        if ratio is not None and (not is_real(ratio) or not math.isfinite(ratio) or ratio <= 0):
            raise InvalidArgumentError("gear_ratio", "expected a finite positive reduction", ratio)

    @property
    def empty(self) -> bool:
        """True when nothing changes."""
        return not (
            self.mass_scale or self.com_shift or self.inertia_scale or self.length_scale
        ) and self.gear_ratio is None


def _check_link(name: str, link: str) -> None:
    if link not in JUMPBOT_LINKS:
        raise InvalidArgumentError(name, f"expected links out of {list(JUMPBOT_LINKS)}", link)


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split()]


def _text(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def vary_description(description: RobotDescription, changes: DescriptionChanges) -> RobotDescription:
    """The description with ``changes`` applied to its URDF text, read and checked again.

    Raises:
        DescriptionError: the description lacks an element to change (a link's inertial, its end joint).
    """
    if changes.empty:
        return description
    root = ET.fromstring(description.xml)
    links = {link.get("name"): link for link in root.findall("link")}
    joints = {joint.get("name"): joint for joint in root.findall("joint")}

    def inertial(link: str):
        element = links[link].find("inertial") if link in links else None
        if element is None:
            raise DescriptionError(link, "this link has no <inertial> to change")
        return element.find("origin"), element.find("mass"), element.find("inertia")

    def scale_inertia(element, factor: float) -> None:
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            element.set(key, repr(float(element.get(key, "0")) * factor))

    for link, s in changes.length_scale.items():
        end = joints.get(_LINK_END[link])
        origin = end.find("origin") if end is not None else None
        if origin is None:
            raise DescriptionError(link, f"no joint '{_LINK_END[link]}' with an <origin> ends this link")
        origin.set("xyz", _text(v * s for v in _floats(origin.get("xyz", "0 0 0"))))
        if link == "foot":  # the heel is on the foot: it moves with the foot's length
            heel = joints.get("heel_fixed")
            if heel is not None and heel.find("origin") is not None:
                h = heel.find("origin")
                h.set("xyz", _text(v * s for v in _floats(h.get("xyz", "0 0 0"))))
        com, _, tensor = inertial(link)
        c = _floats(com.get("xyz", "0 0 0"))
        com.set("xyz", _text((c[0] * s, c[1], c[2])))
        scale_inertia(tensor, s * s)
    for link, s in changes.mass_scale.items():
        _, mass, tensor = inertial(link)
        mass.set("value", repr(float(mass.get("value")) * s))
        scale_inertia(tensor, s)
    for link, s in changes.inertia_scale.items():
        scale_inertia(inertial(link)[2], s)
    for link, (dx, dz) in changes.com_shift.items():
        com = inertial(link)[0]
        c = _floats(com.get("xyz", "0 0 0"))
        com.set("xyz", _text((c[0] + dx, c[1], c[2] + dz)))
    if changes.gear_ratio is not None:
        reductions = root.findall("transmission/actuator/mechanicalReduction")
        if not reductions:
            raise DescriptionError(description.source, "no <transmission> gear ratio to change")
        for element in reductions:
            element.text = repr(float(changes.gear_ratio))
    xml = ET.tostring(root, encoding="unicode")
    return load_description(xml, plane_normal=description.plane_normal, required_links=JUMPBOT_LINKS)

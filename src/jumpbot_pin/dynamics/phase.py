"""The phases of the hybrid model: which of the foot's points the floor holds, and how.

    phase       floor contacts                          model
    air         none                                    6 DOF (q1 … q6)
    ground      the tip sticks: a hinge (the paper's)   4 DOF (q3 … q6), the tip pinned
    tip_slide   the tip slides (F_x = ∓μ F_z)           6 DOF, the tip's height held
    heel        the heel sticks: a hinge at the heel    6 DOF, the heel's (x, z) held
    heel_slide  the heel slides                         6 DOF, the heel's height held
    flat        tip and heel down, the foot fixed       6 DOF, the foot's pose held (3 actuated DOF left)
    flat_slide  the flat foot slides                    6 DOF, the foot's height and angle held

Engaged joint stops do not change the phase (:mod:`~jumpbot_pin.dynamics.foot_contact`).
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["CONTACT_PHASES", "Phase"]


class Phase(StrEnum):
    """A phase of the hybrid model (a :class:`str` enum: ``Phase.GROUND == "ground"``, the value in logs)."""

    GROUND = "ground"
    AIR = "air"
    FLAT = "flat"
    HEEL = "heel"
    TIP_SLIDE = "tip_slide"
    HEEL_SLIDE = "heel_slide"
    FLAT_SLIDE = "flat_slide"

    @property
    def on_floor(self) -> bool:
        """Whether the foot touches the floor."""
        return self is not Phase.AIR

    @property
    def foot_flat(self) -> bool:
        """Whether the whole foot is on the floor."""
        return self in (Phase.FLAT, Phase.FLAT_SLIDE)


#: Every phase in which the floor holds the foot.
CONTACT_PHASES = tuple(p for p in Phase if p.on_floor)

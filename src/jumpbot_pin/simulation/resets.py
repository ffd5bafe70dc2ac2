"""Reset maps: what happens to the state when the phase switches.

    lift-off   ground → air: y_air = (pivot, q3 … q6, 0, 0, q̇3 … q̇6); the state is continuous. Logs the
               "liftoff" event with (Fx, Fz) there and two rows (ground, air) at the same instant.
    touchdown  air → ground: the tip is put on the floor (q2 = 0) and the velocities jump through the plastic
               impact of Eq. (2), Δq̇ = H⁻¹Sᵀ(SH⁻¹Sᵀ)⁻¹Δv, Δv = −S q̇⁻ (the tip stops, S q̇⁺ = 0), with the
               impulse P = (SH⁻¹Sᵀ)⁻¹Δv (N s) and the kinetic energy lost (J). The tip is then pinned there.
               If Fz right after the impact is not positive and the released tip would move up, the robot
               leaves again at once (a "liftoff" with ``immediate``, back to the air with the new rates).
               Logs the row before the impact and the one after.

Both are called as ``reset(t, y, dy, log, at_sample=, latched=, final=)`` (see
:class:`~jumpbot_pin.simulation.guards.ResetMap`) and return a
:class:`~jumpbot_pin.simulation.guards.Transition`.
"""

from __future__ import annotations

import numpy as np

from ..dynamics.contact import TipContact
from ..dynamics.jumpbot import Jumpbot, Phase
from .events import EventKind, LiftoffDetails, TouchdownDetails
from .guards import Transition
from .phases import GroundPhase

__all__ = ["LiftOff", "PlasticImpact"]


class LiftOff:
    """Ground → air at the pivot of ``ground``; (Fx, Fz) by ``contact`` (a TipContact of its own)."""

    def __init__(self, ground: GroundPhase, contact: TipContact) -> None:
        self.ground = ground
        self.contact = contact

    def __call__(self, t, y, dy, log, *, at_sample: bool, latched: bool, final: bool) -> Transition:
        """Log the lift-off and its two rows; the air state."""
        fx, fz = self.contact.reaction(y[:4], y[4:], dy[4:])
        log.event(
            t, EventKind.LIFTOFF, LiftoffDetails(fx, fz, float(self.ground.pivot[0]), at_sample=at_sample)
        )
        q, v = self.ground.air_state(y)
        log.row(t, Phase.GROUND, q, v)
        y_air = np.concatenate((q, v))
        log.row(t, Phase.AIR, y_air[:6].copy(), y_air[6:].copy())
        return Transition(Phase.AIR, y_air, released=True)


class PlasticImpact:
    """Air → ground through Eq. (2); an immediate lift-off when the floor would pull (see the module).

    Args:
        robot: the robot (kinetic energy).
        ground: the ground phase (its right-hand side, pivot and tip release acceleration).
        contact: a TipContact of its own (impact, ground reaction).
    """

    def __init__(self, robot: Jumpbot, ground: GroundPhase, contact: TipContact) -> None:
        self.robot = robot
        self.ground = ground
        self.contact = contact

    def __call__(self, t, y, dy, log, *, at_sample: bool, latched: bool, final: bool) -> Transition:
        """The impact at (t, y (12,)); ``latched``: the touchdown guard was disarmed (a forced touchdown)."""
        forced = latched
        q = y[:6].copy()
        q[1] = 0.0  # the root is within round-off of the floor; put the tip on it
        v_before = y[6:].copy()
        log.row(t, Phase.AIR, q.copy(), v_before.copy())
        dv, impulse = self.contact.impact(q, v_before)
        v_after = v_before + dv
        v_after[:2] = 0.0  # S q̇⁺ = 0 up to round-off
        kinetic = self.robot.air.kinetic_energy
        details = TouchdownDetails(
            x=float(q[0]),
            tip_velocity=(float(v_before[0]), float(v_before[1])),
            impulse=(float(impulse[0]), float(impulse[1])),
            energy_loss=float(kinetic(q, v_before) - kinetic(q, v_after)),
            forced=forced,
        )
        log.event(t, EventKind.TOUCHDOWN, details)
        self.ground.pin_at(q[:2])
        y_ground = np.concatenate((q[2:], v_after[2:]))
        if not (final or forced):
            fx, fz = self.contact.reaction(
                y_ground[:4], y_ground[4:], self.ground.stepper.rhs(t, y_ground)[4:]
            )
            if fz <= 0.0 and self.ground.tip_lift(y_ground) > 0.0:
                log.event(t, EventKind.LIFTOFF, LiftoffDetails(fx, fz, float(q[0]), immediate=True))
                y_air = np.concatenate((q, v_after))
                log.row(t, Phase.AIR, y_air[:6].copy(), y_air[6:].copy())
                return Transition(Phase.AIR, y_air, released=True)
        log.row(t, Phase.GROUND, *self.ground.air_state(y_ground))
        return Transition(Phase.GROUND, y_ground, forced=forced)

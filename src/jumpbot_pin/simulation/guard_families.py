"""The robot's guards, in families that share one computation per state.

    family        phase(s)     values (> 0: nothing happening)                         events
    PointHeights  both         z of named points (heel, ankle, knee, hip, trunk top), m  heel_contact, fall
    JointLimits   both         q − lower, upper − q of the six coordinates (URDF)        joint_limit
    TipForces     ground       Fz, max(μ Fz − |Fx|, F_min − Fz), N (RNEA, one per state) liftoff, slip
    TipHeight     air          z of the foot tip, q2, m                                 touchdown

The slip margin is negative only when the foot slips while carrying at least F_min: near lift-off Fz falls
to zero and any tangential force makes |Fx| > μ Fz for an instant that carries no load.

Lift-off is refined so that the tip-only contact never chatters where it has no consistent solution: if at
the start of a ground phase (or right after a sample) Fz ≤ 0 but the released tip would move into the
floor (its vertical acceleration by the air model's ABA is ≤ 0), the foot is *held*: lift-off is latched
until either Fz > 0 again (an ordinary ground phase) or the released tip would move up (lift-off, at the
end of that step). The touchdown guard starts disarmed after a lift-off (the tip is on the floor); it is
armed once the tip is above the floor, and while disarmed fires only if the tip goes below it ("forced").
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..dynamics.contact import TipContact
from ..dynamics.jumpbot import AIR_JOINTS, Jumpbot
from .events import ContactDetails, EventKind, JointLimitDetails, SlipDetails
from .guards import Entry, Guard, GuardFamily, ResetMap
from .phases import GroundPhase

__all__ = ["FALL_POINTS", "HEEL", "JointLimits", "PointHeights", "TipForces", "TipHeight"]

#: The point whose contact with the floor is an ordinary "heel_contact".
HEEL = "heel"
#: Points whose contact with the floor is a "fall".
FALL_POINTS = ("ankle_point", "knee_point", "hip_point", "trunk_top")


class PointHeights(GuardFamily):
    """Heights z (m) of named frames of the air model, from one ``framesForwardKinematics``.

    Args:
        robot: the robot.
        points: (frame name, event kind) pairs; default the heel (heel_contact) and the fall points.
    """

    def __init__(self, robot: Jumpbot, points: Sequence[tuple[str, EventKind]] | None = None) -> None:
        if points is None:
            points = [(HEEL, EventKind.HEEL_CONTACT)] + [(name, EventKind.FALL) for name in FALL_POINTS]
        self.guards = tuple(Guard(name, kind) for name, kind in points)
        self.model = robot.air.model
        self.data = self.model.createData()
        self.frames = [self.model.getFrameId(name) for name, _ in points]

    def evaluate(self, q, y, dy, out, offset):
        """Heights z of the points at the air configuration q (6,), m."""
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf
        for i, fid in enumerate(self.frames):
            out[offset + i] = oMf[fid].translation[2]

    def details(self, j, phase, q, y, dy, at_sample):
        """The point, its x (m) and the phase."""
        pin.framesForwardKinematics(self.model, self.data, q)
        x = float(self.data.oMf[self.frames[j]].translation[0])
        return ContactDetails(self.guards[j].name, x, phase, at_sample=at_sample)


class JointLimits(GuardFamily):
    """Margins to the URDF limits of q1 … q6: (q − lower (6,), upper − q (6,)), m or rad."""

    def __init__(self, robot: Jumpbot) -> None:
        self.lower = np.array(robot.air.limits.lower)
        self.upper = np.array(robot.air.limits.upper)
        self.guards = tuple(
            Guard(f"{joint}.{bound}", EventKind.JOINT_LIMIT)
            for bound in ("lower", "upper")
            for joint in AIR_JOINTS
        )

    def evaluate(self, q, y, dy, out, offset):
        """Margins q − lower, then upper − q."""
        out[offset : offset + 6] = q - self.lower
        out[offset + 6 : offset + 12] = self.upper - q

    def details(self, j, phase, q, y, dy, at_sample):
        """The coordinate, the bound, its value and q there."""
        k = j % 6
        bound = "lower" if j < 6 else "upper"
        limit = self.lower[k] if j < 6 else self.upper[k]
        return JointLimitDetails(AIR_JOINTS[k], bound, float(limit), float(q[k]), at_sample=at_sample)


class TipForces(GuardFamily):
    """Ground phase: (Fz, slip margin) from the ground reaction (RNEA on the padded state, N).

    Args:
        contact: a :class:`~jumpbot_pin.dynamics.contact.TipContact` of its own.
        ground: the ground phase (pivot, tip release acceleration).
        friction_coefficient: μ. slip_min_load: F_min, N.
        liftoff: the reset map of lift-off.
    """

    needs_derivative = True
    torque_dependent = True
    watches = True

    def __init__(
        self,
        contact: TipContact,
        ground: GroundPhase,
        friction_coefficient: float,
        slip_min_load: float,
        liftoff: ResetMap,
    ) -> None:
        self.contact = contact
        self.ground = ground
        self.mu = friction_coefficient
        self.min_load = slip_min_load
        self.guards = (Guard("liftoff", EventKind.LIFTOFF, reset=liftoff), Guard("slip", EventKind.SLIP))
        self.hold = False  # the foot is held on the floor although Fz ≤ 0
        self.releasing = False  # this step's lift-off onset releases a held foot

    def forces(self, y: np.ndarray, dy: np.ndarray) -> tuple[float, float]:
        """(Fx, Fz) of the ground state y (8,) moving with ẏ = dy, N."""
        return self.contact.reaction(y[:4], y[4:], dy[4:])

    def slip_margin(self, fx: float, fz: float) -> float:
        """max(μ Fz − |Fx|, F_min − Fz), N."""
        return max(self.mu * fz - abs(fx), self.min_load - fz)

    def evaluate(self, q, y, dy, out, offset):
        """Fz and the slip margin."""
        fx, fz = self.contact.reaction(y[:4], y[4:], dy[4:])
        out[offset] = fz
        out[offset + 1] = max(self.mu * fz - abs(fx), self.min_load - fz)  # (slip_margin, inline)

    def details(self, j, phase, q, y, dy, at_sample):
        """Slip: (Fx, Fz), |Fx|/Fz and μ (lift-off is a reset and logs its own)."""
        fx, fz = self.forces(y, dy)
        ratio = abs(fx) / fz if fz > 0.0 else math.inf
        return SlipDetails(fx, fz, ratio, self.mu, at_sample=at_sample)

    def enter(self, entry: Entry, offset: int) -> list[int]:
        """Fire lift-off and slip at once if already ≤ 0, unless the foot has to be held (see the module)."""
        lift, slip = offset, offset + 1
        bad_lift, bad_slip = bool(entry.bad[lift]), bool(entry.bad[slip])
        hold = entry.forced or (bad_lift and self.ground.tip_lift(entry.y) <= 0.0)
        self.hold, self.releasing = hold, False
        if hold:
            entry.latch[lift] = True
            bad_lift = False
            if entry.stale[slip]:  # slipping when the foot left: do not report the same slip again
                entry.latch[slip] = True
                bad_slip = False
        return [i for i, bad in ((lift, bad_lift), (slip, bad_slip)) if bad]

    def watch(self, y, values, bad, latch, offset, onsets):
        """A held foot: an ordinary ground phase again once Fz > 0; released once the tip would move up."""
        self.releasing = False
        if not self.hold:
            return
        if not bad[offset]:
            self.hold = False
            latch[offset] = False
        elif self.ground.tip_lift(y) > 0.0:
            self.releasing = True
            latch[offset] = False
            onsets.append(offset)

    def after_sample(self, q, y, dy, latch, offset):
        """Lift-off or slip caused by the new torque (or a hold, when the released tip would go down)."""
        if self.hold:
            return []
        fx, fz = self.forces(y, dy)
        onsets = []
        if fz <= 0.0 and not latch[offset]:
            if self.ground.tip_lift(y) > 0.0:
                onsets.append(offset)
            else:  # released, the tip would go into the floor: hold it there
                self.hold = True
                latch[offset] = True
        if self.slip_margin(fx, fz) <= 0.0 and not latch[offset + 1]:
            onsets.append(offset + 1)
        return onsets

    def ends_step(self, j):
        """A held foot is released at the end of the step where the tip would first move up."""
        return j == 0 and self.releasing


class TipHeight(GuardFamily):
    """Air phase: the foot tip's height q2 (m); its event is the touchdown (reset: the plastic impact)."""

    watches = True

    def __init__(self, impact: ResetMap) -> None:
        self.guards = (Guard("touchdown", EventKind.TOUCHDOWN, reset=impact),)

    def evaluate(self, q, y, dy, out, offset):
        """q2 of the air state."""
        out[offset] = y[1]

    def enter(self, entry, offset):
        """Disarmed (latched) when the air phase starts with the tip just released from the floor."""
        entry.latch[offset] = entry.released
        return []

    def watch(self, y, values, bad, latch, offset, onsets):
        """While disarmed, a tip below the floor is a (forced) touchdown."""
        if latch[offset] and values[offset] < 0.0:
            onsets.append(offset)

"""The robot's log-only guards, in families that share one computation per state.

    family        phase(s)     values (> 0: nothing happening)                         events
    PointHeights  every phase  z of named points (ankle, knee, hip, trunk top), m       fall
    JointLimits   every phase  q − lower, upper − q of the coordinates without stops     joint_limit

The contacts of the foot and the joints' hard stops have guards with resets: :mod:`.contact_phase`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..dynamics.jumpbot import AIR_JOINTS, Jumpbot
from .events import ContactDetails, EventKind, JointLimitDetails
from .guards import Guard, GuardFamily

__all__ = ["FALL_POINTS", "JointLimits", "PointHeights"]

#: Points whose contact with the floor is a "fall".
FALL_POINTS = ("ankle_point", "knee_point", "hip_point", "trunk_top")


class PointHeights(GuardFamily):
    """Heights z (m) of named frames of the air model, from one ``framesForwardKinematics``.

    Args:
        robot: the robot.
        points: (frame name, event kind) pairs; default the fall points (fall).
    """

    def __init__(self, robot: Jumpbot, points: Sequence[tuple[str, EventKind]] | None = None) -> None:
        if points is None:
            points = [(name, EventKind.FALL) for name in FALL_POINTS]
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
    """Margins to the URDF limits of some of q1 … q6: (q − lower, upper − q) of ``coordinates``, m or rad.

    Args:
        robot: the robot.
        coordinates: indices of q watched (default all six).
    """

    def __init__(self, robot: Jumpbot, coordinates: Sequence[int] | None = None) -> None:
        self.index = np.array(range(6) if coordinates is None else coordinates, dtype=int)
        self.lower = np.array(robot.air.limits.lower)[self.index]
        self.upper = np.array(robot.air.limits.upper)[self.index]
        self.n = len(self.index)
        self.guards = tuple(
            Guard(f"{AIR_JOINTS[k]}.{bound}", EventKind.JOINT_LIMIT)
            for bound in ("lower", "upper")
            for k in self.index
        )

    def evaluate(self, q, y, dy, out, offset):
        """Margins q − lower, then upper − q."""
        n, qi = self.n, q[self.index]
        out[offset : offset + n] = qi - self.lower
        out[offset + n : offset + 2 * n] = self.upper - qi

    def details(self, j, phase, q, y, dy, at_sample):
        """The coordinate, the bound, its value and q there."""
        i = j % self.n
        k = int(self.index[i])
        bound = "lower" if j < self.n else "upper"
        limit = self.lower[i] if j < self.n else self.upper[i]
        return JointLimitDetails(AIR_JOINTS[k], bound, float(limit), float(q[k]), at_sample=at_sample)

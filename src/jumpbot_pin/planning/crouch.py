"""The crouch a vertical jump starts from: COG above the foot tip at a given height, at rest."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from ..dynamics.jumpbot import Jumpbot
from ..errors import JumpPlanningError
from .target import JumpTarget

__all__ = ["crouch_pose"]


def crouch_pose(robot: Jumpbot, target: JumpTarget) -> np.ndarray:
    """Ground pose (4,) of the crouch: COG above the tip at ``crouch_height``, given foot and trunk angles.

    Raises:
        JumpPlanningError: no such pose within the joint limits.
    """
    ground = robot.ground
    q3, trunk = target.crouch_foot_angle, target.crouch_trunk_angle
    lower, upper = ground.limits.lower, ground.limits.upper

    def pose(x):
        return np.array([q3, x[0], x[1], trunk - q3 - x[0] - x[1]])

    def residual(x):
        com = ground.com(pose(x))
        return [com[0], com[1] - target.crouch_height]

    guess = np.clip([-1.0, 1.5], lower[1:3], upper[1:3])
    sol = least_squares(residual, guess, bounds=(lower[1:3], upper[1:3]), xtol=1e-14, ftol=1e-14)
    q = pose(sol.x)
    if np.max(np.abs(sol.fun)) > 1e-7:
        raise JumpPlanningError(
            "pose", f"no crouch with the COG {target.crouch_height:.3f} m above the tip for these angles"
        )
    if not (np.all(q >= lower) and np.all(q <= upper)):
        raise JumpPlanningError(
            "joint_limit", f"the crouch {np.round(q, 3).tolist()} leaves the joint limits"
        )
    return q

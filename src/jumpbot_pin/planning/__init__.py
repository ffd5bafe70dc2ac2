"""Desired motions: the jump target, polynomials, the crouch, the push-off plan and its feasibility."""

from ..dynamics.jumpbot import GRAVITY
from ..errors import JumpPlanningError
from .crouch import crouch_pose
from .feasibility import largest_feasible_height, plan_push_off
from .polynomials import HermiteTable, Quintic
from .push_off import PushOffPlan, desired_push_off
from .target import JumpTarget

__all__ = [
    "GRAVITY",
    "HermiteTable",
    "JumpPlanningError",
    "JumpTarget",
    "PushOffPlan",
    "Quintic",
    "crouch_pose",
    "desired_push_off",
    "largest_feasible_height",
    "plan_push_off",
]

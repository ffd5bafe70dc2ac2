"""Is a jump within the motors' reach? The checked plan, and the largest feasible height by bisection."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..dynamics.jumpbot import Jumpbot
from ..errors import InfeasibleJumpError, JumpPlanningError
from .push_off import PushOffPlan, desired_push_off
from .target import JumpTarget

__all__ = ["plan_push_off", "largest_feasible_height"]


def plan_push_off(robot: Jumpbot, target: JumpTarget, *, check_torque: bool = True) -> PushOffPlan:
    """Integrate the desired push-off of ``target`` and check it (torque, joint limits and speeds, heel).

    Raises:
        InfeasibleJumpError: the motion needs more than ``target.torque_limit − torque_margin`` (the
            robot's motor limit when unset), or a joint speed or angle the robot does not have, with the
            largest feasible height found by bisection.
        JumpPlanningError: the motion breaks another constraint (the heel, the COG profile, the crouch).
    """
    target = target.for_robot(robot)
    try:
        plan = desired_push_off(robot, target)
    except JumpPlanningError as exc:
        if exc.constraint not in ("speed", "joint_limit") or not check_torque:
            raise
        best = largest_feasible_height(robot, target)
        if best is None or best >= target.height:
            raise
        raise InfeasibleJumpError(
            target.height,
            best,
            math.nan,
            target.torque_limit,
            target.torque_margin,
            reason=f"is out of reach: {exc}",
        ) from None
    if check_torque and np.max(plan.peak_torque) > target.usable_torque:
        best = largest_feasible_height(robot, target)
        raise InfeasibleJumpError(
            target.height, best, float(np.max(plan.peak_torque)), target.torque_limit, target.torque_margin
        )
    return plan


def largest_feasible_height(robot: Jumpbot, target: JumpTarget, *, tolerance: float = 1e-3) -> float | None:
    """Largest jump height (m) whose push-off stays within the torque and other limits, by bisection.

    Searched between 1 mm and ``target.height`` with the other settings of ``target``; None if even 1 mm
    is infeasible.
    """
    target = target.for_robot(robot)

    def feasible(height: float) -> bool:
        try:
            plan = desired_push_off(robot, replace(target, height=height))
        except JumpPlanningError:
            return False
        return bool(np.max(plan.peak_torque) <= target.usable_torque)

    low, high = 1e-3, float(target.height)
    if not feasible(low):
        return None
    if feasible(high):
        return high
    while high - low > tolerance:
        mid = 0.5 * (low + high)
        if feasible(mid):
            low = mid
        else:
            high = mid
    return low

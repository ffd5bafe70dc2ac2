"""Is a jump within the motors' reach? The checked plan, and the largest feasible height by bisection.

A push-off is feasible when at every row of the plan each joint's torque τ lies inside its motor's envelope
at that row's joint speed ω, with ``target.torque_margin`` kept free for feedback on both sides,

    τ_min(ω) + margin ≤ τ ≤ τ_max(ω) − margin      (also capped at ± ``target.torque_limit`` when set),

(for ideal actuators the envelope is ± the effort limit: |τ| ≤ 20 − margin), and, for motors with a thermal
model, the push-off's copper loss keeps the winding, starting at ambient temperature, below its maximum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot
from ..errors import InfeasibleJumpError, JumpPlanningError
from ..motors import ThermalModel
from .push_off import PushOffPlan, desired_push_off
from .target import JumpTarget

__all__ = ["plan_push_off", "largest_feasible_height", "TorqueShortfall", "worst_torque_point"]


@dataclass(frozen=True)
class TorqueShortfall:
    """The row and joint of a plan closest to (or furthest beyond) its motor's envelope.

    Attributes:
        joint: the joint's name. time: s along the push-off. torque: τ the plan needs, N m. speed: ω, rad/s.
        available: the envelope's bound on that side at ω (capped by ``torque_limit``), N m.
        slack: how far τ stays inside the bound less the margin, N m (< 0: infeasible).
    """

    joint: str
    time: float
    torque: float
    speed: float
    available: float
    slack: float


def worst_torque_point(robot: Jumpbot, target: JumpTarget, plan: PushOffPlan) -> TorqueShortfall:
    """The :class:`TorqueShortfall` of a plan: the smallest slack to the envelope over rows and joints."""
    cap = math.inf if target.torque_limit is None else target.torque_limit
    margin = target.torque_margin
    worst = None
    for k in range(len(plan.t)):
        omega = plan.v[k, 1:]
        lo, hi = robot.actuators.torque_limits(omega)
        for j, tau in enumerate(plan.tau[k].tolist()):
            upper, lower = min(hi[j], cap), max(lo[j], -cap)
            slack_up, slack_down = float(upper - margin - tau), float(tau - (lower + margin))
            slack, bound = (slack_up, upper) if slack_up <= slack_down else (slack_down, lower)
            if worst is None or slack < worst.slack:
                worst = TorqueShortfall(
                    ACTUATED_JOINTS[j], float(plan.t[k]), tau, float(omega[j]), float(bound), slack
                )
    return worst


def _thermal_excess(robot: Jumpbot, plan: PushOffPlan) -> str | None:
    """Why the push-off overheats a winding (from ambient), or None; ideal actuators have no heat."""
    actuators = robot.actuators
    signals = actuators.signals(plan.tau, plan.v[:, 1:])
    if signals is None:
        return None
    for j, parameters in enumerate(actuators.parameters):
        rise = ThermalModel(parameters.motor).rise(plan.t, signals.copper_loss[:, j])[:, 0]
        peak = parameters.ambient_temperature + float(np.max(rise))
        if peak > parameters.motor.max_winding_temperature:
            return (
                f"heats the {ACTUATED_JOINTS[j]} winding to {peak:.0f} °C, above "
                f"{parameters.motor.max_winding_temperature:.0f} °C"
            )
    return None


def _verdict(robot: Jumpbot, target: JumpTarget, plan: PushOffPlan) -> tuple[TorqueShortfall, str | None]:
    """(the worst torque point, why the plan is infeasible or None)."""
    worst = worst_torque_point(robot, target, plan)
    if worst.slack < 0.0:
        if robot.actuators.kind == "ideal":
            return worst, ""  # the classic message of InfeasibleJumpError: peak torque against the limit
        return worst, (
            f"needs {worst.torque:.1f} N m at the {worst.joint} turning at {worst.speed:.1f} rad/s "
            f"(t = {worst.time:.3f} s), where the motor gives {worst.available:.1f} N m "
            f"less {target.torque_margin:.1f} N m kept for feedback"
        )
    return worst, _thermal_excess(robot, plan)


def plan_push_off(robot: Jumpbot, target: JumpTarget, *, check_torque: bool = True) -> PushOffPlan:
    """Integrate the desired push-off of ``target`` and check it (torque, joint limits and speeds, heel).

    Raises:
        InfeasibleJumpError: the motion leaves its motors' envelope less ``target.torque_margin`` (see the
            module's text), overheats a winding, or needs a joint speed or angle the robot does not have,
            with the largest feasible height found by bisection.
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
    if check_torque:
        worst, reason = _verdict(robot, target, plan)
        if reason is not None:
            best = largest_feasible_height(robot, target)
            raise InfeasibleJumpError(
                target.height,
                best,
                float(np.max(plan.peak_torque)) if reason == "" else worst.torque,
                target.torque_limit if reason == "" else worst.available,
                target.torque_margin,
                reason=reason or None,
            )
    return plan


def largest_feasible_height(robot: Jumpbot, target: JumpTarget, *, tolerance: float = 1e-3) -> float | None:
    """Largest jump height (m) whose push-off stays within the torque and other limits, by bisection.

    Searched between 1 mm and ``target.height`` with the other settings of ``target``, to ``tolerance``
    (m), and rounded down to a whole multiple of it; None if even 1 mm is infeasible.
    """
    target = target.for_robot(robot)

    def feasible(height: float) -> bool:
        try:
            plan = desired_push_off(robot, replace(target, height=height))
        except JumpPlanningError:
            return False
        return _verdict(robot, target, plan)[1] is None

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
    rounded = round(math.floor(low / tolerance) * tolerance, 12)  # a height that prints as itself
    return rounded if rounded >= 1e-3 and feasible(rounded) else low

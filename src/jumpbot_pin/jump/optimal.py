"""An optimal jump: solve the plan, track it in the hybrid simulator, and measure both and their gap.

:func:`run_optimal_jump` is what ``jumpbot optimize`` runs. What is reported as the jump is the simulated
run (the paper's computed-torque controller following the plan, the actuators' envelope enforced by the
plant); the plan's figures and the gap are reported beside it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..control.computed_torque import TrackingGains
from ..control.plan_tracking import PlanTracker
from ..dynamics.jumpbot import ACTUATED_JOINTS, Jumpbot, Phase
from ..optimization.optimizer import optimize_jump
from ..optimization.plan import OptimalPlan
from ..optimization.problem import JumpProblem
from ..simulation.result import SimulationResult
from ..simulation.simulator import simulate
from .metrics import contact_figures, flight_figures, named_points

__all__ = [
    "OptimalJumpMetrics",
    "OptimalJumpOutcome",
    "run_optimal_jump",
    "simulate_plan",
    "measure_plan_run",
]

#: s simulated after the plan's end (the robot must then be standing at rest)
SETTLE_TIME = 0.8


@dataclass(frozen=True)
class OptimalJumpMetrics:
    """Figures of a tracked optimal jump (SI units; ``to_json()`` is the run's ``summary.json``).

    Attributes:
        objective, actuators: of the plan. plan: the plan's figures (apex, distance, durations, peak torque,
            the solve's report). simulated: the run's (jump height = COG apex above its lift-off height,
            tip displacement at touchdown, lift-off/touchdown times, landed and its checks, final phase, peak
            torque, envelope excess, smallest normal force and largest |Fx|/Fz while loaded, lowest point).
        gap: simulated − planned of the apex above lift-off (``apex_m``; each above its own lift-off COG
            height), of the COG's highest point (``apex_com_height_m``), the distance, the lift-off and
            touchdown times; the joints' rms and largest error against the plan before touchdown.
        landed: the run landed (touched down on the foot, no fall, above the floor, in range, standing).
    """

    objective: str
    actuators: str
    plan: dict
    simulated: dict
    gap: dict
    landed: bool

    def to_json(self) -> dict:
        """Plain JSON-ready dict."""
        return {k: getattr(self, k) for k in ("objective", "actuators", "landed", "plan", "simulated", "gap")}


@dataclass(frozen=True)
class OptimalJumpOutcome:
    """An optimal jump: the plan, the simulated run, its figures."""

    plan: OptimalPlan
    result: SimulationResult
    metrics: OptimalJumpMetrics

    @property
    def summary(self) -> dict:
        """The figures as ``summary.json``."""
        return self.metrics.to_json()


def simulate_plan(
    robot: Jumpbot,
    plan: OptimalPlan,
    *,
    gains: TrackingGains | None = None,
    friction_coefficient: float = 0.8,
    control_rate: float | None = 1000.0,
    settle_time: float = SETTLE_TIME,
    progress=None,
    max_wall_time: float | None = None,
) -> SimulationResult:
    """Track ``plan`` with :class:`~jumpbot_pin.control.plan_tracking.PlanTracker` in the hybrid simulator."""
    controller = PlanTracker(robot, plan, gains=gains)
    q0, v0 = controller.initial_state
    return simulate(
        robot,
        controller,
        q0,
        v0,
        plan.duration + settle_time,
        phase=Phase.GROUND,
        control_rate=control_rate,
        friction_coefficient=friction_coefficient,
        progress=progress,
        max_wall_time=max_wall_time,
    )


def run_optimal_jump(
    robot: Jumpbot,
    problem: JumpProblem | None = None,
    *,
    plan: OptimalPlan | None = None,
    gains: TrackingGains | None = None,
    friction_coefficient: float = 0.8,
    control_rate: float | None = 1000.0,
    solve_progress=None,
    progress=None,
    max_wall_time: float | None = None,
) -> OptimalJumpOutcome:
    """Optimise (unless ``plan`` is given), track the plan in the simulator, and measure.

    Raises:
        OptimizationError: no plan meets the constraints. SimulationError: the simulation failed.
    """
    if plan is None:
        plan = optimize_jump(robot, problem, progress=solve_progress)
    start = time.perf_counter()
    result = simulate_plan(
        robot,
        plan,
        gains=gains,
        friction_coefficient=friction_coefficient,
        control_rate=control_rate,
        progress=progress,
        max_wall_time=max_wall_time,
    )
    wall = time.perf_counter() - start
    metrics = measure_plan_run(robot, plan, result, wall_time=wall)
    return OptimalJumpOutcome(plan=plan, result=result, metrics=metrics)


def measure_plan_run(
    robot: Jumpbot, plan: OptimalPlan, result: SimulationResult, wall_time: float = float("nan")
) -> OptimalJumpMetrics:
    """The :class:`OptimalJumpMetrics` of a simulated run of ``plan``."""
    flight = flight_figures(result, robot.gravity)
    contact = contact_figures(robot, result, flight["liftoff_time_s"])
    points = named_points(robot, result.q)
    touchdown = flight["touchdown_time_s"]
    distance = None
    if touchdown is not None:
        k = int(np.searchsorted(result.t, touchdown))
        distance = float(points["foot_tip"][min(k, len(result.t) - 1), 0] - points["foot_tip"][0, 0])
    lo, hi = zip(*(robot.actuators.torque_limits(w) for w in result.v[:, 3:]), strict=True)
    excess = np.maximum(result.tau - np.array(hi), np.array(lo) - result.tau)
    loaded = (result.phase != Phase.AIR) & (result.grf[:, 1] > 0.05 * robot.mass * robot.gravity)
    ratio = np.abs(result.grf[loaded, 0]) / result.grf[loaded, 1] if np.any(loaded) else np.zeros(1)
    normal = np.r_[result.grf[result.phase != Phase.AIR, 1], result.heel_force[result.phase != Phase.AIR, 1]]
    lowest = min(float(np.min(p[:, 1])) for p in points.values())
    simulated = {
        "jump_height_m": flight["jump_height_m"],
        "apex_com_height_m": flight["apex_com_height_m"],
        "distance_m": distance,
        "liftoff_time_s": flight["liftoff_time_s"],
        "touchdown_time_s": touchdown,
        "landed": contact["landed"],
        "landing_checks": contact["landing_checks"],
        "final_phase": contact["final_phase"],
        "events": [{"kind": str(e.kind), "time_s": float(e.time)} for e in result.events][:200],
        "peak_torque_Nm": dict(
            zip(ACTUATED_JOINTS, map(float, np.max(np.abs(result.tau), axis=0)), strict=True)
        ),
        "envelope_excess_Nm": float(np.max(excess)),
        "min_normal_force_N": float(np.min(normal, initial=0.0)),
        "max_friction_ratio": float(np.max(ratio)),
        "lowest_point_m": lowest,
        "wall_time_s": wall_time,
    }
    k = int(np.flatnonzero(plan.phase == "flight")[0])
    planned_apex = float(robot.air.com(plan.q[k])[1]) + plan.apex
    planned = {
        "apex_m": plan.apex,
        "apex_com_height_m": planned_apex,
        "distance_m": plan.distance,
        "durations_s": dict(zip(("push_off", "flight", "landing"), map(float, plan.durations), strict=True)),
        "peak_torque_Nm": dict(zip(ACTUATED_JOINTS, map(float, plan.peak_torque()), strict=True)),
        "solve": plan.report.to_json(),
    }
    gap = {
        "apex_m": None if flight["jump_height_m"] is None else flight["jump_height_m"] - plan.apex,
        "apex_com_height_m": (
            None if flight["apex_com_height_m"] is None else flight["apex_com_height_m"] - planned_apex
        ),
        "distance_m": None if distance is None else distance - plan.distance,
        "liftoff_time_s": None
        if flight["liftoff_time_s"] is None
        else flight["liftoff_time_s"] - plan.liftoff_time,
        "touchdown_time_s": None if touchdown is None else touchdown - plan.touchdown_time,
        **_joint_error(plan, result, touchdown),
    }
    return OptimalJumpMetrics(
        objective=plan.objective,
        actuators=plan.actuators,
        plan=planned,
        simulated=simulated,
        gap=gap,
        landed=bool(contact["landed"]),
    )


def _joint_error(plan: OptimalPlan, result: SimulationResult, touchdown: float | None) -> dict:
    """Rms and largest joint error (rad) against the plan's reference from the start to the touchdown."""
    end = plan.touchdown_time if touchdown is None else min(touchdown, plan.touchdown_time)
    rows = result.t < end
    if not np.any(rows):
        return {"joint_error_rms_rad": None, "joint_error_max_rad": None}
    reference = plan.airborne_reference()
    desired = np.array([reference(t)[1:4] for t in result.t[rows]])
    error = desired - result.q[rows, 3:]
    return {
        "joint_error_rms_rad": float(np.sqrt(np.mean(error**2))),
        "joint_error_max_rad": float(np.max(np.abs(error))),
    }

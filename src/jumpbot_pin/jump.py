"""A whole vertical jump: plan the push-off, simulate push-off, flight and landing, and measure the result.

:func:`run_jump` is what ``jumpbot jump`` runs; :func:`summarize` turns a simulation log into the figures
of ``summary.json`` (all SI units).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .controller import JumpController, LandingSettings, TrackingGains
from .robot import ACTUATED_JOINTS, Jumpbot
from .simulation import SimulationResult, simulate
from .simulation.result import to_json_compatible
from .trajectory import JumpTarget, PushOffPlan, plan_push_off

__all__ = ["JumpOutcome", "run_jump", "summarize", "REST_SPEED"]

#: A run "ends at rest" when every joint turns slower than this (rad/s) and the COG moves slower than
#: REST_SPEED[1] m/s over the last REST_WINDOW seconds.
REST_SPEED = (0.05, 0.01)
REST_WINDOW = 0.1
#: Friction ratios are taken where the foot carries at least this share of the robot's weight.
FRICTION_LOAD_SHARE = 0.05


@dataclass(frozen=True)
class JumpOutcome:
    """A simulated jump.

    Attributes:
        plan: the desired push-off. result: the simulation log. summary: figures (see :func:`summarize`).
    """

    plan: PushOffPlan
    result: SimulationResult
    summary: dict


def run_jump(
    robot: Jumpbot,
    target: JumpTarget | None = None,
    *,
    t_final: float = 2.0,
    control_rate: float | None = 1000.0,
    gains: TrackingGains | None = None,
    landing: LandingSettings | None = None,
    friction_coefficient: float = 0.8,
    progress=None,
) -> JumpOutcome:
    """Plan and simulate a vertical jump from the crouch at rest, and summarise it.

    Raises:
        InfeasibleJumpError: the push-off needs more torque than the motors give (checked before simulating).
        JumpPlanningError: the push-off breaks another constraint.
    """
    target = target or JumpTarget()
    plan = plan_push_off(robot, target)
    controller = JumpController(robot, plan, gains=gains, landing=landing)
    q0, v0 = controller.initial_state
    start = time.perf_counter()
    result = simulate(
        robot,
        controller,
        q0,
        v0,
        t_final,
        phase="ground",
        control_rate=control_rate,
        friction_coefficient=friction_coefficient,
        progress=progress,
    )
    wall = time.perf_counter() - start
    summary = summarize(robot, plan, result, wall_time=wall, friction_coefficient=friction_coefficient)
    return JumpOutcome(plan=plan, result=result, summary=summary)


def summarize(
    robot: Jumpbot,
    plan: PushOffPlan,
    result: SimulationResult,
    *,
    wall_time: float = float("nan"),
    friction_coefficient: float = 0.8,
) -> dict:
    """Figures of a simulated jump, SI units (the keys of ``summary.json``).

    jump_height_m is the apex COG height minus the COG height at lift-off, the apex taken from the flight
    samples as max(z + max(ż, 0)² / 2g) (exact on a ballistic flight between samples).
    """
    g = plan.gravity
    t = result.t
    liftoff = result.first_event("liftoff")
    touchdown = next((e for e in result.events_of("touchdown") if liftoff and e.time > liftoff.time), None)
    in_air = result.phase == "air"
    liftoff_time = liftoff.time if liftoff else None
    touchdown_time = touchdown.time if touchdown else None
    jump_height = takeoff_velocity = liftoff_height = apex_height = None
    if liftoff is not None:
        k = int(np.searchsorted(t, liftoff.time, side="left"))
        k = min(max(k, 0), len(t) - 1)
        air_rows = np.flatnonzero(in_air)
        first_air = air_rows[air_rows >= k][0] if np.any(air_rows >= k) else k
        liftoff_height = float(result.com[first_air, 1])
        takeoff_velocity = float(result.com_velocity[first_air, 1])
        end = np.searchsorted(t, touchdown_time, side="left") if touchdown_time is not None else len(t)
        rows = air_rows[(air_rows >= first_air) & (air_rows <= end)]
        if rows.size:
            vz = np.maximum(result.com_velocity[rows, 1], 0.0)
            apex_height = float(np.max(result.com[rows, 1] + vz * vz / (2 * g)))
            jump_height = apex_height - liftoff_height
    ground_rows = ~in_air
    load = result.grf[:, 1]
    loaded = ground_rows & (load > FRICTION_LOAD_SHARE * robot.mass * g)
    friction_ratio = float(np.max(np.abs(result.grf[loaded, 0]) / load[loaded])) if np.any(loaded) else 0.0
    fell = bool(result.events_of("fall"))
    landed = False
    if touchdown is not None and not fell and str(result.phase[-1]) == "ground":
        recent = t >= t[-1] - REST_WINDOW
        joint_speed = float(np.max(np.abs(result.v[recent, 2:])))
        com_speed = float(np.max(np.linalg.norm(result.com_velocity[recent], axis=1)))
        landed = joint_speed < REST_SPEED[0] and com_speed < REST_SPEED[1]
    push = (t <= plan.duration) & ground_rows & (t < (liftoff_time if liftoff_time is not None else math.inf))
    errors = (
        np.array([plan.sample(tk)[0][1:] for tk in t[push]]) - result.q[push, 3:] if np.any(push) else None
    )
    return {
        "target_height_m": plan.target.height,
        "push_off_duration_s": plan.duration,
        "planned_takeoff_velocity_mps": plan.takeoff_velocity,
        "planned_peak_torque_Nm": dict(zip(ACTUATED_JOINTS, map(float, plan.peak_torque), strict=True)),
        "jump_height_m": jump_height,
        "apex_com_height_m": apex_height,
        "liftoff_com_height_m": liftoff_height,
        "liftoff_time_s": liftoff_time,
        "touchdown_time_s": touchdown_time,
        "flight_time_s": (touchdown_time - liftoff_time) if touchdown_time is not None else None,
        "takeoff_velocity_mps": takeoff_velocity,
        "peak_torque_Nm": dict(
            zip(ACTUATED_JOINTS, map(float, np.max(np.abs(result.tau), axis=0)), strict=True)
        ),
        "torque_limit_Nm": float(robot.torque_limit.max()),
        "torque_limit_hits": int(np.sum(result.torque_clips)),
        "push_off_tracking_error_rad": {
            "rms": float(np.sqrt(np.mean(errors**2))) if errors is not None else None,
            "max": float(np.max(np.abs(errors))) if errors is not None else None,
        },
        "max_grf_N": float(np.max(load)),
        "max_friction_ratio": friction_ratio,
        "friction_coefficient": friction_coefficient,
        "com_drift_x_m": float(np.max(np.abs(result.com[:, 0] - result.com[0, 0]))),
        "landed": bool(landed),
        "fell": fell,
        "end_time_s": float(t[-1]),
        "events": [
            {"time_s": float(e.time), "kind": e.kind, "details": to_json_compatible(e.details)}
            for e in result.events
        ],
        "wall_time_s": wall_time,
        "real_time_factor": float(t[-1] / wall_time) if wall_time and wall_time > 0 else None,
    }

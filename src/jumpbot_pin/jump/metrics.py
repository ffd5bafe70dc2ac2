"""The figures of a simulated jump: :class:`JumpMetrics`, read off the plan and the simulation log.

``summary.json`` is :meth:`JumpMetrics.to_json`; every figure is in SI units, its unit in its name.

**Landed.** A run has landed when it (1) touched down on the foot after the lift-off (a "touchdown" or a
"heel_strike" event after the first "liftoff"), (2) logged no "fall", (3) never put a named point through the
floor (every row's foot tip, heel, ankle, knee, hip and trunk top at z ≥ −``FLOOR_TOLERANCE``), (4) never took
a joint out of its URDF range (q4 … q6 within the limits ± ``LIMIT_TOLERANCE``) and (5) stands at the end: the
last phase is one of :data:`STANDING_PHASES` (the foot held, not sliding) and the robot is at rest over the
last ``REST_WINDOW`` (:data:`REST_SPEED`). ``landing_checks`` gives each of the five.

**Support.** The support polygon of a row is the part of the floor between the points that hold the foot:
[x_heel, x_tip] with the foot flat, the single point of the tip (or the heel) otherwise. The ZMP margin is
the ZMP's smallest distance from the polygon's ends, negative outside it, 0 on a single point.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..dynamics.jumpbot import ACTUATED_JOINTS, CONTACT_POINTS, Jumpbot, Phase
from ..planning.push_off import PushOffPlan
from ..simulation.result import SimulationResult
from .motor_metrics import MotorMetrics, held_mean, motor_metrics

__all__ = [
    "FLOOR_TOLERANCE",
    "FRICTION_LOAD_SHARE",
    "JumpMetrics",
    "LIMIT_TOLERANCE",
    "REST_SPEED",
    "REST_WINDOW",
    "STANDING_PHASES",
    "TrackingError",
    "summarize",
    "support_polygons",
]

#: A run "ends at rest" when every joint turns slower than this (rad/s) and the COG moves slower than
#: REST_SPEED[1] m/s over the last REST_WINDOW seconds.
REST_SPEED = (0.05, 0.01)
REST_WINDOW = 0.1
#: Friction ratios are taken where the foot carries at least this share of the robot's weight.
FRICTION_LOAD_SHARE = 0.05
#: m: a named point this far below the floor (z < −FLOOR_TOLERANCE) has passed through it.
FLOOR_TOLERANCE = 1e-9
#: rad: a joint this far beyond a URDF limit has left its range.
LIMIT_TOLERANCE = 1e-9
#: The phases a run may end in and count as standing: the foot held on the floor, not sliding.
STANDING_PHASES = (Phase.GROUND, Phase.FLAT, Phase.HEEL)
#: Events that end a flight: the foot (its tip or its heel) reaches the floor.
LANDING_EVENTS = ("touchdown", "heel_strike")
_FINISH = {Phase.FLAT: "flat", Phase.GROUND: "tiptoe"}


@dataclass(frozen=True)
class TrackingError:
    """Push-off joint tracking error, rad: root mean square and largest absolute (None without samples)."""

    rms: float | None
    max: float | None


@dataclass(frozen=True)
class JumpMetrics:
    """Figures of one simulated jump (SI units; None where the jump did not get that far).

    Attributes:
        target_height_m, push_off_duration_s, planned_takeoff_velocity_mps, planned_peak_torque_Nm: the plan
            (peak torques per actuated joint, {"ankle", "knee", "hip"} → N m).
        jump_height_m: apex COG height minus COG height at lift-off, the apex from the flight samples as
            max(z + max(ż, 0)² / 2g) (exact on a ballistic flight between samples).
        apex_com_height_m, liftoff_com_height_m, liftoff_time_s, takeoff_velocity_mps: the flight, simulated.
        touchdown_time_s: the first "touchdown" (the tip reaches the floor) after the lift-off, s.
        flight_time_s: from the lift-off to the first landing event after it (touchdown or heel strike), s.
        peak_torque_Nm: largest applied |τ| per joint; torque_limit_Nm; torque_limit_hits: clipped commands.
        push_off_tracking_error_rad: :class:`TrackingError` of the joints against the plan.
        max_grf_N (largest total normal force on the foot), max_friction_ratio (|Fx|/Fz of the total where
            Fz ≥ 5 % of the weight), friction_coefficient.
        com_drift_x_m: largest |x_COG − x_COG(0)|.
        landed: see the module doc; landing_checks: its five conditions, name → bool ("touched_down",
            "no_fall", "above_floor", "within_joint_range", "standing"). fell: a fall event.
        phases: the phases in order, [{"phase", "start_s", "end_s"}, …] (zero-length ones left out).
        final_phase: the phase of the last row. finish: "flat" (ends on the flat foot), "tiptoe" (on the
            tip, phase "ground"), else the final phase.
        support_polygon_m: [x_min, x_max] of the support polygon at the end, m (None in the air).
        zmp_margin_m: over the last REST_WINDOW, the smallest distance of the ZMP from the ends of the support
            polygon, m (negative: outside; 0.0 on the tip or the heel alone); None unless standing.
        hold_torque_Nm: mean |τ| per joint over the last REST_WINDOW (time average, torques held), N m.
        heel_strike_time_s: the first heel strike after the lift-off (without a lift-off: of the run), s.
        max_heel_force_N: largest normal force of the floor on the heel, N.
        end_time_s; events: the log's events as JSON; wall_time_s, real_time_factor: simulation speed.
        actuators: "ideal" or "re40". motors: :class:`~jumpbot_pin.jump.motor_metrics.MotorMetrics`
            (None for ideal actuators).
    """

    target_height_m: float
    push_off_duration_s: float
    planned_takeoff_velocity_mps: float
    planned_peak_torque_Nm: dict[str, float]
    jump_height_m: float | None
    apex_com_height_m: float | None
    liftoff_com_height_m: float | None
    liftoff_time_s: float | None
    touchdown_time_s: float | None
    flight_time_s: float | None
    takeoff_velocity_mps: float | None
    peak_torque_Nm: dict[str, float]
    torque_limit_Nm: float
    torque_limit_hits: int
    push_off_tracking_error_rad: TrackingError
    max_grf_N: float
    max_friction_ratio: float
    friction_coefficient: float
    com_drift_x_m: float
    landed: bool
    fell: bool
    landing_checks: dict[str, bool]
    phases: list[dict]
    final_phase: str
    finish: str
    support_polygon_m: list[float] | None
    zmp_margin_m: float | None
    hold_torque_Nm: dict[str, float]
    heel_strike_time_s: float | None
    max_heel_force_N: float
    end_time_s: float
    events: list[dict]
    wall_time_s: float
    real_time_factor: float | None
    actuators: str = "ideal"
    motors: MotorMetrics | None = None

    def to_json(self) -> dict:
        """The figures as plain JSON values, keys in the order above (the content of ``summary.json``)."""
        return asdict(self)


def _after(result: SimulationResult, kinds, time: float):
    """The first event of one of ``kinds`` strictly after ``time`` (s), or None."""
    return next((e for e in result.events if e.kind in kinds and e.time > time), None)


def flight_figures(result: SimulationResult, g: float) -> dict:
    """Lift-off, touchdown and apex figures of the first flight (None entries when there is none)."""
    t = result.t
    liftoff = result.first_event("liftoff")
    touchdown = _after(result, ("touchdown",), liftoff.time) if liftoff else None
    landing = _after(result, LANDING_EVENTS, liftoff.time) if liftoff else None
    out = dict.fromkeys(
        ("jump_height_m", "apex_com_height_m", "liftoff_com_height_m", "takeoff_velocity_mps")
    )
    out["liftoff_time_s"] = liftoff.time if liftoff else None
    out["touchdown_time_s"] = touchdown.time if touchdown else None
    out["flight_time_s"] = (landing.time - liftoff.time) if landing is not None else None
    if liftoff is None:
        return out
    in_air = result.phase == Phase.AIR
    k = int(np.searchsorted(t, liftoff.time, side="left"))
    k = min(max(k, 0), len(t) - 1)
    air_rows = np.flatnonzero(in_air)
    first_air = air_rows[air_rows >= k][0] if np.any(air_rows >= k) else k
    out["liftoff_com_height_m"] = float(result.com[first_air, 1])
    out["takeoff_velocity_mps"] = float(result.com_velocity[first_air, 1])
    end = np.searchsorted(t, landing.time, side="left") if landing is not None else len(t)
    rows = air_rows[(air_rows >= first_air) & (air_rows <= end)]
    if rows.size:
        vz = np.maximum(result.com_velocity[rows, 1], 0.0)
        out["apex_com_height_m"] = float(np.max(result.com[rows, 1] + vz * vz / (2 * g)))
        out["jump_height_m"] = out["apex_com_height_m"] - out["liftoff_com_height_m"]
    return out


def named_points(robot: Jumpbot, q: np.ndarray) -> dict[str, np.ndarray]:
    """World (x, z) of every named point (``CONTACT_POINTS``) at every row, name → (N, 2), m."""
    rows = [robot.air.contact_points(qk) for qk in q]
    return {
        name: np.array([row[name] for row in rows], dtype=float).reshape(-1, 2) for name in CONTACT_POINTS
    }


def support_polygons(phase, tip_x, heel_x) -> np.ndarray:
    """The support polygon [x_min, x_max] (m) of every row, (N, 2), from its phase and the tip's and heel's x.

    The foot flat ("flat", "flat_slide"): [heel, tip] (sorted); the tip alone ("ground", "tip_slide"): the
    tip's single point; the heel alone ("heel", "heel_slide"): the heel's; in the air: NaN.
    """
    phase = np.asarray(phase).astype(str)
    tip_x = np.asarray(tip_x, dtype=float)
    heel_x = np.asarray(heel_x, dtype=float)
    flat = np.isin(phase, [Phase.FLAT, Phase.FLAT_SLIDE])
    tip = np.isin(phase, [Phase.GROUND, Phase.TIP_SLIDE])
    heel = np.isin(phase, [Phase.HEEL, Phase.HEEL_SLIDE])
    single = np.where(tip, tip_x, np.where(heel, heel_x, np.nan))
    lo = np.where(flat, np.minimum(tip_x, heel_x), single)
    hi = np.where(flat, np.maximum(tip_x, heel_x), single)
    return np.column_stack([lo, hi]).reshape(-1, 2)


def _final_rows(t: np.ndarray) -> np.ndarray:
    """The rows of the last REST_WINDOW (bool mask)."""
    return t >= t[-1] - REST_WINDOW


def _at_rest(result: SimulationResult) -> bool:
    """Every joint (q3 … q6) slower than REST_SPEED[0] and the COG than REST_SPEED[1] over REST_WINDOW."""
    recent = _final_rows(result.t)
    joint_speed = float(np.max(np.abs(result.v[recent, 2:])))
    com_speed = float(np.max(np.linalg.norm(result.com_velocity[recent], axis=1)))
    return joint_speed < REST_SPEED[0] and com_speed < REST_SPEED[1]


def _landing_checks(robot: Jumpbot, result: SimulationResult, points: dict[str, np.ndarray]) -> dict:
    """The five conditions of ``landed`` (module doc), name → bool."""
    liftoff = result.first_event("liftoff")
    lower = np.asarray(robot.air.model.lowerPositionLimit)[3:6] - LIMIT_TOLERANCE
    upper = np.asarray(robot.air.model.upperPositionLimit)[3:6] + LIMIT_TOLERANCE
    joints = result.q[:, 3:6]
    return {
        "touched_down": liftoff is not None and _after(result, LANDING_EVENTS, liftoff.time) is not None,
        "no_fall": not result.events_of("fall"),
        "above_floor": all(bool(np.all(p[:, 1] >= -FLOOR_TOLERANCE)) for p in points.values()),
        "within_joint_range": bool(np.all((joints >= lower) & (joints <= upper))),
        "standing": str(result.phase[-1]) in STANDING_PHASES and _at_rest(result),
    }


def _zmp_margin(result: SimulationResult, polygons: np.ndarray) -> float | None:
    """Smallest ZMP margin (m) over the last REST_WINDOW's rows with a support and a ZMP; None if none."""
    rows = _final_rows(result.t) & np.all(np.isfinite(polygons), axis=1) & np.isfinite(result.zmp)
    if not np.any(rows):
        return None
    lo, hi, zmp = polygons[rows, 0], polygons[rows, 1], result.zmp[rows]
    margins = np.where(hi == lo, 0.0, np.minimum(zmp - lo, hi - zmp))
    return float(np.min(margins))


def contact_figures(robot: Jumpbot, result: SimulationResult, liftoff_time: float | None) -> dict:
    """landed, landing_checks and the figures of the phases, the support, the heel and the final stance."""
    points = named_points(robot, result.q)
    tip_x, heel_x = points["foot_tip"][:, 0], points["heel"][:, 0]
    checks = _landing_checks(robot, result, points)
    final_phase = str(result.phase[-1])
    polygons = support_polygons(result.phase, tip_x, heel_x)
    polygon = polygons[-1] if np.all(np.isfinite(polygons[-1])) else None
    heel_strike = _after(result, ("heel_strike",), -math.inf if liftoff_time is None else liftoff_time)
    window_start = float(result.t[-1]) - REST_WINDOW
    hold = held_mean(result.t, np.abs(result.tau), window_start)
    return {
        "landed": all(checks.values()),
        "landing_checks": checks,
        "phases": [{"phase": p, "start_s": t0, "end_s": t1} for p, t0, t1 in result.phase_intervals()],
        "final_phase": final_phase,
        "finish": _FINISH.get(Phase(final_phase), final_phase),
        "support_polygon_m": [float(x) for x in polygon] if polygon is not None else None,
        "zmp_margin_m": _zmp_margin(result, polygons) if checks["standing"] else None,
        "hold_torque_Nm": dict(zip(ACTUATED_JOINTS, map(float, hold), strict=True)),
        "heel_strike_time_s": heel_strike.time if heel_strike is not None else None,
        "max_heel_force_N": float(np.max(result.heel_force[:, 1], initial=0.0)),
    }


def _tracking_error(plan: PushOffPlan, result: SimulationResult, liftoff_time: float | None) -> TrackingError:
    """Joint error against the plan on the ground rows of the push-off, before lift-off."""
    t = result.t
    ground_rows = result.phase != Phase.AIR
    before = t < (liftoff_time if liftoff_time is not None else math.inf)
    push = (t <= plan.duration) & ground_rows & before
    if not np.any(push):
        return TrackingError(rms=None, max=None)
    errors = np.array([plan.sample(tk)[0][1:] for tk in t[push]]) - result.q[push, 3:]
    return TrackingError(rms=float(np.sqrt(np.mean(errors**2))), max=float(np.max(np.abs(errors))))


def summarize(
    robot: Jumpbot,
    plan: PushOffPlan,
    result: SimulationResult,
    *,
    wall_time: float = float("nan"),
    friction_coefficient: float = 0.8,
) -> JumpMetrics:
    """The :class:`JumpMetrics` of a simulated jump (the figures of ``summary.json``)."""
    g = plan.gravity
    t = result.t
    flight = flight_figures(result, g)
    load = result.grf[:, 1]
    loaded = (result.phase != Phase.AIR) & (load > FRICTION_LOAD_SHARE * robot.mass * g)
    friction_ratio = float(np.max(np.abs(result.grf[loaded, 0]) / load[loaded])) if np.any(loaded) else 0.0
    return JumpMetrics(
        target_height_m=plan.target.height,
        push_off_duration_s=plan.duration,
        planned_takeoff_velocity_mps=plan.takeoff_velocity,
        planned_peak_torque_Nm=dict(zip(ACTUATED_JOINTS, map(float, plan.peak_torque), strict=True)),
        jump_height_m=flight["jump_height_m"],
        apex_com_height_m=flight["apex_com_height_m"],
        liftoff_com_height_m=flight["liftoff_com_height_m"],
        liftoff_time_s=flight["liftoff_time_s"],
        touchdown_time_s=flight["touchdown_time_s"],
        flight_time_s=flight["flight_time_s"],
        takeoff_velocity_mps=flight["takeoff_velocity_mps"],
        peak_torque_Nm=dict(
            zip(ACTUATED_JOINTS, map(float, np.max(np.abs(result.tau), axis=0)), strict=True)
        ),
        torque_limit_Nm=float(robot.torque_limit.max()),
        torque_limit_hits=int(np.sum(result.torque_clips)),
        push_off_tracking_error_rad=_tracking_error(plan, result, flight["liftoff_time_s"]),
        max_grf_N=float(np.max(load)),
        max_friction_ratio=friction_ratio,
        friction_coefficient=friction_coefficient,
        com_drift_x_m=float(np.max(np.abs(result.com[:, 0] - result.com[0, 0]))),
        fell=bool(result.events_of("fall")),
        **contact_figures(robot, result, flight["liftoff_time_s"]),
        end_time_s=float(t[-1]),
        events=result.events_json(),
        wall_time_s=wall_time,
        real_time_factor=float(t[-1] / wall_time) if wall_time and wall_time > 0 else None,
        actuators=robot.actuators.kind,
        motors=motor_metrics(robot, result, flight["liftoff_time_s"], hold_window=REST_WINDOW),
    )

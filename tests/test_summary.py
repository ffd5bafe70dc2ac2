"""Summaries: the model's (Tab. 1 read back, the flat-foot standing pose) and the jump's (summary.json, the
printed report) on hand-built results.

A hand-built result (:func:`build`, no simulation) is a :class:`SimulationResult` of a crouch on the tip, a
flight, a touchdown on the tip and a heel strike onto the flat foot, standing still at the end. Variants break
one condition of ``landed`` each, or end in another phase (test_contact_outputs.py uses them too).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from jumpbot_pin.dynamics.foot_contact import FloorContacts
from jumpbot_pin.jump.metrics import REST_WINDOW, summarize
from jumpbot_pin.jump.motor_metrics import held_mean
from jumpbot_pin.output.model_summary import flat_foot_angle, link_table, model_summary, standing_pose
from jumpbot_pin.output.report import human_summary
from jumpbot_pin.planning.feasibility import plan_push_off
from jumpbot_pin.planning.target import JumpTarget
from jumpbot_pin.simulation.events import (
    ContactDetails,
    EndDetails,
    Event,
    ImpactDetails,
    LiftoffDetails,
    TouchdownDetails,
)
from jumpbot_pin.simulation.result import SimulationResult

DT = 0.005
LIFTOFF, TOUCHDOWN, HEEL_STRIKE, END = 0.2, 0.4, 0.5, 1.0
#: the heel's share of the normal force on the flat foot: before the final window, in it, its smallest in it
SHARE_BEFORE, SHARE_WINDOW, SHARE_LOWEST = 0.05, 0.4, 0.25
HOLD_TAU = np.array([1.0, 2.0, -3.0])  # N m, held from t = 0.85 s on


def poses(robot):
    """(flat foot, on the tip) air configurations; tip at the origin."""
    a = flat_foot_angle(robot)
    flat = np.array([0.0, 0.0, a, -a, 0.2, -0.2])
    tip = np.array([0.0, 0.0, a - 0.15, -a + 0.15, 0.2, -0.2])
    return flat, tip


def events(*, touchdown=True, heel_strike=True, fall=False):
    out = [Event(LIFTOFF, "liftoff", LiftoffDetails(Fx=0.0, Fz=0.0, x=0.0))]
    if touchdown:
        out.append(Event(TOUCHDOWN, "touchdown", TouchdownDetails(0.0, (0.0, -1.0), (0.0, 1.0), 1.0)))
    if heel_strike:
        details = ImpactDetails("heel", -0.11, (0.0, -0.2), (0.0, 0.1), 0.01)
        out.append(Event(HEEL_STRIKE, "heel_strike", details))
    if fall:
        out.append(Event(0.7, "fall", ContactDetails(point="hip_point", x=0.0, phase="flat")))
    out.append(Event(END, "end", EndDetails("fall" if fall else "t_final")))
    return out


def build(robot, *, final="flat", moving=False, edit=None, **event_options) -> SimulationResult:
    """The hand-built jump: ``final`` the phase from HEEL_STRIKE on; ``edit(fields, flat)`` changes rows."""
    flat, tip = poses(robot)
    t = np.arange(round(END / DT) + 1) * DT
    n = len(t)
    phase = np.where(t < LIFTOFF, "ground", np.where(t < TOUCHDOWN, "air", "ground")).astype("<U10")
    phase[t >= HEEL_STRIKE] = final
    q = np.tile(tip, (n, 1))
    air = phase == "air"
    q[air, 1] = 0.1 + 2.0 * (t[air] - LIFTOFF) * (TOUCHDOWN - t[air])  # ≥ 0.1 m: nothing near the floor
    flat_rows = np.isin(phase, ["flat", "flat_slide"])
    q[flat_rows] = flat
    v = np.zeros((n, 6))
    v[air, 1] = 1.0
    if moving:
        v[t > 0.95, 4] = 0.2  # the knee still turns at the end
    weight = robot.mass * robot.gravity
    grf = np.where(air[:, None], 0.0, np.array([0.0, weight]))
    share = np.where(t < 0.85, SHARE_BEFORE, SHARE_WINDOW)
    share[(t >= 0.95) & (t <= 0.96 + 1e-12)] = SHARE_LOWEST
    heel_force = np.zeros((n, 2))
    heel_force[flat_rows, 1] = share[flat_rows] * weight
    x_heel = FloorContacts(robot.air.model, 0.0).heel(flat)[0]
    zmp = np.where(air, np.nan, np.where(flat_rows, share * x_heel, 0.0))
    tau = np.tile([5.0, 5.0, 5.0], (n, 1))
    tau[t >= 0.85] = HOLD_TAU
    fields = dict(t=t, phase=phase, q=q, v=v, tau=tau, grf=grf, zmp=zmp, heel_force=heel_force)
    if edit is not None:
        edit(fields, flat)
    com = np.array([robot.air.com(qk) for qk in fields["q"]])
    com_velocity = np.zeros((n, 2))
    com_velocity[air, 1] = 1.0
    return SimulationResult(
        **fields, com=com, com_velocity=com_velocity, energy=np.zeros(n), events=events(**event_options)
    )


@pytest.fixture(scope="module")
def plan(robot):
    return plan_push_off(robot, JumpTarget())


@pytest.fixture(scope="module")
def flat_result(robot):
    return build(robot)


@pytest.fixture(scope="module")
def flat_metrics(robot, plan, flat_result):
    return summarize(robot, plan, flat_result, wall_time=1.0)


def x_heel(robot):
    return float(FloorContacts(robot.air.model, 0.0).heel(poses(robot)[0])[0])


# -- the model's summary -------------------------------------------------------------------------------------


def test_standing_pose_puts_the_heel_on_the_floor_and_the_shank_upright(robot):
    q = standing_pose(robot)
    points = robot.ground.contact_points(q)
    assert points["heel"][1] == pytest.approx(0.0, abs=1e-12)
    assert points["heel"][0] < 0.0  # the heel is behind the tip
    assert robot.ground.link_poses(q)["shank"].angle == pytest.approx(0.0, abs=1e-12)
    # Turning the foot a little further back lifts the tip's neighbour, the heel, below the floor.
    assert robot.ground.contact_points(q + np.array([0.01, -0.01, 0, 0]))["heel"][1] < 0.0
    assert 0.0 < flat_foot_angle(robot) < np.pi / 2


def test_link_table_and_summary_text_agree(robot):
    rows = {row["link"]: row for row in link_table(robot)}
    text = model_summary(robot)
    for link, row in rows.items():
        assert link in text and f"{row['mass_kg']:.3f}" in text
    assert f"{robot.mass:.3f} kg" in text


# -- summary.json and the report -----------------------------------------------------------------------------


def test_a_run_ending_flat_finishes_flat_with_the_hand_computed_zmp_margin(robot, flat_metrics, flat_result):
    m = flat_metrics
    assert m.landed and all(m.landing_checks.values()), m.landing_checks
    assert m.final_phase == "flat" and m.finish == "flat"
    xh = x_heel(robot)
    assert xh < 0.0  # the heel is behind the tip
    # in the final window the heel's share is SHARE_WINDOW but SHARE_LOWEST for a moment: the ZMP is then
    # nearest the tip, at SHARE_LOWEST·|x_heel| from it (SHARE_BEFORE, earlier, is outside the window)
    assert m.zmp_margin_m == pytest.approx(SHARE_LOWEST * abs(xh), rel=1e-12)
    assert m.support_polygon_m == pytest.approx([xh, 0.0], abs=1e-15)
    assert m.hold_torque_Nm == pytest.approx(
        dict(zip(("ankle", "knee", "hip"), np.abs(HOLD_TAU), strict=True))
    )
    assert m.heel_strike_time_s == HEEL_STRIKE
    assert m.max_heel_force_N == pytest.approx(SHARE_WINDOW * robot.mass * robot.gravity)
    assert m.touchdown_time_s == TOUCHDOWN and m.flight_time_s == pytest.approx(TOUCHDOWN - LIFTOFF)
    expected = [{"phase": p, "start_s": a, "end_s": b} for p, a, b in flat_result.phase_intervals()]
    assert m.phases == expected
    assert [p["phase"] for p in m.phases] == ["ground", "air", "ground", "flat"]


def test_summary_is_plain_json_with_the_new_keys(flat_metrics):
    summary = json.loads(json.dumps(flat_metrics.to_json()))
    new = {
        "landing_checks",
        "phases",
        "final_phase",
        "finish",
        "zmp_margin_m",
        "support_polygon_m",
        "hold_torque_Nm",
        "heel_strike_time_s",
        "max_heel_force_N",
    }
    assert new <= summary.keys()
    assert {"landed", "fell", "touchdown_time_s", "max_grf_N", "events", "motors"} <= summary.keys()
    assert summary["phases"][0] == {"phase": "ground", "start_s": 0.0, "end_s": LIFTOFF}


def tip_below(f, flat):
    f["q"][90, 1] = -1e-6  # t = 0.45 s, on the tip


def tip_just_touching(f, flat):
    f["q"][90, 1] = -5e-10  # within FLOOR_TOLERANCE


def hip_below(f, flat):
    f["q"][110] = folded(flat)  # t = 0.55 s


def folded(flat):
    """The flat foot with the leg folded over it: the hip point at z = −0.06 m, the joints within range."""
    return np.r_[flat[:3], 0.3, 2.5, -2.3]


def knee_out(f, flat, beyond=1e-6):
    """t = 0.3 s, in the air (raised: the folded leg reaches below the foot): past the knee's upper limit."""
    f["q"][60, 1] = 0.6
    f["q"][60, 4] = 2.6 + beyond


def knee_at_limit(f, flat):
    knee_out(f, flat, beyond=5e-10)  # within LIMIT_TOLERANCE


@pytest.mark.parametrize(
    "edit, options, failed",
    [
        (tip_below, {}, "above_floor"),
        (hip_below, {}, "above_floor"),
        (knee_out, {}, "within_joint_range"),
        (None, {"fall": True}, "no_fall"),
        (None, {"touchdown": False, "heel_strike": False}, "touched_down"),
    ],
)
def test_each_broken_condition_means_not_landed(robot, plan, edit, options, failed):
    m = summarize(robot, plan, build(robot, edit=edit, **options))
    assert not m.landed
    assert [name for name, ok in m.landing_checks.items() if not ok] == [failed]
    if edit is hip_below:
        points = robot.air.contact_points(folded(poses(robot)[0]))
        assert points["hip_point"][1] < -0.01 and min(points["foot_tip"][1], points["heel"][1]) >= -1e-12


@pytest.mark.parametrize("edit", [tip_just_touching, knee_at_limit])
def test_round_off_at_the_floor_or_a_limit_still_lands(robot, plan, edit):
    assert summarize(robot, plan, build(robot, edit=edit)).landed


def test_a_heel_strike_alone_is_a_landing(robot, plan):
    m = summarize(robot, plan, build(robot, touchdown=False))
    assert m.landed and m.touchdown_time_s is None
    assert m.flight_time_s == pytest.approx(HEEL_STRIKE - LIFTOFF)  # the flight ends at the heel strike


def test_a_run_ending_on_the_tip_finishes_tiptoe_with_no_margin(robot, plan):
    m = summarize(robot, plan, build(robot, final="ground", heel_strike=False))
    assert m.landed and m.finish == "tiptoe" and m.final_phase == "ground"
    assert m.zmp_margin_m == 0.0 and m.support_polygon_m == [0.0, 0.0]
    assert m.heel_strike_time_s is None and m.max_heel_force_N == 0.0


def test_sliding_or_moving_at_the_end_is_not_standing(robot, plan):
    sliding = summarize(robot, plan, build(robot, final="flat_slide"))
    assert sliding.finish == "flat_slide" and not sliding.landed
    assert not sliding.landing_checks["standing"] and sliding.zmp_margin_m is None
    assert sliding.support_polygon_m == pytest.approx([x_heel(robot), 0.0])
    moving = summarize(robot, plan, build(robot, moving=True))
    assert not moving.landed and moving.zmp_margin_m is None and moving.finish == "flat"


def test_held_mean_weights_each_row_until_the_next():
    t = np.array([0.0, 0.5, 1.0, 1.0])
    values = np.array([[1.0], [3.0], [5.0], [7.0]])
    assert held_mean(t, values, 0.25)[0] == pytest.approx((0.25 * 1 + 0.5 * 3) / 0.75)
    assert held_mean(t, values, -1.0)[0] == pytest.approx(2.0)  # a window longer than the run: all of it
    assert held_mean(t, values, 1.0)[0] == 7.0  # no span left: the last row


def test_hold_current_is_the_mean_current_of_the_final_window(re40_robot, plan):
    result = build(re40_robot)
    motors = summarize(re40_robot, plan, result).motors
    current = np.abs(re40_robot.actuators.signals(result.tau, result.v[:, 3:]).current)
    expected = held_mean(result.t, current, result.t[-1] - REST_WINDOW)
    assert list(motors.hold_current_A.values()) == pytest.approx(expected, rel=1e-12)
    # at rest under a constant torque the window's mean is the final current (the same figure, not a new one)
    assert motors.hold_current_A == pytest.approx(motors.final_current_A, rel=1e-12)
    assert motors.hold_current_A["knee"] != pytest.approx(float(np.mean(current[:, 1])), rel=1e-3)


def test_report_lists_phases_finish_margin_and_hold(robot, re40_robot, plan, flat_metrics, tmp_path):
    text = human_summary(flat_metrics, tmp_path, ["summary.json"], None, "run")
    assert "ground 0.000–0.200 s → air 0.200–0.400 s → ground 0.400–0.500 s → flat 0.500–1.000 s" in text
    margin = 1000 * SHARE_LOWEST * abs(x_heel(robot))
    assert "finish           flat" in text and f"ZMP margin {margin:.1f} mm" in text
    assert "hold torque      ankle 1.00, knee 2.00, hip 3.00 N m" in text
    assert "hold current" not in text  # ideal actuators
    motors = summarize(re40_robot, plan, build(re40_robot, edit=knee_out))
    text = human_summary(motors, tmp_path, [], None, "run")
    assert "hold current" in text and "landed no (within joint range failed)" in text

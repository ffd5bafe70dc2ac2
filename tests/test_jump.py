"""The simulated vertical jump: the targets of the paper's Section 3.3 and the physics of the logged jump."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from jumpbot_pin.control import JointPD, JumpController
from jumpbot_pin.jump import run_jump
from jumpbot_pin.planning import JumpTarget, plan_push_off
from jumpbot_pin.simulation import simulate

G = 9.81


@pytest.fixture(scope="module")
def default_jump(robot):
    return run_jump(robot, JumpTarget(height=0.10), t_final=1.5)


def test_default_jump_meets_its_targets(default_jump):
    s = default_jump.summary
    assert s["liftoff_time_s"] is not None and s["touchdown_time_s"] is not None
    assert abs(s["jump_height_m"] - 0.10) < 0.005
    assert max(s["peak_torque_Nm"].values()) <= 20.0 + 1e-12
    assert s["max_friction_ratio"] < 0.8
    assert s["com_drift_x_m"] < 0.01
    assert s["landed"] and not s["fell"]
    assert s["push_off_tracking_error_rad"]["max"] < 0.01
    assert not default_jump.result.events_of("slip")


def test_flight_follows_a_parabola_and_apex_matches_takeoff_velocity(default_jump):
    result, s = default_jump.result, default_jump.summary
    rows = np.flatnonzero(
        (result.phase == "air") & (result.t > s["liftoff_time_s"]) & (result.t < s["touchdown_time_s"])
    )
    t, z = result.t[rows], result.com[rows, 1]
    coefficients = np.polyfit(t - t[0], z, 2)
    assert coefficients[0] == pytest.approx(-G / 2, rel=1e-6)
    residual = z - np.polyval(coefficients, t - t[0])
    assert np.max(np.abs(residual)) < 1e-7
    # x of the COG moves at constant velocity in flight.
    x = result.com[rows, 0]
    line = np.polyfit(t, x, 1)
    assert np.max(np.abs(x - np.polyval(line, t))) < 1e-7
    vz = s["takeoff_velocity_mps"]
    # Apex of the fitted parabola (independent of the summary's own apex formula) against v²/2g.
    a2, a1, a0 = coefficients
    apex = a0 - a1 * a1 / (4 * a2)
    assert apex - s["liftoff_com_height_m"] == pytest.approx(vz**2 / (2 * G), rel=1e-5)
    assert s["jump_height_m"] == pytest.approx(apex - s["liftoff_com_height_m"], rel=1e-6)
    # The COG height at touchdown is where the ballistic flight from lift-off puts it.
    tf = s["flight_time_s"]
    z_touchdown = (
        result.com[rows[-1], 1]
        + result.com_velocity[rows[-1], 1] * (s["touchdown_time_s"] - result.t[rows[-1]])
        - G / 2 * (s["touchdown_time_s"] - result.t[rows[-1]]) ** 2
    )
    assert z_touchdown == pytest.approx(s["liftoff_com_height_m"] + vz * tf - G / 2 * tf**2, abs=1e-6)


def test_liftoff_happens_when_the_foot_unloads(robot, default_jump):
    result, s = default_jump.result, default_jump.summary
    before = (result.t < s["liftoff_time_s"]) & (result.phase == "ground")
    assert np.all(result.grf[before, 1] > 0)
    k = np.flatnonzero(before)[-1]
    assert result.grf[k, 1] < 0.05 * robot.mass * G  # nearly unloaded at the last ground row


def test_partitioned_controller_tracks_better_than_a_plain_pd(robot):
    plan = plan_push_off(robot, JumpTarget(height=0.10))
    T = plan.duration

    def push_off_error(controller):
        q0, v0 = robot.air_state(plan.q[0], plan.v[0])
        result = simulate(robot, controller, q0, v0, 0.9 * T, stop_on=frozenset({"fall", "liftoff"}))
        rows = result.phase == "ground"
        desired = np.array([plan.sample(t)[0][1:] for t in result.t[rows]])
        return float(np.sqrt(np.mean((desired - result.q[rows, 3:]) ** 2)))

    computed = JumpController(robot, plan)
    pd = JointPD(computed.desired_joints, kp=150.0, kd=6.0)
    error_ct, error_pd = push_off_error(computed), push_off_error(pd)
    assert error_ct < 0.2 * error_pd, (error_ct, error_pd)


@pytest.mark.parametrize("height", [0.05, 0.15])
def test_other_heights_land_and_stand(robot, height):
    s = run_jump(robot, JumpTarget(height=height), t_final=1.5).summary
    assert abs(s["jump_height_m"] - height) < 0.005
    assert s["landed"] and not s["fell"] and s["finish"] == "flat"
    kinds = [e["kind"] for e in s["events"] if e["kind"] not in ("torque_limit", "end")]
    assert kinds == ["liftoff", "touchdown", "heel_strike"]


def test_a_controller_drives_several_runs_in_turn(robot):
    plan = plan_push_off(robot, JumpTarget(height=0.05))
    controller = JumpController(robot, plan)
    q0, v0 = controller.initial_state
    first = simulate(robot, controller, q0, v0, 0.6)
    second = simulate(robot, controller, q0, v0, 0.6)
    np.testing.assert_array_equal(first.q, second.q)
    assert [e.kind for e in first.events] == [e.kind for e in second.events]


def test_a_continuous_controller_jumps_exactly_and_lands(robot):
    """control_rate=None evaluates the controller at every integrator stage (times not monotonic)."""
    s = run_jump(robot, JumpTarget(height=0.10), t_final=1.5, control_rate=None).summary
    assert abs(s["jump_height_m"] - 0.10) < 5e-4
    assert s["push_off_tracking_error_rad"]["max"] < 1e-4  # sampled at 1 kHz it is about 2e-3 rad
    assert s["landed"] and s["torque_limit_hits"] == 0


def test_metrics_are_typed_and_their_json_is_the_summary(default_jump):
    from jumpbot_pin import JumpMetrics
    from jumpbot_pin.jump import TrackingError

    metrics = default_jump.metrics
    assert isinstance(metrics, JumpMetrics)
    assert isinstance(metrics.push_off_tracking_error_rad, TrackingError)
    summary = metrics.to_json()
    assert summary == default_jump.summary and summary is not default_jump.summary
    assert summary["jump_height_m"] == metrics.jump_height_m
    assert summary["push_off_tracking_error_rad"] == {
        "rms": metrics.push_off_tracking_error_rad.rms,
        "max": metrics.push_off_tracking_error_rad.max,
    }
    assert json.loads(json.dumps(summary)) == summary  # plain JSON values only
    assert summary["events"] == default_jump.result.events_json()
    with pytest.raises(dataclasses.FrozenInstanceError):
        metrics.landed = False


def test_the_row_before_a_lift_off_at_a_sample_is_its_left_limit(robot):
    """At a sample the new command lifts the foot: the row before carries the old command and its force."""
    result = run_jump(robot, JumpTarget(height=0.10), t_final=0.3).result
    liftoff = result.first_event("liftoff")
    assert liftoff.details.get("at_sample")
    rows = np.flatnonzero(result.t == liftoff.time)
    before, after = rows[0], rows[-1]
    assert result.phase[before] == "ground" and result.phase[after] == "air"
    previous = before - 1  # the sample before: its command was held up to the lift-off
    np.testing.assert_array_equal(result.tau[before], result.tau[previous])
    assert result.grf[before, 1] > 0.0 and liftoff.details["Fz"] == pytest.approx(result.grf[before, 1])
    assert not np.array_equal(result.tau[after], result.tau[before])  # the controller asked again, in the air


@pytest.mark.parametrize("actuators", ["ideal", "re40"])
def test_a_low_jump_keeps_its_crouch_in_flight_and_lands(actuators):
    """A 0.04 m jump flies 0.18 s: a leg straightened in flight would reach the floor 15 ms after lift-off."""
    import jumpbot_pin

    s = run_jump(jumpbot_pin.load(actuators=actuators), JumpTarget(height=0.04), t_final=2.0).summary
    assert s["landed"] and s["finish"] == "flat" and not s["fell"]
    assert s["flight_time_s"] > 0.15  # a flight, not a stumble

"""The desired push-off: quintic profiles, COG above the tip, ZMP at the tip, passive hinge, feasibility."""

from __future__ import annotations

import numpy as np
import pytest

from jumpbot_pin import InfeasibleJumpError, InvalidArgumentError
from jumpbot_pin.planning import JumpPlanningError, JumpTarget, Quintic, plan_push_off

G = 9.81


@pytest.fixture(scope="module")
def plan(robot):
    return plan_push_off(robot, JumpTarget(height=0.10))


def test_quintic_meets_its_boundary_conditions_and_derivatives_are_consistent():
    start, end = (0.3, -0.2, 1.5), (0.45, 1.4, -G)
    quintic = Quintic.fit(0.2, start, end)
    for t, expected in ((0.0, start), (0.2, end)):
        np.testing.assert_allclose(quintic(t), expected, atol=1e-12)
    h = 1e-6
    for t in (0.03, 0.11, 0.17):
        p_minus, p_plus = quintic(t - h), quintic(t + h)
        p = quintic(t)
        np.testing.assert_allclose((p_plus[0] - p_minus[0]) / (2 * h), p[1], rtol=1e-7)
        np.testing.assert_allclose((p_plus[1] - p_minus[1]) / (2 * h), p[2], rtol=1e-6)


def test_com_rises_straight_above_the_tip_with_zero_angular_momentum(plan):
    assert np.max(np.abs(plan.com[:, 0])) < 1e-6
    assert np.max(np.abs(plan.com_velocity[:, 0])) < 1e-5
    assert np.max(np.abs(plan.angular_momentum)) < 1e-5
    assert np.all(np.diff(plan.com[:, 1]) > 0)


def test_com_height_follows_the_quintic_to_the_takeoff_velocity(plan):
    target = plan.target
    profile = Quintic.fit(
        target.duration,
        (target.crouch_height, 0.0, 0.0),
        (target.crouch_height + target.rise, target.takeoff_velocity, -G),
    )
    expected = np.array([profile(t)[0] for t in plan.t])
    np.testing.assert_allclose(plan.com[:, 1], expected, atol=1e-6)
    assert plan.takeoff_velocity == pytest.approx(np.sqrt(2 * G * 0.10), rel=1e-5)
    assert plan.planned_height == pytest.approx(0.10, rel=1e-4)


def test_motion_is_consistent_with_the_passive_hinge(robot, plan):
    # Inverse dynamics computed here, independently of the plan's own bookkeeping.
    for k in range(0, len(plan.t), 25):
        forces = robot.ground.inverse_dynamics(plan.q[k], plan.v[k], plan.a[k])
        assert abs(forces[0]) < 1e-6, f"hinge torque {forces[0]} N m at t = {plan.t[k]}"
        np.testing.assert_allclose(forces[1:], plan.tau[k], atol=1e-9)


def test_zmp_stays_at_the_tip(robot, plan):
    # x_zmp = x_c − (z_c ẍ_c − L̇/M) / (z̈_c + g), with ẍ_c, z̈_c from the model and L̇ by differences.
    mass = robot.mass
    ldot = np.gradient(plan.angular_momentum, plan.t)
    for k in range(1, len(plan.t) - 1, 20):
        q_air, v_air = robot.air_state(plan.q[k], plan.v[k])
        acc = robot.air.com_acceleration(q_air, v_air, np.r_[0.0, 0.0, plan.a[k]])
        com = plan.com[k]
        zmp = com[0] - (com[1] * acc[0] - ldot[k] / mass) / (acc[1] + G)
        assert abs(zmp) < 1e-4


def test_ground_reaction_is_newtons_and_unloads_exactly_at_takeoff(robot, plan):
    for k in range(0, len(plan.t), 40):
        q_air, v_air = robot.air_state(plan.q[k], plan.v[k])
        acc = robot.air.com_acceleration(q_air, v_air, np.r_[0.0, 0.0, plan.a[k]])
        np.testing.assert_allclose(plan.grf[k], robot.mass * (acc - np.array([0.0, -G])), atol=1e-6)
    assert np.all(plan.grf[:-1, 1] > 0)
    assert abs(plan.grf[-1, 1]) < 1e-3


def test_sample_interpolates_consistently(plan):
    h = 1e-5
    for t in (0.0123, 0.0731, 0.1234):
        q_minus, _, _ = plan.sample(t - h)
        q_plus, _, _ = plan.sample(t + h)
        _, v, _ = plan.sample(t)
        np.testing.assert_allclose((q_plus - q_minus) / (2 * h), v, atol=1e-4)


def test_infeasible_height_is_refused_with_the_largest_feasible_value(robot):
    with pytest.raises(InfeasibleJumpError) as info:
        plan_push_off(robot, JumpTarget(height=0.30))
    best = info.value.largest_feasible
    usable = 20.0 - JumpTarget().torque_margin
    assert info.value.peak_torque > usable
    assert best is not None and 0.05 < best < 0.30
    assert np.max(plan_push_off(robot, JumpTarget(height=best)).peak_torque) <= usable
    over = plan_push_off(robot, JumpTarget(height=best + 0.005), check_torque=False)
    assert np.max(over.peak_torque) > usable
    assert "largest feasible" in str(info.value)


@pytest.mark.parametrize("field", ["height", "rise", "crouch_height", "push_off_duration"])
@pytest.mark.parametrize("value", [-0.1, 0.0, float("nan")])
def test_bad_targets_are_refused(field, value):
    with pytest.raises(InvalidArgumentError) as info:
        JumpTarget(**{field: value})
    assert info.value.argument == field


def test_too_long_a_push_off_for_the_rise_is_explained(robot):
    with pytest.raises(JumpPlanningError) as info:
        plan_push_off(robot, JumpTarget(height=0.10, push_off_duration=0.4))
    assert info.value.constraint == "profile"


def test_numpy_scalars_are_accepted_and_booleans_refused():
    assert JumpTarget(height=np.float32(0.1), rise=np.int64(1) * 0.12).height == pytest.approx(0.1)
    with pytest.raises(InvalidArgumentError):
        JumpTarget(height=True)


def test_torque_limit_defaults_to_the_robots(robot):
    plan = plan_push_off(robot, JumpTarget(height=0.05))
    assert plan.target.torque_limit == float(np.min(robot.torque_limit))


def test_speed_limited_heights_are_refused_with_the_largest_feasible_value(robot):
    with pytest.raises(InfeasibleJumpError) as info:
        plan_push_off(robot, JumpTarget(height=5.0))
    assert info.value.reason is not None and "rad/s" in info.value.reason
    assert info.value.largest_feasible is not None and info.value.largest_feasible < 0.3


def test_quintic_refuses_a_zero_duration():
    with pytest.raises(InvalidArgumentError):
        Quintic.fit(0.0, (0, 0, 0), (1, 0, 0))


def test_quintic_feedforward_is_the_known_part_of_eq10():
    quintic = Quintic.fit(
        0.12,
        (np.array([0.1, -0.4]), np.array([3.0, -2.0]), np.zeros(2)),
        (np.array([0.1, -0.4]), np.zeros(2), np.zeros(2)),
    )
    for t in (0.0, 0.05, 0.12, 0.3):
        p, dp, ddp = quintic(t)
        np.testing.assert_allclose(
            quintic.feedforward(t, 900.0, 60.0), ddp + 900.0 * p + 60.0 * dp, rtol=1e-12
        )

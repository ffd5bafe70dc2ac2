"""Ground contact (reaction force) and the foot-tip impact (Eqs. 2 and 3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from support.oracles import constrained_acceleration, ground_dynamics

import jumpbot_pin
from jumpbot_pin import InvalidArgumentError

GRAVITY_VECTOR = np.array([0.0, -9.81])
#: Eq. (3), typed in from the paper.
S_EQ3 = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]])


def _ground_states(rng, count=10):
    for _ in range(count):
        yield rng.uniform(-1.0, 1.0, 4), rng.normal(size=4) * 2.0, rng.uniform(-20.0, 20.0, 3)


def _air_states(rng, count=10):
    for _ in range(count):
        q = rng.uniform(-1.5, 1.5, 6)
        v = rng.normal(size=6) * 2.0
        yield q, v


def _balanced(robot, joints):
    """Ground q with the COG straight above the foot tip (q3 turns the whole robot about the tip)."""
    q = np.r_[0.0, joints]
    x, z = robot.ground.com(q)
    q[0] = np.arctan2(x, z)  # turning CCW by φ moves a point at angle φ0 from vertical back to vertical
    return q


# -- ground reaction -----------------------------------------------------------------------------------------
def test_ground_reaction_is_newton_for_the_cog(robot, rng):
    # Σ F = M a_COG: floor force + weight = M a_COG.
    ground = robot.ground
    for q, v, tau in _ground_states(rng):
        a = ground.forward_dynamics(q, v, tau)
        a_cog = ground.com_acceleration(q, v, a)
        expected = robot.mass * (a_cog - GRAVITY_VECTOR)
        np.testing.assert_allclose(robot.ground_reaction(q, v, tau), expected, rtol=1e-9, atol=1e-9)


def test_ground_dynamics_fast_path_equals_ground_reaction(robot, rng):
    for q, v, tau in _ground_states(rng):
        acc, force = ground_dynamics(robot, q, v, tau)
        np.testing.assert_allclose(force, robot.ground_reaction(q, v, tau), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(acc, robot.ground.forward_dynamics(q, v, tau), rtol=1e-10, atol=1e-10)


def test_constrained_acceleration_keeps_the_tip_still(robot, rng):
    for q, v, tau in _ground_states(rng, count=5):
        acc = constrained_acceleration(robot, q, v, tau)
        np.testing.assert_allclose(acc[:2], 0.0, atol=1e-10)
        np.testing.assert_allclose(acc[2:], robot.ground.forward_dynamics(q, v, tau), rtol=1e-10, atol=1e-10)


def test_ground_reaction_does_not_depend_on_pivot(robot, rng):
    q, v, tau = next(_ground_states(rng))
    np.testing.assert_allclose(
        robot.ground_reaction(q, v, tau, pivot=(0.4, -0.1)), robot.ground_reaction(q, v, tau), atol=1e-10
    )


def test_standing_still_floor_pushes_up_with_the_weight(robot):
    q = _balanced(robot, [-0.4, 0.8, -0.5])
    assert robot.ground.com(q)[0] == pytest.approx(0.0, abs=1e-14)
    v = np.zeros(4)
    tau = robot.ground.gravity(q)[1:]  # gravity compensation at the motors
    assert robot.ground.gravity(q)[0] == pytest.approx(0.0, abs=1e-12)  # nothing for the passive hinge
    np.testing.assert_allclose(robot.ground.forward_dynamics(q, v, tau), 0.0, atol=1e-10)
    force = robot.ground_reaction(q, v, tau)
    assert force[1] > 0.0
    assert force[1] == pytest.approx(robot.mass * 9.81, rel=1e-12)
    assert force[0] == pytest.approx(0.0, abs=1e-10)
    # Without motor torque the robot collapses: the floor carries less than the weight.
    assert robot.ground_reaction(q, v, np.zeros(3))[1] < robot.mass * 9.81


def test_pulling_up_fast_makes_fz_non_positive(robot):
    # A trunk spinning fast about the tip flings the COG outward: the floor would have to pull.
    q = _balanced(robot, [0.0, 0.0, 0.0])
    v = np.array([15.0, 0.0, 0.0, 0.0])
    force = robot.ground_reaction(q, v, robot.ground.gravity(q)[1:])
    # centripetal acceleration ω² r towards the tip (down) is larger than g: M (−ω² r + g) < 0 → Fz < 0
    r = robot.ground.com(q)[1]
    assert 15.0**2 * r > 9.81
    assert force[1] < 0.0


@pytest.mark.parametrize(
    ("call", "argument"),
    [
        (lambda r: r.ground_reaction(np.zeros(3), np.zeros(4), np.zeros(3)), "q"),
        (lambda r: r.ground_reaction(np.zeros(4), [np.nan] * 4, np.zeros(3)), "v"),
        (lambda r: r.ground_reaction(np.zeros(4), np.zeros(4), np.zeros(4)), "tau"),
        (lambda r: r.ground_reaction(np.zeros(4), np.zeros(4), "abc"), "tau"),
        (lambda r: r.ground_reaction(np.zeros(4), np.zeros(4), [np.inf, 0, 0]), "tau"),
        (lambda r: r.impact(np.zeros(4), np.zeros(6)), "q_air"),
        (lambda r: r.impact(np.zeros(6), [0, 0, 0, 0, 0, np.nan]), "v_air"),
        (lambda r: r.impact(np.zeros(6), None), "v_air"),
    ],
)
def test_bad_arguments(robot, call, argument):
    with pytest.raises(InvalidArgumentError) as info:
        call(robot)
    assert info.value.argument == argument


# -- impact --------------------------------------------------------------------------------------------------
def test_s_from_frame_jacobian_is_eq3(robot, rng):
    for q, _ in _air_states(rng, count=5):
        np.testing.assert_array_equal(robot.air.frame_jacobian("foot_tip", q), S_EQ3)


def test_impact_stops_the_foot_tip(robot, rng):
    for q, v in _air_states(rng):
        after = robot.impact(q, v)
        np.testing.assert_allclose(robot.air.frame_velocity("foot_tip", q, after), 0.0, atol=1e-12)
        np.testing.assert_allclose(S_EQ3 @ after, 0.0, atol=1e-12)


def test_impact_never_increases_kinetic_energy(robot, rng):
    air = robot.air
    for _ in range(300):
        q = rng.uniform(-3.0, 3.0, 6)
        v = rng.normal(size=6) * rng.uniform(0.1, 10.0)
        before = air.kinetic_energy(q, v)
        after = air.kinetic_energy(q, robot.impact(q, v))
        assert after <= before * (1 + 1e-12) + 1e-15


def test_impact_equals_eq2_with_eq3(robot, rng):
    # Eq. (2) written out here with S of Eq. (3): Δq̇ = H⁻¹ Sᵀ (S H⁻¹ Sᵀ)⁻¹ Δv, Δv = −S q̇⁻.
    for q, v in _air_states(rng):
        Hinv = np.linalg.inv(robot.air.mass_matrix(q))
        dq = Hinv @ S_EQ3.T @ np.linalg.inv(S_EQ3 @ Hinv @ S_EQ3.T) @ (-S_EQ3 @ v)
        np.testing.assert_allclose(robot.impact(q, v), v + dq, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(robot.impact_velocity_change(q, v), dq, rtol=1e-9, atol=1e-9)


def test_impact_equals_pinocchio_impulse_dynamics(robot, rng):
    model, data = robot.air.model, robot.air.data
    for q, v in _air_states(rng):
        J = robot.air.frame_jacobian("foot_tip", q)
        expected = np.array(pin.impulseDynamics(model, data, q, v, J, 0.0, 0.0))
        scale = np.abs(v).max()
        np.testing.assert_allclose(robot.impact(q, v), expected, rtol=1e-9, atol=1e-10 * scale)
        # its impulse is ours too (same sign: the floor on the robot)
        np.testing.assert_allclose(
            robot.impact_impulse(q, v), np.array(data.impulse_c), rtol=1e-8, atol=1e-10
        )


def test_impact_keeps_joint_momenta_and_is_a_projection(robot, rng):
    # The impulse acts on q1, q2 only (Sᵀ P): the momenta of q3..q6, (H q̇)[2:], do not jump;
    # H (q̇⁺ − q̇⁻) = Sᵀ P; a second impact changes nothing.
    for q, v in _air_states(rng):
        H = robot.air.mass_matrix(q)
        after = robot.impact(q, v)
        np.testing.assert_allclose((H @ after)[2:], (H @ v)[2:], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(H @ (after - v), S_EQ3.T @ robot.impact_impulse(q, v), atol=1e-10)
        np.testing.assert_allclose(robot.impact(q, after), after, atol=1e-12)


def test_impact_of_resting_tip_changes_nothing(robot, rng):
    q, v = next(_air_states(rng))
    v[:2] = 0.0
    np.testing.assert_allclose(robot.impact(q, v), v, atol=1e-14)


def test_impact_outputs_do_not_share_memory(robot, rng):
    q, v = next(_air_states(rng))
    first, second = robot.impact(q, v), robot.impact(q, v)
    assert not np.shares_memory(first, second)
    assert not np.shares_memory(first, v) and not np.shares_memory(first, q)
    for buffer in (robot.air.data.M, robot.air.data.J, robot.air.data.dq_after, robot.air.data.impulse_c):
        assert not np.shares_memory(first, np.asarray(buffer))
    f1 = robot.ground_reaction(q[2:], v[2:], np.zeros(3))
    f2 = robot.ground_reaction(q[2:], v[2:], np.zeros(3))
    assert not np.shares_memory(f1, f2)
    assert not np.shares_memory(f1, np.asarray(robot.air.data.lambda_c))
    a1, g1 = robot.air_state(q[2:], v[2:])
    a2, g2 = robot.air_state(q[2:], v[2:])
    assert not np.shares_memory(a1, a2) and not np.shares_memory(g1, g2)
    for buffer in (robot.ground.data.ddq, robot.air.data.tau):
        assert not np.shares_memory(a1, np.asarray(buffer)) and not np.shares_memory(g1, np.asarray(buffer))


def test_air_state_from_ground_state():
    q, v = jumpbot_pin.Jumpbot.air_state([0.1, 0.2, 0.3, 0.4], [1, 2, 3, 4], pivot=(0.5, 0.0))
    np.testing.assert_array_equal(q, [0.5, 0.0, 0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(v, [0.0, 0.0, 1, 2, 3, 4])


def test_the_trunk_length_comes_from_the_trunk_top_frame_whatever_its_joint_is_called(tmp_path):
    from jumpbot_pin import DEFAULT_URDF, load

    text = DEFAULT_URDF.read_text().replace("trunk_top_fixed", "head_mount")
    path = tmp_path / "renamed.urdf"
    path.write_text(text)
    assert load(path).link_lengths["trunk"] == pytest.approx(0.370)

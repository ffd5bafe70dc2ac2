"""The COG/trunk task solver and the centroidal balance gains."""

from __future__ import annotations

import numpy as np
import pytest

from jumpbot_pin import InvalidArgumentError
from jumpbot_pin.dynamics.task_space import GroundTaskSolver, balance_gains


def test_solution_realises_the_tasks_and_needs_no_hinge_torque(robot, rng):
    solver = GroundTaskSolver(robot.ground.model)
    for _ in range(10):
        q = np.array([0.4, -1.2, 2.0, -1.6]) + 0.2 * rng.standard_normal(4)
        v = rng.standard_normal(4)
        com_acc = rng.standard_normal(2)
        trunk_acc = float(rng.standard_normal())
        acc = solver.accelerations(q, v, com_acc, trunk_acc)
        forces = robot.ground.inverse_dynamics(q, v, acc)
        assert abs(forces[0]) < 1e-9
        q_air, v_air = robot.air_state(q, v)
        np.testing.assert_allclose(
            robot.air.com_acceleration(q_air, v_air, np.r_[0, 0, acc]), com_acc, atol=1e-9
        )
        assert acc.sum() == pytest.approx(trunk_acc, abs=1e-9)


def test_state_matches_the_model_api(robot):
    solver = GroundTaskSolver(robot.ground.model)
    q, v = np.array([0.4, -1.2, 2.0, -1.6]), np.array([0.3, -1.0, 0.5, 0.2])
    state = solver.state(q, v)
    np.testing.assert_allclose(state.com, robot.ground.com(q), atol=1e-14)
    np.testing.assert_allclose(state.com_velocity, robot.ground.com_jacobian(q) @ v, atol=1e-14)
    assert state.angular_momentum == pytest.approx(robot.ground.centroidal_angular_momentum(q, v), abs=1e-14)


@pytest.mark.parametrize("omega2", [5.0, 30.0, 100.0])
def test_balance_gains_place_the_poles(omega2):
    poles = (-4.0, -6.0, -9.0)
    k1, k2, k3 = balance_gains(poles, omega2)
    # State (x, ẋ, ℓ): ẍ = u, ℓ̇ = u − ω² x, u = −k1 x − k2 ẋ − k3 ℓ.
    closed = np.array([[0.0, 1.0, 0.0], [-k1, -k2, -k3], [-omega2 - k1, -k2, -k3]])
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(closed).real), np.sort(poles), rtol=1e-8)


def test_balance_gains_reject_unstable_poles():
    with pytest.raises(InvalidArgumentError):
        balance_gains((-1.0, 2.0, -3.0), 10.0)


def test_solve_gives_the_torques_of_eq9_for_its_accelerations(robot, rng):
    from jumpbot_pin import partition

    solver = GroundTaskSolver(robot.ground.model)
    for _ in range(5):
        q = np.array([0.4, -1.2, 2.0, -1.6]) + 0.2 * rng.standard_normal(4)
        v = rng.standard_normal(4)
        acc, tau = solver.solve(q, v, rng.standard_normal(2), float(rng.standard_normal()))
        H_new, C_new, g_new = partition(
            robot.ground.mass_matrix(q), robot.ground.coriolis(q, v), robot.ground.gravity(q), 1
        )
        np.testing.assert_allclose(tau[1:], H_new @ acc[1:] + C_new + g_new, atol=1e-9)
        assert abs(tau[0]) < 1e-9

"""Reference implementations the tests hold the library against (direct transcriptions, other algorithms)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from jumpbot_pin import Jumpbot, partition
from jumpbot_pin.dynamics import pad_ground_state


def computed_torque(H, C, g, n_passive: int, q2, v2, q2d, v2d, a2d, kp: float, kd: float) -> np.ndarray:
    """Eqs. (9)-(10) transcribed: τ2c = H_new (q̈2d + kp (q2d − q2) + kd (q̇2d − q̇2)) + C_new + g_new."""
    H_new, C_new, g_new = partition(H, C, g, n_passive)
    a2c = np.asarray(a2d) + kp * (np.asarray(q2d) - q2) + kd * (np.asarray(v2d) - v2)
    return H_new @ a2c + C_new + g_new


def ground_dynamics(robot: Jumpbot, q, v, tau) -> tuple[np.ndarray, np.ndarray]:
    """Ground acceleration (4,) by ABA on the 4-DOF model and the reaction (2,) N by RNEA on the air model."""
    q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
    full = np.zeros(4)
    full[1:] = tau
    acc = pin.aba(robot.ground.model, robot.ground.model.createData(), q, v, full)
    fx, fz = robot.contact().reaction(q, v, acc)
    return acc, np.array([fx, fz])


def constrained_acceleration(robot: Jumpbot, q, v, tau) -> np.ndarray:
    """Air-model acceleration (6,) with the tip held on the floor (pin.forwardDynamics with the tip rows)."""
    q_air, v_air = pad_ground_state(np.asarray(q, float), np.asarray(v, float), (0.0, 0.0))
    return robot.contact().constrained_dynamics(q_air, v_air, np.asarray(tau, float))[0]

"""Accelerations of the ground model that realise COG and trunk tasks while respecting the passive tip hinge.

On the ground the foot tip is an unactuated hinge, so any motion must satisfy the first row of Eq. (5)
with τ1 = 0. Given desired COG accelerations (ẍ_c, z̈_c) and a desired trunk angular acceleration θ̈_trunk,
the four ground accelerations q̈ = (q̈3 … q̈6) solve the square system

    [ H[0, :] ]        [ −(C1 + g1)            ]    passive hinge: τ1 = 0           (Eq. 5, first row)
    [ J_c,x   ] q̈  =   [ ẍ_c* − (J̇_c q̇)_x      ]    COG forward acceleration
    [ J_c,z   ]        [ z̈_c* − (J̇_c q̇)_z      ]    COG vertical acceleration
    [ 1 1 1 1 ]        [ θ̈_trunk*               ]    trunk angle θ_trunk = q3+q4+q5+q6

The actuated part q̈2 = q̈[1:] is the control acceleration of Eq. (9); q̈[0] is then what Eq. (6) gives.

Centroidal balance on a point foot. With the tip at x_p, x = x_c − x_p, L the angular momentum about the
COG (counter-clockwise, kg m²/s) and ℓ = L / (M z_c), the centroidal dynamics of the planar robot are

    L̇ = M z_c ẍ_c − M (z̈_c + g) x          (moment of the ground reaction about the COG)

so ẍ_c acts on x, ẋ and ℓ alike (ℓ̇ = ẍ − ω² x, ω² = (g + z̈_c)/z_c). The law ẍ* = −k1 x − k2 ẋ − k3 ℓ with
k1 = a1, k3 = −a0/ω², k2 = a2 − k3 puts the poles of (x, ẋ, ℓ) at the roots of s³ + a2 s² + a1 s + a0
(characteristic polynomial s³ + (k2 + k3) s² + k1 s − k3 ω²). Driving x, ẋ and L to zero keeps the COG above
the tip, the ZMP at the tip and the body from spinning (see the notes on the jump's mechanics).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesv as _dgesv

from ..errors import InvalidArgumentError

__all__ = [
    "GroundTaskState",
    "GroundTaskSolver",
    "balance_gains",
    "characteristic_polynomial",
    "gains_from_polynomial",
]


@dataclass(frozen=True)
class GroundTaskState:
    """Task quantities of a ground state (world frame, tip at the origin of the ground model).

    Attributes:
        com: (2,) COG (x, z) relative to the tip, m. com_velocity: (2,) m/s.
        angular_momentum: about the COG, counter-clockwise, kg m²/s.
        trunk_angle: θ_trunk = q3 + q4 + q5 + q6, rad; trunk_rate: rad/s.
    """

    com: np.ndarray
    com_velocity: np.ndarray
    angular_momentum: float
    trunk_angle: float
    trunk_rate: float


def balance_gains(poles, omega2: float) -> tuple[float, float, float]:
    """Gains (k1, k2, k3) of ẍ* = −k1 x − k2 ẋ − k3 ℓ placing the (x, ẋ, ℓ) poles at ``poles`` (1/s, < 0).

    Args:
        poles: three negative real numbers, 1/s.
        omega2: ω² = (g + z̈_c)/z_c, 1/s² (positive).
    """
    p = np.asarray(poles, dtype=float)
    if p.shape != (3,) or not np.all(p < 0):
        raise InvalidArgumentError("poles", "expected three negative numbers (1/s)", poles)
    if not omega2 > 0:
        raise InvalidArgumentError("omega2", "expected a positive number (1/s^2)", omega2)
    return gains_from_polynomial(characteristic_polynomial(p), omega2)


def characteristic_polynomial(poles) -> tuple[float, float, float]:
    """(a2, a1, a0) of s³ + a2 s² + a1 s + a0 = Π (s − p_i), for three poles (1/s)."""
    _, a2, a1, a0 = np.poly(np.asarray(poles, dtype=float))
    return float(a2), float(a1), float(a0)


def gains_from_polynomial(
    coefficients: tuple[float, float, float], omega2: float
) -> tuple[float, float, float]:
    """(k1, k2, k3) of the balance law for the characteristic polynomial ``coefficients`` = (a2, a1, a0)."""
    a2, a1, a0 = coefficients
    k3 = -a0 / omega2
    return a1, a2 - k3, k3


class GroundTaskSolver:
    """Solves the 4 x 4 system above on the ground model; owns its own Pinocchio data.

    Args:
        model: the 4-DOF ground ``pin.Model`` (``robot.ground.model``); q = (q3 … q6) with the tip at the
            origin.
    """

    def __init__(self, model: pin.Model) -> None:
        if model.nv != 4:
            raise InvalidArgumentError(
                "model", f"expected the 4-DOF ground model, got nv = {model.nv}", model
            )
        self.model = model
        self.data = model.createData()
        self.mass = float(sum(i.mass for i in model.inertias))
        self.gravity = float(-model.gravity.linear[2])
        self._zeros = np.zeros(4)
        self._lhs = np.empty((4, 4))
        self._lhs[3] = 1.0
        self._rhs = np.empty(4)

    def state(self, q: np.ndarray, v: np.ndarray) -> GroundTaskState:
        """Task quantities at (q, v); see :class:`GroundTaskState`."""
        x, z, vx, vz, momentum, angle, rate = self.state_values(q, v)
        return GroundTaskState(
            com=np.array([x, z]),
            com_velocity=np.array([vx, vz]),
            angular_momentum=momentum,
            trunk_angle=angle,
            trunk_rate=rate,
        )

    def state_values(self, q: np.ndarray, v: np.ndarray) -> tuple[float, ...]:
        """(x_c, z_c, ẋ_c, ż_c, L, θ_trunk, θ̇_trunk) as Python floats (the fast form of :meth:`state`)."""
        model, data = self.model, self.data
        pin.centerOfMass(model, data, q, v, False)
        com, vcom = data.com[0], data.vcom[0]
        hg = pin.computeCentroidalMomentum(model, data, q, v)
        qs, vs = q.tolist(), v.tolist()
        return (
            float(com[0]),
            float(com[2]),
            float(vcom[0]),
            float(vcom[2]),
            -float(hg.angular[1]),
            qs[0] + qs[1] + qs[2] + qs[3],
            vs[0] + vs[1] + vs[2] + vs[3],
        )

    def accelerations(
        self, q: np.ndarray, v: np.ndarray, com_acc: np.ndarray, trunk_acc: float
    ) -> np.ndarray:
        """Ground accelerations q̈ (4,) for the desired COG acceleration (2,) m/s² and trunk one, rad/s².

        Raises:
            InvalidArgumentError: the task system is singular at this configuration.
        """
        return self.solve(q, v, com_acc, trunk_acc)[0]

    def solve(self, q: np.ndarray, v: np.ndarray, com_acc, trunk_acc: float) -> tuple[np.ndarray, np.ndarray]:
        """(q̈ (4,), τ (4,)): the task accelerations and the generalized forces H q̈ + C + g they need.

        τ[0], the hinge torque, is zero to round-off; τ[1:] are the motor torques, which equal Eq. (9)
        with q̈2c = q̈[1:] because q̈[0] satisfies Eq. (6) (tested).

        Raises:
            InvalidArgumentError: the task system is singular at this configuration.
        """
        model, data = self.model, self.data
        lhs, rhs = self._lhs, self._rhs
        H = pin.crba(model, data, q)
        bias = pin.nonLinearEffects(model, data, q, v)
        jac = pin.jacobianCenterOfMass(model, data, q, False)
        pin.centerOfMass(model, data, q, v, self._zeros, False)
        drift = data.acom[0]
        lhs[0] = H[0]
        lhs[1] = jac[0]
        lhs[2] = jac[2]
        rhs[0] = -bias[0]
        rhs[1] = com_acc[0] - drift[0]
        rhs[2] = com_acc[1] - drift[2]
        rhs[3] = trunk_acc
        _, _, acc, info = _dgesv(lhs, rhs)  # LAPACK directly: a third of np.linalg.solve's overhead
        if info != 0:
            raise InvalidArgumentError("q", "COG/trunk task system is singular at this configuration", q)
        return acc, H @ acc + bias

"""Standing on the whole foot: the computed-torque law with the foot flat on the floor (no passive DOF).

With the tip and the heel both held, the foot is fixed: q1, q2, q3 are constant and the three actuated joints
are the whole of the motion. Eq. (9) then has no passive part (H_new = H22, C_new = C2, g_new = g2):

    τ = H22 q̈2c + C2 + g2 = RNEA(q, q̇, (0, 0, 0, q̈2c))[3:]

and the control accelerations q̈2c realise three tasks exactly, the COG (x, z) and the trunk angle
θ_trunk = q3 + q4 + q5 + q6 (all in the world frame, m, rad):

    [ J_c,x[3:] ]            [ ẍ_c* − (J̇_c q̇)_x ]
    [ J_c,z[3:] ]  q̈2c  =    [ z̈_c* − (J̇_c q̇)_z ]
    [ 1  1  1   ]            [ θ̈_trunk*          ]

The floor supplies whatever keeps the foot fixed; the ZMP stays inside the foot as long as the COG moves
gently over it (the ZMP is x_c − z_c ẍ_c / (z̈_c + g) for L̇ = 0).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InvalidArgumentError

__all__ = ["FlatFootLaw"]


class FlatFootLaw:
    """COG and trunk tasks on the flat foot (see the module); owns its own data on the air model.

    Args:
        air_model: the 6-DOF air ``pin.Model``.
    """

    def __init__(self, air_model: pin.Model) -> None:
        self.model = air_model
        self.data = air_model.createData()
        self._acc = np.zeros(6)
        self._zero = np.zeros(6)

    def state_values(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float, float, float, float, float]:
        """(x_c, z_c, ẋ_c, ż_c, θ_trunk, θ̇_trunk) in the world frame (m, m/s, rad, rad/s)."""
        pin.centerOfMass(self.model, self.data, q, v, False)
        com, vcom = self.data.com[0], self.data.vcom[0]
        return (
            float(com[0]),
            float(com[2]),
            float(vcom[0]),
            float(vcom[2]),
            float(q[2] + q[3] + q[4] + q[5]),
            float(v[2] + v[3] + v[4] + v[5]),
        )

    def accelerations(self, q: np.ndarray, v: np.ndarray, com_acc, trunk_acc: float) -> np.ndarray:
        """q̈ (6,) (the foot's three zero) realising the COG acceleration (2,) m/s² and the trunk's, rad/s².

        Raises:
            InvalidArgumentError: the task system is singular (a straight leg under the COG).
        """
        model, data = self.model, self.data
        jac = pin.jacobianCenterOfMass(model, data, q, False)
        pin.centerOfMass(model, data, q, v, self._zero, False)
        drift = data.acom[0]
        lhs = np.vstack((jac[0, 3:], jac[2, 3:], np.ones(3)))
        rhs = np.array([com_acc[0] - drift[0], com_acc[1] - drift[2], trunk_acc])
        try:
            acc = np.linalg.solve(lhs, rhs)
        except np.linalg.LinAlgError:
            raise InvalidArgumentError("q", "the flat-foot task system is singular here", q) from None
        full = np.zeros(6)
        full[3:] = acc
        return full

    def zmp(self, q: np.ndarray, v: np.ndarray, acc: np.ndarray) -> float:
        """The ZMP's x (m) of the motion (q, q̇, q̈): x_c − (z_c ṗx − L̇)/(ṗz + M g) on the floor z = 0."""
        model, data = self.model, self.data
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, acc)
        mass = data.mass[0]
        c, dp = data.com[0], data.dhg.linear
        ldot = -float(data.dhg.angular[1])  # counter-clockwise seen from the right side (about −y)
        return float(c[0] - (c[2] * dp[0] - ldot) / (dp[2] + mass * -model.gravity.linear[2]))

    def torque(
        self,
        q: np.ndarray,
        v: np.ndarray,
        com_acc,
        trunk_acc: float,
        support: tuple[float, float] | None = None,
    ) -> np.ndarray:
        """Motor torques (3,) N m realising the COG acceleration (2,) m/s² and the trunk's, rad/s².

        ``support`` = (x_min, x_max), m: the ZMP is kept inside it — the ZMP is affine in ẍ_c for given
        z̈_c and θ̈_trunk, so when the asked ẍ_c would put it outside, ẍ_c is changed to put it on the edge
        (the COG task gives way so the foot stays flat).
        """
        acc = self.accelerations(q, v, com_acc, trunk_acc)
        if support is not None:
            low, high = support
            zmp = self.zmp(q, v, acc)
            if not low <= zmp <= high:
                shifted = self.accelerations(q, v, (com_acc[0] + 1.0, com_acc[1]), trunk_acc)
                slope = self.zmp(q, v, shifted) - zmp
                if slope != 0.0:
                    edge = min(max(zmp, low), high)
                    ax = com_acc[0] + (edge - zmp) / slope
                    acc = self.accelerations(q, v, (ax, com_acc[1]), trunk_acc)
        return pin.rnea(self.model, self.data, q, v, acc)[3:].copy()

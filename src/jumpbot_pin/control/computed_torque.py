"""The computed-torque law of Eqs. (9)-(10) for a model whose first coordinates are unactuated.

With the partitioned model of Eq. (8) (first ``n_passive`` coordinates unactuated):

    τ2c = H_new q̈2c + C_new + g_new,                 (9)
    q̈2c = q̈2d + Kp e + Kd ė,   e = q2d − q2,         (10)

so that the actuated joints follow q̈2 = q̈2c exactly (for an exact model), and the passive coordinates follow
through Eq. (6). Kp in 1/s², Kd in 1/s (they act on accelerations, not torques).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..checks import is_real
from ..errors import InvalidArgumentError

__all__ = ["TrackingGains", "PartitionedComputedTorque"]


@dataclass(frozen=True)
class TrackingGains:
    """Gains of Eq. (10): q̈2c = q̈2d + kp e + kd ė, kp in 1/s², kd in 1/s (defaults: ω = 30 rad/s, ζ = 1)."""

    kp: float = 900.0
    kd: float = 60.0

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value < 0:
                raise InvalidArgumentError(name, "expected a finite non-negative gain", value)


class PartitionedComputedTorque:
    """Eqs. (8)-(10) on one Pinocchio model, fast: one CRBA and one RNEA call per step.

    Instead of forming H_new, C_new and g_new, the same torque is obtained from RNEA: with
    r = RNEA(q, q̇, (0, q̈2c)) = H[:, 2] q̈2c + C + g, Eq. (6) gives q̈1 = −H11⁻¹ r1 and

        τ2c = r2 + H21 q̈1 = (H22 − H21 H11⁻¹ H12) q̈2c + (C2 + g2) − H21 H11⁻¹ (C1 + g1),

    which is Eq. (9) term by term (tested against a direct transcription).

    Args:
        model: the Pinocchio model (ground: 4 DOF; air: 6 DOF).
        n_passive: number of leading unactuated coordinates (ground 1, air 3).
    """

    def __init__(self, model: pin.Model, n_passive: int) -> None:
        self.model = model
        self.data = model.createData()
        self.n_passive = int(n_passive)
        self._acc = np.zeros(model.nv)

    def torque(self, q: np.ndarray, v: np.ndarray, a2c: np.ndarray) -> np.ndarray:
        """τ2c of Eq. (9) for the control acceleration ``a2c`` of the actuated coordinates; (m,)."""
        p = self.n_passive
        acc = self._acc
        acc[p:] = a2c
        H = pin.crba(self.model, self.data, q)
        r = pin.rnea(self.model, self.data, q, v, acc)
        if p == 1:
            return r[1:] - H[1:, 0] * (r[0] / H[0, 0])
        if p == 3 and H[0, 1] == 0.0 and H[0, 0] == H[1, 1]:
            # Planar floating base (x, z, θ): H11 = [[M, 0, a], [0, M, b], [a, b, I]], solved in closed form.
            m, a, b, inertia = H[0, 0], H[0, 2], H[1, 2], H[2, 2]
            r1, r2, r3 = r[0], r[1], r[2]
            x3 = (r3 - (a * r1 + b * r2) / m) / (inertia - (a * a + b * b) / m)
            x = np.array([(r1 - a * x3) / m, (r2 - b * x3) / m, x3])
            return r[3:] - H[3:, :3] @ x
        return r[p:] - H[p:, :p] @ np.linalg.solve(H[:p, :p], r[:p])

    def tracking_torque(self, q, v, q2d, v2d, a2d, gains: TrackingGains) -> np.ndarray:
        """τ2c of Eqs. (9)-(10) tracking (q2d, q̇2d, q̈2d) of the actuated coordinates."""
        p = self.n_passive
        return self.torque(q, v, a2d + gains.kp * (q2d - q[p:]) + gains.kd * (v2d - v[p:]))

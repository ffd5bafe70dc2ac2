"""The foot tip's contact with the floor: state padding, the ground reaction, and the impact of Eq. (2).

One :class:`TipContact` owns its own Pinocchio data on the air model, so a simulator, a planner and the
public API each use their own (none is shared between threads).

Ground state → air state (tip pinned at ``pivot``, at rest):

    q_air = (pivot_x, pivot_z, q3 … q6),   q̇_air = (0, 0, q̇3 … q̇6),   q̈_air = (0, 0, q̈3 … q̈6)

Ground reaction, the force of the floor on the foot tip (Fx, Fz) in N, world axes (Fz > 0 pushes up), two
ways that agree to round-off (tested):

    fast        F = (H q̈ + C + g)[0:2] of the air model at the padded state (RNEA), given q̈ of the ground
                model — the rigid-contact multiplier, because the tip rows of the air model carry no motor;
    constrained ``pin.forwardDynamics`` with the tip held by a two-row contact (x, z), F = λ.

Plastic impact at touchdown, Eq. (2) with S of Eq. (3) (the tip's (x, z) Jacobian rows):

    Δq̇ = H⁻¹ Sᵀ (S H⁻¹ Sᵀ)⁻¹ Δv,   Δv = −S q̇⁻,   impulse P = (S H⁻¹ Sᵀ)⁻¹ Δv,   H Δq̇ = Sᵀ P.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["TipContact", "metric_projection", "pad_ground_state"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_XZ = [0, 2]


def metric_projection(minv: np.ndarray, rows: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v⁺ (n,), λ (m,)): v (n,) projected onto J v = 0 in the mass metric, and the impulse that does it.

    v⁺ = v − M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ J v (minv = M⁻¹ (n, n), J = ``rows`` (m, n) independent),
    λ = −(J M⁻¹ Jᵀ)⁻¹ J v: the plastic impact of the rows J, the velocity nearest v in kinetic energy on the
    constraints. It never raises the kinetic energy: ½ v⁺ᵀ M v⁺ = ½ vᵀ M v − ½ (J v)ᵀ (J M⁻¹ Jᵀ)⁻¹ (J v).
    (Zeroing coordinates one at a time instead can raise it.)
    """
    if len(rows) == 0:
        return v.copy(), np.zeros(0)
    minv_jt = minv @ rows.T
    delassus = rows @ minv_jt
    rate = rows @ v
    try:
        lam = np.linalg.solve(delassus, -rate)
    except np.linalg.LinAlgError:
        lam = -np.linalg.lstsq(delassus, rate, rcond=None)[0]
    return v + minv_jt @ lam, lam


def pad_ground_state(q_ground: np.ndarray, v_ground: np.ndarray, pivot) -> tuple[np.ndarray, np.ndarray]:
    """Fresh air-model state (q (6,), v (6,)) of a ground state ((4,), (4,)), the tip at rest at ``pivot``."""
    q = np.empty(6)
    q[:2] = pivot
    q[2:] = q_ground
    v = np.zeros(6)
    v[2:] = v_ground
    return q, v


class TipContact:
    """Ground reaction and impact of the foot tip, on the air model, with this object's own data.

    Args:
        air_model: the 6-DOF air ``pin.Model``.
        actuated_indices: indices in v of the motor-driven coordinates (the order of τ).
    """

    def __init__(self, air_model: pin.Model, actuated_indices) -> None:
        self.model = air_model
        self.data = air_model.createData()
        self.tip = air_model.getFrameId("foot_tip")
        self.actuated_indices = np.asarray(actuated_indices)
        self._q = np.zeros(6)
        self._v = np.zeros(6)
        self._a = np.zeros(6)
        self._zero = np.zeros(6)
        self._tau = np.zeros(6)

    def reaction(
        self, q_ground: np.ndarray, v_ground: np.ndarray, a_ground: np.ndarray
    ) -> tuple[float, float]:
        """(Fx, Fz) in N for the ground state (q, q̇) (4,) moving with q̈ (4,): RNEA on the padded state.

        The tip position does not change the force, so the tip is taken at the origin.
        """
        q, v, a = self._q, self._v, self._a
        q[2:] = q_ground
        v[2:] = v_ground
        a[2:] = a_ground
        force = pin.rnea(self.model, self.data, q, v, a)
        return float(force[0]), float(force[1])

    def constrained_dynamics(self, q_air, v_air, tau) -> tuple[np.ndarray, np.ndarray]:
        """(q̈ (6,), F (2,)): air-model acceleration with the tip held (its first two entries 0) and λ.

        ``pin.forwardDynamics(…, J, γ)`` with the tip's (x, z) Jacobian rows J and drift γ = J̇ q̇.
        """
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q_air, v_air, self._zero)
        drift = pin.getFrameClassicalAcceleration(model, data, self.tip, _LWA).linear[_XZ]
        jac = pin.computeFrameJacobian(model, data, q_air, self.tip, _LWA)[_XZ]
        full = self._tau
        full[self.actuated_indices] = tau
        acc = pin.forwardDynamics(model, data, q_air, v_air, full, jac, drift, 0.0)
        return acc, np.array(data.lambda_c)

    def impact(self, q_air: np.ndarray, v_air: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Δq̇ (6,), P (2,)) of Eq. (2) at a plastic touchdown; q_air, v_air (6,) just before it.

        H⁻¹ comes from ``pin.computeMinverse``; the 2 x 2 system S H⁻¹ Sᵀ P = Δv is solved in closed form.
        """
        model, data = self.model, self.data
        Hinv = pin.computeMinverse(model, data, q_air)
        S = pin.computeFrameJacobian(model, data, q_air, self.tip, _LWA)[_XZ]
        Hinv_St = Hinv @ S.T
        (a, b), (c, d) = (S @ Hinv_St).tolist()
        dvx, dvz = (-(S @ v_air)).tolist()
        det = a * d - b * c
        impulse = np.array([(d * dvx - b * dvz) / det, (a * dvz - c * dvx) / det])
        return Hinv_St @ impulse, impulse

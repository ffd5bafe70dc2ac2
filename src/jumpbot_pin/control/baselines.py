"""Baseline controllers to compare Eqs. (9)-(10) against: a plain joint PD."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidArgumentError
from .computed_torque import TrackingGains

__all__ = ["JointPD"]


class JointPD:
    """Plain joint PD on the actuated joints, τ = Kp (q2d − q2) + Kd (q̇2d − q̇2): the baseline of Eq. (10).

    Sampled at rate 1/Δt, the damping of a joint whose effective inertia is I stays stable only while
    Kd Δt / I < 2; in the air the ankle drives only the light foot (I ≈ 1.2e-3 kg m²), so at 1 kHz keep
    Kd below about 2.4 N m s/rad there (the default is 1.5); on the ground larger gains are fine.

    Args:
        reference: callable t → (q2d (3,), q̇2d (3,)), rad, rad/s.
        kp: N m/rad. kd: N m s/rad.
    """

    def __init__(self, reference, kp: float = 60.0, kd: float = 1.5) -> None:
        if not callable(reference):
            raise InvalidArgumentError("reference", "expected a callable t -> (q2d, v2d)", reference)
        gains = TrackingGains(kp=kp, kd=kd)  # the same checks: finite, non-negative
        self.reference = reference
        self.kp = float(gains.kp)
        self.kd = float(gains.kd)

    def __call__(self, t: float, phase: str, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torques (3,) N m at time t for the air-coordinate state (q, v) (the phase is ignored)."""
        q2d, v2d = self.reference(t)
        return self.kp * (q2d - q[3:]) + self.kd * (v2d - v[3:])

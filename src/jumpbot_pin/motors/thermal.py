"""Two-node thermal model of a motor: winding and housing, heated by the copper loss R i².

With temperatures above ambient ϑ_w (winding) and ϑ_h (housing), thermal resistances R_wh (winding to
housing) and R_ha (housing to ambient) and heat capacities C_w = τ_w / R_wh, C_h = τ_m / R_ha (from the
datasheet's winding and motor time constants τ_w, τ_m):

    C_w ϑ̇_w = P − (ϑ_w − ϑ_h) / R_wh
    C_h ϑ̇_h = (ϑ_w − ϑ_h) / R_wh − ϑ_h / R_ha

a linear system ẋ = A x + b P. With P held over each interval of the log, each interval is integrated
exactly: x(t + h) = e^{A h} x(t) + A⁻¹ (e^{A h} − I) b P. At steady state ϑ_w = P (R_wh + R_ha).
"""

from __future__ import annotations

import numpy as np

from .parameters import DCMotor

__all__ = ["ThermalModel"]


class ThermalModel:
    """The two-node model of one motor (see the module's equations)."""

    def __init__(self, motor: DCMotor) -> None:
        r_wh, r_ha = motor.thermal_resistance_winding_housing, motor.thermal_resistance_housing_ambient
        c_w = motor.thermal_time_constant_winding / r_wh
        c_h = motor.thermal_time_constant_motor / r_ha
        self.motor = motor
        self.A = np.array(
            [
                [-1.0 / (r_wh * c_w), 1.0 / (r_wh * c_w)],
                [1.0 / (r_wh * c_h), -(1.0 / r_wh + 1.0 / r_ha) / c_h],
            ]
        )
        self.b = np.array([1.0 / c_w, 0.0])
        # A = V diag(λ) V⁻¹ (real, distinct, negative eigenvalues): e^{A h} = V diag(e^{λ h}) V⁻¹
        self._eigenvalues, self._vectors = np.linalg.eig(self.A)
        self._inverse = np.linalg.inv(self._vectors)

    def transition(self, h: float) -> np.ndarray:
        """e^{A h} (2, 2) for a step of h s."""
        return (self._vectors * np.exp(self._eigenvalues * h)) @ self._inverse

    def rise(self, t: np.ndarray, loss: np.ndarray, start=(0.0, 0.0)) -> np.ndarray:
        """Temperature rises (ϑ_w, ϑ_h) (N, 2) K at the log times t (N,), s.

        ``loss`` (N,) W is held from each time to the next; ``start``: the rises at t[0].
        """
        t = np.asarray(t, dtype=float)
        loss = np.asarray(loss, dtype=float)
        out = np.empty((len(t), 2))
        x = np.array(start, dtype=float)
        a_inv_b = np.linalg.solve(self.A, self.b)
        cache: dict[float, np.ndarray] = {}
        for k in range(len(t)):
            out[k] = x
            if k + 1 == len(t):
                break
            h = float(t[k + 1] - t[k])
            if h <= 0.0:
                continue
            step = cache.get(h)
            if step is None:
                step = cache[h] = self.transition(h)
            x = step @ x + (step - np.eye(2)) @ a_inv_b * loss[k]
        return out

    def time_to_reach(self, rise: float, loss: float, start=(0.0, 0.0)) -> float:
        """Time (s) until the winding rise reaches ``rise`` K at constant ``loss`` W from ``start`` (or inf).

        The winding's rise may dip first (a hot winding on a cool housing) but crosses ``rise`` once on its
        way to the steady value; found by doubling, then bisection. With R at 25 °C (see the envelope), hot
        windings reach it sooner than this says.
        """
        x0 = np.array(start, dtype=float)
        if x0[0] >= rise:
            return 0.0
        if self.steady_rise(loss) <= rise:
            return float("inf")
        a_inv_b = np.linalg.solve(self.A, self.b)

        def winding(t: float) -> float:
            step = self.transition(t)
            return float((step @ x0 + (step - np.eye(2)) @ a_inv_b * loss)[0])

        low, high = 0.0, 1.0
        while winding(high) < rise:
            low, high = high, 2.0 * high
        for _ in range(60):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if winding(mid) < rise else (low, mid)
        return high

    def steady_rise(self, loss: float) -> float:
        """Winding rise at constant loss P, K: P (R_wh + R_ha)."""
        m = self.motor
        return loss * (m.thermal_resistance_winding_housing + m.thermal_resistance_housing_ambient)

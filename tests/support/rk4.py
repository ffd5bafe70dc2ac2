"""A plain NumPy classical Runge–Kutta integrator: the independent reference the optimiser's tests use."""

from __future__ import annotations

import numpy as np


def rk4(rhs, x: np.ndarray, h: float, substeps: int) -> np.ndarray:
    """``substeps`` classical RK4 steps of ẋ = rhs(x) over h (NumPy)."""
    dt = h / substeps
    for _ in range(substeps):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * dt * k1)
        k3 = rhs(x + 0.5 * dt * k2)
        k4 = rhs(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x

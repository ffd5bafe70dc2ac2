"""Finite-difference references: Jacobians by central differences, C(q, q̇) from Christoffel symbols of H."""

from __future__ import annotations

import numpy as np

#: Central-difference step, in the units of q (m or rad).
STEP = 1e-6


def fd_jacobian(fun, q: np.ndarray, step: float = STEP) -> np.ndarray:
    """Central-difference Jacobian of fun: R^n -> R^(m...) at q, shape (m..., n)."""
    columns = []
    for k in range(q.size):
        dq = np.zeros_like(q)
        dq[k] = step
        columns.append((np.asarray(fun(q + dq)) - np.asarray(fun(q - dq))) / (2 * step))
    return np.stack(columns, axis=-1)


def christoffel_coriolis(mass_matrix, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C_i = Σ_jk (∂H_ij/∂q_k − ½ ∂H_jk/∂q_i) v_j v_k with ∂H from central differences of ``mass_matrix``."""
    dH = fd_jacobian(mass_matrix, q)  # dH[i, j, k] = ∂H_ij / ∂q_k
    return np.einsum("ijk,j,k->i", dH, v, v) - 0.5 * np.einsum("jki,j,k->i", dH, v, v)

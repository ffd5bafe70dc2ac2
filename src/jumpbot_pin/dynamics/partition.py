"""Partitioned dynamics of a robot whose first joints are unactuated (Eqs. 4-8 of the paper).

Split Eq. (1) into the passive coordinates q1 (first ``n_passive``) and the actuated ones q2:

    [H11 H12] [q̈1]   [C1]   [g1]   [ 0 ]
    [H21 H22] [q̈2] + [C2] + [g2] = [τ2]                                  (4), (5)

Eliminating q̈1 = −H11⁻¹ (H12 q̈2 + C1 + g1)                               (6)
gives a model of the actuated coordinates alone,

    H_new q̈2 + C_new + g_new = τ2,                                        (8)
    H_new = H22 − H21 H11⁻¹ H12,  C_new = C2 − H21 H11⁻¹ C1,  g_new = g2 − H21 H11⁻¹ g1.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from ..checks import as_real_array, as_vector, finite_result
from ..errors import InvalidArgumentError

__all__ = ["partition", "PartitionedDynamics", "passive_acceleration", "SYMMETRY_RTOL"]

#: Largest |H_ij − H_ji| accepted, relative to max |H|: round-off of any way of computing H (CRBA, RNEA
#: columns) is far below it, and a transposed or mistyped block far above.
SYMMETRY_RTOL = 1e-9


@dataclass(frozen=True)
class PartitionedDynamics:
    """The terms of Eq. (8) and what Eq. (6) needs.

    Attributes:
        H_new: (m, m) with m = n − n_passive. C_new, g_new: (m,).
        coupling: (n_passive, m) matrix H11⁻¹ H12.
        passive_bias: (n_passive,) vector H11⁻¹ (C1 + g1); then q̈1 = −coupling q̈2 − passive_bias (Eq. 6).
    """

    H_new: np.ndarray
    C_new: np.ndarray
    g_new: np.ndarray
    coupling: np.ndarray
    passive_bias: np.ndarray


def _split(H, C, g, n_passive):
    H = as_real_array(H, "H", "a real square matrix")
    C = as_real_array(C, "C", "a real vector")
    g = as_real_array(g, "g", "a real vector")
    if H.ndim != 2 or H.shape[0] != H.shape[1]:
        raise InvalidArgumentError("H", f"expected a square matrix, got shape {H.shape}", H)
    n = H.shape[0]
    if C.shape != (n,):
        raise InvalidArgumentError("C", f"expected shape ({n},), got {C.shape}", C)
    if g.shape != (n,):
        raise InvalidArgumentError("g", f"expected shape ({n},), got {g.shape}", g)
    if not isinstance(n_passive, numbers.Integral) or isinstance(n_passive, bool) or not 0 < n_passive < n:
        raise InvalidArgumentError("n_passive", f"expected an integer between 1 and {n - 1}", n_passive)
    for name, value in (("H", H), ("C", C), ("g", g)):
        if not np.all(np.isfinite(value)):
            raise InvalidArgumentError(name, "non-finite entries", value)
    asymmetry = float(np.max(np.abs(H - H.T)))
    if asymmetry > SYMMETRY_RTOL * float(np.max(np.abs(H))):
        i, j = np.unravel_index(int(np.argmax(np.abs(H - H.T))), H.shape)
        raise InvalidArgumentError(
            "H",
            f"not symmetric: H[{i}, {j}] - H[{j}, {i}] = {H[i, j] - H[j, i]:.3g}, more than "
            f"SYMMETRY_RTOL = {SYMMETRY_RTOL:g} of its largest entry (an inertia matrix is symmetric)",
            H,
        )
    return H, C, g, int(n_passive)


def partition_terms(H, C, g, n_passive: int) -> PartitionedDynamics:
    """Eq. (8) with the pieces of Eq. (6); see :class:`PartitionedDynamics`.

    Raises:
        InvalidArgumentError: wrong shapes, non-finite entries, n_passive out of range, or H11 singular.
    """
    H, C, g, p = _split(H, C, g, n_passive)
    H11, H12 = H[:p, :p], H[:p, p:]
    H21, H22 = H[p:, :p], H[p:, p:]
    rhs = np.empty((p, H.shape[0] - p + 2))
    rhs[:, :-2] = H12
    rhs[:, -2] = C[:p]
    rhs[:, -1] = g[:p]
    try:
        with np.errstate(all="ignore"):  # overflow is reported below, naming the argument
            solved = np.linalg.solve(H11, rhs)
    except np.linalg.LinAlgError:
        raise InvalidArgumentError("H", "the passive block H11 is singular", H) from None
    coupling = solved[:, :-2]
    with np.errstate(all="ignore"):
        H_new = H22 - H21 @ coupling
        C_new = C[p:] - H21 @ solved[:, -2]
        g_new = g[p:] - H21 @ solved[:, -1]
    finite_result(np.concatenate((H_new.ravel(), C_new, g_new)), "Eq. (8)", H=H, C=C, g=g)
    return PartitionedDynamics(
        H_new=H_new, C_new=C_new, g_new=g_new, coupling=coupling, passive_bias=solved[:, -2] + solved[:, -1]
    )


def partition(H, C, g, n_passive: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(H_new, C_new, g_new) of Eq. (8) for a model whose first ``n_passive`` coordinates are unactuated.

    Args:
        H: (n, n) inertia matrix.
        C: (n,) Coriolis/centrifugal vector.
        g: (n,) gravity vector.
        n_passive: number of leading unactuated coordinates, 1 ≤ n_passive < n.

    Returns:
        H_new (m, m), C_new (m,), g_new (m,), m = n − n_passive: H_new q̈2 + C_new + g_new = τ2.
    """
    terms = partition_terms(H, C, g, n_passive)
    return terms.H_new, terms.C_new, terms.g_new


def passive_acceleration(H, C, g, n_passive: int, actuated_acceleration) -> np.ndarray:
    """q̈1 of Eq. (6) for the given actuated acceleration q̈2; (n_passive,)."""
    terms = partition_terms(H, C, g, n_passive)
    a2 = as_vector(actuated_acceleration, terms.H_new.shape[0], "actuated_acceleration")
    return -terms.coupling @ a2 - terms.passive_bias

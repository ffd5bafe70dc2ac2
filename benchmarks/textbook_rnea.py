"""A textbook recursive Newton–Euler algorithm for planar serial chains, in plain numpy.

This is how a robotics toolbox written in an interpreted language computes dynamics (e.g. Corke's
Robotics Toolbox, the paper's reference [4]): one RNEA for inverse dynamics, the inertia matrix column by
column from n RNEA calls (Walker & Orin, method 1), forward dynamics by solving H q̈ = τ − (C + g).

Planar vectors are (x, z) pairs; angles and moments are scalars about −y (counter-clockwise with x right,
z up). For planar vectors a × b = a_x b_z − a_z b_x, and ω × (ω × r) = −ω² r.

Outward recursion, link i (θ_i = Σ_{k≤i} q_k, u_i = (cos θ_i, sin θ_i), r_i = l_i u_i, c_i = c_i u_i):
    ω_i = ω_{i−1} + q̇_i,    α_i = α_{i−1} + q̈_i,
    a_{O,i} = a_{O,i−1} + α_{i−1} × r_{i−1} − ω_{i−1}² r_{i−1}        (a_{O,1} = −g, gravity as base
    a_{c,i} = a_{O,i} + α_i × c_i − ω_i² c_i                            acceleration)
Inward recursion (f_{n+1} = 0, n_{n+1} = 0):
    f_i = m_i a_{c,i} + f_{i+1}
    n_i = I_i α_i + c_i × m_i a_{c,i} + r_i × f_{i+1} + n_{i+1},       τ_i = n_i.
"""

from __future__ import annotations

import numpy as np

from .chains import DEFAULT_CHAIN, ChainParameters

__all__ = ["TextbookChain"]


class TextbookChain:
    """Dynamics of an n-link planar chain by the textbook RNEA (numpy, one Python loop per link).

    Args:
        n: number of links.
        params: link parameters (the same for every link).
    """

    def __init__(self, n: int, params: ChainParameters = DEFAULT_CHAIN) -> None:
        self.n = int(n)
        self.mass = np.full(n, params.mass)
        self.length = np.full(n, params.length)
        self.com = np.full(n, params.com)
        self.inertia = np.full(n, params.inertia_planar)
        self.gravity = np.array([0.0, -params.gravity])

    def rnea(self, q, v, a, gravity: bool = True) -> np.ndarray:
        """Joint torques τ = H(q) q̈ + C(q, q̇) + g(q), (n,), N m; without g if ``gravity`` is False."""
        n = self.n
        theta = np.cumsum(q)
        omega = np.cumsum(v)
        alpha = np.cumsum(a)
        u = np.stack((np.cos(theta), np.sin(theta)), axis=1)  # (n, 2) link directions
        acc_origin = -self.gravity if gravity else np.zeros(2)
        acc_com = np.empty((n, 2))
        for i in range(n):
            if i > 0:
                r = self.length[i - 1] * u[i - 1]
                acc_origin = acc_origin + alpha[i - 1] * np.array([-r[1], r[0]]) - omega[i - 1] ** 2 * r
            c = self.com[i] * u[i]
            acc_com[i] = acc_origin + alpha[i] * np.array([-c[1], c[0]]) - omega[i] ** 2 * c
        tau = np.empty(n)
        force = np.zeros(2)
        moment = 0.0
        for i in range(n - 1, -1, -1):
            ma = self.mass[i] * acc_com[i]
            c = self.com[i] * u[i]
            r = self.length[i] * u[i]
            moment = (
                self.inertia[i] * alpha[i]
                + (c[0] * ma[1] - c[1] * ma[0])
                + (r[0] * force[1] - r[1] * force[0])
                + moment
            )
            force = ma + force
            tau[i] = moment
        return tau

    def mass_matrix(self, q) -> np.ndarray:
        """H(q), (n, n), kg m²: column j is the RNEA torque for q̈ = e_j, q̇ = 0, no gravity."""
        q = np.asarray(q, dtype=float)
        zero = np.zeros(self.n)
        unit = np.eye(self.n)
        return np.column_stack([self.rnea(q, zero, unit[j], gravity=False) for j in range(self.n)])

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """τ = H q̈ + C + g by one RNEA, (n,), N m."""
        return self.rnea(np.asarray(q, dtype=float), np.asarray(v, dtype=float), np.asarray(a, dtype=float))

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """q̈ = H⁻¹ (τ − C − g), (n,), rad/s²: H from n RNEA calls, C + g from one, then a linear solve."""
        q = np.asarray(q, dtype=float)
        bias = self.rnea(q, np.asarray(v, dtype=float), np.zeros(self.n))
        return np.linalg.solve(self.mass_matrix(q), np.asarray(tau, dtype=float) - bias)

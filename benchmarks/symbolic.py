"""Closed-form equations of motion of an n-link planar chain, derived with sympy and lambdified.

This is the SD/FAST route of the paper (Section 2.3): derive the equations once, symbolically, then
evaluate generated code. The derivation is Lagrange's, in the absolute link angles θ_a = q_1 + … + q_a
(θ = S q, S lower-triangular ones), where the terms stay compact:

    M(θ) = Σ_i m_i J_v,iᵀ J_v,i + I_i J_ω,iᵀ J_ω,i,   J_v,i[:, a] = w_ia (−sin θ_a, cos θ_a),
           w_ia = l (a < i), c (a = i), 0 (a > i); the products sin θ_a sin θ_b + cos θ_a cos θ_b are
           simplified to cos(θ_a − θ_b);
    C_a(θ, θ̇) = Σ_bc Γ_abc θ̇_b θ̇_c,  Γ_abc = ½ (∂M_ab/∂θ_c + ∂M_ac/∂θ_b − ∂M_bc/∂θ_a)  (Christoffel);
    g_a(θ) = ∂V/∂θ_a,  V = Σ_i m_i g z_i.

In joint coordinates (θ̇ = S q̇, θ̈ = S q̈, τ = Sᵀ Q): H(q) = Sᵀ M S, C + g = Sᵀ (C + g)(θ = S q). The joint
expressions are lambdified with common-subexpression elimination to the ``math`` module (scalar code, the
fastest sympy backend for small arrays). Forward dynamics: one generated call gives H and C + g, then a
linear solve.

Derivations are cached per (n, parameters) within a process; :attr:`SymbolicChain.derivation_time` and
:attr:`SymbolicChain.lambdify_time` report what building each one cost (s).
"""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np
import sympy as sp

from .chains import DEFAULT_CHAIN, ChainParameters

__all__ = ["SymbolicChain", "symbolic_chain", "derive_chain_equations"]


def derive_chain_equations(n: int, params: ChainParameters = DEFAULT_CHAIN):
    """Symbolic H(q) (n x n) and C(q, q̇) + g(q) (n,) of the n-link chain, in joint coordinates.

    Returns:
        (q, v, H, bias): tuples of the q and q̇ symbols, the sympy Matrix H and the sympy Matrix C + g.
    """
    m, l, c, inertia, grav = (
        sp.nsimplify(params.mass),
        sp.nsimplify(params.length),
        sp.nsimplify(params.com),
        sp.nsimplify(params.inertia_planar),
        sp.nsimplify(params.gravity),
    )
    th = sp.symbols(f"theta1:{n + 1}")
    w = sp.symbols(f"omega1:{n + 1}")
    # M(θ): Σ_i m J_vᵀ J_v + I J_ωᵀ J_ω, entry (a, b) = Σ_i m w_ia w_ib cos(θ_a − θ_b) + δ_ab I.
    mass = sp.zeros(n, n)
    for i in range(n):
        weights = [l] * i + [c]  # w_ia for a = 0..i
        jv = sp.Matrix([[-weights[a] * sp.sin(th[a]) for a in range(i + 1)] + [0] * (n - i - 1),
                        [weights[a] * sp.cos(th[a]) for a in range(i + 1)] + [0] * (n - i - 1)])
        jw = sp.zeros(1, n)
        jw[i] = 1  # link i turns at θ̇_i in absolute angles
        mass += m * (jv.T * jv) + inertia * (jw.T * jw)
    # trig simplification, entry by entry and exact: sin θa sin θb + cos θa cos θb -> cos(θa − θb)
    # (the diagonal: sin² + cos² -> 1); anything else left over must be a constant (the rotational inertia)
    for a in range(n):
        for b in range(a, n):
            entry = sp.expand(mass[a, b])
            cos_cos = sp.cos(th[a]) * sp.cos(th[b])
            coeff = entry.coeff(cos_cos)
            residual = sp.expand(entry - coeff * (cos_cos + sp.sin(th[a]) * sp.sin(th[b])))
            if residual.free_symbols:
                raise ArithmeticError(f"unexpected form of M[{a},{b}]: {entry}")
            mass[a, b] = mass[b, a] = coeff * sp.cos(th[a] - th[b]) + residual
    # Christoffel symbols: C_a = Σ_bc Γ_abc ω_b ω_c
    dmass = [mass.diff(th[k]) for k in range(n)]
    cor = sp.zeros(n, 1)
    for a in range(n):
        total = 0
        for b in range(n):
            for k in range(n):
                gamma = (dmass[k][a, b] + dmass[b][a, k] - dmass[a][b, k]) / 2
                if gamma != 0:
                    total += gamma * w[b] * w[k]
        cor[a] = sp.expand(total)
    # gravity: V = Σ_i m g z_i, z_i = Σ_{a<i} l sin θ_a + c sin θ_i
    potential = sum(m * grav * (sum(l * sp.sin(th[a]) for a in range(i)) + c * sp.sin(th[i])) for i in range(n))
    grav_vec = sp.Matrix([sp.diff(potential, th[a]) for a in range(n)])
    # to joint coordinates
    q = sp.symbols(f"q1:{n + 1}")
    v = sp.symbols(f"qd1:{n + 1}")
    select = sp.Matrix(n, n, lambda i, j: 1 if j <= i else 0)
    to_joint = {th[a]: sum(q[: a + 1]) for a in range(n)} | {w[a]: sum(v[: a + 1]) for a in range(n)}
    h_joint = (select.T * mass.xreplace(to_joint) * select).applyfunc(sp.expand)
    bias = select.T * (cor + grav_vec).xreplace(to_joint)
    return q, v, h_joint, bias


class SymbolicChain:
    """Lambdified closed-form dynamics of the n-link chain (see the module docstring).

    Attributes:
        n: number of links.
        derivation_time: s spent deriving the symbolic equations.
        lambdify_time: s spent generating (cse + lambdify) the numeric functions.
    """

    def __init__(self, n: int, params: ChainParameters = DEFAULT_CHAIN) -> None:
        self.n = int(n)
        start = time.perf_counter()
        q, v, h, bias = derive_chain_equations(self.n, params)
        self.derivation_time = time.perf_counter() - start
        start = time.perf_counter()
        a = sp.symbols(f"qdd1:{n + 1}")
        h_list = h.tolist()
        bias_list = list(bias)
        tau = [sum(h_list[i][j] * a[j] for j in range(n)) + bias_list[i] for i in range(n)]
        self._h = sp.lambdify([q], h_list, modules="math", cse=True)
        self._tau = sp.lambdify([q, v, a], tau, modules="math", cse=True)
        self._h_bias = sp.lambdify([q, v], [h_list, bias_list], modules="math", cse=True)
        self.lambdify_time = time.perf_counter() - start

    def mass_matrix(self, q) -> np.ndarray:
        """H(q), (n, n), kg m²."""
        return np.array(self._h(q))

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """τ = H q̈ + C + g, (n,), N m, from one generated function."""
        return np.array(self._tau(q, v, a))

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """q̈ = H⁻¹ (τ − C − g), (n,), rad/s²: H and C + g from one generated function, then a solve."""
        h, bias = self._h_bias(q, v)
        return np.linalg.solve(np.array(h), np.asarray(tau, dtype=float) - np.array(bias))


@lru_cache(maxsize=None)
def symbolic_chain(n: int, params: ChainParameters = DEFAULT_CHAIN) -> SymbolicChain:
    """The :class:`SymbolicChain` for n links, derived once per process (cached)."""
    return SymbolicChain(n, params)


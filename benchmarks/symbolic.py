"""Closed-form equations of motion of an n-link planar chain, derived with sympy and lambdified.

This is the SD/FAST route of the paper (Section 2.3): derive the equations once, symbolically, then
evaluate generated code. The derivation is Lagrange's, in the absolute link angles θ_a = q_1 + … + q_a
(θ = S q, S lower-triangular ones), where the terms stay compact:

    M(θ) = Σ_i m_i J_v,iᵀ J_v,i + I_i J_ω,iᵀ J_ω,i,   J_v,i[:, a] = w_ia (−sin θ_a, cos θ_a),
           w_ia = l (a < i), c (a = i), 0 (a > i); the products sin θ_a sin θ_b + cos θ_a cos θ_b are
           simplified to cos(θ_a − θ_b);
    C_a(θ, θ̇) = Σ_bc Γ_abc θ̇_b θ̇_c,  Γ_abc = ½ (∂M_ab/∂θ_c + ∂M_ac/∂θ_b − ∂M_bc/∂θ_a)  (Christoffel);
    g_a(θ) = ∂V/∂θ_a,  V = Σ_i m_i g z_i.

In joint coordinates (θ̇ = S q̇, θ̈ = S q̈, τ = Sᵀ Q): H(q) = Sᵀ M S, C + g = Sᵀ (C + g)(θ = S q). Two ways
of turning this into numbers:

- :class:`SymbolicChain`: the expanded joint-coordinate expressions, ``sympy.lambdify``-ed with
  common-subexpression elimination to the ``math`` module (scalar code, the fastest sympy backend for small
  arrays). The expanded H has O(n⁴) terms, so this grows fast with n.
- :class:`GeneratedChain`: the compact absolute-angle expressions printed as straight-line Python after
  common-subexpression elimination, with the congruence by S done in the generated code by suffix sums —
  O(n²) code, the spirit of SD/FAST's generated C.

Forward dynamics: one generated call gives H and C + g, then a linear solve.

Derivations are cached per (n, parameters) within a process; the ``derivation_time`` and
``lambdify_time`` attributes report what building each one cost (s).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from .chains import DEFAULT_CHAIN, ChainParameters

__all__ = [
    "AbsoluteEquations",
    "GeneratedChain",
    "SymbolicChain",
    "derive_absolute",
    "derive_chain_equations",
    "generate_source",
    "generated_chain",
    "symbolic_chain",
]


@dataclass(frozen=True)
class AbsoluteEquations:
    """Lagrange's equations of the chain in absolute link angles: M(θ) θ̈ + C(θ, θ̇) + g(θ) = Q.

    Attributes:
        theta, omega: tuples of the n symbols θ_a and θ̇_a.
        mass: (n, n) sympy Matrix M(θ); entries K_ab cos(θ_a − θ_b) (+ I on the diagonal).
        coriolis: (n, 1) sympy Matrix C(θ, θ̇), by Christoffel symbols.
        gravity: (n, 1) sympy Matrix g(θ) = ∂V/∂θ.
        seconds: time the derivation took, s.
    """

    theta: tuple
    omega: tuple
    mass: sp.Matrix
    coriolis: sp.Matrix
    gravity: sp.Matrix
    seconds: float


@cache
def derive_absolute(n: int, params: ChainParameters = DEFAULT_CHAIN) -> AbsoluteEquations:
    """Derive :class:`AbsoluteEquations` for n links (cached per process; ``seconds`` is the first cost)."""
    start = time.perf_counter()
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
        pad = [0] * (n - i - 1)
        jv = sp.Matrix(
            [
                [-weights[a] * sp.sin(th[a]) for a in range(i + 1)] + pad,
                [weights[a] * sp.cos(th[a]) for a in range(i + 1)] + pad,
            ]
        )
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
    potential = sum(
        m * grav * (sum(l * sp.sin(th[a]) for a in range(i)) + c * sp.sin(th[i])) for i in range(n)
    )
    grav_vec = sp.Matrix([sp.diff(potential, th[a]) for a in range(n)])
    return AbsoluteEquations(th, w, mass, cor, grav_vec, time.perf_counter() - start)


def derive_chain_equations(n: int, params: ChainParameters = DEFAULT_CHAIN):
    """Symbolic H(q) (n x n) and C(q, q̇) + g(q) (n,) of the n-link chain, in joint coordinates.

    H = Sᵀ M(S q) S and C + g = Sᵀ (C + g)(S q, S q̇), expanded.

    Returns:
        (q, v, H, bias): tuples of the q and q̇ symbols, the sympy Matrix H and the sympy Matrix C + g.
    """
    eqs = derive_absolute(n, params)
    q = sp.symbols(f"q1:{n + 1}")
    v = sp.symbols(f"qd1:{n + 1}")
    select = sp.Matrix(n, n, lambda i, j: 1 if j <= i else 0)
    to_joint = {eqs.theta[a]: sum(q[: a + 1]) for a in range(n)}
    to_joint |= {eqs.omega[a]: sum(v[: a + 1]) for a in range(n)}
    h_joint = (select.T * eqs.mass.xreplace(to_joint) * select).applyfunc(sp.expand)
    bias = select.T * (eqs.coriolis + eqs.gravity).xreplace(to_joint)
    return q, v, h_joint, bias


class SymbolicChain:
    """Lambdified closed-form dynamics of the n-link chain, in joint coordinates (``sympy.lambdify``).

    Attributes:
        n: number of links.
        derivation_time: s spent deriving the symbolic equations.
        lambdify_time: s spent generating (cse + lambdify) the numeric functions.
    """

    def __init__(self, n: int, params: ChainParameters = DEFAULT_CHAIN) -> None:
        self.n = int(n)
        eqs = derive_absolute(self.n, params)
        start = time.perf_counter()
        q, v, h, bias = derive_chain_equations(self.n, params)
        self.derivation_time = eqs.seconds + time.perf_counter() - start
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


@cache
def symbolic_chain(n: int, params: ChainParameters = DEFAULT_CHAIN) -> SymbolicChain:
    """The :class:`SymbolicChain` for n links, derived once per process (cached)."""
    return SymbolicChain(n, params)


_PRINTER = PythonCodePrinter({"fully_qualified_modules": False})
_NAMESPACE = {"cos": math.cos, "sin": math.sin}


def _unpack(name: str, symbols: Sequence[str], source: str) -> list[str]:
    return [f"    {', '.join(symbols)}, = {source}"]


def _cumulative(names: Sequence[str], increments: Sequence[str]) -> list[str]:
    """Lines ``names[k] = names[k-1] + increments[k]`` (θ = S q)."""
    lines = [f"    {names[0]} = {increments[0]}"]
    lines += [f"    {names[k]} = {names[k - 1]} + {increments[k]}" for k in range(1, len(names))]
    return lines


def _assign_cse(exprs: Sequence[sp.Expr]) -> tuple[list[str], list[str]]:
    """Common-subexpression lines and the printed reduced expressions."""
    replacements, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols("x"))
    lines = [f"    {sym} = {_PRINTER.doprint(expr)}" for sym, expr in replacements]
    return lines, [_PRINTER.doprint(expr) for expr in reduced]


def generate_source(eqs: AbsoluteEquations, what: str) -> str:
    """Python source of one generated function over the absolute-angle equations.

    ``what``: ``"mass"`` -> ``mass(q)`` returns H as nested lists; ``"tau"`` -> ``tau(q, v, a)`` returns τ;
    ``"mass_bias"`` -> ``mass_bias(q, v)`` returns (H, C + g). The congruence with S (joint coordinates) is
    done in the generated code by suffix sums, O(n²): τ_j = Σ_{a≥j} Q_a, H_jk = Σ_{a≥j} Σ_{b≥k} M_ab.
    """
    n = len(eqs.theta)
    th = [str(t) for t in eqs.theta]
    om = [str(w) for w in eqs.omega]
    args = {"mass": "q", "tau": "q, v, a", "mass_bias": "q, v"}[what]
    lines = [f"def {what}({args}):"]
    lines += _unpack("q", [f"q{k + 1}" for k in range(n)], "q")
    lines += _cumulative(th, [f"q{k + 1}" for k in range(n)])
    if what in ("tau", "mass_bias"):
        lines += _unpack("v", [f"v{k + 1}" for k in range(n)], "v")
        lines += _cumulative(om, [f"v{k + 1}" for k in range(n)])
    upper = [(a, b) for a in range(n) for b in range(a, n)]
    if what == "tau":
        lines += _unpack("a", [f"a{k + 1}" for k in range(n)], "a")
        alpha = sp.symbols(f"alpha1:{n + 1}")
        lines += _cumulative([str(x) for x in alpha], [f"a{k + 1}" for k in range(n)])
        absolute = [
            sum(eqs.mass[i, j] * alpha[j] for j in range(n)) + eqs.coriolis[i] + eqs.gravity[i]
            for i in range(n)
        ]
        cse_lines, printed = _assign_cse(absolute)
        lines += cse_lines
        lines += [f"    Q{i} = {printed[i]}" for i in range(n)]
        lines += [f"    t{n - 1} = Q{n - 1}"] + [f"    t{j} = t{j + 1} + Q{j}" for j in range(n - 2, -1, -1)]
        lines.append("    return [" + ", ".join(f"t{j}" for j in range(n)) + "]")
        return "\n".join(lines) + "\n"
    exprs = [eqs.mass[a, b] for a, b in upper]
    if what == "mass_bias":
        exprs += [eqs.coriolis[i] + eqs.gravity[i] for i in range(n)]
    cse_lines, printed = _assign_cse(exprs)
    lines += cse_lines
    for (a, b), text in zip(upper, printed, strict=False):
        lines.append(f"    M{a}_{b} = {text}")

    def m_name(a: int, b: int) -> str:
        return f"M{min(a, b)}_{max(a, b)}"

    # P_ak = Σ_{b≥k} M_ab ; H_jk = Σ_{a≥j} P_ak  (only k ≥ j is kept: H is symmetric)
    for a in range(n):
        lines.append(f"    P{a}_{n - 1} = {m_name(a, n - 1)}")
        lines += [f"    P{a}_{k} = P{a}_{k + 1} + {m_name(a, k)}" for k in range(n - 2, -1, -1)]
    for k in range(n):
        lines.append(f"    H{n - 1}_{k} = P{n - 1}_{k}")
        lines += [f"    H{j}_{k} = H{j + 1}_{k} + P{j}_{k}" for j in range(n - 2, -1, -1)]
    rows = ["[" + ", ".join(f"H{min(j, k)}_{max(j, k)}" for k in range(n)) + "]" for j in range(n)]
    matrix = "[" + ", ".join(rows) + "]"
    if what == "mass":
        lines.append(f"    return {matrix}")
        return "\n".join(lines) + "\n"
    lines += [f"    G{i} = {printed[len(upper) + i]}" for i in range(n)]
    lines += [f"    b{n - 1} = G{n - 1}"] + [f"    b{j} = b{j + 1} + G{j}" for j in range(n - 2, -1, -1)]
    lines.append(f"    return {matrix}, [" + ", ".join(f"b{j}" for j in range(n)) + "]")
    return "\n".join(lines) + "\n"


def _compile(source: str, name: str):
    namespace = dict(_NAMESPACE)
    exec(compile(source, f"<generated {name}>", "exec"), namespace)  # noqa: S102 - our own generated code
    return namespace[name]


class GeneratedChain:
    """Closed-form dynamics as generated Python code (the SD/FAST way), over absolute angles.

    The equations of :func:`derive_absolute` are reduced by common-subexpression elimination and printed
    as straight-line Python (``math.cos``/``math.sin``); the change to joint coordinates is done in the
    generated code by suffix sums, so the code is O(n²) long instead of the O(n⁴) of the expanded
    joint-coordinate expressions that :class:`SymbolicChain` lambdifies.

    Attributes:
        n: number of links.
        derivation_time: s spent deriving the symbolic equations (shared with :class:`SymbolicChain`).
        lambdify_time: s spent generating and compiling the code.
        sources: the generated source of each function, by name.
    """

    def __init__(self, n: int, params: ChainParameters = DEFAULT_CHAIN) -> None:
        self.n = int(n)
        eqs = derive_absolute(self.n, params)
        self.derivation_time = eqs.seconds
        start = time.perf_counter()
        self.sources = {what: generate_source(eqs, what) for what in ("mass", "tau", "mass_bias")}
        self._mass = _compile(self.sources["mass"], "mass")
        self._tau = _compile(self.sources["tau"], "tau")
        self._mass_bias = _compile(self.sources["mass_bias"], "mass_bias")
        self.lambdify_time = time.perf_counter() - start

    def mass_matrix(self, q) -> np.ndarray:
        """H(q), (n, n), kg m²."""
        return np.array(self._mass(q))

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """τ = H q̈ + C + g, (n,), N m."""
        return np.array(self._tau(q, v, a))

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """q̈ = H⁻¹ (τ − C − g), (n,), rad/s²: H and C + g from one generated function, then a solve."""
        h, bias = self._mass_bias(q, v)
        return np.linalg.solve(np.array(h), np.asarray(tau, dtype=float) - np.array(bias))


@cache
def generated_chain(n: int, params: ChainParameters = DEFAULT_CHAIN) -> GeneratedChain:
    """The :class:`GeneratedChain` for n links, generated once per process (cached)."""
    return GeneratedChain(n, params)

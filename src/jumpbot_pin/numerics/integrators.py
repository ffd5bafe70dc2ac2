"""Runge–Kutta steps: Dormand–Prince 5(4) with error estimate and dense output; classical RK4 for q̈ = f.

The hybrid simulator drives the steps itself (it chooses where steps end: control samples, log times,
events), so this module holds only the tableau and the three operations it needs, written for small
state vectors where numpy call overhead, not arithmetic, is the cost:

    step:   y₁ = y₀ + h Σᵢ bᵢ kᵢ,  kᵢ = f(t₀ + cᵢ h, y₀ + h Σⱼ aᵢⱼ kⱼ)   (7 stages, the 7th = f(t₁, y₁), FSAL)
    error:  e = h Σᵢ eᵢ kᵢ  (5th- minus 4th-order solution),  ‖e‖ = RMS of eᵢ / (atol + rtol·|y₁|)
    dense:  y(t₀ + θh) = y₀ + h Kᵀ P [θ, θ², θ³, θ⁴]ᵀ,  0 ≤ θ ≤ 1   (Hairer, Nørsett & Wanner; Shampine)

The error norm scales by atol + rtol·|y₁| (the new state only).

Reference: J. R. Dormand, P. J. Prince, "A family of embedded Runge–Kutta formulae", J. Comput. Appl. Math.
6 (1980); coefficients as in Hairer, Nørsett, Wanner, *Solving ODEs I*, Tab. 5.2 (also scipy's ``RK45``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["DormandPrince", "ORDER", "rk4_second_order_step"]

#: Order of the error estimate's lower solution + 1: the step-size exponent is −1/ORDER.
ORDER = 5

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = [
    np.array([]),
    np.array([1 / 5]),
    np.array([3 / 40, 9 / 40]),
    np.array([44 / 45, -56 / 15, 32 / 9]),
    np.array([19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]),
    np.array([9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]),
    np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]),
]
_B = _A[6]
#: the tableau as one 7 x 7 lower-triangular matrix (row i: the weights of stage i; row 6: b)
_A_FULL = np.zeros((7, 7))
for _i, _row in enumerate(_A):
    _A_FULL[_i, : len(_row)] = _row
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array(
    [
        [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)


class DormandPrince:
    """One Dormand–Prince 5(4) stepper for ẏ = f(t, y), y of fixed size n.

    Args:
        rhs: f(t, y) → (n,) array (a fresh array or one the caller does not reuse before the next call).
        n: state size.
        rtol, atol: relative and absolute tolerances of the error norm (dimensionless, state units).

    After :meth:`step`, ``k`` (7, n) holds the stages of that step (row 6 = f(t₁, y₁), reusable as the next
    step's first stage), and :meth:`dense` interpolates inside it.
    """

    def __init__(self, rhs: Callable[[float, np.ndarray], np.ndarray], n: int, rtol: float, atol: float):
        self.rhs = rhs
        self.n = n
        self.rtol = rtol
        self.atol = atol
        self.k = np.zeros((7, n))
        self._inv_sqrt_n = 1.0 / np.sqrt(n)

    def step(self, t: float, y: np.ndarray, h: float, k1: np.ndarray) -> tuple[np.ndarray, float]:
        """Take one step of size h from (t, y) whose first stage is ``k1`` = f(t, y).

        Returns:
            (y₁ (n,), error norm ‖e‖ (≤ 1: acceptable)); the stages stay in ``self.k``.
            A non-finite state gives a NaN norm.
        """
        k = self.k
        k[0] = k1
        k[1:] = 0.0  # rows not yet computed are multiplied by the zero weights of the full tableau
        rhs = self.rhs
        weights = h * _A_FULL
        for i in range(1, 6):
            k[i] = rhs(t + _C[i] * h, y + weights[i] @ k)
        y1 = y + weights[6] @ k
        k[6] = rhs(t + h, y1)
        e = (_E @ k) / (self.atol + self.rtol * np.abs(y1))
        err = h * math.sqrt(e @ e) * self._inv_sqrt_n
        return y1, err

    def solution(self, t: float, y: np.ndarray, h: float, k1: np.ndarray) -> np.ndarray:
        """The 5th-order solution y₁ of one step without the error estimate (6 evaluations, ``k`` changed)."""
        k = self.k
        k[0] = k1
        rhs = self.rhs
        for i in range(1, 6):
            k[i] = rhs(t + _C[i] * h, y + h * (_A[i] @ k[:i]))
        return y + h * (_B @ k[:6])

    def dense(self, y: np.ndarray, h: float, theta: float) -> np.ndarray:
        """y(t₀ + θh) from the last step's stages, 4th-order accurate, (n,); θ in [0, 1]."""
        powers = np.array([theta, theta * theta, theta**3, theta**4])
        return y + h * ((_P @ powers) @ self.k)

    @staticmethod
    def new_step_size(h: float, err: float, *, after_reject: bool) -> float:
        """Next step size from the error norm: h·clip(0.9·‖e‖^(−1/5), 0.2, 10 (1 after a rejection))."""
        if err == 0.0:
            factor = 10.0
        else:
            factor = 0.9 * err ** (-1.0 / ORDER)
        factor = min(max(factor, 0.2), 1.0 if after_reject else 10.0)
        return h * factor


def rk4_second_order_step(
    acceleration: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    t: float,
    q: np.ndarray,
    v: np.ndarray,
    h: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge–Kutta step of q̇ = v, v̇ = a(t, q, v) from (t, q, v) over h; returns (q₁, v₁).

    k₁ = (v, a(t, q, v)),  k₂ = k(t + h/2, · + h/2 k₁),  k₃ = k(t + h/2, · + h/2 k₂),  k₄ = k(t + h, · + h k₃)
    (q₁, v₁) = (q, v) + h/6 (k₁ + 2 k₂ + 2 k₃ + k₄)
    """
    k1q, k1v = v, acceleration(t, q, v)
    k2q, k2v = v + 0.5 * h * k1v, acceleration(t + 0.5 * h, q + 0.5 * h * k1q, v + 0.5 * h * k1v)
    k3q, k3v = v + 0.5 * h * k2v, acceleration(t + 0.5 * h, q + 0.5 * h * k2q, v + 0.5 * h * k2v)
    k4q, k4v = v + h * k3v, acceleration(t + h, q + h * k3q, v + h * k3v)
    q1 = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
    v1 = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return q1, v1

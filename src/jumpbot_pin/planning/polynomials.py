"""Polynomial and tabulated motions: the quintic of the paper's profiles and a cubic-Hermite table.

:class:`Quintic` fits p(t) on [0, T] to position, velocity and acceleration at both ends (scalar or
vector); :class:`HermiteTable` evaluates a motion tabulated at equal steps, (q, q̇, q̈) in one product.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..checks import is_real
from ..errors import InvalidArgumentError

__all__ = ["Quintic", "HermiteTable"]


@dataclass(frozen=True)
class Quintic:
    """Fifth-order polynomial p(t) on [0, T] matching position, velocity and acceleration at both ends."""

    duration: float
    coefficients: np.ndarray  # (6,) or (6, k), lowest order first, in normalised time s = t / T

    @classmethod
    def fit(cls, duration: float, start, end) -> Quintic:
        """Quintic from ``start`` = (p0, v0, a0) to ``end`` = (p1, v1, a1) (scalars or arrays) over T."""
        T = float(duration) if is_real(duration) else math.nan
        if not (math.isfinite(T) and T > 0):
            raise InvalidArgumentError("duration", "expected a finite positive duration (s)", duration)
        p0, v0, a0 = (np.asarray(x, dtype=float) for x in start)
        p1, v1, a1 = (np.asarray(x, dtype=float) for x in end)
        v0s, a0s, v1s, a1s = v0 * T, a0 * T * T, v1 * T, a1 * T * T
        c0, c1, c2 = p0, v0s, 0.5 * a0s
        d = p1 - (c0 + c1 + c2)
        e = v1s - (c1 + 2 * c2)
        f = a1s - 2 * c2
        c3 = 10 * d - 4 * e + 0.5 * f
        c4 = -15 * d + 7 * e - f
        c5 = 6 * d - 3 * e + 0.5 * f
        return cls(T, np.array([c0, c1, c2, c3, c4, c5]))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, ṗ, p̈) at time t, with t clamped to [0, T]; one matrix product."""
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        s2 = s * s
        s3 = s2 * s
        u, w = 1.0 / T, 1.0 / (T * T)
        basis = np.array(
            [
                [1.0, s, s2, s3, s2 * s2, s3 * s2],
                [0.0, u, 2 * s * u, 3 * s2 * u, 4 * s3 * u, 5 * s2 * s2 * u],
                [0.0, 0.0, 2 * w, 6 * s * w, 12 * s2 * w, 20 * s3 * w],
            ]
        )
        values = basis @ self.coefficients
        return values[0], values[1], values[2]

    def feedforward(self, t: float, kp: float, kd: float) -> np.ndarray:
        """p̈ + kp p + kd ṗ at time t (clamped to [0, T]): the part of Eq. (10) known in advance.

        With it, q̈2c = feedforward − kp q − kd q̇ (one matrix product instead of three).
        """
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        s2 = s * s
        s3 = s2 * s
        u, w = kd / T, 1.0 / (T * T)
        weights = np.array(
            [
                kp,
                kp * s + u,
                kp * s2 + 2 * s * u + 2 * w,
                kp * s3 + 3 * s2 * u + 6 * s * w,
                kp * s2 * s2 + 4 * s3 * u + 12 * s2 * w,
                kp * s3 * s2 + 5 * s2 * s2 * u + 20 * s3 * w,
            ]
        )
        return weights @ self.coefficients

    def scalar(self, t: float) -> tuple[float, float, float]:
        """(p, ṗ, p̈) of a scalar quintic at time t (clamped to [0, T]), as Python floats."""
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        c0, c1, c2, c3, c4, c5 = self.coefficients.tolist()
        p = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        dp = (c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))) / T
        ddp = (2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))) / (T * T)
        return p, dp, ddp


class HermiteTable:
    """Piecewise-cubic evaluation of a tabulated motion, one small matrix product per call.

    For the interval [t_k, t_k+1] with s = (t − t_k)/h, the stacked output (q, q̇, q̈) (3 m values) is
    ``coefficients[k] @ (1, s, s², s³)``; q is the cubic Hermite interpolant of (q, q̇), q̇ that of
    (q̇, q̈), and q̈ the linear interpolant. Outside the table the end values are returned.

    Args:
        t: (N,) equally spaced times, s. q, v, a: (N, m) positions, rates and accelerations.
    """

    def __init__(self, t: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
        n = len(t) - 1
        h = (t[-1] - t[0]) / n
        self.start, self.step, self.intervals = float(t[0]), float(h), n
        m = q.shape[1]

        def cubic(p0, d0, p1, d1):
            # Hermite p(s) = p0 h00 + h d0 h10 + p1 h01 + h d1 h11 in monomials of s.
            return np.stack(
                [p0, h * d0, -3 * p0 - 2 * h * d0 + 3 * p1 - h * d1, 2 * p0 + h * d0 - 2 * p1 + h * d1],
                axis=-1,
            )

        coefficients = np.zeros((n, 3 * m, 4))
        coefficients[:, :m] = cubic(q[:-1], v[:-1], q[1:], v[1:])
        coefficients[:, m : 2 * m] = cubic(v[:-1], a[:-1], v[1:], a[1:])
        coefficients[:, 2 * m :, 0] = a[:-1]
        coefficients[:, 2 * m :, 1] = a[1:] - a[:-1]
        self.coefficients = coefficients
        self.first = np.concatenate([q[0], v[0], a[0]])
        self.last = np.concatenate([q[-1], v[-1], a[-1]])
        self._basis = np.ones(4)

    def __call__(self, t: float) -> np.ndarray:
        """Stacked (q, q̇, q̈) at time t, (3 m,); a fresh array."""
        s = (t - self.start) / self.step
        if s <= 0.0:
            return self.first.copy()
        k = int(s)
        if k >= self.intervals:
            return self.last.copy()
        s -= k
        basis = self._basis
        basis[1] = s
        basis[2] = s * s
        basis[3] = s * s * s
        return self.coefficients[k] @ basis

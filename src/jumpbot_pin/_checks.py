"""Cheap argument checks shared by the public API (shape and finiteness, raising InvalidArgumentError)."""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidArgumentError


def as_vector(value, size: int, name: str) -> np.ndarray:
    """Return ``value`` as a float64 vector of shape (size,), or raise InvalidArgumentError.

    Finiteness is checked through one dot product (NaN and inf propagate), which costs far less than
    ``np.isfinite(...).all()``; only on failure is the slower test run, to name the problem exactly.
    """
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, f"expected a numeric vector of length {size} ({exc})", value) from None
    if array.shape != (size,):
        raise InvalidArgumentError(name, f"expected shape ({size},), got {array.shape}", value)
    if not math.isfinite(array @ array):
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise InvalidArgumentError(name, f"non-finite entries at index {bad.tolist()}", value)
        raise InvalidArgumentError(name, "entries too large (their squares overflow)", value)
    return array


def as_matrix(value, shape: tuple[int, int], name: str) -> np.ndarray:
    """Return ``value`` as a finite float64 matrix of the given shape, or raise InvalidArgumentError."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, f"expected a numeric matrix of shape {shape} ({exc})", value) from None
    if array.shape != shape:
        raise InvalidArgumentError(name, f"expected shape {shape}, got {array.shape}", value)
    if not np.all(np.isfinite(array)):
        raise InvalidArgumentError(name, "non-finite entries", value)
    return array


def as_positive(value, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite positive float, or raise InvalidArgumentError."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidArgumentError(name, "expected a number", value) from None
    if not math.isfinite(number) or number < 0.0 or (number == 0.0 and not allow_zero):
        raise InvalidArgumentError(name, f"expected a finite {'non-negative' if allow_zero else 'positive'} number", value)
    return number

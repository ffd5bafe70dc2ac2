"""Cheap argument checks shared by the public API (shape and finiteness, raising InvalidArgumentError)."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import InvalidArgumentError

_NUMERIC_KINDS = frozenset("fiu")
_FLOAT64 = np.dtype(np.float64)  # native byte order


def is_real(value) -> bool:
    """A real number (int, float, numpy scalar), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def as_real_array(value, name: str, expected: str) -> np.ndarray:
    """``value`` as a float64 array of any shape; InvalidArgumentError for strings, complex, booleans, None.

    ``expected`` describes the wanted value in the message. A native float64 ndarray is returned as is.
    """
    if type(value) is np.ndarray and value.dtype is _FLOAT64:
        return value
    try:
        array = np.asarray(value)
        if array.dtype.kind not in _NUMERIC_KINDS:
            if array.dtype.kind != "O":
                raise TypeError(f"entries of type {array.dtype} are not real numbers")
            array = array.astype(np.float64)  # e.g. Python Decimals or Fractions; None fails here
        else:
            array = array.astype(_FLOAT64, copy=False)  # also turns big-endian floats native
    except OverflowError:
        raise InvalidArgumentError(name, "entries too large for a floating-point number", value) from None
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, f"expected {expected} ({exc})", value) from None
    return array


def as_vector(value, size: int, name: str) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of shape (size,), or raise InvalidArgumentError.

    Real numbers only: strings, booleans, complex numbers and None are rejected. Finiteness is checked
    first through one sum of Python floats (NaN and inf propagate, overflow gives inf without a warning),
    which costs a fraction of ``np.isfinite(...).all()``;
    only when the sum is not finite is the exact test run, so finite vectors whose sum overflows still pass.
    The returned array may be ``value`` itself (a float64 array is not copied); callers must not write to it.
    """
    array = as_real_array(value, name, f"a real vector of length {size}")
    if array.shape != (size,):
        raise InvalidArgumentError(name, f"expected shape ({size},), got {array.shape}", value)
    if not math.isfinite(sum(array.tolist())):
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise InvalidArgumentError(name, f"non-finite entries at index {bad.tolist()}", value)
    return array


def as_matrix(value, shape: tuple[int, int], name: str) -> np.ndarray:
    """Return ``value`` as a finite float64 matrix of the given shape, or raise InvalidArgumentError."""
    array = as_real_array(value, name, f"a real matrix of shape {shape}")
    if array.shape != shape:
        raise InvalidArgumentError(name, f"expected shape {shape}, got {array.shape}", value)
    if not np.all(np.isfinite(array)):
        raise InvalidArgumentError(name, "non-finite entries", value)
    return array


def as_positive(value, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite positive float, or raise InvalidArgumentError."""
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidArgumentError(name, "expected a finite number", value) from None
    if not math.isfinite(number) or number < 0.0 or (number == 0.0 and not allow_zero):
        raise InvalidArgumentError(
            name, f"expected a finite {'non-negative' if allow_zero else 'positive'} number", value
        )
    return number


def overflow_error(what: str, **arguments) -> InvalidArgumentError:
    """The error for a non-finite result of finite arguments: they are too large for ``what`` to exist.

    Names the argument with the largest magnitude among ``arguments``.
    """
    name = max(arguments, key=lambda k: float(np.max(np.abs(arguments[k])))) if arguments else "input"
    return InvalidArgumentError(
        name,
        f"too large: {what} is not finite for it (the result overflows floating point)",
        arguments.get(name),
    )


def finite_result(out, what: str, **arguments):
    """``out`` (a float or an array) when finite; else raise :func:`overflow_error` (off the hot paths)."""
    total = out if isinstance(out, float) else sum(np.ravel(out).tolist())
    if math.isfinite(total):
        return out
    raise overflow_error(what, **arguments)

"""Cheap argument checks shared by the public API (shape and finiteness, raising InvalidArgumentError).

Booleans are not numbers here (``True`` inside a list would otherwise pass as 1.0), and numpy masked arrays
are refused (``np.asarray`` would drop the mask and use the masked values).

Coordinates (q, pivots) are also bounded: :data:`MAX_COORDINATE`.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import InvalidArgumentError

_NUMERIC_KINDS = frozenset("fiu")
_FLOAT64 = np.dtype(np.float64)  # native byte order
_BOOLS = (bool, np.bool_)

#: Largest |q_i| of a coordinate (a position in m or an angle in rad) and of a pivot, accepted by the model
#: functions. Positions enter Pinocchio's world-frame sums (COG, Jacobians, momentum) next to the robot's
#: 0.1 m links, so those answers lose |q| ε ≈ |q| · 2.2e-16 m: at 1e4 m a few 1e-12 relative to the links
#: (measured: ≤ 4e-12 for the COG Jacobian, frame Jacobians, centroidal map), 12 significant digits; at
#: 1e15 m the Jacobians are wrong and at 1.7e308 NaN. Angles share the bound (1e4 rad, 1 592 turns, far
#: beyond any joint's range; sines and cosines are exact there).
MAX_COORDINATE = 1e4


def is_real(value) -> bool:
    """A real number (int, float, numpy scalar), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def as_real_array(value, name: str, expected: str) -> np.ndarray:
    """``value`` as a float64 array of any shape; InvalidArgumentError for strings, complex, booleans, None.

    ``expected`` describes the wanted value in the message. A native float64 ndarray is returned as is.
    """
    if type(value) is np.ndarray and value.dtype is _FLOAT64:
        return value
    if isinstance(value, np.ma.MaskedArray):
        raise InvalidArgumentError(
            name, "a masked array is not accepted (its masked entries would be used); pass a plain one", value
        )
    if isinstance(value, (list, tuple)) and _has_bool(value):
        raise InvalidArgumentError(name, f"expected {expected} (a boolean is not a number)", value)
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


def _has_bool(items) -> bool:
    """True when a (nested) list or tuple holds a bool, a numpy bool or a boolean array (O(n))."""
    for item in items:
        if isinstance(item, _BOOLS):
            return True
        if isinstance(item, (list, tuple)):
            if _has_bool(item):
                return True
        elif isinstance(item, np.ndarray) and item.dtype.kind == "b":
            return True
    return False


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


def coordinates_in_bound(array: np.ndarray) -> bool:
    """Fast test of a float64 vector: finite and every |q_i| ≤ MAX_COORDINATE (one ``math.hypot``).

    The Euclidean norm bounds every entry and is NaN or inf when an entry is, so True proves the bound; False
    may be a vector within it whose norm is larger: :func:`as_coordinates` then checks entry by entry.
    """
    return math.hypot(*array.tolist()) <= MAX_COORDINATE


def as_coordinates(value, size: int, name: str) -> np.ndarray:
    """:func:`as_vector`, and every |entry| ≤ :data:`MAX_COORDINATE` (m or rad), else InvalidArgumentError.

    Costs what :func:`as_vector`'s finiteness test costs (one ``math.hypot`` instead of one ``sum``).
    """
    if not (type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (size,)):
        value = as_real_array(value, name, f"a real vector of length {size}")
        if value.shape != (size,):
            raise InvalidArgumentError(name, f"expected shape ({size},), got {value.shape}", value)
    if math.hypot(*value.tolist()) <= MAX_COORDINATE:
        return value
    bad = np.flatnonzero(~np.isfinite(value))
    if bad.size:
        raise InvalidArgumentError(name, f"non-finite entries at index {bad.tolist()}", value)
    big = np.flatnonzero(np.abs(value) > MAX_COORDINATE)
    if big.size:
        i = int(big[0])
        raise InvalidArgumentError(
            name,
            f"|{name}[{i}]| = {abs(float(value[i])):.6g} is above {MAX_COORDINATE:g} (m or rad), the bound "
            "within which the model's positions, Jacobians and momenta keep 12 significant digits",
            value,
        )
    return value


def as_matrix(value, shape: tuple[int, int], name: str) -> np.ndarray:
    """Return ``value`` as a finite float64 matrix of the given shape, or raise InvalidArgumentError."""
    array = as_real_array(value, name, f"a real matrix of shape {shape}")
    if array.shape != shape:
        raise InvalidArgumentError(name, f"expected shape {shape}, got {array.shape}", value)
    if not np.all(np.isfinite(array)):
        raise InvalidArgumentError(name, "non-finite entries", value)
    return array


def as_positive(value, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite positive float, or raise InvalidArgumentError (a bool is not a number)."""
    if isinstance(value, _BOOLS):
        raise InvalidArgumentError(name, "expected a finite number, not a boolean", value)
    if isinstance(value, (str, bytes, bytearray)):  # float("1") would take a text for a number
        raise InvalidArgumentError(name, f"expected a finite number, not a {type(value).__name__}", value)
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

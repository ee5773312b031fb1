"""Input checks used at the public boundary of the library.

Each helper returns a clean ``float64`` array (or float) or raises a typed
:mod:`rfel_pin.exceptions` error whose message names the argument, what it received and what
is valid.  Internal hot paths never call these: validation happens once, where user data
enters.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import InvalidGain, InvalidInput, NonFiniteInput, ShapeError

FloatArray = NDArray[np.float64]


_F64 = np.dtype(np.float64)
_NOT_NUMERIC = frozenset("cUSVMm")  # complex, strings, void, datetimes: refuse to convert


def vector(name: str, value: Any, size: int) -> FloatArray:
    """Return ``value`` as a finite float vector of length ``size``.

    An ``ndarray`` that is already ``float64`` of the right shape is returned as is (no copy),
    after one cheap finiteness test; anything else goes through the precise checks.

    Raises:
        ShapeError: if it is not 1-D of length ``size``.
        NonFiniteInput: if it contains NaN or infinity.
        InvalidInput: if it is not numeric (strings, complex numbers, ragged lists, ...).
    """
    if (
        type(value) is np.ndarray
        and value.dtype is _F64
        and value.shape == (size,)
        and is_finite_sum(value)
    ):
        return value
    return _vector_precise(name, value, size)


def is_finite_sum(value: FloatArray) -> bool:
    """``True`` if the sum of the 1-D float64 ``value`` is finite.

    A NaN or an infinity always makes the sum non-finite, so ``True`` proves every entry
    finite; ``False`` may also mean that huge finite entries overflowed, and callers then
    fall back to :func:`vector`'s precise test.  For the short vectors of a robot state this
    is faster than ``np.isfinite(value).all()`` or a dot product.
    """
    return math.isfinite(sum(value.tolist()))


def _vector_precise(name: str, value: Any, size: int) -> FloatArray:
    try:
        raw = np.asarray(value)
        if raw.dtype.kind in _NOT_NUMERIC:
            raise TypeError(f"dtype {raw.dtype} is not real numeric")
        arr = raw.astype(np.float64, copy=False)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(
            f"{name} must be a numeric vector of length {size}; got {value!r}"
        ) from exc
    if arr.shape != (size,):
        raise ShapeError(f"{name} must have shape ({size},); got shape {arr.shape}")
    if not np.isfinite(arr).all():
        bad = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise NonFiniteInput(f"{name} must be finite; entry {bad} is {arr[bad]}")
    return arr


def positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a positive (or, with ``allow_zero``, non-negative) finite float."""
    valid = "non-negative (>= 0)" if allow_zero else "positive (> 0)"
    if isinstance(value, bool):  # float(True) == 1.0 would hide a misplaced flag
        raise InvalidInput(f"{name} must be a {valid} number; got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{name} must be a {valid} number; got {value!r}") from exc
    if not math.isfinite(x):
        raise NonFiniteInput(f"{name} must be finite and {valid}; got {x}")
    if x < 0 or (x == 0 and not allow_zero):
        raise InvalidInput(f"{name} must be {valid}; got {x}")
    return x


def positive_gain(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """:func:`positive` for a scalar controller gain: raises :class:`InvalidGain`."""
    try:
        return positive(f"gain {name}", value, allow_zero=allow_zero)
    except InvalidInput as exc:
        raise InvalidGain(str(exc)) from None


def gain_matrix(name: str, value: Any, n: int, *, allow_zero: bool = False) -> FloatArray:
    """Return an ``n x n`` symmetric positive-definite gain.

    A scalar broadcasts to ``value * I``, a length-``n`` vector to ``diag(value)``, an
    ``n x n`` matrix must be symmetric positive definite (semi-definite with ``allow_zero``).

    Raises:
        InvalidGain: if the value is not positive (definite) or has a wrong shape.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidGain(f"gain {name} must be numeric; got {value!r}") from exc
    if not np.isfinite(arr).all():
        raise InvalidGain(f"gain {name} must be finite; got {value!r}")
    if arr.ndim == 0:
        mat = float(arr) * np.eye(n)
    elif arr.shape == (n,):
        mat = np.diag(arr)
    elif arr.shape == (n, n):
        if not np.allclose(arr, arr.T, rtol=1e-10, atol=1e-12):
            raise InvalidGain(f"gain {name} must be symmetric; got {arr.tolist()}")
        mat = 0.5 * (arr + arr.T)
    else:
        raise InvalidGain(
            f"gain {name} must be a scalar, a vector of length {n} or an {n}x{n} matrix; "
            f"got shape {arr.shape}"
        )
    eig_min = float(np.linalg.eigvalsh(mat).min()) if n else 1.0
    if eig_min < 0 or (eig_min == 0 and not allow_zero):
        valid = "positive semi-definite (>= 0)" if allow_zero else "positive definite (> 0)"
        raise InvalidGain(
            f"gain {name} must be {valid}; got smallest eigenvalue {eig_min:g} from {value!r}"
        )
    return mat

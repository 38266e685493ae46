"""Input validation at the public boundary (shapes, NaN/inf, dtype)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig.errors import DimensionMismatchError, InvalidInputError

__all__ = ["as_matrix", "as_points", "as_vector"]


def _as_float(value: ArrayLike, name: str) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"`{name}` must be numeric; got {type(value).__name__}") from exc
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"`{name}` contains NaN or inf")
    return arr


def as_matrix(value: ArrayLike, name: str, *, rows: int | None = None,
              cols: int | None = None) -> NDArray[np.float64]:
    """Return a finite 2-D float copy of ``value`` (a 1-D input is one row)."""
    arr = _as_float(value, name)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        arr = arr.reshape(1, -1) if cols is None or arr.size == cols else arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise DimensionMismatchError(f"`{name}` must be 2-D; got shape {arr.shape}")
    if (rows is not None and arr.shape[0] != rows) or (cols is not None and arr.shape[1] != cols):
        want = f"({rows if rows is not None else 'any'}, {cols if cols is not None else 'any'})"
        raise DimensionMismatchError(f"`{name}` must have shape {want}; got {arr.shape}")
    return arr


def as_vector(value: ArrayLike, name: str, *, size: int | None = None) -> NDArray[np.float64]:
    """Return a finite 1-D float copy of ``value``."""
    arr = _as_float(value, name)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    elif arr.ndim == 2 and 1 in arr.shape:
        arr = arr.reshape(-1)
    if arr.ndim != 1:
        raise DimensionMismatchError(f"`{name}` must be a vector; got shape {arr.shape}")
    if size is not None and arr.size != size:
        raise DimensionMismatchError(f"`{name}` must have length {size}; got {arr.size}")
    return arr


def as_points(value: ArrayLike, name: str, dim: int) -> tuple[NDArray[np.float64], bool]:
    """Return ``(points (k, dim), was_single)`` for one point or a batch of points."""
    arr = _as_float(value, name)
    if arr.ndim <= 1:
        arr = arr.reshape(1, -1)
        single = True
    else:
        single = False
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise DimensionMismatchError(
            f"`{name}` must have shape ({dim},) or (k, {dim}); got {np.shape(value)}"
        )
    return arr, single


def freeze(arr: NDArray[Any]) -> NDArray[Any]:
    """Mark ``arr`` read-only and return it."""
    arr.setflags(write=False)
    return arr

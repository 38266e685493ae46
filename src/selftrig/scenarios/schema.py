"""Validation of problem files (TOML): unknown/missing keys, types, shapes.

Problem files are data: they are parsed with :mod:`tomllib` and nothing in them is
executed, evaluated, imported or unpickled. Every error is a
:class:`selftrig.errors.ProblemFileError` whose message names the file, the key path and
what is wrong, with a "did you mean" suggestion for misspelt keys.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import ProblemFileError

__all__ = ["Field", "Table", "check_table", "matrix", "number", "vector"]


@dataclass(frozen=True)
class Field:
    """One allowed key of a table: its kind and whether it is required."""

    kind: str  # "str", "int", "float", "bool", "number-or-str", "matrix", "vector", "table",
    #            "list-of-tables", "set", "any"
    required: bool = False
    choices: tuple[str, ...] = ()


Table = Mapping[str, Field]


def _path(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def check_table(data: Any, schema: Table, where: str, source: str) -> None:
    """Raise ProblemFileError for unknown keys, missing required keys and wrong kinds."""
    if not isinstance(data, Mapping):
        raise ProblemFileError(f"{source}: `{where or '<root>'}` must be a table; "
                               f"got {type(data).__name__}")
    for key in data:
        if key not in schema:
            close = difflib.get_close_matches(key, list(schema), n=1)
            hint = f" (did you mean `{close[0]}`?)" if close else ""
            allowed = ", ".join(sorted(schema))
            raise ProblemFileError(
                f"{source}: unknown key `{_path(where, key)}`{hint}; allowed keys: {allowed}")
    for key, field in schema.items():
        if key not in data:
            if field.required:
                raise ProblemFileError(f"{source}: missing required key `{_path(where, key)}`")
            continue
        _check_kind(data[key], field, _path(where, key), source)


def _check_kind(value: Any, field: Field, where: str, source: str) -> None:
    kind = field.kind
    if kind == "str":
        if not isinstance(value, str):
            raise ProblemFileError(f"{source}: `{where}` must be a string; got {value!r}")
        if field.choices and value not in field.choices:
            close = difflib.get_close_matches(value, list(field.choices), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ProblemFileError(f"{source}: `{where}` must be one of "
                                   f"{', '.join(map(repr, field.choices))}; got {value!r}{hint}")
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ProblemFileError(f"{source}: `{where}` must be an integer; got {value!r}")
    elif kind == "float":
        number(value, where, source)
    elif kind == "bool":
        if not isinstance(value, bool):
            raise ProblemFileError(f"{source}: `{where}` must be true or false; got {value!r}")
    elif kind == "table" and not isinstance(value, Mapping):
        raise ProblemFileError(f"{source}: `{where}` must be a table; got {type(value).__name__}")
    elif kind == "list-of-tables" and (
            not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value)):
        raise ProblemFileError(f"{source}: `{where}` must be an array of tables")


def number(value: Any, where: str, source: str) -> float:
    """Return ``value`` as a finite float or raise ProblemFileError."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ProblemFileError(f"{source}: `{where}` must be a number; got {value!r}")
    out = float(value)
    if not np.isfinite(out):
        raise ProblemFileError(f"{source}: `{where}` must be finite; got {value!r}")
    return out


def _numeric_array(value: Any, where: str, source: str) -> NDArray[np.float64]:
    def walk(v: Any) -> None:
        if isinstance(v, list):
            for item in v:
                walk(item)
        elif isinstance(v, bool) or not isinstance(v, int | float):
            raise ProblemFileError(
                f"{source}: `{where}` must contain only numbers; found {v!r}")

    walk(value)
    try:
        arr = np.array(value, dtype=np.float64)
    except ValueError as exc:  # ragged nested lists
        raise ProblemFileError(f"{source}: `{where}` is ragged (rows of unequal length)") from exc
    if not np.all(np.isfinite(arr)):
        raise ProblemFileError(f"{source}: `{where}` contains inf or nan")
    return arr


def matrix(value: Any, where: str, source: str, *, rows: int | None = None,
           cols: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a 2-D float array with optional shape checks."""
    arr = _numeric_array(value, where, source)
    if arr.ndim == 1 and cols == 1:
        arr = arr.reshape(-1, 1)
    elif arr.ndim == 0 and rows in (None, 1) and cols in (None, 1):
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ProblemFileError(f"{source}: `{where}` must be a matrix (array of rows); "
                               f"got shape {arr.shape}")
    if (rows is not None and arr.shape[0] != rows) or (cols is not None and arr.shape[1] != cols):
        want = f"({'any' if rows is None else rows}, {'any' if cols is None else cols})"
        raise ProblemFileError(f"{source}: `{where}` must have shape {want}; got {arr.shape}")
    return arr


def vector(value: Any, where: str, source: str, *, size: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a 1-D float array with an optional length check."""
    arr = _numeric_array(value, where, source)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ProblemFileError(f"{source}: `{where}` must be a list of numbers; got shape "
                               f"{arr.shape}")
    if size is not None and arr.size != size:
        raise ProblemFileError(f"{source}: `{where}` must have {size} entries; got {arr.size}")
    return arr

"""The one JSON policy of selftrig: every result file is strict JSON (RFC 8259).

Python's :mod:`json` writes ``NaN`` and ``Infinity`` by default, which other JSON readers
(JavaScript's ``JSON.parse``, jq, most databases) reject, and each writer of the package
used to choose its own fallback for numpy values. Every file or line of JSON that
selftrig writes goes through :func:`to_jsonable` / :func:`dumps` instead.

The mapping (applied recursively):

============================  ==================================================
Python value                  JSON value
============================  ==================================================
``None``, ``bool``, ``str``   ``null``, ``true``/``false``, string
``int``, ``numpy.integer``    number
finite ``float``/``floating`` number (the same float)
``inf``, ``-inf``, ``nan``    the strings ``"inf"``, ``"-inf"``, ``"nan"``
``numpy.bool_``               ``true``/``false``
``numpy.ndarray``             nested lists (elements mapped as above)
``Mapping``                   object; keys ``str(key)`` (an int key becomes ``"3"``)
``list``, ``tuple``, ``set``  array (a set sorted by its JSON text, for stable files)
dataclass instance            object of its fields (``dataclasses.fields`` order)
``enum.Enum``                 its ``value``, mapped as above
``os.PathLike`` (``Path``)    string (``os.fspath``)
anything else                 the string ``repr(value)`` (a label is never lost)
============================  ==================================================

Non-finite floats become strings rather than ``null`` so that ``inf`` (an unbounded
support, an infinite hold) and ``nan`` (not measured) stay distinguishable; a reader
maps them back with ``float(s)``. :func:`dumps` passes ``allow_nan=False``, so a
non-finite number can never slip through unmapped.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["NON_FINITE", "dumps", "to_jsonable"]

#: How non-finite floats are written (strict JSON has no NaN or Infinity).
NON_FINITE = {math.inf: "inf", -math.inf: "-inf"}


def _float(x: float) -> float | str:
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else NON_FINITE[x]


def to_jsonable(obj: Any) -> Any:
    """Return ``obj`` built from JSON types only, by the mapping of :mod:`selftrig._json`.

    Parameters
    ----------
    obj : object
        Any value: scalars, numpy scalars and arrays, mappings, sequences, sets,
        dataclass instances, enums, paths, or other objects (written as their ``repr``).

    Returns
    -------
    object
        ``None``, ``bool``, ``int``, finite ``float``, ``str``, ``list`` or ``dict`` with
        ``str`` keys, nested; ``json.dumps(result, allow_nan=False)`` always succeeds.

    Notes
    -----
    Cost: one pass over the value (arrays through ``ndarray.tolist``). Recursion follows
    containers; a self-referencing container raises ``RecursionError``.
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, enum.Enum):  # before int/str: an IntEnum is an int
        return to_jsonable(obj.value)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return _float(float(obj))
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):  # complex, datetime64, ...: through Python's scalar
        return to_jsonable(obj.item())
    if isinstance(obj, Mapping):
        return {str(to_jsonable(k)) if not isinstance(k, str) else k: to_jsonable(v)
                for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, set | frozenset):
        items = [to_jsonable(v) for v in obj]
        return sorted(items, key=lambda v: json.dumps(v, sort_keys=True))
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return repr(obj)


def dumps(obj: Any, **kwargs: Any) -> str:
    """Serialise ``obj`` as strict JSON text (:func:`to_jsonable`, then ``json.dumps``).

    Parameters
    ----------
    obj : object
        The value to write (see :func:`to_jsonable` for the mapping).
    **kwargs
        Passed to :func:`json.dumps` (``indent``, ``sort_keys``, ``separators``,
        ``ensure_ascii``); ``allow_nan`` and ``default`` are fixed by the policy.

    Returns
    -------
    str
        JSON text that every strict reader accepts (no ``NaN``/``Infinity``).

    Raises
    ------
    TypeError
        If ``allow_nan`` or ``default`` is passed: the policy fixes them.
    """
    for key in ("allow_nan", "default"):
        if key in kwargs:
            raise TypeError(f"dumps: `{key}` is fixed by the JSON policy of selftrig._json")
    return json.dumps(to_jsonable(obj), allow_nan=False, **kwargs)

"""JSON-lines campaign records: durable appends, tolerant reads, grouped metrics.

Record layout (one JSON object per line)::

    {"job_id": str, "params": {...job without job_id...}, "failed": bool,
     "cause": str | null, "elapsed_s": float, "result": {...worker output...}}

A failed job has ``"failed": true``, ``"cause": "<Type>: <message>"``, a ``"traceback"``
string and an empty ``"result"``.
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from selftrig import _json
from selftrig.errors import InvalidInputError

__all__ = ["MetricsFn", "RecordWriter", "aggregate_records", "mean_metrics", "read_records"]

logger = logging.getLogger(__name__)

MetricsFn = Callable[[list[dict[str, Any]]], Mapping[str, Any]]


def _scan(path: Path) -> tuple[list[dict[str, Any]], int, bool]:
    """Parse a records file.

    Returns ``(records, good_bytes, truncated)``: ``good_bytes`` is the length of the prefix
    made of complete, valid lines; ``truncated`` says an incomplete or unparsable *last* line
    follows it (the signature of a writer killed mid-line). A bad line elsewhere is corruption
    no interruption can cause, so it raises rather than being skipped silently.
    """
    data = path.read_bytes()
    records: list[dict[str, Any]] = []
    pos = 0
    lineno = 0
    while pos < len(data):
        lineno += 1
        end = data.find(b"\n", pos)
        complete = end != -1
        stop = end if complete else len(data)
        raw = data[pos:stop]
        is_last = not complete or stop + 1 >= len(data)
        try:
            rec = json.loads(raw) if raw.strip() else None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            if is_last:
                return records, pos, True
            raise InvalidInputError(
                f"`{path}` line {lineno} is not valid JSON ({exc}); the file is corrupted "
                "beyond a truncated last line"
            ) from exc
        if not complete:
            # No newline: the writer died inside its single write. Even if the bytes happen
            # to parse, treat the line as lost; the job is rerun on resume, never duplicated.
            return records, pos, True
        if rec is not None:
            if not isinstance(rec, dict) or not isinstance(rec.get("job_id"), str):
                raise InvalidInputError(
                    f"`{path}` line {lineno} is not a campaign record (no str 'job_id')"
                )
            records.append(rec)
        pos = stop + 1
    return records, len(data), False


def read_records(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Read every record of a JSON-lines campaign file, in file (completion) order.

    Parameters
    ----------
    path : path-like
        The campaign output file.

    Returns
    -------
    list of dict
        The records. A truncated last line (a writer killed mid-record) is skipped with a
        logged warning.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    InvalidInputError
        If a line other than the last one is not a valid record.
    """
    p = Path(path)
    records, _, truncated = _scan(p)
    if truncated:
        logger.warning("%s: ignored a truncated last line", p)
    return records


class RecordWriter:
    """Append records to a JSON-lines file durably (flush + fsync per record).

    Parameters
    ----------
    path : Path
        Output file; created if absent.
    truncate_to : int, optional
        Cut the file to this many bytes first (drops a truncated last line on resume).

    Notes
    -----
    Each record is encoded completely before anything is written, and written as one
    ``write`` of ``line + "\\n"``, so a kill leaves at most one partial last line, which
    :func:`read_records` and resume tolerate. Cost: one ``fsync`` per record (about 1-10 ms
    on local disks), negligible next to a control simulation.
    """

    def __init__(self, path: Path, *, truncate_to: int | None = None) -> None:
        self.path = path
        self._fh: IO[bytes] = open(path, "ab")  # noqa: SIM115 - closed by close()/__exit__
        if truncate_to is not None:
            self._fh.truncate(truncate_to)
            self._fh.flush()
            os.fsync(self._fh.fileno())

    def write(self, record: Mapping[str, Any]) -> None:
        """Encode ``record`` as one line and make it durable before returning.

        Parameters
        ----------
        record : mapping
            A JSON-serialisable record (one campaign job), written as one line and flushed
            to disk (``fsync``) before this returns.
        """
        line = _json.dumps(record, separators=(",", ":"), sort_keys=False)
        self._fh.write(line.encode("utf-8") + b"\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        """Close the file."""
        self._fh.close()

    def __enter__(self) -> RecordWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _lookup(record: Mapping[str, Any], key: str) -> Any:
    """Value of ``key`` in the record's params, then its result, then its top level."""
    for scope in (record.get("params"), record.get("result")):
        if isinstance(scope, Mapping) and key in scope:
            return scope[key]
    return record.get(key)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, str)


def mean_metrics(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Default metrics: ``mean_<field>`` of every numeric scalar result field.

    Only successful records contribute; booleans count as 0/1 (so a flag's mean is a rate).
    A field missing from some records is averaged over the records that have it. Sums use
    ``math.fsum`` (exactly rounded), so the table does not depend on the completion order.

    Parameters
    ----------
    records : list of dict
        Records of one group of a campaign (as read by
        :func:`~selftrig.campaign.read_records`).

    Returns
    -------
    dict
        ``{"mean_<field>": float}`` sorted by field name.
    """
    values: dict[str, list[float]] = {}
    for rec in records:
        if rec.get("failed"):
            continue
        result = rec.get("result")
        if not isinstance(result, Mapping):
            continue
        for key, value in result.items():
            if _is_number(value):
                values.setdefault(key, []).append(float(value))
    return {f"mean_{k}": math.fsum(v) / len(v) for k, v in sorted(values.items())}


def _sort_key(value: Any) -> tuple[str, str]:
    # Group keys may mix types (None, str, int); compare by type name first so sorting never
    # raises and the table order is deterministic whatever the completion order was.
    return (type(value).__name__, repr(value) if isinstance(value, float) else str(value))


def aggregate_records(
    records: Iterable[Mapping[str, Any]],
    group_by: str | Sequence[str] | None = "method",
    metrics_fn: MetricsFn | None = None,
) -> list[dict[str, Any]]:
    """Group records and compute one metrics row per group.

    Parameters
    ----------
    records : iterable of dict
        Campaign records (see the module docstring).
    group_by : str, sequence of str or None
        Grouping key(s), looked up in each record's ``params``, then its ``result``, then
        its top level; a record lacking a key falls in the group ``None`` for it. ``None``
        puts all records in one group.
    metrics_fn : callable, optional
        ``fn(group_records: list[dict]) -> Mapping[str, Any]`` computing the metric
        columns from *all* records of the group, failed ones included (they carry
        ``"failed": True``). Default: :func:`mean_metrics`.

    Returns
    -------
    list of dict
        One row per group, sorted by group key: the group key columns, ``count``,
        ``failures`` and the metric columns. Ready for :class:`selftrig.report.Table`.

    Raises
    ------
    InvalidInputError
        If ``metrics_fn`` returns something that is not a mapping, or a metric column
        would overwrite a key column, ``count`` or ``failures``.
    """
    keys: list[str] = (
        [] if group_by is None else [group_by] if isinstance(group_by, str) else list(group_by)
    )
    fn = mean_metrics if metrics_fn is None else metrics_fn
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for rec in records:
        gk = tuple(_lookup(rec, k) for k in keys)
        # unhashable key values (lists) are grouped by their JSON text
        gk = tuple(json.dumps(v) if isinstance(v, list | dict) else v for v in gk)
        groups.setdefault(gk, []).append(dict(rec))
    rows = []
    for gk in sorted(groups, key=lambda t: tuple(_sort_key(v) for v in t)):
        members = groups[gk]
        row: dict[str, Any] = dict(zip(keys, gk, strict=True))
        row["count"] = len(members)
        row["failures"] = sum(1 for r in members if r.get("failed"))
        metrics = fn(members)
        if not isinstance(metrics, Mapping):
            raise InvalidInputError(
                f"`metrics_fn` must return a mapping; got {type(metrics).__name__}"
            )
        for name, value in metrics.items():
            if name in row:
                raise InvalidInputError(
                    f"`metrics_fn` returned the column {name!r}, which is a group key or "
                    "one of 'count'/'failures'"
                )
            row[name] = value
        rows.append(row)
    return rows

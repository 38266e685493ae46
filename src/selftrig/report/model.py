"""Report content: sections holding paragraphs, tables, figures, notes and logs.

Plain data only; :func:`selftrig.report.build_report` turns it into HTML. Every string is
treated as text (escaped), never as markup.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from selftrig.errors import InvalidInputError

__all__ = ["Figure", "Section", "Table"]

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@dataclass(frozen=True)
class Table:
    """A table built from a list of row dicts.

    Parameters
    ----------
    rows : sequence of mapping
        One mapping per row; columns are the union of keys in first-seen order, and a
        missing cell is left empty.
    caption : str
        Caption shown above the table.
    columns : sequence of str, optional
        Column order (and selection). Default: all keys.
    float_format : str
        ``format`` spec for floats, e.g. ``".4g"``.
    """

    rows: Sequence[Mapping[str, Any]]
    caption: str = ""
    columns: Sequence[str] | None = None
    float_format: str = ".4g"

    def __post_init__(self) -> None:
        rows = tuple(self.rows)
        for i, row in enumerate(rows):
            if not isinstance(row, Mapping):
                raise InvalidInputError(
                    f"`rows[{i}]` of table {self.caption!r} must be a mapping; "
                    f"got {type(row).__name__}"
                )
        object.__setattr__(self, "rows", rows)
        try:
            format(1.5, self.float_format)
        except ValueError as exc:
            raise InvalidInputError(
                f"`float_format` {self.float_format!r} is not a valid float format spec"
            ) from exc

    def column_names(self) -> list[str]:
        """The columns shown, in order."""
        if self.columns is not None:
            return list(self.columns)
        names: dict[str, None] = {}
        for row in self.rows:
            names.update(dict.fromkeys(row))
        return list(names)


@dataclass(frozen=True)
class Figure:
    """An image embedded in the report.

    Parameters
    ----------
    source : matplotlib Figure, bytes, str or Path
        A matplotlib figure (anything with ``savefig``; rendered to PNG), PNG or SVG bytes,
        SVG text, or the path of a ``.png``/``.svg`` file.
    caption : str
        Caption under the image (also its alt text unless ``alt`` is given).
    alt : str
        Alternative text.
    dpi : int
        Resolution used when rendering a matplotlib figure.
    """

    source: Any
    caption: str = ""
    alt: str = ""
    dpi: int = 110

    def encoded(self) -> tuple[str, bytes]:
        """Return ``(mime_type, data)`` of the image.

        Raises
        ------
        InvalidInputError
            If the source is none of the supported kinds or its bytes are not PNG/SVG.
        """
        src = self.source
        if hasattr(src, "savefig"):
            buf = io.BytesIO()
            src.savefig(buf, format="png", dpi=self.dpi, bbox_inches="tight")
            return "image/png", buf.getvalue()
        if isinstance(src, Path):
            if not src.is_file():
                raise InvalidInputError(f"figure file {str(src)!r} does not exist")
            return _sniff(src.read_bytes(), f"figure file {str(src)!r}")
        if isinstance(src, bytes | bytearray):
            return _sniff(bytes(src), f"figure {self.caption!r}")
        if isinstance(src, str):
            return _sniff(src.encode("utf-8"), f"figure {self.caption!r}")
        raise InvalidInputError(
            f"figure {self.caption!r}: `source` must be a matplotlib figure, PNG/SVG bytes, "
            f"SVG text or a pathlib.Path; got {type(src).__name__}"
        )


def _sniff(data: bytes, what: str) -> tuple[str, bytes]:
    if data.startswith(_PNG_SIGNATURE):
        return "image/png", data
    head = data[:512].lstrip().lower()
    if head.startswith((b"<svg", b"<?xml")) and b"<svg" in data[:4096].lower():
        return "image/svg+xml", data
    raise InvalidInputError(f"{what} is neither PNG nor SVG data")


@dataclass(frozen=True)
class Section:
    """One titled section of a report.

    Parameters
    ----------
    title : str
        Section heading.
    paragraphs : sequence of str
        Text paragraphs, in order.
    tables : sequence of Table or of list-of-dicts
        Tables (a bare list of dicts becomes an uncaptioned :class:`Table`).
    figures : sequence of Figure or of figure sources
        Figures (a bare source becomes an uncaptioned :class:`Figure`).
    notes : sequence of str
        Highlighted remarks (caveats, deviations from the paper).
    logs : sequence of str
        Preformatted text (solver logs, command output), shown verbatim.
    """

    title: str
    paragraphs: Sequence[str] = ()
    tables: Sequence[Table | Sequence[Mapping[str, Any]]] = ()
    figures: Sequence[Any] = ()
    notes: Sequence[str] = ()
    logs: Sequence[str] = ()
    _tables: tuple[Table, ...] = field(init=False, repr=False, compare=False)
    _figures: tuple[Figure, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.title, str) or not self.title.strip():
            raise InvalidInputError(f"`title` must be a non-empty str; got {self.title!r}")
        for name in ("paragraphs", "notes", "logs"):
            value = getattr(self, name)
            if isinstance(value, str):
                raise InvalidInputError(
                    f"section {self.title!r}: `{name}` must be a sequence of str, not one str"
                )
            items = tuple(value)
            for i, item in enumerate(items):
                if not isinstance(item, str):
                    raise InvalidInputError(
                        f"section {self.title!r}: `{name}[{i}]` must be a str; "
                        f"got {type(item).__name__}"
                    )
            object.__setattr__(self, name, items)
        tables = tuple(t if isinstance(t, Table) else Table(rows=t) for t in self.tables)
        figures = tuple(f if isinstance(f, Figure) else Figure(source=f) for f in self.figures)
        object.__setattr__(self, "_tables", tables)
        object.__setattr__(self, "_figures", figures)

    @property
    def table_objects(self) -> tuple[Table, ...]:
        """The tables as :class:`Table` objects."""
        return self._tables

    @property
    def figure_objects(self) -> tuple[Figure, ...]:
        """The figures as :class:`Figure` objects."""
        return self._figures

"""Self-contained HTML report: one file, images inlined, no network access needed."""

from __future__ import annotations

import base64
import math
import os
import platform
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from html import escape
from importlib import resources
from pathlib import Path
from typing import Any

from selftrig import _json
from selftrig._env import package_versions
from selftrig.errors import InvalidInputError
from selftrig.report.model import Figure, Section, Table

__all__ = ["RECONSTRUCTION_NOTICE", "REPORT_PACKAGES", "build_report", "environment"]

RECONSTRUCTION_NOTICE = (
    "The RSTMPC baseline (Brunner, Heemels and Allgöwer) is a reconstruction: the original "
    "paper's text could not be obtained, so its optimal control problem, its triggering rule "
    "and its parameters are reconstructed from the robust tube-MPC literature and checked "
    "numerically. Comparisons with it are comparisons with this reconstruction, not with the "
    "published method."
)

REPORT_PACKAGES = ("selftrig", "numpy", "scipy", "highspy", "matplotlib")

# Forbids every fetch (scripts, fonts, styles, images from the network): a browser opening
# the report offline renders exactly what a browser online would.
_CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"


def environment() -> dict[str, Any]:
    """Versions of the packages behind the results, the machine and the generation date."""
    versions = package_versions(REPORT_PACKAGES)
    return {
        "versions": versions,
        "machine": {
            "node": platform.node(),
            "platform": platform.platform(),
            "processor": platform.machine(),
            "cpu_count": os.cpu_count(),
        },
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def _t(text: object) -> str:
    return escape(str(text), quote=True)


def _cell(value: Any, float_format: str) -> tuple[str, bool]:
    """Text of one table cell and whether it is numeric (right-aligned)."""
    if value is None:
        return "", False
    if isinstance(value, bool):
        return str(value), False
    if isinstance(value, float):
        return (format(value, float_format) if math.isfinite(value) else str(value)), True
    if isinstance(value, int):
        return str(value), True
    if isinstance(value, Mapping | list | tuple):
        return _json.dumps(value), False
    return str(value), False


def _table_html(table: Table) -> str:
    cols = table.column_names()
    out = ["<table>"]
    if table.caption:
        out.append(f"<caption>{_t(table.caption)}</caption>")
    out.append("<thead><tr>" + "".join(f'<th scope="col">{_t(c)}</th>' for c in cols)
               + "</tr></thead><tbody>")
    for row in table.rows:
        cells = []
        for c in cols:
            text, numeric = _cell(row.get(c), table.float_format)
            cls = ' class="num"' if numeric else ""
            cells.append(f"<td{cls}>{_t(text)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _figure_html(fig: Figure) -> str:
    mime, data = fig.encoded()
    # SVG goes in an <img> data URI, not inline markup: a browser never runs scripts or
    # fetches resources of an SVG loaded as an image, so untrusted SVG stays inert.
    uri = f"data:{mime};base64," + base64.b64encode(data).decode("ascii")
    alt = fig.alt or fig.caption or "figure"
    cap = f"<figcaption>{_t(fig.caption)}</figcaption>" if fig.caption else ""
    return f'<figure><img src="{uri}" alt="{_t(alt)}">{cap}</figure>'


def _section_html(section: Section, anchor: str) -> str:
    out = [f'<section id="{anchor}">', f"<h2>{_t(section.title)}</h2>"]
    out.extend(f"<p>{_t(p)}</p>" for p in section.paragraphs)
    out.extend(f'<div class="note" role="note">{_t(n)}</div>' for n in section.notes)
    out.extend(_table_html(t) for t in section.table_objects)
    out.extend(_figure_html(f) for f in section.figure_objects)
    out.extend(f"<pre>{_t(log)}</pre>" for log in section.logs)
    out.append("</section>")
    return "\n".join(out)


def _value_html(value: Any) -> str:
    if isinstance(value, Mapping | list | tuple):
        return _t(_json.dumps(value, indent=None, ensure_ascii=False))
    return _t(value)


def _dl(items: Mapping[str, Any]) -> str:
    rows = "".join(f"<dt>{_t(k)}</dt><dd>{_value_html(v)}</dd>" for k, v in items.items())
    return f'<dl class="meta">{rows}</dl>'


def _metadata_html(user: Mapping[str, Any], env: Mapping[str, Any]) -> str:
    out = ['<section id="metadata">', "<h2>Metadata</h2>"]
    if user:
        out.append("<h3>Run</h3>")
        out.append(_dl(user))
    out.append("<h3>Versions</h3>")
    out.append(_dl(env["versions"]))
    out.append("<h3>Machine</h3>")
    out.append(_dl({**env["machine"], "date (UTC)": env["date"]}))
    out.append("</section>")
    return "\n".join(out)


def build_report(
    sections: Sequence[Section],
    out_path: str | os.PathLike[str],
    *,
    title: str,
    metadata: Mapping[str, Any] | None = None,
    notices: Sequence[str] = (RECONSTRUCTION_NOTICE,),
) -> Path:
    """Write one self-contained HTML report and return its path.

    Parameters
    ----------
    sections : sequence of Section
        Report body, in order.
    out_path : path-like
        Output ``.html`` file (parent directories are created; written atomically).
    title : str
        Page title and main heading.
    metadata : mapping, optional
        Run metadata shown in the metadata block: parameters, seed, scenario, command line.
        Package versions (selftrig, numpy, scipy, highspy, matplotlib, python), the machine
        and the date are added automatically.
    notices : sequence of str
        Texts of the highlighted notice box at the top of the page; by default the
        statement that the RSTMPC baseline is a reconstruction. An empty sequence removes
        the box.

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    InvalidInputError
        If ``title`` is empty, a section is not a :class:`Section`, or a figure or table is
        malformed.

    Notes
    -----
    All text is HTML-escaped; figures are base64 data URIs (PNG, or SVG as an image); the
    style sheet is inlined, and a Content-Security-Policy forbids any network fetch, so the
    file renders identically offline. Cost: linear in the image bytes (base64 adds 33 %).
    """
    if not isinstance(title, str) or not title.strip():
        raise InvalidInputError(f"`title` must be a non-empty str; got {title!r}")
    sections = list(sections)
    for i, sec in enumerate(sections):
        if not isinstance(sec, Section):
            raise InvalidInputError(
                f"`sections[{i}]` must be a selftrig.report.Section; got {type(sec).__name__}"
            )
    if isinstance(notices, str):
        raise InvalidInputError("`notices` must be a sequence of str, not one str")
    user_meta = dict(metadata or {})
    for key in user_meta:
        if not isinstance(key, str):
            raise InvalidInputError(f"`metadata` keys must be str; got {key!r}")
    env = environment()
    css = resources.files("selftrig.report").joinpath("style.css").read_text(encoding="utf-8")

    body = [f"<header><h1>{_t(title)}</h1>",
            f'<p class="generated">Generated {_t(env["date"])} by selftrig '
            f'{_t(env["versions"]["selftrig"])}</p></header>']
    if notices:
        body.append('<aside class="notice" role="note" id="notice">'
                    "<h2>Notice: reconstructed baseline</h2>"
                    + "".join(f"<p>{_t(n)}</p>" for n in notices) + "</aside>")
    anchors = [f"s{i + 1}" for i in range(len(sections))]
    toc = "".join(f'<li><a href="#{a}">{_t(s.title)}</a></li>'
                  for a, s in zip(anchors, sections, strict=True))
    body.append(f'<nav><h2>Contents</h2><ol>{toc}<li><a href="#metadata">Metadata</a></li>'
                "</ol></nav>")
    body.append("<main>")
    body.extend(_section_html(s, a) for s, a in zip(sections, anchors, strict=True))
    body.append("</main>")
    body.append(_metadata_html(user_meta, env))
    body.append("<footer>Self-contained report: no external resources.</footer>")

    doc = "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_t(title)}</title>",
        f"<style>\n{css}</style>",
        "</head>",
        "<body>",
        *body,
        "</body>",
        "</html>",
        "",
    ])
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + f".tmp{os.getpid()}")
    tmp.write_text(doc, encoding="utf-8")
    os.replace(tmp, out)
    return out

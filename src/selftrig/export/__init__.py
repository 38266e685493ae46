"""Export of the online decision of Algorithm 1 as dependency-free C99 (issue #13).

``export_c(controller, dir, prefix="selftrig")`` writes ``PREFIX.h``, ``PREFIX.c``,
``PREFIX_data.c`` and an example ``main.c``; :func:`export_problem_file` does the same from a
problem file (the CLI's ``selftrig export-c``). :mod:`selftrig.export.build` compiles and
loads an export through ctypes (tests, benchmarks).
"""

from __future__ import annotations

from selftrig.export.c import EXPORT_RULES, STATUS, ExportResult, export_c, export_problem_file

__all__ = ["EXPORT_RULES", "STATUS", "ExportResult", "export_c", "export_problem_file"]

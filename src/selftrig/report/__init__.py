"""Self-contained HTML reports (figures, tables, logs, metadata, reconstruction notice).

Example::

    from selftrig.report import Figure, Section, Table, build_report
    build_report([Section("Example 2", paragraphs=["..."], tables=[Table(rows, caption="Metrics")],
                          figures=[Figure(fig, caption="State trajectory")])],
                 "report.html", title="selftrig: Example 2", metadata={"seed": 0})
"""

from selftrig.report.html import RECONSTRUCTION_NOTICE, REPORT_PACKAGES, build_report, environment
from selftrig.report.model import Figure, Section, Table

__all__ = [
    "RECONSTRUCTION_NOTICE",
    "REPORT_PACKAGES",
    "Figure",
    "Section",
    "Table",
    "build_report",
    "environment",
]

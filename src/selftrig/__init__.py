"""selftrig: robust self-triggered control via reachability analysis.

Quick use::

    import selftrig
    problem = selftrig.scenarios.load("example1")
    ctrl = selftrig.SelfTriggeredController(problem, solver="exact")
    d = ctrl.decide(0, problem_x0)   # d.u, d.hold, d.next_sample, d.certificate

The public names below are imported lazily so that ``import selftrig`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    "Polytope": "selftrig.sets",
    "Problem": "selftrig.systems",
    "Tolerance": "selftrig.tolerance",
    "DEFAULT_TOL": "selftrig.tolerance",
    "compute_tube": "selftrig.reachability",
    "minimal_horizon": "selftrig.reachability",
    "TargetTube": "selftrig.reachability",
    "SelfTriggeredController": "selftrig.control",
    "min_sampling_control": "selftrig.control",
    "Decision": "selftrig.control.base",
    "simulate": "selftrig.simulation",
    "lqr": "selftrig.systems.lqr",
    "export_c": "selftrig.export",
}
_SUBMODULES = ("errors", "optim", "sets", "systems", "reachability", "invariant", "control",
               "baselines", "simulation", "scenarios", "campaign", "report", "experiments",
               "plotting", "planning", "tolerance", "export")

__all__ = [*_LAZY, *_SUBMODULES, "__version__"]  # noqa: PLE0604 (names of the lazy table)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name in _SUBMODULES:
        return importlib.import_module(f"selftrig.{name}")
    raise AttributeError(f"module 'selftrig' has no attribute {name!r}")

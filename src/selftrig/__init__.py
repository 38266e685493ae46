"""selftrig: robust self-triggered control via reachability analysis.

From a problem file, with the file's ``[tube]``, ``[controller]`` and ``[cost]`` options
(what ``selftrig run`` does; building Example 1's terminal set and tube takes about 1 s)::

    import selftrig
    scenario = selftrig.scenarios.load("example1")
    ctrl = selftrig.SelfTriggeredController(scenario)
    d = ctrl.decide(0, scenario.problem.x0)   # d.u, d.hold, d.next_sample, d.certificate

The public names below are imported lazily so that ``import selftrig`` stays cheap.

Examples
--------
A problem built in code: the scalar integrator ``x+ = x + u + w`` with ``|u| <= 1``,
``|w| <= 0.1``, ``|x| <= 5`` and the target ``|x| <= 1`` at N = 3.

>>> import selftrig
>>> from selftrig import Polytope, Problem, SelfTriggeredController
>>> box = Polytope.box
>>> problem = Problem.time_invariant(
...     A=[[1.0]], B=[[1.0]], U=box([-1.0], [1.0]), W=box([-0.1], [0.1]),
...     X=box([-5.0], [5.0]), terminal=box([-1.0], [1.0]), horizon=3, x0=[2.0])
>>> ctrl = SelfTriggeredController(problem)   # computes the target tube X*_0..X*_3
>>> d = ctrl.decide(0, problem.x0)
>>> d.hold, d.next_sample
(3, 3)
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

"""Shared fixtures of the C export tests: controllers, exports built in their own temp dirs."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from selftrig.export import export_c
from selftrig.export.build import CLibrary, compile_shared, find_c_compiler

CC = find_c_compiler()
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler found ($CC, cc, gcc, clang)")


def sample_in(S: Any, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` states uniform in the polytope ``S`` (rejection from its bounding box)."""
    V = S.vertices()
    lo, hi = V.min(axis=0), V.max(axis=0)
    out: list[np.ndarray] = []
    got = 0
    while got < n:
        X = rng.uniform(lo, hi, size=(4 * n, V.shape[1]))
        X = X[np.all(S.b >= X @ S.A.T, axis=1)]
        out.append(X)
        got += X.shape[0]
    return np.vstack(out)[:n]


def example_controller(name: str, rule: str | None = None) -> Any:
    """The controller of a shipped example with the file's options (rule overridable)."""
    from selftrig.control import SelfTriggeredController
    from selftrig.reachability import compute_tube
    from selftrig.scenarios import build_problem, load

    sc = load(name)
    built = build_problem(sc)
    tube = compute_tube(built.problem)
    return SelfTriggeredController(
        tube, solver="exact", input_rule=rule or sc.controller.get("input_rule", "least-cost"),
        reference_gain=built.K, Q=sc.Q, R=sc.R)


def example3_controller(rule: str = "least-cost") -> Any:
    """Example 3, case 1 (two inputs, Algorithm 1): the planner's tube and problem."""
    from selftrig.control import SelfTriggeredController
    from selftrig.planning import load_example
    from selftrig.scenarios import load

    pp = load_example(load("example3"))
    case = next(c for c in pp.cases if c.method == "algorithm1")
    compiled = pp.compile(case.W)
    return SelfTriggeredController(compiled.tube, solver="exact", input_rule=rule)


@pytest.fixture(scope="module")
def build(tmp_path_factory: pytest.TempPathFactory) -> Callable[[Any, str], tuple[Any, CLibrary]]:
    """Export + compile + load a controller, each in its own temp dir."""

    def _build(ctrl: Any, prefix: str) -> tuple[Any, CLibrary]:
        d = tmp_path_factory.mktemp(prefix)
        res = export_c(ctrl, d, prefix)
        lib = compile_shared(d, prefix)
        return res, CLibrary(lib, prefix, res.nx, res.nu)

    return _build


def undefined_symbols(lib: Path) -> list[str]:
    """Undefined non-weak symbols of a shared library (``nm -u``)."""
    out = subprocess.run(["nm", "-u", str(lib)], capture_output=True, text=True, check=True)
    names = []
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[-2] in ("U",):
            names.append(parts[-1])
    return names

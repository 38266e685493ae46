"""Every script in examples/ runs headless; the tutorial's Python and TOML agree."""

from __future__ import annotations

import os
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))


def test_examples_exist() -> None:
    """The tutorial's scripts and problem file are present."""
    names = {p.name for p in EXAMPLES.iterdir()}
    assert {"own_system.py", "from_toml.py", "own_problem.toml"} <= names


@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_example_runs_headless(script: Path, tmp_path: Path) -> None:
    """The script exits 0 in a fresh interpreter with MPLBACKEND=Agg in a temp cwd."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip()
    assert list(tmp_path.iterdir()) == []  # nothing written into the cwd


def test_own_system_writes_figure(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """own_system.main writes a non-empty PNG into the given directory."""
    monkeypatch.chdir(tmp_path)
    ns = runpy.run_path(str(EXAMPLES / "own_system.py"))
    path = ns["main"](tmp_path / "fig")
    assert path.suffix == ".png" and path.stat().st_size > 1000


def test_python_and_toml_tutorial_define_the_same_problem() -> None:
    """examples/own_system.py and examples/own_problem.toml describe one problem."""
    from selftrig.scenarios import build_problem, load

    py = runpy.run_path(str(EXAMPLES / "own_system.py"))["build"]()
    toml = build_problem(load(str(EXAMPLES / "own_problem.toml"))).problem
    assert py.N == toml.N
    np.testing.assert_allclose(py.x0, toml.x0)
    for k in range(py.N):
        np.testing.assert_allclose(py.A[k], toml.A[k])
        np.testing.assert_allclose(py.B[k], toml.B[k])
        assert py.U[k].is_equivalent(toml.U[k]) and py.W[k].is_equivalent(toml.W[k])
    for k in range(py.N + 1):
        assert py.X[k].is_equivalent(toml.X[k])

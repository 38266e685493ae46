"""The exported files: refusals, determinism, exact floats, header metadata."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from selftrig import __version__
from selftrig.control import SelfTriggeredController
from selftrig.errors import InvalidInputError
from selftrig.export import export_c, export_problem_file
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem

from .conftest import example_controller


def _three_input_controller() -> SelfTriggeredController:
    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    B = np.array([[0.1, 0.0, 0.05], [0.0, 0.1, 0.05]])
    pb = Problem.time_invariant(
        A, B, U=Polytope.box([-1.0] * 3, [1.0] * 3), W=Polytope.box([-0.01] * 2, [0.01] * 2),
        X=Polytope.box([-5.0] * 2, [5.0] * 2), terminal=Polytope.box([-1.0] * 2, [1.0] * 2),
        horizon=2)
    return SelfTriggeredController(compute_tube(pb), solver="exact", input_rule="least-cost")


@pytest.fixture(scope="module")
def ex1() -> SelfTriggeredController:
    """Example 1 with the file's options."""
    return example_controller("example1")


def test_refuses_three_inputs(tmp_path: Path) -> None:
    """Three inputs are refused at export time with a typed error naming the limit."""
    with pytest.raises(InvalidInputError, match=r"3 inputs.*one or two inputs"):
        export_c(_three_input_controller(), tmp_path)


def test_refuses_non_unique_rules(tmp_path: Path) -> None:
    """'solver' (any nu) and 'max-margin' (two inputs) have no unique answer: refused."""
    from .conftest import example3_controller

    ctrl = example_controller("example1", rule="solver")
    with pytest.raises(InvalidInputError, match="input_rule"):
        export_c(ctrl, tmp_path)
    ctrl2 = example3_controller(rule="max-margin")
    with pytest.raises(InvalidInputError, match="max-margin"):
        export_c(ctrl2, tmp_path)


def test_refuses_cost_bounded_hold_rule(tmp_path: Path, ex1: SelfTriggeredController) -> None:
    """Only the largest hold (hold_rule 'max') is exported."""
    ctrl = SelfTriggeredController(ex1.tube, solver="exact", input_rule="least-cost",
                                   hold_rule="cost-bounded", beta=1.5)
    with pytest.raises(InvalidInputError, match="hold_rule"):
        export_c(ctrl, tmp_path)


def test_refuses_paper_milp_and_bad_prefix(tmp_path: Path, ex1: SelfTriggeredController) -> None:
    """paper-milp rows differ from the exact ones; the prefix must be a C identifier."""
    ctrl = SelfTriggeredController(ex1.tube, solver="paper-milp", input_rule="least-cost")
    with pytest.raises(InvalidInputError, match="paper-milp"):
        export_c(ctrl, tmp_path)
    for bad in ("1abc", "a-b", "int", ""):
        with pytest.raises(InvalidInputError, match="prefix"):
            export_c(ex1, tmp_path, bad)


def test_export_twice_is_byte_identical(tmp_path: Path, ex1: SelfTriggeredController) -> None:
    """Two exports of the same controller give byte-identical files."""
    a = export_c(ex1, tmp_path / "a", "ctl")
    b = export_c(ex1, tmp_path / "b", "ctl")
    for key, path in a.files.items():
        assert path.read_bytes() == b.files[key].read_bytes(), key
    assert {p.name for p in a.files.values()} == {"ctl.h", "ctl.c", "ctl_data.c", "main.c"}


def test_floats_are_exact_hex(tmp_path: Path, ex1: SelfTriggeredController) -> None:
    """Every right-hand side of the tables is written as a hex float that parses back exactly."""
    res = export_c(ex1, tmp_path, "ctl")
    text = res.files["data"].read_text()
    m = re.search(r"s0_b\[\d+\] = \{(.*?)\};", text, re.S)
    o = re.search(r"s0_orig\[\d+\] = \{(.*?)\};", text, re.S)
    assert m is not None and o is not None
    vals = [float.fromhex(t) for t in m.group(1).replace("\n", " ").split(",")]
    orig = [int(t) for t in o.group(1).replace("\n", " ").split(",")]
    # one input: the rows of a step are reordered by the sign of a; `orig` maps them back
    assert vals == ex1.tables.tables[0].b_exact[orig].tolist()
    assert "static const double" in text


def test_header_names_version_hashes_licence(tmp_path: Path, ex1: SelfTriggeredController) -> None:
    """The header comment has the version, both hashes, the options and the licence."""
    res = export_c(ex1, tmp_path, "ctl")
    head = res.files["header"].read_text()
    assert f"selftrig {__version__}" in head
    assert res.problem_hash in head and res.options_hash in head
    assert re.fullmatch(r"[0-9a-f]{64}", res.problem_hash)
    assert "SPDX-License-Identifier: MIT-0" in head
    assert '"input_rule": "least-cost"' in head
    assert "int ctl_decide(int k, const double x[CTL_NX], double u[CTL_NU], int *hold);" in head
    for code in ("CTL_OK 0", "CTL_OUTSIDE", "CTL_BAD_K", "CTL_NONFINITE", "CTL_NO_INPUT"):
        assert f"#define {code}" in head


def test_hash_changes_with_options(tmp_path: Path, ex1: SelfTriggeredController) -> None:
    """Another input rule gives another options hash, the same problem hash."""
    a = export_c(ex1, tmp_path / "a", "ctl")
    other = SelfTriggeredController(ex1.tube, solver="exact", input_rule="max-margin")
    b = export_c(other, tmp_path / "b", "ctl")
    assert a.problem_hash == b.problem_hash
    assert a.options_hash != b.options_hash


def test_export_problem_file(tmp_path: Path) -> None:
    """A problem file is exported with its [controller] options (the CLI's entry point)."""
    from selftrig.scenarios import scenario_path

    res = export_problem_file(scenario_path("example1"), tmp_path, "ex1")
    assert res.nu == 1 and res.files["source"].exists()
    assert '"input_rule": "least-cost"' in res.files["header"].read_text()


def test_refuses_a_controller_with_a_tail(tmp_path: Path) -> None:
    """A controller that runs past N (a tail) is refused at export time with a clear message."""
    from selftrig.scenarios import build_problem, load

    ctrl = SelfTriggeredController(build_problem(load("example1", variant="forever")))
    with pytest.raises(InvalidInputError, match="tail"):
        export_c(ctrl, tmp_path / "c")

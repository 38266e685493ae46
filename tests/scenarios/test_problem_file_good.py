"""Valid problem files: the shipped examples and the tutorial file parse and build."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scenario_files import TIME_VARYING, TINY, edit, parse

from selftrig.reachability import compute_tube
from selftrig.scenarios import build_problem, list_scenarios, load, scenario_path
from selftrig.systems import Problem

ROOT = Path(__file__).resolve().parents[2]


def test_shipped_scenarios_are_listed() -> None:
    """The paper's examples ship as data files inside the package."""
    names = list_scenarios()
    assert {"example1", "example2"} <= set(names)
    for name in names:
        assert scenario_path(name).is_file()
        assert load(name).description


def test_example1_builds_mrpi_terminal_and_minimal_horizon() -> None:
    """Example 1: epsilon-mRPI terminal set of A + B K inside X, minimal horizon from x0."""
    sc = load("example1")
    assert sc.horizon == "minimal" and sc.sets["terminal"].kind == "mrpi"
    built = build_problem(sc)
    pb = built.problem
    assert built.K is not None and built.K.shape == (1, 2)
    assert built.info["terminal"]["epsilon"] == pytest.approx(1e-3)
    assert built.terminal.is_bounded() and not built.terminal.is_empty()
    assert built.terminal.is_subset(pb.X[0])
    # robust positive invariance of the terminal set under u = K x (Rakovic et al.)
    A_cl = pb.A[0] + pb.B[0] @ built.K
    assert (A_cl @ built.terminal + pb.W[0]).is_subset(built.terminal)
    # minimality (Remark 3.2): x0 is in X*_0 at N but not at N - 1
    N = pb.N
    assert built.info["horizon"]["N"] == N
    tube = compute_tube(pb)
    assert tube.sets[0].contains(pb.x0)
    shorter = Problem.time_invariant(pb.A[0], pb.B[0], U=pb.U[0], W=pb.W[0], X=pb.X[0],
                                     terminal=built.terminal, horizon=N - 1)
    assert not compute_tube(shorter).sets[0].contains(pb.x0)


def test_example2_is_time_varying_with_per_interval_inputs() -> None:
    """Example 2: singular A_k for k >= 6 and the input bound 0.2 on the last segment."""
    built = build_problem(load("example2"))
    pb = built.problem
    assert pb.N == 10 and not pb.is_time_invariant
    assert all(np.linalg.matrix_rank(pb.A[k]) == 2 for k in range(6))
    assert all(np.linalg.matrix_rank(pb.A[k]) == 1 for k in range(6, 10))
    hi = [float(U.support(np.ones(1))) for U in pb.U]
    assert hi == [1.0] * 6 + [0.2] * 4
    assert pb.X[10].is_subset(pb.X[0])
    np.testing.assert_array_equal(pb.x0, [10.0, -2.0])


def test_variant_overrides_sets_and_notes() -> None:
    """`[variants.as-printed]` replaces the terminal set and the notes, keeps the rest."""
    base, var = load("example2"), load("example2", variant="as-printed")
    assert var.name == "example2-as-printed"
    assert var.sets["terminal"].params["upper"] == [0.01, 0.01]
    assert base.sets["terminal"].params["upper"] == [0.1, 0.1]
    assert var.notes != base.notes and len(var.notes) == 1
    assert var.sets["disturbance"].params == base.sets["disturbance"].params
    assert len(var.segments) == len(base.segments)


def test_time_varying_segments_override_shared_sets() -> None:
    """A segment's own input set wins on its steps; the [sets] entry covers the others."""
    pb = build_problem(parse(TIME_VARYING)).problem
    assert pb.N == 4
    hi = [float(U.support(np.ones(1))) for U in pb.U]
    assert hi == [1.0, 1.0, 0.5, 0.5]
    np.testing.assert_allclose(pb.A[2], [[1.0, 0.0], [0.0, 0.9]])


@pytest.mark.parametrize(("new", "check"), [
    pytest.param("disturbance = { vertices = [[0.02, 0.02], [-0.02, 0.02], [0.0, -0.02]] }",
                 lambda W: W.n_constraints == 3, id="vertices"),
    pytest.param("disturbance = { zero = true }", lambda W: W.contains(np.zeros(2))
                 and not W.contains(np.array([1e-3, 0.0])), id="zero"),
    pytest.param("disturbance = { hrep = { A = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], "
                 "[0.0, -1.0]], b = [0.02, 0.02, 0.01, 0.01] } }",
                 lambda W: W.contains(np.array([0.02, 0.01]))
                 and not W.contains(np.array([0.0, 0.02])), id="hrep"),
])
def test_set_kinds(new: str, check) -> None:
    """Vertex lists, {0} and H-representations are read as the intended sets."""
    text = edit(TINY, "disturbance = { box = { lower = [-0.02, -0.02], upper = [0.02, 0.02] } }",
                new)
    W = build_problem(parse(text)).problem.W[0]
    assert check(W)


def test_several_initial_states() -> None:
    """`initial.states` gives several x0; build_problem picks one by index."""
    sc = parse(edit(TINY, "x0 = [1.5, 0.0]", "states = [[1.5, 0.0], [-1.0, 0.5]]"))
    assert len(sc.x0) == 2
    np.testing.assert_array_equal(build_problem(sc, x0_index=1).problem.x0, [-1.0, 0.5])


def test_tutorial_problem_file_is_valid() -> None:
    """examples/own_problem.toml parses, builds, and its x0 is in X*_0."""
    built = build_problem(load(str(ROOT / "examples" / "own_problem.toml")))
    tube = compute_tube(built.problem)
    assert tube.sets[0].contains(built.problem.x0)


def test_python_code_in_a_string_is_just_a_string(tmp_path) -> None:
    """Problem files are data: code in a string value is never executed."""
    marker = tmp_path / "executed"
    payload = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    text = edit(TINY, 'description = "double integrator, box sets, N = 5"',
                f"description = {payload!r}")
    text = text.replace('name = "tiny"', f"name = {payload!r}")
    path = tmp_path / "p.toml"
    path.write_text(text)
    sc = load(str(path))
    build_problem(sc)
    assert sc.description == payload and sc.name == payload
    assert not marker.exists()

"""From a problem file to a controller in Python: the file's [controller], [cost] and [tube]."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from problem_texts import tiny_problem
from selftrig import SelfTriggeredController
from selftrig.errors import ProblemFileError
from selftrig.scenarios import build_problem, load, parse_scenario
from selftrig.scenarios.build import tube_kwargs

# R = 5 makes the least-cost input clearly differ from the identity-weight one
WEIGHTED = tiny_problem("weighted", 5, """\
[controller]
solver = "exact"
input_rule = "least-cost"
""").replace("R = [[0.1]]", "R = [[5.0]]").replace("Q = [[1.0, 0.0], [0.0, 1.0]]",
                                                   "Q = [[4.0, 0.0], [0.0, 0.5]]")


def _write(tmp_path: Path, text: str, name: str = "p.toml") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_loaded_scenario_is_accepted_and_uses_cost(tmp_path: Path) -> None:
    """SelfTriggeredController(load(file)) takes Q and R from [cost], not identities."""
    sc = load(_write(tmp_path, WEIGHTED))
    ctrl = SelfTriggeredController(sc)
    assert np.array_equal(ctrl.Q, sc.Q) and np.array_equal(ctrl.R, sc.R)
    x0 = sc.problem.x0
    u_file = ctrl.decide(0, x0).u
    u_identity = SelfTriggeredController(sc.target_tube(), Q=np.eye(2), R=np.eye(1)).decide(
        0, x0).u
    assert not np.allclose(u_file, u_identity)  # the weights matter for this x0
    explicit = SelfTriggeredController(sc.target_tube(), Q=sc.Q, R=sc.R, reference_gain=sc.built.K)
    assert np.allclose(explicit.decide(0, x0).u, u_file)


def test_built_problem_is_accepted(tmp_path: Path) -> None:
    """A BuiltProblem gives the same controller options and the same first input."""
    sc = load(_write(tmp_path, WEIGHTED))
    built = build_problem(sc)
    a = SelfTriggeredController(built).decide(0, built.problem.x0)
    b = SelfTriggeredController(sc).decide(0, built.problem.x0)
    assert a.hold == b.hold and np.allclose(a.u, b.u)


def test_controller_table_sets_solver_and_rule(tmp_path: Path) -> None:
    """[controller] solver/input_rule are used; explicit arguments still win."""
    text = WEIGHTED.replace('input_rule = "least-cost"', 'input_rule = "max-margin"').replace(
        'solver = "exact"', 'solver = "exact-milp"')
    sc = load(_write(tmp_path, text))
    ctrl = SelfTriggeredController(sc)
    assert (ctrl.solver, ctrl.input_rule) == ("exact-milp", "max-margin")
    assert SelfTriggeredController(sc, solver="exact").solver == "exact"
    assert sc.methods == ("algorithm1-exact-milp/max-margin",)  # the default comparison


def test_tube_table_is_validated() -> None:
    """[tube]: unknown keys, wrong kinds and out-of-range values are ProblemFileErrors."""
    base = tiny_problem("t", 3, "")
    cases = {
        '[tube]\nmethod = "exakt"\n': "`tube.method` must be one of",
        "[tube]\ncomplexity = 0\n": "`tube.complexity` must be an integer >= 1",
        '[tube]\ncomplexity = "ten"\n': "`tube.complexity` must be an integer",
        "[tube]\nbudget_seconds = -1\n": "`tube.budget_seconds` must be > 0",
        "[tube]\nbudget_facets = 0\n": "`tube.budget_facets` must be an integer >= 1",
        "[tube]\nmargin = -1e-3\n": "`tube.margin` must be >= 0",
        "[tube]\nmargn = 1e-3\n": "unknown key `tube.margn` (did you mean `margin`?)",
        '[tube]\nmethod = "exact"\ncomplexity = 4\n': "applies to the inner and auto",
    }
    import tomllib

    for tail, message in cases.items():
        with pytest.raises(ProblemFileError, match=None) as info:
            parse_scenario(tomllib.loads(base + tail), "my.toml")
        assert message in str(info.value), (tail, str(info.value))


def test_tube_kwargs_only_given_keys() -> None:
    """No [tube] gives compute_tube(problem) unchanged; given keys pass through as is."""
    import tomllib

    plain = parse_scenario(tomllib.loads(tiny_problem("t", 3, "")), "my.toml")
    assert tube_kwargs(plain) == {}
    sc = parse_scenario(tomllib.loads(tiny_problem(
        "t", 3, '[tube]\nmethod = "exact"\nmargin = 0.0\nbudget_facets = 500\n')), "my.toml")
    assert tube_kwargs(sc) == {"method": "exact", "margin": 0.0, "budget_facets": 500}
    flagged = sc.with_tube(budget_seconds=30.0, complexity=None)
    assert tube_kwargs(flagged)["budget_seconds"] == 30.0
    assert "complexity" not in tube_kwargs(flagged)


def test_tube_margin_of_the_file_reaches_the_tube(tmp_path: Path) -> None:
    """`tube.margin = 0.0` in the file gives a tube with margin 0 (the default is 1e-8)."""
    exact = load(_write(tmp_path, tiny_problem("t", 3, "[tube]\nmargin = 0.0\n")))
    default = load(_write(tmp_path, tiny_problem("t", 3, ""), "d.toml"))
    assert float(exact.target_tube().margin) == 0.0
    assert float(default.target_tube().margin) > 0.0


def test_replace_does_not_copy_the_cache(tmp_path: Path) -> None:
    """dataclasses.replace of a scenario builds its own problem (no stale cached tube)."""
    sc = load(_write(tmp_path, tiny_problem("t", 3, "")))
    assert sc.problem.N == 3
    longer = dataclasses.replace(sc, horizon=5)
    assert longer.problem.N == 5


def test_scenario_repr_is_one_line(tmp_path: Path) -> None:
    """repr of a scenario and of a built problem is one short line."""
    sc = load(_write(tmp_path, WEIGHTED))
    for text in (repr(sc), repr(sc.built), repr(sc.target_tube())):
        assert "\n" not in text and len(text) < 300, text

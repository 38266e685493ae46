"""Bad problem files: every malformed input raises a typed error with a precise message."""

from __future__ import annotations

import re

import pytest
from scenario_files import TIME_VARYING, TINY, edit, parse

from selftrig.errors import (
    EmptySetError,
    InfeasibleProblemError,
    ProblemFileError,
    UnboundedSetError,
)
from selftrig.experiments.common import compute_offline
from selftrig.scenarios import build_problem, load
from selftrig.scenarios.files import load_file

BOX_X = "state = { box = { lower = [-5.0, -2.0], upper = [5.0, 2.0] } }"
BOX_U = "input = { box = { lower = [-1.0], upper = [1.0] } }"
BOX_W = "disturbance = { box = { lower = [-0.02, -0.02], upper = [0.02, 0.02] } }"
BOX_T = "terminal = { box = { lower = [-1.0, -1.0], upper = [1.0, 1.0] } }"
A_TI = "A = [[1.0, 0.5], [0.0, 1.0]]"
B_TI = "B = [[0.125], [0.5]]"

# (old text, new text, pinned message) -- parse-time errors of the tiny problem
PARSE_ERRORS = [
    pytest.param("state =", "stat =",
                 "t.toml: unknown key `sets.stat` (did you mean `state`?); allowed keys: "
                 "disturbance, initial, input, state, terminal", id="unknown-set-key"),
    pytest.param("[system]", "[sytem]", "unknown key `sytem` (did you mean `system`?)",
                 id="unknown-root-key"),
    pytest.param("upper = [1.0] }", "uper = [1.0] }",
                 "unknown key `sets.input.box.uper` (did you mean `upper`?)",
                 id="unknown-box-key"),
    pytest.param('name = "tiny"', "", "t.toml: missing required key `name`", id="missing-name"),
    pytest.param(BOX_U, "", "t.toml: missing required key `sets.input`", id="missing-input"),
    pytest.param(BOX_T, "", "missing required key `sets.terminal`", id="missing-terminal"),
    pytest.param("[problem]\nhorizon = 5", "",
                 "missing required key `problem.horizon` (an integer >= 1 or \"minimal\")",
                 id="missing-horizon"),
    pytest.param(BOX_U, "input = { box = { lower = [-1.0] } }",
                 "missing required key `sets.input.box.upper`", id="missing-box-upper"),
    pytest.param(A_TI, "A = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0]]",
                 "`system.A` must be square; got (2, 3)", id="A-not-square"),
    pytest.param(B_TI, "B = [[0.125], [0.5], [1.0]]",
                 "`system.B` must have shape (2, any); got (3, 1)", id="B-rows"),
    pytest.param(A_TI, "A = [1.0, 0.5]",
                 "`system.A` must be a matrix (array of rows); got shape (2,)", id="A-1d"),
    pytest.param(A_TI, "A = [[1.0, 0.5], [0.0]]",
                 "`system.A` is ragged (rows of unequal length)", id="ragged"),
    pytest.param(A_TI, 'A = [[1.0, "0.5"], [0.0, 1.0]]',
                 "`system.A` must contain only numbers; found '0.5'", id="string-entry"),
    pytest.param(A_TI, "A = [[true, 0.5], [0.0, 1.0]]",
                 "`system.A` must contain only numbers; found True", id="bool-entry"),
    pytest.param(A_TI, "A = [[1.0, inf], [0.0, 1.0]]", "`system.A` contains inf or nan",
                 id="inf"),
    pytest.param("upper = [5.0, 2.0]", "upper = [nan, 2.0]",
                 "`sets.state.box.upper` contains inf or nan", id="nan"),
    pytest.param("upper = [5.0, 2.0]", "upper = [-6.0, 2.0]",
                 "t.toml: `sets.state.box` is empty: lower > upper in some coordinate",
                 id="empty-box"),
    pytest.param("upper = [5.0, 2.0]", "upper = [5.0, 2.0, 1.0]",
                 "`sets.state.box.upper` must have 2 entries; got 3", id="box-size"),
    pytest.param(BOX_U, "input = { hrep = { A = [[1.0], [-1.0]], b = [1.0] } }",
                 "`sets.input.hrep.b` must have 2 entries; got 1", id="hrep-b-length"),
    pytest.param(BOX_U, "input = { hrep = { A = [[1.0, 0.0], [-1.0, 0.0]], b = [1.0, 1.0] } }",
                 "`sets.input.hrep.A` must have shape (any, 1); got (2, 2)", id="hrep-A-cols"),
    pytest.param(BOX_W, "disturbance = { vertices = [[0.02], [-0.02]] }",
                 "`sets.disturbance.vertices` must have shape (any, 2); got (2, 1)",
                 id="vertices-dim"),
    pytest.param(BOX_U, "input = { box = { lower = [-1.0], upper = [1.0] }, point = [0.0] }",
                 "`sets.input` must have exactly one of box, hrep, vertices, point, zero, mrpi, "
                 "max_rpi; got ['box', 'point']", id="two-set-kinds"),
    pytest.param(BOX_W, "disturbance = { zero = false }", "`sets.disturbance.zero` must be true",
                 id="zero-false"),
    pytest.param("x0 = [1.5, 0.0]", "x0 = [1.5, 0.0, 1.0]",
                 "`initial.x0` must have 2 entries; got 3", id="x0-size"),
    pytest.param("x0 = [1.5, 0.0]", "x0 = [1.5, 0.0]\nstates = [[1.5, 0.0]]",
                 "`initial` takes x0 or states, not both", id="x0-and-states"),
    pytest.param("horizon = 5", "horizon = 0",
                 "`problem.horizon` must be an integer >= 1 or \"minimal\"; got 0",
                 id="horizon-zero"),
    pytest.param("horizon = 5", "horizon = 5.0",
                 "`problem.horizon` must be an integer >= 1 or \"minimal\"; got 5.0",
                 id="horizon-float"),
    pytest.param("R = [[0.1]]", "R = [[0.1, 0.0]]", "`cost.R` must have shape (1, 1); got (1, 2)",
                 id="R-shape"),
    pytest.param('methods = ["algorithm1-exact"]', 'methods = ["algorithm1-papermilp"]',
                 "t.toml: unknown method 'algorithm1-papermilp'; use "
                 "algorithm1-<exact|exact-milp|paper-milp>", id="bad-method"),
    pytest.param('methods = ["algorithm1-exact"]', 'methods = ["algorithm1-exact/nearest"]',
                 "unknown method 'algorithm1-exact/nearest'", id="bad-input-rule-in-method"),
    pytest.param('methods = ["algorithm1-exact"]', "methods = []",
                 "`comparison.methods` must be a non-empty list of names", id="no-methods"),
    pytest.param("[comparison]", '[controller]\nsolver = "exakt"\n[comparison]',
                 "`controller.solver` must be one of 'exact', 'exact-milp', 'paper-milp'; "
                 "got 'exakt' (did you mean 'exact'?)", id="bad-solver"),
    pytest.param("[comparison]", '[controller]\ninput_rule = "least_cost"\n[comparison]',
                 "`controller.input_rule` must be one of 'least-cost', 'cost-to-go', "
                 "'closest-to-feedback', 'max-margin', 'solver'; got 'least_cost' "
                 "(did you mean 'least-cost'?)",
                 id="bad-input-rule"),
    pytest.param("[comparison]", '[simulation]\nruns = "20"\n[comparison]',
                 "`simulation.runs` must be an integer; got '20'", id="runs-string"),
    pytest.param("[comparison]", '[simulation]\nstop = "terminall"\n[comparison]',
                 "`simulation.stop` must be one of 'terminal', 'horizon'; got 'terminall'",
                 id="bad-stop"),
    pytest.param("[comparison]", '[simulation]\ndisturbance = "gauss"\n[comparison]',
                 "`simulation.disturbance` must be one of", id="bad-disturbance-model"),
    pytest.param('description = "', 'notes = [1]\ndescription = "',
                 "`notes` must be a string or a list of strings", id="notes-int"),
]


@pytest.mark.parametrize(("old", "new", "message"), PARSE_ERRORS)
def test_parse_error_message_is_pinned(old: str, new: str, message: str) -> None:
    """Each malformed edit of a valid file raises ProblemFileError with the pinned message.

    Set contents (box bounds, H-rep shapes) are checked when the set is built, so the test
    parses and builds; either step may raise.
    """
    build_problem(parse(TINY))  # the unedited file is valid, so the error comes from the edit
    with pytest.raises(ProblemFileError, match=re.escape(message)):
        build_problem(parse(edit(TINY, old, new)))


SEGMENT_ERRORS = [
    pytest.param("steps = [2, 3]", "steps = [3, 3]",
                 "`system.segments[1].steps` must start at 2 (segments must cover 0..N-1 in "
                 "order); got 3", id="gap"),
    pytest.param("steps = [2, 3]", "steps = [1, 3]",
                 "`system.segments[1].steps` must start at 2", id="overlap"),
    pytest.param("steps = [0, 1]", "steps = [1, 1]",
                 "`system.segments[0].steps` must start at 0", id="not-from-zero"),
    pytest.param("steps = [2, 3]", "steps = [3, 2]",
                 "`system.segments[1].steps` must be [first, last] with 0 <= first <= last; "
                 "got [3, 2]", id="reversed"),
    pytest.param("horizon = 4", "horizon = 6",
                 "`problem.horizon` = 6 but the system segments cover 4 steps",
                 id="horizon-mismatch"),
    pytest.param("A = [[1.0, 0.0], [0.0, 0.9]]", "A = [[1.0]]",
                 "`system.segments[1].A` must have shape (2, 2); got (1, 1)", id="A-dims"),
    pytest.param("B = [[0.1], [0.5]]", "B = [[0.1, 0.0], [0.5, 0.0]]",
                 "`system.segments[1].B` must have shape (2, 1); got (2, 2)", id="nu-changes"),
    pytest.param("input = { box = { lower = [-0.5], upper = [0.5] } }",
                 "inptu = { box = { lower = [-0.5], upper = [0.5] } }",
                 "unknown key `system.segments[1].inptu` (did you mean `input`?)",
                 id="segment-key-typo"),
]


@pytest.mark.parametrize(("old", "new", "message"), SEGMENT_ERRORS)
def test_segment_error_message_is_pinned(old: str, new: str, message: str) -> None:
    """Per-interval data must cover 0..N-1 in order with consistent dimensions."""
    build_problem(parse(TIME_VARYING))
    with pytest.raises(ProblemFileError, match=re.escape(message)):
        build_problem(parse(edit(TIME_VARYING, old, new)))


def test_segments_and_time_invariant_data_are_exclusive() -> None:
    """`system` takes A/B or segments, not both."""
    text = edit(TIME_VARYING, "[[system.segments]]\nsteps = [0, 1]",
                "[system]\nA = [[1.0]]\nB = [[1.0]]\n\n[[system.segments]]\nsteps = [0, 1]")
    with pytest.raises(ProblemFileError, match=re.escape(
            "`system` needs either A and B (time-invariant) or segments (time-varying), "
            "not both")):
        parse(text)


@pytest.mark.parametrize(("old", "new", "name"), [
    pytest.param(BOX_X, "state = { hrep = { A = [[1.0, 0.0], [-1.0, 0.0]], b = [5.0, 5.0] } }",
                 "sets.state.hrep", id="state"),
    pytest.param(BOX_U, "input = { hrep = { A = [[1.0]], b = [1.0] } }", "sets.input.hrep",
                 id="input"),
    pytest.param(BOX_W, "disturbance = { hrep = { A = [[1.0, 0.0]], b = [0.02] } }",
                 "sets.disturbance.hrep", id="disturbance"),
    pytest.param(BOX_T, "terminal = { hrep = { A = [[1.0, 0.0], [-1.0, 0.0]], b = [1.0, 1.0] } }",
                 "sets.terminal.hrep", id="terminal"),
])
def test_unbounded_set_raises_typed_error_naming_the_set(old: str, new: str, name: str) -> None:
    """An unbounded set where a compact one is required is rejected at parse time by its key."""
    with pytest.raises(ProblemFileError,
                       match=re.escape(f"`{name}` is unbounded; every set of the problem must "
                                       "be compact (Assumption 2.2)")):
        parse(edit(TINY, old, new))


def test_empty_hrep_set_raises_naming_the_key() -> None:
    """An H-representation with no point is rejected at parse time, naming its key."""
    with pytest.raises(ProblemFileError, match=re.escape("`sets.input.hrep` is empty")):
        parse(edit(TINY, BOX_U, "input = { hrep = { A = [[1.0], [-1.0]], b = [-1.0, -1.0] } }"))


def test_problem_rejects_unbounded_sets_from_python() -> None:
    """Problem (the Python entry point) raises UnboundedSetError naming the set."""
    from selftrig.sets import Polytope
    from selftrig.systems import Problem

    half = Polytope([[1.0]], [1.0])
    with pytest.raises(UnboundedSetError, match=re.escape(
            "`U[0]` must be compact (Assumption 2.2); it is unbounded")):
        Problem.time_invariant([[1.0]], [[1.0]], U=half, W=Polytope.point([0.0]),
                               X=Polytope.box([-1.0], [1.0]), terminal=Polytope.box([-1.0], [1.0]),
                               horizon=2)


def test_problem_rejects_empty_sets_from_python() -> None:
    """Problem raises EmptySetError naming an empty set."""
    from selftrig.sets import Polytope
    from selftrig.systems import Problem

    empty = Polytope([[1.0], [-1.0]], [-1.0, -1.0])
    with pytest.raises(EmptySetError, match=re.escape("`U[0]` is empty")):
        Problem.time_invariant([[1.0]], [[1.0]], U=empty, W=Polytope.point([0.0]),
                               X=Polytope.box([-1.0], [1.0]), terminal=Polytope.box([-1.0], [1.0]),
                               horizon=2)


def test_x0_outside_tube_raises_infeasible_with_violation() -> None:
    """x0 inside X but outside X*_0 raises InfeasibleProblemError carrying the violation."""
    sc = parse(edit(TINY, "x0 = [1.5, 0.0]", "x0 = [4.9, 1.9]"))
    built = build_problem(sc)
    assert built.problem.X[0].contains(built.problem.x0)  # in X_0, so only the tube excludes it
    with pytest.raises(InfeasibleProblemError,
                       match=r"x0 = \[4\.9 1\.9\] is outside X\*_0: the target tube is not "
                             r"reachable from it \(largest constraint violation [0-9.]+: how far "
                             r"x0 lies beyond a facet of X\*_0, unit-norm rows, in state units\)"
                       ) as info:
        compute_offline(built)
    assert info.value.margin is not None and info.value.margin < 0


def test_minimal_horizon_needs_x0() -> None:
    """`horizon = "minimal"` without an initial state is a problem-file error."""
    sc = parse(edit(edit(TINY, "horizon = 5", 'horizon = "minimal"'), "x0 = [1.5, 0.0]", ""))
    with pytest.raises(ProblemFileError, match=re.escape(
            '`problem.horizon = "minimal"` needs an initial state (`initial.x0`)')):
        build_problem(sc)


def test_invariant_terminal_needs_cost() -> None:
    """An mRPI terminal set without cost.Q/cost.R (for the LQR gain) is rejected."""
    text = edit(TINY, BOX_T, "terminal = { mrpi = { epsilon = 1e-3 } }")
    text = edit(text, "[cost]\nQ = [[1.0, 0.0], [0.0, 1.0]]\nR = [[0.1]]", "")
    with pytest.raises(ProblemFileError, match=re.escape(
            "t.toml: `sets.terminal.mrpi` needs a time-invariant system and cost.Q/cost.R "
            "(for the LQR gain)")):
        build_problem(parse(text))


def test_mrpi_epsilon_must_be_a_positive_number() -> None:
    """A non-numeric or non-positive mRPI epsilon is a ProblemFileError naming the key."""
    text = edit(TINY, BOX_T, 'terminal = { mrpi = { epsilon = "small" } }')
    with pytest.raises(ProblemFileError, match=re.escape(
            "`sets.terminal.mrpi.epsilon` must be a number; got 'small'")):
        build_problem(parse(text))
    text = edit(TINY, BOX_T, "terminal = { mrpi = { epsilon = 0.0 } }")
    with pytest.raises(ProblemFileError, match=re.escape(
            "`sets.terminal.mrpi.epsilon` must be > 0")):
        build_problem(parse(text))


def test_mrpi_unknown_parameter_is_rejected() -> None:
    """A misspelt mRPI parameter is an unknown key with a did-you-mean."""
    text = edit(TINY, BOX_T, "terminal = { mrpi = { epsilom = 1e-2 } }")
    with pytest.raises(ProblemFileError, match=re.escape(
            "unknown key `sets.terminal.mrpi.epsilom` (did you mean `epsilon`?)")):
        build_problem(parse(text))


def test_unknown_variant_lists_the_available_ones() -> None:
    """Asking for a variant the file does not define names the variants it has."""
    with pytest.raises(ProblemFileError, match=re.escape(
            "unknown variant 'nope'; available: as-printed")):
        load("example2", variant="nope")
    with pytest.raises(ProblemFileError,
                       match=re.escape("unknown variant 'x'; available: forever")):
        load("example1", variant="x")


def test_variant_keys_are_validated() -> None:
    """Variant tables and their set overrides are checked like the base file."""
    bad_key = TINY + '\n[variants.v1]\ndescriptio = "x"\n'
    with pytest.raises(ProblemFileError,
                       match=re.escape("unknown key `variants.v1.descriptio` (did you mean "
                                       "`description`?)")):
        parse(bad_key)
    bad_set = TINY + "\n[variants.v1]\nsets = { stat = { zero = true } }\n"
    with pytest.raises(ProblemFileError,
                       match=re.escape("unknown key `variants.v1.sets.stat` (did you mean "
                                       "`state`?)")):
        parse(bad_set)


def test_file_errors(tmp_path) -> None:
    """A missing file and invalid TOML are ProblemFileErrors naming the path."""
    with pytest.raises(ProblemFileError, match=r"problem file not found: .*nothere\.toml"):
        load_file(tmp_path / "nothere.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(ProblemFileError, match=re.escape(f"{bad}: not valid TOML")):
        load_file(bad)


def test_dunder_key_is_rejected_as_unknown() -> None:
    """Keys such as `__import__` are not special: they are unknown keys."""
    with pytest.raises(ProblemFileError,
                       match=re.escape("unknown key `initial.__import__`; allowed keys: "
                                       "states, x0")):
        parse(edit(TINY, "x0 = [1.5, 0.0]", 'x0 = [1.5, 0.0]\n__import__ = "os"'))
    with pytest.raises(ProblemFileError, match=re.escape("unknown key `__reduce__`")):
        parse('__reduce__ = "os.system"\n' + TINY)

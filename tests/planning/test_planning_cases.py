"""Tests of Example 3 as data and of the two runs (selftrig.planning.cases)."""

import matplotlib
import numpy as np
import pytest

from selftrig.errors import ProblemFileError
from selftrig.planning.cases import check_stages, load_example, run_case
from selftrig.planning.tasks import Reach, Stay
from selftrig.scenarios import load, parse_scenario
from selftrig.sets import Polytope

matplotlib.use("Agg")


def _small(**planning):
    """A small Example-3-like scenario (one obstacle, short deadlines)."""
    pl = {
        "workspace": {"lower": [0.0, 0.0], "upper": [1.6, 1.6]}, "margin": 0.1,
        "obstacles": [{"name": "O1", "lower": [0.6, 0.0], "upper": [1.0, 0.9]}],
        "regions": {"t1": {"box": {"lower": [1.3, 0.2], "upper": [1.4, 0.3]}},
                    "t2": {"box": {"lower": [0.2, 1.3], "upper": [0.3, 1.4]}}},
        "stages": [{"reach": "t1", "deadline": 40}, {"stay": "t1", "steps": 3},
                   {"reach": "t2", "deadline": 90}],
        "cases": [{"name": "c1", "method": "algorithm1", "seed": 3,
                   "disturbance": {"box": {"lower": [-0.01, -0.01], "upper": [0.01, 0.01]}}},
                  {"name": "c2", "method": "min-sampling", "disturbance": {"zero": True}}],
    }
    pl.update(planning)
    data = {"name": "small", "system": {"A": [[1, 0], [0, 1]], "B": [[0.1, 0], [0, 0.1]]},
            "problem": {"horizon": 90},
            "sets": {"state": {"box": {"lower": [0, 0], "upper": [1.6, 1.6]}},
                     "input": {"box": {"lower": [-1, -1], "upper": [1, 1]}},
                     "disturbance": {"zero": True},
                     "terminal": {"box": {"lower": [0.2, 0.4], "upper": [0.3, 0.5]}}},
            "initial": {"x0": [0.2, 0.2]}, "planning": pl}
    return parse_scenario(data, "small.toml")


def test_end_to_end_small_run_has_no_violations():
    """Both methods run on a small instance: every step safe, every stage met."""
    pp = load_example(_small())
    for case in pp.cases:
        r = run_case(pp, case)
        assert r.ok, (case.name, r.record.cause, r.stage_checks)
        assert r.violations == 0 and np.all(r.safe) and np.all(r.in_tube)
        assert r.max_penetration <= 0.0
        assert 1 <= r.n_updates <= r.compiled.N
        assert r.sampling_instants[0] == 0
        # held inputs: the input changes only at update instants
        changes = [k for k in range(1, r.inputs.shape[0])
                   if not np.array_equal(r.inputs[k], r.inputs[k - 1])]
        assert set(changes) <= set(r.sampling_instants)
    assert pp.case("c1").seed == 3


def test_min_sampling_tolerance_regression():
    """P^4 whose MILP optimum is feasible only within HiGHS's tolerance still gives a plan.

    The MILP accepted a schedule infeasible by ~8e-9; the plan is now re-solved on rows
    tightened toward safety and the returned inputs satisfy every row exactly.
    """
    pp = load_example(_small(regions={
        "t1": {"box": {"lower": [1.3, 0.2], "upper": [1.4, 0.3]}},
        "t2": {"box": {"lower": [0.2, 0.4], "upper": [0.3, 0.5]}}}))
    assert run_case(pp, "c2").ok


def test_example3_file_parses_to_the_issue_data():
    """The shipped example3.toml holds the issue's workspace, stages and cases."""
    pp = load_example(load("example3"))
    ws = pp.workspace
    assert ws.margin == pytest.approx(0.1)
    assert [o.tolist() for o in ws.obstacles] == [[[0.9, 1.3], [1.7, 3.0]],
                                                  [[1.8, 2.2], [0.0, 1.5]]]
    assert [type(s).__name__ for s in pp.stages] == ["Reach", "Stay", "Reach"]
    assert (pp.stages[0].deadline, pp.stages[1].steps, pp.stages[2].deadline) == (60, 10, 140)
    assert np.allclose(pp.x0, [0.15, 2.0])
    assert [(c.name, c.method) for c in pp.cases] == [("case1", "algorithm1"),
                                                      ("case2", "min-sampling")]
    assert pp.cases[1].W.is_equivalent(Polytope.point([0.0, 0.0]))


@pytest.mark.parametrize(("change", "match"), [
    ({"stages": [{"reach": "nowhere", "deadline": 5}]}, r"stages\[0\]\.reach.*not a region"),
    ({"stages": [{"reach": "t1", "stay": "t1", "deadline": 5}]}, "exactly one of reach, stay"),
    ({"stages": [{"reach": "t1"}]}, r"missing required key `planning\.stages\[0\]\.deadline`"),
    ({"stages": [{"stay": "t1", "steps": 2, "deadline": 3}]}, "not allowed in a stay"),
    ({"margn": 0.1}, r"unknown key `planning\.margn` \(did you mean `margin`\?\)"),
    ({"margin": -1}, "margin` must be >= 0"),
    ({"cases": [{"name": "x", "method": "mpc", "disturbance": {"zero": True}}]}, "method"),
    ({"cases": [{"name": "x", "method": "min-sampling", "seed": 1,
                 "disturbance": {"zero": True}}]}, "only used by method 'algorithm1'"),
    ({"obstacles": [{"lower": [0.5, 0.5], "upper": [0.4, 0.9]}]}, "empty or degenerate"),
])
def test_planning_table_errors(change, match):
    """Malformed [planning] tables raise ProblemFileError naming the key."""
    with pytest.raises(ProblemFileError, match=match):
        load_example(_small(**change))


def test_check_stages_monitor():
    """The stage monitor finds the earliest matching block and rejects missed deadlines."""
    R1, R2 = Polytope.box([1, 1], [2, 2]), Polytope.box([5, 5], [6, 6])
    st = [Reach(R1, 4), Stay(R1, 2), Reach(R2, 9)]
    out = np.zeros((11, 2))
    out[2] = [1.5, 1.5]  # a first visit that is too short for the stay
    out[4:7] = [1.5, 1.5]
    out[9] = [5.5, 5.5]
    checks = check_stages(out, st)
    assert [(c.satisfied, c.first, c.last) for c in checks] == [
        (True, 4, 4), (True, 4, 6), (True, 9, 9)]
    late = out.copy()
    late[9] = 0.0
    late[10] = [5.5, 5.5]
    assert [c.satisfied for c in check_stages(late, st)] == [True, True, False]


def test_figures_draw_headless():
    """The workspace and case figures draw with the Agg backend and return artists."""
    import matplotlib.pyplot as plt

    from selftrig.planning import figures

    pp = load_example(_small())
    r = run_case(pp, "c2")
    _, ax = plt.subplots()
    assert figures.plot_workspace(pp.workspace, ax, regions=dict(pp.regions), x0=pp.x0,
                                  show_cells=True)
    fig2 = plt.figure()
    assert figures.plot_case(r, pp.workspace, fig2)
    plt.close("all")


@pytest.mark.slow
def test_example3_full_run():
    """Example 3, both cases: zero violations against the true safe region, stages met."""
    pp = load_example(load("example3"))
    for case in pp.cases:
        r = run_case(pp, case)
        assert r.ok and r.violations == 0, (case.name, r.record.cause)
        a1, a3 = r.compiled.arrival_times
        assert a1 <= 60 and a3 <= 140

"""The compiled C decision against the Python controller, closed loops, main.c, symbols."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from selftrig.control import SelfTriggeredController
from selftrig.errors import EmptySetError
from selftrig.export import STATUS, export_c
from selftrig.export.build import CController, CLibrary, compile_shared, run_main
from selftrig.export.c import python_status
from selftrig.reachability import compute_tube
from selftrig.sets import Polytope
from selftrig.systems import Problem

from .conftest import (
    example3_controller,
    example_controller,
    needs_cc,
    sample_in,
    undefined_symbols,
)

pytestmark = needs_cc

Build = Callable[[Any, str], tuple[Any, CLibrary]]
_FORBIDDEN = ("malloc", "calloc", "realloc", "free", "printf", "fprintf", "puts", "sqrt",
              "fabs", "floor", "ceil", "pow", "exp", "log", "fmin", "fmax", "isfinite")


def _member_thr(ctrl: SelfTriggeredController, k: int) -> float:
    from selftrig.control import self_triggered as st

    return -float(st._MEMBER_FEAS) * (1.0 + float(np.abs(ctrl.sets[k].b).max()))


def compare(ctrl: SelfTriggeredController, lib: CLibrary, n: int, seed: int,
            ks: range | None = None) -> dict[str, int]:
    """Decide at ``n`` states of every X*_k (k in ``ks``, default all) in both; assert
    status, hold and u agree and that the C input passes the acceptance test."""
    rng = np.random.default_rng(seed)
    counts = {"states": 0, "decided": 0, "fallback": 0}
    for k in ks if ks is not None else range(ctrl.problem.N):
        thr = _member_thr(ctrl, k)
        for x in sample_in(ctrl.sets[k], n, rng):
            st, d = python_status(ctrl, k, x, thr)
            cs, ch, cu, cc = lib.decide(k, x)
            counts["states"] += 1
            assert cs == st, (k, x.tolist(), st, cs)
            if st != STATUS["ok"]:
                continue
            counts["decided"] += 1
            assert ch == d.hold, (k, x.tolist(), d.hold, ch)
            assert_sound(ctrl, k, x, ch, cu)
            if d.info.get("input_rule_used") == "max-margin":
                # the Chebyshev fallback of a thin set is not unique: only soundness counts
                counts["fallback"] += 1
                assert cc.slack >= 0.0 or cc.slack >= -1e-8
                continue
            assert np.max(np.abs(cu - d.u)) <= 1e-12, (k, x.tolist(), d.u, cu)
            assert abs(cc.slack - d.certificate.margin) <= 1e-12
            assert binding_rows(ctrl, k, x, d) >= {
                (cc.binding_step, cc.binding_row, "input" if cc.binding_kind == 1 else "state")
            }, (k, x.tolist())
            assert (cc.limiting_step if cc.limiting_step >= 0 else None) == \
                d.certificate.limiting_step
    return counts


def binding_rows(ctrl: SelfTriggeredController, k: int, x: np.ndarray,
                 d: Any) -> set[tuple[int, int, str]]:
    """Certificate fields of every row whose Python slack is within 1e-12 of the smallest
    (ties: a corner of U, the midpoint between an upper and a lower row)."""
    from selftrig.control.precompute import KIND_INPUT

    tab = ctrl.tables.tables[k]
    e = int(tab.ends[d.hold - 1])
    s = tab.b_exact[:e] - tab.G_x[:e] @ x - tab.A_u[:e] @ d.u
    near = np.flatnonzero(s <= s.min() + 1e-12 * (1.0 + np.abs(s.min())))
    kin = tab.kind == KIND_INPUT
    return {(k + int(tab.step[i] - tab.k - kin[i]), int(tab.row[i]),
             "input" if kin[i] else "state") for i in near}


def assert_sound(ctrl: SelfTriggeredController, k: int, x: np.ndarray, hold: int,
                 u: np.ndarray) -> None:
    """The C input passes the acceptance test of the hold, recomputed with numpy."""
    tab = ctrl.tables.tables[k]
    e = int(tab.ends[hold - 1])
    v = tab.b_exact[:e] - tab.G_x[:e] @ x
    s = v - tab.A_u[:e] @ u
    allow = 0.0 if tab.allow is None else tab.allow[:e]
    if ctrl.margin == 0.0 and hold == 1:
        allow = 1e-9 * (1.0 + np.abs(v))  # the boundary rule without a margin
    assert np.all(s >= -allow - 1e-12 * (1.0 + np.abs(v))), (k, x.tolist(), hold, u)


def _random_problem(seed: int, nu: int, nx: int = 2) -> Problem:
    """A random system with box sets (seeds without a tube are skipped by the caller)."""
    rng = np.random.default_rng(seed)
    A = np.eye(nx) + 0.2 * rng.standard_normal((nx, nx))
    B = rng.standard_normal((nx, nu)) * 0.5 + np.eye(nx)[:, :nu]
    w = 0.02 * rng.uniform(0.2, 1.0, nx)
    return Problem.time_invariant(
        A, B, U=Polytope.box([-1.0] * nu, [1.0] * nu), W=Polytope.box(-w, w),
        X=Polytope.box([-4.0] * nx, [4.0] * nx),
        terminal=Polytope.box([-1.0] * nx, [1.0] * nx), horizon=int(rng.integers(4, 8)))


def _random_controllers(nu: int, count: int, rule: str,
                        nx: int = 2) -> list[SelfTriggeredController]:
    out = []
    seed = 100 * nu + 10 * nx
    while len(out) < count:
        seed += 1
        try:
            tube = compute_tube(_random_problem(seed, nu, nx))
        except EmptySetError:
            continue
        out.append(SelfTriggeredController(tube, solver="exact", input_rule=rule))
    return out


# ------------------------------------------------------------------ examples (fast subset)
@pytest.mark.parametrize("rule", ["least-cost", "closest-to-feedback", "max-margin"])
@pytest.mark.parametrize("name", ["example1", "example2"])
def test_examples_one_input_match(build: Build, name: str, rule: str) -> None:
    """Examples 1-2, every exportable rule: same status, hold, u (1e-12), slack."""
    ctrl = example_controller(name, rule)
    _, lib = build(ctrl, f"{name}_{rule.replace('-', '_')}")
    c = compare(ctrl, lib, n=150, seed=1)
    assert c["decided"] == c["states"]


@pytest.mark.parametrize("rule", ["least-cost", "closest-to-feedback"])
def test_example3_two_inputs_match(build: Build, rule: str) -> None:
    """Example 3 (two inputs, 100+ steps): same status, hold and u as the Python path."""
    ctrl = example3_controller(rule)
    _, lib = build(ctrl, f"ex3_{rule.replace('-', '_')}")
    c = compare(ctrl, lib, n=8, seed=2)
    assert c["decided"] == c["states"]


@pytest.mark.parametrize(("nu", "nx"), [(1, 2), (2, 2), (1, 3)])
def test_random_systems_match(build: Build, nu: int, nx: int) -> None:
    """Random systems with one and two inputs decide alike in C and Python."""
    rules = ["least-cost", "closest-to-feedback"]
    for i, ctrl in enumerate(_random_controllers(nu, 2, rules[0], nx)):
        for rule in rules:
            c = SelfTriggeredController(ctrl.tube, solver="exact", input_rule=rule)
            _, lib = build(c, f"rnd{nu}{nx}_{i}_{rule.replace('-', '_')}")
            counts = compare(c, lib, n=200, seed=3 + i)
            assert counts["decided"] > 0


# ------------------------------------------------------------------ the full check (slow)
@pytest.mark.slow
@pytest.mark.parametrize("name", ["example1", "example2", "example3", "example3-all", "random1",
                                  "random2"])
def test_ten_thousand_states_per_step(build: Build, name: str) -> None:
    """10^4 states per step (``example3``: every 6th of its 107 steps, ``example3-all``: every
    step, ~10 min: the Python side takes ~0.5 ms per decision): all decisions agree."""
    ks = None
    if name.startswith("example3"):
        ctrls = [example3_controller()]
        ks = range(0, ctrls[0].problem.N, 6) if name == "example3" else None
    elif name.startswith("random"):
        ctrls = _random_controllers(int(name[-1]), 1, "least-cost")
    else:
        ctrls = [example_controller(name)]
    for i, ctrl in enumerate(ctrls):
        _, lib = build(ctrl, f"full_{name.replace('-', '_')}_{i}")
        c = compare(ctrl, lib, n=10_000, seed=7, ks=ks)
        assert c["states"] == 10_000 * len(ks if ks is not None else range(ctrl.problem.N))


def test_boundary_states(build: Build) -> None:
    """Vertices and edge points of X*_k (boundary rule): C is sound and almost always equal."""
    from selftrig.control import self_triggered as st

    ctrl = example_controller("example1")
    _, lib = build(ctrl, "boundary")
    same = total = 0
    for k in range(ctrl.problem.N):
        S = ctrl.sets[k]
        V = S.vertices()
        thr = -float(st._MEMBER_FEAS) * (1.0 + float(np.abs(S.b).max()))
        pts = [*V, *(0.5 * (V[i] + V[(i + 1) % len(V)]) for i in range(len(V)))]
        for x in pts:
            st_py, d = python_status(ctrl, k, x, thr)
            cs, ch, cu, _ = lib.decide(k, x)
            total += 1
            if cs == STATUS["ok"]:
                assert_sound(ctrl, k, x, ch, cu)
            if cs == st_py and (d is None or (ch == d.hold
                                              and np.max(np.abs(cu - d.u)) <= 1e-12)):
                same += 1
    # ties at the boundary (ub + nlb = 0 up to an ulp) may round either way in C and numpy
    assert same >= 0.97 * total, (same, total)


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_max_hold_cap(build: Build, name: str) -> None:
    """max_hold: truncated (possibly shared) tables decide alike, certificates included."""
    base = example_controller(name)
    ctrl = SelfTriggeredController(base.tube, solver="exact", input_rule="least-cost",
                                   max_hold=2)
    _, lib = build(ctrl, f"maxhold_{name}")
    c = compare(ctrl, lib, n=100, seed=4)
    assert c["decided"] == c["states"]
    x = sample_in(ctrl.sets[0], 1, np.random.default_rng(0))[0]
    assert lib.decide(0, x)[1] <= 2


@pytest.mark.parametrize("nu", [1, 2])
def test_cost_to_go_rule(build: Build, nu: int) -> None:
    """The cost-to-go rule (a strictly convex QP: unique) decides alike in C and Python."""
    base = (example_controller("example1") if nu == 1 else example3_controller())
    ctrl = SelfTriggeredController(base.tube, solver="exact", input_rule="cost-to-go")
    _, lib = build(ctrl, f"ctg{nu}")
    c = compare(ctrl, lib, n=100 if nu == 1 else 5, seed=6)
    assert c["decided"] == c["states"]


# ------------------------------------------------------------------ statuses and batch
def test_status_codes(build: Build) -> None:
    """Bad k, non-finite x and a state outside X*_k get their header codes."""
    ctrl = example_controller("example1")
    _, lib = build(ctrl, "status")
    x0 = np.asarray(ctrl.problem.x0, dtype=np.float64)
    assert lib.decide(-1, x0)[0] == STATUS["bad_k"]
    assert lib.decide(ctrl.problem.N, x0)[0] == STATUS["bad_k"]
    assert lib.decide(0, [np.nan, 0.0])[0] == STATUS["nonfinite"]
    assert lib.decide(0, [np.inf, 0.0])[0] == STATUS["nonfinite"]
    assert lib.decide(0, [1e6, 1e6])[0] == STATUS["outside"]
    st, hold, u, _ = lib.decide(0, x0)
    d = ctrl.decide(0, x0)
    assert (st, hold) == (0, d.hold) and abs(u[0] - d.u[0]) <= 1e-12


def test_hold_batch_matches_single_calls(build: Build) -> None:
    """NAME_hold_batch gives the hold of every single decision (-status where none)."""
    ctrl = example_controller("example2")
    _, lib = build(ctrl, "batch")
    rng = np.random.default_rng(5)
    X = np.vstack([sample_in(ctrl.sets[0], 300, rng), [[1e6, 1e6], [np.nan, 0.0]]])
    ret, holds = lib.hold_batch(0, X)
    single = [lib.decide(0, x) for x in X]
    assert ret == 2
    assert holds.tolist() == [h if s == 0 else -s for s, h, _, _ in single]
    assert lib.hold_batch(-1, X)[0] == -STATUS["bad_k"]


# ------------------------------------------------------------------ closed loops
@pytest.mark.parametrize("name", ["example1", "example2", "example3"])
def test_closed_loop_worst_case_no_violation(build: Build, name: str) -> None:
    """Closed loops driven by the C decision under worst-case disturbances: 0 violations."""
    from selftrig.simulation import WorstCase, simulate

    ctrl = example3_controller() if name == "example3" else example_controller(name)
    res, lib = build(ctrl, f"loop_{name}")
    cctrl = CController(lib, res.N)
    pb = ctrl.problem
    x0 = pb.x0 if pb.x0 is not None else ctrl.sets[0].chebyshev_ball()[0]
    runs = 2 if name == "example3" else 5
    for seed in range(runs):
        rec = simulate(cctrl, pb, WorstCase(), seed, x0=x0, certificate_sets=ctrl.sets)
        assert not rec.failed, rec
        assert len(rec.violations) == 0
        assert rec.states.shape[0] == pb.N + 1


# ------------------------------------------------------------------ compiler, symbols, main.c
def test_compiles_strict_and_links_nothing(tmp_path: Path) -> None:
    """-std=c99 -Wall -Wextra -Werror -O2 -fPIC -shared; no malloc/printf/libm symbol."""
    for name, ctrl in (("one", example_controller("example1")),
                       ("two", example3_controller("closest-to-feedback"))):
        d = tmp_path / name
        export_c(ctrl, d, name)
        lib = compile_shared(d, name)
        undef = undefined_symbols(lib)
        assert not [s for s in undef if s.split("@")[0] in _FORBIDDEN], undef
        assert undef == [], undef  # not even libc: the decision calls no library function


def test_main_c_reference_vectors_pass(tmp_path: Path) -> None:
    """main.c, built with the library sources, checks the Python references: exit code 0."""
    for name, ctrl in (("m1", example_controller("example1")), ("m3", example3_controller())):
        export_c(ctrl, tmp_path / name, name)
        proc = run_main(tmp_path / name, name)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert "reference decisions match" in proc.stdout

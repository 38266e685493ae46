"""Issue #15: a Polytope's set and public facts never change; derived facts live in one record.

The rows are written once (``_init``) and the frozen facts record is replaced only by
``_learn``; ``prepare()`` is an explicit, idempotent state that leaves every answer as it was.
"""

from __future__ import annotations

import ast
import copy
import inspect
import pathlib
import pickle
from dataclasses import FrozenInstanceError, fields

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import selftrig
from conftest import ZooCase
from selftrig.errors import EmptySetError, UnboundedSetError
from selftrig.sets import Polytope
from selftrig.sets import polytope as polytope_module
from selftrig.sets._lp import lp_support
from strategies import hrep_only, polytopes, same_points


def _public_facts(P: Polytope) -> dict[str, object]:
    """Every public answer about P, as plain values (queried in a fixed order)."""
    out: dict[str, object] = {"A": np.array(P.A), "b": np.array(P.b), "dim": P.dim,
                              "empty": P.is_empty(), "bounded": P.is_bounded()}
    D = np.vstack([np.eye(P.dim), -np.eye(P.dim)])
    try:
        out["support"] = np.asarray(P.support(D))
    except EmptySetError:
        out["support"] = None
    try:
        out["vertices"] = np.array(P.vertices())
    except UnboundedSetError:
        out["vertices"] = None
    return out


def _same(a: dict[str, object], b: dict[str, object]) -> bool:
    for k, x in a.items():
        y = b[k]
        if x is None or y is None:
            if x is not y:
                return False
        elif k == "vertices":
            if not same_points(np.asarray(x), np.asarray(y), tol=1e-12):
                return False
        elif k == "support":
            # a vertex route after prepare() is exact, the LP route carries HiGHS's 1e-7
            if not np.allclose(np.asarray(x), np.asarray(y), rtol=0, atol=1e-6):
                return False
        elif not np.array_equal(np.asarray(x), np.asarray(y)):
            return False
    return True


def test_facts_never_change_after_construction(zoo: ZooCase) -> None:
    """Rows, emptiness, boundedness, vertices and support read the same before/after work."""
    P = zoo.make()
    A0, b0 = np.array(P.A), np.array(P.b)
    first = _public_facts(P)
    for _ in range(2):  # queries, derived operations and prepare() must not move anything
        P.minimal()
        P.prepare()
        (P + np.ones(P.dim)).is_empty()
        P.scale(2.0)
        P.translate(-np.ones(P.dim))
        assert _same(first, _public_facts(P))
    assert np.array_equal(P.A, A0) and np.array_equal(P.b, b0)
    assert not P.A.flags.writeable and not P.b.flags.writeable


def test_facts_match_the_zoo(zoo: ZooCase) -> None:
    """After prepare() the hand-derived facts still hold (prepare changes no answer)."""
    P = zoo.make().prepare()
    assert P.is_prepared
    assert P.is_empty() is zoo.empty
    assert P.is_bounded() is zoo.bounded
    if zoo.vertices is not None:
        assert same_points(P.vertices(), zoo.vertices, tol=1e-6)


def test_record_is_frozen_and_monotone() -> None:
    """The record cannot be edited in place, and a decided fact is never revised."""
    P = Polytope([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]], [1.0, 1.0, 1.0, 1.0])
    rec = P._facts
    with pytest.raises(FrozenInstanceError):
        rec.empty = True  # type: ignore[misc]
    assert P.is_empty() is False
    P._learn(empty=True)  # a contradicting second derivation is ignored
    assert P.is_empty() is False
    decided = P._facts
    P.vertices()
    for f in fields(decided):  # every field decided before is unchanged after more work
        old = getattr(decided, f.name)
        if old is not polytope_module._UNDECIDED[f.name]:
            assert getattr(P._facts, f.name) is old


def test_attribute_writes_are_refused() -> None:
    """Setting or deleting any attribute raises; the arrays are read-only."""
    P = Polytope.box([0.0, 0.0], [1.0, 1.0])
    for name in ("_A", "_b", "_facts", "_vertices", "anything"):
        with pytest.raises(AttributeError, match="immutable"):
            setattr(P, name, None)
    with pytest.raises(AttributeError, match="immutable"):
        del P._facts
    with pytest.raises(AttributeError, match="already set"):  # _init runs once per object
        P._init(np.eye(2), np.ones(2), P._facts)
    with pytest.raises(ValueError, match="read-only"):
        P.A[0, 0] = 2.0
    V = P.vertices()
    with pytest.raises(ValueError, match="read-only"):
        V[0, 0] = 2.0


def _setattr_calls(tree: ast.AST) -> list[tuple[str, str]]:
    """(enclosing function, attribute name) of every ``object.__setattr__(x, "name", v)``."""
    out: list[tuple[str, str]] = []
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef):
            continue
        for node in ast.walk(fn):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "__setattr__"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "object"):
                arg = node.args[1]
                name = arg.value if isinstance(arg, ast.Constant) else "<dynamic>"
                out.append((fn.name, str(name)))
    return out


def test_slots_are_written_only_by_the_record_methods() -> None:
    """The source writes the rows only in _init and the record only in _init/_learn."""
    tree = ast.parse(inspect.getsource(polytope_module))
    calls = _setattr_calls(tree)
    assert sorted(calls) == [("_init", "_A"), ("_init", "_b"), ("_init", "_facts"),
                             ("_learn", "_facts")]
    # no plain attribute assignment on a Polytope anywhere in the module (they would raise
    # at run time; this catches the ones on paths the tests do not reach)
    for node in ast.walk(tree):
        targets: list[ast.expr] = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, ast.AugAssign | ast.AnnAssign):
            targets = [node.target]
        for t in targets:
            for sub in ast.walk(t):
                assert not isinstance(sub, ast.Attribute), (
                    f"attribute assignment at line {node.lineno}")


def test_no_module_writes_polytope_slots() -> None:
    """No module of the package calls object.__setattr__ on a Polytope slot name."""
    root = pathlib.Path(inspect.getfile(selftrig)).parent
    for path in root.rglob("*.py"):
        if path.name == "polytope.py" and path.parent.name == "sets":
            continue
        tree = ast.parse(path.read_text())
        for _, name in _setattr_calls(tree):
            assert name not in ("_A", "_b", "_facts"), f"{path} writes Polytope.{name}"


def test_prepare_is_idempotent() -> None:
    """prepare() returns the same object; a second call writes nothing."""
    P = hrep_only(Polytope.from_vertices(np.random.default_rng(3).normal(size=(9, 3))))
    assert not P.is_prepared
    assert P.prepare() is P
    rec = P._facts
    assert P.prepare() is P
    assert P._facts is rec  # no new record: nothing was recomputed
    assert P.is_prepared and P.has_vrep


def test_born_prepared() -> None:
    """Boxes, point sets, the empty set and R^n need no prepare(); translates stay prepared."""
    for P in (Polytope.box([0, 0], [1, 2]), Polytope.point([1.0, 2.0]), Polytope.empty(3),
              Polytope.universe(2), Polytope.from_vertices([[0, 0], [1, 0], [0, 1]])):
        assert P.is_prepared
        if not P.is_empty():
            assert (P + np.ones(P.dim)).is_prepared
            assert (-P).is_prepared


def test_prepare_on_the_lp_route() -> None:
    """An unbounded set and a 6-D set are prepared without vertices; support is unchanged."""
    half = Polytope([[1.0, 1.0]], [1.0]).prepare()
    assert half.is_prepared and not half.has_vrep
    assert half.support([1.0, 1.0]) == pytest.approx(1.0)
    assert half.support([1.0, 0.0]) == np.inf
    # 6-D with 16 n + 1 rows: past the LP-free route and PREPARE_VERTEX_MAX_DIM
    N = np.random.default_rng(6).normal(size=(97, 6))
    P6 = Polytope(np.vstack([np.eye(6), -np.eye(6), N]), np.ones(109))
    before = P6.support(np.eye(6))
    P6.prepare()
    assert P6.is_prepared and not P6.has_vrep
    np.testing.assert_allclose(P6.support(np.eye(6)), before, atol=1e-9)


@given(P=polytopes(dim=st.integers(2, 4), hrep=st.just(True)),
       seed=st.integers(0, 2**16))
def test_prepared_support_matches_lp(P: Polytope, seed: int) -> None:
    """Support after prepare() (vertex route) equals the LP value on the same rows."""
    D = np.random.default_rng(seed).normal(size=(12, P.dim))
    h_lp, _ = lp_support(np.asarray(P.A), np.asarray(P.b), D)
    h = P.prepare().support(D)
    # the vertex route is exact; the LP carries HiGHS's primal tolerance (1e-7 |d|_1)
    tol = 1e-6 * (1.0 + np.abs(h_lp)) * np.abs(D).sum(axis=1)
    assert np.all(np.abs(h - h_lp) <= tol)


def test_pickle_and_copy_keep_the_set_frozen() -> None:
    """A pickled or deep-copied polytope has the same rows, facts and read-only arrays."""
    P = Polytope.from_vertices(np.random.default_rng(1).normal(size=(8, 3)))
    for Q in (pickle.loads(pickle.dumps(P)), copy.deepcopy(P), copy.copy(P)):
        assert np.array_equal(Q.A, P.A) and np.array_equal(Q.b, P.b)
        assert Q.has_vrep and same_points(Q.vertices(), P.vertices(), tol=0.0)
        assert not Q.A.flags.writeable and not Q.vertices().flags.writeable
        with pytest.raises(AttributeError):
            Q._A = P.A  # type: ignore[misc]

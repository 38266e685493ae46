"""A catalogue of bad inputs to the library: each kind raises a typed error naming the argument.

The count of kinds is quoted in docs/reliability.md; every entry is one distinct mistake a
user can make (a wrong shape, a NaN, an empty or unbounded set where a compact one is needed,
an option out of range, a state outside the feasible set, ...).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from selftrig import Polytope, Problem, SelfTriggeredController, compute_tube, simulate
from selftrig.errors import (
    DimensionMismatchError,
    EmptySetError,
    InfeasibleProblemError,
    InvalidInputError,
    SelfTrigError,
    UnboundedSetError,
)
from selftrig.simulation import Uniform, disturbance_from_name

BOX2 = Polytope.box([-1.0, -1.0], [1.0, 1.0])
BOX1 = Polytope.box([-1.0], [1.0])
A = np.array([[1.0, 0.2], [0.0, 1.0]])
B = np.array([[0.02], [0.2]])
W = Polytope.box([-0.01, -0.01], [0.01, 0.01])
X = Polytope.box([-5.0, -5.0], [5.0, 5.0])


def _problem(**over: Any) -> Problem:
    kw: dict[str, Any] = {"U": BOX1, "W": W, "X": X, "terminal": BOX2, "horizon": 3}
    kw.update(over)
    A_ = kw.pop("A", A)
    B_ = kw.pop("B", B)
    return Problem.time_invariant(A_, B_, **kw)


_CACHE: dict[str, Any] = {}


def _ctrl() -> SelfTriggeredController:
    if "ctrl" not in _CACHE:
        _CACHE["ctrl"] = SelfTriggeredController(_problem())
    return _CACHE["ctrl"]


def _outside_state() -> None:
    _ctrl().decide(0, np.array([4.99, 4.99]))


# (id, call, expected error type, fragment the message must contain)
CASES: list[tuple[str, Callable[[], Any], type[BaseException], str]] = [
    ("polytope-nan-A", lambda: Polytope(np.array([[np.nan, 1.0]]), np.array([1.0])),
     InvalidInputError, "nan"),
    ("polytope-inf-b", lambda: Polytope(np.eye(2), np.array([1.0, np.inf])),
     InvalidInputError, "inf"),
    ("polytope-shape-mismatch", lambda: Polytope(np.eye(2), np.ones(3)),
     DimensionMismatchError, "b"),
    ("polytope-A-1d", lambda: Polytope(np.ones(2), np.ones(2)), DimensionMismatchError, "A"),
    ("box-lower-above-upper", lambda: Polytope.box([1.0], [0.0]), InvalidInputError, "lower"),
    ("box-length-mismatch", lambda: Polytope.box([0.0, 0.0], [1.0]),
     DimensionMismatchError, "upper"),
    ("box-nan", lambda: Polytope.box([np.nan], [1.0]), InvalidInputError, "nan"),
    ("from-vertices-nan", lambda: Polytope.from_vertices(np.array([[0.0, np.nan]])),
     InvalidInputError, "nan"),
    ("vertices-of-unbounded", lambda: Polytope(np.array([[1.0, 0.0]]), np.array([1.0])).vertices(),
     UnboundedSetError, "unbounded"),
    ("support-of-empty", lambda: Polytope.empty(2).support(np.array([1.0, 0.0])),
     EmptySetError, "empty"),
    ("support-wrong-dim", lambda: BOX2.support(np.ones(3)), DimensionMismatchError, "3"),
    ("contains-wrong-dim", lambda: BOX2.contains(np.ones(3)), DimensionMismatchError, "3"),
    ("intersection-dim-mismatch", lambda: BOX2 & BOX1, DimensionMismatchError, "dimension"),
    ("minkowski-dim-mismatch", lambda: BOX2 + BOX1, DimensionMismatchError, "dimension"),
    ("polytope-minus-polytope", lambda: BOX2 - BOX2, TypeError, "pontryagin_difference"),
    ("linear-image-wrong-cols", lambda: np.ones((2, 3)) @ BOX2, DimensionMismatchError, "3"),
    ("problem-A-not-square", lambda: _problem(A=np.ones((2, 3))), SelfTrigError, "A"),
    ("problem-B-wrong-rows", lambda: _problem(B=np.ones((3, 1))), SelfTrigError, "B"),
    ("problem-A-nan", lambda: _problem(A=np.array([[np.nan, 0.0], [0.0, 1.0]])),
     InvalidInputError, "A"),
    ("problem-U-wrong-dim", lambda: _problem(U=BOX2), DimensionMismatchError, "U"),
    ("problem-W-wrong-dim", lambda: _problem(W=BOX1), DimensionMismatchError, "W"),
    ("problem-X-unbounded",
     lambda: _problem(X=Polytope(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([1.0, 1.0]))),
     UnboundedSetError, "X"),
    ("problem-U-empty", lambda: _problem(U=Polytope.empty(1)), EmptySetError, "U"),
    ("problem-terminal-empty", lambda: _problem(terminal=Polytope.empty(2)), EmptySetError, "X"),
    ("problem-horizon-zero", lambda: _problem(horizon=0), InvalidInputError, "horizon"),
    ("problem-x0-wrong-shape", lambda: _problem(x0=np.zeros(3)), DimensionMismatchError, "x0"),
    ("problem-x0-nan", lambda: _problem(x0=np.array([np.nan, 0.0])), InvalidInputError, "x0"),
    ("problem-not-polytope-U", lambda: _problem(U="box"), InvalidInputError, "U"),
    ("tube-disturbance-too-large",
     lambda: compute_tube(_problem(W=Polytope.box([-2.0, -2.0], [2.0, 2.0]))),
     EmptySetError, "W"),
    ("controller-unknown-solver", lambda: SelfTriggeredController(_problem(), solver="fast"),
     InvalidInputError, "solver"),
    ("controller-unknown-rule",
     lambda: SelfTriggeredController(_problem(), input_rule="cheapest"),
     InvalidInputError, "input_rule"),
    ("controller-gamma-below-one",
     lambda: SelfTriggeredController(_problem(), gamma_factor=0.5),
     InvalidInputError, "gamma_factor"),
    ("controller-Q-wrong-shape", lambda: SelfTriggeredController(_problem(), Q=np.eye(3)),
     DimensionMismatchError, "Q"),
    ("controller-gain-wrong-shape",
     lambda: SelfTriggeredController(_problem(), reference_gain=np.ones((2, 2))),
     DimensionMismatchError, "reference_gain"),
    ("decide-k-negative", lambda: _ctrl().decide(-1, np.zeros(2)), InvalidInputError, "k"),
    ("decide-k-too-large", lambda: _ctrl().decide(3, np.zeros(2)), InvalidInputError, "k"),
    ("decide-k-float", lambda: _ctrl().decide(0.5, np.zeros(2)), InvalidInputError, "k"),
    ("decide-x-nan", lambda: _ctrl().decide(0, np.array([np.nan, 0.0])), InvalidInputError, "x"),
    ("decide-x-wrong-shape", lambda: _ctrl().decide(0, np.zeros(3)), DimensionMismatchError, "x"),
    ("decide-x-outside", _outside_state, InfeasibleProblemError, "X*_0"),
    ("simulate-seed-none",
     lambda: simulate(_ctrl(), _problem(), Uniform(), None,  # type: ignore[arg-type]
                      x0=np.zeros(2)),
     InvalidInputError, "rng"),
    ("simulate-x0-wrong-shape",
     lambda: simulate(_ctrl(), _problem(), Uniform(), 0, x0=np.zeros(5)),
     DimensionMismatchError, "x0"),
    ("simulate-unknown-stop",
     lambda: simulate(_ctrl(), _problem(), Uniform(), 0, x0=np.zeros(2),
                      stop="sometimes"),  # type: ignore[arg-type]
     InvalidInputError, "stop"),
    ("unknown-disturbance-model", lambda: disturbance_from_name("gaussian-ish"),
     InvalidInputError, "gaussian-ish"),
]


@pytest.mark.parametrize(("call", "error", "fragment"),
                         [pytest.param(c, e, f, id=i) for i, c, e, f in CASES])
def test_bad_input_raises_typed_error(call: Callable[[], Any], error: type[BaseException],
                                      fragment: str) -> None:
    """Each bad input raises the typed error and the message names what is wrong."""
    with pytest.raises(error) as info:
        call()
    assert fragment.lower() in str(info.value).lower()


def test_catalogue_has_at_least_forty_kinds() -> None:
    """The catalogue quoted in docs/reliability.md keeps at least 40 distinct kinds."""
    assert len({i for i, *_ in CASES}) == len(CASES) >= 40

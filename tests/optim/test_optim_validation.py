"""Input validation: typed errors naming the offending argument."""

from __future__ import annotations

import numpy as np
import pytest

from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.optim import LPModel, solve_lp, solve_milp, solve_qp

A = np.array([[1.0, 0.0], [0.0, 1.0]])
B = np.array([1.0, 1.0])


@pytest.mark.parametrize("backend", ["highspy", "scipy"])
@pytest.mark.parametrize(
    ("kwargs", "error", "name"),
    [
        ({"c": [np.nan, 1.0], "A_ub": A, "b_ub": B}, InvalidInputError, "`c`"),
        ({"c": [np.inf, 1.0], "A_ub": A, "b_ub": B}, InvalidInputError, "`c`"),
        ({"c": [1.0, 1.0], "A_ub": [[1.0, np.nan], [0, 1]], "b_ub": B}, InvalidInputError,
         "`A_ub`"),
        ({"c": [1.0, 1.0], "A_ub": A, "b_ub": [1.0, np.inf]}, InvalidInputError, "`b_ub`"),
        ({"c": [1.0, 1.0], "A_eq": A, "b_eq": [np.nan, 0.0]}, InvalidInputError, "`b_eq`"),
        ({"c": [1.0, 1.0], "A_ub": np.ones((2, 3)), "b_ub": B}, DimensionMismatchError,
         "`A_ub`"),
        ({"c": [1.0, 1.0], "A_ub": A, "b_ub": [1.0, 1.0, 1.0]}, DimensionMismatchError,
         "`b_ub`"),
        ({"c": [1.0, 1.0], "A_eq": np.ones((1, 3)), "b_eq": [1.0]}, DimensionMismatchError,
         "`A_eq`"),
        ({"c": np.ones((2, 2)), "A_ub": A, "b_ub": B}, DimensionMismatchError, "`c`"),
        ({"c": [], "A_ub": None, "b_ub": None}, DimensionMismatchError, "`c`"),
        ({"c": [1.0, 1.0], "A_ub": A, "b_ub": None}, InvalidInputError, "`b_ub`"),
        ({"c": [1.0, 1.0], "A_ub": None, "b_ub": B}, InvalidInputError, "`A_ub`"),
        ({"c": [1.0, 1.0], "bounds": ([0.0, np.nan], 1.0)}, InvalidInputError, "bounds"),
        ({"c": [1.0, 1.0], "bounds": ([0.0, 0.0, 0.0], 1.0)}, DimensionMismatchError,
         "bounds"),
        ({"c": [1.0, 1.0], "bounds": (np.inf, 1.0)}, InvalidInputError, "bounds"),
        ({"c": [1.0, 1.0], "bounds": (0.0, -np.inf)}, InvalidInputError, "bounds"),
        ({"c": [1.0, 1.0], "bounds": 3.0}, InvalidInputError, "bounds"),
        ({"c": ["a", "b"]}, InvalidInputError, "`c`"),
    ],
)
def test_solve_lp_rejects(backend, kwargs, error, name):
    """Bad LP input raises the typed error and names the argument."""
    with pytest.raises(error, match=name):
        solve_lp(backend=backend, **kwargs)


def test_unknown_backend():
    """An unknown backend is an InvalidInputError naming `backend` and the choices."""
    with pytest.raises(InvalidInputError, match=r"`backend`.*highspy"):
        solve_lp([1.0], backend="gurobi")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="`backend`"):
        solve_milp([1.0], integrality=[1], backend="cvxpy")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("integrality", "error"),
    [([1, 0, 1], DimensionMismatchError), ([2, 0], InvalidInputError),
     ([0.5, 1.0], InvalidInputError), (["x", "y"], InvalidInputError)],
)
def test_integrality_validated(integrality, error):
    """`integrality` must have length n and hold only bool/0/1."""
    with pytest.raises(error, match="`integrality`"):
        solve_milp([1.0, 1.0], A, B, integrality=integrality)


@pytest.mark.parametrize("limit", [0.0, -1.0, np.nan, np.inf])
def test_time_limit_validated(limit):
    """`time_limit` must be a positive finite number."""
    with pytest.raises(InvalidInputError, match="`time_limit`"):
        solve_milp([1.0, 1.0], A, B, integrality=[1, 1], time_limit=limit)


def test_qp_hessian_validated():
    """`H` must be finite, square of size n and PSD."""
    with pytest.raises(DimensionMismatchError, match="`H`"):
        solve_qp(np.eye(3), [1.0, 1.0])
    with pytest.raises(InvalidInputError, match="`H`"):
        solve_qp([[1.0, np.nan], [0.0, 1.0]], [1.0, 1.0])
    with pytest.raises(InvalidInputError, match="`H` must be positive semidefinite"):
        solve_qp(np.diag([1.0, -1.0]), [1.0, 1.0])


def test_lpmodel_validation():
    """LPModel checks its matrices at construction and its costs / rhs per call."""
    with pytest.raises(DimensionMismatchError, match="`A_ub`"):
        LPModel([1.0, 2.0], [1.0])
    with pytest.raises(DimensionMismatchError, match="`b_ub`"):
        LPModel(A, [1.0])
    with pytest.raises(InvalidInputError, match="`A_ub`"):
        LPModel([[np.inf, 0.0]], [1.0])
    model = LPModel(A, B)
    with pytest.raises(DimensionMismatchError, match="`c`"):
        model.minimize([1.0, 2.0, 3.0])
    with pytest.raises(InvalidInputError, match="`c`"):
        model.maximize([np.nan, 0.0])
    with pytest.raises(DimensionMismatchError, match="`C`"):
        model.maximize_many(np.ones((3, 3)))
    with pytest.raises(InvalidInputError, match="`C`"):
        model.minimize_many([[np.nan, 0.0]])
    with pytest.raises(DimensionMismatchError, match="`b_ub`"):
        model.set_rhs([1.0])
    with pytest.raises(DimensionMismatchError, match="`b_eq`"):
        model.set_rhs(b_eq=[1.0])

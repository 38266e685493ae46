"""Convex inner approximations of backward reachable sets in non-convex safe regions.

Remark 3.1 / Example 3: when the state constraint X_k is a union of convex cells (the
free space around obstacles) the exact backward reachable set is a union of polytopes.
The tube keeps one convex piece per step: X*_k = P_k ∩ X_k ∩ C_k for one chosen cell C_k.
Since P_k is monotone in its target and X*_{k+1} is a subset of the exact set, induction
gives X*_k ⊆ exact X*_k: the approximation is *inner* (sound) and every state of it can
still be steered robustly into X*_{k+1} without leaving the safe region.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from selftrig.errors import DimensionMismatchError, EmptySetError, InvalidInputError
from selftrig.sets import Polytope
from selftrig.tolerance import Tolerance

__all__ = ["CellRule", "InnerApproximation"]

CellRule = Literal["largest-chebyshev", "path"]
_RULES = ("largest-chebyshev", "path")


@dataclass(frozen=True)
class InnerApproximation:
    """Per-step convex cells of a non-convex safe region and the rule that picks one.

    Parameters
    ----------
    cells : sequence
        ``cells[k]`` for k = 0..N-1: a sequence of convex Polytopes whose union is the
        safe region at step k, or ``None`` when X_k itself is the (convex) safe region.
        The terminal set X_N = X*_N is never split. The problem's X_k is still
        intersected (use a workspace bounding box there), so the safe set at step k is
        ``X_k ∩ (union of cells[k])``.
    rule : {"largest-chebyshev", "path"}
        ``"largest-chebyshev"`` (default): keep the cell C maximising the Chebyshev radius
        of P_k ∩ X_k ∩ C (the piece with the largest inscribed ball, ties to the lowest
        index). ``"path"``: keep ``cells[k][path[k]]``; a ``None`` entry of ``path`` falls
        back to the largest-Chebyshev choice.
    path : sequence of int or None, optional
        Preferred cell index per step (required for ``rule="path"``, length N).

    Notes
    -----
    The choice is greedy, step by step backwards; it is sound for any choice but not
    optimal (a smaller piece now can lead to a larger X*_0). Cost per step: one
    Fourier-Motzkin projection for P_k, then per cell one intersection, one emptiness
    LP and one Chebyshev LP (for the "largest-chebyshev" rule), then ``minimal``.
    """

    cells: Sequence[Sequence[Polytope] | None]
    rule: CellRule = "largest-chebyshev"
    path: Sequence[int | None] | None = None

    def __post_init__(self) -> None:
        if self.rule not in _RULES:
            raise InvalidInputError(f"`rule` must be one of {_RULES}; got {self.rule!r}")
        cells = tuple(None if c is None else tuple(c) for c in self.cells)
        for k, ck in enumerate(cells):
            if ck is None:
                continue
            if len(ck) == 0:
                raise InvalidInputError(f"`cells[{k}]` is empty; give at least one cell or None")
            for j, C in enumerate(ck):
                if not isinstance(C, Polytope):
                    raise InvalidInputError(
                        f"`cells[{k}][{j}]` must be a Polytope; got {type(C).__name__}")
        object.__setattr__(self, "cells", cells)
        if self.rule == "path" and self.path is None:
            raise InvalidInputError("`path` is required when rule='path'")
        if self.path is not None:
            path = tuple(self.path)
            if len(path) != len(cells):
                raise DimensionMismatchError(
                    f"`path` must have one entry per step ({len(cells)}); got {len(path)}")
            for k, (p, ck) in enumerate(zip(path, cells, strict=True)):
                if p is None:
                    continue
                if ck is None or int(p) != p or not 0 <= p < len(ck):
                    n_cells = 0 if ck is None else len(ck)
                    raise InvalidInputError(
                        f"`path[{k}]` = {p!r} is not a cell index of `cells[{k}]` "
                        f"({n_cells} cells)")
            object.__setattr__(self, "path", path)

    def check(self, N: int, nx: int) -> None:
        """Raise if the cells do not fit a problem with horizon N and state dimension nx.

        Parameters
        ----------
        N : int
            The problem's horizon (``cells`` must have N entries, steps 0..N-1).
        nx : int
            The problem's state dimension (every cell must have it).

        Raises
        ------
        DimensionMismatchError
            If the number of entries or a cell's dimension does not fit.
        """
        if len(self.cells) != N:
            raise DimensionMismatchError(
                f"`cells` must have N = {N} entries (steps 0..N-1); got {len(self.cells)}")
        for k, ck in enumerate(self.cells):
            for j, C in enumerate(ck or ()):
                if C.dim != nx:
                    raise DimensionMismatchError(
                        f"`cells[{k}][{j}]` has dimension {C.dim}; expected {nx}")

    def select(self, k: int, P: Polytope, X: Polytope, tol: Tolerance
               ) -> tuple[Polytope, int | None]:
        """Return ``(X*_k, chosen cell index)`` for step k given the predecessor set P_k.

        ``X`` is the problem's X_k. The index is ``None`` when ``cells[k]`` is ``None``.

        Parameters
        ----------
        k : int
            The step, 0 <= k <= N - 1.
        P : Polytope
            The predecessor set P_k of X*_{k+1} (eq. (6b)).
        X : Polytope
            The problem's state constraint X_k.
        tol : Tolerance
            Tolerance policy of the emptiness tests and of the final ``minimal``; a cell
            must beat the best Chebyshev radius by more than ``tol.abs`` to replace it.

        Returns
        -------
        set : Polytope
            X*_k = P_k ∩ X_k ∩ C for the chosen cell C, in minimal form.
        cell : int or None
            The index of C in ``cells[k]``, None when ``cells[k]`` is None.

        Raises
        ------
        EmptySetError
            ``step=k`` when P_k ∩ X_k meets no cell (or not the prescribed one).
        """
        base = P & X
        ck = self.cells[k]
        if ck is None:
            if base.is_empty():
                raise EmptySetError(
                    f"X*_{k} = P_{k} ∩ X_{k} is empty: the states that can be steered "
                    f"robustly into X*_{k + 1} all violate X_{k}", step=k)
            return base.minimal(tol), None
        wanted = None if self.path is None else self.path[k]
        if wanted is not None:
            S = base & ck[wanted]
            if S.is_empty():
                raise EmptySetError(
                    f"X*_{k} = P_{k} ∩ X_{k} ∩ cells[{k}][{wanted}] is empty: the prescribed "
                    f"cell {wanted} of step {k} contains no state that can be steered "
                    f"robustly into X*_{k + 1}", step=k)
            return S.minimal(tol), int(wanted)
        best: tuple[float, int, Polytope] | None = None
        for j, C in enumerate(ck):
            S = base & C
            if S.is_empty():
                continue
            _, radius = S.chebyshev_ball()
            if best is None or radius > best[0] + tol.abs:
                best = (float(radius), j, S)
        if best is None:
            raise EmptySetError(
                f"X*_{k} is empty: P_{k} ∩ X_{k} meets none of the {len(ck)} cells of the "
                f"safe region at step {k} (no safe state can be steered robustly into "
                f"X*_{k + 1})", step=k)
        if not np.isfinite(best[0]):  # pragma: no cover - cells intersected with compact X_k
            raise InvalidInputError(f"cell {best[1]} of step {k} makes X*_{k} unbounded")
        return best[2].minimal(tol), best[1]

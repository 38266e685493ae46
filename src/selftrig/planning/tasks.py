"""Temporal tasks (reach R by a deadline, stay in R for s steps) compiled into a target tube.

Example 3 of the paper: a sequence of stages, each "reach region R no later than k = d"
or "stay in R for at least s steps after arrival", is turned into a target tube
{(X_k, k)} (Section 2) plus a convex inner approximation of its backward reachable sets
(Remark 3.1), with the arrival times chosen as early as feasible (Remark 3.2).

Timeline of a plan
------------------
A plan is one travel length ``L_i >= 1`` per Reach stage. With ``e_0 = 0``:

* Reach i: ``a_i = e_{i-1} + L_i`` (must be ``<= deadline``); the instants strictly between
  ``e_{i-1}`` and ``a_i`` are free travel (X_k = the safe region, handled by cells) and
  ``X_{a_i} = R_i``; ``e_i = a_i``.
* Stay (s steps, region R): ``X_k = R`` for ``k = e, ..., e + s`` (the robot is in R at
  arrival and stays for s more steps, i.e. s + 1 instants); ``e <- e + s``.

``N`` is the end of the last stage. Where two pinned regions meet at one instant (arrival
and first stay instant) the constraint is their intersection.

Inner approximation (Remark 3.1)
--------------------------------
Free instants use the cells of :meth:`Workspace.free_cells`. Each travel follows a
shortest path of overlapping cells ``c_0 -> ... -> c_P`` from a cell containing its start
(x0, or the whole previous pinned region) to a cell containing its target region.
Backwards from the target, the kept cell index p starts at P; at each step the predecessor
set P_k is computed and the rule is

    *switch* to the previous cell of the path (p <- p - 1) as soon as P_k ∩ c_{p-1}
    contains a Euclidean ball of radius ``switch_radius``; then X*_k = P_k ∩ c_p.

so the sets move along the path as early as it pays off, and the radius guard keeps a
switched set thick enough to survive the next ``⊖ W`` (default radius: the circumradius
of W plus a quarter of the Chebyshev radius of B U). Every X*_k is convex and lies in one
cell, hence in the safe region; by the monotonicity of P_k in its target, every X*_k is a
subset of the exact (non-convex) backward reachable set, so Algorithm 1 and the P^4 MILP
remain sound on it (Remark 3.1). The per-travel cell schedule (cell index as a function of
the number of steps to go) is fixed by a *reference* run from the whole target region and
then reused for every candidate plan, which makes every backward set monotone in its
arrival set.

Arrival times: forwards choice, backwards sets
----------------------------------------------
The tube is computed backwards from the last stage but arrival times must be chosen
forwards. The compiler searches plans in lexicographic order (earliest a_1 first, then
the earliest a_2 given a_1, ...), depth first, and accepts the first plan whose backward
tube is non-empty at every step and contains x0 in X*_0. Two facts keep this cheap:

* lower bounds: the reference run of travel i from the whole region R_i gives the
  smallest L_i for which its start condition can hold (x0 in the set for the first
  travel, a non-empty meeting with the previous pinned region otherwise); no arrival set
  inside R_i can do better (monotonicity), so smaller L_i are never tried, and a travel
  whose earliest possible arrival is after its deadline is reported at once, naming the
  stage;
* incremental backward computation: the dynamics are time invariant, so a backward set
  depends only on the *suffix* of per-instant constraints after it. Sets are stored in a
  trie keyed by that suffix, and candidate plans that share a suffix (e.g. every
  candidate length of the last travel, or the stage-3 tube under every stage-1
  candidate) share its sets.

Cost: one planar backward step is a few hundred microseconds (vertex arithmetic in
:mod:`selftrig.planning._polygon`, no LP); a reference run per travel and one tube per
tested plan, reusing shared suffixes, plus one Chebyshev LP per reference step.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig._validate import as_matrix, as_vector
from selftrig.errors import DimensionMismatchError, InfeasibleProblemError, InvalidInputError
from selftrig.planning import _polygon as pg
from selftrig.planning.workspace import Workspace
from selftrig.reachability import InnerApproximation, StepStats, TargetTube
from selftrig.sets import Polytope
from selftrig.systems import Problem

__all__ = ["CompiledTasks", "Reach", "Stay", "compile_tasks"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Reach:
    """Reach ``region`` no later than the absolute time ``deadline`` (k <= deadline).

    Parameters
    ----------
    region : Polytope
        The convex target region (dimension 2).
    deadline : int
        The latest absolute time step of arrival (>= 1).
    name : str, default ""
        The region's name, for messages.
    """

    region: Polytope
    deadline: int
    name: str = ""

    def describe(self) -> str:
        """Return a one-line description for messages."""
        return f"reach {self.name or 'region'} by k = {self.deadline}"


@dataclass(frozen=True)
class Stay:
    """Stay in ``region`` for at least ``steps`` steps after the previous stage ends.

    Parameters
    ----------
    region : Polytope
        The convex region to stay in (dimension 2).
    steps : int
        The number of steps (>= 1); the state is in ``region`` at ``steps + 1`` instants.
    name : str, default ""
        The region's name, for messages.
    """

    region: Polytope
    steps: int
    name: str = ""

    def describe(self) -> str:
        """Return a one-line description for messages."""
        return f"stay in {self.name or 'region'} for {self.steps} steps"


Stage = Reach | Stay
_Entry = tuple[str, Any]  # ("c", cell index) or ("p", tuple of stage indices)


class _Node:
    """A backward set in the suffix trie (``pre`` = its predecessor set, lazily)."""

    __slots__ = ("children", "pre", "seconds", "set")

    def __init__(self, S: pg.Poly, seconds: float) -> None:
        self.set = S
        self.pre: pg.Poly | None = None
        self.children: dict[_Entry, _Node] = {}
        self.seconds = seconds


@dataclass
class _Travel:
    stage: int
    path: list[int]
    start_pin: tuple[int, ...] | None  # None for the first travel (start x0)
    sched: list[int] = field(default_factory=list)  # sched[j-1] = cell at j steps to go
    L_min: int = 0

    def cell(self, j: int) -> int:
        return self.sched[min(j, len(self.sched)) - 1]


@dataclass(frozen=True)
class CompiledTasks:
    """A temporal task compiled into a target tube (see the module docstring).

    Attributes
    ----------
    problem : Problem
        ``A_k = A, B_k = B, U_k = U, W_k = W``; X_k = the bounding box of the safe region at
        free instants, the pinned region at arrival/stay instants; ``x0`` set.
    tube : TargetTube
        X*_0..X*_N, each convex and inside one cell (free instants) or the pinned region;
        ``tube.inner`` holds the cells and the chosen cell per step.
    arrival_times : tuple of int
        ``a_i`` of every Reach stage, in order.
    windows : tuple of (int, int)
        Per stage, the instants ``(first, last)`` it constrains: ``(a_i, a_i)`` for a Reach,
        ``(e, e + s)`` for a Stay.
    stages : tuple of Reach or Stay
        The compiled task's stages, in order.
    paths : tuple of list of int
        The cell path of each travel (start cell first).
    cell_at : tuple of int or None
        The cell kept at each step k = 0..N-1 (None at pinned instants).
    plans_tested : int
        Candidate plans whose full tube was evaluated.
    steps_computed : int
        Backward steps actually computed (shared suffixes counted once).
    seconds : float
        Wall-clock time of the compilation.
    """

    problem: Problem
    tube: TargetTube
    arrival_times: tuple[int, ...]
    windows: tuple[tuple[int, int], ...]
    stages: tuple[Stage, ...]
    paths: tuple[list[int], ...]
    cell_at: tuple[int | None, ...]
    plans_tested: int
    steps_computed: int
    seconds: float

    @property
    def N(self) -> int:
        """The horizon (end of the last stage)."""
        return self.problem.N


class _Compiler:
    def __init__(self, workspace: Workspace, stages: Sequence[Stage], x0: ArrayLike, *,
                 A: ArrayLike, B: ArrayLike, U: Polytope, W: Polytope,
                 switch_radius: float | None, delta: float, max_plans: int) -> None:
        if not isinstance(workspace, Workspace):
            raise InvalidInputError(
                f"`workspace` must be a Workspace; got {type(workspace).__name__}")
        if workspace.dim != 2:
            raise InvalidInputError(f"the task compiler is planar: `workspace` must be 2-D; "
                                    f"got dimension {workspace.dim}")
        self.ws = workspace
        self.A = as_matrix(A, "A", rows=2, cols=2)
        if abs(np.linalg.det(self.A)) < 1e-12:
            raise InvalidInputError("`A` must be invertible for the planar backward step")
        self.B = as_matrix(B, "B", rows=2)
        nu = self.B.shape[1]
        for nm, P, d in (("U", U, nu), ("W", W, 2)):
            if not isinstance(P, Polytope):
                raise InvalidInputError(f"`{nm}` must be a Polytope; got {type(P).__name__}")
            if P.dim != d:
                raise DimensionMismatchError(f"`{nm}` must have dimension {d}; got {P.dim}")
            if P.is_empty() or not P.is_bounded():
                raise InvalidInputError(f"`{nm}` must be non-empty and bounded")
        self.U, self.W = U, W
        self.x0 = as_vector(x0, "x0", size=2)
        if not workspace.is_safe(self.x0):
            raise InvalidInputError(f"`x0` = {self.x0.tolist()} is not in the safe region "
                                    f"(penetration {workspace.penetration(self.x0):.3g})")
        self.A_inv: NDArray[np.float64] = np.asarray(np.linalg.inv(self.A), dtype=np.float64)
        self.BUv = np.asarray(U.vertices(), dtype=np.float64) @ self.B.T
        self.Wv = np.asarray(W.vertices(), dtype=np.float64)
        if switch_radius is None:
            r_w = float(np.max(np.linalg.norm(self.Wv, axis=1)))
            _, r_bu = Polytope.from_vertices(self.BUv).chebyshev_ball() if pg.hull(
                self.BUv).shape[0] else (None, 0.0)
            switch_radius = r_w + 0.25 * float(r_bu)
        if not np.isfinite(switch_radius) or switch_radius < 0:
            raise InvalidInputError(f"`switch_radius` must be >= 0; got {switch_radius!r}")
        if not (np.isfinite(delta) and 0 <= delta < 1e-3):
            raise InvalidInputError(f"`delta` must be in [0, 1e-3); got {delta!r}")
        if int(max_plans) != max_plans or max_plans < 1:
            raise InvalidInputError(f"`max_plans` must be an integer >= 1; got {max_plans!r}")
        self.switch_radius, self.delta, self.max_plans = float(switch_radius), delta, max_plans
        self.cells = workspace.free_cells()
        self.cell_polys = [pg.from_polytope(C) for C in self.cells]
        self.cell_rows = [(C.A, C.b) for C in self.cells]
        self.stages = self._check_stages(stages)
        self._pins: dict[tuple[int, ...], tuple[pg.Poly, Polytope]] = {}
        self._roots: dict[_Entry, _Node] = {}
        self.steps = 0
        self.plans = 0

    # ------------------------------------------------------------------ validation
    def _check_stages(self, stages: Sequence[Stage]) -> tuple[Stage, ...]:
        st = tuple(stages)
        if not st:
            raise InvalidInputError("`stages` must contain at least one stage")
        last_deadline = 0
        for i, s in enumerate(st):
            label = f"stage {i + 1} ({type(s).__name__})"
            if not isinstance(s, Reach | Stay):
                raise InvalidInputError(f"`stages[{i}]` must be a Reach or a Stay; got "
                                        f"{type(s).__name__}")
            if not isinstance(s.region, Polytope) or s.region.dim != 2:
                raise InvalidInputError(f"{label}: `region` must be a 2-D Polytope")
            if s.region.is_empty() or not s.region.is_bounded():
                raise InvalidInputError(f"{label}: `region` must be non-empty and bounded")
            if not self.ws.cells_including(s.region):
                raise InvalidInputError(
                    f"{label}: `region` must lie inside one free cell of the workspace (a "
                    "convex part of the safe region, walls and obstacles grown by the margin)")
            if pg.from_polytope(s.region).shape[0] == 0:
                raise InvalidInputError(f"{label}: `region` must have non-empty interior")
            if isinstance(s, Reach):
                if isinstance(s.deadline, bool) or int(s.deadline) != s.deadline \
                        or s.deadline <= last_deadline:
                    raise InvalidInputError(
                        f"{label}: `deadline` must be an integer > {last_deadline} (the "
                        f"previous deadline); got {s.deadline!r}")
                last_deadline = int(s.deadline)
            else:
                if i == 0:
                    raise InvalidInputError("stage 1 must be a Reach (a Stay needs an arrival)")
                if isinstance(s.steps, bool) or int(s.steps) != s.steps or s.steps < 1:
                    raise InvalidInputError(f"{label}: `steps` must be an integer >= 1; got "
                                            f"{s.steps!r}")
        return st

    def _pin(self, key: tuple[int, ...]) -> tuple[pg.Poly, Polytope]:
        if key not in self._pins:
            R = self.stages[key[0]].region
            for i in key[1:]:
                R = R & self.stages[i].region
            V = pg.from_polytope(R)
            if V.shape[0] == 0:
                names = ", ".join(f"stage {i + 1}" for i in key)
                raise InvalidInputError(f"the regions of {names} meet at one instant but their "
                                        "intersection has empty interior")
            self._pins[key] = (V, R)
        return self._pins[key]

    # ------------------------------------------------------------------ backward steps
    def _rows(self, entry: _Entry) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if entry[0] == "c":
            return self.cell_rows[entry[1]]
        R = self._pin(entry[1])[1]
        return R.A, R.b

    def _pre(self, node: _Node) -> pg.Poly:
        if node.pre is None:
            node.pre = pg.predecessor(pg.erode(node.set, self.Wv), self.A_inv, self.BUv)
        return node.pre

    def _root(self, entry: _Entry) -> _Node:
        if entry not in self._roots:
            if entry[0] != "p":  # pragma: no cover - plans always end pinned
                raise InvalidInputError("the last instant of a plan must be pinned")
            self._roots[entry] = _Node(self._pin(entry[1])[0], 0.0)
        return self._roots[entry]

    def _child(self, node: _Node, entry: _Entry) -> _Node:
        child = node.children.get(entry)
        if child is None:
            t0 = time.perf_counter()
            A, b = self._rows(entry)
            S = pg.shrink(pg.clip(self._pre(node), A, b), self.delta)
            child = _Node(S, time.perf_counter() - t0)
            node.children[entry] = child
            self.steps += 1
        return child

    # ------------------------------------------------------------------ references
    def _segments(self) -> list[tuple[str, int]]:
        return [("travel" if isinstance(s, Reach) else "hold", i)
                for i, s in enumerate(self.stages)]

    def _end_key(self, i: int) -> tuple[int, ...]:
        """Pin key at the instant where stage i ends (its region and a following Stay's)."""
        key = [i]
        if i + 1 < len(self.stages) and isinstance(self.stages[i + 1], Stay):
            key.append(i + 1)
        return tuple(key)

    def _reference(self, tr: _Travel, max_len: int) -> None:
        """Fix the cell schedule of a travel and its smallest feasible length L_min."""
        st = self.stages[tr.stage]
        assert isinstance(st, Reach)
        path = tr.path
        p = len(path) - 1
        node = self._root(("p", (tr.stage,)))
        prev_area = -1.0
        for j in range(1, max_len + 1):
            P = self._pre(node)
            if P.shape[0] == 0:
                break
            if tr.start_pin is not None:
                A, b = self._rows(("p", tr.start_pin))
                if pg.shrink(pg.clip(P, A, b), self.delta).shape[0]:
                    tr.sched.append(path[p])
                    tr.L_min = j
                    return
            if p > 0:
                A, b = self.cell_rows[path[p - 1]]
                cand = pg.clip(P, A, b)
                if cand.shape[0] and pg.to_polytope(cand).chebyshev_ball()[1] \
                        >= self.switch_radius:
                    p -= 1
            tr.sched.append(path[p])
            node = self._child(node, ("c", path[p]))
            if node.set.shape[0] == 0:
                break
            if tr.start_pin is None and pg.contains(node.set, self.x0):
                tr.L_min = j
                return
            a = pg.area(node.set)
            if p == 0 and abs(a - prev_area) <= 1e-12 * max(a, 1.0):
                break  # the sets stopped growing in the start cell: no length helps
            prev_area = a
        start = (f"x0 = {self.x0.tolist()}" if tr.start_pin is None
                 else f"the region of stage {tr.start_pin[0] + 1}")
        raise InfeasibleProblemError(
            f"stage {tr.stage + 1} ({st.describe()}) cannot be met: even with the whole "
            f"region as arrival set and ignoring later stages, {start} cannot reach it "
            f"robustly within {max_len} steps, the time left before the deadline after the "
            f"earliest possible end of the earlier stages (cell path {path})",
            step=st.deadline)

    # ------------------------------------------------------------------ plans
    def _spec(self, lengths: Sequence[int], travels: list[_Travel]) -> list[_Entry]:
        spec: list[_Entry] = []
        t = 0
        for kind, i in self._segments():
            st = self.stages[i]
            if kind == "travel":
                tr, L = travels[t], lengths[t]
                if t == 0:
                    spec.append(("c", tr.cell(L)))
                spec.extend(("c", tr.cell(j)) for j in range(L - 1, 0, -1))
                spec.append(("p", (i,)))
                t += 1
            else:
                assert isinstance(st, Stay)
                prev = spec[-1]
                spec[-1] = ("p", (*prev[1], i))
                spec.extend(("p", (i,)) for _ in range(int(st.steps)))
        return spec

    def _tube(self, spec: list[_Entry]) -> tuple[list[_Node] | None, int]:
        """Return (nodes for k = 0..N, -1) or (None, failing step)."""
        N = len(spec) - 1
        node = self._root(spec[N])
        nodes = [node]
        for k in range(N - 1, -1, -1):
            node = self._child(node, spec[k])
            if node.set.shape[0] == 0:
                return None, k
            nodes.append(node)
        return nodes[::-1], -1

    def run(self) -> tuple[list[int], list[_Travel], list[_Entry], list[_Node]]:
        travels: list[_Travel] = []
        prev_pin: tuple[int, ...] | None = None
        e_min = 0
        for kind, i in self._segments():
            st = self.stages[i]
            if kind == "travel":
                assert isinstance(st, Reach)
                if prev_pin is None:
                    start_cells = np.flatnonzero(self.ws.cells_containing(self.x0)[0]).tolist()
                else:
                    start_cells = self.ws.cells_including(self._pin(prev_pin)[1])
                path = self.ws.cell_path(start_cells, self.ws.cells_including(st.region))
                tr = _Travel(i, path, prev_pin)
                self._reference(tr, int(st.deadline) - e_min)
                travels.append(tr)
                e_min += tr.L_min
                prev_pin = self._end_key(i)
            else:
                assert isinstance(st, Stay)
                e_min += int(st.steps)
                prev_pin = (i,)
        deepest = [0]
        result: list[Any] = []

        def extra_after(t: int) -> int:
            """Stay steps between travel t's arrival and the next travel's start."""
            s, i = 0, travels[t].stage + 1
            while i < len(self.stages) and isinstance(self.stages[i], Stay):
                s += int(self.stages[i].steps)  # type: ignore[union-attr]
                i += 1
            return s

        def feasible_start(t: int, L: int) -> bool:
            tr = travels[t]
            node = self._root(("p", (tr.stage,)))
            for j in range(1, L):
                node = self._child(node, ("c", tr.cell(j)))
                if node.set.shape[0] == 0:
                    return False
            if tr.start_pin is None:
                node = self._child(node, ("c", tr.cell(L)))
                return pg.contains(node.set, self.x0)
            node = self._child(node, ("p", tr.start_pin))
            return bool(node.set.shape[0])

        def dfs(t: int, lengths: list[int], e_prev: int) -> bool:
            deepest[0] = max(deepest[0], t)
            tr = travels[t]
            st = self.stages[tr.stage]
            assert isinstance(st, Reach)
            for L in range(tr.L_min, int(st.deadline) - e_prev + 1):
                if tr.L_min < L and not feasible_start(t, L):
                    continue
                cand = [*lengths, L]
                e = e_prev + L + extra_after(t)
                if t + 1 < len(travels):
                    if dfs(t + 1, cand, e):
                        return True
                    continue
                if self.plans >= self.max_plans:
                    raise InfeasibleProblemError(
                        f"the search for arrival times stopped after `max_plans` = "
                        f"{self.max_plans} candidate plans without a feasible one (last "
                        f"tried travel lengths {cand}); raise `max_plans` to search further")
                self.plans += 1
                spec = self._spec(cand, travels)
                nodes, k_fail = self._tube(spec)
                if nodes is not None and pg.contains(nodes[0].set, self.x0):
                    result.extend([cand, spec, nodes])
                    return True
                logger.debug("plan %s infeasible (empty at k=%d or x0 outside X*_0)", cand,
                             k_fail)
            return False

        if not dfs(0, [], 0):
            tr = travels[deepest[0]]
            st = self.stages[tr.stage]
            raise InfeasibleProblemError(
                f"stage {tr.stage + 1} ({st.describe()}) cannot be met: no arrival time "
                f"satisfies it together with the earlier stages (searched every arrival "
                f"time of the earlier stages up to their deadlines; {self.plans} plans "
                "tested)", step=int(st.deadline))  # type: ignore[union-attr]
        best, spec, nodes = result
        return best, travels, spec, nodes


def compile_tasks(workspace: Workspace, stages: Sequence[Stage], x0: ArrayLike, *,
                  A: ArrayLike, B: ArrayLike, U: Polytope, W: Polytope,
                  switch_radius: float | None = None, delta: float = 1e-9,
                  max_plans: int = 500, name: str = "") -> CompiledTasks:
    """Compile temporal stages into a target tube with earliest feasible arrival times.

    Parameters
    ----------
    workspace : Workspace
        The planar workspace (safe region and its cells).
    stages : sequence of Reach or Stay
        The task, in order; the first stage is a Reach; deadlines are absolute times and
        strictly increasing; every region lies inside one free cell.
    x0 : array_like, shape (2,)
        The initial state (must be safe).
    A, B : array_like
        Time-invariant dynamics x+ = A x + B u + w (A invertible).
    U, W : Polytope
        Input and disturbance sets (compact; W may be {0}).
    switch_radius : float, optional
        Ball radius that ``P_k ∩ c_{p-1}`` must contain before the cell rule moves to the
        previous cell of the path (default: circumradius of W + Chebyshev radius of B U / 4).
    delta : float
        Inward offset of every computed set (absorbs rounding; sound direction).
    max_plans : int
        Cap on the number of full candidate tubes evaluated by the search.
    name : str
        Problem label.

    Returns
    -------
    CompiledTasks

    Raises
    ------
    InfeasibleProblemError
        Naming the stage and its deadline when no arrival time can meet it (``.step`` =
        the deadline).
    InvalidInputError
        For malformed stages, regions outside the safe cells, unsafe x0, bad sets.

    Notes
    -----
    Method, rule and cost: see the module docstring. The sets are an inner approximation
    (Remark 3.1) of the exact backward reachable sets of the compiled tube, offset inwards
    by ``delta``; X*_N is the last pinned region itself.
    """
    t0 = time.perf_counter()
    c = _Compiler(workspace, stages, x0, A=A, B=B, U=U, W=W, switch_radius=switch_radius,
                  delta=delta, max_plans=max_plans)
    lengths, travels, spec, nodes = c.run()
    N = len(spec) - 1
    box = workspace.safe_box
    X: list[Polytope] = []
    cells_k: list[Sequence[Polytope] | None] = []
    path_k: list[int | None] = []
    for k, entry in enumerate(spec):
        if entry[0] == "c":
            X.append(box)
            if k < N:
                cells_k.append(c.cells)
                path_k.append(int(entry[1]))
        else:
            X.append(c._pin(entry[1])[1])
            if k < N:
                cells_k.append(None)
                path_k.append(None)
    Am, Bm = c.A, c.B
    problem = Problem(A=(Am,) * N, B=(Bm,) * N, U=(c.U,) * N, W=(c.W,) * N, X=tuple(X),
                      x0=c.x0, name=name)
    sets = tuple(pg.to_polytope(nd.set) for nd in nodes)
    Q: list[Polytope] = []
    for k in range(N):
        Qk = pg.erode(nodes[k + 1].set, c.Wv)
        if Qk.shape[0] == 0:  # pragma: no cover - X*_k non-empty implies Q_{k+1} non-empty
            raise InfeasibleProblemError(f"Q_{k + 1} = X*_{k + 1} ⊖ W is empty", step=k)
        Q.append(pg.to_polytope(Qk))
    stats = tuple(StepStats(k, sets[k].n_constraints, nodes[k].seconds, path_k[k] if k < N
                            else None) for k in range(N + 1))
    inner = InnerApproximation(cells=cells_k, rule="path", path=path_k)
    tube = TargetTube(problem=problem, sets=sets, stats=stats, Q=tuple(Q), inner=inner)
    arrivals: list[int] = []
    windows: list[tuple[int, int]] = []
    e, t = 0, 0
    for s in c.stages:
        if isinstance(s, Reach):
            e += lengths[t]
            t += 1
            arrivals.append(e)
            windows.append((e, e))
        else:
            windows.append((e, e + int(s.steps)))
            e += int(s.steps)
    seconds = time.perf_counter() - t0
    logger.info("compiled %d stages: arrivals %s, N = %d, %d plans, %d steps, %.3f s",
                len(c.stages), arrivals, N, c.plans, c.steps, seconds)
    return CompiledTasks(problem=problem, tube=tube, arrival_times=tuple(arrivals),
                         windows=tuple(windows), stages=c.stages,
                         paths=tuple(tr.path for tr in travels), cell_at=tuple(path_k),
                         plans_tested=c.plans, steps_computed=c.steps, seconds=seconds)

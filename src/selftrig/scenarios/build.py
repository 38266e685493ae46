"""Turn a validated :class:`Scenario` into a :class:`selftrig.systems.Problem`.

The builder computes what a problem file may leave to the library: the LQR gain (for
invariant terminal sets, the feedback input rule and the baselines), the terminal set
(epsilon-mRPI or maximal RPI of A + B K) and the minimal horizon (Remark 3.2).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.errors import InfeasibleProblemError, ProblemFileError
from selftrig.scenarios.files import Scenario, SetSpec
from selftrig.scenarios.schema import Field, check_table
from selftrig.sets import Polytope
from selftrig.systems import Problem

__all__ = ["BuiltProblem", "build_problem", "tube_kwargs"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BuiltProblem:
    """A scenario with its problem and the offline ingredients that were computed.

    Parameters
    ----------
    scenario : Scenario
        The parsed problem file.
    problem : Problem
        The built problem (horizon resolved, terminal set computed).
    K : ndarray of shape (nu, nx) or None
        The LQR gain (u = K x) from the file's ``[cost]``; None without ``[cost]`` or for a
        time-varying system.
    P : ndarray of shape (nx, nx) or None
        The Riccati solution that goes with ``K``.
    terminal : Polytope
        The terminal set X_N (given, or the mRPI / maximal RPI set the file asks for).
    info : dict, optional
        How the offline ingredients were obtained (``"lqr"``, ``"terminal"``, ``"horizon"``:
        kind, sizes, seconds), for reports.
    """

    scenario: Scenario
    problem: Problem
    K: NDArray[np.float64] | None
    P: NDArray[np.float64] | None
    terminal: Polytope
    info: dict[str, Any] = field(default_factory=dict)
    _cache: dict[str, Any] = field(default_factory=dict, init=False, repr=False,
                                   compare=False)

    def __repr__(self) -> str:
        return (f"BuiltProblem({self.scenario.name!r}, {self.problem!r}, "
                f"terminal facets={self.terminal.n_constraints}, "
                f"LQR gain={'yes' if self.K is not None else 'no'})")

    @property
    def x0(self) -> NDArray[np.float64] | None:
        """The first initial state of the scenario (or None)."""
        return self.problem.x0

    def tube_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``compute_tube`` (the file's ``[tube]`` and CLI flags)."""
        return tube_kwargs(self.scenario)

    def target_tube(self, *, progress: bool = False) -> Any:
        """The target tube of the problem with the file's ``[tube]`` options (cached).

        This (with :meth:`controller_options`) is what lets
        ``SelfTriggeredController(built)`` use the same data as ``selftrig run``.

        Parameters
        ----------
        progress : bool, default False
            Show the per-step progress of :func:`~selftrig.reachability.compute_tube`
            (only when the tube is computed, not when it comes from the cache).

        Returns
        -------
        TargetTube
            The tube, computed on the first call and cached on this object.
        """
        if "tube" not in self._cache:
            from selftrig.reachability import compute_tube

            kwargs = self.tube_kwargs()
            if progress:
                kwargs["progress"] = True
            self._cache["tube"] = compute_tube(self.problem, **kwargs)
        return self._cache["tube"]

    def controller_options(self) -> dict[str, Any]:
        """``[controller]`` and ``[cost]`` as SelfTriggeredController arguments.

        ``solver`` and ``input_rule`` (defaults ``"exact"``, ``"least-cost"``), the cost
        weights ``Q``, ``R`` and the LQR gain as ``reference_gain`` (None when the file has
        no ``[cost]`` or the system is time-varying).
        """
        ctl = self.scenario.controller
        extra = {key: ctl[key] for key in ("hold_rule", "beta", "max_hold", "tail") if key in ctl}
        return {"solver": ctl.get("solver", "exact"),
                "input_rule": ctl.get("input_rule", "least-cost"),
                "Q": self.scenario.Q, "R": self.scenario.R, "reference_gain": self.K, **extra}


def tube_kwargs(scenario: Scenario) -> dict[str, Any]:
    """Keyword arguments of ``compute_tube`` from the scenario's ``[tube]`` (and flags).

    Only the keys that were given are passed, so a file without ``[tube]`` calls
    ``compute_tube(problem)`` exactly as before. A key that this version's
    ``compute_tube`` does not accept is a ProblemFileError naming it (not a TypeError).
    """
    import inspect

    from selftrig.reachability import compute_tube

    out = dict(scenario.tube)
    params = inspect.signature(compute_tube).parameters
    for key in out:
        if key not in params:
            raise ProblemFileError(
                f"{scenario.source}: `tube.{key}` (--{key.replace('_', '-')}) is not supported "
                f"by this version of selftrig (compute_tube has no `{key}` option)")
    return out


def _sets_at(scenario: Scenario, key: str, k: int, dim: int,
             cache: dict[int, Polytope]) -> Polytope:
    spec: SetSpec | None = None
    for seg in scenario.segments:
        if seg.first <= k <= (seg.last if seg.last >= 0 else k):
            spec = getattr(seg, key)
            break
    if spec is None:
        spec = scenario.sets.get(key)
    if spec is None:
        raise ProblemFileError(f"{scenario.source}: no `{key}` set covers step {k}")
    if id(spec) not in cache:
        cache[id(spec)] = spec.build(dim)
    return cache[id(spec)]


def _lqr(scenario: Scenario) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    from selftrig.systems.lqr import lqr

    if scenario.Q is None or scenario.R is None:
        raise ProblemFileError(f"{scenario.source}: `cost.Q` and `cost.R` are needed for the "
                               "LQR gain (invariant terminal set, feedback rule, baselines)")
    seg = scenario.segments[0]
    res = lqr(seg.A, seg.B, scenario.Q, scenario.R)
    return np.asarray(res.K), np.asarray(res.P)


def _terminal(scenario: Scenario, X: Polytope, U: Polytope, W: Polytope, *,
              K: NDArray[np.float64] | None, info: dict[str, Any]) -> Polytope:
    spec = scenario.sets.get("terminal")
    nx = scenario.nx
    if spec is None:
        raise ProblemFileError(f"{scenario.source}: missing required key `sets.terminal`")
    if not spec.is_invariant_kind:
        return spec.build(nx)
    if not scenario.is_time_invariant or K is None:
        raise ProblemFileError(f"{scenario.source}: `{spec.where}` needs a time-invariant "
                               "system and cost.Q/cost.R (for the LQR gain)")
    seg = scenario.segments[0]
    A_cl = seg.A + seg.B @ K
    t0 = time.perf_counter()
    if spec.kind == "mrpi":
        from selftrig.invariant import minimal_rpi

        check_table(spec.params, {"epsilon": Field("float")}, spec.where, spec.source)
        eps = float(spec.params.get("epsilon", 1e-3))
        if not eps > 0:
            raise ProblemFileError(f"{spec.source}: `{spec.where}.epsilon` must be > 0; "
                                   f"got {eps!r}")
        mres = minimal_rpi(A_cl, W, epsilon=eps)
        omega = mres.set
        info["terminal"] = {"kind": "epsilon-mRPI (Rakovic et al. 2005)", "epsilon": eps,
                            "s": int(mres.s), "alpha": float(mres.alpha)}
    else:
        from selftrig.invariant import admissible_set, maximal_rpi

        check_table(spec.params, {"max_iter": Field("int")}, spec.where, spec.source)
        res = maximal_rpi(A_cl, W, admissible_set(X, U, K),
                          max_iter=int(spec.params.get("max_iter", 200)))
        omega = res.set
        info["terminal"] = {"kind": "maximal RPI (Kolmanovsky-Gilbert 1998)",
                            "iterations": int(res.iterations)}
    omega = omega.minimal()
    info["terminal"].update({"facets": omega.n_constraints,
                             "seconds": time.perf_counter() - t0})
    if not omega.is_subset(X):
        raise ProblemFileError(f"{scenario.source}: the terminal set ({spec.kind}) is not "
                               "inside the state constraints")
    return omega


def build_problem(scenario: Scenario, *, x0_index: int = 0) -> BuiltProblem:
    """Compute the terminal set and horizon, and return the :class:`Problem`.

    Parameters
    ----------
    scenario : Scenario
        A parsed problem file (:func:`~selftrig.scenarios.load`).
    x0_index : int, default 0
        Which of the file's initial states (``initial.x0``) becomes ``problem.x0``.

    Returns
    -------
    BuiltProblem
        The problem with its terminal set, LQR gain (if ``[cost]``) and build information.

    Raises
    ------
    ProblemFileError
        Inconsistent data (dimensions, missing sets).
    InfeasibleProblemError
        No horizon up to ``max_horizon`` makes x0 feasible (minimal-horizon search).
    EmptySetError
        A set of the data is empty.
    """
    nx, nu = scenario.nx, scenario.nu
    info: dict[str, Any] = {}
    cache: dict[int, Polytope] = {}
    K = P = None
    if scenario.Q is not None and scenario.R is not None and scenario.is_time_invariant:
        K, P = _lqr(scenario)
        info["lqr"] = {"K": K.tolist(), "P": P.tolist()}
    x0 = scenario.x0[x0_index] if scenario.x0 else None
    if scenario.is_time_invariant:
        seg = scenario.segments[0]
        X = _sets_at(scenario, "state", 0, nx, cache)
        U = _sets_at(scenario, "input", 0, nu, cache)
        W = _sets_at(scenario, "disturbance", 0, nx, cache)
        terminal = _terminal(scenario, X, U, W, K=K, info=info)
        initial = scenario.sets["initial"].build(nx) if "initial" in scenario.sets else None
        if scenario.horizon == "minimal":
            if x0 is None:
                raise ProblemFileError(f"{scenario.source}: `problem.horizon = \"minimal\"` "
                                       "needs an initial state (`initial.x0`)")
            from selftrig.reachability import minimal_horizon

            t0 = time.perf_counter()
            N = minimal_horizon(seg.A, seg.B, U=U, W=W, X=X, terminal=terminal, x0=x0,
                                max_horizon=scenario.max_horizon)
            info["horizon"] = {"N": int(N), "search": "minimal (Remark 3.2)",
                               "seconds": time.perf_counter() - t0}
        else:
            N = int(scenario.horizon)
            info["horizon"] = {"N": N, "search": "given"}
        problem = Problem.time_invariant(seg.A, seg.B, U=U, W=W, X=X, terminal=terminal,
                                         horizon=N, x0=x0, initial_set=initial,
                                         name=scenario.name)
        return BuiltProblem(scenario, problem, K, P, terminal, info)
    N = scenario.segments[-1].last + 1
    A, B, Us, Ws, Xs = [], [], [], [], []
    for seg in scenario.segments:
        for k in range(seg.first, seg.last + 1):
            A.append(seg.A)
            B.append(seg.B)
            Us.append(_sets_at(scenario, "input", k, nu, cache))
            Ws.append(_sets_at(scenario, "disturbance", k, nx, cache))
            Xs.append(_sets_at(scenario, "state", k, nx, cache))
    if "initial" in scenario.sets:
        Xs[0] = scenario.sets["initial"].build(nx)
    terminal = _terminal(scenario, Xs[-1], Us[-1], Ws[-1], K=K, info=info)
    info["horizon"] = {"N": N, "search": "given by the segments"}
    problem = Problem(A=tuple(A), B=tuple(B), U=tuple(Us), W=tuple(Ws),
                      X=(*Xs, terminal), x0=x0, name=scenario.name)
    return BuiltProblem(scenario, problem, K, P, terminal, info)


def check_x0(built: BuiltProblem, tube_sets: tuple[Polytope, ...]) -> None:
    """Raise InfeasibleProblemError when x0 is outside X*_0, with the violation."""
    x0 = built.problem.x0
    if x0 is None:
        return
    S0 = tube_sets[0]
    viol = float(S0.violation(x0))
    if viol > 0.0:  # exact, toward safety: the controller certifies only exact members
        raise InfeasibleProblemError(
            f"x0 = {np.array2string(x0, precision=4)} is outside X*_0: the target tube is not "
            f"reachable from it (largest constraint violation {viol:.4g}: how far x0 lies "
            "beyond a facet of X*_0, unit-norm rows, in state units)", margin=-viol)

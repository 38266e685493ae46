"""Offline section: terminal set, horizon, tube and controller tables of the examples."""

from __future__ import annotations

import functools
import importlib
from typing import Any

import numpy as np

from selftrig.errors import SelfTrigError

from ._util import _best_of, _scenario_available, _traced_peak, precomputed_bytes
from .online import OnlineCase, _scenario_case
from .records import (
    Example3Case,
    Example3Offline,
    InvariantSets,
    MaximalRpiResult,
    MrpiResult,
    OfflineExample,
    OfflineSection,
    Skipped,
)


def _offline_example(name: str, *, repeats: int) -> tuple[OfflineExample, Any]:
    """Build (terminal set, horizon), tube, controller tables of one example; time + memory."""
    from selftrig.control import SelfTriggeredController, TriggerTables
    from selftrig.experiments.common import Offline
    from selftrig.reachability import compute_tube
    from selftrig.scenarios import build_problem, load

    scenario = load(name)
    t_build, built = _best_of(lambda: build_problem(scenario), 1)
    pb = built.problem
    t_tube, tube = _best_of(lambda: compute_tube(pb), repeats)
    t_tab, _ = _best_of(lambda: TriggerTables(pb, tube.sets), repeats)
    t_ctrl, ctrl = _best_of(lambda: SelfTriggeredController(tube, solver="exact"), repeats)
    t_paper, _ = _best_of(lambda: SelfTriggeredController(tube, solver="paper-milp"), 1)
    t_milp, _ = _best_of(lambda: SelfTriggeredController(tube, solver="exact-milp"), 1)
    res = OfflineExample(
        horizon=pb.N, nx=pb.nx, nu=pb.nu,
        build_s=t_build, build_info={k: v for k, v in built.info.items() if k != "lqr"},
        tube_s=t_tube, facets=[int(s.facets) for s in tube.stats],
        tables_s=t_tab, controller_exact_s=t_ctrl,
        controller_paper_milp_s=t_paper, controller_exact_milp_s=t_milp,
        tube_plus_precompute_s=t_tube + t_ctrl,
        precomputed=precomputed_bytes(ctrl),
        peak_tube_bytes=_traced_peak(lambda: compute_tube(pb)),
        peak_controller_exact_bytes=_traced_peak(
            lambda: SelfTriggeredController(tube, solver="exact")),
    )
    return res, Offline(built, tube, t_tube)


def _offline_invariant(off: Any, *, repeats: int) -> InvariantSets:
    """Epsilon-mRPI and maximal RPI set of A + B K for Example 1's data."""
    from selftrig.invariant import admissible_set, maximal_rpi, minimal_rpi

    built = off.built
    pb = built.problem
    A_cl = pb.A[0] + pb.B[0] @ built.K
    W, X, U = pb.W[0], pb.X[0], pb.U[0]
    t_m, mres = _best_of(lambda: minimal_rpi(A_cl, W, epsilon=1e-3), repeats)
    Y = admissible_set(X, U, built.K)
    t_x, xres = _best_of(lambda: maximal_rpi(A_cl, W, Y), repeats)
    return InvariantSets(
        mrpi=MrpiResult(epsilon=1e-3, s=int(mres.s), seconds=t_m,
                        facets=int(mres.set.minimal().n_constraints),
                        peak_bytes=_traced_peak(lambda: minimal_rpi(A_cl, W, epsilon=1e-3))),
        maximal_rpi=MaximalRpiResult(iterations=int(xres.iterations), seconds=t_x,
                                     facets=int(xres.set.minimal().n_constraints),
                                     peak_bytes=_traced_peak(lambda: maximal_rpi(A_cl, W, Y))),
    )


def _example3_offline(*, repeats: int) -> tuple[Example3Offline | Skipped, OnlineCase | None]:
    """Example 3: task compilation (its tube bank) + controller tables per Algorithm 1 case.

    Uses :mod:`selftrig.planning` (``load_example``, ``PlanningProblem.compile``). When the
    module or the scenario is missing, or its API differs, the result says so (visible
    skip) instead of failing the suite.
    """
    try:
        planning_cases = importlib.import_module("selftrig.planning.cases")
    except ImportError as exc:
        return Skipped(f"selftrig.planning is not available ({exc})"), None
    if not _scenario_available("example3"):
        return Skipped("scenarios/data/example3.toml is not available yet"), None
    from selftrig.control import SelfTriggeredController
    from selftrig.scenarios import load
    from selftrig.simulation import simulate
    from selftrig.simulation.disturbances import disturbance_from_name

    try:
        pp = planning_cases.load_example(load("example3"))
        cases: dict[str, Example3Case] = {}
        online: OnlineCase | None = None
        for case in pp.cases:
            if case.method != "algorithm1":
                continue
            t_comp, comp = _best_of(functools.partial(pp.compile, case.W), repeats)
            tube = comp.tube
            t_ctrl, ctrl = _best_of(
                functools.partial(SelfTriggeredController, tube, solver="exact"), repeats)
            cases[case.name] = Example3Case(
                horizon=comp.problem.N, compile_s=t_comp, controller_exact_s=t_ctrl,
                tube_plus_precompute_s=t_comp + t_ctrl,
                plans_tested=int(comp.plans_tested),
                steps_computed=int(comp.steps_computed),
                facets=[int(s.facets) for s in tube.stats],
                precomputed=precomputed_bytes(ctrl),
                peak_compile_bytes=_traced_peak(functools.partial(pp.compile, case.W)),
            )
            if online is None:
                rec = simulate(ctrl, comp.problem, disturbance_from_name("uniform"),
                               np.random.default_rng(case.seed))
                states = [(int(k), rec.states[k]) for k in rec.sampling_instants
                          if k < comp.problem.N]

                def make(method: str, t: Any = tube, **kw: Any) -> Any:
                    if method == "rstmpc":
                        raise ValueError("RSTMPC needs a cost and time-invariant constraints; "
                                         "Example 3 has neither")
                    return SelfTriggeredController(t, solver=method, **kw)

                online = OnlineCase(states, make, f"closed-loop run of case {case.name!r}",
                                    slow_paper=True)
    except (SelfTrigError, ValueError, AttributeError, TypeError) as exc:
        return Skipped(f"example3 failed through selftrig.planning: "
                       f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"), None
    if not cases:
        return Skipped("example3 has no Algorithm 1 case"), None
    worst = max(cases.values(), key=lambda r: r.tube_plus_precompute_s)
    out = Example3Offline(cases=cases, horizon=worst.horizon,
                          tube_plus_precompute_s=worst.tube_plus_precompute_s,
                          facets=worst.facets, precomputed=worst.precomputed,
                          controller_exact_s=worst.controller_exact_s, tube_s=worst.compile_s)
    return out, online


def bench_offline(*, quick: bool) -> tuple[OfflineSection, dict[str, OnlineCase]]:
    """Offline phase of the examples and the invariant sets; returns (results, online cases).

    The online cases carry the closed-loop states the online section times the solvers on.

    Parameters
    ----------
    quick : bool
        One repeat per timing and 5 closed-loop runs per example (else 3 and 30).

    Returns
    -------
    tuple of OfflineSection and dict of str to OnlineCase
        The section's record and the examples' online cases.
    """
    repeats = 1 if quick else 3
    results = OfflineSection()
    cases: dict[str, OnlineCase] = {}
    results.example1, off = _offline_example("example1", repeats=repeats)
    results.invariant_example1 = _offline_invariant(off, repeats=repeats)
    cases["example1"] = _scenario_case(off, 5 if quick else 30)
    results.example2, off = _offline_example("example2", repeats=repeats)
    cases["example2"] = _scenario_case(off, 5 if quick else 30)
    results.example3, case3 = _example3_offline(repeats=repeats)
    if case3 is not None:
        cases["example3"] = case3
    return results, cases

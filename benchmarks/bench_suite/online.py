"""Online section: every solver on the same closed-loop states of the examples."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._util import _profile_exact, _time_decisions
from .records import DecisionTiming, OnlineExample, Skipped

log = logging.getLogger("selftrig.bench")  # shown by the CLI's logging set-up


#: Online methods timed on the same states (name, family). "rstmpc" is the baseline.
ONLINE_METHODS = ("exact", "exact-milp", "paper-milp", "rstmpc")


def _collect_states(off: Any, runs: int, seed: int) -> list[tuple[int, NDArray[np.float64]]]:
    """Sampling instants and states of closed-loop runs of Algorithm 1 (exact)."""
    from selftrig.experiments.common import (
        disturbance_model,
        draw_sequences,
        make_controller,
        monte_carlo,
    )
    from selftrig.scenarios.methods import parse_method

    spec = parse_method("algorithm1-exact")
    ctrl = make_controller(spec, off)
    seq = draw_sequences(off.built, runs, seed, [spec], disturbance_model(off.built))
    recs = monte_carlo(ctrl, spec, off.built, seq, seed=seed)
    states = []
    for r in recs:
        for k in r.sampling_instants:
            if k < off.built.problem.N and k < r.states.shape[0]:
                states.append((int(k), np.array(r.states[k], dtype=float)))
    return states


@dataclasses.dataclass
class OnlineCase:
    """What the online section needs of one example: states and a controller factory."""

    states: list[tuple[int, NDArray[np.float64]]]
    make: Callable[..., Any]  # make(method, **overrides) -> controller, or raises ValueError
    states_from: str
    slow_paper: bool = False  # paper-milp's LP (10) tables are long to build (skip if quick)


def _scenario_case(off: Any, runs: int) -> OnlineCase:
    from selftrig.experiments.common import make_controller

    def make(method: str, **kw: Any) -> Any:
        return make_controller("rstmpc" if method == "rstmpc" else f"algorithm1-{method}",
                               off, **kw)

    return OnlineCase(_collect_states(off, runs, seed=1), make,
                      f"{runs} closed-loop runs of algorithm1-exact")


def _numpy_floor(states: Sequence[tuple[int, NDArray[np.float64]]], ctrl: Any) -> float:
    """Median seconds of the irreducible online arithmetic ``b - G x`` (one matvec)."""
    samples = []
    for k, x in states:
        tab = ctrl.tables.tables[k]
        t0 = time.perf_counter()
        tab.b_exact - tab.G_x @ x
        samples.append(time.perf_counter() - t0)
    return float(np.median(samples)) if samples else math.nan


def bench_online(cases: dict[str, OnlineCase], *, quick: bool) -> dict[str, OnlineExample]:
    """Online solve times of every solver on the same closed-loop states, per example.

    Parameters
    ----------
    cases : dict of str to OnlineCase
        The examples' closed-loop states and controller factories (from the offline
        section).
    quick : bool
        Fewer repeats, and paper-milp skipped where its set-up is slow.

    Returns
    -------
    dict of str to OnlineExample
        One record per example.
    """
    out: dict[str, OnlineExample] = {}
    for name, case in cases.items():
        states = case.states
        methods: dict[str, DecisionTiming | Skipped] = {}
        ctrls: dict[str, Any] = {}
        ctor: dict[str, float] = {}
        for method in ONLINE_METHODS:
            if quick and method == "paper-milp" and len(states) and case.slow_paper:
                methods[method] = Skipped("quick mode (LP (10) tables take long)")
                continue
            try:
                t0 = time.perf_counter()
                ctrls[method] = case.make(method)
                ctor[method] = time.perf_counter() - t0
            except ValueError as exc:  # RSTMPC needs a time-invariant system with a cost
                methods[method] = Skipped(" ".join(str(exc).split()))
        for method, ctrl in ctrls.items():
            fast = method in ("exact", "rstmpc")
            reps = (3 if quick else 25) if fast else (1 if quick else 3)
            timing = _time_decisions(ctrl, states, reps)
            timing.constructor_s = ctor[method]
            methods[method] = timing
            log.info("online %s %s: median %.1f us", name, method,
                     timing.solve.median_us or math.nan)
        exact = methods["exact"]
        assert isinstance(exact, DecisionTiming)  # constructed above or the section fails
        ex = exact.solve.median_us
        ratios = {m: (r.solve.median_us / ex if ex and isinstance(r, DecisionTiming)
                      and r.solve.median_us else None)
                  for m, r in methods.items() if m != "exact"}
        rules = {}
        for rule in ("least-cost", "closest-to-feedback", "max-margin", "solver"):
            c = case.make("exact", input_rule=rule)
            rules[rule] = _time_decisions(c, states, 2 if quick else 10).solve.median_us
        out[name] = OnlineExample(
            states_from=case.states_from, n_states=len(states), methods=methods,
            ratios_vs_exact=ratios, exact_by_input_rule_median_us=rules,
            numpy_matvec_floor_us=1e6 * _numpy_floor(states, ctrls["exact"]),
            exact_profile=_profile_exact(ctrls["exact"], states, 3 if quick else 20))
    return out

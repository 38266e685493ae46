"""Metrics of closed-loop runs and common random numbers for method comparisons.

The indexes are those of the paper's Example 1: number of samplings, average
inter-sampling time, performance ``J = sum_k ||x_k||_Q^2 + ||u_k||_R^2`` up to the stopping
time, and online solve time per sampling instant -- plus violations and failures.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from selftrig.errors import InvalidInputError
from selftrig.simulation.closed_loop import RunRecord
from selftrig.simulation.disturbances import DisturbanceModel, Fixed, WorstCase

if TYPE_CHECKING:
    from selftrig.sets import Polytope
    from selftrig.systems import Problem

__all__ = ["aggregate", "aggregate_phases", "common_disturbances", "phase_metrics",
           "run_metrics", "solve_time_stats"]


def solve_time_stats(times: Sequence[float]) -> dict[str, float | None]:
    """Return median, 95th percentile (linear interpolation) and max of ``times``, seconds.

    All three are None for an empty sequence.

    Parameters
    ----------
    times : sequence of float
        Durations in seconds (e.g. ``RunRecord.solve_times``).

    Returns
    -------
    dict
        ``solve_time_median_s``, ``solve_time_p95_s`` and ``solve_time_max_s``.
    """
    t = np.asarray(list(times), dtype=np.float64)
    if t.size == 0:
        return {"solve_time_median_s": None, "solve_time_p95_s": None, "solve_time_max_s": None}
    return {"solve_time_median_s": float(np.median(t)),
            "solve_time_p95_s": float(np.percentile(t, 95)),
            "solve_time_max_s": float(np.max(t))}


def run_metrics(record: RunRecord) -> dict[str, Any]:
    """Return the metrics of one run.

    Keys: ``samplings``, ``steps`` (stopping time K), ``mean_inter_sampling_time``
    (``steps / samplings``, None without samplings), ``cost`` (J), ``violations`` (count),
    ``failed``, and the solve-time statistics of :func:`solve_time_stats` over the run's
    sampling instants (controller-reported ``Decision.solve_time``).

    Parameters
    ----------
    record : RunRecord
        One closed-loop run from :func:`~selftrig.simulation.simulate`.

    Returns
    -------
    dict
        The metrics above, JSON-ready.

    Notes
    -----
    ``steps / samplings`` counts the time actually simulated, so a hold cut short by the
    stop rule counts only its applied steps.
    """
    n = record.n_samplings
    out: dict[str, Any] = {
        "samplings": n,
        "steps": record.steps,
        "mean_inter_sampling_time": record.steps / n if n else None,
        "cost": float(record.cost),
        "violations": len(record.violations),
        "failed": bool(record.failed),
    }
    out.update(solve_time_stats(record.solve_times))
    return out


def aggregate(records: Iterable[RunRecord], *, include_failed: bool = False) -> dict[str, Any]:
    """Aggregate metrics over runs.

    Parameters
    ----------
    records : iterable of RunRecord
        The runs to pool (e.g. one Monte-Carlo batch of one method).
    include_failed : bool
        Whether failed runs enter the performance indexes (default False: a failed run stops
        early, so its cost and samplings are not comparable). ``violations`` and
        ``failures`` always count every run.

    Returns
    -------
    dict
        ``runs``, ``failures`` (failed runs), ``violations`` (total violation entries),
        ``runs_with_violations``, ``included_runs``, ``mean_inter_sampling_time``
        (total steps / total samplings over included runs -- a ratio of sums, not a mean of
        ratios), ``mean_samplings``, ``mean_cost``, ``solve_time_median_s``,
        ``solve_time_p95_s``, ``solve_time_max_s`` (pooled over the sampling instants of the
        included runs). Means are None when no run is included.
    """
    recs = list(records)
    used = [r for r in recs if include_failed or not r.failed]
    steps = sum(r.steps for r in used)
    samplings = sum(r.n_samplings for r in used)
    out: dict[str, Any] = {
        "runs": len(recs),
        "failures": sum(1 for r in recs if r.failed),
        "violations": sum(len(r.violations) for r in recs),
        "runs_with_violations": sum(1 for r in recs if r.violations),
        "included_runs": len(used),
        "mean_inter_sampling_time": steps / samplings if samplings else None,
        "mean_samplings": samplings / len(used) if used else None,
        "mean_cost": float(np.mean([r.cost for r in used])) if used else None,
    }
    out.update(solve_time_stats([t for r in used for t in r.solve_times]))
    return out


def common_disturbances(problem: Problem, model: DisturbanceModel, n_runs: int,
                        seed: int, length: int | None = None) -> list[Fixed]:
    """Pre-draw disturbance sequences so that every method sees the same realisations.

    Parameters
    ----------
    problem : Problem
        Provides ``W_0 .. W_{N-1}``; for ``k >= N`` the last set is reused (only for a
        time-invariant problem).
    model : DisturbanceModel
        A state-independent model (uniform, vertices, gaussian, a callable that ignores the
        context).
    n_runs : int
        Number of sequences.
    seed : int
        Root seed; run i uses ``SeedSequence(seed).spawn(n_runs)[i]`` (independent streams).
    length : int, optional
        Sequence length (default N). Use the longest run length of any method (e.g.
        ``max_steps`` of an MPC baseline).

    Returns
    -------
    list of Fixed
        One model per run, its ``source`` recording the model, seed and run index.

    Raises
    ------
    InvalidInputError
        For :class:`WorstCase`: a worst-case disturbance depends on the closed-loop state and
        on the certificate of the method being simulated, so there is no sequence that is
        "the same" for two methods; run worst-case campaigns with the model itself.

    Notes
    -----
    Common random numbers reduce the variance of *differences* between methods: the
    comparison of two methods on run i is paired. The model is called with
    ``context=None``, so a callable that needs the state fails here rather than silently.
    """
    if isinstance(model, WorstCase):
        raise InvalidInputError(
            "`model` worst-case cannot be pre-drawn: it depends on the state and the "
            "certificate of the method being simulated; simulate it directly"
        )
    if isinstance(n_runs, bool) or int(n_runs) != n_runs or n_runs < 1:
        raise InvalidInputError(f"`n_runs` must be an integer >= 1; got {n_runs!r}")
    N = problem.N
    L = N if length is None else length
    if isinstance(L, bool) or int(L) != L or L < 1:
        raise InvalidInputError(f"`length` must be an integer >= 1; got {length!r}")
    L = int(L)
    if L > N and not problem.is_time_invariant:
        raise InvalidInputError(
            f"`length` = {L} exceeds the horizon N = {N} of a time-varying problem"
        )
    children = np.random.SeedSequence(int(seed)).spawn(int(n_runs))
    out: list[Fixed] = []
    for i, child in enumerate(children):
        gen = np.random.default_rng(child)
        seq = np.array([model.sample(k, problem.W[min(k, N - 1)], gen, None)
                        for k in range(L)], dtype=np.float64).reshape(L, problem.nx)
        out.append(Fixed(seq, source={"model": model.to_dict(), "seed": int(seed), "run": i}))
    return out


def _phase(record: RunRecord, lo: int, hi: int) -> dict[str, Any]:
    """Metrics of the steps ``lo <= k < hi`` of a run."""
    steps = max(hi - lo, 0)
    n = sum(1 for k in record.sampling_instants if lo <= k < hi)
    X, U = record.states[lo:hi], record.inputs[lo:hi]
    cost = float(np.einsum("ki,ij,kj->", X, record.Q, X)
                 + np.einsum("ki,ij,kj->", U, record.R, U)) if steps else 0.0
    return {"steps": steps, "samplings": n,
            "mean_inter_sampling_time": steps / n if n else None,
            "cost": cost, "cost_per_step": cost / steps if steps else None,
            "violations": sum(1 for v in record.violations if lo <= v.step < hi)}


def phase_metrics(record: RunRecord, T: Polytope) -> dict[str, Any]:
    """Metrics of a long run split at its entry into the tail set T (issue #12).

    Parameters
    ----------
    record : RunRecord
        A long run (``stop="never"``) of a controller with a tail.
    T : Polytope
        The tail set (``controller.tail.T``).

    Returns
    -------
    dict
        ``entry_step``: the first k with ``x_k`` in T (exact test ``A x <= b``, no slack;
        None if the run never enters), ``transient`` (steps ``k < entry_step``) and
        ``steady`` (``k >= entry_step``), each with ``steps``, ``samplings`` (sampling
        instants in the phase), ``mean_inter_sampling_time`` (steps / samplings),
        ``cost`` and ``cost_per_step`` (``||x_k||_Q^2 + ||u_k||_R^2``) and
        ``violations``; plus ``failed``.

    Notes
    -----
    A hold that starts before the entry and ends after it counts as a sampling of the
    transient only (the steady phase starts with the first sampling at or after entry,
    so its inter-sampling time is a slight over-estimate of at most one hold). Cost
    ``O(K)`` membership products.
    """
    K = record.steps
    X = record.states[: K + 1]
    inside = np.all(np.asarray(T.b) >= X @ np.asarray(T.A).T, axis=1) if K + 1 else []
    hits = np.flatnonzero(inside)
    entry = int(hits[0]) if hits.size else None
    cut = K if entry is None else min(entry, K)
    return {"entry_step": entry, "transient": _phase(record, 0, cut),
            "steady": _phase(record, cut, K) if entry is not None else None,
            "failed": bool(record.failed)}


def aggregate_phases(records: Iterable[RunRecord], T: Polytope) -> dict[str, Any]:
    """Pool :func:`phase_metrics` over runs (ratios of sums, all runs included).

    Returns ``runs``, ``failures``, ``violations``, ``never_entered`` (runs that never
    reach T), ``mean_entry_step``, and for ``transient`` / ``steady``: ``steps``,
    ``samplings``, ``mean_inter_sampling_time`` (total steps / total samplings),
    ``cost_per_step`` (total cost / total steps) and ``violations``.

    Parameters
    ----------
    records : iterable of RunRecord
        Long runs (``stop="never"``) of one controller.
    T : Polytope
        The tail set (``controller.tail.T``) that splits transient and steady state.

    Returns
    -------
    dict
        The pooled metrics above.
    """
    recs = list(records)
    per = [phase_metrics(r, T) for r in recs]
    out: dict[str, Any] = {
        "runs": len(recs), "failures": sum(1 for r in recs if r.failed),
        "violations": sum(len(r.violations) for r in recs),
        "never_entered": sum(1 for m in per if m["entry_step"] is None)}
    entries = [m["entry_step"] for m in per if m["entry_step"] is not None]
    out["mean_entry_step"] = float(np.mean(entries)) if entries else None
    for ph in ("transient", "steady"):
        parts = [m[ph] for m in per if m[ph] is not None]
        steps = sum(p["steps"] for p in parts)
        n = sum(p["samplings"] for p in parts)
        cost = sum(p["cost"] for p in parts)
        out[ph] = {"steps": steps, "samplings": n,
                   "mean_inter_sampling_time": steps / n if n else None,
                   "cost_per_step": cost / steps if steps else None,
                   "violations": sum(p["violations"] for p in parts)}
    return out

"""Example 1 beyond the paper (issue #12): a Pareto comparison and the run-for-ever variant.

:func:`pareto_sweep` measures mean inter-sampling time against mean cost J for Algorithm 1
(cost-bounded hold rule ``beta`` x horizon N x input rule), for the reconstructed RSTMPC
(its ``beta`` sweep, both input modes) and for periodic MPC, all on the same disturbance
sequences (common random numbers: the sequences of the main Example 1 table).
:func:`mark_dominated` computes the non-dominated front; :func:`front_summary` says whether
the Algorithm 1 front dominates the RSTMPC zero-order-hold front; :func:`ordering_sentence`
states, from the measured numbers only, which ordering a table gives.

:func:`forever_study` runs Algorithm 1 with its tail, RSTMPC and periodic MPC for many steps
past N on common disturbance sequences and splits every run at its entry into the tail set.

Nothing here is tuned to a number: the grids are the issue's, every point is measured.
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from selftrig.errors import InvalidInputError
from selftrig.experiments.common import (
    Offline,
    compute_offline,
    disturbance_model,
    make_controller,
    monte_carlo,
    save_figure,
    summarise,
)
from selftrig.experiments.progress import iterate, plural
from selftrig.scenarios import build_problem, load
from selftrig.scenarios.methods import parse_method
from selftrig.simulation import common_disturbances, phase_metrics, simulate

if TYPE_CHECKING:
    from selftrig.experiments.comparison import ComparisonResult
    from selftrig.simulation.disturbances import Fixed

__all__ = [
    "DEFAULT_FOREVER_RUNS",
    "DEFAULT_FOREVER_STEPS",
    "FOREVER_METHODS",
    "ParetoGrid",
    "figure_forever",
    "figure_pareto",
    "forever_rows",
    "forever_study",
    "front_summary",
    "mark_dominated",
    "ordering_sentence",
    "ordering_tables",
    "pareto_point",
    "pareto_sweep",
    "summary_text",
]

log = logging.getLogger("selftrig")

#: runs and steps of the run-for-ever variant in ``reproduce example1`` (the issue's
#: figure is 100 runs of 10,000 steps: about 25-50 min on one core, mostly the MPC QPs)
DEFAULT_FOREVER_RUNS = 10
DEFAULT_FOREVER_STEPS = 1000
#: the methods of the run-for-ever variant (Algorithm 1 with its tail; the MPC baselines
#: are time invariant and run for ever as they are)
FOREVER_METHODS = ("algorithm1-exact", "rstmpc", "periodic")

_ALG1 = "Algorithm 1"
_RSTMPC = "RSTMPC"
_PERIODIC = "periodic MPC"


@dataclass(frozen=True)
class ParetoGrid:
    """The configurations of the Pareto sweep.

    Parameters
    ----------
    betas : sequence of float
        Algorithm 1's cost-bounded hold rule ``J_M <= beta J_1`` (``inf``: the maximal hold,
        run as ``hold_rule="max"``, which is the same rule).
    horizons : sequence of int
        Algorithm 1's horizons N (the tube is rebuilt for each; each must be >= the minimal
        horizon of x0, else the tube does not contain x0 and the point fails).
    rules : sequence of str
        Algorithm 1's input rules.
    rstmpc_betas : sequence of float
        RSTMPC's cost-ratio parameter (rule A; ``inf``: rule B, the largest feasible hold).
    rstmpc_modes : sequence of str
        RSTMPC's input modes (``"zoh"``, ``"sequence"``).
    periodic : bool
        Whether periodic MPC is a point.
    """

    betas: tuple[float, ...] = (1.0, 1.05, 1.1, 1.25, 1.5, 2.0, math.inf)
    horizons: tuple[int, ...] = (6, 8, 10, 14)
    rules: tuple[str, ...] = ("least-cost", "cost-to-go", "closest-to-feedback", "max-margin")
    rstmpc_betas: tuple[float, ...] = (1.0, 1.05, 1.1, 1.25, 1.5, 2.0, math.inf)
    rstmpc_modes: tuple[str, ...] = ("zoh", "sequence")
    periodic: bool = True

    def jobs(self, source: str, *, runs: int, seed: int, length: int,
             base_horizon: int) -> list[dict[str, Any]]:
        """One job (a JSON-safe dict) per configuration.

        Parameters
        ----------
        source : str
            The problem file (path or shipped name) every job loads.
        runs : int
            Closed-loop runs per configuration.
        seed : int
            Root seed of the common disturbance sequences.
        length : int
            Length of every sequence (the longest run of any configuration).
        base_horizon : int
            The file's horizon, on which the MPC baselines run.

        Returns
        -------
        list of dict
            Jobs with ``job_id``, ``family``, ``params`` and the shared keys above.
        """
        common = {"source": source, "runs": int(runs), "seed": int(seed),
                  "length": int(length), "base_horizon": int(base_horizon)}
        jobs: list[dict[str, Any]] = []
        for N in self.horizons:
            for rule in self.rules:
                for beta in self.betas:
                    inf = math.isinf(beta)
                    params = {"N": int(N), "input_rule": rule,
                              "hold_rule": "max" if inf else "cost-bounded",
                              "beta": None if inf else float(beta)}
                    jobs.append({"job_id": f"alg1-N{N}-{rule}-b{_beta_text(beta)}",
                                 "family": "algorithm1", "params": params, **common})
        for mode in self.rstmpc_modes:
            for beta in self.rstmpc_betas:
                inf = math.isinf(beta)
                params = {"input_mode": mode, "rule": "B" if inf else "A",
                          "beta": None if inf else float(beta)}
                jobs.append({"job_id": f"rstmpc-{mode}-b{_beta_text(beta)}",
                             "family": "rstmpc", "params": params, **common})
        if self.periodic:
            jobs.append({"job_id": "periodic", "family": "periodic",
                         "params": {"N": int(base_horizon)}, **common})
        return jobs


def _beta_text(beta: float | None) -> str:
    return "inf" if beta is None or math.isinf(beta) else f"{beta:g}"


# --------------------------------------------------------------------------- the front


def _dominates(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether a = (inter-sampling, cost) dominates b: >= holds, <= cost, one strict."""
    return a[0] >= b[0] and a[1] <= b[1] and (a[0] > b[0] or a[1] < b[1])


def mark_dominated(points: Sequence[tuple[float | None, float | None]]) -> list[bool]:
    """For each (mean inter-sampling time, mean cost) pair, whether another pair dominates it.

    Parameters
    ----------
    points : sequence of (float or None, float or None)
        ``(t, J)``: longer inter-sampling time ``t`` and lower cost ``J`` are better. A pair
        with a None (a configuration whose every run failed: nothing measured) is never on
        the front (True) and dominates nothing.

    Returns
    -------
    list of bool
        ``True`` when some other pair has ``t' >= t`` and ``J' <= J`` with one strict;
        equal pairs do not dominate each other (both stay on the front).

    Raises
    ------
    InvalidInputError
        If a value is NaN.

    Notes
    -----
    Exact comparisons, no tolerance. Cost ``O(n log n)``: sort by ``t`` descending then
    ``J`` ascending and sweep, keeping the least cost seen at strictly longer ``t``.
    """
    vals: list[tuple[float, float] | None] = []
    for i, (t, J) in enumerate(points):
        if t is None or J is None:
            vals.append(None)
            continue
        tf, Jf = float(t), float(J)
        if math.isnan(tf) or math.isnan(Jf):
            raise InvalidInputError(f"`points[{i}]` has a NaN: {(t, J)!r}")
        vals.append((tf, Jf))
    out = [True] * len(vals)
    order = sorted((i for i, v in enumerate(vals) if v is not None),
                   key=lambda i: (-vals[i][0], vals[i][1]))  # type: ignore[index]
    best_longer = math.inf  # least cost among points with a strictly longer t
    g = 0
    while g < len(order):
        t = vals[order[g]][0]  # type: ignore[index]
        h = g
        while h < len(order) and vals[order[h]][0] == t:  # type: ignore[index]
            h += 1
        group_min = vals[order[g]][1]  # type: ignore[index]  # sorted: the group's least cost
        for i in order[g:h]:
            J = vals[i][1]  # type: ignore[index]
            # dominated by a longer hold at <= cost, or by an equal hold at lower cost
            out[i] = best_longer <= J or group_min < J
        best_longer = min(best_longer, group_min)
        g = h
    return out


def _xy(p: Mapping[str, Any]) -> tuple[float | None, float | None]:
    return p.get("mean_inter_sampling_time"), p.get("mean_cost")


def front_summary(points: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The fronts of a Pareto sweep and whether Algorithm 1's dominates RSTMPC zoh's.

    Parameters
    ----------
    points : sequence of mapping
        Points of :func:`pareto_sweep` (``method``, ``params``, ``label``,
        ``mean_inter_sampling_time``, ``mean_cost``).

    Returns
    -------
    dict
        ``front`` (labels of the overall non-dominated points, by increasing cost),
        ``algorithm1_front`` and ``rstmpc_zoh_front`` (each family's own front, as
        ``{label, mean_inter_sampling_time, mean_cost}``), ``rstmpc_zoh_not_dominated``
        (labels of RSTMPC zoh front points that no Algorithm 1 point weakly dominates,
        i.e. none has ``t >= t_r`` and ``J <= J_r``), ``algorithm1_dominates_rstmpc_zoh``
        (that list is empty and the RSTMPC zoh front is not empty) and ``sentence`` (one
        sentence stating it, generated from the numbers).
    """
    def family(pred: Any) -> list[Mapping[str, Any]]:
        return [p for p in points if pred(p) and None not in _xy(p)]

    def own_front(pts: list[Mapping[str, Any]]) -> list[dict[str, Any]]:
        flags = mark_dominated([_xy(p) for p in pts])
        keep = [p for p, d in zip(pts, flags, strict=True) if not d]
        keep.sort(key=lambda p: (p["mean_cost"], -p["mean_inter_sampling_time"]))
        return [{"label": p.get("label", ""), "mean_inter_sampling_time":
                 p["mean_inter_sampling_time"], "mean_cost": p["mean_cost"]} for p in keep]

    alg = family(lambda p: p["method"] == _ALG1)
    zoh = family(lambda p: p["method"] == _RSTMPC and p["params"].get("input_mode") == "zoh")
    overall = own_front(family(lambda p: True))
    alg_front, zoh_front = own_front(alg), own_front(zoh)
    open_points = [r for r in zoh_front
                   if not any(a["mean_inter_sampling_time"] >= r["mean_inter_sampling_time"]
                              and a["mean_cost"] <= r["mean_cost"] for a in alg)]
    dominates = bool(zoh_front) and bool(alg) and not open_points
    if not zoh_front or not alg:
        sentence = "No Algorithm 1 or RSTMPC zoh point was measured: no front comparison."
    elif dominates:
        sentence = (f"The Algorithm 1 front dominates the RSTMPC zoh front: each of the "
                    f"{plural(len(zoh_front), 'RSTMPC zoh front point')} is matched by an "
                    "Algorithm 1 point with an equal or longer mean inter-sampling time at an "
                    "equal or lower mean cost.")
    else:
        sentence = (f"The Algorithm 1 front does not dominate the RSTMPC zoh front: "
                    f"{len(open_points)} of its {plural(len(zoh_front), 'point')} ("
                    + ", ".join(f"{r['label']}: {r['mean_inter_sampling_time']:.3f} at J = "
                                f"{r['mean_cost']:.1f}" for r in open_points)
                    + ") have no Algorithm 1 point with an equal or longer mean "
                    "inter-sampling time at an equal or lower mean cost.")
    return {"front": [p["label"] for p in overall], "algorithm1_front": alg_front,
            "rstmpc_zoh_front": zoh_front,
            "rstmpc_zoh_not_dominated": [r["label"] for r in open_points],
            "algorithm1_dominates_rstmpc_zoh": dominates, "sentence": sentence}


# --------------------------------------------------------------------------- orderings


def ordering_sentence(algorithm1: Mapping[str, Any], rstmpc: Mapping[str, Any], *,
                      beta: float, rel_tol: float = 1e-9) -> str:
    """One sentence: how Algorithm 1 compares with RSTMPC on holds and on cost.

    Parameters
    ----------
    algorithm1, rstmpc : mapping
        Each with ``mean_inter_sampling_time`` and ``mean_cost`` (measured; None: not
        measured).
    beta : float
        RSTMPC's cost-ratio parameter of the table (``inf``: rule B), quoted in the sentence.
    rel_tol : float
        Relative tolerance under which two means count as equal (``math.isclose``).

    Returns
    -------
    str
        E.g. "Against RSTMPC at beta = 1.25, Algorithm 1 holds shorter (mean inter-sampling
        time 1.505 vs 1.867) at a lower cost (mean J 666.0 vs 678.6, -1.9 %): a trade-off,
        RSTMPC samples less often but costs more." Every word of the ordering follows from
        the four numbers.

    Raises
    ------
    InvalidInputError
        If ``rel_tol`` is negative or not finite.
    """
    if not (math.isfinite(rel_tol) and rel_tol >= 0.0):
        raise InvalidInputError(f"`rel_tol` must be a finite number >= 0; got {rel_tol!r}")
    b = _beta_text(beta)
    ta, tr = algorithm1.get("mean_inter_sampling_time"), rstmpc.get("mean_inter_sampling_time")
    ja, jr = algorithm1.get("mean_cost"), rstmpc.get("mean_cost")
    if None in (ta, tr, ja, jr):
        return (f"Against RSTMPC at beta = {b}, no ordering: a method has no measured run "
                "(every run failed).")
    assert ta is not None and tr is not None and ja is not None and jr is not None
    dt = 0 if math.isclose(ta, tr, rel_tol=rel_tol) else (1 if ta > tr else -1)
    dj = 0 if math.isclose(ja, jr, rel_tol=rel_tol) else (1 if ja > jr else -1)
    holds = {1: "holds longer", 0: "holds as long", -1: "holds shorter"}[dt]
    cost = {1: "at a higher cost", 0: "at the same cost", -1: "at a lower cost"}[dj]
    pct = 100.0 * (ja - jr) / abs(jr) if jr else math.nan
    if dt >= 0 and dj <= 0 and (dt, dj) != (0, 0):
        verdict = ("Algorithm 1 dominates (the paper's ordering: less communication without "
                   "a loss in performance)")
    elif (dt, dj) == (0, 0):
        verdict = "the two are equal on both indexes"
    elif dt > 0:
        verdict = ("the paper's ordering on communication, at a performance loss of "
                   f"{pct:.1f} %")
    elif dj < 0:
        verdict = "a trade-off: RSTMPC samples less often but costs more"
    else:
        verdict = "RSTMPC dominates (the opposite of the paper's ordering)"
    return (f"Against RSTMPC at beta = {b}, Algorithm 1 {holds} (mean inter-sampling time "
            f"{ta:.3f} vs {tr:.3f}) {cost} (mean J {ja:.1f} vs {jr:.1f}, {pct:+.1f} %): "
            f"{verdict}.")


def _find(points: Sequence[Mapping[str, Any]], method: str, **params: Any
          ) -> Mapping[str, Any] | None:
    for p in points:
        if p["method"] == method and all(p["params"].get(k) == v for k, v in params.items()):
            return p
    return None


def ordering_tables(points: Sequence[Mapping[str, Any]], *, base_horizon: int,
                    betas: Sequence[float] = (1.0, 1.25), mode: str = "zoh"
                    ) -> list[dict[str, Any]]:
    """The Example 1 table with RSTMPC at each ``beta``, and its ordering sentence.

    Parameters
    ----------
    points : sequence of mapping
        Points of :func:`pareto_sweep`.
    base_horizon : int
        The horizon of the paper's Algorithm 1 (the minimal one of Remark 3.2).
    betas : sequence of float
        RSTMPC's cost-ratio parameters, one table each.
    mode : str
        RSTMPC's input mode in the tables (``"zoh"``: the main table's baseline).

    Returns
    -------
    list of dict
        ``{"beta", "mode", "rows", "sentence"}`` per beta. The rows are Algorithm 1 as in the
        paper (N = ``base_horizon``, least-cost, maximal hold), RSTMPC and periodic MPC,
        each ``{method, mean_inter_sampling_time, mean_samplings, mean_cost, violations,
        failures}``; a configuration missing from ``points`` gives no row and no ordering.
    """
    alg = _find(points, _ALG1, N=base_horizon, input_rule="least-cost", hold_rule="max")
    per = _find(points, _PERIODIC)
    out = []
    for beta in betas:
        inf = math.isinf(beta)
        r = _find(points, _RSTMPC, input_mode=mode, beta=None if inf else float(beta),
                  rule="B" if inf else "A")
        rows = []
        for name, p in ((f"Algorithm 1 (exact, least-cost, N = {base_horizon})", alg),
                        (f"RSTMPC ({mode}, beta = {_beta_text(beta)})", r),
                        ("periodic MPC", per)):
            if p is not None:
                rows.append({"method": name, **{k: p.get(k) for k in (
                    "mean_inter_sampling_time", "mean_samplings", "mean_cost", "violations",
                    "failures")}})
        sentence = (ordering_sentence(alg, r, beta=beta) if alg is not None and r is not None
                    else f"Against RSTMPC at beta = {_beta_text(beta)}: not in the sweep.")
        out.append({"beta": None if inf else float(beta), "mode": mode, "rows": rows,
                    "sentence": sentence})
    return out


# --------------------------------------------------------------------------- the sweep

#: per-process caches of the worker (the offline data per horizon, the sequences)
_OFFLINE: dict[tuple[str, int], Offline] = {}
_SEQUENCES: dict[tuple[str, int, int, int], list[Fixed]] = {}


def _offline_for(source: str, N: int | None) -> Offline:
    """The offline data of ``source`` (its own horizon if ``N`` is None), cached."""
    key = (source, -1 if N is None else int(N))
    if key not in _OFFLINE:
        sc = load(source)
        if N is not None:
            # the horizon study's way: the same problem, the horizon given
            sc = replace(sc, horizon=int(N))
        _OFFLINE[key] = compute_offline(build_problem(sc))
    return _OFFLINE[key]


def _sequences(job: Mapping[str, Any], off: Offline) -> list[Fixed]:
    key = (str(job["source"]), int(job["runs"]), int(job["seed"]), int(job["length"]))
    if key not in _SEQUENCES:
        built = off.built
        _SEQUENCES[key] = common_disturbances(built.problem, disturbance_model(built),
                                              key[1], key[2], key[3])
    return _SEQUENCES[key]


def pareto_point(job: dict[str, Any]) -> dict[str, Any]:
    """Measure one configuration of the sweep (the campaign worker; top level, picklable).

    Parameters
    ----------
    job : dict
        A job of :meth:`ParetoGrid.jobs`.

    Returns
    -------
    dict
        ``method``, ``params``, ``label`` and the measured ``mean_inter_sampling_time``,
        ``mean_samplings``, ``mean_cost``, ``violations``, ``failures``, ``runs`` and
        ``wall_time_s``.

    Raises
    ------
    InvalidInputError
        For an unknown ``job["family"]``.

    Notes
    -----
    Every run is :func:`~selftrig.simulation.simulate` (every constraint checked at every
    step) on the common sequences drawn from ``job["seed"]`` (the first ``runs`` streams
    of ``SeedSequence(seed).spawn``, the main table's). Algorithm 1 runs to its horizon or
    the terminal set, the MPC baselines 4 N steps (the main table's rules).
    """
    t0 = time.perf_counter()
    family, params, source = job["family"], dict(job["params"]), str(job["source"])
    base_N = int(job["base_horizon"])
    if family == "algorithm1":
        N = int(params["N"])
        off = _offline_for(source, None if base_N == N else N)
        spec = parse_method(f"algorithm1-exact/{params['input_rule']}")
        extra: dict[str, Any] = {"hold_rule": params["hold_rule"]}
        if params["hold_rule"] == "cost-bounded":
            extra["beta"] = float(params["beta"])
        ctrl = make_controller(spec, off, **extra)
        method = _ALG1
        label = (f"N={N} {_RULE_ABBREV.get(params['input_rule'], params['input_rule'])} "
                 f"b={_beta_text(params['beta'])}")
    elif family == "rstmpc":
        off = _offline_for(source, None)
        rule = str(params["rule"])
        spec = parse_method(f"rstmpc/{params['input_mode']}-{rule}")
        kwargs = {} if rule == "B" else {"beta": float(params["beta"])}
        ctrl = make_controller(spec, off, **kwargs)
        method = _RSTMPC
        label = f"{params['input_mode']} b={_beta_text(params['beta'])}"
    elif family == "periodic":
        off = _offline_for(source, None)
        spec = parse_method("periodic")
        ctrl = make_controller(spec, off)
        method, label = _PERIODIC, "periodic"
    else:
        raise InvalidInputError(f"`job['family']` must be algorithm1, rstmpc or periodic; "
                                f"got {family!r}")
    base = _offline_for(source, None)
    seqs = _sequences(job, base)
    m = summarise(monte_carlo(ctrl, spec, off.built, seqs, seed=int(job["seed"])))
    return {"method": method, "params": params, "label": label,
            "mean_inter_sampling_time": m["mean_inter_sampling_time"],
            "mean_samplings": m["mean_samplings"], "mean_cost": m["mean_cost"],
            "violations": m["violations"], "failures": m["failures"], "runs": m["runs"],
            "wall_time_s": time.perf_counter() - t0}


_RULE_ABBREV = {"least-cost": "lc", "cost-to-go": "ctg", "closest-to-feedback": "cf",
                "max-margin": "mm", "solver": "sol"}


def pareto_sweep(res: ComparisonResult, runs: int, *, grid: ParetoGrid | None = None,
                 workers: int = 1, progress: bool = False) -> list[dict[str, Any]]:
    """Measure every configuration of ``grid`` on the main table's disturbance sequences.

    Parameters
    ----------
    res : ComparisonResult
        The Example 1 comparison (its scenario, seed, offline data and horizon).
    runs : int
        Runs per configuration (the first ``runs`` of the table's sequences).
    grid : ParetoGrid, optional
        The configurations (default: the issue's grid, :class:`ParetoGrid`).
    workers : int
        ``1``: in this process (the table's offline data reused). ``> 1``: local worker
        processes through :func:`selftrig.campaign.run_campaign`, one job per
        configuration, records in ``<out>/pareto_points.jsonl`` (rewritten each time).
    progress : bool
        Report progress (a bar or periodic lines, one step per configuration).

    Returns
    -------
    list of dict
        One point per configuration: ``method``, ``params``, ``label``,
        ``mean_inter_sampling_time``, ``mean_cost``, ``dominated`` (:func:`mark_dominated`
        over all points), ``mean_samplings``, ``violations``, ``failures``, ``runs``,
        ``wall_time_s``; a configuration that raised has None metrics and ``error``.

    Raises
    ------
    InvalidInputError
        If ``runs`` or ``workers`` is not an integer >= 1.

    Notes
    -----
    Cost: ``len(grid.jobs) * runs`` closed-loop runs (the default grid has 127
    configurations; about 2-6 ms per run on one core, the longer horizons slower).
    """
    for name, v in (("runs", runs), ("workers", workers)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InvalidInputError(f"`{name}` must be an integer >= 1; got {v!r}")
    grid = grid or ParetoGrid()
    built = res.offline.built
    base_N = built.problem.N
    source = str(res.scenario.source)
    # the main table's sequence length (4 N for the MPC baselines), at least the longest
    # horizon: the first steps of every stream are the table's, whatever the length
    length = max(4 * base_N, *grid.horizons, base_N)
    jobs = grid.jobs(source, runs=runs, seed=int(res.results["seed"]), length=length,
                     base_horizon=base_N)
    t0 = time.perf_counter()
    if workers == 1:
        _OFFLINE.setdefault((source, -1), res.offline)
        records: list[dict[str, Any]] = []
        for job in iterate(jobs, total=len(jobs), desc="example1: Pareto sweep",
                           unit="configuration", enabled=progress):
            try:
                records.append({"job": job, "result": pareto_point(job), "cause": None})
            except Exception as exc:  # a broken point is reported, never dropped
                records.append({"job": job, "result": None,
                                "cause": f"{type(exc).__name__}: {exc}"})
    else:
        records = _run_parallel(jobs, res.out_dir, workers=workers, progress=progress)
    points = []
    for rec in records:
        job, r = rec["job"], rec["result"]
        if r is None:
            log.error("Pareto sweep: %s failed: %s", job["job_id"], rec["cause"])
            points.append({"method": {"algorithm1": _ALG1, "rstmpc": _RSTMPC}.get(
                job["family"], _PERIODIC), "params": job["params"], "label": job["job_id"],
                "mean_inter_sampling_time": None, "mean_cost": None, "mean_samplings": None,
                "violations": None, "failures": None, "runs": runs, "error": rec["cause"]})
        else:
            points.append(r)
    for p, d in zip(points, mark_dominated([_xy(p) for p in points]), strict=True):
        p["dominated"] = d
    log.info("Pareto sweep: %s x %s in %.1f s", plural(len(points), "configuration"),
             plural(runs, "run"), time.perf_counter() - t0)
    return points


def _run_parallel(jobs: list[dict[str, Any]], out_dir: Path, *, workers: int,
                  progress: bool) -> list[dict[str, Any]]:
    from selftrig.campaign import read_records, run_campaign
    from selftrig.campaign._meta import meta_path_for

    path = out_dir / "pareto_points.jsonl"
    for p in (path, meta_path_for(path)):  # this sweep's own files: a fresh sweep each time
        p.unlink(missing_ok=True)
    run_campaign(jobs, pareto_point, path, workers=workers, progress=progress)
    by_id = {r["job_id"]: r for r in read_records(path)}
    out = []
    for job in jobs:
        r = by_id.get(job["job_id"])
        if r is None or r.get("failed"):
            out.append({"job": job, "result": None,
                        "cause": "not run" if r is None else r.get("cause")})
        else:
            out.append({"job": job, "result": r["result"], "cause": None})
    return out


# --------------------------------------------------------------------------- figures


def figure_pareto(points: Sequence[Mapping[str, Any]], out_dir: Path, *,
                  title: str = "Example 1") -> list[Path]:
    """Mean inter-sampling time against mean cost J, with the non-dominated front marked.

    Parameters
    ----------
    points : sequence of mapping
        Points of :func:`pareto_sweep` (with ``dominated``).
    out_dir : Path
        Where ``pareto.png`` and ``pareto.svg`` go.
    title : str
        The figure title's prefix.

    Returns
    -------
    list of Path
        The PNG and SVG files.

    Notes
    -----
    Panel (a) shows every point, panel (b) zooms on the cost range of the MPC baselines
    and of the front's cheap end. Algorithm 1 is coloured by horizon N and marked by input
    rule; RSTMPC's beta sweeps are lines (one per input mode); the overall front is a
    black step line through ringed points. Only front points are labelled (in (b), or in
    (a) when outside (b)'s range), and points at the same coordinates share one label.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from selftrig.experiments.paper import declutter_labels

    pts = [p for p in points if None not in _xy(p)]
    fig, (ax_all, ax_zoom) = plt.subplots(1, 2, figsize=(14.0, 6.6))
    alg = [p for p in pts if p["method"] == _ALG1]
    horizons = sorted({int(p["params"]["N"]) for p in alg})
    rules = list(dict.fromkeys(str(p["params"]["input_rule"]) for p in alg))
    cmap = plt.get_cmap("viridis")
    colours = {N: cmap(0.1 + 0.75 * i / max(1, len(horizons) - 1))
               for i, N in enumerate(horizons)}
    markers = dict(zip(rules, "os^Dv<>p", strict=False))
    front = sorted((p for p in pts if not p.get("dominated", True)),
                   key=lambda p: (p["mean_cost"], -p["mean_inter_sampling_time"]))
    mpc = [p for p in pts if p["method"] != _ALG1]
    costs = [p["mean_cost"] for p in pts]
    lo = min(costs) if costs else 0.0
    # zoom: the baselines and the front's cheap end (a display choice, not a result)
    hi = max([p["mean_cost"] for p in mpc] + [1.1 * lo]) if pts else 1.0
    pad = 0.04 * max(hi - lo, 1e-9)  # left; the right gets room for the labels
    for ax in (ax_all, ax_zoom):
        for N in horizons:
            for rule in rules:
                sel = [p for p in alg
                       if p["params"]["N"] == N and p["params"]["input_rule"] == rule]
                if sel:
                    ax.scatter([p["mean_cost"] for p in sel],
                               [p["mean_inter_sampling_time"] for p in sel], s=28,
                               color=colours[N], marker=markers[rule], alpha=0.8, zorder=3,
                               linewidths=0)
        for mode, (c, ls) in {"zoh": ("tab:red", "-"), "sequence": ("tab:orange", "--")}.items():
            sel = [p for p in mpc
                   if p["method"] == _RSTMPC and p["params"].get("input_mode") == mode]
            sel.sort(key=lambda p: math.inf if p["params"]["beta"] is None
                     else p["params"]["beta"])
            if sel:
                ax.plot([p["mean_cost"] for p in sel],
                        [p["mean_inter_sampling_time"] for p in sel], color=c, linestyle=ls,
                        marker="x", markersize=8, zorder=4, label=f"RSTMPC {mode} (beta sweep)")
        per = [p for p in mpc if p["method"] == _PERIODIC]
        if per:
            ax.scatter([p["mean_cost"] for p in per],
                       [p["mean_inter_sampling_time"] for p in per], marker="*", s=180,
                       color="tab:blue", zorder=5, label="periodic MPC")
        if front:
            xs = [p["mean_cost"] for p in front]
            ys = [p["mean_inter_sampling_time"] for p in front]
            ax.step(xs, ys, where="post", color="k", linewidth=1.0, zorder=2,
                    label="non-dominated front")
            ax.scatter(xs, ys, s=120, facecolors="none", edgecolors="k", linewidths=1.2,
                       zorder=6)
        ax.set_xlabel("mean cost J", fontsize=11)
        ax.set_ylabel("mean inter-sampling time", fontsize=11)
        ax.grid(True, alpha=0.3)
    ax_zoom.set_xlim(lo - pad, hi + 4 * pad)
    in_zoom = [p for p in pts if p["mean_cost"] <= hi + 4 * pad]
    if in_zoom:
        ys = [p["mean_inter_sampling_time"] for p in in_zoom]
        ypad = 0.05 * max(max(ys) - min(ys), 0.1)
        ax_zoom.set_ylim(min(ys) - ypad, max(ys) + ypad)
    ax_all.set_title("(a) all configurations", fontsize=11)
    ax_zoom.set_title("(b) zoom on the baselines' cost range", fontsize=11)
    ax_all.axvspan(lo - pad, hi + pad, color="0.85", alpha=0.4, zorder=0)
    proxies = [Line2D([], [], color=colours[N], marker="o", linestyle="",
                      label=f"Algorithm 1, N = {N}") for N in horizons]
    proxies += [Line2D([], [], color="0.4", marker=markers[r], linestyle="",
                       label=f"Algorithm 1, {r} ({_RULE_ABBREV.get(r, r)})") for r in rules]
    handles, _ = ax_zoom.get_legend_handles_labels()
    fig.legend(handles=proxies + handles, fontsize=9, loc="lower center", ncol=4,
               frameon=False)
    fig.suptitle(f"{title}: communication vs performance, non-dominated front ringed "
                 "(Algorithm 1: hold rule cost-bounded beta x horizon N x input rule; "
                 "labels: N, rule, b = beta)", fontsize=11)
    fig.tight_layout(rect=(0.0, 0.14, 1.0, 0.95))
    for ax, sel in ((ax_zoom, [p for p in front if p["mean_cost"] <= hi + pad]),
                    (ax_all, [p for p in front if p["mean_cost"] > hi + pad])):
        groups: dict[tuple[float, float], list[str]] = {}
        for p in sel:
            key = (p["mean_cost"], p["mean_inter_sampling_time"])
            groups.setdefault(key, []).append(str(p.get("label", "")))
        labels = [ax.annotate(_merge_labels(names), xy, textcoords="offset points",
                              xytext=(5, 4), fontsize=8, zorder=7)
                  for xy, names in groups.items()]
        declutter_labels(ax, labels)
    return save_figure(fig, out_dir, "pareto")


def _merge_labels(names: list[str]) -> str:
    """One label for points at the same coordinates: the first and how many more."""
    return names[0] if len(names) == 1 else f"{names[0]} (+{len(names) - 1})"


def figure_forever(forever: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Steady-state hold histogram per method of the run-for-ever variant.

    Parameters
    ----------
    forever : mapping
        The result of :func:`forever_study` (``methods[name]["steady_state_holds"]``: hold
        length -> count).
    out_dir : Path
        Where ``forever.png`` and ``forever.svg`` go.

    Returns
    -------
    list of Path
        The PNG and SVG files.
    """
    import matplotlib.pyplot as plt

    methods = forever["methods"]
    fig, ax = plt.subplots(figsize=(8.0, 4.6))
    names = list(methods)
    lengths = sorted({int(h) for m in methods.values() for h in m["steady_state_holds"]})
    width = 0.8 / max(1, len(names))
    for i, name in enumerate(names):
        hist = {int(h): c for h, c in methods[name]["steady_state_holds"].items()}
        total = sum(hist.values()) or 1
        ist = methods[name]["steady_state_inter_sampling_time"]
        ist_text = "-" if ist is None else f"{ist:.2f}"
        ax.bar([h + (i - (len(names) - 1) / 2) * width for h in lengths],
               [hist.get(h, 0) / total for h in lengths], width=width,
               label=f"{name} (steady-state inter-sampling {ist_text})")
    ax.set_xlabel("hold length M (steps between samplings, steady state)")
    ax.set_ylabel("fraction of steady-state samplings")
    ax.set_xticks(range(1, max(lengths, default=1) + 1))
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper center")
    ax.set_title(f"Example 1 run for ever: {plural(int(forever['runs']), 'run')} of "
                 f"{forever['steps']:,} steps, holds after entering the tail set T",
                 fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out_dir, "forever")


# --------------------------------------------------------------------------- for ever


def forever_study(*, runs: int = DEFAULT_FOREVER_RUNS, steps: int = DEFAULT_FOREVER_STEPS,
                  seed: int = 0, methods: Sequence[str] = FOREVER_METHODS,
                  source: str = "example1", variant: str = "forever",
                  progress: bool = False) -> dict[str, Any]:
    """Run every method for ``steps`` steps on common sequences; split at the entry into T.

    Parameters
    ----------
    runs : int
        Closed-loop runs per method.
    steps : int
        Steps per run (``stop="never"``: no stop at N or at the terminal set).
    seed : int
        Root seed: run i of every method sees stream i of ``SeedSequence(seed).spawn``.
    methods : sequence of str
        Method names; the first Algorithm 1 method's tail set T splits every method's runs
        (so the MPC baselines are measured the same way).
    source : str
        The problem file (path or shipped name).
    variant : str
        Its variant with a tail (``[controller] tail``) and ``stop = "never"``.
    progress : bool
        Report progress per method.

    Returns
    -------
    dict
        ``{"runs", "steps", "seed", "tail_set_facets", "methods": {name: {"violations",
        "failures", "transient_inter_sampling_time", "steady_state_inter_sampling_time",
        "steady_state_cost_per_step", "transient_cost_per_step", "mean_entry_step",
        "never_entered", "steady_state_holds", "wall_time_s"}}}``: violations count every
        constraint violation of every step (the simulator checks each), failures the runs
        that ended early; the phase figures are ratios of sums over the runs
        (:func:`~selftrig.simulation.phase_metrics`).

    Raises
    ------
    InvalidInputError
        If ``runs`` or ``steps`` is not an integer >= 1, or no method has a tail.

    Notes
    -----
    Cost: ``len(methods) * runs * steps`` simulated steps (about 0.4 ms per step for
    Algorithm 1, 1.4 ms for the MPC baselines, one QP per sampling). Only per-run phase
    metrics are kept, so memory does not grow with ``runs``.
    """
    for name, v in (("runs", runs), ("steps", steps)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InvalidInputError(f"`{name}` must be an integer >= 1; got {v!r}")
    sc = load(source, variant=variant)
    sc = replace(sc, simulation={**dict(sc.simulation), "stop": "never", "steps": int(steps),
                                 "runs": int(runs)})
    built = build_problem(sc)
    off = compute_offline(built)
    specs = [parse_method(m) for m in methods]
    ctrls = {s.name: make_controller(s, off) for s in specs}
    tails = [getattr(c, "tail", None) for c in ctrls.values()]
    tail = next((t for t in tails if t is not None), None)
    if tail is None:
        raise InvalidInputError(f"`methods` {list(methods)}: none has a tail (the variant "
                                f"{variant!r} must set `controller.tail`)")
    T = tail.T
    seqs = common_disturbances(built.problem, disturbance_model(built), runs, seed, steps)
    out: dict[str, Any] = {"runs": int(runs), "steps": int(steps), "seed": int(seed),
                           "tail_set_facets": int(np.asarray(T.A).shape[0]), "methods": {}}
    for spec in specs:
        ctrl = ctrls[spec.name]
        t0 = time.perf_counter()
        per: list[dict[str, Any]] = []
        holds: Counter[int] = Counter()
        violations = failures = 0
        it = iterate(enumerate(seqs), total=runs, desc=f"example1 for ever: {spec.name}",
                     enabled=progress)
        for i, model in it:
            rec = simulate(ctrl, built.problem, model, np.random.default_rng([seed, i]),
                           stop="never", max_steps=steps, Q=sc.Q, R=sc.R)
            ph = phase_metrics(rec, T)
            per.append(ph)
            violations += len(rec.violations)
            failures += bool(rec.failed)
            if ph["entry_step"] is not None:  # the holds decided in the steady state
                holds.update(int(h) for k, h in zip(rec.sampling_instants, rec.holds,
                                                    strict=False) if k >= ph["entry_step"])
            if rec.failed:
                log.warning("for ever: %s run %d failed: %s", spec.name, i, rec.cause)
        out["methods"][spec.name] = _pool(per, violations, failures, holds,
                                          time.perf_counter() - t0)
        m = out["methods"][spec.name]
        log.info("for ever: %s: %s of %d steps in %.1f s; steady-state inter-sampling %s, "
                 "%d violations, %d failed", spec.name, plural(runs, "run"), steps,
                 m["wall_time_s"], m["steady_state_inter_sampling_time"], violations, failures)
    return out


def _pool(per: list[dict[str, Any]], violations: int, failures: int, holds: Counter[int],
          seconds: float) -> dict[str, Any]:
    """Ratios of sums over the runs' phases (as :func:`aggregate_phases`)."""
    res: dict[str, Any] = {"violations": int(violations), "failures": int(failures)}
    for ph, key in (("transient", "transient"), ("steady", "steady_state")):
        parts = [m[ph] for m in per if m[ph] is not None]
        steps = sum(p["steps"] for p in parts)
        n = sum(p["samplings"] for p in parts)
        cost = sum(p["cost"] for p in parts)
        res[f"{key}_inter_sampling_time"] = steps / n if n else None
        res[f"{key}_cost_per_step"] = cost / steps if steps else None
        res[f"{key}_steps"] = steps
        res[f"{key}_samplings"] = n
    entries = [m["entry_step"] for m in per if m["entry_step"] is not None]
    res["mean_entry_step"] = float(np.mean(entries)) if entries else None
    res["never_entered"] = sum(1 for m in per if m["entry_step"] is None)
    res["steady_state_holds"] = {str(h): c for h, c in sorted(holds.items())}
    res["wall_time_s"] = seconds
    return res


# --------------------------------------------------------------------------- text


_ROW_COLUMNS = (("method", "method", ""), ("mean_inter_sampling_time", "inter-sampling", ".3f"),
                ("mean_samplings", "samplings/run", ".2f"), ("mean_cost", "cost J", ".2f"),
                ("violations", "violations", "d"), ("failures", "failed runs", "d"))

_FOREVER_COLUMNS = (("method", "method", ""),
                    ("transient_inter_sampling_time", "transient inter-sampling", ".3f"),
                    ("steady_state_inter_sampling_time", "steady inter-sampling", ".3f"),
                    ("steady_state_cost_per_step", "steady cost/step", ".3f"),
                    ("violations", "violations", "d"), ("failures", "failed runs", "d"))


def forever_rows(forever: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Rows of the run-for-ever table, one per method.

    Parameters
    ----------
    forever : mapping
        The result of :func:`forever_study`.

    Returns
    -------
    list of dict
        ``method`` plus the keys of :data:`_FOREVER_COLUMNS` and ``mean_entry_step``.
    """
    return [{"method": name, **{k: m.get(k) for k, _, _ in _FOREVER_COLUMNS[1:]},
             "mean_entry_step": m.get("mean_entry_step")}
            for name, m in forever["methods"].items()]


def summary_text(results: Mapping[str, Any]) -> str:
    """The Pareto and run-for-ever results as text (the tables, orderings and fronts).

    Parameters
    ----------
    results : mapping
        ``results.json`` of Example 1 with ``pareto_tables``, ``pareto_summary`` and,
        optionally, ``forever``.

    Returns
    -------
    str
        Fixed-width tables and one sentence per table, then the fronts.
    """
    from selftrig.experiments.common import format_table

    lines: list[str] = []
    runs = results.get("pareto_runs")
    for tab in results.get("pareto_tables", []):
        lines.append(f"\nExample 1 with RSTMPC ({tab['mode']}) at beta = "
                     f"{_beta_text(tab['beta'])} ({runs} runs, the table's sequences):")
        lines.append(format_table(tab["rows"], _ROW_COLUMNS))
        lines.append(tab["sentence"])
    summ = results.get("pareto_summary")
    if summ:
        n = len(results.get("pareto", []))
        lines.append(f"\nPareto sweep ({n} configurations x {runs} runs): non-dominated front "
                     f"(by cost): {'; '.join(summ['front'])}")
        for key, name in (("algorithm1_front", "Algorithm 1 front"),
                          ("rstmpc_zoh_front", "RSTMPC zoh front")):
            lines.append(f"{name}: " + "; ".join(
                f"{p['label']} ({p['mean_inter_sampling_time']:.3f}, J {p['mean_cost']:.1f})"
                for p in summ[key]))
        lines.append(summ["sentence"])
    fe = results.get("forever")
    if fe:
        lines.append(f"\nExample 1 run for ever ({plural(int(fe['runs']), 'run')} of "
                     f"{fe['steps']:,} steps, split at the entry into the tail set T):")
        lines.append(format_table(forever_rows(fe), _FOREVER_COLUMNS))
    return "\n".join(lines)

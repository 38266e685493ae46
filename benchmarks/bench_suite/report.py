"""Target rows, the Markdown report (the body of BENCHMARKS.md) and the summary table.

They read the JSON document of a result (what ``bench.json`` holds), so a saved
``bench.json`` renders the same as a fresh run.
"""

from __future__ import annotations

import math
from typing import Any

from ._util import _MAX_SCALING_STATES, _load_average
from .records import TargetRow, revive, to_json
from .scaling import _TARGET_CONFIG

#: Targets of issue #8: key -> (description, threshold, unit). "<=" unless noted.
TARGETS: dict[str, tuple[str, float, str]] = {
    "exact_median_ex1": ("exact, Example 1: median solve time per sampling instant", 50.0, "us"),
    "exact_vs_milp_ex1": ("exact, Example 1: speed-up over exact-milp (median, same run)",
                          100.0, "x (>=)"),
    "ex3_offline": ("Example 3: target tube + precomputation (full horizon)", 2.0, "s"),
    "campaign_500": ("Example 1: 500 Monte-Carlo runs x all methods, 2 workers", 60.0, "s"),
    "scaling_offline": ("scaling n_x=6, n_u=2, N=50: offline", 60.0, "s"),
    "scaling_online": ("scaling n_x=6, n_u=2, N=50: online median per sample", 1000.0, "us"),
    # issue #11 (inner tubes). "x (within)": |measured - 1| <= 1 - threshold.
    "inner_volume_median": ("inner: vol(Y_0)/vol(X*_0), median over random systems", 0.8,
                            "x (>=)"),
    "inner_hold_ex1": ("inner: mean inter-sampling time / exact, Example 1", 0.9,
                       "x (within)"),
    "inner_hold_ex2": ("inner: mean inter-sampling time / exact, Example 2", 0.9,
                       "x (within)"),
    "inner_offline_6": ("inner: n_x=6, n_u=2, N=50 offline (tube + controller)", 60.0, "s"),
    "inner_offline_10": ("inner: n_x=10, n_u=3, N=50 offline (tube + controller)", 300.0, "s"),
    "inner_online_10": ("inner: n_x=10, n_u=3, N=50 online exact median per decision", 1000.0,
                        "us"),
}


def _doc(res: Any) -> dict[str, Any]:
    """The JSON document of a result (a SuiteResult or its bench.json), floats revived."""
    doc: dict[str, Any] = revive(to_json(res))
    return doc


def _target_rows(res: Any, quick: bool) -> list[TargetRow]:
    """The target rows of a result (a SuiteResult or the document of a bench.json)."""
    res = _doc(res)
    rows: list[TargetRow] = []

    def add(key: str, value: float | None, note: str = "", higher_is_better: bool = False,
            ) -> None:
        desc, thr, unit = TARGETS[key]
        if value is None:
            status = "not measured"
        elif "(within)" in unit:
            status = "met" if abs(value - 1.0) <= 1.0 - thr + 1e-12 else "missed"
        elif higher_is_better:
            status = "met" if value >= thr else "missed"
        else:
            status = "met" if value <= thr else "missed"
        rows.append(TargetRow(key=key, target=desc, measured=value, threshold=thr, unit=unit,
                              status=status, note=note))

    ex1 = res["online"].get("example1", {})
    m = ex1.get("methods", {})
    add("exact_median_ex1", m.get("exact", {}).get("solve", {}).get("median_us"),
        "Decision.solve_time, per-state median of repeats")
    ratio = ex1.get("ratios_vs_exact", {}).get("exact-milp")
    add("exact_vs_milp_ex1", ratio, "median exact-milp / median exact", higher_is_better=True)
    ex3 = res["offline"].get("example3", {})
    add("ex3_offline", ex3.get("tube_plus_precompute_s"), ex3.get("skipped", ""))
    camp = [r for r in res.get("campaign", {}).get("runs", []) if r["workers"] == 2]
    if camp:
        c = camp[0]
        if c["runs_per_method"] == 500:
            add("campaign_500", c["seconds"], f"{c['jobs']} jobs")
        else:  # a few runs are dominated by the workers' start-up: no extrapolation
            add("campaign_500", None, f"quick mode: {c['runs_per_method']} runs in "
                f"{c['seconds']:.1f} s (start-up dominated)")
    else:
        add("campaign_500", None)
    srow = next((r for r in res["scaling"]["rows"]
                 if (r["nx"], r["nu"], r["N"]) == _TARGET_CONFIG), None)
    note = "not in the quick grid" if srow is None else srow["status"]
    add("scaling_offline", None if srow is None else srow.get("offline_s"), note)
    online = None if srow is None else (srow.get("online") or {}).get("median_us")
    add("scaling_online", online, note)
    inner = res.get("inner") or {}
    if "skipped" in inner:
        inner = {}
    add("inner_volume_median", inner.get("median_volume_ratio_random"),
        f"{inner.get('random_ok', 0)} of {inner.get('random_systems', 0)} random systems "
        "finished" if inner else "not run", higher_is_better=True)
    for key, ex in (("inner_hold_ex1", "example1"), ("inner_hold_ex2", "example2")):
        r: dict[str, Any] = next((r for r in inner.get("rows", []) if r.get("name") == ex), {})
        note = r.get("status", "not run")
        if r.get("closed_loop"):
            cl = r["closed_loop"]
            note = (f"{cl['inner']['mean_inter_sampling']:.2f} vs "
                    f"{cl['exact']['mean_inter_sampling']:.2f} steps, {cl['exact']['runs']} runs")
        others = [f"{v['name']}: {v['inter_sampling_ratio']:.3f}" for v in inner.get("rows", [])
                  if v.get("name", "").startswith(ex + " (") and v.get("inter_sampling_ratio")]
        if others:
            note += "; " + ", ".join(others)
        if r.get("x0_used"):
            note += "; from a point of Y_0 (x0 is not in Y_0)"
        add(key, r.get("inter_sampling_ratio"), note)
    sc_rows: list[dict[str, Any]] = (res.get("inner_scaling") or {}).get("rows", [])

    def scaling_row(cfg: tuple[str, int, int, int]) -> dict[str, Any]:
        return next((r for r in sc_rows if (r["kind"], r["nx"], r["nu"], r["N"]) == cfg), {})

    for key, cfg in (("inner_offline_6", ("random", 6, 2, 50)),
                     ("inner_offline_10", ("random", 10, 3, 50))):
        r6 = scaling_row(cfg)
        add(key, r6.get("offline_s"), f"{cfg[0]} system: {r6.get('status', 'not run')}")
    r10 = scaling_row(("random", 10, 3, 50))
    add("inner_online_10", (r10.get("online") or {}).get("median_us"),
        f"random system: {r10.get('status', 'not run')}")
    return rows


def _f(v: Any, fmt: str = ".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isnan(v):
        return "-"
    return format(v, fmt)


def _mib(b: Any) -> str:
    return "-" if b is None else f"{b / 2**20:.2f}"


def render_markdown(res: Any) -> str:
    """The Markdown report of a suite result (the body of BENCHMARKS.md).

    Parameters
    ----------
    res : SuiteResult or Mapping
        A result, or the document of a saved ``bench.json``.

    Returns
    -------
    str
        The Markdown text.
    """
    res = _doc(res)
    mi = res["machine"]
    v = mi["versions"]
    lines = [f"Mode: {'quick' if res['quick'] else 'full'}; suite wall time "
             f"{res['seconds']:.0f} s; {res['date']}.", "",
             f"Machine: {mi['cpu']}, {mi['cores']} cores ({mi['affinity']} usable), "
             f"{mi['platform']}; Python {mi['python']}, numpy {v['numpy']}, scipy {v['scipy']}, "
             f"highspy {v['highspy']} (HiGHS {mi['highs']}), daqp {v['daqp']}, "
             f"selftrig {v['selftrig']}.", "",
             "Load average (1/5/15 min, `os.getloadavg`) at the start and after each section: "
             + "; ".join(f"{k} {_load_str(x)}" for k, x in res.get("load", {}).items()) + ".",
             "", "## Targets", "",
             "| target | measured | target value | status | note |", "|---|---|---|---|---|"]
    for t in res["targets"]:
        unit = t["unit"].replace(" (>=)", "").replace(" (within)", "")
        cmp = ">=" if "(>=)" in t["unit"] else "<="
        if "(within)" in t["unit"]:
            lines.append(f"| {t['target']} | {_f(t['measured'])} {unit} | 1 ± "
                         f"{1 - t['threshold']:g} {unit} | **{t['status']}** | {t['note']} |")
            continue
        lines.append(f"| {t['target']} | {_f(t['measured'])} {unit} | {cmp} {t['threshold']:g}"
                     f" {unit} | **{t['status']}** | {t['note']} |")
    lines += ["", "## Online: time per sampling instant (same states for every solver)", "",
              "Per state: median of the repeats of `Decision.solve_time`; then median / p95 / "
              "max over the states. `wall` is the median of the whole `decide` call. Ratio = "
              "median / median of `exact` in the same run.", "",
              "| example | solver | states | repeats | median [us] | p95 [us] | max [us] | "
              "wall median [us] | ratio vs exact | constructor [s] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for ex, r in res["online"].items():
        for m, d in r["methods"].items():
            if "skipped" in d:
                lines.append(f"| {ex} | {m} | - | - | - | - | - | - | skipped: "
                             f"{d['skipped'][:70]} | - |")
                continue
            s, w = d["solve"], d["wall"]
            ratio = r["ratios_vs_exact"].get(m)
            inf = f" ({d['infeasible_states']} infeasible, excluded)" \
                if d["infeasible_states"] else ""
            lines.append(f"| {ex} | {m} | {s['n']}{inf} | {d['repeats']} | "
                         f"{_f(s['median_us'], '.1f')} | {_f(s['p95_us'], '.1f')} | "
                         f"{_f(s['max_us'], '.1f')} | {_f(w['median_us'], '.1f')} | "
                         f"{'1' if m == 'exact' else _f(ratio, '.1f')} | "
                         f"{_f(d.get('constructor_s'), '.3f')} |")
    lines += ["", "exact solver by input rule (median us): " + "; ".join(
        f"{ex}: " + ", ".join(f"{k} {_f(x, '.1f')}" for k, x in
                              r["exact_by_input_rule_median_us"].items())
        for ex, r in res["online"].items())]
    prof = res["online"].get("example1", {}).get("exact_profile")
    if prof:
        lines += ["", "### Profile of `exact` on Example 1 (cProfile, share of own time)", "",
                  f"{prof['function_calls_per_decide']:.0f} Python-level function calls per "
                  f"decision; one `b - G x` matvec alone costs "
                  f"{res['online']['example1']['numpy_matvec_floor_us']:.1f} us.", "",
                  "| function | calls / decision | share of time |", "|---|---|---|"]
        for row in prof["top"][:8]:
            lines.append(f"| `{row['function']}` | {row['calls_per_decide']:.1f} | "
                         f"{100 * row['tottime_share']:.0f} % |")
    for ex, r in res["online"].items():
        p = r.get("exact_profile")
        if ex != "example1" and p:
            top = "; ".join(f"`{q['function']}` {100 * q['tottime_share']:.0f} % "
                            f"({q['calls_per_decide']:.1f}/decision)" for q in p["top"][:4])
            lines += ["", f"Profile of `exact` on {ex}: {top}."]
    off = res["offline"]
    lines += ["", "## Offline", "",
              "Seconds: best of the repeats, untraced. Peak: tracemalloc peak of a separate "
              "run (Python + NumPy; HiGHS's own memory is not traced).", "",
              "| example | N | tube [s] | facets X*_0 / max | tables [s] | controller exact / "
              "paper-milp / exact-milp [s] | tube + precompute [s] | peak tube [MiB] | "
              "peak controller [MiB] | precomputed arrays [MiB] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for ex in ("example1", "example2", "example3"):
        r = off.get(ex, {})
        if ex == "example3" and "cases" in r:
            for cname, c in r["cases"].items():
                pre = c["precomputed"]
                lines.append(
                    f"| example3 ({cname}) | {c['horizon']} | {c['compile_s']:.3f} (task "
                    f"compilation: {c['plans_tested']} plans, {c['steps_computed']} steps) | "
                    f"{c['facets'][0]} / {max(c['facets'])} | - | {c['controller_exact_s']:.4f}"
                    f" / - / - | {c['tube_plus_precompute_s']:.3f} | "
                    f"{_mib(c['peak_compile_bytes'])} | - | "
                    f"{_mib(pre['tube_bytes'] + pre['tables_bytes'])} |")
            continue
        if "skipped" in r or not r:
            lines.append(f"| {ex} | skipped: {r.get('skipped', 'not run')} |||||||||")
            continue
        pre = r["precomputed"]
        lines.append(
            f"| {ex} | {r['horizon']} | {r['tube_s']:.3f} | {r['facets'][0]} / "
            f"{max(r['facets'])} | {r['tables_s']:.4f} | {r['controller_exact_s']:.4f} / "
            f"{r['controller_paper_milp_s']:.3f} / {r['controller_exact_milp_s']:.3f} | "
            f"{r['tube_plus_precompute_s']:.3f} | {_mib(r['peak_tube_bytes'])} | "
            f"{_mib(r['peak_controller_exact_bytes'])} | "
            f"{_mib(pre['tube_bytes'] + pre['tables_bytes'])} |")
    inv = off.get("invariant_example1", {})
    if inv:
        mr, xr = inv["mrpi"], inv["maximal_rpi"]
        lines += ["", f"Example 1 invariant sets of A + B K: epsilon-mRPI (eps = 1e-3, s = "
                  f"{mr['s']}, {mr['facets']} facets) {mr['seconds']:.3f} s, peak "
                  f"{_mib(mr['peak_bytes'])} MiB; maximal RPI ({xr['iterations']} iterations, "
                  f"{xr['facets']} facets) {xr['seconds']:.3f} s, peak "
                  f"{_mib(xr['peak_bytes'])} MiB. Example build (terminal set + minimal-"
                  f"horizon search): {off['example1']['build_s']:.3f} s."]
    sc = res["scaling"]
    lines += ["", "## Scaling: random stabilisable systems", "",
              f"Seed {sc['seed']}; spectral radius 1.05, X = [-10, 10]^nx, U = [-1, 1]^nu, "
              f"W = [-0.02, 0.02]^nx, terminal [-1, 1]^nx. Budget per configuration "
              f"{sc['per_config_budget_s']:.0f} s ({sc['target_config_budget_s']:.0f} s for "
              f"n_x=6, n_u=2, N=50). Offline = tube + controller tables (exact). Online = "
              f"exact solver on (at most {_MAX_SCALING_STATES} of) the sampling states of 2 "
              "closed-loop runs, 3 repeats.", "",
              "| n_x | n_u | N | status | offline [s] | tube [s] | facets mean / max | "
              "online median [us] | online p95 [us] | precomputed [MiB] | offline peak [MiB] |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sc["rows"]:
        on = r.get("online") or {}
        pre = None if r.get("tables_bytes") is None else r["tables_bytes"] + r["tube_bytes"]
        lines.append(
            f"| {r['nx']} | {r['nu']} | {r['N']} | {r['status']} | {_f(r.get('offline_s'))} | "
            f"{_f(r.get('tube_s'))} | {_f(r.get('facets_mean'), '.1f')} / "
            f"{_f(r.get('facets_max'))} | {_f(on.get('median_us'), '.0f')} | "
            f"{_f(on.get('p95_us'), '.0f')} | {_mib(pre)} | {_mib(r.get('offline_peak_bytes'))} |")
    for r in sc["rows"]:
        if "tube_partial_facets" in r:
            f, s = r["tube_partial_facets"], r["tube_partial_seconds"]
            lines += ["", f"Profile of n_x={r['nx']}, n_u={r['nu']}, N={r['N']} ({r['status']}):"
                      f" {r['tube_steps_done']} of {r['N']} backward steps done; facets of "
                      f"X*_N, X*_N-1, ...: {', '.join(map(str, f))}; seconds per step: "
                      f"{', '.join(f'{x:.2f}' for x in s)}. The unfinished step eliminates "
                      "the inputs (Fourier-Motzkin up to lifted dimension 5, adjacency-pruned "
                      "FM above) and removes redundant rows (one LP per row); the exact sets "
                      "themselves grow by an order of magnitude in facets per step."]
        if r.get("online_profile"):
            top = "; ".join(f"`{p['function']}` {100 * p['tottime_share']:.0f} % "
                            f"({p['calls_per_decide']:.1f}/decision)"
                            for p in r["online_profile"][:4])
            lines += ["", f"Online profile of n_x={r['nx']}, n_u={r['nu']}, N={r['N']} "
                      f"(median {r['online']['median_us']:.0f} us): {top}."]
    for key, label in (("fit_offline_s", "offline seconds"), ("fit_facets_mean", "mean facets"),
                       ("fit_tables_bytes", "precomputed bytes")):
        fit = sc[key]
        pl = ", ".join(f"(n_x={f['nx']}, n_u={f['nu']}): N^{f['exponent_N']:.2f}"
                       for f in fit["power_law_in_N"])
        ex = ", ".join(f"(n_u={f['nu']}, N={f['N']}): x{f['factor_per_state']:.2f}"
                       for f in fit["exponential_in_nx"])
        lines += ["", f"Growth of {label}: in N (least squares, log-log) {pl or '-'}; per "
                  f"added state (log-linear) {ex or '-'}."]
    camp = res.get("campaign", {})
    if camp:
        lines += ["", "## Campaign throughput (Example 1, methods: "
                  + ", ".join(camp["methods"]) + ")", "",
                  "Cold start: each worker process rebuilds the offline data.", "",
                  "| workers | runs per method | jobs | seconds | runs/s (all methods) | "
                  "jobs/s | violations | failures |", "|---|---|---|---|---|---|---|---|"]
        for r in camp["runs"]:
            lines.append(f"| {r['workers']} | {r['runs_per_method']} | {r['jobs']} | "
                         f"{r['seconds']:.1f} | {r['runs_per_s']:.2f} | {r['jobs_per_s']:.1f} "
                         f"| {r['violations']} | {r['failures']} |")
    lines += _render_issue11(res)
    if res.get("notes"):
        lines += ["", "## Notes", ""] + [f"- {n}" for n in res["notes"]]
    return "\n".join(lines) + "\n"


def _load_str(load: Any) -> str:
    return "-" if not load else " / ".join(f"{x:.2f}" for x in load)


def summary_table(res: Any) -> str:
    """The target rows as a fixed-width text table (what ``bench`` shows at the end).

    Parameters
    ----------
    res : SuiteResult or Mapping
        A result, or the document of a saved ``bench.json``.

    Returns
    -------
    str
        One line per target and a last line with the load average and the suite's time.
    """
    res = _doc(res)
    lines = [f"{'target':72} {'measured':>12} {'target':>12}  status"]
    for t in res["targets"]:
        unit = t["unit"].split(" (")[0]
        kind = t["unit"].split(" ")[-1]
        goal = (f"1 ± {1 - t['threshold']:g}" if kind == "(within)" else
                f"{'>=' if kind == '(>=)' else '<='} {t['threshold']:g}")
        lines.append(f"{t['target'][:72]:72} {_f(t['measured']):>9} {unit:2} "
                     f"{goal:>9} {unit:2}  {t['status']}")
    loads = [v for v in res.get("load", {}).values() if v]
    lines.append(f"load average (1/5/15 min) at the end: "
                 f"{_load_str(loads[-1] if loads else _load_average())}; suite "
                 f"{res['seconds']:.0f} s")
    return "\n".join(lines)


def _render_issue11(res: dict[str, Any]) -> list[str]:
    """Markdown of the inner-tube, long-horizon, export and peer sections."""
    lines: list[str] = []
    load = res.get("load", {})
    for key in ("inner", "inner_scaling", "long_horizon"):
        if "skipped" in (res.get(key) or {}):
            lines += ["", f"## {key}: skipped", "", res[key]["skipped"]]
    inner = res.get("inner")
    if inner and "skipped" not in inner:
        lines += ["", "## Inner tubes (#11): conservatism where the exact tube finishes", "",
                  f"Load average (1/5/15 min) after this section: "
                  f"{_load_str(load.get('inner'))}. `compute_tube(problem, method=\"inner\")` "
                  f"(default complexity: 8 n_x rows for n_x <= 2, 4 n_x above) against "
                  f"`compute_tube(problem)`. Coverage: "
                  f"ray length to the boundary of Y_0 over that of X*_0, from the Chebyshev "
                  f"centre of Y_0, {inner['rays']} seeded directions. Closed loop: Algorithm 1 "
                  f"(solver `exact`) on each tube, the same seeded disturbance sequences "
                  f"({inner['seeds']} runs per example, fewer per random system), random "
                  f"systems started 90 % of the way from the centre of Y_0 to its boundary. "
                  f"Hold = mean inter-sampling time (steps / samplings).", "",
                  "| problem | n_x | n_u | N | status | vol Y_0/X*_0 | min_k vol ratio | "
                  "coverage median / min | rows X*_0 / Y_0 | exact [s] | inner [s] | "
                  "hold exact / inner | samplings per run exact / inner | J exact / inner | "
                  "minimal N exact / inner | outer check: Y_0 / O_0, X*_0 / O_0 |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in inner["rows"]:
            cl = r.get("closed_loop") or {}
            e, i = cl.get("exact", {}), cl.get("inner", {})
            mh = r.get("minimal_horizon") or {}
            fails = sum(int(x.get("failed", 0)) for x in (e, i))
            st = r.get("status", "-")
            if fails:
                st += f" ({fails} failed runs)"
            if r.get("x0_in_inner") is False:
                st += " (x0 not in Y_0: closed loop from the point of [c, x0] 95 % of the way " \
                      "to the boundary of Y_0)"
            lines.append(
                f"| {r['name']} | {r['nx']} | {r['nu']} | {r['N']} | {st[:120]} | "
                f"{_f(r.get('volume_ratio_0'))} | {_f(r.get('volume_ratio_min'))} | "
                f"{_f(r.get('coverage_median'))} / {_f(r.get('coverage_min'))} | "
                f"{_f(r.get('rows_exact_0'))} / {_f(r.get('rows_inner_0'))} | "
                f"{_f(r.get('exact_s'))} | {_f(r.get('inner_s'))} | "
                f"{_f(e.get('mean_inter_sampling'))} / {_f(i.get('mean_inter_sampling'))} | "
                f"{_f(e.get('samplings_per_run'))} / {_f(i.get('samplings_per_run'))} | "
                f"{_f(e.get('cost_mean'), '.4g')} / {_f(i.get('cost_mean'), '.4g')} | "
                f"{_f(mh.get('exact'))} / {_f(mh.get('inner'))} | "
                f"{_f(r.get('sandwich_inner_median'))}, {_f(r.get('exact_over_outer_median'))} |")
        lines += ["", f"Median vol(Y_0)/vol(X*_0) over the random systems that finished "
                  f"({inner['random_ok']} of {inner['random_systems']}): "
                  f"{_f(inner.get('median_volume_ratio_random'))} (by kind: "
                  + ", ".join(f"{k} {_f(v)}" for k, v in
                              inner.get("median_volume_ratio_by_kind", {}).items())
                  + f"). Outer check: median over {inner.get('outer_rays')} rays of the ray "
                  "length ratio to the lifted outer bound O_0 of the scaling sandwich, for Y_0 "
                  "and for X*_0: how loose O_0 is where the exact set is known."]
    sc = res.get("inner_scaling")
    if sc and "skipped" not in sc:
        lines += ["", "## Inner tubes (#11): scaling where the exact tube does not finish", "",
                  f"Load average after this section: {_load_str(load.get('inner_scaling'))}. "
                  "`random`: `random_problem` (the exact scaling systems, seed 20240611); "
                  "`invbox`: a random system with a known robust control invariant box (its "
                  "exact tube is non-empty at every k). Offline = inner tube + "
                  "`SelfTriggeredController(tube)`. Memory: tube arrays + step tables, each "
                  "shared object counted once. Online: `exact` solver, per-state median of 3 "
                  f"repeats over (at most {_MAX_SCALING_STATES}) sampling states of 2 "
                  "closed-loop runs. Sandwich: Y_0 ⊆ X*_0 ⊆ O_0 with O_0 the lifted outer bound "
                  "(nominal trajectory at the centre of W, X_{j+1} ⊖ W_j; one LP per ray); "
                  "ray(Y_0)/ray(O_0) is a lower bound on the radial coverage of X*_0 by Y_0.",
                  "", "| system | n_x | n_u | N | status | offline [s] | inner tube [s] | "
                  "controller [s] | s per step median / max | rows per set mean / max | "
                  "precomputed [MiB] (distinct tables / instants) | online median / p95 [us] "
                  "| hold | sandwich coverage median / p10 / min (rays) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in sc["rows"]:
            on = r.get("online") or {}
            sw = r.get("sandwich") or {}
            mem = None if r.get("tables_bytes") is None else r["tables_bytes"] + r["tube_bytes"]
            lines.append(
                f"| {r['kind']} | {r['nx']} | {r['nu']} | {r['N']} | {r['status'][:100]} | "
                f"{_f(r.get('offline_s'))} | {_f(r.get('tube_s'))} | "
                f"{_f(r.get('controller_s'))} | {_f(r.get('step_s_median'))} / "
                f"{_f(r.get('step_s_max'))} | {_f(r.get('rows_mean'), '.1f')} / "
                f"{_f(r.get('rows_max'))} | {_mib(mem)} ({_f(r.get('distinct_tables'))} / "
                f"{_f(r.get('instants'))}) | {_f(on.get('median_us'), '.0f')} / "
                f"{_f(on.get('p95_us'), '.0f')} | {_f(r.get('mean_inter_sampling'))} | "
                f"{_f(sw.get('coverage_median'))} / {_f(sw.get('coverage_p10'))} / "
                f"{_f(sw.get('coverage_min'))} ({_f(sw.get('rays'))}) |")
    lh = res.get("long_horizon")
    if lh and "skipped" not in lh:
        lines += ["", "## Long horizon (#11)", "",
                  f"Example 1 (time-invariant) at N = {lh['N']:,}; load average after this "
                  f"section: {_load_str(load.get('long_horizon'))}.", "",
                  "| N | compute_tube [s] | distinct set objects / sets | controller set-up "
                  "max_hold = 20 [s] | distinct tables / instants | table rows | tables "
                  "[MiB] | decide [us] |", "|---|---|---|---|---|---|---|---|",
                  f"| {lh['N']:,} | {lh['tube_s']:.3g} | {lh['distinct_sets']} / {lh['sets']:,} "
                  f"| {lh['controller_s']:.3g} | {lh['distinct_tables']} / {lh['instants']:,} | "
                  f"{lh['table_rows']} | {_mib(lh['tables_bytes'])} | "
                  f"{1e6 * lh['decide_s']:.0f} |"]
    ex = res.get("export")
    if ex:
        lines += ["", "## C export (#13)", ""]
        if "skipped" in ex:
            lines.append(f"Skipped: {ex['skipped']}")
        else:
            st = ex["settings"]
            lines += [f"`benchmarks/bench_export.py` (C built with {ex['cflags']}); load average "
                      f"after this section: {_load_str(load.get('export'))}. C: median over "
                      f"{st['n_states']} states in X*_0 of a timing loop of {st['reps']} calls "
                      f"inside C; Python: `controller.decide` (solver `exact`), best of 3 x 20 "
                      f"calls on {st['py_states']} of the same states, same run. Batch: "
                      "`hold_batch` over the grid points inside X*_0. Sizes: `size` of the "
                      "object files (tables are .rodata).", "",
                      "| example | n_x | n_u | N | rows (k=0) | C decide median / p90 [us] | "
                      "Python exact [us] | speed-up | batch M(x) [M states/s] | code [B] | "
                      "data [B] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
            for r in ex["rows"]:
                if "error" in r:
                    lines.append(f"| {r['example']} | error: {r['error'][:120]} ||||||||||")
                    continue
                lines.append(
                    f"| {r['example']} | {r['nx']} | {r['nu']} | {r['N']} | {r['rows_k0']} | "
                    f"{1e6 * r['c_decide_median_s']:.3f} / {1e6 * r['c_decide_p90_s']:.3f} | "
                    f"{1e6 * r['python_decide_median_s']:.1f} | {r['speedup']:.0f} x | "
                    f"{r['hold_batch_states_per_s'] / 1e6:.2f} ({r['grid_states']:,} states) "
                    f"| {r['code_bytes']:,} | {r['data_bytes']:,} |")
    pe = res.get("peers")
    if pe:
        lines += ["", "## Peer geometry libraries (#16)", ""]
        if "skipped" in pe:
            lines.append(f"Skipped: {pe['skipped']}")
        else:
            lines += [f"`benchmarks/bench_peers.py`, dims {pe['dims']}, {pe['repeats']} "
                      f"repeats; peers: " + ", ".join(f"{k} {v}" for k, v in pe["peers"].items())
                      + f"; load average after this section: {_load_str(load.get('peers'))}.",
                      "", "```", pe["table"].rstrip(), "```"]
    return lines


"""The HTML report of ``selftrig run FILE --out DIR`` for a problem of any dimension.

``DIR/report.html`` holds: the metrics per method; the state and input time series of one
realisation per method with their bounds and the sampling instants; a histogram of the
holds; the tube's facets and seconds per step (and the construction of each step); the
projections of X*_k with trajectories onto a chosen coordinate pair; the state-space map
of the hold on a 2-D slice of X*_0 (the plane, the other states fixed at x0).
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig.experiments.comparison import ComparisonResult
from selftrig.experiments.progress import plural
from selftrig.report import Figure, Section, Table, build_report
from selftrig.sets import Polytope

__all__ = ["offline_log", "write_problem_report"]

log = logging.getLogger("selftrig")

#: grid of the state-space map in the report (one decision per point inside X*_0)
MAP_GRID = 31
#: trajectories drawn per method in the projections
PROJECTED_RUNS = 30
_FONT = {"title": 11, "label": 10, "tick": 9, "legend": 9}


def _style(ax: Any, title: str) -> None:
    ax.set_title(title, fontsize=_FONT["title"])
    ax.tick_params(labelsize=_FONT["tick"])
    ax.xaxis.label.set_size(_FONT["label"])
    ax.yaxis.label.set_size(_FONT["label"])


def _bounds(sets: tuple[Polytope, ...], dim: int
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-set lower and upper bounds along each coordinate (support of ±e_i), (len, dim)."""
    E = np.eye(dim)
    lo = np.array([-P.support(-E) for P in sets])
    hi = np.array([P.support(E) for P in sets])
    return lo, hi


def figure_time_series(res: ComparisonResult) -> Any:
    """States and inputs of the first run of every method, bounds dotted, samples marked."""
    import matplotlib.pyplot as plt

    pb = res.offline.built.problem
    nx, nu = pb.nx, pb.nu
    xlo, xhi = _bounds(pb.X, nx)
    ulo, uhi = _bounds(pb.U, nu)
    rows = nx + nu
    fig, axes = plt.subplots(rows, 1, figsize=(8, 1.7 * rows + 0.8), sharex=True,
                             squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    kx = np.arange(pb.N + 1)
    ku = np.arange(pb.N + 1)
    for i in range(nx):
        ax = axes[i, 0]
        ax.step(kx, xlo[:, i], where="post", color="k", linestyle=":", linewidth=1.0)
        ax.step(kx, xhi[:, i], where="post", color="k", linestyle=":", linewidth=1.0)
        ax.set_ylabel(f"x{i + 1}")
    for i in range(nu):
        ax = axes[nx + i, 0]
        lo = np.append(ulo[:, i], ulo[-1, i])
        hi = np.append(uhi[:, i], uhi[-1, i])
        ax.step(ku, lo, where="post", color="k", linestyle=":", linewidth=1.0)
        ax.step(ku, hi, where="post", color="k", linestyle=":", linewidth=1.0)
        ax.set_ylabel(f"u{i + 1}")
    for m, (name, recs) in enumerate(res.records.items()):
        if not recs:
            continue
        r = recs[0]
        c = colors[m % len(colors)]
        S = np.asarray(r.states)
        k = np.arange(S.shape[0])
        samples = [t for t in r.sampling_instants if t < S.shape[0]]
        for i in range(nx):
            axes[i, 0].plot(k, S[:, i], color=c, linewidth=1.2, label=name if i == 0 else None)
            axes[i, 0].plot(samples, S[samples, i], "o", color=c, markersize=3.5)
        Uin = np.asarray(r.inputs).reshape(-1, nu)
        if Uin.shape[0]:
            ku_r = np.arange(Uin.shape[0] + 1)
            su = [t for t in r.sampling_instants if t < Uin.shape[0]]
            for i in range(nu):
                axes[nx + i, 0].step(ku_r, np.append(Uin[:, i], Uin[-1, i]), where="post",
                                     color=c, linewidth=1.2)
                axes[nx + i, 0].plot(su, Uin[su, i], "o", color=c, markersize=3.5)
    for ax in axes[:, 0]:
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=_FONT["tick"])
        ax.yaxis.label.set_size(_FONT["label"])
    axes[-1, 0].set_xlabel("k", fontsize=_FONT["label"])
    axes[0, 0].legend(fontsize=_FONT["legend"], loc="upper right")
    axes[0, 0].set_title("One realisation per method (same disturbance sequence): states and "
                         "inputs; dots are sampling instants, dotted lines the bounds of X_k "
                         "and U_k", fontsize=_FONT["title"])
    fig.tight_layout()
    return fig


def hold_lengths(res: ComparisonResult) -> dict[str, list[int]]:
    """The holds M_i of every run per method, cut at the run's end (what was applied)."""
    out: dict[str, list[int]] = {}
    for name, recs in res.records.items():
        holds: list[int] = []
        for r in recs:
            ends = [*r.sampling_instants[1:], r.steps]
            holds += [b - a for a, b in zip(r.sampling_instants, ends, strict=True) if b > a]
        out[name] = holds
    return out


def figure_holds(res: ComparisonResult) -> Any:
    """Histogram of the applied holds per method (bars side by side per hold length)."""
    import matplotlib.pyplot as plt

    holds = hold_lengths(res)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    top = max((max(h) for h in holds.values() if h), default=1)
    bins = np.arange(1, top + 1)
    width = 0.8 / max(1, len(holds))
    for m, (name, h) in enumerate(holds.items()):
        counts = np.array([h.count(int(b)) for b in bins])
        ax.bar(bins - 0.4 + width * (m + 0.5), counts, width=width, label=name)
    ax.set_xlabel("hold M_i (steps between samplings)")
    ax.set_ylabel("count over all runs")
    ax.set_xticks(bins)
    ax.legend(fontsize=_FONT["legend"])
    _style(ax, "Holds applied by each method")
    fig.tight_layout()
    return fig


def figure_tube(res: ComparisonResult) -> Any:
    """Facets and seconds of each X*_k; bar colour = the construction that built it."""
    import matplotlib.pyplot as plt

    stats = res.offline.tube.stats
    k = np.array([s.k for s in stats])
    facets = np.array([s.facets for s in stats])
    secs = np.array([s.seconds for s in stats])
    methods = [str(getattr(s, "method", None) or "exact") for s in stats]
    palette = {"exact": "tab:blue", "inner": "tab:orange"}
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for meth in sorted(set(methods)):
        sel = np.array([m == meth for m in methods])
        ax.bar(k[sel], facets[sel], color=palette.get(meth, "tab:gray"), label=f"{meth} step")
    ax.set_xlabel("k")
    ax.set_ylabel("facets of X*_k")
    ax.set_xticks(k)
    ax2 = ax.twinx()
    ax2.plot(k, secs, "k.-", label="seconds")
    ax2.set_ylabel("seconds per step", fontsize=_FONT["label"])
    ax2.tick_params(labelsize=_FONT["tick"])
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=_FONT["legend"], loc="upper right")
    _style(ax, f"Target tube: {res.offline.seconds:.2f} s in total")
    fig.tight_layout()
    return fig


#: directions of the support LPs that outline a projection (an outer polygon)
PROJECTION_DIRECTIONS = 72


def projection(P: Polytope, plane: tuple[int, int]) -> Polytope:
    """Outer polygon of the projection of a bounded polytope onto two coordinates.

    The polygon ``{y : d_i' y <= h_P(E d_i)}`` over 72 evenly spaced directions, one LP per
    direction on the H-representation (never the cached vertices: a vertex enumeration
    may fail on sets with many near-degenerate facets). It touches the true projection
    in every direction d_i and exceeds it by at most a factor 1/cos(pi/72) - 1 < 0.1 %
    of its extent (for plots; no guarantee is derived from it).
    """
    if P.dim == 2 and plane == (0, 1):
        return P
    theta = np.linspace(0.0, 2.0 * np.pi, PROJECTION_DIRECTIONS, endpoint=False)
    D2 = np.column_stack([np.cos(theta), np.sin(theta)])
    D = np.zeros((D2.shape[0], P.dim))
    D[:, plane[0]], D[:, plane[1]] = D2[:, 0], D2[:, 1]
    h = Polytope(P.A, P.b).support(D)  # a fresh object: LPs, not cached vertices
    return Polytope(D2, h)


def figure_projection(res: ComparisonResult, plane: tuple[int, int]) -> Any:
    """X*_k projected onto ``plane`` (darker = earlier k) with trajectories per method."""
    import matplotlib.pyplot as plt

    from selftrig.plotting.sets import plot_polytope
    from selftrig.plotting.trajectories import plot_state_trajectories

    tube = res.offline.tube
    pb = res.offline.built.problem
    names = list(res.records)
    ncols = min(2, len(names))
    nrows = -(-len(names) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.6 * ncols, 4.6 * nrows), squeeze=False)
    cmap = plt.get_cmap("YlGn")
    shadows = [projection(S, plane) for S in tube.sets]
    X_proj = projection(pb.X[0], plane)
    flat = list(axes.flat)
    for ax, name in zip(flat, names, strict=False):
        plot_polytope(X_proj, ax, facecolor="none", edgecolor="k", label="X_0")
        for k in range(pb.N - 1, -1, -1):
            plot_polytope(shadows[k], ax, facecolor=cmap(0.2 + 0.65 * (1 - k / max(1, pb.N))),
                          edgecolor="0.5", alpha=0.35, label="X*_k" if k == 0 else None)
        plot_polytope(shadows[pb.N], ax, facecolor="tab:red", alpha=0.6, label="X_N (target)")
        recs = res.records[name][:PROJECTED_RUNS]
        plot_state_trajectories([r.states for r in recs], ax, dims=plane, alpha=0.45,
                                mark_samples=[r.sampling_instants for r in recs])
        _style(ax, f"{name} ({plural(len(recs), 'run')})")
    for ax in flat[len(names):]:
        ax.set_visible(False)
    handles, labels = flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=_FONT["legend"],
               frameon=False)
    fig.tight_layout(rect=(0.0, 0.06 if nrows == 1 else 0.03, 1.0, 1.0))
    return fig


def offline_log(res: ComparisonResult) -> str:
    """Readable lines of what was computed offline (no raw dicts)."""
    off = res.results["offline"]
    lines = [f"horizon N = {off['horizon']} ({off['horizon_search'].get('search', 'given')})"]
    term = off.get("terminal")
    if isinstance(term, dict):
        extra = ", ".join(f"{k} = {_fmt(v)}" for k, v in term.items()
                          if k not in ("kind", "facets", "seconds"))
        lines.append(f"terminal set: {term.get('kind', '')}, "
                     f"{plural(int(term.get('facets', 0)), 'facet')}, "
                     f"{term.get('seconds', 0.0):.3f} s" + (f" ({extra})" if extra else ""))
    opts = off.get("tube_options")
    if opts:
        lines.append("tube options: " + ", ".join(f"{k} = {_fmt(v)}" for k, v in opts.items()))
    lines.append(f"target tube computed in {off['tube_seconds']:.3f} s")
    lines.append("facets of X*_k: " + ", ".join(f"k={s['k']}: {s['facets']}"
                                               for s in off["tube_steps"]))
    for name, m in res.results["methods"].items():
        lines.append(f"{name}: controller set-up {m.get('controller_offline_s', 0):.3f} s, "
                     f"{plural(int(res.results['runs']), 'run')} in "
                     f"{m.get('wall_time_s', 0):.1f} s")
    return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def metric_rows(res: ComparisonResult) -> list[dict[str, Any]]:
    """One table row per method (solve times in microseconds)."""
    rows = []
    for name, m in res.results["methods"].items():
        med, p95 = m.get("solve_time_median_s"), m.get("solve_time_p95_s")
        rows.append({
            "method": name,
            "mean inter-sampling time": m["mean_inter_sampling_time"],
            "mean samplings / run": m["mean_samplings"],
            "mean cost J": m["mean_cost"],
            "solve time median [us]": None if med is None else 1e6 * med,
            "solve time p95 [us]": None if p95 is None else 1e6 * p95,
            "violations": m["violations"],
            "failed runs": m["failures"],
        })
    return rows


def tube_rows(res: ComparisonResult) -> list[dict[str, Any]]:
    """One row per X*_k: facets, seconds, construction (when the tube records it)."""
    rows = []
    for s in res.offline.tube.stats:
        row: dict[str, Any] = {"k": int(s.k), "facets": int(s.facets),
                               "seconds": float(s.seconds)}
        if getattr(s, "method", None) is not None:
            row["method"] = str(s.method)
        rows.append(row)
    return rows


def write_problem_report(res: ComparisonResult, out: Path, *,
                         plane: tuple[int, int] = (0, 1)) -> Path:
    """Write ``out/report.html`` for the comparison ``res`` (any n_x); return its path."""
    from selftrig.experiments.statemap import compute_map, figure_map

    t0 = time.perf_counter()
    built = res.offline.built
    sc, pb = built.scenario, built.problem
    pname = f"x{plane[0] + 1}, x{plane[1] + 1}"
    figures = [
        Figure(figure_time_series(res), caption="State and input time series of the first "
               "run of every method: the bounds of X_k and U_k (dotted) and the sampling "
               "instants (dots)."),
        Figure(figure_holds(res), caption="Histogram of the holds M_i applied over all runs "
               "(the last hold of a run is cut where the run stops)."),
        Figure(figure_tube(res), caption="Facets of X*_k and seconds per backward step; the "
               "colour says which construction built each step (exact or inner)."),
    ]
    try:
        figures.append(Figure(figure_projection(res, plane), caption=(
            f"Projections of X*_k onto ({pname}) (outer polygons from 72 support LPs), the "
            "state constraints X_0, the target set (red) and up to 30 trajectories per "
            "method (dots: sampling instants)." if pb.nx > 2
            else "The sets X*_k, the target set (red) and up to 30 trajectories per method "
                 "(dots: sampling instants).")))
    except Exception as exc:  # a projection is an illustration: report, do not fail the run
        log.warning("report: no projection figure (%s)", " ".join(str(exc).split())[:200])
    paras = [sc.description or sc.name,
             f"n_x = {pb.nx}, n_u = {pb.nu}, horizon N = {pb.N}; "
             f"{plural(int(res.results['runs']), 'closed-loop run')} per method, seed "
             f"{res.results['seed']}, disturbance model "
             f"{res.results['disturbance'].get('name', '')} (every method sees the same "
             "disturbance sequences)."]
    if pb.x0 is not None:
        point = np.asarray(pb.x0, dtype=float)
        smap = compute_map(res.offline.tube, MAP_GRID, plane=plane, point=point)
        if smap.n_points:
            paths = figure_map(smap, res.offline.tube, res.out_dir,
                               title=sc.name if pb.nx == 2
                               else f"{sc.name}, slice {smap.slice_text()}")
            cap = ("State-space map: the hold M(x) Algorithm 1 picks at k = 0 over a grid "
                   f"of X*_0 ({smap.describe()})" if pb.nx == 2 else
                   f"State-space map on the slice of X*_0 spanned by ({pname}) with "
                   f"{smap.slice_text()} (x0's values): {smap.describe()}.")
            figures.append(Figure(paths[0], caption=cap))
    tables = [Table(metric_rows(res), caption="Metrics per method (solve time per sampling "
                                              "instant; violations and failed runs counted "
                                              "over all runs)"),
              Table(tube_rows(res), caption="Target tube: facets and seconds per step")]
    section = Section(f"{sc.name}: closed-loop comparison", paragraphs=paras, tables=tables,
                      figures=figures, notes=list(sc.notes), logs=[offline_log(res)])
    meta = {"command": " ".join(sys.argv), "problem file": sc.source,
            "seed": res.results["seed"], "runs": res.results["runs"],
            "plane": f"{plane[0] + 1},{plane[1] + 1}"}
    uses_baseline = any(not n.startswith("algorithm1") for n in res.records)
    kwargs: dict[str, Any] = {} if uses_baseline else {"notices": ()}
    path = build_report([section], out / "report.html", title=f"selftrig: {sc.name}",
                        metadata=meta, **kwargs)
    import matplotlib.pyplot as plt

    for f in figures:
        if hasattr(f.source, "savefig"):
            plt.close(f.source)
    log.debug("report: %s written in %.1f s", path, time.perf_counter() - t0)
    return path

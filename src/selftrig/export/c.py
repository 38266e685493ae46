"""Export of Algorithm 1's online decision as dependency-free C99 (issue #13).

:func:`export_c` writes four files for a :class:`~selftrig.control.SelfTriggeredController`:

* ``NAME_data.c`` -- the offline tables of every sampling instant (the rows of
  :class:`~selftrig.control.precompute.StepTable`, the membership rows of ``X*_k``, the
  input rule's data) as ``static const`` arrays, every float written exactly (C99 hex
  floats, :meth:`float.hex`);
* ``NAME.h`` / ``NAME.c`` -- ``int NAME_decide(int k, const double x[NX], double u[NU],
  int *hold)``, ``NAME_decide_cert`` (with the certificate) and ``NAME_hold_batch``;
* ``main.c`` -- an example that checks the C decision against reference decisions of the
  Python controller (exit code 0 iff all match).

The C decision repeats the Python one (``solver="exact"``, ``hold_rule="max"``) operation
by operation: the membership test of ``X*_k`` with the controller's tolerance, the hold of
Proposition 3.2, the input rule, the acceptance test on the tightened rows (tube margin ε:
slack ``>= -(ε/2)(1 + |b|)``; the scalar closed form checks ``>= 0`` as the Python one
does), the shortening of the hold when a point fails it, and the hold-1 max-slack input at
states on the boundary of ``X*_k``. One input: interval intersection over the steps (the
closed form of the fused scalar path), the rule's target clipped to the interval shrunk
inward. Two inputs: Sutherland-Hodgman clipping of the feasible polygon step by step with
the small kernel's feasibility tolerance (the hold), then the rule's strictly convex QP on
the polygon of the tightened rows, solved exactly from its active rows (the point DAQP
returns in the Python path); the Chebyshev centre and the weighted max-slack point
(bisection on the slack, then the exact vertex of its active rows) as fallbacks, as
``SelfTriggeredController._select``. Rounding differs from numpy only in the order of the
terms of the dot products (no FMA in C99 by default): a few ulps.

Generated code: no ``malloc``, no ``printf`` (``main.c`` only), no libm, no global
mutable state (reentrant); stack use ``O(RMAX)`` doubles for two inputs, ``O(1)`` for one.
"""

from __future__ import annotations

import hashlib
import logging
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from selftrig import _json
from selftrig.errors import InvalidInputError
from selftrig.export import _csource as src

__all__ = ["EXPORT_RULES", "STATUS", "ExportResult", "export_c", "export_problem_file",
           "python_status"]

_LOG = logging.getLogger(__name__)

#: input rules with a unique answer per input dimension (the others are refused)
EXPORT_RULES: dict[int, tuple[str, ...]] = {
    1: ("least-cost", "cost-to-go", "closest-to-feedback", "max-margin"),
    2: ("least-cost", "cost-to-go", "closest-to-feedback"),
}
_RULE_CODE = {"max-margin": 0, "least-cost": 1, "cost-to-go": 1, "closest-to-feedback": 2}
_QUADRATIC = ("least-cost", "cost-to-go")
_SOLVERS = ("exact", "exact-milp")
_PREFIX = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,40}$")
_C_KEYWORDS = frozenset((
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch",
    "typedef", "union", "unsigned", "void", "volatile", "while", "main"))
_LICENCE = """\
SPDX-License-Identifier: MIT-0
Permission is hereby granted, free of charge, to any person obtaining a copy of this
software and associated documentation files (the "Software"), to deal in the Software
without restriction, including without limitation the rights to use, copy, modify, merge,
publish, distribute, sublicense, and/or sell copies of the Software, and to permit persons
to whom the Software is furnished to do so.
THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED,
INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A PARTICULAR
PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT HOLDERS BE LIABLE
FOR ANY CLAIM, DAMAGES OR OTHER LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR
OTHERWISE, ARISING FROM, OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER
DEALINGS IN THE SOFTWARE."""

#: status codes of the generated header (same values, for the Python side)
STATUS = {"ok": 0, "outside": 1, "bad_k": 2, "nonfinite": 3, "no_input": 4, "null_arg": 5}


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_c` wrote.

    Attributes
    ----------
    directory : Path
        The output directory.
    prefix : str
        The prefix of the file names and C identifiers.
    files : dict of str to Path
        ``"header"``, ``"source"``, ``"data"``, ``"main"``.
    problem_hash, options_hash : str
        SHA-256 (hex) of the problem data and of the controller options (also in the
        header comment).
    nx, nu, N : int
        State and input dimensions and horizon of the exported controller.
    """

    directory: Path
    prefix: str
    files: dict[str, Path]
    problem_hash: str
    options_hash: str
    nx: int
    nu: int
    N: int


# ------------------------------------------------------------------ formatting
def _hex(v: float) -> str:
    """A double as an exact C99 hex literal (refuses inf/NaN: tables are finite)."""
    f = float(v)
    if not math.isfinite(f):
        raise InvalidInputError(f"cannot export the non-finite table entry {f!r}")
    return f.hex()


def _c_array(ctype: str, name: str, values: Iterable[Any], *, per_line: int = 4) -> str:
    vals = list(values)
    items = [_hex(v) for v in vals] if ctype == "double" else [str(int(v)) for v in vals]
    if not items:  # C has no empty arrays: a one-element dummy (never read)
        items = ["0"]
    lines = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
    body = ",\n    ".join(lines)
    return f"static const {ctype} {name}[{len(items)}] = {{\n    {body}\n}};\n"


def _digest(obj: Any) -> str:
    text = _json.dumps(obj, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def _hexlist(a: Any) -> list[str]:
    return [float(v).hex() for v in np.asarray(a, dtype=np.float64).ravel()]


def _problem_digest(problem: Any) -> str:
    def poly(P: Any) -> dict[str, Any]:
        return {"A": _hexlist(P.A), "b": _hexlist(P.b), "shape": list(P.A.shape)}

    data = {
        "N": int(problem.N), "nx": int(problem.nx), "nu": int(problem.nu),
        "A": [_hexlist(a) for a in problem.A], "B": [_hexlist(b) for b in problem.B],
        "U": [poly(P) for P in problem.U], "W": [poly(P) for P in problem.W],
        "X": [poly(P) for P in problem.X],
    }
    return _digest(data)


# ------------------------------------------------------------------ reading the controller
def _controller_constants() -> dict[str, float]:
    """The tolerances of the Python decision that the C code repeats.

    Read at export time from :mod:`selftrig.control.numerics` (``_VIOL`` of the small
    kernel is still private), so that a change there is followed by the next export.
    """
    from selftrig.control import numerics

    return {
        "member_feas": float(numerics.MEMBER_FEAS),
        "shrink": float(numerics.SHRINK),
        "tighten": float(numerics.TIGHTEN),
        "boundary": float(numerics.BOUNDARY_SLACK),
        "viol": float(numerics.SMALL_KERNEL_VIOL),
        "slack_cap": float(numerics.SLACK_CAP),
    }


def _check_controller(controller: Any) -> tuple[int, int, int, str]:
    from selftrig.control import SelfTriggeredController

    if not isinstance(controller, SelfTriggeredController):
        raise InvalidInputError(
            "`controller` must be a SelfTriggeredController; got "
            f"{type(controller).__name__}")
    p = controller.problem
    nx, nu, N = int(p.nx), int(p.nu), int(p.N)
    if nu >= 3:
        raise InvalidInputError(
            f"`controller` has {nu} inputs: the C export supports one or two inputs only "
            "(an exact decision for three or more inputs needs an LP/QP solver in C)")
    if getattr(controller, "tail", None) is not None:
        raise InvalidInputError(
            "`controller` has a tail after N: the C export covers the instants 0..N-1 of "
            "the tube only (export a controller built without `tail`)")
    if controller.solver not in _SOLVERS:
        raise InvalidInputError(
            f"`controller.solver` is {controller.solver!r}: the C export implements the exact "
            f"hold of P^1 (solver one of {_SOLVERS}); 'paper-milp' uses other rows")
    rule = controller.input_rule
    if rule not in EXPORT_RULES[nu]:
        raise InvalidInputError(
            f"`controller.input_rule` is {rule!r}: with {nu} input(s) the C export supports "
            f"{EXPORT_RULES[nu]} (rules with a unique answer); "
            + ("'solver' depends on the solver's arbitrary point" if rule == "solver" else
               "the Chebyshev centre of a polygon is not unique"))
    if nu == 1 and not getattr(controller, "scalar", True):
        raise InvalidInputError("`controller` was built with scalar_closed_form=False; the C "
                                "export repeats the closed form")
    if nu == 2 and not getattr(controller, "small", True):
        raise InvalidInputError("`controller` was built with small_kernel=False; the C export "
                                "repeats the small-kernel path")
    hold_rule = getattr(controller, "hold_rule", "max")
    if hold_rule != "max":
        raise InvalidInputError(
            f"`controller.hold_rule` is {hold_rule!r}: the C export implements the largest "
            "feasible hold of Algorithm 1 (hold_rule 'max') only")
    if rule == "closest-to-feedback" and controller.K is None:
        raise InvalidInputError("`controller.K` is missing for 'closest-to-feedback'")
    return nx, nu, N, rule


def _cost_of(controller: Any, k: int) -> Any:
    """The input rule's CostData of instant k: the controller's own (its plan), so that
    least-cost and cost-to-go export exactly the matrices the Python path uses."""
    plans = getattr(controller, "plans", None)
    cost = getattr(plans[k], "cost", None) if plans is not None else None
    if cost is None:
        raise InvalidInputError(f"the controller has no cost data at instant {k} for "
                                f"{controller.input_rule!r}")
    return cost


def _step_arrays(controller: Any, k: int, nu: int, rule: str,
                 member_feas: float) -> dict[str, Any]:
    """Every x-independent quantity of the decision at instant ``k`` (read-only)."""
    from selftrig.control.precompute import KIND_INPUT

    tab = controller.tables.tables[k]
    P = controller.sets[k]
    mA = np.asarray(P.A, dtype=np.float64)
    mb = np.asarray(P.b, dtype=np.float64)
    if mA.shape[0] == 0:
        raise InvalidInputError(f"X*_{k} has no rows (the whole space): nothing to export")
    plans = getattr(controller, "plans", None)
    thr = (float(plans[k].member_threshold) if plans is not None
           else -member_feas * (1.0 + float(np.abs(mb).max(initial=0.0))))
    A_u = np.asarray(tab.A_u, dtype=np.float64)
    G_x = np.asarray(tab.G_x, dtype=np.float64)
    b = np.asarray(tab.b_exact, dtype=np.float64)
    R = int(b.size)
    allow_attr = getattr(tab, "allow", None)
    allow = np.zeros(R) if allow_attr is None else np.asarray(allow_attr, dtype=np.float64)
    # the weights of the max-slack point (SelfTriggeredController._max_slack)
    w_attr = getattr(tab, "weight", None)
    weight = (1.0 + np.abs(b)) if w_attr is None else np.asarray(w_attr, dtype=np.float64)
    kind_in = np.asarray(tab.kind) == KIND_INPUT
    out: dict[str, Any] = {
        "m": int(mA.shape[0]), "mA": mA.ravel(), "mb": mb, "thr": thr,
        "T": int(tab.ends.size), "R": R, "ends": np.asarray(tab.ends, dtype=np.int64),
        "Au": A_u.ravel(), "Gx": G_x.ravel(), "b": b, "allow": allow, "w": weight,
        # binding step relative to the instant (a table may serve several instants)
        "cstep": np.asarray(tab.step, dtype=np.int64) - int(tab.k) - kind_in,
        "crow": np.asarray(tab.row, dtype=np.int64), "ckind": kind_in.astype(np.int64),
        "ubox_lo": np.asarray(tab.u_box[0], dtype=np.float64),
        "ubox_hi": np.asarray(tab.u_box[1], dtype=np.float64),
    }
    if nu == 1:
        if tab.scalar is None:
            raise InvalidInputError(
                f"the rows of instant {k} have a step without an upper or a lower bound on u "
                "(U not compact?): the closed form does not apply")
        a = A_u[:, 0]
        s = np.abs(a)
        nz = a != 0
        # the same divisions as precompute._scalar_rows (per row, so bit for bit)
        c = np.zeros(R)
        D = np.zeros_like(G_x)
        c[nz] = b[nz] / s[nz]
        D[nz] = G_x[nz] / s[nz, None]
        # rows of every step reordered as [a > 0 | a < 0 | a == 0] (branch-free scans in
        # C); `orig` keeps the Python order for the tie-breaks of the certificate's argmin
        ends = np.asarray(tab.ends, dtype=np.int64)
        perm: list[int] = []
        seg: list[int] = []
        start = 0
        for e in ends.tolist():
            idx = np.arange(start, e)
            ai = a[start:e]
            up, lo_, ze = idx[ai > 0], idx[ai < 0], idx[ai == 0]
            perm += [*up.tolist(), *lo_.tolist(), *ze.tolist()]
            seg += [start + up.size, start + up.size + lo_.size]
            start = e
        pm = np.asarray(perm, dtype=np.int64)
        out.update(
            Au=A_u[pm].ravel(), Gx=G_x[pm].ravel(), b=b[pm], allow=allow[pm], w=weight[pm],
            cstep=out["cstep"][pm], crow=out["crow"][pm], ckind=out["ckind"][pm],
            c=c[pm], D=D[pm].ravel(), inv_a=np.asarray(tab.inv_a, dtype=np.float64)[pm],
            seg=np.asarray(seg, dtype=np.int64), orig=pm)
    if nu == 2:
        from selftrig.control.precompute import SmallRows

        out["rscale"] = np.asarray(SmallRows.build(tab).row_scale, dtype=np.float64)
    if rule in _QUADRATIC:
        cost = _cost_of(controller, k)
        if nu == 1:
            out.update(P=np.asarray(cost.P[:, 0, 0]), L=np.asarray(cost.L[:, 0, :]).ravel())
        else:
            out.update(P=np.asarray(cost.P).ravel(), L=np.asarray(cost.L).ravel())
    return out


# ------------------------------------------------------------------ emitting
def _banner(prefix: str, meta: dict[str, Any], what: str) -> str:
    import selftrig

    lines = [f"{prefix}{what}: generated by selftrig {selftrig.__version__} (selftrig.export_c).",
             "Robust self-triggered control via reachability (Algorithm 1): the online",
             "decision of u and of the hold M from the offline tables. Do not edit.",
             f"problem: {meta['name'] or '(unnamed)'}  nx={meta['nx']} nu={meta['nu']} "
             f"N={meta['N']}",
             f"problem sha256: {meta['problem_hash']}",
             f"options sha256: {meta['options_hash']}",
             "options: " + _json.dumps(meta["options"], sort_keys=True),
             "", *_LICENCE.splitlines()]
    body = "\n".join((" * " + ln).rstrip() for ln in lines)
    return f"/*\n{body}\n */"


def _fill(text: str, values: dict[str, str]) -> str:
    for key, val in values.items():
        text = text.replace(f"@{key}@", val)
    if "@" in re.sub(r"@(?:[a-z]|\s)", "", text):
        left = sorted(set(re.findall(r"@[A-Z0-9_]+@", text)))
        if left:
            raise RuntimeError(f"unfilled template placeholders {left}")
    return text


def _data_c(prefix: str, steps: Sequence[dict[str, Any]], owner: Sequence[int], *, nu: int,
            rule: str, banner: str) -> str:
    parts = [banner, f'#include "{prefix}.h"\n', "#include <stddef.h>\n"]
    inits: list[str] = []
    for k, s in enumerate(steps):
        n = f"s{owner[k]}_"
        if owner[k] != k:  # the arrays of the instant whose table this one shares
            inits.append(inits[owner[k]].replace(f"/* k = {owner[k]} */", f"/* k = {k} */"))
            continue
        parts.append(f"/* sampling instant k = {k}: {s['m']} rows of X*_{k}, {s['R']} rows "
                     f"for holds 1..{s['T']} */")
        parts.append(_c_array("double", n + "mA", s["mA"]))
        parts.append(_c_array("double", n + "mb", s["mb"]))
        parts.append(_c_array("int", n + "ends", s["ends"], per_line=12))
        parts.append(_c_array("double", n + "Au", s["Au"]))
        parts.append(_c_array("double", n + "Gx", s["Gx"]))
        parts.append(_c_array("double", n + "b", s["b"]))
        parts.append(_c_array("double", n + "allow", s["allow"]))
        parts.append(_c_array("double", n + "w", s["w"]))
        parts.append(_c_array("int", n + "cstep", s["cstep"], per_line=12))
        parts.append(_c_array("int", n + "crow", s["crow"], per_line=12))
        parts.append(_c_array("unsigned char", n + "ckind", s["ckind"], per_line=16))
        fields = [str(s["m"]), n + "mA", n + "mb", _hex(s["thr"]), str(s["T"]), str(s["R"]),
                  n + "ends", n + "Au", n + "Gx", n + "b", n + "allow", n + "w", n + "cstep",
                  n + "crow", n + "ckind"]
        if nu == 1:
            parts.append(_c_array("int", n + "seg", s["seg"], per_line=12))
            parts.append(_c_array("int", n + "orig", s["orig"], per_line=12))
            parts.append(_c_array("double", n + "c", s["c"]))
            parts.append(_c_array("double", n + "D", s["D"]))
            parts.append(_c_array("double", n + "inv_a", s["inv_a"]))
            fields += [n + "seg", n + "orig", n + "c", n + "D", n + "inv_a"]
        if nu == 2:
            parts.append(_c_array("double", n + "rscale", s["rscale"]))
            fields.append(n + "rscale")
        if rule in _QUADRATIC:
            parts.append(_c_array("double", n + "P", s["P"]))
            parts.append(_c_array("double", n + "L", s["L"]))
            fields += [n + "P", n + "L"]
        else:
            fields += ["NULL", "NULL"]
        if nu == 1:
            fields += [_hex(s["ubox_lo"][0]), _hex(s["ubox_hi"][0])]
        else:
            fields += ["{" + ", ".join(_hex(v) for v in s["ubox_lo"]) + "}",
                       "{" + ", ".join(_hex(v) for v in s["ubox_hi"]) + "}"]
        inits.append(f"    /* k = {k} */ {{" + ", ".join(fields) + "}")
    parts.append(f"const {prefix}_step {prefix}_steps[{prefix.upper()}_N] = {{\n"
                 + ",\n".join(inits) + "\n};\n")
    return "\n".join(parts)


def _step_fields(nu: int) -> str:
    if nu == 1:
        return ("    const int *seg;             /* 2T: ends of the a > 0, a < 0 rows */\n"
                "    const int *orig;            /* R: row index in the Python order */\n"
                "    const double *c;            /* b / |a| (pre-divided rows) */\n"
                "    const double *D;            /* Gx / |a| */\n"
                "    const double *inv_a;        /* 1 / a (0 where a = 0) */\n"
                "    const double *P;            /* T: least-cost curvature P_M (or NULL) */\n"
                "    const double *L;            /* T x NX: least-cost L_M (or NULL) */\n"
                "    double ubox_lo, ubox_hi;    /* bounding box of U_k */\n")
    return ("    const double *rscale;       /* R: 1 + |a|_1 max|u| (kernel tolerance scale) */\n"
            "    const double *P;            /* T x 2 x 2: least-cost P_M (or NULL) */\n"
            "    const double *L;            /* T x 2 x NX: least-cost L_M (or NULL) */\n"
            "    double ubox_lo[2], ubox_hi[2]; /* bounding box of U_k */\n")


def _check_prefix(prefix: str) -> str:
    if not isinstance(prefix, str) or not _PREFIX.match(prefix) or prefix in _C_KEYWORDS:
        raise InvalidInputError(
            f"`prefix` must be a C identifier (letters, digits, '_', not starting with a "
            f"digit, at most 41 characters, not a keyword); got {prefix!r}")
    return prefix


def _reference_states(controller: Any, rng_seed: int = 20261215,
                      per_step: int = 3) -> list[tuple[int, NDArray[np.float64]]]:
    """A few deterministic states for main.c: interior points of X*_k, x0, one outside."""
    rng = np.random.default_rng(rng_seed)
    p = controller.problem
    ks = sorted({0, p.N // 2, p.N - 1})
    out: list[tuple[int, NDArray[np.float64]]] = []
    if p.x0 is not None:
        out.append((0, np.asarray(p.x0, dtype=np.float64)))
    for k in ks:
        S = controller.sets[k]
        c, _ = S.chebyshev_ball()
        V = S.vertices()
        for _ in range(per_step):
            w = rng.dirichlet(np.ones(V.shape[0]))
            lam = rng.uniform(0.2, 0.95)
            out.append((k, np.asarray(c + lam * (w @ V - c), dtype=np.float64)))
        far = c + 3.0 * (V[0] - c)  # outside X*_k (3 x a vertex's offset from the centre)
        out.append((k, np.asarray(far, dtype=np.float64)))
    return out


def python_status(controller: Any, k: int, x: NDArray[np.float64], member_thr: float
                  ) -> tuple[int, Any]:
    """The Python decision as ``(status code of the C header, Decision or None)``."""
    from selftrig.errors import InfeasibleProblemError

    try:
        d = controller.decide(k, x)
    except InfeasibleProblemError as exc:
        m = getattr(exc, "margin", None)
        outside = m is not None and m < member_thr
        return (STATUS["outside"] if outside else STATUS["no_input"]), None
    return STATUS["ok"], d


def _main_c(prefix: str, controller: Any, nu: int, banner: str,
            steps: Sequence[dict[str, Any]]) -> str:
    rows = []
    for k, x in _reference_states(controller):
        st, d = python_status(controller, k, x, steps[k]["thr"])
        hold, u = (0, [0.0] * nu) if d is None else (int(d.hold), [float(v) for v in d.u])
        rows.append((k, x, st, hold, u))

    def vec(v: Iterable[float]) -> str:
        return "{" + ", ".join(_hex(t) for t in v) + "}"

    return _fill(src.MAIN_TEMPLATE, {
        "BANNER": banner, "P": prefix, "PU": prefix.upper(), "NREF": str(len(rows)),
        "REF_K": ", ".join(str(r[0]) for r in rows),
        "REF_X": ",\n    ".join(vec(r[1]) for r in rows),
        "REF_STATUS": ", ".join(str(r[2]) for r in rows),
        "REF_HOLD": ", ".join(str(r[3]) for r in rows),
        "REF_U": ",\n    ".join(vec(r[4]) for r in rows),
    })


# ------------------------------------------------------------------ public API
def export_c(controller: Any, directory: str | Path, prefix: str = "selftrig") -> ExportResult:
    """Write the controller's online decision as C99 (``PREFIX.h``, ``PREFIX.c``,
    ``PREFIX_data.c``, ``main.c``) into ``directory``.

    Parameters
    ----------
    controller : SelfTriggeredController
        ``solver`` "exact" (or "exact-milp": the same hold of P^1), one or two inputs, an
        input rule with a unique answer (:data:`EXPORT_RULES`).
    directory : str or Path
        Created if missing; existing files of these names are overwritten.
    prefix : str
        C identifier prefixing every exported symbol and file name.

    Returns
    -------
    ExportResult

    Raises
    ------
    InvalidInputError
        Three or more inputs, another solver or input rule, a bad prefix, non-finite
        tables.

    Notes
    -----
    Cost: ``O(sum_k R_k (nx + nu))`` numbers written (the rows of the tables, Lemma 4.2
    and erratum 3, as stored by :class:`~selftrig.control.precompute.TriggerTables`), plus
    a few Python decisions for the reference vectors of ``main.c``. Deterministic: the
    same controller gives byte-identical files (no time stamps, exact hex floats).
    """
    prefix = _check_prefix(prefix)
    nx, nu, N, rule = _check_controller(controller)
    const = _controller_constants()
    # instants sharing a StepTable (identical windows, TriggerTables) share their arrays
    first: dict[int, int] = {}
    owner = [first.setdefault(id(controller.tables.tables[k]), k) for k in range(N)]
    built = {k: _step_arrays(controller, k, nu, rule, const["member_feas"])
             for k in sorted(set(owner))}
    steps = [built[owner[k]] for k in range(N)]
    rmax = max(s["R"] for s in steps)
    margin = float(getattr(controller, "margin", 0.0) or 0.0)
    options = {
        "solver": controller.solver, "input_rule": rule, "margin": margin.hex(),
        "max_hold": getattr(controller, "max_hold", None),
        "Q": _hexlist(controller.Q) if rule in _QUADRATIC else None,
        "R": _hexlist(controller.R) if rule in _QUADRATIC else None,
        "P": (_hexlist(controller.P) if rule == "cost-to-go"
              and getattr(controller, "P", None) is not None else None),
        "K": _hexlist(controller.K) if rule == "closest-to-feedback" else None,
        "constants": {k: v.hex() for k, v in const.items()},
    }
    problem_hash, options_hash = _problem_digest(controller.problem), _digest(options)
    meta: dict[str, Any] = {
        "name": getattr(controller.problem, "name", ""), "nx": nx, "nu": nu, "N": N,
        "problem_hash": problem_hash, "options_hash": options_hash,
        "options": {"solver": controller.solver, "input_rule": rule, "margin": margin,
                    "max_hold": options["max_hold"]},
    }
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    pu = prefix.upper()
    vals = {"P": prefix, "PU": pu}
    header = _fill(src.HEADER_TEMPLATE, {
        **vals, "BANNER": _banner(prefix, meta, ".h"), "NX": str(nx), "NU": str(nu),
        "N": str(N), "RMAX": str(rmax), "STEP_FIELDS": _step_fields(nu),
        # nu = 2: b(x) of the rows and two polygon buffers (24-byte vertices); nu = 1:
        # scalars only
        "STACK": str(512 if nu == 1 else 8 * rmax + 2 * 24 * (rmax + 8) + 512)})
    gdata = ""
    if rule == "closest-to-feedback":
        gdata = _c_array("double", "K_GAIN", np.asarray(controller.K, dtype=np.float64).ravel())
    kernel = src.NU1_C if nu == 1 else src.NU2_C
    source = _fill(src.COMMON_C + "\n" + kernel + "\n" + src.ENTRY_C, {
        **vals, "BANNER": _banner(prefix, meta, ".c"), "RULE": str(_RULE_CODE[rule]),
        "SHRINK": _hex(const["shrink"]), "TIGHTEN": _hex(const["tighten"]),
        "BOUNDARY": _hex(const["boundary"]), "VIOL": _hex(const["viol"]),
        "SLACK_CAP": _hex(const["slack_cap"]), "MARGIN_POS": "1" if margin > 0.0 else "0",
        "SCALAR_ALLOW": "0", "GLOBAL_DATA": gdata})
    data = _data_c(prefix, steps, owner, nu=nu, rule=rule,
                   banner=_banner(prefix, meta, "_data.c"))
    main = _main_c(prefix, controller, nu, _banner(prefix, meta, " example main.c"), steps)
    files = {"header": out / f"{prefix}.h", "source": out / f"{prefix}.c",
             "data": out / f"{prefix}_data.c", "main": out / "main.c"}
    for key, text in (("header", header), ("source", source), ("data", data), ("main", main)):
        files[key].write_text(text, encoding="ascii", newline="\n")
    _LOG.info("exported %s to %s (nx=%d, nu=%d, N=%d, %d rows at most)", prefix, out, nx, nu,
              N, rmax)
    return ExportResult(directory=out, prefix=prefix, files=files,
                        problem_hash=problem_hash, options_hash=options_hash,
                        nx=nx, nu=nu, N=N)


def export_problem_file(path: str | Path, out: str | Path,
                        prefix: str = "selftrig") -> ExportResult:
    """Build the controller of a problem file (its ``[controller]`` and ``[cost]``
    options) and export it with :func:`export_c` (the CLI's ``selftrig export-c``).

    Parameters
    ----------
    path : str or Path
        A problem file, or the name of a shipped scenario (``"example1"``).
    out : str or Path
        The output directory (created if needed).
    prefix : str, default "selftrig"
        Prefix of the generated file names and C identifiers.

    Returns
    -------
    ExportResult
        The files written and the hashes of the problem data and options.

    Raises
    ------
    ProblemFileError
        A malformed problem file.
    InvalidInputError
        As :func:`export_c`.
    """
    from selftrig.control import SelfTriggeredController
    from selftrig.scenarios import build_problem, load

    # a built problem brings its file's [tube], [controller] and [cost] options (as
    # `selftrig run`): SelfTriggeredController reads them itself
    ctrl = SelfTriggeredController(build_problem(load(str(path))))
    return export_c(ctrl, out, prefix)

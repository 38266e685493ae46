"""C99 source text of the exported decision (templates filled in by :mod:`selftrig.export.c`).

Placeholders: ``@P@`` (the prefix, a C identifier), ``@PU@`` (its upper-case form for
macros). The decision code is generic in the dimensions (``NX``, ``NU`` are macros of the
header); the tables live in ``@P@_data.c``. Only the kernel of the exported input
dimension is emitted (``NU = 1``: interval intersection; ``NU = 2``: polygon clipping).

Every routine below mirrors a step of the Python decision
(:meth:`selftrig.control.SelfTriggeredController.decide`, ``solver="exact"``); the comments
name the Python function whose arithmetic they repeat, operation by operation, so that
both paths round alike.
"""

from __future__ import annotations

__all__ = ["COMMON_C", "ENTRY_C", "HEADER_TEMPLATE", "MAIN_TEMPLATE", "NU1_C", "NU2_C"]

HEADER_TEMPLATE = """\
@BANNER@
#ifndef @PU@_H
#define @PU@_H

#ifdef __cplusplus
extern "C" {
#endif

#define @PU@_NX @NX@          /* state dimension */
#define @PU@_NU @NU@          /* input dimension */
#define @PU@_N @N@            /* horizon: sampling instants k = 0 .. N-1 */
#define @PU@_RMAX @RMAX@      /* most rows of one sampling instant */
#define @PU@_STACK_BYTES @STACK@ /* about the stack one decision uses (no heap, no globals) */

/* status codes of @P@_decide / @P@_decide_cert */
#define @PU@_OK 0             /* decided: u and hold are set */
#define @PU@_OUTSIDE 1        /* x is not in X*_k (beyond the membership tolerance) */
#define @PU@_BAD_K 2          /* k is not in [0, N-1] */
#define @PU@_NONFINITE 3      /* x has a NaN or an infinite entry */
#define @PU@_NO_INPUT 4       /* x in X*_k but no input keeps the tube of step k+1 */
#define @PU@_NULL_ARG 5       /* a required pointer is NULL */

#define @PU@_KIND_STATE 0     /* binding row is a facet of X*_j */
#define @PU@_KIND_INPUT 1     /* binding row is a facet of U_j */

/* The certificate of a decision (selftrig.control.Certificate). */
typedef struct {
    int binding_step;   /* time step j of the tightest row */
    int binding_row;    /* row of X*_j (state) or of U_j (input) */
    int binding_kind;   /* @PU@_KIND_STATE or @PU@_KIND_INPUT */
    double slack;       /* smallest slack b - a'(x, u) over the rows of the hold */
    int limiting_step;  /* first step a longer hold would fail; -1 if the hold ends at N */
    int boundary;       /* 1: state on the boundary of X*_k, max-slack input, hold 1 */
} @P@_cert;

/* Read-only tables of one sampling instant (defined in @P@_data.c). */
typedef struct {
    int m;                      /* rows of X*_k */
    const double *mA;           /* m x NX, X*_k = {x : mA x <= mb} */
    const double *mb;
    double member_thr;          /* x is refused if min(mb - mA x) < member_thr */
    int T;                      /* holds 1..T are covered */
    int R;                      /* rows of all T steps */
    const int *ends;            /* ends[t-1] = rows of the first t steps */
    const double *Au;           /* R x NU: u-coefficients */
    const double *Gx;           /* R x NX: x-coefficients */
    const double *b;            /* R: right-hand sides (tightened by the tube margin) */
    const double *allow;        /* R: a slack >= -allow is accepted */
    const double *w;            /* R: weights 1 + |b_raw| of the max-slack point */
    const int *cstep;           /* certificate step of every row */
    const int *crow;            /* certificate row of every row */
    const unsigned char *ckind; /* certificate kind of every row */
@STEP_FIELDS@} @P@_step;

extern const @P@_step @P@_steps[@PU@_N];

/* Decide u and the hold M at sampling instant k for the measured state x.
 * Returns @PU@_OK (u[0..NU-1] and *hold set) or another status (u and *hold untouched).
 * Reentrant: no global state, no allocation. */
int @P@_decide(int k, const double x[@PU@_NX], double u[@PU@_NU], int *hold);

/* As @P@_decide, also filling *out (may be NULL) with the certificate. */
int @P@_decide_cert(int k, const double x[@PU@_NX], double u[@PU@_NU], int *hold,
                    @P@_cert *out);

/* The hold M(x) of n states xs[i*NX .. i*NX+NX-1] at instant k into holds[i];
 * holds[i] = -status where a state has no decision. Returns the number of such states,
 * or -@PU@_BAD_K / -@PU@_NULL_ARG for a bad k or a NULL pointer. */
int @P@_hold_batch(int k, int n, const double *xs, int *holds);

#ifdef __cplusplus
}
#endif

#endif /* @PU@_H */
"""

# Code shared by both kernels: dimensions, infinity without libm, dot products, membership.
COMMON_C = """\
@BANNER@
#include "@P@.h"

#include <math.h> /* HUGE_VAL only (a macro): no function of libm is called */
#include <stddef.h>

#define NX @PU@_NX
#define NU @PU@_NU
#define N_STEPS @PU@_N
#define RULE @RULE@          /* 0: midpoint/max-margin, 1: least-cost, 2: closest-to-feedback */
#define SHRINK @SHRINK@      /* inward shrink of the scalar interval (solvers._SHRINK) */
#define TIGHTEN @TIGHTEN@    /* tightening of the QP rows (solvers._TIGHTEN) */
#define BOUNDARY @BOUNDARY@  /* allowance of the boundary rule (BOUNDARY_SLACK) */
#define VIOL @VIOL@          /* small-kernel feasibility tolerance (numerics.SMALL_KERNEL_VIOL) */
#define MARGIN_POS @MARGIN_POS@    /* 1: the tube has a margin (acceptance allowance > 0) */
#define SLACK_CAP @SLACK_CAP@      /* cap of the max-slack LP (solvers._SLACK_CAP) */
#define SCALAR_ALLOW @SCALAR_ALLOW@ /* 1: the scalar check accepts slack >= -allow, 0: >= 0 */
#define INF_ HUGE_VAL

@GLOBAL_DATA@

/* a'x summed left to right, as a BLAS dot of this length does without FMA */
static double dotx(const double *a, const double *x)
{
    double s = a[0] * x[0];
    int j;
    for (j = 1; j < NX; ++j) {
        s += a[j] * x[j];
    }
    return s;
}

/* finite: false for NaN and for +-inf (no isfinite: it may need libm on old systems) */
static int finite_(double v)
{
    return v - v == 0.0;
}

/* membership of x in X*_k with the controller's tolerance (SelfTriggeredController._Xk) */
static int member(const @P@_step *s, const double *x)
{
    double worst = INF_;
    int i;
    for (i = 0; i < s->m; ++i) {
        double sl = s->mb[i] - dotx(s->mA + i * NX, x);
        if (sl < worst) {
            worst = sl;
        }
    }
    return worst >= s->member_thr;
}

static void set_cert(const @P@_step *s, int k, int M, int i, double slack, int boundary,
                     @P@_cert *out)
{
    if (out == NULL) {
        return;
    }
    out->binding_step = k + s->cstep[i];
    out->binding_row = s->crow[i];
    out->binding_kind = (int)s->ckind[i];
    out->slack = slack;
    out->limiting_step = (k + M < N_STEPS && M < s->T) ? k + M + 1 : -1;
    out->boundary = boundary;
}
"""

NU1_C = """\
/* ---------------------------------------------------------------- NU = 1: intervals */

/* the rule's target for a hold of M steps; returns 0 when there is none (midpoint) */
static int target_of(const @P@_step *s, int M, const double *x, double *target)
{
#if RULE == 1
    double p = s->P[M - 1];
    if (p > 0.0) {
        *target = -dotx(s->L + (M - 1) * NX, x) / p;
        return finite_(*target);
    }
    return 0;
#elif RULE == 2
    (void)s;
    (void)M;
    *target = dotx(K_GAIN, x);
    return finite_(*target);
#else
    (void)s;
    (void)M;
    (void)x;
    (void)target;
    return 0;
#endif
}

/* solvers._scalar_choice: the target clipped to the interval shrunk inward */
static double choose(double lo, double hi, int has_target, double target)
{
    double alo = lo < 0.0 ? -lo : lo;
    double ahi = hi < 0.0 ? -hi : hi;
    double w = SHRINK * (1.0 + (ahi > alo ? ahi : alo));
    double half = 0.5 * (hi - lo);
    double a0, z0, t;
    if (half < w) {
        w = half;
    }
    a0 = lo + w;
    z0 = hi - w;
    if (!has_target) {
        return 0.5 * (a0 + z0);
    }
    t = target;
    if (a0 > t) {
        t = a0;
    }
    if (z0 < t) {
        t = z0;
    }
    return t;
}

/* exact check of the rows of a hold of M steps: every slack >= -allow; with want_cert,
 * also the index of the smallest slack, ties to the first row of the Python order (orig) */
static int check(const @P@_step *s, int M, const double *x, double u0, int want_cert,
                 double *smin)
{
    int e = s->ends[M - 1];
    int r, best = 0, ok = 1;
    double m = INF_;
    if (!want_cert) {
        for (r = 0; r < e; ++r) {
            double sl = (s->b[r] - dotx(s->Gx + r * NX, x)) - s->Au[r] * u0;
            ok &= sl >= (SCALAR_ALLOW ? -s->allow[r] : 0.0);
        }
        return ok ? 0 : -1;
    }
    for (r = 0; r < e; ++r) {
        double sl = (s->b[r] - dotx(s->Gx + r * NX, x)) - s->Au[r] * u0;
        if (!(sl >= (SCALAR_ALLOW ? -s->allow[r] : 0.0))) {
            ok = 0;
        }
        if (sl < m || (sl == m && s->orig[r] < s->orig[best])) {
            m = sl;
            best = r;
        }
    }
    *smin = m;
    return ok ? best : -1 - best;
}

/* solvers._scalar_interval_at: the interval of a hold of M steps from b * (1/a) */
static int interval_at(const @P@_step *s, int M, const double *x, double *lo, double *hi)
{
    int t, r;
    double l = -INF_, h = INF_;
    for (t = 0; t < M; ++t) {
        int r0 = t ? s->ends[t - 1] : 0;
        for (r = r0; r < s->ends[t]; ++r) {
            double v = s->b[r] - dotx(s->Gx + r * NX, x);
            if (r < s->seg[2 * t]) {
                double q = v * s->inv_a[r];
                if (q < h) {
                    h = q;
                }
            } else if (r < s->seg[2 * t + 1]) {
                double q = v * s->inv_a[r];
                if (q > l) {
                    l = q;
                }
            } else if (v < 0.0) {
                return 0;
            }
        }
    }
    *lo = l;
    *hi = h;
    return 1;
}

/* the smallest weighted slack min_i (v_i - a_i u) / w_i of the first e rows at u */
static double score1(const @P@_step *s, int e, const double *x, double u0)
{
    int r;
    double m = INF_;
    for (r = 0; r < e; ++r) {
        double v = s->b[r] - dotx(s->Gx + r * NX, x);
        double q = (v - s->Au[r] * u0) / s->w[r];
        m = q < m ? q : m;
    }
    return m;
}

/* solvers.max_slack_point for one input: max t s.t. a_i u + t w_i <= v_i, t <= SLACK_CAP.
 * Bisection on t of the interval {u : a_i u <= v_i - t w_i} (non-empty below t*), then
 * the polish of solvers._polish: the vertex of the two rows ending that interval, solved
 * exactly; the point with the larger recomputed score is returned (as the Python path) */
static int maxslack1(const @P@_step *s, int e, const double *x, double *u0, double *score)
{
    double tlo, thi = SLACK_CAP, mid = 0.5 * (s->ubox_lo + s->ubox_hi), c1, c2;
    int it, r, ih = -1, il = -1;
    tlo = score1(s, e, x, mid);
    if (!finite_(tlo)) {
        return 0;
    }
    for (it = 0; it < 200 && thi - tlo > 1e-15 * (1.0 + (tlo < 0.0 ? -tlo : tlo)); ++it) {
        double t = 0.5 * (tlo + thi), h = INF_, l = -INF_;
        int ok = 1;
        for (r = 0; r < e && ok; ++r) {
            double v = s->b[r] - dotx(s->Gx + r * NX, x) - t * s->w[r];
            double a = s->Au[r];
            if (a > 0.0) {
                h = v / a < h ? v / a : h;
            } else if (a < 0.0) {
                l = v / a > l ? v / a : l;
            } else if (v < 0.0) {
                ok = 0;
            }
        }
        if (ok && l <= h) {
            tlo = t;
        } else {
            thi = t;
        }
    }
    {   /* the interval at tlo and the rows at its ends */
        double h = INF_, l = -INF_;
        for (r = 0; r < e; ++r) {
            double v = s->b[r] - dotx(s->Gx + r * NX, x) - tlo * s->w[r];
            double a = s->Au[r];
            if (a > 0.0 && v / a < h) {
                h = v / a;
                ih = r;
            } else if (a < 0.0 && v / a > l) {
                l = v / a;
                il = r;
            }
        }
        c1 = (finite_(h) && finite_(l)) ? 0.5 * (h + l) : mid;
    }
    *u0 = c1;
    *score = score1(s, e, x, c1);
    if (ih >= 0 && il >= 0) {
        /* a_i u + t w_i = v_i for the two end rows (Cramer) */
        double vi = s->b[ih] - dotx(s->Gx + ih * NX, x), vj = s->b[il] - dotx(s->Gx + il * NX, x);
        double ai = s->Au[ih], aj = s->Au[il], wi = s->w[ih], wj = s->w[il];
        double det = ai * wj - aj * wi;
        if (det != 0.0) {
            double sc;
            c2 = (vi * wj - wi * vj) / det;
            sc = score1(s, e, x, c2);
            if (sc > *score) {
                *u0 = c2;
                *score = sc;
            }
        }
    }
    return 1;
}

/* SelfTriggeredController._boundary_decision: hold 1 with the max-slack input of the first
 * step's rows, accepted if every slack is >= -allow (tube margin) or, without a margin,
 * >= -BOUNDARY (1 + |v|) */
static int boundary1(const @P@_step *s, int k, const double *x, double *u, int *hold,
                     @P@_cert *out)
{
    int e = s->ends[0];
    int r, best = 0;
    double u0, sc, m = INF_;
    if (!maxslack1(s, e, x, &u0, &sc)) {
        return @PU@_NO_INPUT;
    }
    for (r = 0; r < e; ++r) {
        double v = s->b[r] - dotx(s->Gx + r * NX, x);
        double sl = v - s->Au[r] * u0;
        double av = v < 0.0 ? -v : v;
        if (!(sl >= (MARGIN_POS ? -s->allow[r] : -BOUNDARY * (1.0 + av)))) {
            return @PU@_NO_INPUT;
        }
        if (sl < m || (sl == m && s->orig[r] < s->orig[best])) {
            m = sl;
            best = r;
        }
    }
    u[0] = u0;
    *hold = 1;
    set_cert(s, k, 1, best, m, 1, out);
    return @PU@_OK;
}

/* SelfTriggeredController._decide_fused (then _decide_scalar when the check fails).
 * The rows of every step are stored as [upper bounds | lower bounds | u-independent]
 * (seg), so that the scan has no data-dependent branch; minima do not depend on order. */
static int decide_impl(int k, const double *x, double *u, int *hold, @P@_cert *out)
{
    const @P@_step *s = &@P@_steps[k];
    const int T = s->T;
    double ub = INF_, nlb = INF_, hi = INF_, nl = INF_, lo, target = 0.0, u0, smin = 0.0;
    int M = 0, r = 0, t, i, has, fail = 0;
    if (!member(s, x)) {
        return @PU@_OUTSIDE;
    }
    /* running intersection of the intervals of steps 1..M (Proposition 3.2) */
    for (t = 0; t < T && !fail; ++t) {
        const int su = s->seg[2 * t], sl = s->seg[2 * t + 1], e = s->ends[t];
        {   /* two independent minima per group: min is exact, so the order is free and
             * the chains of dependent comparisons are half as long */
            double a0 = ub, a1 = INF_;
            for (; r + 1 < su; r += 2) {
                double w0 = s->c[r] - dotx(s->D + r * NX, x);
                double w1 = s->c[r + 1] - dotx(s->D + (r + 1) * NX, x);
                a0 = w0 < a0 ? w0 : a0;
                a1 = w1 < a1 ? w1 : a1;
            }
            for (; r < su; ++r) {
                double w = s->c[r] - dotx(s->D + r * NX, x);
                a0 = w < a0 ? w : a0;
            }
            ub = a1 < a0 ? a1 : a0;
            a0 = nlb;
            a1 = INF_;
            for (; r + 1 < sl; r += 2) {
                double w0 = s->c[r] - dotx(s->D + r * NX, x);
                double w1 = s->c[r + 1] - dotx(s->D + (r + 1) * NX, x);
                a0 = w0 < a0 ? w0 : a0;
                a1 = w1 < a1 ? w1 : a1;
            }
            for (; r < sl; ++r) {
                double w = s->c[r] - dotx(s->D + r * NX, x);
                a0 = w < a0 ? w : a0;
            }
            nlb = a1 < a0 ? a1 : a0;
        }
        for (; r < e; ++r) {
            /* a violated u-independent row ends the hold before this step */
            fail |= s->b[r] - dotx(s->Gx + r * NX, x) < 0.0;
        }
        if (fail || !(ub + nlb >= 0.0)) {
            break;
        }
        M = t + 1;
        hi = ub;
        nl = nlb;
    }
    if (M == 0) {
        return boundary1(s, k, x, u, hold, out);
    }
    lo = -nl;
    for (;;) {
        has = target_of(s, M, x, &target);
        u0 = choose(lo, hi, has, target);
        i = check(s, M, x, u0, out != NULL, &smin);
        if (i >= 0) {
            break;
        }
        /* rounding admitted a hold the exact rows do not: shorten it (sound) */
        --M;
        if (M == 0) {
            return boundary1(s, k, x, u, hold, out);
        }
        while (!interval_at(s, M, x, &lo, &hi)) {
            /* a u-independent row fails: no input passes the check at this M */
            --M;
            if (M == 0) {
                return boundary1(s, k, x, u, hold, out);
            }
        }
    }
    u[0] = u0;
    *hold = M;
    set_cert(s, k, M, i, smin, 0, out);
    return @PU@_OK;
}
"""

NU2_C = """\
/* ---------------------------------------------------------------- NU = 2: polygons */

typedef struct {
    double p[2]; /* vertex */
    int lab;     /* row of the edge from this vertex to the next (-1: bounding box) */
} vtx;

#define VMAX (@PU@_RMAX + 8)

/* the feasible input set starts as a box strictly larger than the box of U_k */
static int init_box(const @P@_step *s, vtx *P)
{
    double w0 = s->ubox_hi[0] - s->ubox_lo[0], w1 = s->ubox_hi[1] - s->ubox_lo[1];
    double l0 = s->ubox_lo[0] - 1.0 - w0, h0 = s->ubox_hi[0] + 1.0 + w0;
    double l1 = s->ubox_lo[1] - 1.0 - w1, h1 = s->ubox_hi[1] + 1.0 + w1;
    P[0].p[0] = l0; P[0].p[1] = l1; P[0].lab = -1;
    P[1].p[0] = h0; P[1].p[1] = l1; P[1].lab = -1;
    P[2].p[0] = h0; P[2].p[1] = h1; P[2].lab = -1;
    P[3].p[0] = l0; P[3].p[1] = h1; P[3].lab = -1;
    return 4;
}

/* Sutherland-Hodgman clip of the convex polygon P (n vertices) by a'u <= bb, row lab */
static int clip(const vtx *P, int n, vtx *Q, const double *a, double bb, int lab)
{
    int i, m = 0;
    for (i = 0; i < n; ++i) {
        const vtx *A = &P[i];
        const vtx *B = &P[(i + 1) % n];
        double dA = a[0] * A->p[0] + a[1] * A->p[1] - bb;
        double dB = a[0] * B->p[0] + a[1] * B->p[1] - bb;
        int inA = dA <= 0.0, inB = dB <= 0.0;
        if (inA) {
            Q[m++] = *A;
        }
        if (inA != inB) {
            double tt = dA / (dA - dB);
            vtx I;
            I.p[0] = A->p[0] + tt * (B->p[0] - A->p[0]);
            I.p[1] = A->p[1] + tt * (B->p[1] - A->p[1]);
            I.lab = inA ? lab : A->lab;
            Q[m++] = I;
        }
    }
    return m;
}

/* the rows of the first M steps clipped into a polygon (in buf0 or buf1), tightened or not;
 * returns the vertex count (0: empty) and the buffer holding it */
static int polygon(const @P@_step *s, int e, const double *v, int tight, vtx *buf0, vtx *buf1,
                   vtx **res)
{
    vtx *P = buf0, *Q = buf1, *tmp;
    int n = init_box(s, P), r;
    for (r = 0; r < e && n > 0; ++r) {
        const double *a = s->Au + 2 * r;
        double bb = v[r];
        if (a[0] == 0.0 && a[1] == 0.0) {
            if (bb < 0.0) {
                n = 0;
            }
            continue;
        }
        if (tight) {
            bb -= TIGHTEN * (1.0 + (bb < 0.0 ? -bb : bb));
        } else {
            bb += VIOL * (s->rscale[r] + (bb < 0.0 ? -bb : bb));
        }
        n = clip(P, n, Q, a, bb, r);
        tmp = P;
        P = Q;
        Q = tmp;
    }
    *res = P;
    return n;
}

/* the quadratic of the rule: 1/2 u'H u + f'u (solvers.choose_input_small) */
static void rule_qp(const @P@_step *s, int M, const double *x, double H[4], double f[2])
{
#if RULE == 1
    const double *P = s->P + 4 * (M - 1);
    const double *L = s->L + 2 * NX * (M - 1);
    H[0] = 2.0 * P[0]; H[1] = 2.0 * P[1]; H[2] = 2.0 * P[2]; H[3] = 2.0 * P[3];
    f[0] = 2.0 * dotx(L, x);
    f[1] = 2.0 * dotx(L + NX, x);
#else
    (void)s;
    (void)M;
    H[0] = 2.0; H[1] = 0.0; H[2] = 0.0; H[3] = 2.0;
    f[0] = -2.0 * dotx(K_GAIN, x);
    f[1] = -2.0 * dotx(K_GAIN + NX, x);
#endif
}

static double qval(const double H[4], const double f[2], const double *u)
{
    return 0.5 * (u[0] * (H[0] * u[0] + H[1] * u[1]) + u[1] * (H[2] * u[0] + H[3] * u[1]))
           + f[0] * u[0] + f[1] * u[1];
}

/* 2x2 solve M z = r (Cramer); 0 if singular */
static int solve2(double m00, double m01, double m10, double m11, double r0, double r1,
                  double *z)
{
    double det = m00 * m11 - m01 * m10;
    if (det == 0.0 || !finite_(det)) {
        return 0;
    }
    z[0] = (r0 * m11 - m01 * r1) / det;
    z[1] = (m00 * r1 - m10 * r0) / det;
    return 1;
}

static void row_of(const @P@_step *s, const double *v, int lab, double *a, double *bb)
{
    double c = v[lab];
    a[0] = s->Au[2 * lab];
    a[1] = s->Au[2 * lab + 1];
    *bb = c - TIGHTEN * (1.0 + (c < 0.0 ? -c : c));
}

/* argmin of the strictly convex quadratic over the polygon of the tightened rows: the
 * unconstrained minimiser if feasible, else the best of the edge projections (one active
 * row, KKT) and the vertices (two active rows), each solved from its rows, as an active-set
 * QP solver ends */
static int qp_poly(const @P@_step *s, int e, const double *v, const vtx *P, int n,
                   const double H[4], const double f[2], double *u)
{
    double us[2], Hi[4], det, best = INF_, cand[2];
    int i, r, inside = 1, found = 0;
    det = H[0] * H[3] - H[1] * H[2];
    if (!(det > 0.0)) {
        return 0;
    }
    Hi[0] = H[3] / det; Hi[1] = -H[1] / det; Hi[2] = -H[2] / det; Hi[3] = H[0] / det;
    us[0] = -(Hi[0] * f[0] + Hi[1] * f[1]);
    us[1] = -(Hi[2] * f[0] + Hi[3] * f[1]);
    for (r = 0; r < e && inside; ++r) {
        const double *a = s->Au + 2 * r;
        double c = v[r];
        if (a[0] == 0.0 && a[1] == 0.0) {
            continue;
        }
        if (a[0] * us[0] + a[1] * us[1] > c - TIGHTEN * (1.0 + (c < 0.0 ? -c : c))) {
            inside = 0;
        }
    }
    if (inside) {
        u[0] = us[0];
        u[1] = us[1];
        return 1;
    }
    for (i = 0; i < n; ++i) {
        const vtx *A = &P[i];
        const vtx *B = &P[(i + 1) % n];
        const vtx *Z = &P[(i + n - 1) % n];
        double a[2], bb, d0, d1, dd, Ha0, Ha1, aHa, lam, sp, q;
        if (A->lab < 0) {
            continue;
        }
        row_of(s, v, A->lab, a, &bb);
        /* projection onto the line of the edge A -> B: u = us - H^-1 a (a'us - bb)/(a'H^-1 a) */
        Ha0 = Hi[0] * a[0] + Hi[1] * a[1];
        Ha1 = Hi[2] * a[0] + Hi[3] * a[1];
        aHa = a[0] * Ha0 + a[1] * Ha1;
        if (aHa > 0.0) {
            lam = (a[0] * us[0] + a[1] * us[1] - bb) / aHa;
            cand[0] = us[0] - lam * Ha0;
            cand[1] = us[1] - lam * Ha1;
            d0 = B->p[0] - A->p[0];
            d1 = B->p[1] - A->p[1];
            dd = d0 * d0 + d1 * d1;
            if (dd > 0.0 && lam >= 0.0) {
                sp = (d0 * (cand[0] - A->p[0]) + d1 * (cand[1] - A->p[1])) / dd;
                if (sp >= 0.0 && sp <= 1.0) {
                    q = qval(H, f, cand);
                    if (q < best) {
                        best = q;
                        u[0] = cand[0];
                        u[1] = cand[1];
                        found = 1;
                    }
                }
            }
        }
        /* the vertex A: rows of the edges Z -> A and A -> B */
        if (Z->lab >= 0 && Z->lab != A->lab) {
            double a2[2], b2;
            row_of(s, v, Z->lab, a2, &b2);
            if (solve2(a[0], a[1], a2[0], a2[1], bb, b2, cand)) {
                q = qval(H, f, cand);
                if (q < best) {
                    best = q;
                    u[0] = cand[0];
                    u[1] = cand[1];
                    found = 1;
                }
            }
        } else {
            q = qval(H, f, A->p);
            if (q < best) {
                best = q;
                u[0] = A->p[0];
                u[1] = A->p[1];
                found = 1;
            }
        }
    }
    return found;
}

/* Chebyshev centre of the polygon (the "max-margin" fallback of choose_input_small):
 * max t s.t. a_i'u + |a_i| t <= b_i over the polygon's edge rows (the other rows are
 * redundant), by enumerating the vertices of the 3-variable LP; a degenerate polygon (a
 * point or a segment) gives the mean of its vertices */
static double norm2_(double a0, double a1)
{
    /* |a| without libm: Newton on the square root, from above (a few steps suffice) */
    double q = a0 * a0 + a1 * a1, r;
    int it;
    if (q == 0.0) {
        return 0.0;
    }
    r = (a0 < 0.0 ? -a0 : a0) + (a1 < 0.0 ? -a1 : a1);
    for (it = 0; it < 60; ++it) {
        double nr = 0.5 * (r + q / r);
        if (!(nr < r)) {
            break;
        }
        r = nr;
    }
    return r;
}

static double det3(double A[3][3])
{
    return A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1])
         - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0])
         + A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
}

static int cheb_poly(const @P@_step *s, const double *v, const vtx *P, int n, double *u)
{
    int i, j, l, c, found = 0;
    double bt = -INF_;
    for (i = 0; i < n; ++i) {
        for (j = i + 1; j < n; ++j) {
            for (l = j + 1; l < n; ++l) {
                int li[3], ok = 1;
                double A3[3][3], r3[3], z[3], det;
                li[0] = P[i].lab; li[1] = P[j].lab; li[2] = P[l].lab;
                if (li[0] < 0 || li[1] < 0 || li[2] < 0) {
                    continue;
                }
                for (c = 0; c < 3; ++c) {
                    A3[c][0] = s->Au[2 * li[c]];
                    A3[c][1] = s->Au[2 * li[c] + 1];
                    A3[c][2] = norm2_(A3[c][0], A3[c][1]);
                    r3[c] = v[li[c]];
                }
                det = A3[0][0] * (A3[1][1] * A3[2][2] - A3[1][2] * A3[2][1])
                    - A3[0][1] * (A3[1][0] * A3[2][2] - A3[1][2] * A3[2][0])
                    + A3[0][2] * (A3[1][0] * A3[2][1] - A3[1][1] * A3[2][0]);
                if (det == 0.0 || !finite_(det)) {
                    continue;
                }
                for (c = 0; c < 3; ++c) {
                    double Mc[3][3];
                    int p, q;
                    for (p = 0; p < 3; ++p) {
                        for (q = 0; q < 3; ++q) {
                            Mc[p][q] = (q == c) ? r3[p] : A3[p][q];
                        }
                    }
                    z[c] = (Mc[0][0] * (Mc[1][1] * Mc[2][2] - Mc[1][2] * Mc[2][1])
                            - Mc[0][1] * (Mc[1][0] * Mc[2][2] - Mc[1][2] * Mc[2][0])
                            + Mc[0][2] * (Mc[1][0] * Mc[2][1] - Mc[1][1] * Mc[2][0])) / det;
                }
                if (!(z[2] > bt)) {
                    continue;
                }
                for (c = 0; c < n && ok; ++c) {
                    int lc = P[c].lab;
                    double a0, a1, sc;
                    if (lc < 0) {
                        continue;
                    }
                    a0 = s->Au[2 * lc];
                    a1 = s->Au[2 * lc + 1];
                    sc = v[lc] < 0.0 ? -v[lc] : v[lc];
                    double lhs = a0 * z[0] + a1 * z[1] + norm2_(a0, a1) * z[2];
                    if (lhs > v[lc] + 1e-12 * (1.0 + sc)) {
                        ok = 0;
                    }
                }
                if (ok) {
                    bt = z[2];
                    u[0] = z[0];
                    u[1] = z[1];
                    found = 1;
                }
            }
        }
    }
    if (!found && n > 0) {
        u[0] = 0.0;
        u[1] = 0.0;
        for (i = 0; i < n; ++i) {
            u[0] += P[i].p[0];
            u[1] += P[i].p[1];
        }
        u[0] /= (double)n;
        u[1] /= (double)n;
        found = 1;
    }
    return found;
}

/* exact check of the rows of the first e rows at u; index of the first smallest slack, or
 * -1 - index when a row fails */
static int check2(const @P@_step *s, int e, const double *v, const double *u, double *smin)
{
    int r, best = 0, ok = 1;
    double m = INF_;
    for (r = 0; r < e; ++r) {
        double sl = v[r] - (s->Au[2 * r] * u[0] + s->Au[2 * r + 1] * u[1]);
        if (!(sl >= -s->allow[r])) {
            ok = 0;
        }
        if (sl < m) {
            m = sl;
            best = r;
        }
    }
    *smin = m;
    return ok ? best : -1 - best;
}

/* the live rows (a != 0) at u, without tolerance (the `A @ u <= bb` test of the rules) */
static int live_ok(const @P@_step *s, int e, const double *v, const double *u)
{
    int r;
    for (r = 0; r < e; ++r) {
        const double *a = s->Au + 2 * r;
        if (a[0] == 0.0 && a[1] == 0.0) {
            continue;
        }
        if (!(a[0] * u[0] + a[1] * u[1] <= v[r])) {
            return 0;
        }
    }
    return 1;
}

/* the first vertex of the polygon, solved exactly from the rows of its two edges, that
 * passes the exact check (sets of width ~0, where every rule returns that point) */
static int vertex_point(const @P@_step *s, int e, const double *v, const vtx *P, int n,
                        double *u, int *idx, double *smin)
{
    int i;
    for (i = 0; i < n; ++i) {
        int l1 = P[i].lab, l0 = P[(i + n - 1) % n].lab;
        if (l0 < 0 || l1 < 0 || l0 == l1) {
            continue;
        }
        if (solve2(s->Au[2 * l1], s->Au[2 * l1 + 1], s->Au[2 * l0], s->Au[2 * l0 + 1], v[l1],
                   v[l0], u)) {
            *idx = check2(s, e, v, u, smin);
            if (*idx >= 0) {
                return 1;
            }
        }
    }
    return 0;
}

/* the smallest weighted slack min_i (v_i - a_i'u) / w_i of the first e rows at u */
static double score2(const @P@_step *s, int e, const double *v, const double *u)
{
    int r;
    double m = INF_;
    for (r = 0; r < e; ++r) {
        double q = (v[r] - (s->Au[2 * r] * u[0] + s->Au[2 * r + 1] * u[1])) / s->w[r];
        m = q < m ? q : m;
    }
    return m;
}

/* the polygon {u : a_i'u <= v_i - t w_i, i < e}; vertex count (0: empty) */
static int poly_at(const @P@_step *s, int e, const double *v, double t, vtx *buf0, vtx *buf1,
                   vtx **res)
{
    vtx *P = buf0, *Q = buf1, *tmp;
    int n = init_box(s, P), r;
    for (r = 0; r < e && n > 0; ++r) {
        const double *a = s->Au + 2 * r;
        double bb = v[r] - t * s->w[r];
        if (a[0] == 0.0 && a[1] == 0.0) {
            if (bb < 0.0) {
                n = 0;
            }
            continue;
        }
        n = clip(P, n, Q, a, bb, r);
        tmp = P;
        P = Q;
        Q = tmp;
    }
    *res = P;
    return n;
}

/* solvers.max_slack_point for two inputs: max t s.t. a_i'u + t w_i <= v_i, t <= SLACK_CAP.
 * Bisection on t of the polygon of the shifted rows (non-empty below t*), then the polish
 * of solvers._polish: the vertices (u, t) of triples of the polygon's edge rows, solved
 * exactly; the candidate with the best recomputed score wins (as the Python path) */
static int maxslack2(const @P@_step *s, int e, const double *v, vtx *buf0, vtx *buf1,
                     double *u, double *score)
{
    double c[2], tlo, thi = SLACK_CAP;
    int it, n, i, j, l, q;
    vtx *P;
    c[0] = 0.5 * (s->ubox_lo[0] + s->ubox_hi[0]);
    c[1] = 0.5 * (s->ubox_lo[1] + s->ubox_hi[1]);
    tlo = score2(s, e, v, c);
    if (!finite_(tlo)) {
        return 0;
    }
    for (it = 0; it < 200 && thi - tlo > 1e-15 * (1.0 + (tlo < 0.0 ? -tlo : tlo)); ++it) {
        double t = 0.5 * (tlo + thi);
        if (poly_at(s, e, v, t, buf0, buf1, &P) > 0) {
            tlo = t;
        } else {
            thi = t;
        }
    }
    n = poly_at(s, e, v, tlo, buf0, buf1, &P);
    u[0] = c[0];
    u[1] = c[1];
    *score = tlo > -INF_ ? score2(s, e, v, c) : -INF_;
    if (n > 0) {
        double m[2] = {0.0, 0.0}, sc;
        for (i = 0; i < n; ++i) {
            m[0] += P[i].p[0];
            m[1] += P[i].p[1];
        }
        m[0] /= (double)n;
        m[1] /= (double)n;
        sc = score2(s, e, v, m);
        if (sc > *score) {
            *score = sc;
            u[0] = m[0];
            u[1] = m[1];
        }
    }
    for (i = 0; i < n; ++i) {
        for (j = i + 1; j < n; ++j) {
            for (l = j + 1; l < n; ++l) {
                int li[3];
                double A3[3][3], r3[3], z[3], det, sc;
                li[0] = P[i].lab; li[1] = P[j].lab; li[2] = P[l].lab;
                if (li[0] < 0 || li[1] < 0 || li[2] < 0) {
                    continue;
                }
                for (q = 0; q < 3; ++q) {
                    A3[q][0] = s->Au[2 * li[q]];
                    A3[q][1] = s->Au[2 * li[q] + 1];
                    A3[q][2] = s->w[li[q]];
                    r3[q] = v[li[q]];
                }
                det = det3(A3);
                if (det == 0.0 || !finite_(det)) {
                    continue;
                }
                for (q = 0; q < 3; ++q) {
                    double Mc[3][3];
                    int a, b;
                    for (a = 0; a < 3; ++a) {
                        for (b = 0; b < 3; ++b) {
                            Mc[a][b] = (b == q) ? r3[a] : A3[a][b];
                        }
                    }
                    z[q] = det3(Mc) / det;
                }
                sc = score2(s, e, v, z);
                if (sc > *score) {
                    *score = sc;
                    u[0] = z[0];
                    u[1] = z[1];
                }
            }
        }
    }
    return 1;
}

/* the acceptance test (SelfTriggeredController._accepts): every slack of the first e rows
 * >= -allow; the index of the first smallest slack, or -1 - index when a row fails */
static int accept2(const @P@_step *s, int e, const double *v, const double *u, double *smin)
{
    return check2(s, e, v, u, smin);
}

/* SelfTriggeredController._boundary_decision for two inputs: hold 1 with the max-slack
 * input of the first step's rows, accepted if every slack is >= -allow (tube margin) or,
 * without a margin, >= -BOUNDARY (1 + |v|) */
static int boundary2(const @P@_step *s, int k, const double *v, vtx *buf0, vtx *buf1,
                     double *u, int *hold, @P@_cert *out)
{
    int e = s->ends[0], i, best = 0;
    double sc, m = INF_;
    if (!maxslack2(s, e, v, buf0, buf1, u, &sc)) {
        return @PU@_NO_INPUT;
    }
    for (i = 0; i < e; ++i) {
        double sl = v[i] - (s->Au[2 * i] * u[0] + s->Au[2 * i + 1] * u[1]);
        double av = v[i] < 0.0 ? -v[i] : v[i];
        if (!(sl >= (MARGIN_POS ? -s->allow[i] : -BOUNDARY * (1.0 + av)))) {
            return @PU@_NO_INPUT;
        }
        if (sl < m) {
            m = sl;
            best = i;
        }
    }
    *hold = 1;
    set_cert(s, k, 1, best, m, 1, out);
    return @PU@_OK;
}

/* SelfTriggeredController._decide_general with the small kernel (solver "exact", NU = 2):
 * the hold is the largest M with a non-empty polygon of the rows of steps 1..M; the input
 * is the rule's QP point on the tightened rows, else the Chebyshev centre; a point failing
 * the exact check shortens the hold (as _select) */
static int decide_impl(int k, const double *x, double *u, int *hold, @P@_cert *out)
{
    const @P@_step *s = &@P@_steps[k];
    const int T = s->T;
    double v[@PU@_RMAX];
    vtx buf0[VMAX], buf1[VMAX];
    vtx *P = buf0, *Q = buf1, *tmp;
    int M = 0, r = 0, t, n, e, i;
    double H[4], f[2], uu[2], smin;
    if (!member(s, x)) {
        return @PU@_OUTSIDE;
    }
    n = init_box(s, P);
    for (t = 0; t < T && n > 0; ++t) {
        int end = s->ends[t];
        for (; r < end; ++r) {
            const double *a = s->Au + 2 * r;
            v[r] = s->b[r] - dotx(s->Gx + r * NX, x);
            if (n == 0) {
                continue;
            }
            if (a[0] == 0.0 && a[1] == 0.0) {
                if (v[r] < 0.0) {
                    n = 0;
                }
                continue;
            }
            /* the kernel's feasibility: violations up to VIOL (row scale + |b|) */
            n = clip(P, n, Q, a, v[r] + VIOL * (s->rscale[r] + (v[r] < 0.0 ? -v[r] : v[r])), r);
            tmp = P;
            P = Q;
            Q = tmp;
        }
        if (n > 0) {
            M = t + 1;
        }
    }
    if (M == 0) {
        return boundary2(s, k, v, buf0, buf1, u, hold, out);
    }
    for (; M >= 1; --M) {
        vtx *poly;
        double sc;
        int got = 0;
        e = s->ends[M - 1];
        rule_qp(s, M, x, H, f);
        /* the rule's QP on the tightened rows if it satisfies the live rows, else the
         * Chebyshev centre (choose_input_small / choose_input) */
        n = polygon(s, e, v, 1, buf0, buf1, &poly);
        if (n > 0 && qp_poly(s, e, v, poly, n, H, f, uu) && live_ok(s, e, v, uu)) {
            got = 1;
        } else {
            n = polygon(s, e, v, 0, buf0, buf1, &poly);
            got = n > 0 && cheb_poly(s, v, poly, n, uu);
        }
        if (got) {
            i = accept2(s, e, v, uu, &smin);
            if (i >= 0) {
                break;
            }
        }
        /* the max-slack point (SelfTriggeredController._select) */
        if (maxslack2(s, e, v, buf0, buf1, uu, &sc)) {
            i = accept2(s, e, v, uu, &smin);
            if (i >= 0) {
                break;
            }
        }
        /* a degenerate set (a point): its vertices solved from their two rows */
        n = polygon(s, e, v, 0, buf0, buf1, &poly);
        if (n > 0 && vertex_point(s, e, v, poly, n, uu, &i, &smin)) {
            break;
        }
    }
    if (M == 0) {
        return boundary2(s, k, v, buf0, buf1, u, hold, out);
    }
    u[0] = uu[0];
    u[1] = uu[1];
    *hold = M;
    set_cert(s, k, M, i, smin, 0, out);
    return @PU@_OK;
}
"""

ENTRY_C = """\
/* ---------------------------------------------------------------- entry points */

int @P@_decide_cert(int k, const double x[@PU@_NX], double u[@PU@_NU], int *hold,
                    @P@_cert *out)
{
    int j;
    if (x == NULL || u == NULL || hold == NULL) {
        return @PU@_NULL_ARG;
    }
    if (k < 0 || k >= N_STEPS) {
        return @PU@_BAD_K;
    }
    for (j = 0; j < NX; ++j) {
        if (!finite_(x[j])) {
            return @PU@_NONFINITE;
        }
    }
    return decide_impl(k, x, u, hold, out);
}

int @P@_decide(int k, const double x[@PU@_NX], double u[@PU@_NU], int *hold)
{
    return @P@_decide_cert(k, x, u, hold, NULL);
}

int @P@_hold_batch(int k, int n, const double *xs, int *holds)
{
    int i, bad = 0;
    if (xs == NULL || holds == NULL) {
        return -@PU@_NULL_ARG;
    }
    if (k < 0 || k >= N_STEPS) {
        return -@PU@_BAD_K;
    }
    for (i = 0; i < n; ++i) {
        double u[NU];
        int h = 0;
        int st = @P@_decide_cert(k, xs + (size_t)i * NX, u, &h, NULL);
        if (st == @PU@_OK) {
            holds[i] = h;
        } else {
            holds[i] = -st;
            ++bad;
        }
    }
    return bad;
}
"""

MAIN_TEMPLATE = """\
@BANNER@
/* Example and self-check: decides at the reference states computed by the Python
 * controller and compares status, hold and input. Exit code 0 iff all match. */
#include <stdio.h>

#include "@P@.h"

#define N_REF @NREF@
#define U_TOL 1e-12

static const int ref_k[N_REF] = {@REF_K@};
static const double ref_x[N_REF][@PU@_NX] = {@REF_X@};
static const int ref_status[N_REF] = {@REF_STATUS@};
static const int ref_hold[N_REF] = {@REF_HOLD@};
static const double ref_u[N_REF][@PU@_NU] = {@REF_U@};

int main(void)
{
    int i, j, bad = 0;
    for (i = 0; i < N_REF; ++i) {
        double u[@PU@_NU];
        int hold = 0, st, ok;
        @P@_cert cert;
        for (j = 0; j < @PU@_NU; ++j) {
            u[j] = 0.0;
        }
        st = @P@_decide_cert(ref_k[i], ref_x[i], u, &hold, &cert);
        ok = st == ref_status[i];
        if (ok && st == @PU@_OK) {
            ok = hold == ref_hold[i];
            for (j = 0; j < @PU@_NU; ++j) {
                double d = u[j] - ref_u[i][j];
                double m = ref_u[i][j] < 0.0 ? -ref_u[i][j] : ref_u[i][j];
                if (d < 0.0) {
                    d = -d;
                }
                if (!(d <= U_TOL * (1.0 + m))) {
                    ok = 0;
                }
            }
        }
        printf("k=%d status=%d hold=%d u0=%.17g %s\\n", ref_k[i], st, hold, u[0],
               ok ? "ok" : "MISMATCH");
        if (!ok) {
            ++bad;
        }
    }
    printf("%d of %d reference decisions match\\n", N_REF - bad, N_REF);
    return bad == 0 ? 0 : 1;
}
"""

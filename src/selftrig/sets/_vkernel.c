/* Compiled kernel of selftrig.sets._lines3.vertices_3d (issue #16).
 *
 * The reference (the specification) is the numpy function vertices_3d in _lines3.py;
 * this file follows it step by step on the same input record (A (m, 3) unit rows, b (m),
 * tol_abs) so that tests/sets/test_lines3.py can hold the two together. The argument,
 * the guards and the error bounds are documented there. Only the C99 standard library
 * and the CPython buffer protocol are used (no numpy headers).
 *
 * lines3(A, b, tol_abs, out) -> k >= 4 vertices written row-major into out (a writable
 * float64 buffer of at least 3 * cap doubles, cap = out's length / 3), or a negative
 * code: the route declines (the caller takes another one).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define PAIR_SIN_MIN 1e-3
#define TRIPLE_DET_MIN 1e-6
#define MAX_ROWS 40
#define FEAS 1e-10
#define ACTIVE 1e-9
#define SEPARATION 1e-9
#define EPS 2.220446049250313e-16

/* decline codes (the numpy reference returns None at the same guards) */
enum {
    D_SHAPE = -1, D_PARALLEL = -2, D_NOPAIR = -3, D_OPEN = -4, D_EMPTY = -5,
    D_FLAT = -6, D_UNBOUNDED = -7, D_GRAY = -8, D_SOLVE = -9, D_MERGE = -10,
    D_FEW = -11, D_CLOSE = -12, D_MEMORY = -13, D_CAP = -14
};

/* the rows of _lines3._SPAN (normalised at start-up) */
static double SPAN[4][3] = {
    {0.7548776662466927, 0.5698402909980532, 0.3249197148222245},
    {-0.6142187183617301, 0.2294715473547196, 0.7550386386893212},
    {0.1137683706826373, -0.9309617316424612, 0.3469788018212316},
    {-0.2544273185676000, 0.1316499339302884, -0.9580892513451770}};

/* the 3-subsets of the directions and their inverses (module initialisation) */
static const int SPAN_TRIPLES[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
static double SPAN_INV[4][3][3];

/* max/min of two non-NaN numbers (fmax/fmin are library calls without -ffast-math, a
 * sixth of the run time; the inputs are finite: the Python callers validate them) */
static inline double mx(double a, double b) { return a > b ? a : b; }
static inline double mn(double a, double b) { return a < b ? a : b; }

static void cross(const double *u, const double *v, double *w) {
    w[0] = u[1] * v[2] - u[2] * v[1];
    w[1] = u[2] * v[0] - u[0] * v[2];
    w[2] = u[0] * v[1] - u[1] * v[0];
}

static double dot3(const double *u, const double *v) {
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

typedef struct {
    double x[3];
    uint64_t key;
    long order; /* (row l, pair k) position in the reference's candidate order */
} Cand;

typedef struct { /* one clipped line */
    int i, j;
    double C[3], s, al, be, err, t_lo, t_hi, hi_plus, lo_minus;
} Line;

static int cmp_cand(const void *pa, const void *pb) {
    const Cand *a = (const Cand *)pa, *b = (const Cand *)pb;
    if (a->key != b->key) return a->key < b->key ? -1 : 1;
    return a->order < b->order ? -1 : (a->order > b->order);
}

/* slack of row l at the line's point p = al a_i + be a_j, and det(a_i, a_j, a_l) */
static inline void row_on_line(const double *A, const double *b, const double *G, int m,
                        const Line *L, int l, double *R, double *det) {
    *R = b[l] - G[l * m + L->i] * L->al - G[l * m + L->j] * L->be;
    *det = dot3(A + 3 * l, L->C);
}

/* an upper bound of |x| on {x : SPAN x <= h}: the largest corner, x 1.01 */
static double radius(const double h[4]) {
    double r = 0.0;
    for (int t = 0; t < 4; t++) {
        double x[3] = {0.0, 0.0, 0.0};
        for (int a = 0; a < 3; a++)
            for (int c = 0; c < 3; c++) x[a] += SPAN_INV[t][a][c] * h[SPAN_TRIPLES[t][c]];
        r = mx(r, sqrt(dot3(x, x)));
    }
    return 1.01 * r;
}

/* three skipped rows pairwise possibly active at one point (see the reference) */
static int parallel_triangle(const double *A, const double *b, int m,
                             const unsigned char *skip, const double h[4], double bmax) {
    double rad = radius(h);
    unsigned char co[MAX_ROWS * MAX_ROWS];
    memset(co, 0, sizeof co);
    int any = 0;
    for (int i = 0; i < m; i++)
        for (int j = i + 1; j < m; j++) {
            if (!skip[i * m + j]) continue;
            double c = dot3(A + 3 * i, A + 3 * j);
            double near = sqrt(mx(2.0 + 2.0 * c, 0.0));
            if (c > 0.0 || b[i] + b[j] <= near * rad * (1.0 + 1e-6) + 1e-12 * (1.0 + bmax)) {
                co[i * m + j] = co[j * m + i] = 1;
                any++;
            }
        }
    if (any < 3) return 0;
    for (int i = 0; i < m; i++)
        for (int j = i + 1; j < m; j++) {
            if (!co[i * m + j]) continue;
            for (int l = 0; l < m; l++)
                if (co[i * m + l] && co[j * m + l]) return 1;
        }
    return 0;
}

static long run(const double *A, const double *b, int m, double tol_abs, double *out,
                long cap) {
    if (m < 4 || m > MAX_ROWS) return D_SHAPE;
    double bmax = 0.0;
    for (int l = 0; l < m; l++) bmax = mx(bmax, fabs(b[l]));
    double G[MAX_ROWS * MAX_ROWS];
    for (int l = 0; l < m; l++)
        for (int r = 0; r < m; r++) G[l * m + r] = dot3(A + 3 * l, A + 3 * r);
    /* skipped (nearly parallel) pairs: no three rows pairwise skipped */
    unsigned char skip[MAX_ROWS * MAX_ROWS];
    memset(skip, 0, sizeof skip);
    int npair = 0;
    Line *lines = (Line *)malloc(sizeof(Line) * (size_t)(m * (m - 1) / 2));
    if (!lines) return D_MEMORY;
    for (int i = 0; i < m; i++)
        for (int j = i + 1; j < m; j++) {
            double C[3];
            cross(A + 3 * i, A + 3 * j, C);
            double s2 = dot3(C, C);
            if (!(s2 >= PAIR_SIN_MIN * PAIR_SIN_MIN)) {
                skip[i * m + j] = skip[j * m + i] = 1;
                continue;
            }
            Line *L = &lines[npair++];
            L->i = i;
            L->j = j;
            memcpy(L->C, C, sizeof C);
            L->s = sqrt(s2);
            double c = G[i * m + j];
            L->al = (b[i] - c * b[j]) / s2;
            L->be = (b[j] - c * b[i]) / s2;
        }
    if (npair == 0) { free(lines); return D_NOPAIR; }
    /* pass 1: every row on every line (one division each), kept for pass 2 */
    size_t nm = (size_t)npair * (size_t)m;
    double *RAT = (double *)malloc(sizeof(double) * nm * 3);
    unsigned char *live = (unsigned char *)calloc((size_t)npair, 1);
    if (!RAT || !live) { free(RAT); free(live); free(lines); return D_MEMORY; }
    double *WIN = RAT + nm, *DET = RAT + 2 * nm; /* window / det, row-major (k, l) */
    int any_live = 0;
    for (int k = 0; k < npair; k++) {
        Line *L = &lines[k];
        double *rat = RAT + (size_t)k * m, *win = WIN + (size_t)k * m, *dt = DET + (size_t)k * m;
        double t_hi = INFINITY, t_lo = -INFINITY, res = 0.0;
        for (int l = 0; l < m; l++) {
            double R, det;
            row_on_line(A, b, G, m, L, l, &R, &det);
            if (l == L->i || l == L->j) {
                res += fabs(R);
                dt[l] = NAN;
                rat[l] = R;  /* the slack, for the flat-row test */
                win[l] = 0.0;
                continue;
            }
            dt[l] = det;
            /* ratio = R / N with N = det / s; flat rows keep the slack R instead */
            if (fabs(det) >= TRIPLE_DET_MIN) {
                double q = L->s / det;
                rat[l] = R * q;
                win[l] = fabs(q); /* times err below */
                if (det > 0) t_hi = mn(t_hi, rat[l]); else t_lo = mx(t_lo, rat[l]);
            } else {
                rat[l] = R;
                win[l] = 0.0;
            }
        }
        if (!(isfinite(t_hi) && isfinite(t_lo))) { free(RAT); free(live); free(lines); return D_OPEN; }
        double inv_s = 1.0 / L->s;
        double pn = 1.5 * (fabs(L->al) + fabs(L->be));
        double T = mx(fabs(t_hi), fabs(t_lo));
        L->err = 4.0 * ((2.0 * res + 6.0 * EPS * (bmax + pn)) * inv_s
                        + T * (4.0 * EPS * inv_s + 3.0 * EPS) + 3.0 * EPS * (bmax + pn + T));
        L->t_lo = t_lo;
        L->t_hi = t_hi;
        double hp = INFINITY, lm = -INFINITY;
        for (int l = 0; l < m; l++) {
            double det = dt[l];
            if (!(fabs(det) >= TRIPLE_DET_MIN)) continue;
            win[l] *= L->err;
            if (det > 0) hp = mn(hp, rat[l] + win[l]); else lm = mx(lm, rat[l] - win[l]);
        }
        L->hi_plus = hp;
        L->lo_minus = lm;
        live[k] = lm <= hp;
        any_live |= live[k];
    }
    if (!any_live) { free(RAT); free(live); free(lines); return D_EMPTY; }
    /* flat rows must stay clear of a live segment (or cut it all: the line misses) */
    for (int k = 0; k < npair; k++) {
        if (!live[k]) continue;
        Line *L = &lines[k];
        const double *rat = RAT + (size_t)k * m, *dt = DET + (size_t)k * m;
        double inv_s = 1.0 / L->s;
        double wk = L->err * (L->s / TRIPLE_DET_MIN);
        int cut = 0;
        for (int l = 0; l < m; l++) {
            double det = dt[l];
            if (!(fabs(det) < TRIPLE_DET_MIN)) continue; /* steep, or own (NaN) */
            double N = det * inv_s, R = rat[l];
            double thr = L->err + fabs(N) * 2.0 * wk;
            double lo = R - N * L->t_lo, hi = R - N * L->t_hi;
            int clear = lo > thr && hi > thr, c = lo < -thr && hi < -thr;
            if (!(clear || c)) { free(RAT); free(live); free(lines); return D_FLAT; }
            cut |= c;
        }
        if (cut) live[k] = 2; /* the line misses the set */
    }
    any_live = 0;
    for (int k = 0; k < npair; k++) {
        if (live[k] == 2) live[k] = 0;
        any_live |= live[k];
    }
    if (!any_live) { free(RAT); free(live); free(lines); return D_EMPTY; }
    /* pass 2, rows outer and pairs inner (the reference's order): every tie row of a
     * live line gives a candidate triple, solved by Cramer's rule */
    long ncand = 0, capc = 8L * m;
    Cand *cand = (Cand *)malloc(sizeof(Cand) * (size_t)capc);
    if (!cand) { free(RAT); free(live); free(lines); return D_MEMORY; }
    int covered[4] = {0, 0, 0, 0};
    double h[4] = {INFINITY, INFINITY, INFINITY, INFINITY};
    int gray = 0;
    /* a triple is solved once (from its first pair in this order): the later copies
     * solve the same rows, so they add no vertex */
    unsigned char *seen = (unsigned char *)calloc((size_t)m * m * m, 1);
    if (!seen) { free(cand); free(RAT); free(live); free(lines); return D_MEMORY; }
    double xerr_good = 0.0, scale = 1.0 + bmax;
    for (int l = 0; l < m; l++) {
        for (int k = 0; k < npair; k++) {
            if (!live[k]) continue;
            size_t at = (size_t)k * m + l;
            double det = DET[at];
            if (!(fabs(det) >= TRIPLE_DET_MIN)) continue;
            Line *L = &lines[k];
            double ratio = RAT[at], W = WIN[at];
            int tie = det > 0 ? ratio - W <= L->hi_plus : ratio + W >= L->lo_minus;
            if (!tie) continue;
            int i = L->i, j = L->j;
            {
                int lo = l < i ? l : i, hi = l > j ? l : j, mid = i + j + l - lo - hi;
                unsigned char *sn = &seen[((size_t)lo * m + mid) * m + hi];
                if (*sn) continue;
                *sn = 1;
            }
            double Cjl[3], Cli[3], x[3];
            cross(A + 3 * j, A + 3 * l, Cjl);
            cross(A + 3 * l, A + 3 * i, Cli);
            for (int c = 0; c < 3; c++)
                x[c] = (b[i] * Cjl[c] + b[j] * Cli[c] + b[l] * L->C[c]) / det;
            double xerr = 1.01 * EPS * (5.0 * (fabs(b[i]) + fabs(b[j]) + fabs(b[l]))
                                        + 7.0 * mx(mx(fabs(x[0]), fabs(x[1])), fabs(x[2])))
                          / fabs(det);
            /* Farkas: lambda = M^{-T} c for each spanning direction */
            double sg = (det > 0 ? 1.0 : -1.0) / fabs(det);
            for (int d = 0; d < 4; d++) {
                double l1 = dot3(Cjl, SPAN[d]) * sg, l2 = dot3(Cli, SPAN[d]) * sg,
                       l3 = dot3(L->C, SPAN[d]) * sg;
                double mg = 1e-12 * (1.0 + mx(mx(fabs(l1), fabs(l2)), fabs(l3)));
                if (l1 > mg && l2 > mg && l3 > mg) {
                    covered[d] = 1;
                    double lb = l1 * b[i] + l2 * b[j] + l3 * b[l];
                    double lab = l1 * fabs(b[i]) + l2 * fabs(b[j]) + l3 * fabs(b[l]);
                    h[d] = mn(h[d], lb + 1e-9 * (1.0 + lab));
                }
            }
            /* feasibility, signature */
            int good = 1, maybe = 1;
            uint64_t key = 0;
            double slackmax = 4.0 * EPS * (bmax + 1.0);
            for (int r = 0; r < m; r++) {
                double Rc = dot3(x, A + 3 * r) - b[r];
                double lim = FEAS * (1.0 + fabs(b[r]));
                if (!(Rc <= lim)) good = 0;
                if (!(Rc <= lim + (xerr + slackmax))) maybe = 0;
                if (Rc >= -ACTIVE * scale) key |= (uint64_t)1 << r;
            }
            if (!good) {
                if (maybe) gray = 1;
                continue;
            }
            xerr_good = mx(xerr_good, xerr);
            if (ncand == capc) {
                capc *= 2;
                Cand *grown = (Cand *)realloc(cand, sizeof(Cand) * (size_t)capc);
                if (!grown) { free(seen); free(cand); free(RAT); free(live); free(lines); return D_MEMORY; }
                cand = grown;
            }
            Cand *q = &cand[ncand++];
            memcpy(q->x, x, sizeof x);
            q->key = key;
            q->order = (long)l * npair + k;
        }
    }
    free(seen);
    free(RAT);
    free(lines);
    free(live);
    long code = 0;
    if (!(covered[0] && covered[1] && covered[2] && covered[3])) code = D_UNBOUNDED;
    else if (parallel_triangle(A, b, m, skip, h, bmax)) code = D_PARALLEL;
    else if (ncand == 0) code = D_EMPTY;
    else if (gray) code = D_GRAY;
    else if (!(xerr_good <= 0.5 * tol_abs)) code = D_SOLVE;
    if (code) { free(cand); return code; }
    /* one point per signature (the first in the reference's order), sorted by key */
    qsort(cand, (size_t)ncand, sizeof(Cand), cmp_cand);
    long nv = 0;
    for (long a = 0; a < ncand;) {
        long e = a + 1;
        while (e < ncand && cand[e].key == cand[a].key) e++;
        for (long r = a + 1; r < e; r++)
            for (int c = 0; c < 3; c++)
                if (!(fabs(cand[r].x[c] - cand[a].x[c]) <= 1e-11 * scale)) {
                    free(cand);
                    return D_MERGE;
                }
        if (nv == cap) { free(cand); return D_CAP; }
        memcpy(out + 3 * nv, cand[a].x, 3 * sizeof(double));
        nv++;
        a = e;
    }
    free(cand);
    if (nv < 4) return D_FEW;
    for (long p = 0; p < nv; p++)
        for (long q = p + 1; q < nv; q++) {
            double g = 0.0;
            for (int c = 0; c < 3; c++) g = mx(g, fabs(out[3 * p + c] - out[3 * q + c]));
            if (!(g >= SEPARATION * scale)) return D_CLOSE;
        }
    return nv;
}

static PyObject *lines3(PyObject *self, PyObject *args) {
    Py_buffer Ab, bb, ob;
    double tol_abs;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*y*dw*", &Ab, &bb, &tol_abs, &ob)) return NULL;
    long m = (long)(bb.len / (Py_ssize_t)sizeof(double));
    long code;
    if (Ab.len != (Py_ssize_t)(3 * m * sizeof(double)) || ob.len % (3 * sizeof(double))) {
        code = D_SHAPE;
    } else {
        long cap = (long)(ob.len / (Py_ssize_t)(3 * sizeof(double)));
        code = run((const double *)Ab.buf, (const double *)bb.buf, (int)m, tol_abs,
                   (double *)ob.buf, cap);
    }
    PyBuffer_Release(&Ab);
    PyBuffer_Release(&bb);
    PyBuffer_Release(&ob);
    return PyLong_FromLong(code);
}

/* ------------------------------------------------------------------------------------
 * sum3: the compiled kernel of selftrig.sets._sum3.sum_3d (the numpy function is the
 * specification; same steps, same order). Facets and edges of each operand from the
 * vertex-row incidence, candidate normals (facet rows and edge-pair cross products),
 * the face test, parallel merging, supports rounded outward, the vertices of the sum.
 */
#define INCIDENT 1e-9
#define PARALLEL 1e-9

typedef struct {
    int nf, ne;
    const double *F[256]; /* facet rows (pointers into A) */
    int lo[1024], hi[1024];
} Faces;

static int faces(const double *A, int m, const double *V, int k, Faces *out) {
    if (m > 256 || k > 256) return -1;
    unsigned char *inc = (unsigned char *)malloc((size_t)k * 256);
    if (!inc) return -1;
    double h[256];
    for (int j = 0; j < m; j++) {
        double top = -INFINITY;
        for (int i = 0; i < k; i++) top = mx(top, dot3(V + 3 * i, A + 3 * j));
        h[j] = top;
    }
    int fidx[256];
    out->nf = 0;
    for (int j = 0; j < m; j++) {
        int cnt = 0;
        double t = h[j] - INCIDENT * (1.0 + fabs(h[j]));
        for (int i = 0; i < k; i++) {
            inc[i * 256 + j] = dot3(V + 3 * i, A + 3 * j) >= t;
            cnt += inc[i * 256 + j];
        }
        if (cnt >= 3) {
            fidx[out->nf] = j;
            out->F[out->nf++] = A + 3 * j;
        }
    }
    if (out->nf == 0) { free(inc); return -1; }
    out->ne = 0;
    for (int u = 0; u < k; u++)
        for (int v = u + 1; v < k; v++) {
            int c = 0;
            for (int f = 0; f < out->nf && c < 2; f++)
                c += inc[u * 256 + fidx[f]] && inc[v * 256 + fidx[f]];
            if (c >= 2) {
                if (out->ne == 1024) { free(inc); return -1; }
                out->lo[out->ne] = u;
                out->hi[out->ne++] = v;
            }
        }
    free(inc);
    return 0;
}

static long run_sum3(const double *A1, int m1, const double *V1, int k1, const double *A2,
                     int m2, const double *V2, int k2, double *G, long capG, double *g,
                     double *W, long capW, long *nW) {
    Faces *f1 = (Faces *)malloc(sizeof(Faces)), *f2 = (Faces *)malloc(sizeof(Faces));
    long code = 0;
    if (!f1 || !f2) { free(f1); free(f2); return D_MEMORY; }
    if (faces(A1, m1, V1, k1, f1) || faces(A2, m2, V2, k2, f2)) { code = D_SHAPE; goto done; }
    long nG = 0;
    for (int f = 0; f < f1->nf; f++) {
        if (nG == capG) { code = D_CAP; goto done; }
        memcpy(G + 3 * nG++, f1->F[f], 3 * sizeof(double));
    }
    for (int f = 0; f < f2->nf; f++) {
        if (nG == capG) { code = D_CAP; goto done; }
        memcpy(G + 3 * nG++, f2->F[f], 3 * sizeof(double));
    }
    /* edge pairs: both sides from one pass over the vertices, written + side first and
     * then - side (the reference's concatenation order) */
    {
        long npairs = (long)f1->ne * f2->ne;
        double *nrm = (double *)malloc(sizeof(double) * 3 * (size_t)(npairs > 0 ? npairs : 1));
        unsigned char *pass = (unsigned char *)calloc((size_t)(npairs > 0 ? npairs : 1), 1);
        if (!nrm || !pass) { free(nrm); free(pass); code = D_MEMORY; goto done; }
        for (int a = 0; a < f1->ne; a++) {
            double D1[3], D2[3], C[3];
            for (int c = 0; c < 3; c++) D1[c] = V1[3 * f1->hi[a] + c] - V1[3 * f1->lo[a] + c];
            double d1 = sqrt(dot3(D1, D1));
            for (int e = 0; e < f2->ne; e++) {
                long q = (long)a * f2->ne + e;
                for (int c = 0; c < 3; c++) D2[c] = V2[3 * f2->hi[e] + c] - V2[3 * f2->lo[e] + c];
                cross(D1, D2, C);
                double cn = sqrt(dot3(C, C));
                if (!(cn > PARALLEL * (d1 * sqrt(dot3(D2, D2))))) continue;
                double *n = nrm + 3 * q;
                for (int c = 0; c < 3; c++) n[c] = C[c] / cn;
                double hi1 = -INFINITY, lo1 = INFINITY, hi2 = -INFINITY, lo2 = INFINITY;
                for (int i = 0; i < k1; i++) {
                    double v = dot3(V1 + 3 * i, n);
                    hi1 = mx(hi1, v);
                    lo1 = mn(lo1, v);
                }
                for (int i = 0; i < k2; i++) {
                    double v = dot3(V2 + 3 * i, n);
                    hi2 = mx(hi2, v);
                    lo2 = mn(lo2, v);
                }
                double p1 = dot3(V1 + 3 * f1->lo[a], n), r1 = dot3(V1 + 3 * f1->hi[a], n);
                double p2 = dot3(V2 + 3 * f2->lo[e], n), r2 = dot3(V2 + 3 * f2->hi[e], n);
                for (int side = 0; side < 2; side++) {
                    double h1 = side == 0 ? hi1 : lo1, h2 = side == 0 ? hi2 : lo2;
                    double t1 = INCIDENT * (1.0 + fabs(h1)), t2 = INCIDENT * (1.0 + fabs(h2));
                    if (fabs(p1 - h1) <= t1 && fabs(r1 - h1) <= t1 && fabs(p2 - h2) <= t2
                        && fabs(r2 - h2) <= t2)
                        pass[q] |= (unsigned char)(1 << side);
                }
            }
        }
        for (int side = 0; side < 2 && !code; side++) {
            double sg = side == 0 ? 1.0 : -1.0;
            for (long q = 0; q < npairs; q++) {
                if (!(pass[q] & (1 << side))) continue;
                if (nG == capG) { code = D_CAP; break; }
                for (int c = 0; c < 3; c++) G[3 * nG + c] = sg * nrm[3 * q + c];
                nG++;
            }
        }
        free(nrm);
        free(pass);
        if (code) goto done;
    }
    /* merge parallel rows: first of each rounded key, then pairwise dots */
    {
        long w = 0;
        double *key = (double *)malloc(sizeof(double) * 3 * (size_t)(nG > 0 ? nG : 1));
        if (!key) { code = D_MEMORY; goto done; }
        for (long j = 0; j < 3 * nG; j++) key[j] = nearbyint(G[j] * 1e9);
        for (long j = 0; j < nG; j++) {
            int dup = 0;
            for (long i = 0; i < w && !dup; i++)
                dup = key[3 * i] == key[3 * j] && key[3 * i + 1] == key[3 * j + 1]
                      && key[3 * i + 2] == key[3 * j + 2];
            if (!dup) {
                if (w != j) {
                    memmove(G + 3 * w, G + 3 * j, 3 * sizeof(double));
                    memmove(key + 3 * w, key + 3 * j, 3 * sizeof(double));
                }
                w++;
            }
        }
        free(key);
        long w2 = 0;
        /* a row is dropped when an earlier kept-by-key row is within 1e-12 */
        unsigned char *drop = (unsigned char *)calloc((size_t)(w > 0 ? w : 1), 1);
        if (!drop) { code = D_MEMORY; goto done; }
        for (long j = 0; j < w; j++)
            for (long i = 0; i < j; i++)
                if (dot3(G + 3 * i, G + 3 * j) >= 1.0 - 1e-12) { drop[j] = 1; break; }
        for (long j = 0; j < w; j++)
            if (!drop[j]) {
                if (w2 != j) memmove(G + 3 * w2, G + 3 * j, 3 * sizeof(double));
                w2++;
            }
        free(drop);
        nG = w2;
    }
    double vmax1 = 0.0, vmax2 = 0.0;
    for (int i = 0; i < 3 * k1; i++) vmax1 = mx(vmax1, fabs(V1[i]));
    for (int i = 0; i < 3 * k2; i++) vmax2 = mx(vmax2, fabs(V2[i]));
    double pad = 4.0 * EPS * (2.0 + vmax1 + vmax2);
    for (long f = 0; f < nG; f++) {
        double h1 = -INFINITY, h2 = -INFINITY;
        for (int i = 0; i < k1; i++) h1 = mx(h1, dot3(V1 + 3 * i, G + 3 * f));
        for (int i = 0; i < k2; i++) h2 = mx(h2, dot3(V2 + 3 * i, G + 3 * f));
        g[f] = h1 + h2 + pad;
    }
    /* vertices: pairwise sums on >= 3 planes, then near-duplicates dropped */
    long nw = 0;
    double wmax = 0.0;
    for (int i = 0; i < k1; i++)
        for (int j = 0; j < k2; j++) {
            double P[3];
            for (int c = 0; c < 3; c++) P[c] = V1[3 * i + c] + V2[3 * j + c];
            int cnt = 0;
            for (long f = 0; f < nG && cnt < 3; f++)
                cnt += g[f] - dot3(P, G + 3 * f) <= 4.0 * INCIDENT * (1.0 + fabs(g[f]));
            if (cnt < 3) continue;
            if (nw == capW) { code = D_CAP; goto done; }
            memcpy(W + 3 * nw++, P, sizeof P);
            for (int c = 0; c < 3; c++) wmax = mx(wmax, fabs(P[c]));
        }
    if (nw < 4) { code = D_FEW; goto done; }
    {
        double tol = 1e-9 * (1.0 + wmax);
        long w = 0;
        unsigned char *dup = (unsigned char *)calloc((size_t)nw, 1);
        if (!dup) { code = D_MEMORY; goto done; }
        for (long j = 0; j < nw; j++)
            for (long i = 0; i < j; i++) {
                double d = 0.0;
                for (int c = 0; c < 3; c++) d = mx(d, fabs(W[3 * i + c] - W[3 * j + c]));
                if (d <= tol) { dup[j] = 1; break; }
            }
        for (long j = 0; j < nw; j++)
            if (!dup[j]) {
                if (w != j) memmove(W + 3 * w, W + 3 * j, 3 * sizeof(double));
                w++;
            }
        free(dup);
        nw = w;
    }
    /* every vertex inside every row, every row carrying three vertices */
    for (long f = 0; f < nG; f++) {
        int cnt = 0;
        for (long i = 0; i < nw; i++) {
            double r = g[f] - dot3(W + 3 * i, G + 3 * f);
            if (!(r >= -pad - 1e-12)) { code = D_GRAY; goto done; }
            cnt += r <= 4.0 * INCIDENT * (1.0 + fabs(g[f]));
        }
        if (cnt < 3) { code = D_CLOSE; goto done; }
    }
    *nW = nw;
    code = nG;
done:
    free(f1);
    free(f2);
    return code;
}

static PyObject *sum3(PyObject *self, PyObject *args) {
    Py_buffer A1, V1, A2, V2, G, g, W;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*y*y*y*w*w*w*", &A1, &V1, &A2, &V2, &G, &g, &W)) return NULL;
    long code = D_SHAPE, nW = 0;
    Py_ssize_t row = 3 * (Py_ssize_t)sizeof(double);
    if (A1.len % row == 0 && V1.len % row == 0 && A2.len % row == 0 && V2.len % row == 0
        && G.len % row == 0 && W.len % row == 0 && g.len * 3 == G.len)
        code = run_sum3((const double *)A1.buf, (int)(A1.len / row), (const double *)V1.buf,
                        (int)(V1.len / row), (const double *)A2.buf, (int)(A2.len / row),
                        (const double *)V2.buf, (int)(V2.len / row), (double *)G.buf,
                        (long)(G.len / row), (double *)g.buf, (double *)W.buf,
                        (long)(W.len / row), &nW);
    PyBuffer_Release(&A1); PyBuffer_Release(&V1); PyBuffer_Release(&A2);
    PyBuffer_Release(&V2); PyBuffer_Release(&G); PyBuffer_Release(&g); PyBuffer_Release(&W);
    return Py_BuildValue("(ll)", code, nW);
}

/* ------------------------------------------------------------------------------------
 * radial: the compiled kernel of selftrig.sets._hv.radial_certificate (the numpy
 * function is the specification; same tests in the same order). V (k, n), A (m, n)
 * unit rows, b (m); returns 1 when proven, 0 when the proof does not apply.
 */
#define INC_ACTIVE 1e-9
#define SIGN_DET 1e-8
#define RMAX_N 8

static double det_lu(double *M, int n) { /* M (n x n) row-major, destroyed */
    double d = 1.0;
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++)
            if (fabs(M[r * n + c]) > fabs(M[p * n + c])) p = r;
        if (M[p * n + c] == 0.0) return 0.0;
        if (p != c) {
            for (int q = 0; q < n; q++) {
                double t = M[c * n + q];
                M[c * n + q] = M[p * n + q];
                M[p * n + q] = t;
            }
            d = -d;
        }
        d *= M[c * n + c];
        for (int r = c + 1; r < n; r++) {
            double f = M[r * n + c] / M[c * n + c];
            for (int q = c + 1; q < n; q++) M[r * n + q] -= f * M[c * n + q];
        }
    }
    return d;
}

static int cmp_u64(const void *pa, const void *pb) {
    uint64_t a = *(const uint64_t *)pa, b = *(const uint64_t *)pb;
    return (a > b) - (a < b);
}

/* R = V A' - b (k x m, row-major), max |b| and max |V|: the largest residual */
static double residuals(const double *V, int k, const double *A, int m, int n,
                        const double *b, double *R, double *bmax, double *vmax) {
    double rmax = -INFINITY;
    *bmax = 0.0;
    *vmax = 0.0;
    for (int j = 0; j < m; j++) *bmax = mx(*bmax, fabs(b[j]));
    for (int i = 0; i < k * n; i++) *vmax = mx(*vmax, fabs(V[i]));
    for (int i = 0; i < k; i++)
        for (int j = 0; j < m; j++) {
            double r = 0.0;
            for (int c = 0; c < n; c++) r += V[i * n + c] * A[j * n + c];
            R[(size_t)i * m + j] = r - b[j];
            rmax = mx(rmax, R[(size_t)i * m + j]);
        }
    return rmax;
}

static int run_radial(const double *V, int k, const double *A, int m, int n,
                      const double *b, double tol_abs, double window) {
    if (n < 2 || n > RMAX_N || k <= n || m <= n) return 0;
    int ok = 0;
    double *R = (double *)malloc(sizeof(double) * (size_t)k * m);
    int *F = (int *)malloc(sizeof(int) * (size_t)m * n);
    int *rows = (int *)malloc(sizeof(int) * (size_t)m);
    double *D = (double *)malloc(sizeof(double) * (size_t)m);
    double *Y = (double *)malloc(sizeof(double) * (size_t)k * n);
    if (!R || !F || !rows || !D || !Y) goto out;
    double bmax, vmax;
    if (!(residuals(V, k, A, m, n, b, R, &bmax, &vmax) <= 1e-10)) goto out;
    double thr = -window * (1.0 + bmax);
    int f = 0;
    for (int j = 0; j < m; j++) {
        int cnt = 0;
        for (int i = 0; i < k; i++) cnt += thr <= R[(size_t)i * m + j];
        if (cnt != n) continue;
        int q = 0;
        for (int i = 0; i < k; i++)
            if (thr <= R[(size_t)i * m + j]) F[f * n + q++] = i;
        rows[f++] = j;
    }
    if (f <= n) goto out;
    double mean[RMAX_N] = {0};
    for (int i = 0; i < k; i++)
        for (int c = 0; c < n; c++) mean[c] += V[i * n + c];
    for (int c = 0; c < n; c++) mean[c] *= 1.0 / k;
    double ymax = 0.0;
    for (int i = 0; i < k; i++)
        for (int c = 0; c < n; c++) {
            Y[i * n + c] = V[i * n + c] - mean[c];
            ymax = mx(ymax, fabs(Y[i * n + c]));
        }
    double dmin = INFINITY, smin = INFINITY;
    for (int q = 0; q < f; q++) {
        double sum = 0.0;
        for (int i = 0; i < k; i++) sum += R[(size_t)i * m + rows[q]];
        D[q] = sum * (-1.0 / k);
        dmin = mn(dmin, D[q]);
        for (int p = 0; p < n; p++) smin = mn(smin, R[(size_t)F[q * n + p] * m + rows[q]]);
    }
    double rv = sqrt((double)n) * ymax;
    double delta = mx(-smin, 0.0) + 1e-15 * (1.0 + bmax + n * vmax);
    double dlo = dmin - delta;
    if (!(dlo > delta)) goto out;
    double eta = delta / (dlo - delta);
    if (!(eta * rv <= 0.5 * tol_abs)) goto out;
    /* oriented simplices with a known sign, every point in one, faces paired */
    double rvn = pow(rv, n);
    int nk = 0;
    int *sgn = (int *)malloc(sizeof(int) * (size_t)f);
    unsigned char *seen = (unsigned char *)calloc((size_t)k, 1);
    uint64_t *code = (uint64_t *)malloc(sizeof(uint64_t) * (size_t)f * n);
    if (!sgn || !seen || !code) { free(sgn); free(seen); free(code); goto out; }
    for (int q = 0; q < f; q++) {
        double M[RMAX_N * RMAX_N];
        for (int p = 0; p < n; p++)
            for (int c = 0; c < n; c++) M[p * n + c] = Y[F[q * n + p] * n + c];
        double d = det_lu(M, n);
        if (!(fabs(d) >= SIGN_DET * rvn)) continue;
        if (nk != q) memcpy(F + nk * n, F + q * n, sizeof(int) * (size_t)n);
        sgn[nk++] = d > 0 ? 1 : -1;
    }
    if (nk <= n) { free(sgn); free(seen); free(code); goto out; }
    for (int q = 0; q < nk * n; q++) seen[F[q]] = 1;
    int all = 1;
    for (int i = 0; i < k; i++) all &= seen[i];
    /* a face (the simplex without entry p) in digits of base k; overflow declines */
    if (!all || (n - 1) * log2((double)(k > 2 ? k : 2)) > 62) {
        free(sgn); free(seen); free(code);
        goto out;
    }
    long nc = 0;
    for (int q = 0; q < nk; q++)
        for (int p = 0; p < n; p++) {
            uint64_t key = 0, w = 1;
            for (int c = 0; c < n; c++) {
                if (c == p) continue;
                key += (uint64_t)F[q * n + c] * w;
                w *= (uint64_t)k;
            }
            int s = sgn[q] * ((p % 2) ? -1 : 1);
            code[nc++] = 2 * key + (s > 0);
        }
    qsort(code, (size_t)nc, sizeof(uint64_t), cmp_u64);
    ok = nc % 2 == 0;
    for (long q = 0; ok && q < nc; q += 2) ok = (code[q + 1] ^ 1) == code[q];
    free(sgn); free(seen); free(code);
out:
    free(R); free(F); free(rows); free(D); free(Y);
    return ok;
}

typedef int (*CertificateRun)(const double *, int, const double *, int, int, const double *,
                              double, double);

/* (V, A, b, n, tol_abs) -> bool: the buffer parsing shared by the two certificates */
static PyObject *certificate_call(PyObject *args, CertificateRun run, int nmax) {
    Py_buffer Vb, Ab, bb;
    int n;
    double tol_abs, window = INC_ACTIVE;
    if (!PyArg_ParseTuple(args, "y*y*y*id|d", &Vb, &Ab, &bb, &n, &tol_abs, &window))
        return NULL;
    int ok = 0;
    Py_ssize_t row = (Py_ssize_t)n * (Py_ssize_t)sizeof(double);
    if (n >= 1 && n <= nmax && Vb.len % row == 0 && Ab.len % row == 0
        && bb.len * n == Ab.len)
        ok = run((const double *)Vb.buf, (int)(Vb.len / row), (const double *)Ab.buf,
                 (int)(Ab.len / row), n, (const double *)bb.buf, tol_abs, window);
    PyBuffer_Release(&Vb); PyBuffer_Release(&Ab); PyBuffer_Release(&bb);
    return PyBool_FromLong(ok);
}

static PyObject *radial(PyObject *self, PyObject *args) {
    (void)self;
    return certificate_call(args, run_radial, RMAX_N);
}

/* ------------------------------------------------------------------------------------
 * basic: candidate vertices of a small {A x <= b} (any n <= RMAX_N) as the feasible
 * solutions of every n-row subsystem with no pivot below 1e-9 (LU, partial pivoting),
 * merged within 1e-9 (1 + |b|). Only candidates: the caller proves the list complete
 * (radial certificate) or discards it. Returns the count or a negative code.
 */
static long run_basic(const double *A, const double *b, int m, int n, double *out,
                      long cap) {
    if (n < 2 || n > RMAX_N || m <= n) return D_SHAPE;
    int idx[RMAX_N];
    for (int c = 0; c < n; c++) idx[c] = c;
    double bmax = 0.0;
    for (int j = 0; j < m; j++) bmax = mx(bmax, fabs(b[j]));
    double merge = 1e-9 * (1.0 + bmax);
    long k = 0;
    for (;;) {
        double M[RMAX_N * RMAX_N], x[RMAX_N];
        for (int r = 0; r < n; r++) {
            for (int c = 0; c < n; c++) M[r * n + c] = A[idx[r] * n + c];
            x[r] = b[idx[r]];
        }
        int ok = 1;
        for (int c = 0; c < n && ok; c++) { /* LU with partial pivoting, then solve */
            int p = c;
            for (int r = c + 1; r < n; r++)
                if (fabs(M[r * n + c]) > fabs(M[p * n + c])) p = r;
            if (!(fabs(M[p * n + c]) >= 1e-9)) { ok = 0; break; }
            if (p != c) {
                for (int q = 0; q < n; q++) {
                    double t = M[c * n + q]; M[c * n + q] = M[p * n + q]; M[p * n + q] = t;
                }
                double t = x[c]; x[c] = x[p]; x[p] = t;
            }
            for (int r = c + 1; r < n; r++) {
                double f = M[r * n + c] / M[c * n + c];
                for (int q = c + 1; q < n; q++) M[r * n + q] -= f * M[c * n + q];
                x[r] -= f * x[c];
            }
        }
        if (ok) {
            for (int c = n - 1; c >= 0; c--) {
                double t = x[c];
                for (int q = c + 1; q < n; q++) t -= M[c * n + q] * x[q];
                x[c] = t / M[c * n + c];
            }
            for (int j = 0; j < m && ok; j++) {
                double r = -b[j];
                for (int c = 0; c < n; c++) r += A[j * n + c] * x[c];
                ok = r <= 1e-10 * (1.0 + fabs(b[j]));
            }
        }
        if (ok) {
            int dup = 0;
            for (long q = 0; q < k && !dup; q++) {
                double d = 0.0;
                for (int c = 0; c < n; c++) d = mx(d, fabs(out[q * n + c] - x[c]));
                dup = d <= merge;
            }
            if (!dup) {
                if (k == cap) return D_CAP;
                memcpy(out + k * n, x, sizeof(double) * (size_t)n);
                k++;
            }
        }
        /* next combination */
        int c = n - 1;
        while (c >= 0 && idx[c] == m - n + c) c--;
        if (c < 0) break;
        idx[c]++;
        for (int q = c + 1; q < n; q++) idx[q] = idx[q - 1] + 1;
    }
    return k;
}

static PyObject *basic(PyObject *self, PyObject *args) {
    Py_buffer Ab, bb, ob;
    int n;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*y*iw*", &Ab, &bb, &n, &ob)) return NULL;
    long code = D_SHAPE;
    Py_ssize_t row = (Py_ssize_t)n * (Py_ssize_t)sizeof(double);
    if (n >= 1 && Ab.len % row == 0 && bb.len * n == Ab.len && ob.len % row == 0)
        code = run_basic((const double *)Ab.buf, (const double *)bb.buf, (int)(Ab.len / row),
                         n, (double *)ob.buf, (long)(ob.len / row));
    PyBuffer_Release(&Ab); PyBuffer_Release(&bb); PyBuffer_Release(&ob);
    return PyLong_FromLong(code);
}

/* ------------------------------------------------------------------------------------
 * polygon: selftrig.sets._hv.polygon_of_halfplanes (the specification), the whole
 * routine: the optimistic path (every row an edge: rows sorted by angle, then
 * _polygon_certify's proof), then the rows sorted by (angle, b, index), near-parallel
 * rows merged to the tightest, the proof on the merged rows, the gap test, the deque
 * sweep and the proof on its rows. Same formulas in the same order as the Python, so the
 * vertices are bit-identical and every decision is the same (tests/sets/
 * test_polygon_kernel.py). Returns the vertex count (V, order written), 0 where the
 * Python returns None, or -1 when the kernel does not take the input (more than
 * POLY_MAX rows, a non-finite entry, bad buffers): the caller then runs the Python.
 */
#define POLYGON_SIN_MIN 1e-7
#define POLY_MAX 256
#define POLY_OPTIMISTIC 64 /* the Python tries the two early proofs only up to 64 rows */
static const double PI = 3.141592653589793; /* math.pi, the double nearest pi */

static const double *g_ang; /* qsort keys (the GIL serialises the calls) */
static const double *g_b;

static int cmp_ang(const void *pa, const void *pb) {
    int a = *(const int *)pa, b = *(const int *)pb;
    if (g_ang[a] != g_ang[b]) return g_ang[a] < g_ang[b] ? -1 : 1;
    return (a > b) - (a < b); /* stable, as Python's sort */
}

static int cmp_ang_b(const void *pa, const void *pb) { /* the Python's tuple order */
    int a = *(const int *)pa, b = *(const int *)pb;
    if (g_ang[a] != g_ang[b]) return g_ang[a] < g_ang[b] ? -1 : 1;
    if (g_b[a] != g_b[b]) return g_b[a] < g_b[b] ? -1 : 1;
    return (a > b) - (a < b);
}

/* _polygon_certify on the k kept rows (ax, ay, bb in increasing angle order) against all
 * m rows (A, b): 1 with the k vertices in V, else 0. */
static int polygon_certify(const double *ax, const double *ay, const double *bb, int k,
                           const double *A, const double *b, int m, double bmin_abs,
                           double *V) {
    double bmax = 0.0;
    for (int j = 0; j < k; j++) bmax = mx(bmax, fabs(bb[j]));
    double min_len = 1e-12 * (1.0 + bmax);
    double x1 = ax[k - 1], y1 = ay[k - 1], c1 = bb[k - 1], x2 = ax[0], y2 = ay[0], c2 = bb[0];
    double sn = x1 * y2 - y1 * x2;
    if (sn < POLYGON_SIN_MIN) return 0;
    double xl = (c1 * y2 - c2 * y1) / sn, yl = (x1 * c2 - x2 * c1) / sn;
    double x0 = xl, y0 = yl;
    x1 = ax[0]; y1 = ay[0]; c1 = bb[0];
    for (int j = 1; j < k; j++) {
        x2 = ax[j]; y2 = ay[j]; c2 = bb[j];
        sn = x1 * y2 - y1 * x2;
        if (sn < POLYGON_SIN_MIN) return 0;
        double x = (c1 * y2 - c2 * y1) / sn, y = (x1 * c2 - x2 * c1) / sn;
        if (!((y - y0) * x1 - (x - x0) * y1 > min_len)) return 0;
        V[2 * (j - 1)] = x;
        V[2 * (j - 1) + 1] = y;
        x0 = x; y0 = y; x1 = x2; y1 = y2; c1 = c2;
    }
    if (!((yl - y0) * x1 - (xl - x0) * y1 > min_len)) return 0;
    V[2 * (k - 1)] = xl;
    V[2 * (k - 1) + 1] = yl;
    double worst = -INFINITY;
    for (int j = 0; j < k; j++)
        for (int i = 0; i < m; i++)
            worst = mx(worst, V[2 * j] * A[2 * i] + V[2 * j + 1] * A[2 * i + 1] - b[i]);
    return worst <= 1e-10 * (1.0 + bmin_abs);
}

/* the kept rows idx[0..k) gathered into ax, ay, bb */
static void gather_rows(const double *A, const double *b, const int *idx, int k, double *ax,
                        double *ay, double *bb) {
    for (int j = 0; j < k; j++) {
        ax[j] = A[2 * idx[j]];
        ay[j] = A[2 * idx[j] + 1];
        bb[j] = b[idx[j]];
    }
}

static int polygon_success(const int *idx, int k, int64_t *order) {
    for (int j = 0; j < k; j++) order[j] = idx[j];
    return k;
}

/* the meet of lines i and j (the Python's meet): 0 when nearly parallel (|det| < 1e-14) */
static int meet(const double *ax, const double *ay, const double *bb, int i, int j,
                double *p) {
    double det = ax[i] * ay[j] - ay[i] * ax[j];
    if (fabs(det) < 1e-14) return 0;
    p[0] = (bb[i] * ay[j] - bb[j] * ay[i]) / det;
    p[1] = (ax[i] * bb[j] - ax[j] * bb[i]) / det;
    return 1;
}

static long run_polygon(const double *A, const double *b, int m, double *V, int64_t *order) {
    if (m > POLY_MAX) return -1;
    for (int i = 0; i < 2 * m; i++)
        if (!isfinite(A[i])) return -1;
    for (int i = 0; i < m; i++)
        if (!isfinite(b[i])) return -1;
    if (m < 3) return 0;
    double ang[POLY_MAX], ax[POLY_MAX], ay[POLY_MAX], bb[POLY_MAX];
    int idx[POLY_MAX];
    double babs_max = 0.0, bmin_abs = INFINITY;
    for (int i = 0; i < m; i++) {
        ang[i] = atan2(A[2 * i + 1], A[2 * i]);
        idx[i] = i;
        babs_max = mx(babs_max, fabs(b[i]));
        bmin_abs = mn(bmin_abs, fabs(b[i]));
    }
    g_ang = ang;
    g_b = b;
    if (m <= POLY_OPTIMISTIC) { /* optimistic: every row an edge, sorted by angle alone */
        qsort(idx, (size_t)m, sizeof(int), cmp_ang);
        gather_rows(A, b, idx, m, ax, ay, bb);
        if (polygon_certify(ax, ay, bb, m, A, b, m, bmin_abs, V))
            return polygon_success(idx, m, order);
        for (int i = 0; i < m; i++) idx[i] = i;
    }
    qsort(idx, (size_t)m, sizeof(int), cmp_ang_b);
    double sa[POLY_MAX];
    int k = m;
    for (int j = 0; j < m; j++) sa[j] = ang[idx[j]];
    double dmin = INFINITY;
    for (int j = 1; j < m; j++) dmin = mn(dmin, sa[j] - sa[j - 1]);
    if (dmin <= 1e-12) { /* (nearly) parallel rows: the first, tightest of each direction */
        double last = -10.0;
        k = 0;
        for (int j = 0; j < m; j++)
            if (sa[j] - last > 1e-12) {
                idx[k] = idx[j];
                sa[k++] = sa[j];
                last = sa[j];
            }
        if (k < 3) return 0;
        if (k <= POLY_OPTIMISTIC) {
            gather_rows(A, b, idx, k, ax, ay, bb);
            if (polygon_certify(ax, ay, bb, k, A, b, m, bmin_abs, V))
                return polygon_success(idx, k, order);
        }
    }
    gather_rows(A, b, idx, k, ax, ay, bb);
    double gap = -INFINITY;
    for (int j = 1; j < k; j++) gap = mx(gap, sa[j] - sa[j - 1]);
    if (mx(gap, sa[0] + 2.0 * PI - sa[k - 1]) >= PI - 1e-9) return 0;
    double eps_in = 1e-13 * (1.0 + babs_max);
    int dq[POLY_MAX], lo = 0, hi = 0; /* the deque dq[lo..hi) */
    double p[2];
    for (int r = 0; r < k; r++) {
        while (hi - lo >= 2) {
            if (!meet(ax, ay, bb, dq[hi - 2], dq[hi - 1], p)) return 0;
            if (!(ax[r] * p[0] + ay[r] * p[1] >= bb[r] - eps_in)) break;
            hi--;
        }
        while (hi - lo >= 2) {
            if (!meet(ax, ay, bb, dq[lo], dq[lo + 1], p)) return 0;
            if (!(ax[r] * p[0] + ay[r] * p[1] >= bb[r] - eps_in)) break;
            lo++;
        }
        dq[hi++] = r;
    }
    while (hi - lo >= 3) {
        if (!meet(ax, ay, bb, dq[hi - 2], dq[hi - 1], p)) return 0;
        int f = dq[lo];
        if (!(ax[f] * p[0] + ay[f] * p[1] >= bb[f] - eps_in)) break;
        hi--;
    }
    while (hi - lo >= 3) {
        if (!meet(ax, ay, bb, dq[lo], dq[lo + 1], p)) return 0;
        int l = dq[hi - 1];
        if (!(ax[l] * p[0] + ay[l] * p[1] >= bb[l] - eps_in)) break;
        lo++;
    }
    int kk = hi - lo;
    if (kk < 3) return 0;
    double kx[POLY_MAX], ky[POLY_MAX], kb[POLY_MAX];
    int rows[POLY_MAX];
    for (int j = 0; j < kk; j++) {
        int r = dq[lo + j];
        kx[j] = ax[r]; ky[j] = ay[r]; kb[j] = bb[r];
        rows[j] = idx[r];
    }
    if (!polygon_certify(kx, ky, kb, kk, A, b, m, bmin_abs, V)) return 0;
    return polygon_success(rows, kk, order);
}

static PyObject *polygon(PyObject *self, PyObject *args) {
    Py_buffer Ab, bb, Vb, ob;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*y*w*w*", &Ab, &bb, &Vb, &ob)) return NULL;
    long m = (long)(bb.len / (Py_ssize_t)sizeof(double)), code = -1;
    if (Ab.len == (Py_ssize_t)(2 * m * sizeof(double)) && Vb.len == Ab.len
        && ob.len == (Py_ssize_t)(m * sizeof(int64_t)))
        code = run_polygon((const double *)Ab.buf, (const double *)bb.buf, (int)m,
                           (double *)Vb.buf, (int64_t *)ob.buf);
    PyBuffer_Release(&Ab); PyBuffer_Release(&bb); PyBuffer_Release(&Vb); PyBuffer_Release(&ob);
    return PyLong_FromLong(code);
}

/* unit_rows(A, b, n, zero) -> True when every row of the (m, n) float64 buffer A has a
 * norm above zero, and the norms and the scaled b are finite: then A and b are divided
 * in place by
 * the norms; else False and nothing is written (the caller takes the exact tests of
 * normalise_rows). The norm is the square root of the squares summed in column order,
 * as _redundancy.row_norms sums them; sqrt and the divisions are correctly rounded, so
 * the result is the reference's bit for bit (polytope._unit_rows_numpy;
 * tests/sets/test_unit_rows_kernel.py). Compiled without FP contraction (-std=c99). */
static double row_norm(const double *a, int n) {
    double s = 0.0;
    for (int j = 0; j < n; j++) s += a[j] * a[j];
    return sqrt(s);
}

static PyObject *unit_rows(PyObject *self, PyObject *args) {
    Py_buffer Ab, bb;
    int n, ok = 0;
    double zero;
    (void)self;
    if (!PyArg_ParseTuple(args, "w*w*id", &Ab, &bb, &n, &zero)) return NULL;
    Py_ssize_t m = bb.len / (Py_ssize_t)sizeof(double);
    if (n >= 1 && bb.len == m * (Py_ssize_t)sizeof(double)
        && Ab.len == m * n * (Py_ssize_t)sizeof(double)) {
        double *A = (double *)Ab.buf, *b = (double *)bb.buf;
        ok = 1;
        for (Py_ssize_t i = 0; i < m && ok; i++) {
            double r = row_norm(A + i * n, n);
            if (!(r > zero && isfinite(r) && isfinite(b[i] / r))) ok = 0;
        }
        for (Py_ssize_t i = 0; i < m && ok; i++) { /* the same norms, recomputed */
            double r = row_norm(A + i * n, n);
            for (int j = 0; j < n; j++) A[i * n + j] /= r;
            b[i] /= r;
        }
    }
    PyBuffer_Release(&Ab);
    PyBuffer_Release(&bb);
    return PyBool_FromLong(ok);
}

/* ------------------------------------------------------------------------------------
 * Helpers of the edge walk (walk, below): LU with partial pivoting, small dot products and
 * row sets, and the walk to the first vertex (n ray shots along c projected off the rows
 * hit; selftrig.sets._pivot._first_vertex).
 */
#define PIV_DIM 8
#define PIV_INTERIOR 1e-9
#define PIV_CONDITION 1e-6
#define PIV_ACTIVE 1e-9
#define WALK_TANGENT 1e-12

/* LU with partial pivoting of the n x n row-major M in place; the determinant */
static double lu_factor(double *M, int n, int *perm) {
    double det = 1.0;
    for (int i = 0; i < n; i++) perm[i] = i;
    for (int k = 0; k < n; k++) {
        int p = k;
        for (int i = k + 1; i < n; i++)
            if (fabs(M[i * n + k]) > fabs(M[p * n + k])) p = i;
        if (M[p * n + k] == 0.0) return 0.0;
        if (p != k) {
            for (int j = 0; j < n; j++) {
                double t = M[k * n + j]; M[k * n + j] = M[p * n + j]; M[p * n + j] = t;
            }
            int t = perm[k]; perm[k] = perm[p]; perm[p] = t;
            det = -det;
        }
        det *= M[k * n + k];
        for (int i = k + 1; i < n; i++) {
            double f = M[i * n + k] / M[k * n + k];
            M[i * n + k] = f;
            for (int j = k + 1; j < n; j++) M[i * n + j] -= f * M[k * n + j];
        }
    }
    return det;
}

static void lu_solve(const double *M, const int *perm, int n, const double *rhs, double *x) {
    double y[PIV_DIM];
    for (int i = 0; i < n; i++) {
        double s = rhs[perm[i]];
        for (int j = 0; j < i; j++) s -= M[i * n + j] * y[j];
        y[i] = s;
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = y[i];
        for (int j = i + 1; j < n; j++) s -= M[i * n + j] * x[j];
        x[i] = s / M[i * n + i];
    }
}

static double dotn(const double *u, const double *v, int n) {
    double s = 0.0;
    for (int j = 0; j < n; j++) s += u[j] * v[j];
    return s;
}

static int in_rows(const int *rows, int n, int i) {
    for (int t = 0; t < n; t++)
        if (rows[t] == i) return 1;
    return 0;
}

static void sort_small(int *r, int n) { /* insertion sort of n <= PIV_DIM ints */
    for (int i = 1; i < n; i++) {
        int v = r[i], j = i - 1;
        while (j >= 0 && r[j] > v) { r[j + 1] = r[j]; j--; }
        r[j + 1] = v;
    }
}

/* the sorted rows of the first vertex reached from x0 (0), or a negative code */
static int first_vertex(const double *A, const double *b, int m, int n, const double *x0,
                        const double *c, int *hit, double *xout) {
    double x[PIV_DIM], Q[PIV_DIM][PIV_DIM], d[PIV_DIM], u[PIV_DIM];
    memcpy(x, x0, (size_t)n * sizeof(double));
    for (int k = 0; k < n; k++) {
        memcpy(d, c, (size_t)n * sizeof(double));
        for (int q = 0; q < k; q++) {
            double t = dotn(Q[q], d, n);
            for (int j = 0; j < n; j++) d[j] -= t * Q[q][j];
        }
        double nd = sqrt(dotn(d, d, n));
        if (!(nd > 1e-9)) return D_FLAT;
        double best = INFINITY;
        int arg = -1;
        for (int i = 0; i < m; i++) {
            if (in_rows(hit, k, i)) continue;
            double ad = dotn(A + (size_t)i * n, d, n);
            if (fabs(ad) <= WALK_TANGENT * nd) continue; /* parallel to the ray */
            if (ad > 0.0) {
                double t = (b[i] - dotn(A + (size_t)i * n, x, n)) / ad;
                if (t < best) { best = t; arg = i; }
            }
        }
        if (arg < 0) return D_UNBOUNDED;
        for (int j = 0; j < n; j++) x[j] += best * d[j];
        memcpy(u, A + (size_t)arg * n, (size_t)n * sizeof(double));
        for (int q = 0; q < k; q++) {
            double t = dotn(Q[q], u, n);
            for (int j = 0; j < n; j++) u[j] -= t * Q[q][j];
        }
        double nu = sqrt(dotn(u, u, n));
        if (!(nu > 1e-9)) return D_FLAT;
        for (int j = 0; j < n; j++) Q[k][j] = u[j] / nu;
        hit[k] = arg;
    }
    sort_small(hit, n);
    if (xout) memcpy(xout, x, (size_t)n * sizeof(double));
    return 0;
}

/* ------------------------------------------------------------------------------------
 * walk: selftrig.sets._pivot.vertices_walk (the specification): the edge walk, through
 * degenerate vertices too. A basis (n rows) is solved; the other rows within its error
 * bound are active; a vertex is listed once per active set (a 128-bit row mask) and,
 * when degenerate, left along every edge of its cone (the null direction of each
 * (n - 1)-subset of its active rows with every other active row on one side, or with
 * many rows the vertices of the cone's section, the walk in n - 1 dimensions). An
 * ill-conditioned or violating basis is re-chosen greedily near its predicted point,
 * or skipped (the list is then no longer proven). The ratio test takes the steepest
 * row among those hit within WALK_TIE (1 + t) of the first. Same steps in the same
 * order as the Python; the LU here and LAPACK's may differ in the last bits.
 * walk(A, b, x0, c, out, info) -> k vertices written (out: cap x n) or a negative code;
 * info[0] = 1 when every basis was simple and verified (the list is proven).
 */
#define WALK_ROWS 128
#define WALK_ACTIVE 24
#define WALK_SUBSETS 128
#define WALK_SECTION_ROW 1e-12
#define WALK_SECTION_TIGHT 1e-9
#define WALK_RAY_COND 1e-9
#define WALK_TIE 1e-9
#define WALK_FEAS 1e-10
#define WALK_POOL 1e-8
#define WALK_BASIS_RESIDUAL 1e-6

typedef struct { uint64_t *lo, *hi; unsigned char *used; uint64_t mask; long count; } MaskSet;

/* an open-addressing set of 128-bit row sets, grown by doubling (no large zeroed table
 * up front: a few entries are the common case) */
static int maskset_alloc(MaskSet *s, long size) {
    s->lo = malloc((size_t)size * sizeof(uint64_t));
    s->hi = malloc((size_t)size * sizeof(uint64_t));
    s->used = calloc((size_t)size, 1);
    s->mask = (uint64_t)(size - 1);
    s->count = 0;
    return s->lo && s->hi && s->used;
}

static int maskset_init(MaskSet *s) { return maskset_alloc(s, 64); }

static void maskset_free(MaskSet *s) { free(s->lo); free(s->hi); free(s->used); }

static uint64_t mask_hash(uint64_t lo, uint64_t hi) {
    return ((lo * 0x9E3779B97F4A7C15ULL) ^ (hi * 0xC2B2AE3D27D4EB4FULL)) >> 17;
}

/* insert the row set (lo, hi): 1 if new, 0 if present, -1 when out of memory */
static int maskset_insert(MaskSet *s, uint64_t lo, uint64_t hi) {
    uint64_t i = mask_hash(lo, hi) & s->mask;
    while (s->used[i]) {
        if (s->lo[i] == lo && s->hi[i] == hi) return 0;
        i = (i + 1) & s->mask;
    }
    s->used[i] = 1; s->lo[i] = lo; s->hi[i] = hi;
    if (++s->count * 2 > (long)s->mask) { /* grow at half full */
        MaskSet g;
        if (!maskset_alloc(&g, 2 * ((long)s->mask + 1))) { maskset_free(&g); return -1; }
        for (uint64_t t = 0; t <= s->mask; t++) {
            if (!s->used[t]) continue;
            uint64_t j = mask_hash(s->lo[t], s->hi[t]) & g.mask;
            while (g.used[j]) j = (j + 1) & g.mask;
            g.used[j] = 1; g.lo[j] = s->lo[t]; g.hi[j] = s->hi[t];
        }
        g.count = s->count;
        maskset_free(s);
        *s = g;
    }
    return 1;
}

static void rows_mask(const int *r, int q, uint64_t *lo, uint64_t *hi) {
    *lo = 0; *hi = 0;
    for (int t = 0; t < q; t++) {
        if (r[t] < 64) *lo |= (uint64_t)1 << r[t];
        else *hi |= (uint64_t)1 << (r[t] - 64);
    }
}

/* _first_hit_steep: -1 when no row stops the ray. skip[i] marks the rows left out; ad and
 * tt (m each) receive a_i'd and the step slack_i / ad_i of each row (inf when ad_i <= 0),
 * the same quotients as the reference's. */
static int first_hit_steep(const double *A, const double *slack, int m, int n,
                           const double *d, const unsigned char *skip, double *ad,
                           double *tt) {
    double best = INFINITY;
    int arg = -1;
    for (int i = 0; i < m; i++) {
        tt[i] = INFINITY;
        if (skip[i]) continue;
        ad[i] = dotn(A + (size_t)i * n, d, n);
        if (ad[i] > 0.0) {
            tt[i] = slack[i] / ad[i];
            if (tt[i] < best) { best = tt[i]; arg = i; }
        }
    }
    if (arg < 0) return -1;
    double reach = best + WALK_TIE * (1.0 + fabs(best));
    for (int i = 0; i < m; i++)
        if (tt[i] <= reach && ad[i] > ad[arg]) arg = i;
    return arg;
}

typedef struct {
    int *queue; double *ys; long tail, size, qcap; MaskSet queued; int n;
} WalkQueue;

/* queue the sorted basis r and its predicted point y unless queued before: 0, or
 * D_CAP when full (D_MEMORY) */
static int walk_push(WalkQueue *w, int *r, const double *y) {
    sort_small(r, w->n);
    uint64_t lo, hi;
    rows_mask(r, w->n, &lo, &hi);
    int fresh = maskset_insert(&w->queued, lo, hi);
    if (fresh <= 0) return fresh < 0 ? D_MEMORY : 0;
    if (w->tail >= w->qcap) return D_CAP;
    if (w->tail >= w->size) {
        long ns = 2 * w->size;
        int *g = realloc(w->queue, (size_t)ns * (size_t)w->n * sizeof(int));
        if (!g) return D_MEMORY;
        w->queue = g;
        double *gy = realloc(w->ys, (size_t)ns * (size_t)w->n * sizeof(double));
        if (!gy) return D_MEMORY;
        w->ys = gy; w->size = ns;
    }
    memcpy(w->queue + w->tail * w->n, r, (size_t)w->n * sizeof(int));
    memcpy(w->ys + w->tail * w->n, y, (size_t)w->n * sizeof(double));
    w->tail++;
    return 0;
}

/* the edges of a degenerate vertex (active rows act[0..q), sorted): 0 or a code */
/* the cofactors g of the last row of an n x n matrix whose first n - 1 rows are M (n = 3,
 * 4): rows' g = 0 and det([M; c]) = c'g (an LU per subset cost most of a hull's walk) */
static void cofactor_row(const double *M, int n, double *g) {
    if (n == 3) {
        cross(M, M + 3, g);
        return;
    }
    for (int j = 0; j < 4; j++) {
        int c0 = j == 0 ? 1 : 0, c1 = j <= 1 ? 2 : 1, c2 = j <= 2 ? 3 : 2;
        double d3 = M[c0] * (M[4 + c1] * M[8 + c2] - M[4 + c2] * M[8 + c1])
                    - M[c1] * (M[4 + c0] * M[8 + c2] - M[4 + c2] * M[8 + c0])
                    + M[c2] * (M[4 + c0] * M[8 + c1] - M[4 + c1] * M[8 + c0]);
        g[j] = (j % 2) ? d3 : -d3; /* (-1)^(3 + j) */
    }
}

static int walk_cone(const double *A, const double *slack, int m, int n, const double *c,
                     const int *act, int q, const unsigned char *skip, double *ad,
                     double *tt, const double *x, WalkQueue *w) {
    int S[PIV_DIM], pos[PIV_DIM], k = n - 1;
    for (int t = 0; t < k; t++) pos[t] = t;
    for (;;) {
        double M[PIV_DIM * PIV_DIM], e[PIV_DIM] = {0}, d[PIV_DIM];
        int perm[PIV_DIM];
        double fro = 0.0;
        for (int t = 0; t < k; t++) {
            S[t] = act[pos[t]];
            for (int j = 0; j < n; j++) M[t * n + j] = A[(size_t)S[t] * n + j];
        }
        for (int j = 0; j < n; j++) M[k * n + j] = c[j];
        for (int t = 0; t < n * n; t++) fro += M[t] * M[t];
        double det;
        if (n <= 4) { /* the same direction as the solve's, by cofactors */
            cofactor_row(M, n, d);
            det = dotn(c, d, n);
        } else {
            det = lu_factor(M, n, perm);
        }
        double smin = fabs(det) / pow(fro / (n - 1), 0.5 * (n - 1)); /* _top_product */
        if (smin >= WALK_RAY_COND) {
            if (n > 4) {
                e[n - 1] = 1.0;
                lu_solve(M, perm, n, e, d);
            } else if (det < 0.0) {
                for (int j = 0; j < n; j++) d[j] = -d[j]; /* c'd > 0, as the solve's */
            }
            double nd = sqrt(dotn(d, d, n));
            for (int j = 0; j < n; j++) d[j] /= nd;
            int le = 1, ge = 1;
            for (int t = 0; t < q; t++) {
                if (in_rows(S, k, act[t])) continue;
                double g = dotn(A + (size_t)act[t] * n, d, n);
                le &= g <= WALK_TANGENT;
                ge &= g >= -WALK_TANGENT;
            }
            if (le || ge) {
                if (!le)
                    for (int j = 0; j < n; j++) d[j] = -d[j];
                int arg = first_hit_steep(A, slack, m, n, d, skip, ad, tt);
                if (arg < 0) return D_UNBOUNDED;
                int nb[PIV_DIM];
                double yn[PIV_DIM], step = slack[arg] / ad[arg];
                memcpy(nb, S, (size_t)k * sizeof(int));
                nb[k] = arg;
                for (int j = 0; j < n; j++) yn[j] = x[j] + step * d[j];
                int code = walk_push(w, nb, yn);
                if (code) return code;
            }
        }
        /* the next (n - 1)-subset in itertools.combinations order */
        int t = k - 1;
        while (t >= 0 && pos[t] == q - k + t) t--;
        if (t < 0) return 0;
        pos[t]++;
        for (int u = t + 1; u < k; u++) pos[u] = pos[u - 1] + 1;
    }
}

/* _solve_basis: 1 and (x, slack, near) when the basis is well conditioned, else 0; M and
 * perm keep its LU factors */
static int solve_basis(const double *A, const double *b, int m, int n, const double *anorm,
                       const int *rows, double window, double *M, int *perm, double *x,
                       double *slack, int *near, int *nnear) {
    double bI[PIV_DIM], fro = 0.0, xmax = 0.0, bmax = 0.0;
    for (int t = 0; t < n; t++) {
        for (int j = 0; j < n; j++) {
            double a = A[(size_t)rows[t] * n + j];
            M[t * n + j] = a;
            fro += a * a;
        }
        bI[t] = b[rows[t]];
        bmax = mx(bmax, fabs(bI[t]));
    }
    double det = lu_factor(M, n, perm);
    if (det == 0.0) return 0;
    double smin = fabs(det) / pow(fro / (n - 1), 0.5 * (n - 1)); /* _top_product */
    if (!(smin >= PIV_CONDITION)) {
        double inv2 = 0.0;
        for (int j = 0; j < n; j++) { /* the inverse column by column */
            double e[PIV_DIM] = {0}, col[PIV_DIM];
            e[j] = 1.0;
            lu_solve(M, perm, n, e, col);
            for (int t = 0; t < n; t++) inv2 += col[t] * col[t];
        }
        smin = 1.0 / (sqrt(inv2) * (1.0 + 1e-12)) - 1e-13 * n * sqrt(fro);
    }
    if (!(smin >= PIV_CONDITION)) return 0;
    lu_solve(M, perm, n, bI, x);
    double rr = 0.0;
    for (int t = 0; t < n; t++) {
        double rt = dotn(A + (size_t)rows[t] * n, x, n) - bI[t];
        rr += rt * rt;
        xmax = mx(xmax, fabs(x[t]));
    }
    double err = (sqrt(rr) + 1e-14 * (1.0 + xmax + bmax)) / smin;
    int q = 0, r = 0; /* rows is sorted */
    for (int i = 0; i < m; i++) {
        slack[i] = b[i] - dotn(A + (size_t)i * n, x, n);
        if (r < n && rows[r] == i) { r++; continue; }
        double need = mx(err * anorm[i] + 1e-14 * (1.0 + fabs(b[i])),
                         window * (1.0 + fabs(b[i])));
        if (slack[i] <= need) near[q++] = i;
    }
    *nnear = q;
    return 1;
}

/* the union of the sorted rows (n) and near (q) rows, ascending, into out: its size */
static int merge_rows(const int *rows, int n, const int *near, int q, int *out) {
    int a = 0, c = 0, k = 0;
    while (a < n || c < q)
        out[k++] = (c >= q || (a < n && rows[a] < near[c])) ? rows[a++] : near[c++];
    return k;
}

/* _greedy_basis: 1 and count sorted rows (of dimension n) in out, or 0 */
static int greedy_basis(const double *A, int n, const int *pool, int np, int first,
                        int count, int *out) {
    double Q[PIV_DIM][PIV_DIM], u[PIV_DIM], bu[PIV_DIM];
    int k = 0;
    if (first >= 0) {
        double nf = sqrt(dotn(A + (size_t)first * n, A + (size_t)first * n, n));
        for (int j = 0; j < n; j++) Q[0][j] = A[(size_t)first * n + j] / nf;
        out[k++] = first;
    }
    while (k < count) {
        double best = 0.0;
        int arg = -1;
        for (int t = 0; t < np; t++) {
            int i = pool[t];
            if (in_rows(out, k, i)) continue;
            memcpy(u, A + (size_t)i * n, (size_t)n * sizeof(double));
            for (int q = 0; q < k; q++) {
                double g = dotn(Q[q], u, n);
                for (int j = 0; j < n; j++) u[j] -= g * Q[q][j];
            }
            double nu = sqrt(dotn(u, u, n));
            if (nu > best) { best = nu; arg = i; memcpy(bu, u, (size_t)n * sizeof(double)); }
        }
        if (!(best >= WALK_BASIS_RESIDUAL)) return 0;
        for (int j = 0; j < n; j++) Q[k][j] = bu[j] / best;
        out[k++] = arg;
    }
    sort_small(out, count);
    return 1;
}

/* the smallest slack among the near rows (first on ties), or -1 when none */
static int most_violated(const double *slack, const int *near, int q) {
    int arg = -1;
    for (int t = 0; t < q; t++)
        if (arg < 0 || slack[near[t]] < slack[arg]) arg = near[t];
    return arg;
}

/* _rebased: 1 with rows (possibly re-chosen) solved, or 0; pool has m ints of room */
static int rebased(const double *A, const double *b, int m, int n, const double *anorm,
                   int *rows, const double *y, double window, double *M, int *perm,
                   double *x, double *slack, int *near, int *nnear, int *pool) {
    if (!solve_basis(A, b, m, n, anorm, rows, window, M, perm, x, slack, near, nnear)) {
        int np = 0;
        for (int i = 0; i < m; i++)
            if (b[i] - dotn(A + (size_t)i * n, y, n) <= WALK_POOL * (1.0 + fabs(b[i])))
                pool[np++] = i;
        if (!greedy_basis(A, n, pool, np, -1, n, rows)) return 0;
        if (!solve_basis(A, b, m, n, anorm, rows, window, M, perm, x, slack, near, nnear)) return 0;
    }
    int worst = most_violated(slack, near, *nnear);
    if (worst >= 0 && slack[worst] < -WALK_FEAS) {
        int np = merge_rows(rows, n, near, *nnear, pool); /* rows + near, ascending */
        if (!greedy_basis(A, n, pool, np, worst, n, rows)) return 0;
        if (!solve_basis(A, b, m, n, anorm, rows, window, M, perm, x, slack, near, nnear)) return 0;
        int w2 = most_violated(slack, near, *nnear);
        if (w2 >= 0 && slack[w2] < -WALK_FEAS) return 0;
    }
    return 1;
}

static long run_walk(const double *A, const double *b, int m, int n, const double *x0,
                     const double *c, double window, double *out, long cap,
                     int64_t *proven);

/* _pivot.walk_direction */
static void walk_direction(int n, double *c) {
    double s = 0.0;
    for (int j = 0; j < n; j++) {
        c[j] = fmod(sqrt(j + 2.0), 1.0) + 0.1 * (j + 1.0);
        s += c[j] * c[j];
    }
    s = sqrt(s);
    for (int j = 0; j < n; j++) c[j] /= s;
}

/* _pivot.max_vertices (McMullen's bound) */
static long max_vertices_c(int m, int n) {
    int h = (n + 1) / 2, f = n / 2;
    double a = 1.0, b2 = 1.0;
    for (int t = 0; t < f; t++) a = a * (m - h - t) / (t + 1);
    for (int t = 0; t < h - 1; t++) b2 = b2 * (m - f - 1 - t) / (t + 1);
    double v = floor(a + 0.5) + floor(b2 + 0.5);
    return v > 1e9 ? 1000000000L : (long)v;
}

/* _section_rays: the edges of a degenerate vertex x from the vertices of its cone's
 * section (the walk in n - 1 dimensions), each ratio-tested and queued; 0 or a code */
static int walk_section(const double *A, const double *slack, int m, int n,
                        const int *act, int q, const unsigned char *skip, double *ad,
                        double *tt, const double *x, double window, WalkQueue *w) {
    double wv[PIV_DIM] = {0}, v[PIV_DIM], U[PIV_DIM][PIV_DIM], wx = 0.0, ww = 0.0;
    for (int t = 0; t < q; t++)
        for (int j = 0; j < n; j++) wv[j] += A[(size_t)act[t] * n + j];
    for (int j = 0; j < n; j++) { wx += wv[j] * x[j]; ww += wv[j] * wv[j]; }
    if (!(sqrt(ww) > WALK_SECTION_ROW && wx > 0.0)) return D_FLAT;
    /* the Householder complement of w: columns 1..n-1 of I - f v v' */
    memcpy(v, wv, sizeof v);
    v[0] += copysign(sqrt(ww), wv[0]);
    double vv = 0.0;
    for (int j = 0; j < n; j++) vv += v[j] * v[j];
    double f = 2.0 / vv;
    for (int i = 0; i < n; i++)
        for (int j = 1; j < n; j++) U[i][j - 1] = (i == j ? 1.0 : 0.0) - f * (v[i] * v[j]);
    int k = n - 1, qk = 0;
    double *G = malloc(sizeof(double) * (size_t)q * k);
    double *h = malloc(sizeof(double) * (size_t)q);
    long cap = max_vertices_c(q, k);
    if (cap > 4096) cap = 4096;
    double *Z = malloc(sizeof(double) * (size_t)(cap > 0 ? cap : 1) * k);
    int code = D_MEMORY;
    if (!G || !h || !Z) goto out;
    for (int t = 0; t < q; t++) {
        const double *a = A + (size_t)act[t] * n;
        double g[PIV_DIM], g2 = 0.0, ax = 0.0;
        for (int j = 0; j < k; j++) {
            g[j] = 0.0;
            for (int i = 0; i < n; i++) g[j] += a[i] * U[i][j];
            g2 += g[j] * g[j];
        }
        for (int i = 0; i < n; i++) ax += a[i] * x[i];
        double nrm = sqrt(g2);
        if (!(nrm > WALK_SECTION_ROW)) continue; /* along w: bounds nothing */
        for (int j = 0; j < k; j++) G[(size_t)qk * k + j] = g[j] / nrm;
        h[qk++] = ax / wx / nrm;
    }
    double zero[PIV_DIM] = {0}, cin[PIV_DIM];
    int64_t inner_proven = 0;
    walk_direction(k, cin);
    long nz = qk > k ? run_walk(G, h, qk, k, zero, cin, window, Z, cap, &inner_proven)
                     : D_SHAPE;
    if (nz <= 0) { code = nz < 0 ? (int)nz : D_FEW; goto out; }
    for (long r = 0; r < nz; r++) {
        double d[PIV_DIM], dn = 0.0;
        for (int i = 0; i < n; i++) { /* d = U z - x / wx, as the reference's */
            double uz = 0.0;
            for (int j = 0; j < k; j++) uz += U[i][j] * Z[r * k + j];
            d[i] = uz - x[i] / wx;
            dn += d[i] * d[i];
        }
        dn = sqrt(dn);
        for (int i = 0; i < n; i++) d[i] /= dn;
        int on[WALK_ROWS], non = 0, S[PIV_DIM];
        for (int t = 0; t < q; t++)
            if (dotn(A + (size_t)act[t] * n, d, n) >= -WALK_SECTION_TIGHT) on[non++] = act[t];
        if (!greedy_basis(A, n, on, non, -1, k, S)) continue;
        int arg = first_hit_steep(A, slack, m, n, d, skip, ad, tt);
        if (arg < 0) { code = D_UNBOUNDED; goto out; }
        int nb[PIV_DIM];
        double yn[PIV_DIM], step = slack[arg] / ad[arg];
        memcpy(nb, S, (size_t)k * sizeof(int));
        nb[k] = arg;
        for (int j = 0; j < n; j++) yn[j] = x[j] + step * d[j];
        int pc = walk_push(w, nb, yn);
        if (pc) { code = pc; goto out; }
    }
    code = 0;
out:
    free(G); free(h); free(Z);
    return code;
}

static long run_walk(const double *A, const double *b, int m, int n, const double *x0,
                     const double *c, double window, double *out, long cap,
                     int64_t *proven) {
    if (n < 2 || n > PIV_DIM || m <= n || m > WALK_ROWS || cap < 1) return D_SHAPE;
    for (int i = 0; i < m; i++)
        if (!(b[i] - dotn(A + (size_t)i * n, x0, n) > PIV_INTERIOR * (1.0 + fabs(b[i]))))
            return D_EMPTY;
    int start[PIV_DIM];
    double y0[PIV_DIM];
    int first = first_vertex(A, b, m, n, x0, c, start, y0);
    if (first < 0) return first;
    WalkQueue w = {0};
    MaskSet done = {0};
    w.n = n;
    w.qcap = 4 * (long)n * cap;
    w.size = 64;
    w.queue = malloc((size_t)w.size * (size_t)n * sizeof(int));
    w.ys = malloc((size_t)w.size * (size_t)n * sizeof(double));
    double *slack = malloc((size_t)m * sizeof(double));
    double *anorm = malloc((size_t)m * sizeof(double));
    double *ad = malloc((size_t)m * sizeof(double));
    double *tt = malloc((size_t)m * sizeof(double));
    int *act = malloc((size_t)m * sizeof(int));
    int *near = malloc((size_t)m * sizeof(int));
    int *pool = malloc((size_t)m * sizeof(int));
    unsigned char *skip = calloc((size_t)m, 1);
    uint64_t *listed_lo = malloc((size_t)cap * sizeof(uint64_t));
    uint64_t *listed_hi = malloc((size_t)cap * sizeof(uint64_t));
    long code = D_MEMORY, k = 0;
    int ok_q = maskset_init(&w.queued), ok_d = maskset_init(&done);
    if (!w.queue || !w.ys || !slack || !anorm || !ad || !tt || !act || !near || !pool || !skip
        || !listed_lo || !listed_hi || !ok_q || !ok_d)
        goto done;
    for (int i = 0; i < m; i++) anorm[i] = sqrt(dotn(A + (size_t)i * n, A + (size_t)i * n, n));
    *proven = 1;
    if (walk_push(&w, start, y0)) goto done;
    int degenerate = 0; /* a degenerate vertex listed: bases inside its rows are skipped */
    for (long head = 0; head < w.tail; head++) {
        int rows[PIV_DIM], popped[PIV_DIM], perm[PIV_DIM], nnear = 0;
        double M[PIV_DIM * PIV_DIM], x[PIV_DIM], d[PIV_DIM], y[PIV_DIM];
        memcpy(rows, w.queue + head * n, (size_t)n * sizeof(int));
        if (degenerate) {
            uint64_t blo, bhi;
            int inside = 0;
            rows_mask(rows, n, &blo, &bhi);
            for (long v = 0; v < k && !inside; v++)
                inside = !(blo & ~listed_lo[v]) && !(bhi & ~listed_hi[v]);
            if (inside) continue;
        }
        memcpy(popped, rows, sizeof rows);
        memcpy(y, w.ys + head * n, (size_t)n * sizeof(double));
        int ok = rebased(A, b, m, n, anorm, rows, y, window, M, perm, x, slack, near, &nnear,
                         pool);
        if (!ok || memcmp(rows, popped, (size_t)n * sizeof(int)) != 0) *proven = 0;
        if (!ok) continue;
        int q = merge_rows(rows, n, near, nnear, act); /* the active rows, ascending */
        uint64_t lo, hi;
        rows_mask(act, q, &lo, &hi);
        int fresh = maskset_insert(&done, lo, hi);
        if (fresh < 0) goto done;
        if (!fresh) continue;
        if (k >= cap) { code = D_CAP; goto done; }
        memcpy(out + k * n, x, (size_t)n * sizeof(double));
        listed_lo[k] = lo; listed_hi[k] = hi;
        k++;
        for (int t = 0; t < q; t++) skip[act[t]] = 1;
        if (q == n) {
            for (int p = 0; p < n; p++) {
                double e[PIV_DIM] = {0}, yn[PIV_DIM];
                e[p] = -1.0;
                lu_solve(M, perm, n, e, d);
                int arg = first_hit_steep(A, slack, m, n, d, skip, ad, tt);
                if (arg < 0) { code = D_UNBOUNDED; goto done; }
                int nb[PIV_DIM], u = 0;
                for (int t = 0; t < n; t++)
                    if (t != p) nb[u++] = rows[t];
                nb[u] = arg;
                double step = slack[arg] / ad[arg];
                for (int j = 0; j < n; j++) yn[j] = x[j] + step * d[j];
                int pc = walk_push(&w, nb, yn);
                if (pc) { code = pc; goto done; }
            }
        } else {
            *proven = 0;
            degenerate = 1;
            if (q > WALK_ACTIVE) { code = D_CAP; goto done; }
            double subsets = 1.0; /* C(q, n - 1), exact in a double here */
            for (int t = 0; t < n - 1; t++) subsets = subsets * (q - t) / (t + 1);
            int cc;
            if (subsets <= WALK_SUBSETS + 0.5)
                cc = walk_cone(A, slack, m, n, c, act, q, skip, ad, tt, x, &w);
            else if (n >= 3)
                cc = walk_section(A, slack, m, n, act, q, skip, ad, tt, x, window, &w);
            else
                cc = D_CAP;
            if (cc) { code = cc; goto done; }
        }
        for (int t = 0; t < q; t++) skip[act[t]] = 0;
    }
    code = k;
done:
    free(w.queue); free(w.ys); free(slack); free(anorm); free(ad); free(tt); free(act);
    free(near);
    free(pool); free(skip); free(listed_lo); free(listed_hi);
    maskset_free(&w.queued); maskset_free(&done);
    return code;
}

static PyObject *walk(PyObject *self, PyObject *args) {
    Py_buffer Ab, bb, xb, cb, ob, ib;
    double window = PIV_ACTIVE;
    (void)self;
    if (!PyArg_ParseTuple(args, "y*y*y*y*w*w*|d", &Ab, &bb, &xb, &cb, &ob, &ib, &window))
        return NULL;
    long code = D_SHAPE;
    Py_ssize_t n = xb.len / (Py_ssize_t)sizeof(double);
    Py_ssize_t m = bb.len / (Py_ssize_t)sizeof(double);
    if (n >= 1 && cb.len == xb.len && Ab.len == m * n * (Py_ssize_t)sizeof(double)
        && ob.len % (n * (Py_ssize_t)sizeof(double)) == 0
        && ib.len >= (Py_ssize_t)sizeof(int64_t))
        code = run_walk((const double *)Ab.buf, (const double *)bb.buf, (int)m, (int)n,
                        (const double *)xb.buf, (const double *)cb.buf, window,
                        (double *)ob.buf,
                        (long)(ob.len / (n * (Py_ssize_t)sizeof(double))),
                        (int64_t *)ib.buf);
    PyBuffer_Release(&Ab); PyBuffer_Release(&bb); PyBuffer_Release(&xb);
    PyBuffer_Release(&cb); PyBuffer_Release(&ob); PyBuffer_Release(&ib);
    return PyLong_FromLong(code);
}

/* ------------------------------------------------------------------------------------
 * pulled: selftrig.sets._pulled.pulled_certificate (the specification): the radial
 * proof on a pulling triangulation of the facets, built from the incidence. Point and
 * row sets are bitsets; the same tests in the same order as the Python.
 * pulled(V, A, b, n, tol_abs) -> whether V is proven to be the vertex set.
 */
#define PULLED_MAX 20000
#define INC_CONDITION 1e-6

typedef struct {
    int k, m, n, kw, mw;        /* points, rows, dimension, words per point / row set */
    const uint64_t *on;         /* on[j * kw ..]: the points on row j */
    const uint64_t *rw;         /* rw[i * mw ..]: the rows of point i */
    int *F; long f, fcap;       /* simplices (f x n) */
    /* scratch per recursion level (allocated once): each row's points among the face's
     * (m x kw words), their counts, the rows kept, the subface's points */
    uint64_t *sub[PIV_DIM]; int *cnt[PIV_DIM], *sel[PIV_DIM], *loc[PIV_DIM];
} Pull;

static int bit(const uint64_t *s, int i) { return (int)((s[i >> 6] >> (i & 63)) & 1); }

/* the index of the lowest set bit of x != 0 (de Bruijn; C99 has no builtin) */
static int low_bit(uint64_t x) {
    static const int table[64] = {
        0, 1, 2, 53, 3, 7, 54, 27, 4, 38, 41, 8, 34, 55, 48, 28, 62, 5, 39, 46, 44, 42,
        22, 9, 24, 35, 59, 56, 49, 18, 29, 11, 63, 52, 6, 26, 37, 40, 33, 47, 61, 45, 43,
        21, 23, 58, 17, 10, 51, 25, 36, 32, 60, 20, 57, 16, 50, 31, 19, 15, 30, 14, 13, 12};
    return table[((x & (~x + 1)) * 0x022FDD63CC95386DULL) >> 58];
}

static int pull_init(Pull *P) {
    for (int d = 0; d < P->n; d++) {
        P->sub[d] = malloc(sizeof(uint64_t) * (size_t)P->m * (size_t)P->kw);
        P->cnt[d] = malloc(sizeof(int) * (size_t)P->m);
        P->sel[d] = malloc(sizeof(int) * (size_t)P->m);
        P->loc[d] = malloc(sizeof(int) * (size_t)P->k);
        if (!P->sub[d] || !P->cnt[d] || !P->sel[d] || !P->loc[d]) return 0;
    }
    return 1;
}

static void pull_free(Pull *P) {
    for (int d = 0; d < P->n; d++) {
        free(P->sub[d]); free(P->cnt[d]); free(P->sel[d]); free(P->loc[d]);
    }
    free(P->F);
}

static int pull_emit(Pull *P, const int *prefix, int plen, const int *pts, int p) {
    if (P->f >= PULLED_MAX) return 0;
    if (P->f >= P->fcap) {
        long nc = P->fcap ? 2 * P->fcap : 256;
        int *g = realloc(P->F, (size_t)nc * (size_t)P->n * sizeof(int));
        if (!g) return 0;
        P->F = g; P->fcap = nc;
    }
    int *dst = P->F + P->f * P->n;
    memcpy(dst, prefix, (size_t)plen * sizeof(int));
    memcpy(dst + plen, pts, (size_t)p * sizeof(int));
    P->f++;
    return 1;
}

/* the pulling triangulation of the d-face on pts (sorted, p points): _pulled._pull */
static int pull_face(Pull *P, const int *pts, int p, int d, int *prefix, int plen) {
    if (p < d + 1) return 0;
    if (p == d + 1) return pull_emit(P, prefix, plen, pts, p);
    if (d == 1) return 0;
    int pw = (p + 63) / 64, m = P->m, r = 0;
    /* each row's points among pts, as a local bitset; the rows with d <= count < p */
    uint64_t *sub = P->sub[d];
    int *cnt = P->cnt[d], *sel = P->sel[d], *loc = P->loc[d];
    memset(sub, 0, sizeof(uint64_t) * (size_t)m * (size_t)pw);
    memset(cnt, 0, sizeof(int) * (size_t)m);
    for (int t = 0; t < p; t++) { /* the rows of each point, by their set bits */
        const uint64_t *rows = P->rw + (size_t)pts[t] * P->mw;
        for (int w = 0; w < P->mw; w++)
            for (uint64_t x = rows[w]; x; x &= x - 1) {
                int j = 64 * w + low_bit(x);
                sub[(size_t)j * pw + (t >> 6)] |= (uint64_t)1 << (t & 63);
                cnt[j]++;
            }
    }
    for (int j = 0; j < m; j++)
        if (cnt[j] >= d && cnt[j] < p) sel[r++] = j;
    if (r == 0) return 0;
    long start = P->f;
    for (int a = 0; a < r; a++) {
        const uint64_t *sa = sub + (size_t)sel[a] * pw;
        if (sa[0] & 1) continue; /* contains the apex: not in the cone */
        int keep = 1;
        for (int q = 0; q < r && keep; q++) {
            if (q == a || cnt[sel[q]] < cnt[sel[a]]) continue; /* no room for sa */
            const uint64_t *sq = sub + (size_t)sel[q] * pw;
            int inside = 1, equal = 1;
            for (int w = 0; w < pw; w++) {
                inside &= (sa[w] & ~sq[w]) == 0;
                equal &= sa[w] == sq[w];
            }
            /* drop a set inside another, and a repeat of an earlier set */
            if (inside && (!equal || q < a)) keep = 0;
        }
        if (!keep) continue;
        int c = 0;
        for (int t = 0; t < p; t++)
            if ((sa[t >> 6] >> (t & 63)) & 1) loc[c++] = pts[t];
        prefix[plen] = pts[0];
        if (!pull_face(P, loc, c, d - 1, prefix, plen + 1)) return 0;
        if (P->f > PULLED_MAX) return 0;
    }
    return P->f > start;
}

/* _pulled._rank_n: Cholesky of G - INC_CONDITION^2 I */
static int rank_n(const double *G, int n) {
    double L[PIV_DIM * PIV_DIM] = {0};
    for (int j = 0; j < n; j++) {
        double s = G[j * n + j] - INC_CONDITION * INC_CONDITION;
        for (int t = 0; t < j; t++) s -= L[j * n + t] * L[j * n + t];
        if (!(s > 0.0)) return 0;
        L[j * n + j] = sqrt(s);
        for (int i = j + 1; i < n; i++) {
            double u = G[i * n + j];
            for (int t = 0; t < j; t++) u -= L[i * n + t] * L[j * n + t];
            L[i * n + j] = u / L[j * n + j];
        }
    }
    return 1;
}

static const uint64_t *g_masks; /* qsort keys (the GIL serialises the calls) */
static int g_mw;
static int cmp_mask(const void *pa, const void *pb) {
    const uint64_t *a = g_masks + (size_t)(*(const int *)pa) * g_mw;
    const uint64_t *b = g_masks + (size_t)(*(const int *)pb) * g_mw;
    for (int w = 0; w < g_mw; w++)
        if (a[w] != b[w]) return a[w] < b[w] ? -1 : 1;
    return 0;
}

static int run_pulled(const double *V, int k, const double *A, int m, int n,
                      const double *b, double tol_abs, double window) {
    if (n < 2 || n > PIV_DIM || k <= n || m <= n) return 0;
    int ok = 0, kw = (k + 63) / 64, mw = (m + 63) / 64;
    double *R = malloc(sizeof(double) * (size_t)k * m);
    uint64_t *on = calloc((size_t)m * kw, sizeof(uint64_t));   /* points per row */
    uint64_t *rw = calloc((size_t)k * mw, sizeof(uint64_t));   /* rows per point */
    int *idx = malloc(sizeof(int) * (size_t)(k > m ? k : m));
    int *pts = malloc(sizeof(int) * (size_t)k);
    int *facet = malloc(sizeof(int) * (size_t)m);
    int *rowcnt = calloc((size_t)m, sizeof(int));
    int *frow = NULL, *sgn = NULL;
    double *Y = malloc(sizeof(double) * (size_t)k * n);
    Pull P = {k, m, n, kw, mw, on, rw, NULL, 0, 0, {NULL}, {NULL}, {NULL}, {NULL}};
    if (!R || !on || !rw || !idx || !pts || !facet || !rowcnt || !Y || !pull_init(&P))
        goto out;
    double bmax, vmax;
    if (!(residuals(V, k, A, m, n, b, R, &bmax, &vmax) <= 1e-10)) goto out;
    double thr = -window * (1.0 + bmax);
    for (int i = 0; i < k; i++)
        for (int j = 0; j < m; j++)
            if (thr <= R[(size_t)i * m + j]) {
                on[(size_t)j * kw + (i >> 6)] |= (uint64_t)1 << (i & 63);
                rw[(size_t)i * mw + (j >> 6)] |= (uint64_t)1 << (j & 63);
                rowcnt[j]++;
            }
    /* every point on rows of rank n, no two points on the same rows */
    for (int i = 0; i < k; i++) {
        double G[PIV_DIM * PIV_DIM] = {0};
        for (int w = 0; w < mw; w++)
            for (uint64_t x = rw[(size_t)i * mw + w]; x; x &= x - 1) {
                int j = 64 * w + low_bit(x); /* ascending, as the reference's A_I */
                for (int r = 0; r < n; r++)
                    for (int c = 0; c < n; c++) G[r * n + c] += A[j * n + r] * A[j * n + c];
            }
        if (!rank_n(G, n)) goto out;
        idx[i] = i;
    }
    g_masks = rw; g_mw = mw;
    qsort(idx, (size_t)k, sizeof(int), cmp_mask);
    for (int i = 1; i < k; i++)
        if (cmp_mask(idx + i - 1, idx + i) == 0) goto out;
    /* facets: rows on >= n points whose set is not inside another's; the first row of
     * a repeated set */
    int nf = 0;
    for (int j = 0; j < m; j++) {
        if (rowcnt[j] >= n) idx[nf++] = j;
    }
    if (nf <= n) goto out;
    int nk = 0;
    for (int a = 0; a < nf; a++) {
        const uint64_t *sa = on + (size_t)idx[a] * kw;
        int keep = 1;
        for (int q = 0; q < nf && keep; q++) {
            if (q == a) continue;
            const uint64_t *sq = on + (size_t)idx[q] * kw;
            int inside = 1, equal = 1;
            for (int w = 0; w < kw; w++) {
                inside &= (sa[w] & ~sq[w]) == 0;
                equal &= sa[w] == sq[w];
            }
            if (inside && (!equal || q < a)) keep = 0;
        }
        if (keep) facet[nk++] = idx[a];
    }
    frow = malloc(sizeof(int) * (size_t)PULLED_MAX + sizeof(int));
    if (!frow) goto out;
    for (int a = 0; a < nk; a++) {
        int j = facet[a], p = 0, prefix[PIV_DIM];
        for (int i = 0; i < k; i++)
            if (bit(on + (size_t)j * kw, i)) pts[p++] = i;
        long mark = P.f;
        if (!pull_face(&P, pts, p, n - 1, prefix, 0)) goto out;
        if (P.f > PULLED_MAX) goto out;
        for (long s2 = mark; s2 < P.f; s2++) frow[s2] = j;
    }
    long f = P.f;
    if (f <= n) goto out;
    /* the radial bound per simplex s on row j: delta_s its points' largest slack, r_s
     * their largest |v - c|, D_j = b_j - a_j'c (each rounded as the reference's) */
    double mean[PIV_DIM] = {0};
    for (int i = 0; i < k; i++)
        for (int c = 0; c < n; c++) mean[c] += V[i * n + c];
    for (int c = 0; c < n; c++) mean[c] *= 1.0 / k;
    double margin = 1e-15 * (1.0 + bmax + n * vmax);
    double *radius = malloc(sizeof(double) * (size_t)k);
    double *D = malloc(sizeof(double) * (size_t)m);
    if (!radius || !D) { free(radius); free(D); goto out; }
    for (int i = 0; i < k; i++) {
        double y2 = 0.0;
        for (int c = 0; c < n; c++) {
            Y[i * n + c] = V[i * n + c] - mean[c];
            y2 += Y[i * n + c] * Y[i * n + c];
        }
        radius[i] = sqrt(y2) * (1.0 + 1e-12) + margin;
    }
    for (int j = 0; j < m; j++) {
        double sum = 0.0;
        for (int i = 0; i < k; i++) sum += R[(size_t)i * m + j];
        D[j] = sum * (-1.0 / k);
    }
    sgn = malloc(sizeof(int) * (size_t)f);
    unsigned char *seen = calloc((size_t)k, 1);
    int fine = sgn && seen;
    double worst = 0.0;
    for (long q = 0; fine && q < f; q++) {
        double M[PIV_DIM * PIV_DIM], rmin = INFINITY, r = 0.0;
        for (int p = 0; p < n; p++) {
            int i = P.F[q * n + p];
            seen[i] = 1;
            rmin = mn(rmin, R[(size_t)i * m + frow[q]]);
            r = mx(r, radius[i]);
            for (int c = 0; c < n; c++) M[p * n + c] = Y[i * n + c];
        }
        double delta = mx(-rmin, 0.0) + margin, dlo = D[frow[q]] - delta;
        if (!(dlo > delta)) { fine = 0; break; }
        worst = mx(worst, delta / (dlo - delta) * r);
        double d = det_lu(M, n);
        if (!(fabs(d) >= SIGN_DET * pow(r, n))) { fine = 0; break; }
        sgn[q] = d > 0 ? 1 : -1;
    }
    free(radius); free(D);
    if (!fine || !(worst <= 0.5 * tol_abs)) { free(seen); goto out; }
    int all = 1;
    for (int i = 0; i < k; i++) all &= seen[i];
    free(seen);
    if (!all || (n - 1) * log2((double)(k > 2 ? k : 2)) > 62) goto out;
    /* every face twice with opposite signs (the sorted pairs (2c, 2c + 1) of the
     * reference) by an open-addressing table of face codes: a slot holds 2c + s + 1
     * once, then 0 is impossible, so a pairing is marked by the high bit */
    long nc = (long)f * n, tsize = 16;
    while (tsize < 2 * nc) tsize *= 2;
    uint64_t *tab = calloc((size_t)tsize, sizeof(uint64_t)), tmask = (uint64_t)(tsize - 1);
    if (!tab) goto out;
    const uint64_t PAIRED = (uint64_t)1 << 63;
    ok = nc % 2 == 0;
    for (long q = 0; ok && q < f; q++)
        for (int p = 0; ok && p < n; p++) {
            uint64_t key = 0, w = 1;
            for (int c = 0; c < n; c++) {
                if (c == p) continue;
                key += (uint64_t)P.F[q * n + c] * w;
                w *= (uint64_t)k;
            }
            int sg = sgn[q] * ((p % 2) ? -1 : 1);
            uint64_t cd = 2 * key + (sg > 0) + 1;
            uint64_t h = ((key + 1) * 0x9E3779B97F4A7C15ULL >> 17) & tmask;
            for (;;) {
                uint64_t e = tab[h];
                if (!e) { tab[h] = cd; break; }
                if (((e & ~PAIRED) - 1) / 2 == key) {
                    /* a second occurrence must carry the other sign, a third fails */
                    ok = !(e & PAIRED) && ((e - 1) ^ 1) == cd - 1;
                    tab[h] = e | PAIRED;
                    break;
                }
                h = (h + 1) & tmask;
            }
        }
    for (long t = 0; ok && t < tsize; t++) ok = !tab[t] || (tab[t] & PAIRED);
    free(tab);
out:
    free(R); free(on); free(rw); free(idx); free(pts); free(facet); free(rowcnt); free(Y);
    pull_free(&P); free(frow); free(sgn);
    return ok;
}

static PyObject *pulled(PyObject *self, PyObject *args) {
    (void)self;
    return certificate_call(args, run_pulled, PIV_DIM);
}

static PyMethodDef methods[] = {
    {"lines3", lines3, METH_VARARGS,
     "lines3(A, b, tol_abs, out) -> vertex count (>= 4) or a negative decline code"},
    {"polygon", polygon, METH_VARARGS,
     "polygon(A, b, V, order) -> k > 0 proven vertices and edge rows (V, order written), 0 "
     "where polygon_of_halfplanes returns None, -1 when the kernel does not take the input"},
    {"basic", basic, METH_VARARGS,
     "basic(A, b, n, out) -> count of merged feasible basic solutions, or a negative code"},
    {"radial", radial, METH_VARARGS,
     "radial(V, A, b, n, tol_abs) -> whether the radial certificate proves V complete"},
    {"sum3", sum3, METH_VARARGS,
     "sum3(A1, V1, A2, V2, G, g, W) -> (rows, vertices) of the 3-D Minkowski sum, or "
     "(negative code, 0)"},
    {"walk", walk, METH_VARARGS,
     "walk(A, b, x0, c, out, info) -> vertex count of the edge walk through degenerate "
     "vertices (info[0] = 1: proven), or a negative code"},
    {"pulled", pulled, METH_VARARGS,
     "pulled(V, A, b, n, tol_abs) -> whether the radial proof on a pulling triangulation "
     "of the facets proves V to be the vertex set"},
    {"unit_rows", unit_rows, METH_VARARGS,
     "unit_rows(A, b, n, zero) -> whether every row was finite and non-zero (then A and b "
     "are scaled to unit rows in place)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_vkernel",
                                    "Compiled kernel of selftrig.sets._lines3.", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__vkernel(void) {
    for (int d = 0; d < 4; d++) {
        double nrm = sqrt(dot3(SPAN[d], SPAN[d]));
        for (int c = 0; c < 3; c++) SPAN[d][c] /= nrm;
    }
    for (int t = 0; t < 4; t++) { /* inverse of the rows SPAN[T]: adjugate columns */
        const double *r0 = SPAN[SPAN_TRIPLES[t][0]], *r1 = SPAN[SPAN_TRIPLES[t][1]],
                     *r2 = SPAN[SPAN_TRIPLES[t][2]];
        double c0[3], c1[3], c2[3];
        cross(r1, r2, c0);
        cross(r2, r0, c1);
        cross(r0, r1, c2);
        double det = dot3(r0, c0);
        for (int a = 0; a < 3; a++) {
            SPAN_INV[t][a][0] = c0[a] / det;
            SPAN_INV[t][a][1] = c1[a] / det;
            SPAN_INV[t][a][2] = c2[a] / det;
        }
    }
    return PyModule_Create(&module);
}

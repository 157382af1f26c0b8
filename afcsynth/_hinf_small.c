/*
 * afcsynth._hinf_small: the whole H-infinity norm of a small continuous-time system in one
 * call (issue 18 item 6). The mathematics is that of the Python path of
 * afcsynth.norms.hinf_norm, step by step:
 *
 *   balancing        afcsynth._norm_start._balance (dgebal, job 'S', on [[|A|, r], [k, 0]])
 *   components       afcsynth._norm_start._components (the same reach sets, the same
 *                    order: most states reached first, ties by the smallest state)
 *   Schur form       afcsynth.lti._triangular._quasi_triangular: A permuted to block upper
 *                    triangular form, each component of 3+ states reduced by dgees
 *                    (unblocked below LAPACK's NMIN = 75), the blocks beside it by Z_i,
 *                    components of 1 or 2 states kept as given
 *   poles            afcsynth.lti._triangular._block_roots on the diagonal blocks
 *   stability        afcsynth._level_set.unstable_pole
 *   seeds            afcsynth._level_set.seed_frequencies
 *   sigma_max(G(jw)) afcsynth.lti._triangular.evaluate (quasi-triangular back substitution,
 *                    2x2 blocks through the factored determinant (s - p1)(s - p2))
 *   start point      safeguarded Newton steps on dF/dw, F = sigma_max^2, as
 *                    afcsynth._norm_start.Modal.polish, but on the Schur form
 *   level test       afcsynth._hamiltonian.crossings at (1 + rtol) gamma (the explicit
 *                    Hamiltonian, or the even pencil if sigma_max(D) > gamma / 2; the same
 *                    "imaginary" classification), then the test points and midpoints of
 *                    afcsynth._level_set.modal_level_set
 *
 * hinf(a, b, c, d, rtol) returns (value, peak), or None for anything it does not handle
 * (n < 1 or n > NMAX, p or m outside 1..PMMAX, B = 0 or C = 0, a non-finite number,
 * LAPACK info != 0, g_lb = 0, the iteration limit): the caller then runs the Python path.
 * form(a, b, c, d) returns the set-up alone (T, Q^T B, C Q, poles, blocks), which
 * tests/test_norms_compiled.py compares with afcsynth._norm_start.prepare. LAPACK comes
 * from SciPy's scipy.linalg.cython_lapack capsules, so the module links against nothing
 * but Python.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <complex.h>
#include <float.h>
#include <math.h>
#include <string.h>

typedef double complex cplx;

typedef int dselect2_t(double *, double *);
typedef void dgebal_t(char *, int *, double *, int *, int *, int *, double *, int *);
typedef void dgees_t(char *, char *, dselect2_t *, int *, double *, int *, int *, double *,
                     double *, double *, int *, double *, int *, int *, int *);
typedef void dgeev_t(char *, char *, int *, double *, int *, double *, double *, double *,
                     int *, double *, int *, double *, int *, int *);
typedef void dgesv_t(int *, int *, double *, int *, int *, double *, int *, int *);
typedef void dggev_t(char *, char *, int *, double *, int *, double *, int *, double *, double *,
                     double *, double *, int *, double *, int *, double *, int *, int *);
typedef void zgesvd_t(char *, char *, int *, int *, cplx *, int *, double *, cplx *, int *,
                      cplx *, int *, cplx *, int *, double *, int *);

static dgebal_t *p_dgebal;
static dgees_t *p_dgees;
static dgeev_t *p_dgeev;
static dgesv_t *p_dgesv;
static zgesvd_t *p_zgesvd;
static dggev_t *p_dggev;

#define NMAX 64         /* largest order handled (afcsynth._norm_start.SMALL) */
#define PMMAX 64        /* largest number of inputs, of outputs */
#define MAXF (4 * NMAX + 4 * PMMAX + 8) /* test frequencies per level test, at most */
#define MAX_ITER 60     /* afcsynth._level_set._MAX_ITER */
#define NPOLISH 8       /* afcsynth._level_set._POLISH */
#define POLISH_ITER 30  /* afcsynth._norm_start._POLISH_ITER */
#define SCALAR_MAX 30   /* afcsynth._norm_start.SCALAR_MAX */
#define STAB_TOL 1e-14  /* afcsynth._level_set._STAB_TOL */
#define IMAG_RTOL 1e-6  /* afcsynth._hamiltonian._IMAG_RTOL */
#define IMAG_ATOL_EPS 1e3
#define EPS DBL_EPSILON
#define TINY DBL_MIN

static long long hamiltonian_count = 0;

typedef struct {
    int n, m, p, vector, fail;
    double *a, *b, *c, *d;  /* balanced, column-major */
    double *t, *q, *zb, *cz;
    int nblk, *bstart, *bsize;
    cplx *poles;
    cplx *y1, *y2, *y3, *g, *g1, *g2; /* n*m and p*m */
    /* zgesvd */
    cplx *sa, *su, *svt, *swork;
    double *ss, *srwork;
    int slwork;
    double lo, hi; /* polish range: 0.1 min |p|, 10 max |p| */
} Sys;

/* ------------------------------------------------------------------ frequency response */

/* Y = (sI - T)^{-1} R, column by column (afcsynth.lti._triangular.evaluate). */
static void backsub(const Sys *s, cplx sv, const cplx *rhs, cplx *y) {
    int n = s->n;
    const double *t = s->t;
    for (int j = 0; j < s->m; j++) {
        const cplx *r = rhs + (size_t)j * n;
        cplx *x = y + (size_t)j * n;
        for (int k = s->nblk - 1; k >= 0; k--) {
            int st = s->bstart[k], sz = s->bsize[k], sp = st + sz;
            cplx r0 = r[st], r1 = sz == 2 ? r[st + 1] : 0.0;
            for (int l = sp; l < n; l++) {
                r0 += t[st + (size_t)l * n] * x[l];
                if (sz == 2) r1 += t[st + 1 + (size_t)l * n] * x[l];
            }
            if (sz == 1) {
                x[st] = r0 / (sv - t[st + (size_t)st * n]);
            } else {
                double b00 = t[st + (size_t)st * n], b01 = t[st + (size_t)(st + 1) * n];
                double b10 = t[st + 1 + (size_t)st * n], b11 = t[st + 1 + (size_t)(st + 1) * n];
                cplx det = (sv - s->poles[st]) * (sv - s->poles[st + 1]);
                x[st] = ((sv - b11) * r0 + b01 * r1) / det;
                x[st + 1] = (b10 * r0 + (sv - b00) * r1) / det;
            }
        }
    }
}

/* out = base + CZ Y (p x m, column-major); base may be NULL (zero). */
static void output(const Sys *s, const cplx *y, const double *base, cplx *out) {
    int n = s->n, p = s->p;
    for (int j = 0; j < s->m; j++)
        for (int i = 0; i < p; i++) {
            cplx acc = base ? base[i + (size_t)j * p] : 0.0;
            for (int l = 0; l < n; l++) acc += s->cz[i + (size_t)l * p] * y[l + (size_t)j * n];
            out[i + (size_t)j * p] = acc;
        }
}

static int all_finite(const cplx *g, int count) {
    for (int i = 0; i < count; i++)
        if (!isfinite(creal(g[i])) || !isfinite(cimag(g[i]))) return 0;
    return 1;
}

/* sigma_max of a p x m complex matrix (vector: Euclidean norm, else zgesvd); inf if not
 * finite; sets s->fail if LAPACK fails. With u/vt non-NULL also the leading singular
 * vectors (MIMO only). */
static double smax(Sys *s, const cplx *g, int want_vectors) {
    int p = s->p, m = s->m, cnt = p * m;
    if (!all_finite(g, cnt)) return INFINITY;
    if (s->vector) {
        double acc = 0.0;
        for (int i = 0; i < cnt; i++) acc += creal(g[i]) * creal(g[i]) + cimag(g[i]) * cimag(g[i]);
        return sqrt(acc);
    }
    memcpy(s->sa, g, sizeof(cplx) * (size_t)cnt);
    char job = want_vectors ? 'S' : 'N';
    int info = 0, ldu = p, ldvt = m < p ? m : p;
    p_zgesvd(&job, &job, &p, &m, s->sa, &p, s->ss, s->su, &ldu, s->svt, &ldvt, s->swork,
             &s->slwork, s->srwork, &info);
    if (info != 0) {
        s->fail = 1;
        return NAN;
    }
    return s->ss[0];
}

/* sigma_max(G(jw)); w = inf gives sigma_max(D). */
static double sigma(Sys *s, double w) {
    if (isinf(w)) {
        for (int i = 0; i < s->p * s->m; i++) s->g[i] = s->d[i];
        return smax(s, s->g, 0);
    }
    int nm = s->n * s->m;
    for (int i = 0; i < nm; i++) s->y2[i] = s->zb[i];
    backsub(s, I * w, s->y2, s->y1);
    output(s, s->y1, s->d, s->g);
    return smax(s, s->g, 0);
}

/* The largest sigma_max on [lo, hi] around w0 (sigma_max *g there) by a golden-section
 * search in log w that starts from the bracket lo < w0 < hi (the check of
 * afcsynth._level_set.narrow_peak, which runs Brent's method from the same bracket: a peak
 * narrower than the level test's crossings lies between two of them). Raises *g, *w where
 * it finds a higher value; stops as soon as *g exceeds ``stop`` (the level: the iteration
 * goes on from there). */
static void golden(Sys *s, double lo, double w0, double hi, double stop, double *g, double *w) {
    const double r = 0.6180339887498949, c = 1.0 - r;
    double x0 = log(lo), x3 = log(hi), x = log(w0), x1, x2;
    if (fabs(x3 - x) > fabs(x - x0)) {
        x1 = x;
        x2 = x + c * (x3 - x);
    } else {
        x2 = x;
        x1 = x - c * (x - x0);
    }
    double f1 = sigma(s, exp(x1)), f2 = sigma(s, exp(x2));
    for (int it = 0; it < 200 && !s->fail; it++) {
        if (f1 > *g) *g = f1, *w = exp(x1);
        if (f2 > *g) *g = f2, *w = exp(x2);
        if (*g > stop || !(fabs(x3 - x0) > 1e-10 * (fabs(x1) + fabs(x2)) + 1e-12)) break;
        if (f2 > f1) {
            x0 = x1, x1 = x2, x2 = r * x1 + c * x3;
            f1 = f2, f2 = sigma(s, exp(x2));
        } else {
            x3 = x2, x2 = x1, x1 = r * x2 + c * x0;
            f2 = f1, f1 = sigma(s, exp(x1));
        }
    }
}

/* F = sigma_max^2, dF/dw and (vector G; else NaN) d2F/dw2 at w (_norm_start.Modal._derivs
 * with the resolvent applied on the Schur form: G' = -j CZ R^2 ZB, G'' = -2 CZ R^3 ZB). */
static void derivs(Sys *s, double w, double *f, double *fp, double *fpp) {
    int nm = s->n * s->m, pm = s->p * s->m;
    cplx sv = I * w;
    for (int i = 0; i < nm; i++) s->y3[i] = s->zb[i];
    backsub(s, sv, s->y3, s->y1);
    backsub(s, sv, s->y1, s->y2);
    output(s, s->y1, s->d, s->g);
    output(s, s->y2, NULL, s->g1);
    if (s->vector) {
        backsub(s, sv, s->y2, s->y3);
        output(s, s->y3, NULL, s->g2);
        double a0 = 0.0, a1 = 0.0, a2 = 0.0;
        for (int i = 0; i < pm; i++) {
            cplx gc = conj(s->g[i]);
            a0 += creal(gc * s->g[i]);
            a1 += cimag(gc * s->g1[i]);
            a2 += creal(conj(s->g1[i]) * s->g1[i]) - 2.0 * creal(gc * s->g2[i]);
        }
        *f = a0;
        *fp = 2.0 * a1;
        *fpp = 2.0 * a2;
        return;
    }
    double sg = smax(s, s->g, 1);
    if (!isfinite(sg)) {
        *f = sg;
        *fp = NAN;
        *fpp = NAN;
        return;
    }
    int p = s->p, ldvt = s->m < s->p ? s->m : s->p;
    /* Re(u^H G' v), G' = -j g1, v = conj(vt[0, :]) */
    cplx acc = 0.0;
    for (int j = 0; j < s->m; j++)
        for (int i = 0; i < p; i++)
            acc += conj(s->su[i]) * (-I * s->g1[i + (size_t)j * p]) * conj(s->svt[(size_t)j * ldvt]);
    *f = sg * sg;
    *fp = 2.0 * sg * creal(acc);
    *fpp = NAN;
}

static double pole_dist(const Sys *s, double w) {
    double best = INFINITY;
    for (int i = 0; i < s->n; i++) {
        double dd = cabs(I * w - s->poles[i]);
        if (dd < best) best = dd;
    }
    return best;
}

static double tiny_step(double w, double dist) {
    double x = fmin(1e-12 * w, 1e-9 * dist);
    return fmax(4.0 * EPS * w, x);
}

/* Local maxima of sigma_max near the sorted frequencies ws (Modal._polish_scalar; for a
 * MIMO G the second derivative is a secant of exact slopes, a forward difference at the
 * start, as Modal._polish_numpy). Returns the number of frequencies written to out. */
static int polish(Sys *s, const double *ws, int k, double *out) {
    int cnt = 0;
    double best = 0.0;
    for (int c = 0; c < k; c++) {
        double w = ws[c];
        /* Modal._polish_scalar (a vector G of at most SCALAR_MAX states) skips a candidate
         * near a peak already found; _polish_numpy (the rest) polishes every one */
        int skip = 0, scalar = s->vector && s->n <= SCALAR_MAX;
        for (int i = 0; i < cnt && scalar; i++)
            if (fabs(w - out[i]) <= 1e-3 * out[i]) skip = 1;
        if (skip) continue;
        double f, fp, fpp;
        derivs(s, w, &f, &fp, &fpp);
        double dist = pole_dist(s, w);
        if (!s->vector) {
            double h = 1e-4 * dist, f2, fp2, fpp2;
            derivs(s, w + h, &f2, &fp2, &fpp2);
            fpp = (fp2 - fp) / h;
        }
        double cap = INFINITY;
        for (int it = 0; it < POLISH_ITER && isfinite(f); it++) {
            if (fpp < 0.0 && fabs(fp) <= -fpp * tiny_step(w, dist)) break;
            double step = fpp < 0.0 ? -fp / fpp : copysign(0.25 * dist, fp);
            if (!isfinite(step)) break;
            step = fmax(-cap, fmin(cap, step));
            step = fmax(-0.9 * w, fmin(9.0 * w, step));
            double trial = w + step, ft, fpt, fppt;
            derivs(s, trial, &ft, &fpt, &fppt);
            if (ft > f && isfinite(ft)) {
                if (!s->vector) fppt = trial != w ? (fpt - fp) / (trial - w) : fpp;
                w = trial;
                f = ft;
                fp = fpt;
                fpp = fppt;
                cap = INFINITY;
                dist = pole_dist(s, w);
            } else {
                cap = 0.5 * fabs(step);
            }
            if (fabs(step) <= tiny_step(w, dist) || fp == 0.0 || cap <= 1e-14 * w ||
                !(s->lo <= w && w <= s->hi) || f < 0.0625 * best)
                break;
        }
        if (s->fail) return 0;
        if (f > best) best = f;
        out[cnt++] = w;
    }
    return cnt;
}

/* ---------------------------------------------------------------------- small helpers */

static int cmp_double(const void *x, const void *y) {
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

/* sort ascending and drop exact duplicates and non-finite values (np.unique + isfinite) */
static int unique(double *v, int k) {
    qsort(v, (size_t)k, sizeof(double), cmp_double);
    int out = 0;
    for (int i = 0; i < k; i++) {
        if (!isfinite(v[i])) continue;
        if (out && v[out - 1] == v[i]) continue;
        v[out++] = v[i];
    }
    return out;
}

/* afcsynth.norms._best: the largest g, ties within 4 eps to the lowest w */
static int best_index(const double *w, const double *g, int k) {
    double top = -INFINITY;
    for (int i = 0; i < k; i++)
        if (g[i] > top) top = g[i];
    int arg = -1;
    for (int i = 0; i < k; i++)
        if (g[i] >= top * (1.0 - 4.0 * EPS) && (arg < 0 || w[i] < w[arg])) arg = i;
    return arg < 0 ? 0 : arg;
}

/* The NPOLISH best positive finite w by g (stable order), sorted, candidates within 0.1 %
 * merged (afcsynth._level_set.polished); writes them to top, returns their number. */
static int top_candidates(const double *w, const double *g, int k, double *top) {
    int idx[MAXF], cnt = 0;
    for (int i = 0; i < k; i++)
        if (w[i] > 0.0 && isfinite(w[i])) idx[cnt++] = i;
    for (int i = 1; i < cnt; i++) { /* stable insertion sort by -g */
        int v = idx[i], j = i - 1;
        while (j >= 0 && g[idx[j]] < g[v]) {
            idx[j + 1] = idx[j];
            j--;
        }
        idx[j + 1] = v;
    }
    if (cnt > NPOLISH) cnt = NPOLISH;
    double tmp[NPOLISH];
    for (int i = 0; i < cnt; i++) tmp[i] = w[idx[i]];
    qsort(tmp, (size_t)cnt, sizeof(double), cmp_double);
    int out = 0;
    for (int i = 0; i < cnt; i++)
        if (i == 0 || tmp[i] - tmp[i - 1] > 1e-3 * tmp[i]) top[out++] = tmp[i];
    return out;
}

/* _triangular._block_roots */
static void block_roots(double a, double b, double c, double d, cplx *r1, cplx *r2) {
    double mid = 0.5 * (a + d), half = 0.5 * (a - d), disc = half * half + b * c;
    if (disc < 0.0) {
        double beta = half == 0.0 ? sqrt(fabs(b)) * sqrt(fabs(c)) : sqrt(-disc);
        *r1 = CMPLX(mid, beta);
        *r2 = CMPLX(mid, -beta);
        return;
    }
    double root = sqrt(disc);
    if (mid == 0.0) {
        *r1 = CMPLX(root, 0.0);
        *r2 = CMPLX(-root, 0.0);
        return;
    }
    double big = mid + copysign(root, mid);
    *r1 = CMPLX(big, 0.0);
    *r2 = CMPLX((a * d - b * c) / big, 0.0);
}

static int dummy_select(double *x, double *y) {
    (void)x;
    (void)y;
    return 0;
}

/* ------------------------------------------------------------------------ the set-up */

/* The strongly connected components of the graph of a != 0 in the order of
 * afcsynth._norm_start._components: the reach sets by transitive closure (the same sets as
 * its boolean matrix products), components ordered by the number of states their states
 * reach, largest first, ties by their smallest state, each listed in ascending order.
 * Writes the states to perm (component by component) and the sizes to sizes; returns the
 * number of components. */
static int components(const double *a, int n, int *perm, int *sizes) {
    unsigned long long r[NMAX];
    int first[NMAX], count[NMAX], heads[NMAX], nh = 0;
    for (int i = 0; i < n; i++) {
        r[i] = 1ULL << i;
        for (int j = 0; j < n; j++)
            if (a[i + (size_t)j * n] != 0.0) r[i] |= 1ULL << j;
    }
    for (int k = 0; k < n; k++) /* Warshall: i reaches k, so i reaches all k reaches */
        for (int i = 0; i < n; i++)
            if (r[i] >> k & 1ULL) r[i] |= r[k];
    for (int i = 0; i < n; i++) {
        count[i] = 0;
        first[i] = i;
        for (int j = n - 1; j >= 0; j--) {
            if (r[i] >> j & 1ULL) count[i]++;
            if ((r[i] >> j & 1ULL) && (r[j] >> i & 1ULL)) first[i] = j;
        }
        if (first[i] == i) heads[nh++] = i;
    }
    for (int i = 1; i < nh; i++) { /* insertion sort by (-count, head): heads ascend */
        int h = heads[i], j = i - 1;
        while (j >= 0 && count[heads[j]] < count[h]) {
            heads[j + 1] = heads[j];
            j--;
        }
        heads[j + 1] = h;
    }
    int at = 0;
    for (int c = 0; c < nh; c++) {
        sizes[c] = 0;
        for (int i = 0; i < n; i++)
            if (first[i] == heads[c]) {
                perm[at++] = i;
                sizes[c]++;
            }
    }
    return nh;
}

/* afcsynth.lti._triangular._quasi_triangular on the components: T = A permuted to block
 * upper triangular form, Q the permutation; each component of three or more states
 * reduced to real Schur form by dgees (T_ii = Z_i^T A_ii Z_i), the rows to its right
 * multiplied by Z_i^T, the columns above it by Z_i, Q's columns by Z_i; components of one
 * or two states kept as given (one block). 0 on success. */
static int quasi_triangular(Sys *s, double *work, int lwork) {
    int n = s->n, perm[NMAX], sizes[NMAX], info = 0;
    int nc = components(s->a, n, perm, sizes);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            s->t[i + (size_t)j * n] = s->a[perm[i] + (size_t)perm[j] * n];
            s->q[i + (size_t)j * n] = 0.0;
        }
    for (int j = 0; j < n; j++) s->q[perm[j] + (size_t)j * n] = 1.0;
    s->nblk = 0;
    for (int c = 0, st = 0; c < nc; st += sizes[c], c++) {
        int k = sizes[c], sp = st + k;
        if (k <= 2) {
            s->bstart[s->nblk] = st;
            s->bsize[s->nblk++] = k;
            continue;
        }
        char jobvs = 'V', sort = 'N';
        int sdim = 0, bwork[NMAX];
        double *tb = work, *zb = tb + (size_t)k * k, *tmp = zb + (size_t)k * k;
        double *wr = tmp + (size_t)k * n, *wi = wr + k, *w2 = wi + k;
        int lw = lwork - (int)(2 * (size_t)k * k + (size_t)k * n + 2 * (size_t)k);
        for (int j = 0; j < k; j++)
            for (int i = 0; i < k; i++) tb[i + (size_t)j * k] = s->t[st + i + (size_t)(st + j) * n];
        p_dgees(&jobvs, &sort, dummy_select, &k, tb, &k, &sdim, wr, wi, zb, &k, w2, &lw, bwork,
                &info);
        if (info != 0) return -1;
        /* t[st:sp, sp:] = zb^T t[st:sp, sp:] */
        for (int j = sp; j < n; j++) {
            for (int i = 0; i < k; i++) {
                double acc = 0.0;
                for (int l = 0; l < k; l++)
                    acc += zb[l + (size_t)i * k] * s->t[st + l + (size_t)j * n];
                tmp[i] = acc;
            }
            for (int i = 0; i < k; i++) s->t[st + i + (size_t)j * n] = tmp[i];
        }
        /* t[:st, st:sp] = t[:st, st:sp] zb and q[:, st:sp] = q[:, st:sp] zb */
        for (int pass = 0; pass < 2; pass++) {
            double *x = pass ? s->q : s->t;
            int rows = pass ? n : st;
            for (int i = 0; i < rows; i++) {
                for (int j = 0; j < k; j++) {
                    double acc = 0.0;
                    for (int l = 0; l < k; l++)
                        acc += x[i + (size_t)(st + l) * n] * zb[l + (size_t)j * k];
                    tmp[j] = acc;
                }
                for (int j = 0; j < k; j++) x[i + (size_t)(st + j) * n] = tmp[j];
            }
        }
        for (int j = 0; j < k; j++)
            for (int i = 0; i < k; i++) s->t[st + i + (size_t)(st + j) * n] = tb[i + (size_t)j * k];
        for (int i = 0; i < k;) { /* _quasi_blocks */
            s->bstart[s->nblk] = st + i;
            if (i + 1 < k && tb[i + 1 + (size_t)i * k] != 0.0) {
                s->bsize[s->nblk++] = 2;
                i += 2;
            } else {
                s->bsize[s->nblk++] = 1;
                i += 1;
            }
        }
    }
    return 0;
}

/* balancing, Schur form, blocks, poles, Q^T B and C Q; 0 on success */
static int setup(Sys *s, double *work, int lwork) {
    int n = s->n, m = s->m, p = s->p, n1 = n + 1, info = 0, ilo, ihi;
    double *aug = work, *scale = work + (size_t)n1 * n1;
    memset(aug, 0, sizeof(double) * (size_t)n1 * n1);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) aug[i + (size_t)j * n1] = fabs(s->a[i + (size_t)j * n]);
    for (int i = 0; i < n; i++) {
        double acc = 0.0;
        for (int j = 0; j < m; j++) acc += s->b[i + (size_t)j * n] * s->b[i + (size_t)j * n];
        aug[i + (size_t)n * n1] = sqrt(acc);
    }
    for (int j = 0; j < n; j++) {
        double acc = 0.0;
        for (int i = 0; i < p; i++) acc += s->c[i + (size_t)j * p] * s->c[i + (size_t)j * p];
        aug[n + (size_t)j * n1] = sqrt(acc);
    }
    char job = 'S';
    p_dgebal(&job, &n1, aug, &n1, &ilo, &ihi, scale, &info);
    if (info != 0) return -1;
    double sc[NMAX];
    for (int i = 0; i < n; i++) sc[i] = scale[i] / scale[n];
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) s->a[i + (size_t)j * n] *= sc[j] / sc[i];
    for (int j = 0; j < m; j++)
        for (int i = 0; i < n; i++) s->b[i + (size_t)j * n] /= sc[i];
    for (int j = 0; j < n; j++)
        for (int i = 0; i < p; i++) s->c[i + (size_t)j * p] *= sc[j];
    for (int i = 0; i < n * n; i++)
        if (!isfinite(s->a[i])) return -1;

    if (quasi_triangular(s, work, lwork) != 0) return -1;
    for (int k = 0; k < s->nblk; k++) {
        int st = s->bstart[k];
        if (s->bsize[k] == 1) {
            s->poles[st] = s->t[st + (size_t)st * n];
        } else {
            block_roots(s->t[st + (size_t)st * n], s->t[st + (size_t)(st + 1) * n],
                        s->t[st + 1 + (size_t)st * n], s->t[st + 1 + (size_t)(st + 1) * n],
                        &s->poles[st], &s->poles[st + 1]);
        }
    }
    for (int j = 0; j < m; j++) /* zb = q^T b */
        for (int i = 0; i < n; i++) {
            double acc = 0.0;
            for (int l = 0; l < n; l++) acc += s->q[l + (size_t)i * n] * s->b[l + (size_t)j * n];
            s->zb[i + (size_t)j * n] = acc;
        }
    for (int j = 0; j < n; j++) /* cz = c q */
        for (int i = 0; i < p; i++) {
            double acc = 0.0;
            for (int l = 0; l < n; l++) acc += s->c[i + (size_t)l * p] * s->q[l + (size_t)j * n];
            s->cz[i + (size_t)j * p] = acc;
        }
    double lo = INFINITY, hi = 0.0;
    for (int i = 0; i < n; i++) {
        double mg = cabs(s->poles[i]);
        lo = fmin(lo, mg);
        hi = fmax(hi, mg);
    }
    s->lo = 0.1 * lo;
    s->hi = 10.0 * hi;
    return 0;
}

/* --------------------------------------------------------------------- the level test */

static int classify(const double *wr, const double *wi, int k, double hnorm, double *out) {
    int cnt = 0;
    for (int i = 0; i < k; i++) {
        double mag = hypot(wr[i], wi[i]);
        double tol = IMAG_RTOL * mag + IMAG_ATOL_EPS * EPS * hnorm;
        if (fabs(wr[i]) <= tol) out[cnt++] = fabs(wi[i]);
    }
    return unique(out, cnt);
}

/* The even pencil of _hamiltonian.hamiltonian_eigs (no inversion of gamma^2 I - D^T D). */
static int pencil_crossings(Sys *s, double gamma, double *out, double *work, int lwork) {
    int n = s->n, m = s->m, p = s->p, N = 2 * n + m + p, info = 0;
    int i1 = n, i2 = 2 * n, i3 = 2 * n + m;
    double rg = sqrt(gamma);
    double *mm = work, *nn = mm + (size_t)N * N, *ar = nn + (size_t)N * N, *ai = ar + N;
    double *be = ai + N, *w2 = be + N, dummy = 0.0;
    int lw = lwork - (int)(2 * (size_t)N * N) - 3 * N, one = 1;
    memset(mm, 0, sizeof(double) * 2 * (size_t)N * N);
#define M(i, j) mm[(i) + (size_t)(j) * N]
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            M(i, j) = s->a[i + (size_t)j * n];
            M(i1 + i, i1 + j) = -s->a[j + (size_t)i * n];
        }
    for (int j = 0; j < m; j++)
        for (int i = 0; i < n; i++) {
            double bs = s->b[i + (size_t)j * n] / rg;
            M(i, i2 + j) = bs;
            M(i2 + j, i1 + i) = bs;
        }
    for (int j = 0; j < n; j++)
        for (int i = 0; i < p; i++) {
            double cs = s->c[i + (size_t)j * p] / rg;
            M(i1 + j, i3 + i) = -cs;
            M(i3 + i, j) = cs;
        }
    for (int j = 0; j < m; j++)
        for (int i = 0; i < p; i++) {
            double ds = s->d[i + (size_t)j * p] / gamma;
            M(i2 + j, i3 + i) = ds;
            M(i3 + i, i2 + j) = ds;
        }
    for (int j = 0; j < m; j++) M(i2 + j, i2 + j) = -1.0;
    for (int i = 0; i < p; i++) M(i3 + i, i3 + i) = -1.0;
#undef M
    for (int i = 0; i < i2; i++) nn[i + (size_t)i * N] = 1.0;
    double hnorm = 0.0;
    for (int j = 0; j < N; j++) {
        double acc = 0.0;
        for (int i = 0; i < N; i++) acc += fabs(mm[i + (size_t)j * N]);
        if (acc > hnorm) hnorm = acc;
    }
    if (!isfinite(hnorm)) return -1;
    char jn = 'N';
    hamiltonian_count++;
    p_dggev(&jn, &jn, &N, mm, &N, nn, &N, ar, ai, be, &dummy, &one, &dummy, &one, w2, &lw, &info);
    if (info != 0) return -1;
    int k = 0;
    for (int i = 0; i < N; i++) { /* lam = alpha / beta, finite ones (beta != 0) */
        if (be[i] == 0.0) continue;
        cplx lam = CMPLX(ar[i], ai[i]) / be[i];
        if (!isfinite(creal(lam)) || !isfinite(cimag(lam))) continue;
        ar[k] = creal(lam);
        ai[k] = cimag(lam);
        k++;
    }
    return classify(ar, ai, k, hnorm, out);
}

/* Frequencies w >= 0 where a singular value of G(jw) may equal gamma (_hamiltonian.crossings:
 * the explicit Hamiltonian, or the even pencil if sigma_max(D) > gamma / 2): their number,
 * or -1 on failure. */
static int crossings(Sys *s, double gamma, double d_sigma, double *out, double *work, int lwork) {
    int n = s->n, m = s->m, p = s->p, n2 = 2 * n, info = 0;
    int zero_d = 1;
    for (int i = 0; i < p * m; i++)
        if (s->d[i] != 0.0) zero_d = 0;
    if (!zero_d && !(d_sigma / gamma <= 0.5)) return pencil_crossings(s, gamma, out, work, lwork);
    double rg = sqrt(gamma);
    double *h = work, *rest = work + (size_t)n2 * n2;
#define H(i, j) h[(i) + (size_t)(j) * n2]
    if (zero_d) {
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) H(i, j) = s->a[i + (size_t)j * n];
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                double acc = 0.0, acc2 = 0.0;
                for (int l = 0; l < m; l++)
                    acc += (s->b[i + (size_t)l * n] / rg) * (s->b[j + (size_t)l * n] / rg);
                for (int l = 0; l < p; l++)
                    acc2 += (s->c[l + (size_t)i * p] / rg) * (s->c[l + (size_t)j * p] / rg);
                H(i, n + j) = acc;
                H(n + i, j) = -acc2;
            }
    } else {
        /* R = Ds^T Ds - I (m x m), S = Ds Ds^T - I (p x p); bs = B/sqrt(g), cs = C/sqrt(g) */
        double *r = rest, *sm = r + m * m, *bs = sm + p * p, *cs = bs + (size_t)n * m;
        double *x = cs + (size_t)p * n, *y = x + (size_t)m * n, *z = y + (size_t)m * n;
        int *piv = (int *)(z + (size_t)p * n);
        for (int i = 0; i < n * m; i++) bs[i] = s->b[i] / rg;
        for (int i = 0; i < p * n; i++) cs[i] = s->c[i] / rg;
        for (int j = 0; j < m; j++)
            for (int i = 0; i < m; i++) {
                double acc = 0.0;
                for (int l = 0; l < p; l++)
                    acc += (s->d[l + (size_t)i * p] / gamma) * (s->d[l + (size_t)j * p] / gamma);
                r[i + j * m] = acc - (i == j);
            }
        for (int j = 0; j < p; j++)
            for (int i = 0; i < p; i++) {
                double acc = 0.0;
                for (int l = 0; l < m; l++)
                    acc += (s->d[i + (size_t)l * p] / gamma) * (s->d[j + (size_t)l * p] / gamma);
                sm[i + j * p] = acc - (i == j);
            }
        /* x = [Ds^T cs | bs^T] (m x 2n), solved with R in place */
        for (int j = 0; j < n; j++)
            for (int i = 0; i < m; i++) {
                double acc = 0.0;
                for (int l = 0; l < p; l++) acc += (s->d[l + (size_t)i * p] / gamma) * cs[l + (size_t)j * p];
                x[i + (size_t)j * m] = acc;
                y[i + (size_t)j * m] = bs[j + (size_t)i * n];
            }
        int n2r = 2 * n;
        double *xy = x; /* x and y are adjacent: one m x 2n right-hand side */
        p_dgesv(&m, &n2r, r, &m, piv, xy, &m, &info);
        if (info != 0) return -1;
        for (int i = 0; i < p * n; i++) z[i] = cs[i];
        p_dgesv(&p, &n, sm, &p, piv, z, &p, &info);
        if (info != 0) return -1;
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                double a11 = 0.0, a12 = 0.0, a21 = 0.0;
                for (int l = 0; l < m; l++) {
                    a11 += bs[i + (size_t)l * n] * x[l + (size_t)j * m];
                    a12 += bs[i + (size_t)l * n] * y[l + (size_t)j * m];
                }
                for (int l = 0; l < p; l++) a21 += cs[l + (size_t)i * p] * z[l + (size_t)j * p];
                H(i, j) = s->a[i + (size_t)j * n] - a11;
                H(i, n + j) = -a12;
                H(n + i, j) = a21;
            }
    }
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) H(n + i, n + j) = -H(j, i);
#undef H
    double hnorm = 0.0;
    for (int j = 0; j < n2; j++) {
        double acc = 0.0;
        for (int i = 0; i < n2; i++) acc += fabs(h[i + (size_t)j * n2]);
        if (acc > hnorm) hnorm = acc;
    }
    if (!isfinite(hnorm)) return -1;
    double *wr = rest, *wi = rest + n2, *w2 = rest + 2 * n2, dummy = 0.0;
    int lw = lwork - (int)((size_t)n2 * n2) - 2 * n2, one = 1;
    char jn = 'N';
    hamiltonian_count++;
    p_dgeev(&jn, &jn, &n2, h, &n2, wr, wi, &dummy, &one, &dummy, &one, w2, &lw, &info);
    if (info != 0) return -1;
    return classify(wr, wi, n2, hnorm, out);
}

/* --------------------------------------------------------------------------- the norm */

/* 0: (value, peak) found; 1: not handled (caller falls back) */
static int norm(Sys *s, double tol, double *work, int lwork, double *value, double *peak) {
    int n = s->n, p = s->p, m = s->m;
    if (setup(s, work, lwork) != 0) return 1;
    for (int i = 0; i < p * m; i++) s->g[i] = s->d[i];
    double d_sigma = smax(s, s->g, 0);
    if (s->fail || !isfinite(d_sigma)) return 1;

    /* stability (_unstable_pole) */
    double anorm = 0.0;
    for (int j = 0; j < n; j++) {
        double acc = 0.0;
        for (int i = 0; i < n; i++) acc += fabs(s->a[i + (size_t)j * n]);
        if (acc > anorm) anorm = acc;
    }
    int bad = -1;
    for (int i = 0; i < n; i++) {
        double thr = STAB_TOL * fmax(cabs(s->poles[i]), anorm);
        if (creal(s->poles[i]) >= -thr && (bad < 0 || creal(s->poles[i]) > creal(s->poles[bad])))
            bad = i;
    }
    if (bad >= 0) {
        *value = INFINITY;
        *peak = fabs(cimag(s->poles[bad]));
        return 0;
    }
    int bnz = 0, cnz = 0;
    for (int i = 0; i < n * m; i++) bnz |= s->b[i] != 0.0;
    for (int i = 0; i < p * n; i++) cnz |= s->c[i] != 0.0;
    if (!bnz || !cnz) return 1;

    /* seeds (_seed_frequencies) */
    double seeds[4 * NMAX + 8];
    int ns = 0, any_cplx = 0, arg = 0;
    double best_score = -1.0, maxmag = 0.0;
    seeds[ns++] = 0.0;
    for (int i = 0; i < n; i++) {
        double mg = cabs(s->poles[i]), im = fabs(cimag(s->poles[i])), re = fabs(creal(s->poles[i]));
        if (im > 0) {
            double score = im / fmax(re * mg, TINY);
            if (!any_cplx || score > best_score) {
                best_score = score;
                arg = i;
            }
            any_cplx = 1;
        }
        if (mg > maxmag) maxmag = mg;
    }
    seeds[ns++] = any_cplx ? cabs(s->poles[arg]) : maxmag;
    for (int i = 0; i < n; i++) {
        double mg = cabs(s->poles[i]), im = fabs(cimag(s->poles[i])), re = fabs(creal(s->poles[i]));
        seeds[ns++] = mg;
        if (im > 0) seeds[ns++] = im;
        double zeta = re / fmax(mg, TINY);
        if (im > 0 && zeta < sqrt(0.5)) seeds[ns++] = mg * sqrt(1.0 - 2.0 * zeta * zeta);
    }
    ns = unique(seeds, ns);

    /* start point: the best seeds polished (_polished with extra = [0]) */
    double gs[4 * NMAX + 8], top[NPOLISH], test[NPOLISH + 1], gt[NPOLISH + 1];
    for (int i = 0; i < ns; i++) gs[i] = sigma(s, seeds[i]);
    if (s->fail) return 1;
    int nt = top_candidates(seeds, gs, ns, top);
    test[0] = 0.0;
    int np = polish(s, top, nt, test + 1);
    if (s->fail) return 1;
    for (int i = 0; i <= np; i++) gt[i] = sigma(s, test[i]);
    if (s->fail) return 1;
    int k = best_index(test, gt, np + 1);
    double g_lb = gt[k], w_lb = test[k];
    if (d_sigma > g_lb) {
        g_lb = d_sigma;
        w_lb = INFINITY;
    }
    if (!(g_lb > 0.0) || !isfinite(g_lb)) return 1;

    /* level-set iteration (_modal_level_set, every value on the Schur form) */
    double ws[MAXF], mid[MAXF], gm[MAXF];
    for (int it = 0; it < MAX_ITER; it++) {
        double gamma = (1.0 + tol) * g_lb;
        int nw = crossings(s, gamma, d_sigma, ws, work, lwork);
        if (nw < 0) return 1;
        if (nw == 0) {
            *value = g_lb;
            *peak = w_lb;
            return 0;
        }
        int nm = 0;
        for (int i = 0; i < nw; i++) mid[nm++] = ws[i];
        for (int i = 0; i + 1 < nw; i++) mid[nm++] = 0.5 * (ws[i] + ws[i + 1]);
        for (int i = 0; i < nm; i++) gm[i] = sigma(s, mid[i]);
        if (s->fail) return 1;
        k = best_index(mid, gm, nm);
        if (!(gm[k] > gamma)) { /* no higher point: artefacts, unless golden finds one */
            if (!isfinite(gm[k])) return 1;
            double g_top = g_lb, w_top = w_lb;
            if (gm[k] > g_lb) {
                g_top = gm[k];
                w_top = mid[k];
            }
            double g_r = g_top, w_r = w_top;
            if (w_top > 0.0 && isfinite(w_top)) { /* bracket: the nearest lower crossings */
                double lo = w_top / 4.0, hi = w_top * 4.0;
                int has_lo = 0, has_hi = 0;
                for (int i = 0; i < nw; i++) {
                    if (!(gm[i] < g_top) || !(mid[i] > 0.0) || !isfinite(mid[i])) continue;
                    if (mid[i] < w_top && (!has_lo || mid[i] > lo)) lo = mid[i], has_lo = 1;
                    if (mid[i] > w_top && (!has_hi || mid[i] < hi)) hi = mid[i], has_hi = 1;
                }
                golden(s, lo, w_top, hi, gamma, &g_r, &w_r);
                if (s->fail) return 1;
            }
            if (!(g_r > gamma)) {
                *value = g_top;
                *peak = w_top;
                return 0;
            }
            g_lb = g_r;
            w_lb = w_r;
            continue;
        }
        if (!isfinite(gm[k])) return 1;
        nt = top_candidates(mid, gm, nm, top);
        test[0] = mid[k];
        np = polish(s, top, nt, test + 1);
        if (s->fail) return 1;
        for (int i = 0; i <= np; i++) gt[i] = sigma(s, test[i]);
        if (s->fail) return 1;
        k = best_index(test, gt, np + 1);
        g_lb = gt[k];
        w_lb = test[k];
        if (!isfinite(g_lb)) return 1;
    }
    return 1;
}

/* ------------------------------------------------------------------- Python interface */

/* Copy a 2-D float64 buffer into column-major storage; 0 on success. */
static int get_matrix(PyObject *obj, int rows, int cols, int check, double *dst, int *r_out,
                      int *c_out) {
    Py_buffer view;
    if (PyObject_GetBuffer(obj, &view, PyBUF_RECORDS_RO) != 0) {
        PyErr_Clear();
        return -1;
    }
    int ok = view.ndim == 2 && view.format && strcmp(view.format, "d") == 0 &&
             view.itemsize == (Py_ssize_t)sizeof(double);
    if (ok && check) ok = view.shape[0] == rows && view.shape[1] == cols;
    if (ok && !check) {
        *r_out = (int)view.shape[0];
        *c_out = (int)view.shape[1];
        ok = view.shape[0] <= 1000 && view.shape[1] <= 1000;
    }
    if (ok && dst) {
        const char *base = (const char *)view.buf;
        for (Py_ssize_t i = 0; i < view.shape[0]; i++)
            for (Py_ssize_t j = 0; j < view.shape[1]; j++) {
                double v;
                memcpy(&v, base + i * view.strides[0] + j * view.strides[1], sizeof(double));
                if (!isfinite(v)) ok = 0;
                dst[i + j * view.shape[0]] = v;
            }
    }
    PyBuffer_Release(&view);
    return ok ? 0 : -1;
}

/* A list of k doubles (column-major data as it is stored); NULL on error. */
static PyObject *float_list(const double *x, size_t k) {
    PyObject *out = PyList_New((Py_ssize_t)k);
    for (size_t i = 0; out && i < k; i++) {
        PyObject *v = PyFloat_FromDouble(x[i]);
        if (!v) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, (Py_ssize_t)i, v);
    }
    return out;
}

/* form(a, b, c, d): the set-up alone, (t, zb, cz, poles, blocks) with t, zb, cz as
 * column-major lists, poles a list of complex, blocks a list of (start, size); None if
 * not handled. */
static PyObject *form_result(const Sys *s) {
    int n = s->n;
    PyObject *poles = PyList_New(n), *blocks = PyList_New(s->nblk);
    for (int i = 0; poles && i < n; i++)
        PyList_SET_ITEM(poles, i, PyComplex_FromDoubles(creal(s->poles[i]), cimag(s->poles[i])));
    for (int k = 0; blocks && k < s->nblk; k++)
        PyList_SET_ITEM(blocks, k, Py_BuildValue("(ii)", s->bstart[k], s->bsize[k]));
    PyObject *t = float_list(s->t, (size_t)n * n), *zb = float_list(s->zb, (size_t)n * s->m);
    PyObject *cz = float_list(s->cz, (size_t)s->p * n), *out = NULL;
    if (poles && blocks && t && zb && cz) out = PyTuple_Pack(5, t, zb, cz, poles, blocks);
    Py_XDECREF(poles);
    Py_XDECREF(blocks);
    Py_XDECREF(t);
    Py_XDECREF(zb);
    Py_XDECREF(cz);
    return out;
}

static PyObject *call(PyObject *args, int form_only) {
    PyObject *oa, *ob, *oc, *od;
    double tol = 0.5;
    if (form_only ? !PyArg_ParseTuple(args, "OOOO:form", &oa, &ob, &oc, &od)
                  : !PyArg_ParseTuple(args, "OOOOd:hinf", &oa, &ob, &oc, &od, &tol))
        return NULL;
    int n, n2, m, p;
    if (get_matrix(oa, 0, 0, 0, NULL, &n, &n2) || n != n2 || n < 1 || n > NMAX) Py_RETURN_NONE;
    if (get_matrix(od, 0, 0, 0, NULL, &p, &m) || p < 1 || m < 1 || p > PMMAX || m > PMMAX)
        Py_RETURN_NONE;
    int mx = p > m ? p : m, mn = p < m ? p : m, n2h = 2 * n;
    /* workspace sizes */
    int lwork_dgees = 0, lwork_dgeev = 0, lwork_dggev = 0, lwork_z = 0, info = 0, one = 1;
    double q1 = 0.0, dummy = 0.0;
    {
        char jv = 'V', sn = 'N', jn = 'N';
        int sdim, bw;
        p_dgees(&jv, &sn, dummy_select, &n, &dummy, &n, &sdim, &dummy, &dummy, &dummy, &n, &q1,
                &(int){-1}, &bw, &info);
        lwork_dgees = info == 0 ? (int)q1 + 1 : 0;
        q1 = 0.0;
        p_dgeev(&jn, &jn, &n2h, &dummy, &n2h, &dummy, &dummy, &dummy, &one, &dummy, &one, &q1,
                &(int){-1}, &info);
        lwork_dgeev = info == 0 ? (int)q1 + 1 : 0;
        q1 = 0.0;
        int np_ = 2 * n + m + p;
        p_dggev(&jn, &jn, &np_, &dummy, &np_, &dummy, &np_, &dummy, &dummy, &dummy, &dummy, &one,
                &dummy, &one, &q1, &(int){-1}, &info);
        lwork_dggev = info == 0 ? (int)q1 + 1 : 0;
        if (lwork_dggev < 8 * np_) lwork_dggev = 8 * np_;
        if (!lwork_dgees || !lwork_dgeev) Py_RETURN_NONE;
        cplx zq = 0.0, zd = 0.0;
        char js = 'S';
        int ldvt = mn;
        double rd = 0.0;
        p_zgesvd(&js, &js, &p, &m, &zd, &p, &rd, &zd, &p, &zd, &ldvt, &zq, &(int){-1}, &rd, &info);
        lwork_z = info == 0 ? (int)creal(zq) + 1 : 0;
        if (lwork_z < 2 * mn + mx) lwork_z = 2 * mn + mx;
    }
    size_t nn = (size_t)n * n, nm = (size_t)n * m, pn = (size_t)p * n, pmz = (size_t)p * m;
    size_t ham = (size_t)n2h * n2h;
    size_t extra = (size_t)m * m + (size_t)p * p + 2 * nm + 2 * pn + 2 * (size_t)m * n + pn + mx;
    size_t lwork = ham + 2 * (size_t)n2h + (size_t)lwork_dgeev + extra + 8;
    /* balancing: (n+1)^2 + n+1; components: a k x k block, its Z and k x n products */
    size_t need_setup =
        (size_t)(n + 1) * (n + 1) + (n + 1) + 3 * nn + 2 * (size_t)n + (size_t)lwork_dgees;
    if (lwork < need_setup) lwork = need_setup;
    size_t npen = 2 * (size_t)n + m + p, need_pencil = 2 * npen * npen + 3 * npen + lwork_dggev;
    if (lwork < need_pencil) lwork = need_pencil;
    size_t doubles = 4 * nn + 2 * nm + 2 * pn + pmz + lwork + (size_t)mn + 5 * (size_t)mn + 2 * mx;
    size_t cplxs = (size_t)n + 3 * nm + 3 * pmz + pmz + (size_t)p * mn + (size_t)mn * m +
                   (size_t)lwork_z;
    size_t bytes = sizeof(double) * doubles + sizeof(cplx) * cplxs + sizeof(int) * 2 * (size_t)n;
    char *mem = PyMem_Calloc(1, bytes + 64);
    if (!mem) return PyErr_NoMemory();
    cplx *z = (cplx *)mem; /* complex arrays first (alignment) */
    Sys s;
    memset(&s, 0, sizeof(s));
    s.n = n;
    s.m = m;
    s.p = p;
    s.vector = p == 1 || m == 1;
    s.poles = z; z += n;
    s.y1 = z; z += nm;
    s.y2 = z; z += nm;
    s.y3 = z; z += nm;
    s.g = z; z += pmz;
    s.g1 = z; z += pmz;
    s.g2 = z; z += pmz;
    s.sa = z; z += pmz;
    s.su = z; z += (size_t)p * mn;
    s.svt = z; z += (size_t)mn * m;
    s.swork = z; z += lwork_z;
    s.slwork = lwork_z;
    double *r = (double *)z;
    s.a = r; r += nn;
    s.t = r; r += nn;
    s.q = r; r += nn;
    r += nn;
    s.b = r; r += nm;
    s.zb = r; r += nm;
    s.c = r; r += pn;
    s.cz = r; r += pn;
    s.d = r; r += pmz;
    s.ss = r; r += mn;
    s.srwork = r; r += 5 * (size_t)mn + 2 * mx;
    double *work = r; r += lwork;
    int *ints = (int *)r;
    s.bstart = ints;
    s.bsize = ints + n;
    int d1, d2;
    PyObject *result = NULL;
    if (get_matrix(oa, n, n, 1, s.a, &d1, &d2) || get_matrix(ob, n, m, 1, s.b, &d1, &d2) ||
        get_matrix(oc, p, n, 1, s.c, &d1, &d2) || get_matrix(od, p, m, 1, s.d, &d1, &d2) ||
        !(tol > 0.0 && tol < 1.0)) {
        PyMem_Free(mem);
        Py_RETURN_NONE;
    }
    if (form_only) {
        result = setup(&s, work, (int)lwork) == 0 ? form_result(&s) : (Py_INCREF(Py_None), Py_None);
        PyMem_Free(mem);
        return result;
    }
    double value = 0.0, peak = 0.0;
    int status = norm(&s, tol, work, (int)lwork, &value, &peak);
    PyMem_Free(mem);
    if (status != 0 || s.fail) Py_RETURN_NONE;
    result = Py_BuildValue("(dd)", value, peak);
    return result;
}

static PyObject *py_hinf(PyObject *self, PyObject *args) {
    (void)self;
    return call(args, 0);
}

static PyObject *py_form(PyObject *self, PyObject *args) {
    (void)self;
    return call(args, 1);
}

static PyObject *py_hamiltonian_count(PyObject *self, PyObject *args) {
    (void)self;
    (void)args;
    return PyLong_FromLongLong(hamiltonian_count);
}

static PyMethodDef methods[] = {
    {"hinf", py_hinf, METH_VARARGS,
     "hinf(a, b, c, d, rtol) -> (value, peak) or None: the H-infinity norm of a small "
     "continuous-time system (afcsynth.norms.hinf_norm's algorithm), None if not handled."},
    {"form", py_form, METH_VARARGS,
     "form(a, b, c, d) -> (t, zb, cz, poles, blocks) or None: the kernel's balanced "
     "quasi-triangular form (t, zb, cz column-major lists), for tests."},
    {"hamiltonian_count", py_hamiltonian_count, METH_NOARGS,
     "Number of Hamiltonian eigenvalue problems solved by hinf since import."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_hinf_small",
                                    "Compiled H-infinity norm of small systems (issue 18).", -1,
                                    methods, NULL, NULL, NULL, NULL};

static void *capsule_pointer(PyObject *capi, const char *name) {
    PyObject *cap = PyDict_GetItemString(capi, name);
    if (!cap) {
        PyErr_Format(PyExc_ImportError, "scipy.linalg.cython_lapack has no %s", name);
        return NULL;
    }
    return PyCapsule_GetPointer(cap, PyCapsule_GetName(cap));
}

PyMODINIT_FUNC PyInit__hinf_small(void) {
    PyObject *lapack = PyImport_ImportModule("scipy.linalg.cython_lapack");
    if (!lapack) return NULL;
    PyObject *capi = PyObject_GetAttrString(lapack, "__pyx_capi__");
    Py_DECREF(lapack);
    if (!capi) return NULL;
    p_dgebal = (dgebal_t *)capsule_pointer(capi, "dgebal");
    p_dgees = p_dgebal ? (dgees_t *)capsule_pointer(capi, "dgees") : NULL;
    p_dgeev = p_dgees ? (dgeev_t *)capsule_pointer(capi, "dgeev") : NULL;
    p_dgesv = p_dgeev ? (dgesv_t *)capsule_pointer(capi, "dgesv") : NULL;
    p_zgesvd = p_dgesv ? (zgesvd_t *)capsule_pointer(capi, "zgesvd") : NULL;
    p_dggev = p_zgesvd ? (dggev_t *)capsule_pointer(capi, "dggev") : NULL;
    Py_DECREF(capi);
    if (!p_dggev) return NULL;
    PyObject *mod = PyModule_Create(&module);
    if (mod && PyModule_AddIntConstant(mod, "NMAX", NMAX) != 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}

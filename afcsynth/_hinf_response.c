/* sigma_max on the quasi-triangular form, its derivatives, the Newton polish, the
 * golden-section search and small helpers of afcsynth._hinf_small. */
#include "_hinf_small.h"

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
double smax(Sys *s, const cplx *g, int want_vectors) {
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
double sigma(Sys *s, double w) {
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
void golden(Sys *s, double lo, double w0, double hi, double stop, double *g, double *w) {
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
int polish(Sys *s, const double *ws, int k, double *out) {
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
int unique(double *v, int k) {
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
int best_index(const double *w, const double *g, int k) {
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
int top_candidates(const double *w, const double *g, int k, double *top) {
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
void block_roots(double a, double b, double c, double d, cplx *r1, cplx *r2) {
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

int dummy_select(double *x, double *y) {
    (void)x;
    (void)y;
    return 0;
}

/* The level test of afcsynth._hinf_small (afcsynth._hamiltonian.crossings). */
#include "_hinf_small.h"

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
int crossings(Sys *s, double gamma, double d_sigma, double *out, double *work, int lwork) {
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

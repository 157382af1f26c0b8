/* The set-up of afcsynth._hinf_small: balancing, components, Schur forms, poles. */
#include "_hinf_small.h"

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
int setup(Sys *s, double *work, int lwork) {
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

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
#include "_hinf_small.h"

dgebal_t *p_dgebal;
dgees_t *p_dgees;
dgeev_t *p_dgeev;
dgesv_t *p_dgesv;
zgesvd_t *p_zgesvd;
dggev_t *p_dggev;
long long hamiltonian_count = 0;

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
    size_t doubles = 3 * nn + 2 * nm + 2 * pn + pmz + lwork + (size_t)mn + 5 * (size_t)mn + 2 * mx;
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

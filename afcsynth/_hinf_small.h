/* Shared declarations of the compiled H-infinity kernel afcsynth._hinf_small (see
 * _hinf_small.c for what it computes). The functions are split by concept:
 * _hinf_response.c (sigma_max on the quasi-triangular form, its derivatives, the Newton
 * polish and the golden-section search), _hinf_form.c (the set-up: balancing,
 * components, Schur forms), _hinf_level.c (the Hamiltonian / even-pencil level test),
 * _hinf_small.c (the level-set iteration and the Python interface). Every symbol but
 * PyInit__hinf_small is hidden (-fvisibility=hidden in setup.py). */
#ifndef AFCSYNTH_HINF_SMALL_H
#define AFCSYNTH_HINF_SMALL_H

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

extern dgebal_t *p_dgebal;
extern dgees_t *p_dgees;
extern dgeev_t *p_dgeev;
extern dgesv_t *p_dgesv;
extern zgesvd_t *p_zgesvd;
extern dggev_t *p_dggev;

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

extern long long hamiltonian_count;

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

double smax(Sys *s, const cplx *g, int want_vectors);
double sigma(Sys *s, double w);
void golden(Sys *s, double lo, double w0, double hi, double stop, double *g, double *w);
int polish(Sys *s, const double *ws, int k, double *out);
int unique(double *v, int k);
int best_index(const double *w, const double *g, int k);
int top_candidates(const double *w, const double *g, int k, double *top);
void block_roots(double a, double b, double c, double d, cplx *r1, cplx *r2);
int dummy_select(double *x, double *y);
int setup(Sys *s, double *work, int lwork);
int crossings(Sys *s, double gamma, double d_sigma, double *out, double *work, int lwork);

#endif

"""The Hamiltonian level test of :func:`afcsynth.norms.hinf_norm` (level-set algorithm).

``gamma`` is a singular value of G(jω) iff jω is an eigenvalue of the Hamiltonian of
G/gamma (Boyd, Balakrishnan and Kabamba [1]); :func:`crossings` returns the frequencies
ω ≥ 0 of its (numerically) imaginary-axis eigenvalues. Built in place and handed to
LAPACK's dgeev/dggev directly: for the systems of a few states the scipy wrappers and
``np.block`` cost more than the eigenvalues.

References
----------
.. [1] S. Boyd, V. Balakrishnan and P. Kabamba, "A bisection method for computing the
   H-infinity norm of a transfer matrix and related problems", Math. Control Signals
   Systems 2:207-219, 1989.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import numpy.typing as npt
import scipy.linalg
from scipy.linalg import lapack

from afcsynth.lti._triangular import QuasiTriangular as _System

__all__ = ["crossings", "hamiltonian_eigs"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

_EPS = float(np.finfo(float).eps)

#: Relative part of the "eigenvalue is on the imaginary axis" test.  It is
#: deliberately generous: a falsely flagged eigenvalue only costs a few extra
#: frequency evaluations, a missed one could make the result too small.
_IMAG_RTOL = 1e-6

#: Absolute part of that test, in units of ``eps * ||H||_1``.
_IMAG_ATOL_EPS = 1e3

#: From this size on dgeev gets its optimal (blocked) workspace; below, dgehrd's
#: crossover (LAPACK's NX = 128) keeps it unblocked whatever the workspace.
_BLOCKED_MIN = 128


@functools.lru_cache(maxsize=64)
def _lwork(size: int) -> int:
    """dgeev's optimal workspace for eigenvalues only of a ``size`` × ``size`` matrix.

    The wrapper's default (4·size) makes dgehrd fall back to its unblocked code: 10 % of
    the eigenvalue time at 200 × 200 (5.5 against 5.0 ms, one thread).
    """
    if size < _BLOCKED_MIN:
        return max(1, 4 * size)
    work, info = lapack.dgeev_lwork(size, compute_vl=0, compute_vr=0)
    return max(4 * size, int(work)) if info == 0 else max(1, 4 * size)


def hamiltonian_eigs(
    sys: _System, gamma: float, *, pencil: bool = False
) -> tuple[ComplexArray, float]:
    """Eigenvalues of the Hamiltonian of ``G / gamma`` and a norm of it.

    ``gamma`` is a singular value of ``G(jw)`` iff ``jw`` is an eigenvalue.
    For ``D = 0`` the explicit Hamiltonian
    ``[[A, B B^T / gamma], [-C^T C / gamma, -A^T]]`` is used; for
    ``sigma_max(D) <= gamma / 2`` the explicit one of Boyd, Balakrishnan and Kabamba
    [1] with ``R = Ds^T Ds - I`` and ``S = Ds Ds^T - I`` (``Ds = D / gamma``; both
    inverses well conditioned), ``[[A - Bs R^-1 Ds^T Cs, -Bs R^-1 Bs^T],
    [Cs^T S^-1 Cs, -(A - Bs R^-1 Ds^T Cs)^T]]`` (``Bs = B / sqrt(gamma)``,
    ``Cs = C / sqrt(gamma)``); otherwise the equivalent even pencil (no inversion of
    ``gamma^2 I - D^T D``, which is nearly singular when the peak is at infinity);
    ``pencil=True`` forces the pencil.
    """
    a, b, c, d = sys.a, sys.b, sys.c, sys.d
    n = sys.n
    p, m = d.shape
    rg = math.sqrt(gamma)
    bs = b / rg
    cs = c / rg
    ds = d / gamma
    zero_d = not np.any(d)
    if not pencil and (zero_d or np.linalg.norm(ds, 2) <= 0.5):
        h = np.empty((2 * n, 2 * n))
        if zero_d:
            h[:n, :n] = a
            h[:n, n:] = bs @ bs.T
            h[n:, :n] = -(cs.T @ cs)
        else:  # R = DsᵀDs − I and S = DsDsᵀ − I are well conditioned (eigenvalues ≤ −3/4)
            r = ds.T @ ds - np.eye(m)
            rb = np.linalg.solve(r, bs.T)
            h[:n, :n] = a - bs @ np.linalg.solve(r, ds.T @ cs)
            h[:n, n:] = -(bs @ rb)
            h[n:, :n] = cs.T @ np.linalg.solve(ds @ ds.T - np.eye(p), cs)
        h[n:, n:] = -h[:n, :n].T
        hnorm = float(np.max(np.sum(np.abs(h), axis=0)))
        wr, wi, _, _, info = lapack.dgeev(h, compute_vl=0, compute_vr=0, lwork=_lwork(2 * n))
        if info != 0:
            return scipy.linalg.eigvals(h, check_finite=False), hnorm
        return wr + 1j * wi, hnorm
    size = 2 * n + m + p
    mm = np.zeros((size, size))
    i1, i2, i3 = n, 2 * n, 2 * n + m
    mm[:i1, :i1] = a
    mm[:i1, i2:i3] = bs
    mm[i1:i2, i1:i2] = -a.T
    mm[i1:i2, i3:] = -cs.T
    mm[i2:i3, i1:i2] = bs.T
    mm[i2:i3, i2:i3] = -np.eye(m)
    mm[i2:i3, i3:] = ds.T
    mm[i3:, :i1] = cs
    mm[i3:, i2:i3] = ds
    mm[i3:, i3:] = -np.eye(p)
    nn = np.zeros((size, size))
    nn[:i2, :i2] = np.eye(i2)
    hnorm = float(np.max(np.sum(np.abs(mm), axis=0)))
    ar, ai, beta, _, _, _, info = lapack.dggev(mm, nn, compute_vl=0, compute_vr=0)
    if info != 0:
        alpha, beta = scipy.linalg.eigvals(mm, nn, homogeneous_eigvals=True, check_finite=False)
    else:
        alpha = ar + 1j * ai
    ok = beta != 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lam = alpha[ok] / beta[ok]
    return lam[np.isfinite(lam)], hnorm


def crossings(sys: _System, gamma: float) -> FloatArray:
    """Frequencies ``w >= 0`` where some singular value of G(jw) may equal gamma."""
    lam, hnorm = hamiltonian_eigs(sys, gamma)
    tol = _IMAG_RTOL * np.abs(lam) + _IMAG_ATOL_EPS * _EPS * hnorm
    on_axis = np.abs(lam.real) <= tol
    return np.unique(np.abs(lam[on_axis].imag))

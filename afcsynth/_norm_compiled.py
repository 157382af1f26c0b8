"""The compiled kernel of :func:`afcsynth.norms.hinf_norm` for small systems (issue 18 item 6).

``afcsynth/_hinf_small.c`` runs the whole norm of a system of 1 to :data:`MAX_STATES`
states (and at most 64 inputs and outputs) in one call, with the steps of the Python
path: the balancing of :func:`afcsynth._norm_start.prepare`, its strongly connected
components in the same order, the block upper triangular form with a real Schur form by
dgees for each component of three or more states (one or two states kept as given), the
poles, the stability test and the seeds of :mod:`afcsynth._level_set`, σ_max by the
quasi-triangular back substitution of :func:`afcsynth.lti._triangular.evaluate`, and the
level test of :func:`afcsynth._hamiltonian.crossings` (its explicit Hamiltonian or its
even pencil, its "imaginary" classification) with the test points and midpoints of the
level-set iteration. One difference: the start point is polished by Newton steps on
σ_max of the Schur form itself instead of the eigenbasis (which on the Python path only
locates peaks; every value there is σ_max of the Schur form too).

The kernel answers None for what it does not handle — B = 0 or C = 0, a flat zero
response, a non-finite number (also an intermediate that over- or underflows: σ_max
outside about 1e−154…1e154, where its square does), a LAPACK failure, the iteration
limit — and the caller then runs the Python path unchanged. It uses the CPython
C API and the buffer protocol only and takes LAPACK from SciPy's
``scipy.linalg.cython_lapack`` capsules at import time, so it links against nothing but
Python; ``setup.py`` builds it as an optional extension, and on a machine without a C
compiler :data:`AVAILABLE` is False and every norm takes the Python path (with the times
docs/performance.md gives for it).
"""

from __future__ import annotations

from typing import Any

__all__ = ["AVAILABLE", "MAX_STATES", "THREADS_FROM", "hamiltonian_count", "hinf_norm"]

try:
    from afcsynth import _hinf_small
except ImportError:  # built without a C compiler (or a SciPy without the LAPACK capsules)
    _hinf_small = None  # type: ignore[assignment]

#: Whether the extension ``afcsynth._hinf_small`` is built and loads.
AVAILABLE: bool = _hinf_small is not None

#: Largest order the kernel takes: LAPACK's dgees and dhseqr stay on their unblocked paths
#: (below NMIN = 75, so the Schur form is the one scipy computes); measured within 2× of
#: AB13DD up to order 50 (docs/performance.md).
MAX_STATES = 64

#: From this order the kernel runs with BLAS limited by afcsynth's thread rule. Measured
#: with the pools at one thread per core (2 cores, load ≈ 1): up to 45 states the same
#: time as with one thread, at 50 states 157 ms instead of 2.0 ms, at 64 29 ms instead
#: of 3.3 (OpenBLAS threads the small products of LAPACK's multishift QR, dlaqr0, which
#: dhseqr uses from 75 rows of the Hamiltonian on).
THREADS_FROM = 32


def hinf_norm(a: Any, b: Any, c: Any, d: Any, tol: float) -> tuple[float, float] | None:
    """``(value, peak)`` of :func:`afcsynth.norms.hinf_norm` from the kernel, or None.

    Parameters
    ----------
    a, b, c, d : ndarray
        Validated 2-D float64 arrays (n×n, n×m, p×n, p×m), any strides.
    tol : float
        The relative tolerance, checked by the caller (``0 < tol < 1``).

    From :data:`THREADS_FROM` states the call runs inside :func:`afcsynth._threads.blas_threads`
    (one thread below 2000 states); below, where it would cost ~8 µs (half the call at
    n = 2), without it.
    """
    n = a.shape[0]
    if _hinf_small is None or not 1 <= n <= MAX_STATES:
        return None
    if n < THREADS_FROM:
        return _hinf_small.hinf(a, b, c, d, tol)
    from afcsynth._threads import blas_threads

    with blas_threads(n):
        return _hinf_small.hinf(a, b, c, d, tol)


def hamiltonian_count() -> int:
    """Hamiltonian eigenvalue problems the kernel has solved since import (0 without it)."""
    return 0 if _hinf_small is None else _hinf_small.hamiltonian_count()

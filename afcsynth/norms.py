"""H-infinity norm and peak-gain evaluation of continuous-time LTI systems.

The H-infinity norm of a stable continuous-time system
``G(s) = C (sI - A)^{-1} B + D`` is the peak over frequency of the largest
singular value of its frequency response, ``sup_w sigma_max(G(jw))``.

This module implements it directly on numpy/scipy instead of delegating to
python-control: ``control.norm(sys, "inf")`` (0.10.2) returns ``inf`` for the
stable ``1/(s^2 + 1e-9 s + 1)``, and its ``method="scipy"`` gives 1.1547003
instead of ``2/sqrt(3) = 1.1547005`` for ``1/(s^2 + s + 1)``.

* :func:`hinf_norm` -- the Boyd-Balakrishnan / Bruinsma-Steinbuch
  level-set (Hamiltonian) algorithm, returning the norm and its peak
  frequency.
* :func:`sigma_max` -- accurate evaluation of ``sigma_max(G(jw))`` on an
  array of frequencies.

Both accept a ``control.StateSpace``, a ``control.TransferFunction`` or a
tuple ``(A, B, C, D)`` of real arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.optimize
import scipy.sparse
import scipy.sparse.csgraph

from afcsynth.errors import (
    DimensionError,
    ImproperSystemError,
    NonFiniteError,
    UnsupportedSystemError,
)

__all__ = ["hinf_norm", "sigma_max"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

_EPS = float(np.finfo(float).eps)

#: A pole counts as unstable when ``Re(p) >= -_STAB_TOL * max(|p|, ||A||_1)``
#: (``A`` balanced), i.e. poles on the axis up to rounding are unstable.
_STAB_TOL = 1e-14

#: Relative part of the "eigenvalue is on the imaginary axis" test.  It is
#: deliberately generous: a falsely flagged eigenvalue only costs a few extra
#: frequency evaluations, a missed one could make the result too small.
_IMAG_RTOL = 1e-6

#: Absolute part of that test, in units of ``eps * ||H||_1``.
_IMAG_ATOL_EPS = 1e3

#: Maximum number of level-set (Hamiltonian) iterations per pass.
_MAX_ITER = 60

#: Above this many poles only the least damped ones seed the lower bound.
_MAX_SEED_POLES = 200

#: Frequencies are processed in chunks of about this many complex entries.
_CHUNK_ENTRIES = 1_000_000


@dataclass(frozen=True)
class _System:
    """A validated, balanced state-space system plus its quasi-triangular form."""

    a: FloatArray  # balanced A (n x n)
    b: FloatArray  # balanced B (n x m)
    c: FloatArray  # balanced C (p x n)
    d: FloatArray  # D (p x m)
    t: FloatArray  # quasi-triangular form of a, a = q t q^T (q orthogonal)
    zb: FloatArray  # q^T b
    cz: FloatArray  # c q
    blocks: tuple[tuple[int, int], ...]  # diagonal blocks of t: (start, size)
    poles: ComplexArray  # eigenvalues of a, computed blockwise from t

    @property
    def n(self) -> int:
        return int(self.a.shape[0])


# --------------------------------------------------------------------------
# Input handling
# --------------------------------------------------------------------------


def _as_real_matrix(name: str, value: Any) -> FloatArray:
    """Convert ``value`` to a finite real float array (at most 2-D)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise DimensionError(
            f"{name} could not be converted to a numeric array ({exc}); pass a real 2-D array."
        ) from exc
    if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
        raise DimensionError(
            f"{name} has non-numeric entries (dtype {arr.dtype}); pass a real 2-D array."
        )
    if np.iscomplexobj(arr):
        if np.any(arr.imag != 0):
            raise UnsupportedSystemError(
                f"{name} has complex entries; only real systems are supported."
            )
        arr = arr.real
    arr = np.asarray(arr, dtype=float)
    if arr.ndim > 2:
        raise DimensionError(
            f"{name} has {arr.ndim} dimensions (shape {arr.shape}); pass a 2-D array."
        )
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].flat[0]
        raise NonFiniteError(
            f"{name} contains a non-finite entry ({bad}); every entry of A, B, C and D must be "
            "finite."
        )
    return arr


def _check_dt(sys: Any) -> None:
    dt = getattr(sys, "dt", 0)
    if dt is None or (not isinstance(dt, bool) and dt == 0):
        return
    raise UnsupportedSystemError(
        f"system has dt={dt!r}, i.e. it is discrete-time; only continuous-time systems "
        "(dt=0 or None) are supported. Convert it with control.d2c or pass the "
        "continuous-time model."
    )


def _siso_tf_abcd(system: Any) -> tuple[Any, Any, Any, Any]:
    """Controller canonical form of a SISO transfer function from its coefficients."""
    num = np.atleast_1d(np.squeeze(np.asarray(system.num[0][0], dtype=float)))
    den = np.atleast_1d(np.squeeze(np.asarray(system.den[0][0], dtype=float)))
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise NonFiniteError(
            f"transfer function has non-finite coefficients (num={num.tolist()}, "
            f"den={den.tolist()}); every coefficient must be finite."
        )
    den = np.trim_zeros(den, "f")
    num = np.trim_zeros(num, "f")
    if den.size == 0:
        raise DimensionError("transfer function has a zero denominator; pass a proper one.")
    if num.size > den.size:
        raise ImproperSystemError(
            f"transfer function is improper (numerator degree {num.size - 1} > denominator "
            f"degree {den.size - 1}); its H-infinity norm is infinite. Pass a proper system."
        )
    n = den.size - 1
    lead = den[0]
    a_coef = den[1:] / lead
    b_coef = np.zeros(n + 1)
    if num.size:
        b_coef[n + 1 - num.size :] = num / lead
    d = np.array([[b_coef[0]]])
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), d
    a = np.zeros((n, n))
    a[0, :] = -a_coef
    a[np.arange(1, n), np.arange(n - 1)] = 1.0
    b = np.zeros((n, 1))
    b[0, 0] = 1.0
    c = (b_coef[1:] - b_coef[0] * a_coef)[None, :]
    return a, b, c, d


def _abcd_from_system(system: Any) -> tuple[Any, Any, Any, Any]:
    """Extract raw (A, B, C, D) from a supported system description."""
    if isinstance(system, (tuple, list)):
        if len(system) != 4:
            raise DimensionError(
                f"a tuple system must be (A, B, C, D); got a sequence of length {len(system)}."
            )
        return system[0], system[1], system[2], system[3]

    import control  # local import: tuple input works without python-control

    if isinstance(system, control.StateSpace):
        _check_dt(system)
        return system.A, system.B, system.C, system.D
    if isinstance(system, control.TransferFunction):
        _check_dt(system)
        if system.ninputs == 1 and system.noutputs == 1:
            # From the exact coefficients: control.ss() may go through slycot's
            # TD04AD, which perturbs them (8e-8 relative for 1/(s^2 + 1e-9 s + 1)).
            return _siso_tf_abcd(system)
        try:
            ss = control.ss(system)
        except Exception as exc:
            raise UnsupportedSystemError(
                f"could not convert the MIMO transfer function to state space ({exc}); pass a "
                "control.StateSpace or a tuple (A, B, C, D)."
            ) from exc
        return ss.A, ss.B, ss.C, ss.D
    raise UnsupportedSystemError(
        f"unsupported system type {type(system).__name__}; pass a control.StateSpace, a "
        "control.TransferFunction or a tuple (A, B, C, D)."
    )


def _validated_abcd(system: Any) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Return finite real (A, B, C, D) with consistent shapes."""
    a_raw, b_raw, c_raw, d_raw = _abcd_from_system(system)
    a = _as_real_matrix("A", a_raw)
    b = _as_real_matrix("B", b_raw)
    c = _as_real_matrix("C", c_raw)
    d = _as_real_matrix("D", d_raw)

    if a.size == 0:
        if b.size or c.size:
            raise DimensionError(
                f"A is empty (no states) but B has shape {b.shape} and C has shape {c.shape}; "
                "pass empty B and C for a static system."
            )
        d = np.atleast_2d(d)
        p, m = d.shape
        return np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0)), d

    a = np.atleast_2d(a)
    if a.shape[0] != a.shape[1]:
        raise DimensionError(f"A must be square; got shape {a.shape}.")
    n = a.shape[0]
    b = b[:, None] if b.ndim == 1 else np.atleast_2d(b)
    c = c[None, :] if c.ndim == 1 else np.atleast_2d(c)
    if b.shape[0] != n:
        raise DimensionError(
            f"B has shape {b.shape} but A is {n}x{n}; B must have {n} rows (n x m)."
        )
    if c.shape[1] != n:
        raise DimensionError(
            f"C has shape {c.shape} but A is {n}x{n}; C must have {n} columns (p x n)."
        )
    p, m = c.shape[0], b.shape[1]
    if d.ndim == 0 or (d.size == 1 and d.item() == 0):
        d = np.full((p, m), float(d.item()))
    d = np.atleast_2d(d)
    if d.shape != (p, m):
        raise DimensionError(
            f"D has shape {d.shape} but B and C imply {p} output(s) and {m} input(s); D must "
            f"be {p} x {m}."
        )
    return a, b, c, d


def _balance(
    a: FloatArray, b: FloatArray, c: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Diagonal state scaling (powers of two) of ``[[A, B], [C, 0]]``.

    LAPACK's ``gebal`` is applied to the ``(n+1) x (n+1)`` matrix
    ``[[|A|, r], [k, 0]]`` where ``r_i = ||B[i, :]||`` and ``k_j = ||C[:, j]||``.
    Its scaling ``diag(s_1..s_n, s_{n+1})`` corresponds exactly to the state
    similarity ``T = diag(s_1..s_n) / s_{n+1}`` of the system, so rows and
    columns of A, B and C are balanced together (cf. SLICOT TB01ID).  The
    scaling is exact (powers of two) and leaves the transfer function
    unchanged.
    """
    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = np.abs(a)
    if b.shape[1]:
        aug[:n, n] = np.linalg.norm(b, axis=1)
    if c.shape[0]:
        aug[n, :n] = np.linalg.norm(c, axis=0)
    _, (scale, _) = scipy.linalg.matrix_balance(aug, permute=False, separate=True)
    s = np.asarray(scale[:n] / scale[n], dtype=float)
    return a * (s[None, :] / s[:, None]), b / s[:, None], c * s[None, :]


def _topological_components(a: FloatArray) -> list[npt.NDArray[np.intp]]:
    """Strongly connected components of the graph of ``a``, in block order.

    Permuting the states component by component in the returned order makes
    ``a`` block upper triangular (an entry ``a[i, j] != 0`` only links a
    component to itself or to a later one).
    """
    n = a.shape[0]
    nz = a != 0
    ncomp, labels = scipy.sparse.csgraph.connected_components(
        scipy.sparse.csr_matrix(nz), directed=True, connection="strong"
    )
    if ncomp == 1:
        return [np.arange(n)]
    ind = scipy.sparse.csr_matrix((np.ones(n), (np.arange(n), labels)), shape=(n, ncomp))
    links = ind.T @ scipy.sparse.csr_matrix(nz.astype(float)) @ ind
    adj = np.asarray(links.toarray()) > 0
    np.fill_diagonal(adj, False)
    indeg = adj.sum(axis=0)
    done = np.zeros(ncomp, dtype=bool)
    order: list[int] = []
    for _ in range(ncomp):
        ready = np.flatnonzero((indeg == 0) & ~done)
        comp = int(ready[0])
        done[comp] = True
        order.append(comp)
        indeg = indeg - adj[comp]
    return [np.flatnonzero(labels == comp) for comp in order]


def _quasi_blocks(t: FloatArray, offset: int) -> list[tuple[int, int]]:
    """1x1 / 2x2 diagonal blocks of a real Schur factor ``t``."""
    n = t.shape[0]
    blocks = []
    i = 0
    while i < n:
        if i + 1 < n and t[i + 1, i] != 0.0:
            blocks.append((offset + i, 2))
            i += 2
        else:
            blocks.append((offset + i, 1))
            i += 1
    return blocks


def _block_roots(blk: FloatArray) -> tuple[complex, complex]:
    """Eigenvalues of a real 2x2 block.

    The real part of a complex pair is the exact half-trace, so a lightly
    damped mode ``[[0, 1], [-w^2, -2 zeta w]]`` keeps its damping exactly.
    """
    a, b, c, d = (float(x) for x in blk.ravel())
    mid = 0.5 * (a + d)
    half = 0.5 * (a - d)
    disc = half * half + b * c
    if disc < 0.0:
        # LAPACK-standardized blocks (a == d, b * c < 0): as in dlanv2.
        beta = math.sqrt(abs(b)) * math.sqrt(abs(c)) if half == 0.0 else math.sqrt(-disc)
        return complex(mid, beta), complex(mid, -beta)
    root = math.sqrt(disc)
    if mid == 0.0:
        return complex(root, 0.0), complex(-root, 0.0)
    # Avoid cancellation in the smaller root: r1 * r2 = a d - b c.
    big = mid + math.copysign(root, mid)
    small = (a * d - b * c) / big
    return complex(big, 0.0), complex(small, 0.0)


def _quasi_triangular(
    a: FloatArray,
) -> tuple[FloatArray, FloatArray, tuple[tuple[int, int], ...], ComplexArray]:
    """Orthogonal ``q`` and quasi-triangular ``t = q^T a q`` with its blocks.

    ``a`` is first permuted to block upper triangular form along the
    strongly connected components of its sparsity graph.  Components of size
    one or two are kept untouched (exact data, in particular the exact trace
    of a 2x2 mode); larger ones are reduced to real Schur form.  Returns
    ``(t, q, blocks, poles)`` where ``blocks`` lists the 1x1/2x2 diagonal
    blocks as ``(start, size)`` and ``poles`` the eigenvalues in that order.
    """
    n = a.shape[0]
    comps = _topological_components(a)
    perm = np.concatenate(comps)
    t = a[np.ix_(perm, perm)].copy()
    q = np.eye(n)[:, perm]
    blocks: list[tuple[int, int]] = []
    start = 0
    for comp in comps:
        size = comp.size
        stop = start + size
        if size <= 2:
            blocks.append((start, size))
        else:
            tb, zb = scipy.linalg.schur(t[start:stop, start:stop], output="real")
            zb = np.asarray(zb, dtype=float)
            t[start:stop, stop:] = zb.T @ t[start:stop, stop:]
            t[:start, start:stop] = t[:start, start:stop] @ zb
            t[start:stop, start:stop] = tb
            q[:, start:stop] = q[:, start:stop] @ zb
            blocks.extend(_quasi_blocks(np.asarray(tb, dtype=float), start))
        start = stop
    poles = np.empty(n, dtype=complex)
    for begin, size in blocks:
        if size == 1:
            poles[begin] = t[begin, begin]
        else:
            poles[begin], poles[begin + 1] = _block_roots(t[begin : begin + 2, begin : begin + 2])
    return t, q, tuple(blocks), poles


def _prepare(system: Any) -> _System:
    a, b, c, d = _validated_abcd(system)
    n = a.shape[0]
    if n == 0:
        return _System(
            a=a,
            b=b,
            c=c,
            d=d,
            t=np.zeros((0, 0)),
            zb=b,
            cz=c,
            blocks=(),
            poles=np.zeros(0, dtype=complex),
        )
    a, b, c = _balance(a, b, c)
    t, q, blocks, poles = _quasi_triangular(a)
    return _System(a=a, b=b, c=c, d=d, t=t, zb=q.T @ b, cz=c @ q, blocks=blocks, poles=poles)


# --------------------------------------------------------------------------
# Frequency response
# --------------------------------------------------------------------------


def _freqresp(sys: _System, w: FloatArray) -> ComplexArray:
    """Frequency response ``G(j w)`` as an array of shape ``(len(w), p, m)``.

    ``G(jw) = (C Q) (jw I - T)^{-1} (Q^T B) + D`` is evaluated by block back
    substitution with the quasi-triangular ``T = Q^T A Q``, vectorized over
    frequencies.
    The 1x1 and 2x2 diagonal blocks are inverted with their determinant
    written as a product ``(jw - p1)(jw - p2)`` over their poles, so the
    result keeps full relative accuracy close to lightly damped poles.
    Infinite frequencies give ``D``; a frequency that hits a pole exactly
    gives a non-finite entry.
    """
    p, m = sys.d.shape
    nw = w.shape[0]
    out = np.empty((nw, p, m), dtype=complex)
    out[...] = sys.d
    finite = np.isfinite(w)
    n = sys.n
    if n == 0 or m == 0 or p == 0 or not np.any(finite):
        return out
    idx = np.flatnonzero(finite)
    chunk = max(1, _CHUNK_ENTRIES // max(1, n * m))
    t = sys.t
    for lo in range(0, idx.size, chunk):
        sel = idx[lo : lo + chunk]
        k = sel.size
        # Columns ordered (input, frequency): column j <-> input j // k.
        s = np.tile(1j * w[sel], m)
        y = np.empty((n, m * k), dtype=complex)
        rhs_all = np.repeat(sys.zb, k, axis=1).astype(complex)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for start, size in reversed(sys.blocks):
                stop = start + size
                rhs = rhs_all[start:stop]
                if stop < n:
                    rhs = rhs + t[start:stop, stop:] @ y[stop:]
                if size == 1:
                    y[start] = rhs[0] / (s - t[start, start])
                else:
                    blk = t[start:stop, start:stop]
                    r1, r2 = sys.poles[start], sys.poles[start + 1]
                    det = (s - r1) * (s - r2)
                    sa = s - blk[0, 0]
                    sd = s - blk[1, 1]
                    y[start] = (sd * rhs[0] + blk[0, 1] * rhs[1]) / det
                    y[start + 1] = (blk[1, 0] * rhs[0] + sa * rhs[1]) / det
            g = sys.cz @ y  # (p, m*k)
        out[sel] = g.reshape(p, m, k).transpose(2, 0, 1) + sys.d
    return out


def _sigma(sys: _System, w: FloatArray) -> FloatArray:
    """Largest singular value of ``G(jw)`` for a 1-D array ``w``."""
    g = _freqresp(sys, w)
    p, m = sys.d.shape
    if p == 0 or m == 0:
        return np.zeros(w.shape[0])
    with np.errstate(invalid="ignore", over="ignore"):
        if p == 1 or m == 1:
            val = np.linalg.norm(g.reshape(g.shape[0], -1), axis=1)
        else:
            bad = ~np.all(np.isfinite(g), axis=(1, 2))
            g[bad] = 0.0
            val = np.linalg.svd(g, compute_uv=False)[:, 0]
            val[bad] = np.inf
    val = np.asarray(val, dtype=float)
    val[np.isnan(val)] = np.inf
    return val


def sigma_max(system_or_ABCD: Any, w: npt.ArrayLike) -> FloatArray:
    """Largest singular value of the frequency response at given frequencies.

    Parameters
    ----------
    system_or_ABCD : control.StateSpace, control.TransferFunction or tuple
        Continuous-time system, or a tuple ``(A, B, C, D)`` of real arrays
        (a 1-D ``B`` is a column, a 1-D ``C`` a row, a scalar ``D`` is
        broadcast).
    w : array_like
        Frequencies in rad/s (any shape).  ``inf`` evaluates ``D``.

    Returns
    -------
    numpy.ndarray
        ``sigma_max(G(1j * w))`` with the shape of ``w``.  Frequencies that
        coincide exactly with an imaginary-axis pole give ``inf``.

    Raises
    ------
    ValueError
        All of the following are ``ValueError`` (and ``AfcsynthError``):
        ``NonFiniteError`` if the system data or ``w`` contain NaN (or the
        data Inf), ``DimensionError`` if the shapes of A, B, C, D are
        inconsistent, ``ImproperSystemError`` for an improper transfer
        function, and :class:`UnsupportedSystemError` for a discrete-time
        system, complex data or an unsupported system type.

    Notes
    -----
    The state space is first balanced (exact power-of-two diagonal scaling)
    and brought once to quasi-triangular form ``A = Q T Q^T``: a permutation
    to block triangular form along the strongly connected components of the
    sparsity graph of ``A``, components of size one or two kept exactly as
    given, larger ones reduced to real Schur form; each frequency then
    costs a block back substitution (``O(n^2)`` per input), vectorized over
    frequencies.  The 2x2 blocks of complex pole pairs are inverted through
    the factored determinant ``(jw - p)(jw - conj(p))``, so the response
    stays accurate next to lightly damped poles.

    References
    ----------
    .. [1] A. J. Laub, "Efficient multivariable frequency response
       computations", IEEE Trans. Automatic Control 26(2):407-408, 1981.
    """
    sys = _prepare(system_or_ABCD)
    w_arr = np.asarray(w, dtype=float)
    if np.any(np.isnan(w_arr)):
        raise NonFiniteError("w contains NaN; pass real frequencies in rad/s (inf is allowed).")
    flat = np.abs(w_arr.reshape(-1))
    return _sigma(sys, flat).reshape(w_arr.shape)


# --------------------------------------------------------------------------
# H-infinity norm
# --------------------------------------------------------------------------


def _unstable_pole(sys: _System) -> complex | None:
    """Return the most unstable pole if the system is not strictly stable."""
    if sys.n == 0:
        return None
    poles = sys.poles
    anorm = float(np.max(np.sum(np.abs(sys.a), axis=0)))
    thresh = _STAB_TOL * np.maximum(np.abs(poles), anorm)
    bad = poles.real >= -thresh
    if not np.any(bad):
        return None
    cand = poles[bad]
    return complex(cand[int(np.argmax(cand.real))])


def _seed_frequencies(sys: _System) -> FloatArray:
    """Initial test frequencies (Bruinsma-Steinbuch plus all pole moduli)."""
    poles = sys.poles
    cands = [0.0]
    if poles.size:
        mag = np.abs(poles)
        im = np.abs(poles.imag)
        re = np.abs(poles.real)
        # Bruinsma & Steinbuch (1990): real poles only -> max |p|; otherwise
        # |p| of the complex pole maximizing |Im p / (Re p |p|)|.
        cplx = im > 0
        if np.any(cplx):
            score = np.where(cplx, im / np.maximum(re * mag, np.finfo(float).tiny), 0)
            cands.append(float(mag[int(np.argmax(score))]))
        else:
            cands.append(float(np.max(mag)))
        order = np.argsort(re / np.maximum(mag, np.finfo(float).tiny))
        keep = order[:_MAX_SEED_POLES]
        mag, im, re = mag[keep], im[keep], re[keep]
        cands.extend(mag.tolist())
        cands.extend(im[im > 0].tolist())
        # Resonance of a second-order mode: w_n sqrt(1 - 2 zeta^2).
        zeta = re / np.maximum(mag, np.finfo(float).tiny)
        res = (im > 0) & (zeta < math.sqrt(0.5))
        cands.extend((mag[res] * np.sqrt(1.0 - 2.0 * zeta[res] ** 2)).tolist())
    w = np.unique(np.asarray(cands, dtype=float))
    return w[np.isfinite(w)]


def _hamiltonian_eigs(sys: _System, gamma: float) -> tuple[ComplexArray, float]:
    """Eigenvalues of the Hamiltonian of ``G / gamma`` and a norm of it.

    ``gamma`` is a singular value of ``G(jw)`` iff ``jw`` is an eigenvalue.
    For ``D = 0`` the explicit Hamiltonian
    ``[[A, B B^T / gamma], [-C^T C / gamma, -A^T]]`` is used, otherwise the
    equivalent even pencil (no inversion of ``gamma^2 I - D^T D``, which is
    nearly singular when the peak is at infinity).
    """
    a, b, c, d = sys.a, sys.b, sys.c, sys.d
    n = sys.n
    p, m = d.shape
    rg = math.sqrt(gamma)
    bs = b / rg
    cs = c / rg
    if not np.any(d):
        h = np.block([[a, bs @ bs.T], [-(cs.T @ cs), -a.T]])
        hnorm = float(np.max(np.sum(np.abs(h), axis=0)))
        return scipy.linalg.eigvals(h, check_finite=False), hnorm
    ds = d / gamma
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
    alpha, beta = scipy.linalg.eigvals(mm, nn, homogeneous_eigvals=True, check_finite=False)
    ok = beta != 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lam = alpha[ok] / beta[ok]
    lam = lam[np.isfinite(lam)]
    hnorm = float(np.max(np.sum(np.abs(mm), axis=0)))
    return lam, hnorm


def _crossings(sys: _System, gamma: float) -> FloatArray:
    """Frequencies ``w >= 0`` where some singular value of G(jw) may equal gamma."""
    lam, hnorm = _hamiltonian_eigs(sys, gamma)
    tol = _IMAG_RTOL * np.abs(lam) + _IMAG_ATOL_EPS * _EPS * hnorm
    on_axis = np.abs(lam.real) <= tol
    return np.unique(np.abs(lam[on_axis].imag))


def _refine(
    sys: _System, w_pk: float, g_pk: float, w_seen: FloatArray, g_seen: FloatArray
) -> tuple[float, float]:
    """Local maximization of sigma_max around ``w_pk`` (Brent, in log w)."""
    if not (0.0 < w_pk < math.inf):
        return g_pk, w_pk
    finite = np.isfinite(w_seen) & (w_seen > 0) & (g_seen < g_pk)
    left = w_seen[finite & (w_seen < w_pk)]
    right = w_seen[finite & (w_seen > w_pk)]
    lo = float(left.max()) if left.size else w_pk / 4.0
    hi = float(right.min()) if right.size else w_pk * 4.0
    best = [g_pk, w_pk]

    def neg_sigma(x: float) -> float:
        w = math.exp(x)
        g = float(_sigma(sys, np.array([w]))[0])
        if g > best[0]:
            best[0], best[1] = g, w
        return -g

    x0 = math.log(w_pk)
    try:
        with np.errstate(all="ignore"):
            scipy.optimize.brent(
                neg_sigma, brack=(math.log(lo), x0, math.log(hi)), tol=1e-10, maxiter=100
            )
    except (ValueError, RuntimeError, OverflowError):  # invalid bracket / no convergence
        pass
    return best[0], best[1]


def _check_rtol(rtol: float) -> float:
    try:
        value = float(rtol)
    except (TypeError, ValueError) as exc:
        raise UnsupportedSystemError(f"rtol={rtol!r} is not a number; pass e.g. 1e-8.") from exc
    if not (math.isfinite(value) and 0.0 < value < 1.0):
        raise UnsupportedSystemError(f"rtol={rtol!r} must satisfy 0 < rtol < 1; pass e.g. 1e-8.")
    return max(value, 4.0 * _EPS)


def hinf_norm(system: Any, *, rtol: float = 1e-8) -> tuple[float, float]:
    """H-infinity norm of a continuous-time LTI system and its peak frequency.

    Parameters
    ----------
    system : control.StateSpace, control.TransferFunction or tuple
        Continuous-time system (``dt`` 0 or None), or a tuple
        ``(A, B, C, D)`` of real arrays (a 1-D ``B`` is a column, a 1-D ``C``
        a row, a scalar ``D`` is broadcast).  A SISO transfer function is
        realized in controller canonical form from its coefficients, a MIMO
        one with ``control.ss``.  No pole-zero cancellation is performed:
        stability is judged on the eigenvalues of the realization's ``A``.
    rtol : float, optional
        Relative accuracy, ``0 < rtol < 1`` (default ``1e-8``).

    Returns
    -------
    value : float
        The norm ``sup_w sigma_max(G(jw))``; ``math.inf`` if the system is not
        strictly stable.  For a stable system it is a lower bound attained at
        ``peak``, certified to satisfy ``value >= norm / (1 + rtol)`` (hence
        ``>= norm * (1 - rtol)``).
    peak : float
        Frequency in rad/s with ``sigma_max(G(j peak)) == value`` (``sigma_max``
        of this module reproduces it).  ``math.inf`` if the supremum is only
        approached as ``w -> inf`` (``value = sigma_max(D)``), ``0.0`` for a
        static or flat response.  For an unstable system, ``|Im p|`` of the
        most unstable pole ``p``.

    Raises
    ------
    ValueError
        All of the following are ``ValueError`` (and ``AfcsynthError``):
        ``NonFiniteError`` if the system data contain NaN or Inf,
        ``DimensionError`` if the shapes of A, B, C, D are inconsistent,
        ``ImproperSystemError`` for an improper transfer function, and
        :class:`UnsupportedSystemError` for a discrete-time system, complex
        data, an unsupported system type or ``rtol`` outside ``(0, 1)``.

    Notes
    -----
    1. The state space is balanced by an exact power-of-two diagonal state
       scaling of ``[[A, B], [C, 0]]``, permuted to block triangular form
       along the strongly connected components of ``A`` and the components
       larger than 2x2 reduced to real Schur form (see :func:`sigma_max`).
    2. Stability: a pole ``p`` is unstable if
       ``Re p >= -1e-14 * max(|p|, ||A||_1)``, i.e. strictly negative real
       parts are required and poles on the imaginary axis up to rounding
       (relative to the pole and to the size of ``A``) count as unstable.
       ``1/(s^2 + 1e-9 s + 1)`` (``Re p = -5e-10``) is stable,
       ``1/(s^2 + 1)`` is not.  Unstable systems return ``(inf, |Im p|)``.
    3. Lower bound ``gamma_lb`` from ``sigma_max`` at ``w = 0``, ``w = inf``
       (``D``), the Bruinsma-Steinbuch damping-weighted pole frequency and,
       for the least damped poles, ``|p|``, ``|Im p|`` and the second-order
       resonance ``|p| sqrt(1 - 2 zeta^2)``.
    4. Level-set iteration: ``gamma = (1 + rtol) gamma_lb``; the
       imaginary-axis eigenvalues ``jw_i`` of the Hamiltonian of ``G/gamma``
       mark the frequencies where a singular value equals ``gamma``.  An
       eigenvalue counts as imaginary if
       ``|Re lam| <= 1e-6 |lam| + 1e3 eps ||H||_1``: deliberately generous,
       since false positives only add test frequencies.  If there are none
       the bound is certified.  Otherwise ``sigma_max`` is evaluated at the
       ``w_i`` and at the midpoints of consecutive ``w_i`` and ``gamma_lb``
       is raised; if no test point exceeds ``gamma`` the flagged eigenvalues
       were numerical artefacts (or the crossing is narrower than their
       accuracy) and the iteration stops.
    5. The final peak is polished by a Brent search of ``sigma_max`` in
       ``log w`` inside the bracket given by neighbouring test frequencies
       (only ever increasing ``gamma_lb``); if that gains more than ``rtol``
       the level-set iteration is repeated.

    The ``(1 + rtol)`` factor (instead of Bruinsma-Steinbuch's
    ``1 + 2 rtol`` with a midpoint estimate) is used because the returned
    value is the attained lower bound, which must be within ``rtol``.

    References
    ----------
    .. [1] S. Boyd, V. Balakrishnan and P. Kabamba, "A bisection method for
       computing the H-infinity norm of a transfer matrix and related
       problems", Math. Control Signals Systems 2:207-219, 1989.
    .. [2] S. Boyd and V. Balakrishnan, "A regularity result for the singular
       values of a transfer matrix and a quadratically convergent algorithm
       for computing its L-infinity norm", Systems & Control Letters
       15:1-7, 1990.
    .. [3] N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the
       H-infinity norm of a transfer function matrix", Systems & Control
       Letters 14:287-293, 1990.
    .. [4] SLICOT routine AB13DD (L-infinity norm of a state-space system).

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    >>> B = np.array([[0.0], [1.0]])
    >>> C = np.array([[1.0, 0.0]])
    >>> value, peak = hinf_norm((A, B, C, 0.0))
    >>> round(value, 12), round(peak, 6)  # 2/sqrt(3) at 1/sqrt(2) (a flat maximum)
    (1.154700538379, 0.707107)
    >>> hinf_norm((A, B, C, 0.0), rtol=1e-3)[0] >= 2 / 3**0.5 * (1 - 1e-3)
    True
    """
    tol = _check_rtol(rtol)
    sys = _prepare(system)
    p, m = sys.d.shape
    d_sigma = float(np.linalg.norm(sys.d, 2)) if p and m else 0.0

    if sys.n == 0:
        return d_sigma, 0.0

    bad = _unstable_pole(sys)
    if bad is not None:
        return math.inf, abs(bad.imag)

    if p == 0 or m == 0 or not (np.any(sys.b) and np.any(sys.c)):
        return d_sigma, 0.0

    w_seen = np.concatenate([_seed_frequencies(sys), [math.inf]])
    g_seen = _sigma(sys, w_seen)
    k = int(np.argmax(g_seen))
    g_lb, w_lb = float(g_seen[k]), float(w_seen[k])

    if g_lb == 0.0:
        mags = np.abs(sys.poles)
        lo = max(float(mags.min()), 1e-300) / 100.0
        hi = max(float(mags.max()), lo) * 100.0
        grid = np.geomspace(lo, hi, 400)
        g_grid = _sigma(sys, grid)
        w_seen = np.concatenate([w_seen, grid])
        g_seen = np.concatenate([g_seen, g_grid])
        k = int(np.argmax(g_seen))
        g_lb, w_lb = float(g_seen[k]), float(w_seen[k])
        if g_lb == 0.0:
            return 0.0, 0.0

    for _ in range(3):
        for _ in range(_MAX_ITER):
            gamma = (1.0 + tol) * g_lb
            ws = _crossings(sys, gamma)
            if ws.size == 0:
                break
            test = np.concatenate([ws, 0.5 * (ws[:-1] + ws[1:])])
            g_test = _sigma(sys, test)
            w_seen = np.concatenate([w_seen, test])
            g_seen = np.concatenate([g_seen, g_test])
            k = int(np.argmax(g_test))
            if g_test[k] > g_lb:
                g_lb, w_lb = float(g_test[k]), float(test[k])
            if not g_test[k] > gamma:
                break
        g_old = g_lb
        g_lb, w_lb = _refine(sys, w_lb, g_lb, w_seen, g_seen)
        if not g_lb > (1.0 + tol) * g_old:
            break
    return g_lb, w_lb

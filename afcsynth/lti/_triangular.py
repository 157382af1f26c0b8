"""The balanced quasi-triangular form of a state space, and G(jω) evaluated on it.

A real system (A, B, C, D) is balanced by an exact power-of-two diagonal state scaling
of ``[[A, B], [C, 0]]``, permuted to block triangular form along the strongly connected
components of the sparsity graph of A, and the components larger than 2×2 reduced to
real Schur form, ``A = Q T Qᵀ`` (:func:`prepare`). Each frequency then costs one block
back substitution with T (:func:`evaluate`), vectorised over frequencies; the 2×2
blocks of complex pole pairs are inverted through the factored determinant
(jω − p)(jω − p̄), so the response stays accurate next to lightly damped poles
(A. J. Laub, "Efficient multivariable frequency response computations", IEEE Trans.
Automatic Control 26(2):407–408, 1981).

:func:`afcsynth.lti.frequency_response` and the norms of :mod:`afcsynth.norms` are
built on this form; it takes validated matrices (see :func:`afcsynth.lti.state_space`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.sparse
import scipy.sparse.csgraph

__all__ = ["QuasiTriangular", "evaluate", "prepare"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

#: Frequencies are processed in chunks of about this many complex entries.
_CHUNK_ENTRIES = 1_000_000


@dataclass(frozen=True)
class QuasiTriangular:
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
        """Number of states."""
        return int(self.a.shape[0])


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
    # without permutation scipy casts an unset permutation array to int (a spurious
    # "invalid value encountered in cast"); only the scaling is used
    with np.errstate(invalid="ignore"):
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


def _real_schur(block: FloatArray) -> tuple[FloatArray, FloatArray]:
    tb, zb = scipy.linalg.schur(block, output="real")
    return np.asarray(tb, dtype=float), np.asarray(zb, dtype=float)


def _quasi_triangular(
    a: FloatArray,
    comps: list[npt.NDArray[np.intp]] | None = None,
    schur: Any = _real_schur,
) -> tuple[FloatArray, FloatArray, tuple[tuple[int, int], ...], ComplexArray]:
    """Orthogonal ``q`` and quasi-triangular ``t = q^T a q`` with its blocks.

    ``a`` is first permuted to block upper triangular form along the
    strongly connected components of its sparsity graph (``comps``, in
    topological order, if the caller has them).  Components of size
    one or two are kept untouched (exact data, in particular the exact trace
    of a 2x2 mode); larger ones are reduced to real Schur form by ``schur``
    (block -> (T, Z)).  Returns
    ``(t, q, blocks, poles)`` where ``blocks`` lists the 1x1/2x2 diagonal
    blocks as ``(start, size)`` and ``poles`` the eigenvalues in that order.
    """
    n = a.shape[0]
    if comps is None:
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
            tb, zb = schur(t[start:stop, start:stop])
            t[start:stop, stop:] = zb.T @ t[start:stop, stop:]
            t[:start, start:stop] = t[:start, start:stop] @ zb
            t[start:stop, start:stop] = tb
            q[:, start:stop] = q[:, start:stop] @ zb
            blocks.extend(_quasi_blocks(tb, start))
        start = stop
    poles = np.empty(n, dtype=complex)
    for begin, size in blocks:
        if size == 1:
            poles[begin] = t[begin, begin]
        else:
            poles[begin], poles[begin + 1] = _block_roots(t[begin : begin + 2, begin : begin + 2])
    return t, q, tuple(blocks), poles


def prepare(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> QuasiTriangular:
    """The balanced quasi-triangular form of validated real matrices (A, B, C, D).

    Parameters
    ----------
    a, b, c, d : ndarray
        n×n, n×m, p×n and p×m finite real arrays, e.g. from
        :func:`afcsynth.lti.state_space`.

    Returns
    -------
    QuasiTriangular
        The form :func:`evaluate` works on.
    """
    n = a.shape[0]
    if n == 0:
        return QuasiTriangular(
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
    return QuasiTriangular(
        a=a, b=b, c=c, d=d, t=t, zb=q.T @ b, cz=c @ q, blocks=blocks, poles=poles
    )


def evaluate(sys: QuasiTriangular, w: FloatArray) -> ComplexArray:
    """Frequency response ``G(j w)`` as an array of shape ``(len(w), p, m)``.

    ``G(jw) = (C Q) (jw I - T)^{-1} (Q^T B) + D`` is evaluated by block back
    substitution with the quasi-triangular ``T = Q^T A Q``, vectorized over
    frequencies.
    The 1x1 and 2x2 diagonal blocks are inverted with their determinant
    written as a product ``(jw - p1)(jw - p2)`` over their poles, so the
    result keeps full relative accuracy close to lightly damped poles.
    Infinite frequencies give ``D``; a frequency that hits a pole exactly
    gives a non-finite entry.

    Parameters
    ----------
    sys : QuasiTriangular
        The form from :func:`prepare`.
    w : ndarray
        1-D array of real frequencies in rad/s (``±inf`` allowed).

    Returns
    -------
    ndarray of complex
        Shape ``(len(w), p, m)``.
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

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

Both accept any system :func:`afcsynth.lti.state_space` accepts: a
``control.StateSpace``, a ``control.TransferFunction``, a tuple ``(A, B, C, D)`` of real
arrays, a ``(num, den)`` pair or an :class:`afcsynth.Plant`. They are built on the
balanced quasi-triangular form of :mod:`afcsynth.lti._triangular`, which
:func:`afcsynth.lti.frequency_response` shares. From 1 to 64 states :func:`hinf_norm` runs
in C when :data:`COMPILED` (:mod:`afcsynth._norm_compiled`: the kernel, its limits).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.optimize

from afcsynth import _norm_compiled as _compiled
from afcsynth import _norm_start as _start
from afcsynth._hamiltonian import crossings as _crossings
from afcsynth._threads import blas_threads
from afcsynth.errors import NonFiniteError, UnsupportedSystemError
from afcsynth.lti import quasi_triangular as _prepare
from afcsynth.lti._triangular import QuasiTriangular as _System
from afcsynth.lti._triangular import evaluate as _freqresp
from afcsynth.lti.convert import state_space

__all__ = ["COMPILED", "UnsupportedSystemError", "hinf_norm", "sigma_max"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

_EPS = float(np.finfo(float).eps)

COMPILED: bool = _compiled.AVAILABLE  # the C kernel is built (else: the Python path)

#: A pole counts as unstable when ``Re(p) >= -_STAB_TOL * max(|p|, ||A||_1)``
#: (``A`` balanced), i.e. poles on the axis up to rounding are unstable.
_STAB_TOL = 1e-14

#: Maximum number of level-set (Hamiltonian) iterations per pass.
_MAX_ITER = 60

#: Candidate peaks polished by Newton steps per level-set iteration.
_POLISH = 8

_ZERO = np.zeros(1)

#: Above this many poles only the least damped ones seed the lower bound.
_MAX_SEED_POLES = 200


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
    system_or_ABCD : system-like
        Continuous-time system: anything :func:`afcsynth.lti.state_space`
        accepts, e.g. a ``control.StateSpace``, a ``(num, den)`` pair or a tuple
        ``(A, B, C, D)`` of real arrays (a 1-D ``B`` is a column, a 1-D ``C`` a
        row, a scalar ``D`` is broadcast).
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
    """H-infinity norm of an LTI system and its peak frequency.

    A python-control system with a sampling time (``dt`` True or > 0) gets the norm on
    the unit circle, sup_θ σ_max(G(e^{jθ})), from
    :func:`afcsynth.norms_discrete.hinf_norm_discrete` (peak in rad/s).

    Parameters
    ----------
    system : system-like
        Continuous-time system (``dt`` 0 or None), or a discrete python-control system: anything
        :func:`afcsynth.lti.state_space` accepts, e.g. a ``control.StateSpace``,
        a ``(num, den)`` pair or a tuple ``(A, B, C, D)`` of real arrays (a 1-D
        ``B`` is a column, a 1-D ``C`` a row, a scalar ``D`` is broadcast).  A
        SISO transfer function is realized in observer canonical form from its
        coefficients, a MIMO one with ``control.ss``.  No pole-zero cancellation is performed:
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
        :class:`UnsupportedSystemError` for complex data, an unsupported system
        type or ``rtol`` outside ``(0, 1)``.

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
    if _is_discrete(system):  # the norm on the unit circle (issue 17)
        from afcsynth.norms_discrete import hinf_norm_discrete

        return hinf_norm_discrete(system, rtol=tol)
    abcd = _start.lean_abcd(system)
    if abcd is None:
        abcd = state_space(system)
    closed = _start.first_order(*abcd)
    if closed is not None:
        return closed
    if COMPILED and (found := _compiled.hinf_norm(*abcd, tol)) is not None:
        return found
    with blas_threads(abcd[0].shape[0]):
        return _hinf_norm(_start.prepare(*abcd), tol)


def _is_discrete(system: Any) -> bool:
    """A python-control object with a sampling time (``dt`` True or > 0)."""
    dt = getattr(system, "dt", None)
    return dt is not None and not isinstance(dt, str) and bool(dt)


def _hinf_norm(sys: _System, tol: float) -> tuple[float, float]:
    p, m = sys.d.shape
    if p == 1 or m == 1:  # a vector: its Euclidean norm (no SVD)
        d_sigma = float(np.sqrt(np.sum(sys.d * sys.d)))
    else:
        d_sigma = float(np.linalg.norm(sys.d, 2)) if p and m else 0.0

    if sys.n == 0:
        return d_sigma, 0.0

    bad = _unstable_pole(sys)
    if bad is not None:
        return math.inf, abs(bad.imag)

    if p == 0 or m == 0 or not (np.any(sys.b) and np.any(sys.c)):
        return d_sigma, 0.0

    modal = _start.Modal(sys)
    if modal.ok:
        found = _modal_level_set(sys, modal, tol, d_sigma)
        if found is not None:
            return found
    return _level_set(sys, tol)


def _polished(
    sys: _System, modal: _start.Modal, w: FloatArray, g: FloatArray, extra: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The :data:`_POLISH` best of ``w`` (by ``g``) moved to local maxima of the modal
    σ_max, after the frequencies ``extra``; σ_max at all of them on the quasi-triangular
    form, and the modal σ_max at the polished ones."""
    pos = np.flatnonzero((w > 0) & np.isfinite(w))
    top = np.sort(w[pos[np.argsort(-g[pos], kind="stable")[:_POLISH]]])
    if top.size > 1:  # candidates within 0.1 % converge to the same peak: polish one
        top = top[np.concatenate([[True], np.diff(top) > 1e-3 * top[1:]])]
    w_pol, g_mod, _ = modal.polish(top)
    test = np.concatenate([extra, w_pol])
    return test, _sigma(sys, test), g_mod


def _best(w: FloatArray, g: FloatArray) -> int:
    """Index of the largest ``g``; values equal to it up to 4 eps go to the lowest ``w``
    (a maximum at DC is returned at 0, not at a tiny frequency rounding favours)."""
    top = float(np.max(g))
    tied = np.flatnonzero(g >= top * (1.0 - 4.0 * _EPS))
    return int(tied[np.argmin(w[tied])])


def _modal_level_set(
    sys: _System, modal: _start.Modal, tol: float, d_sigma: float
) -> tuple[float, float] | None:
    """The level-set iteration started at modally polished peaks (:mod:`afcsynth._norm_start`).

    Every value is σ_max on the quasi-triangular form and the stopping test is the
    Hamiltonian one of :func:`_level_set`; returns None (use :func:`_level_set`) if the
    modal σ_max disagrees with it at the best peak or the iteration does not settle.
    """
    seeds = _seed_frequencies(sys)
    test, g_test, g_mod = _polished(sys, modal, seeds, modal.sigma(seeds), _ZERO)
    k = _best(test, g_test)
    g_lb, w_lb = float(g_test[k]), float(test[k])
    if d_sigma > g_lb:
        g_lb, w_lb = d_sigma, math.inf
    if not g_lb > 0.0:
        return None
    trusted = 0.0 < w_lb < math.inf and abs(g_mod[k - 1] - g_lb) <= 0.25 * tol * g_lb
    w_seen, g_seen = test, g_test
    for _ in range(_MAX_ITER):
        gamma = (1.0 + tol) * g_lb
        ws = _crossings(sys, gamma)
        if ws.size == 0:
            return g_lb, w_lb
        mid = np.concatenate([ws, 0.5 * (ws[:-1] + ws[1:])])
        if trusted:
            # points the modal σ_max puts 0.1 % below the level cannot reach it (the
            # modal form agreed with the Schur form to rtol/4 at the peak); nor can
            # points next to the peak that stay within rtol/2 of it (the pair of
            # eigenvalues splitting off the axis there): flagged eigenvalues are artefacts
            g_mod = modal.sigma(mid)
            near = np.abs(mid - w_lb) <= 1e-3 * w_lb
            keep = (g_mod > (1.0 - 1e-3) * g_lb) & ~(near & (g_mod <= (1.0 + 0.5 * tol) * g_lb))
            if not np.any(keep):
                return g_lb, w_lb
            mid = mid[keep]
        g_mid = _sigma(sys, mid)
        k = _best(mid, g_mid)
        if not g_mid[k] > gamma:  # flagged eigenvalues without a higher point: artefacts
            return (float(g_mid[k]), float(mid[k])) if g_mid[k] > g_lb else (g_lb, w_lb)
        w_seen, g_seen = np.concatenate([w_seen, mid]), np.concatenate([g_seen, g_mid])
        if not trusted:  # the eigenbasis misplaced a peak: Brent on the Schur form
            g_lb, w_lb = _refine(sys, float(mid[k]), float(g_mid[k]), w_seen, g_seen)
            continue
        test, g_test, g_mod = _polished(sys, modal, mid, g_mid, mid[k : k + 1])
        k = _best(test, g_test)
        g_lb, w_lb = float(g_test[k]), float(test[k])
        trusted = k > 0 and abs(g_mod[k - 1] - g_lb) <= 0.25 * tol * g_lb
    return None


def _level_set(sys: _System, tol: float) -> tuple[float, float]:
    """Level-set iteration on the quasi-triangular form alone (seeds, Hamiltonian, Brent)."""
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

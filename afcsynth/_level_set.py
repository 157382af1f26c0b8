"""The level-set iteration of :func:`afcsynth.norms.hinf_norm` on the quasi-triangular form.

:func:`norm_of_form` is the Python path of the norm once the system is prepared
(:func:`afcsynth._norm_start.prepare`): the stability test, then :func:`modal_level_set` —
the Boyd–Balakrishnan / Bruinsma–Steinbuch iteration started at peaks the eigenbasis
locates (:class:`afcsynth._norm_start.Modal`), every value σ_max of the quasi-triangular
form and every bound the Hamiltonian level test's (:mod:`afcsynth._hamiltonian`) — and,
where the eigenbasis is not trusted, :func:`level_set` (seeds, Hamiltonian, Brent).

A peak narrower than the accuracy of the level test's crossings lies between two flagged
crossings while their midpoint and the crossings themselves stay below the level: on a
12-state modal system (a mode at 5.0927647 rad/s with a half-power width of ~2e−4 rad/s,
gain near 7·10⁵), σ_max exceeds (1 + rtol)·γ only on an interval 1.2e−6 rad/s wide,
while the computed crossings (5.092758, 5.092773) are 7e−6 off, and their midpoint falls
just outside the interval. Such flags are not artefacts: :func:`narrow_peak` looks
between the crossings with Brent's method on the quasi-triangular form before the
iteration may call them so. Found on that system (benchmarks.norms_plants, seed 5,
i = 92), where the iteration had returned a value 4.1e−6 below the norm.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import scipy.optimize

from afcsynth import _norm_start as _start
from afcsynth._hamiltonian import crossings as _crossings
from afcsynth.lti._triangular import QuasiTriangular as _System
from afcsynth.lti._triangular import evaluate as _freqresp

__all__ = [
    "ZERO",
    "best",
    "level_set",
    "modal_level_set",
    "narrow_peak",
    "norm_of_form",
    "polished",
    "refine",
    "seed_frequencies",
    "sigma_values",
    "unstable_pole",
]

FloatArray = npt.NDArray[np.float64]

_EPS = float(np.finfo(float).eps)

#: A pole counts as unstable when ``Re(p) >= -_STAB_TOL * max(|p|, ||A||_1)``
#: (``A`` balanced), i.e. poles on the axis up to rounding are unstable.
_STAB_TOL = 1e-14

#: Maximum number of level-set (Hamiltonian) iterations per pass.
_MAX_ITER = 60

#: Candidate peaks polished by Newton steps per level-set iteration.
_POLISH = 8

ZERO = np.zeros(1)

#: Above this many poles only the least damped ones seed the lower bound.
_MAX_SEED_POLES = 200


def sigma_values(sys: _System, w: FloatArray) -> FloatArray:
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


def unstable_pole(sys: _System) -> complex | None:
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


def seed_frequencies(sys: _System) -> FloatArray:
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


def refine(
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
        g = float(sigma_values(sys, np.array([w]))[0])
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


def narrow_peak(
    sys: _System,
    w_pk: float,
    g_pk: float,
    gamma: float,
    ws: FloatArray,
    modal: _start.Modal | None = None,
) -> tuple[float, float] | None:
    """``(value, peak)`` above ``gamma`` between the flagged crossings ``ws``, or None.

    The check a flagged level test needs before its crossings may be called artefacts
    (module docstring), in the bracket of the crossings next to ``w_pk`` (the best test
    point, σ_max ``g_pk``). With a trusted eigenbasis ``modal`` (its σ_max within rtol/4
    of the quasi-triangular one at the peak) a 129-point grid of the modal σ_max screens
    the bracket first — one vectorised evaluation, where Brent's method would cost tens of
    evaluations of the quasi-triangular form (10 ms at 100 states) on every norm whose
    level test flags the pair of eigenvalues splitting off the axis at the peak — and only
    a grid point above ``g_pk`` (1 + rtol/2) is evaluated on the quasi-triangular form and
    polished by Brent (:func:`refine`); without one, Brent runs from ``w_pk``.
    """
    if ws.size == 0 or not 0.0 < w_pk < math.inf:
        return None
    if modal is not None:
        below = ws[(ws > 0) & (ws < w_pk)]
        above = ws[ws > w_pk]
        lo = float(below.max()) if below.size else w_pk / 4.0
        hi = float(above.min()) if above.size else w_pk * 4.0
        grid = np.geomspace(lo, hi, 129)
        g_grid = modal.sigma(grid)
        k = int(np.argmax(g_grid))
        tol = gamma / g_pk - 1.0
        if not g_grid[k] > g_pk * (1.0 + 0.5 * tol):
            return None
        w_pk, g_pk = float(grid[k]), float(sigma_values(sys, grid[k : k + 1])[0])
    g, w = refine(sys, w_pk, g_pk, ws, sigma_values(sys, ws))
    return (g, w) if g > gamma else None


def norm_of_form(sys: _System, tol: float) -> tuple[float, float]:
    p, m = sys.d.shape
    if p == 1 or m == 1:  # a vector: its Euclidean norm (no SVD)
        d_sigma = float(np.sqrt(np.sum(sys.d * sys.d)))
    else:
        d_sigma = float(np.linalg.norm(sys.d, 2)) if p and m else 0.0

    if sys.n == 0:
        return d_sigma, 0.0

    bad = unstable_pole(sys)
    if bad is not None:
        return math.inf, abs(bad.imag)

    if p == 0 or m == 0 or not (np.any(sys.b) and np.any(sys.c)):
        return d_sigma, 0.0

    modal = _start.Modal(sys)
    if modal.ok:
        found = modal_level_set(sys, modal, tol, d_sigma)
        if found is not None:
            return found
    return level_set(sys, tol)


def polished(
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
    return test, sigma_values(sys, test), g_mod


def best(w: FloatArray, g: FloatArray) -> int:
    """Index of the largest ``g``; values equal to it up to 4 eps go to the lowest ``w``
    (a maximum at DC is returned at 0, not at a tiny frequency rounding favours)."""
    top = float(np.max(g))
    tied = np.flatnonzero(g >= top * (1.0 - 4.0 * _EPS))
    return int(tied[np.argmin(w[tied])])


def modal_level_set(
    sys: _System, modal: _start.Modal, tol: float, d_sigma: float
) -> tuple[float, float] | None:
    """The level-set iteration started at modally polished peaks (:mod:`afcsynth._norm_start`).

    Every value is σ_max on the quasi-triangular form and the stopping test is the
    Hamiltonian one of :func:`level_set`; returns None (use :func:`level_set`) if the
    modal σ_max disagrees with it at the best peak or the iteration does not settle.
    """
    seeds = seed_frequencies(sys)
    test, g_test, g_mod = polished(sys, modal, seeds, modal.sigma(seeds), ZERO)
    k = best(test, g_test)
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
                found = narrow_peak(sys, w_lb, g_lb, gamma, ws, modal)
                if found is None:
                    return g_lb, w_lb
                (g_lb, w_lb), trusted = found, False
                continue
            mid = mid[keep]
        g_mid = sigma_values(sys, mid)
        k = best(mid, g_mid)
        if not g_mid[k] > gamma:  # no higher point: artefacts, unless narrow_peak finds one
            top = (float(g_mid[k]), float(mid[k])) if g_mid[k] > g_lb else (g_lb, w_lb)
            found = narrow_peak(sys, top[1], top[0], gamma, ws, modal if trusted else None)
            if found is None:
                return top
            (g_lb, w_lb), trusted = found, False
            continue
        w_seen, g_seen = np.concatenate([w_seen, mid]), np.concatenate([g_seen, g_mid])
        if not trusted:  # the eigenbasis misplaced a peak: Brent on the Schur form
            g_lb, w_lb = refine(sys, float(mid[k]), float(g_mid[k]), w_seen, g_seen)
            continue
        test, g_test, g_mod = polished(sys, modal, mid, g_mid, mid[k : k + 1])
        k = best(test, g_test)
        g_lb, w_lb = float(g_test[k]), float(test[k])
        trusted = k > 0 and abs(g_mod[k - 1] - g_lb) <= 0.25 * tol * g_lb
    return None


def level_set(sys: _System, tol: float) -> tuple[float, float]:
    """Level-set iteration on the quasi-triangular form alone (seeds, Hamiltonian, Brent)."""
    w_seen = np.concatenate([seed_frequencies(sys), [math.inf]])
    g_seen = sigma_values(sys, w_seen)
    k = int(np.argmax(g_seen))
    g_lb, w_lb = float(g_seen[k]), float(w_seen[k])

    if g_lb == 0.0:
        mags = np.abs(sys.poles)
        lo = max(float(mags.min()), 1e-300) / 100.0
        hi = max(float(mags.max()), lo) * 100.0
        grid = np.geomspace(lo, hi, 400)
        g_grid = sigma_values(sys, grid)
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
            g_test = sigma_values(sys, test)
            w_seen = np.concatenate([w_seen, test])
            g_seen = np.concatenate([g_seen, g_test])
            k = int(np.argmax(g_test))
            if g_test[k] > g_lb:
                g_lb, w_lb = float(g_test[k]), float(test[k])
            if not g_test[k] > gamma:
                break
        g_old = g_lb
        g_lb, w_lb = refine(sys, w_lb, g_lb, w_seen, g_seen)
        if not g_lb > (1.0 + tol) * g_old:
            break
    return g_lb, w_lb

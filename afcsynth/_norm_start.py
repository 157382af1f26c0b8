"""The lean set-up and the start point of :func:`afcsynth.norms.hinf_norm` (issue 18 item 6).

The level-set algorithm of :mod:`afcsynth._level_set` costs one eigenvalue problem of the
2n × 2n Hamiltonian per iteration; started at the peak itself, the first test already
certifies (no imaginary-axis eigenvalue at (1 + rtol)·γ). This module makes that start
point cheap and precise, and the set-up around it light:

* :func:`lean_abcd` accepts a tuple of finite 2-D float arrays as they are (anything else
  goes through :func:`afcsynth.lti.state_space`, with its errors);
* :func:`prepare` is :func:`afcsynth.lti._triangular.prepare` — the same balancing, the
  same strongly connected components (found by a boolean transitive closure for small n,
  a few BLAS products instead of a scipy.sparse pass), the same per-component real Schur
  forms and poles — called through LAPACK directly;
* :class:`Modal` evaluates G(jω), dG/dω and σ_max on all frequencies at once from one
  eigen-decomposition A = VΛV⁻¹ (G = D + CV (jωI − Λ)⁻¹ V⁻¹B, no loop over states), and
  :meth:`Modal.polish` moves a set of candidate frequencies to local maxima of σ_max by
  safeguarded Newton steps on dσ/dω, all candidates together.

The modal form only *locates* peaks: every value :func:`afcsynth.norms.hinf_norm` returns
is σ_max evaluated on the quasi-triangular form (what :func:`afcsynth.norms.sigma_max`
computes), and every bound is certified by the Hamiltonian test, so an inaccurate
eigenbasis (a nearly defective A) can cost iterations, never correctness.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.linalg import lapack

from afcsynth.lti._triangular import QuasiTriangular

__all__ = ["Modal", "first_order", "lean_abcd", "prepare"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

#: Up to this order the components come from a dense boolean transitive closure and the
#: Schur forms straight from LAPACK's dgees (the unblocked QR below LAPACK's NMIN = 75,
#: so the workspace size cannot change the result).
SMALL = 64

_EPS = float(np.finfo(float).eps)

#: Up to this order a vector G is polished in plain Python arithmetic.
SCALAR_MAX = 30

#: Newton iterations of :meth:`Modal.polish`.
_POLISH_ITER = 30


def lean_abcd(system: Any) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None:
    """``(A, B, C, D)`` unchanged if it is a tuple of finite, consistent 2-D float arrays.

    Returns None for anything else (the caller then validates with
    :func:`afcsynth.lti.state_space`, which raises the documented errors).
    """
    if type(system) is not tuple or len(system) != 4:
        return None
    a, b, c, d = system
    for x in system:
        if type(x) is not np.ndarray or x.dtype != np.float64 or x.ndim != 2:
            return None
    n = a.shape[0]
    p, m = d.shape
    if n == 0 or a.shape[1] != n or b.shape != (n, m) or c.shape != (p, n):
        return None
    if not math.isfinite(float(a.sum()) + float(b.sum()) + float(c.sum()) + float(d.sum())):
        return None  # NaN/Inf (or an overflowing sum): let state_space decide
    return a, b, c, d


def first_order(
    a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray
) -> tuple[float, float] | None:
    """The norm of a one-state system whose σ_max is monotone in ω, else None.

    With one state, G(jω) = D + c bᵀ f, f = 1/(jω − a). If G is a vector (p = 1 or
    m = 1) or D = 0, ‖G(jω)‖² = ‖D‖² + (‖cbᵀ‖² − 2a⟨D, cbᵀ⟩)/(ω² + a²) is monotone in
    ω², so the norm is the larger of σ_max(G(0)) (peak 0) and σ_max(D) (peak ∞); ties go
    to 0, as in the level-set iteration. An unstable pole (a ≥ 0) gives (inf, 0).
    """
    if a.shape[0] != 1:
        return None
    p, m = d.shape
    if p == 0 or m == 0 or not (p == 1 or m == 1 or not d.any()):
        return None
    pole = float(a[0, 0])
    if not pole < 0.0:
        return math.inf, 0.0
    if not (b.any() and c.any()):
        return float(np.sqrt(np.sum(d * d))) if (p == 1 or m == 1) else 0.0, 0.0
    g0 = d - (c @ b) / pole
    if p == 1 or m == 1:
        s0, sinf = float(np.sqrt(np.sum(g0 * g0))), float(np.sqrt(np.sum(d * d)))
    else:  # D = 0: G(0) = -c b^T / a has rank one
        s0, sinf = float(np.linalg.norm(c) * np.linalg.norm(b) / -pole), 0.0
    return (s0, 0.0) if s0 >= sinf else (sinf, math.inf)


def _balance(
    a: FloatArray, b: FloatArray, c: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`afcsynth.lti._triangular._balance` with LAPACK's dgebal called directly."""
    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = np.abs(a)
    if b.shape[1]:
        aug[:n, n] = np.sqrt(np.einsum("ij,ij->i", b, b))
    if c.shape[0]:
        aug[n, :n] = np.sqrt(np.einsum("ij,ij->j", c, c))
    scale = lapack.dgebal(aug, permute=0, scale=1)[3]
    s = scale[:n] / scale[n]
    return a * (s[None, :] / s[:, None]), b / s[:, None], c * s[None, :]


def _components(nz: npt.NDArray[np.bool_]) -> list[npt.NDArray[np.intp]] | None:
    """Strongly connected components of the graph of ``nz`` in a block-triangular order.

    An entry ``nz[i, j]`` (state i driven by state j) only links a component to itself or
    to a later one. Components are ordered by the number of states they reach, largest
    first (a component reaching another reaches strictly more), ties by their first
    state. Returns None above :data:`SMALL` states (use scipy's pass).
    """
    n = nz.shape[0]
    if nz.all():
        return [np.arange(n)]
    if n > SMALL:
        return None
    reach = (nz | np.eye(n, dtype=bool)).astype(float)
    while True:
        nxt = (reach @ reach > 0).astype(float)
        if np.array_equal(nxt, reach):
            break
        reach = nxt
    r = reach > 0
    same = r & r.T
    first = np.argmax(same, axis=1)  # the smallest state of each one's component
    heads = np.flatnonzero(first == np.arange(n))
    count = r.sum(axis=1)
    order = sorted(heads.tolist(), key=lambda h: (-int(count[h]), h))
    return [np.flatnonzero(first == h) for h in order]


def _schur(block: FloatArray) -> tuple[FloatArray, FloatArray]:
    if block.shape[0] <= SMALL:
        t, _, _, _, z, _, info = lapack.dgees(lambda x, y: None, block, compute_v=1, sort_t=0)
        if info == 0:
            return t, z
    import scipy.linalg

    tt, zz = scipy.linalg.schur(block, output="real")
    return np.asarray(tt, dtype=float), np.asarray(zz, dtype=float)


def prepare(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> QuasiTriangular:
    """The balanced quasi-triangular form of :func:`afcsynth.lti._triangular.prepare`.

    Parameters
    ----------
    a, b, c, d : ndarray
        Validated n×n, n×m, p×n and p×m finite real arrays, n ≥ 1.

    Returns
    -------
    QuasiTriangular
        The same balanced data, components, Schur forms and poles (the order of
        mutually independent components may differ: the response is the same).
    """
    from afcsynth.lti import _triangular

    if a.shape[0] == 0:
        return _triangular.prepare(a, b, c, d)
    a, b, c = _balance(a, b, c)
    comps = _components(a != 0)
    if comps is None:
        comps = _triangular._topological_components(a)
    t, q, blocks, poles = _triangular._quasi_triangular(a, comps, _schur)
    return QuasiTriangular(
        a=a, b=b, c=c, d=d, t=t, zb=q.T @ b, cz=c @ q, blocks=blocks, poles=poles
    )


def _tiny(w: Any, dist: Any) -> Any:
    """The location tolerance of :meth:`Modal.polish`: 1e−12 ω, or 1e−9 of the distance to
    the nearest pole if that is smaller (narrow peaks), never below 4 ε ω."""
    return np.maximum(4.0 * _EPS * w, np.minimum(1e-12 * w, 1e-9 * dist))


class Modal:
    """G(jω) = D + Σᵢ rᵢ / (jω − λᵢ) from one eigen-decomposition, vectorised.

    Parameters
    ----------
    sys : QuasiTriangular
        The balanced system (its ``t``, ``zb``, ``cz`` and ``d`` are used).
    """

    def __init__(self, sys: QuasiTriangular) -> None:
        # on the quasi-triangular T = QᵀAQ (4–5× cheaper than on A at 100–200 states:
        # no QR sweeps left to do), with Qᵀb and cQ
        wr, wi, _, vr, info = lapack.dgeev(sys.t, compute_vl=0, compute_vr=1)
        self.ok = info == 0
        lam = wr + 1j * wi
        v = vr.astype(complex)
        first = np.flatnonzero(wi > 0)
        second = first + 1
        if second.size and second[-1] >= v.shape[1]:
            self.ok = False
            second = second[second < v.shape[1]]
            first = second - 1
        v[:, first] = vr[:, first] + 1j * vr[:, second]
        v[:, second] = vr[:, first] - 1j * vr[:, second]
        _, _, wb, info_solve = lapack.zgesv(v, sys.zb.astype(complex))
        self.ok = self.ok and info_solve == 0
        cv = sys.cz @ v
        self.ok = self.ok and bool(np.all(np.isfinite(wb)))
        self.lam = lam
        self.d = sys.d
        p, m = sys.d.shape
        self.vector = p == 1 or m == 1
        # residue factors: G = D + (cv * r) @ wb with r = 1 / (jω − λ)
        self.cv = cv
        self.wb = wb
        if self.vector:  # vector residues: G = d + r @ res
            self.res = (cv[0][:, None] * wb) if p == 1 else (wb[:, 0][:, None] * cv.T)
            self.dvec = sys.d.reshape(-1)

    def _terms(self, r: ComplexArray) -> ComplexArray:
        """Σᵢ cvᵢ wbᵢ rᵢ for rows of ``r`` (shape (k, n)), as (k, p, m)."""
        p, m = self.d.shape
        if p == 1:
            return ((r * self.cv[0]) @ self.wb)[:, None, :]
        if m == 1:
            return ((r * self.wb[:, 0]) @ self.cv.T)[:, :, None]
        return np.einsum("pi,ki,im->kpm", self.cv, r, self.wb)

    def sigma(self, w: FloatArray) -> FloatArray:
        """σ_max(G(jω)) on finite frequencies ``w``."""
        with np.errstate(all="ignore"):
            g = self._terms(1.0 / (1j * w[:, None] - self.lam[None, :])) + self.d
            if self.vector:
                val = np.sqrt(np.sum(g.real**2 + g.imag**2, axis=(1, 2)))
            else:
                val = np.linalg.svd(g, compute_uv=False)[:, 0]
        val = np.asarray(val, dtype=float)
        val[~np.isfinite(val)] = -1.0
        return val

    def _derivs(self, w: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """F = σ_max², dF/dω and (vector G only, else NaN) d²F/dω² at ``w``.

        With r = 1/(jω − λ): dG/dω = Σ −j r², d²G/dω² = Σ −2 r³; for a vector G,
        F = ‖G‖², F' = 2 Re(Gᴴ G'), F'' = 2(‖G'‖² + Re(Gᴴ G'')); otherwise
        F' = 2σ Re(uᴴ G' v) with the leading singular vectors.
        """
        r = 1.0 / (1j * w[:, None] - self.lam[None, :])
        r2 = r * r
        k = w.size
        stacked = self._terms(np.concatenate([r, r2, r2 * r]))
        g = stacked[:k] + self.d
        gp = -1j * stacked[k : 2 * k]
        if self.vector:
            gpp = -2.0 * stacked[2 * k :]
            f = np.sum(g.real**2 + g.imag**2, axis=(1, 2))
            fp = 2.0 * np.sum((g.conj() * gp).real, axis=(1, 2))
            fpp = 2.0 * (
                np.sum(gp.real**2 + gp.imag**2, axis=(1, 2))
                + np.sum((g.conj() * gpp).real, axis=(1, 2))
            )
            return f, fp, fpp
        u, sv, vh = np.linalg.svd(g)
        ds = np.einsum("kp,kpm,km->k", u[:, :, 0].conj(), gp, vh[:, 0, :].conj()).real
        return sv[:, 0] ** 2, 2.0 * sv[:, 0] * ds, np.full(k, np.nan)

    def polish(self, w: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
        """Local maxima of σ_max near the positive finite frequencies ``w``.

        Safeguarded Newton steps on dF/dω = 0, F = σ_max² (the second derivative exact
        for a vector G, else a secant of the exact slopes, a forward difference at the
        start); a step is kept only if F increases, otherwise it is halved. A
        candidate stops when its step falls below 1e−12 ω, or 1e−9 of its distance to
        the nearest pole if smaller (the location matters to callers that refine
        frequency grids at the peak, the value is then exact to rounding), when it runs towards
        DC or infinity (below 0.1 of the smallest or above 10 times the largest pole
        modulus, where σ_max is monotone but for cancellations; the level-set test
        catches those) or when it is below a sixteenth of the best. For a vector G of
        at most :data:`SCALAR_MAX` states the steps run in plain Python complex
        arithmetic, one candidate after the other (numpy's per-call cost dominates
        there). Returns the frequencies, their (modal) σ_max and whether every
        candidate stopped.
        """
        if self.vector and self.lam.size <= SCALAR_MAX:
            return self._polish_scalar(w)
        return self._polish_numpy(w)

    def _scalar_derivs(self, w: float) -> tuple[float, float, float]:
        s = 1j * w
        g = list(self._d_list)
        gp = [0j] * len(g)
        gpp = [0j] * len(g)
        for lam_i, res_i in zip(self._lam_list, self._res_list, strict=True):
            r = 1.0 / (s - lam_i)
            r2 = r * r
            r3 = r2 * r
            for k, x in enumerate(res_i):
                g[k] += r * x
                gp[k] += r2 * x
                gpp[k] += r3 * x
        f = fp = fpp = 0.0
        for gk, gpk, gppk in zip(g, gp, gpp, strict=True):
            gc = gk.conjugate()
            f += (gc * gk).real
            fp += (gc * gpk).imag  # Re(conj(g) · (−j gp)) = Im(conj(g) gp)
            fpp += (gpk.conjugate() * gpk).real - 2.0 * (gc * gppk).real
        return f, 2.0 * fp, 2.0 * fpp

    def _polish_scalar(self, ws: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
        self._lam_list = self.lam.tolist()
        self._res_list = self.res.tolist()
        self._d_list = [complex(x) for x in self.dvec.tolist()]
        mags = [abs(x) for x in self._lam_list]
        lo, hi = 0.1 * min(mags), 10.0 * max(mags)
        out_w: list[float] = []
        out_f: list[float] = []
        best = 0.0
        for w0 in ws.tolist():
            w = float(w0)
            if any(abs(w - x) <= 1e-3 * x for x in out_w):
                continue  # converges to a peak already found
            f, fp, fpp = self._scalar_derivs(w)
            dist = min(abs(1j * w - x) for x in self._lam_list)
            cap = math.inf
            for _ in range(_POLISH_ITER):
                if fpp < 0.0 and abs(fp) <= -fpp * _tiny(w, dist):
                    break  # the Newton step is below the location tolerance
                if fpp < 0.0:
                    step = -fp / fpp
                else:
                    step = math.copysign(0.25 * dist, fp)
                step = max(-cap, min(cap, step))
                step = max(-0.9 * w, min(9.0 * w, step))
                trial = w + step
                ft, fpt, fppt = self._scalar_derivs(trial)
                if ft > f and math.isfinite(ft):
                    w, f, fp, fpp, cap = trial, ft, fpt, fppt, math.inf
                    dist = min(abs(1j * w - x) for x in self._lam_list)
                else:
                    cap = 0.5 * abs(step)
                if (
                    abs(step) <= _tiny(w, dist)
                    or fp == 0.0
                    or cap <= 1e-14 * w
                    or not lo <= w <= hi
                    or f < 0.0625 * best
                ):
                    break
            best = max(best, f)
            out_w.append(w)
            out_f.append(f)
        return np.array(out_w), np.sqrt(np.maximum(np.array(out_f), 0.0)), True

    def _polish_numpy(self, w: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
        """:meth:`polish` vectorised over the candidates (the same safeguarded Newton steps
        and stopping rules, except that a candidate is dropped below a quarter of the best);
        returns the frequencies, their (modal) σ_max and whether every candidate stopped.
        """
        w = np.asarray(w, dtype=float).copy()
        k = w.size
        if k == 0:
            return w, np.zeros(0), True
        mags = np.abs(self.lam)
        lo, hi = 0.1 * float(mags.min()), 10.0 * float(mags.max())
        with np.errstate(all="ignore"):
            f, fp, fpp = self._derivs(w)
            if not self.vector:
                h = 1e-4 * np.min(np.abs(1j * w[:, None] - self.lam[None, :]), axis=1)
                fpp = (self._derivs(w + h)[1] - fp) / h
            cap = np.full(k, np.inf)
            done = ~np.isfinite(f)
            for _ in range(_POLISH_ITER):
                dist = np.min(np.abs(1j * w[:, None] - self.lam[None, :]), axis=1)
                newton = -fp / fpp
                step = np.where((fpp < 0) & np.isfinite(newton), newton, np.sign(fp) * 0.25 * dist)
                step = np.clip(np.clip(step, -cap, cap), -0.9 * w, 9.0 * w)
                step[done] = 0.0
                trial = w + step
                ft, fpt, fppt = self._derivs(trial)
                better = np.isfinite(ft) & (ft > f) & ~done
                if not self.vector:
                    fppt = np.where(trial != w, (fpt - fp) / (trial - w), fpp)
                w = np.where(better, trial, w)
                f = np.where(better, ft, f)
                fp = np.where(better, fpt, fp)
                fpp = np.where(better, fppt, fpp)
                cap = np.where(better, np.inf, 0.5 * np.abs(step))
                done |= (np.abs(step) <= _tiny(w, dist)) | (fp == 0) | (cap <= 1e-14 * w)
                done |= (w < lo) | (w > hi) | (f < 0.0625 * np.max(f))
                if done.all():
                    break
        return w, np.sqrt(np.maximum(f, 0.0)), bool(done.all())

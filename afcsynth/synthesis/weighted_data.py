"""The scaled weight–observer cascade of the weighted design: its data, made canonical.

:class:`CascadeData` holds the cascade of K_L (4.33) and the weight W in the time
t' = ω_max t, the harmonic states balanced by |P̄1(jω_k)|^(−1/2), C_d normalised and the
weight in its balanced realisation; :func:`canonical` rounds what the SDPs see so the
same problem in other units gives the same numbers (why: :mod:`.weighted`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import readonly
from afcsynth.norms import hinf_norm
from afcsynth.reparam import DisturbanceModel

__all__ = ["CANON_BITS", "CascadeData", "canonical", "cascade_data", "weighted_norm"]


def _sym(x: Any) -> Any:
    return (x + x.T) / 2


Weight = tuple[NDArray[np.float64], ...]


@dataclass(frozen=True)
class CascadeData:
    """The cascade in scaled coordinates: t' = ω_s t, x_d = T x', x_w = S x_w'.

    ω_s = ω_max (the largest harmonic), T = diag(|P̄1(jω_k)|^(−1/2)) (normalised), and S
    puts the scaled weight in its *balanced* realisation (equal, diagonal Gramians; the
    signs fixed by B_w' > 0): a weight given as a transfer function is realised in a
    companion form whose entries span ω² (the disk drive's fitted W: 3·10⁸ against 1),
    where neither the analysis SDP nor the Riccati proof is accurate. With ``canonical``
    every matrix the SDPs see is rounded to :data:`CANON_BITS` bits of its largest entry
    (module docstring: this is what makes the design unit invariant). Nothing rests on
    the exactness of this scaling: the certificate is formed and checked in the user's
    units. L_d = (ω_s/c) T L' and P = (c²/ω_s) D⁻ᵀP'D⁻¹ with D = diag(T, S).
    """

    omega: float
    c_scale: float
    t: NDArray[np.float64]
    s: NDArray[np.float64]
    a: NDArray[np.float64]
    c: NDArray[np.float64]
    f: NDArray[np.float64]
    aw: NDArray[np.float64]
    bw: NDArray[np.float64]
    cw: NDArray[np.float64]
    dw: NDArray[np.float64]

    @property
    def n(self) -> int:
        """Harmonic states."""
        return int(self.a.shape[0])

    @property
    def m(self) -> int:
        """Weight states."""
        return int(self.aw.shape[0])

    def to_scaled(self, gain: NDArray[np.float64]) -> NDArray[np.float64]:
        """L' from L_d."""
        return np.asarray(gain, dtype=float) * (self.c_scale / self.omega) / self.t[:, None]

    def from_scaled(self, gain: NDArray[np.float64]) -> NDArray[np.float64]:
        """L_d from L'."""
        return np.asarray(gain * self.t[:, None] * (self.omega / self.c_scale), dtype=float)

    def user_lyapunov(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """P = (c²/ω_s) D⁻ᵀP'D⁻¹ (user's coordinates) of a scaled cascade matrix P'."""
        n, m = self.n, p.shape[0] - self.n
        d_inv = np.zeros((n + m, n + m))
        d_inv[:n, :n] = np.diag(1.0 / self.t)
        if m:
            d_inv[n:, n:] = np.linalg.inv(self.s)
        out = (self.c_scale**2 / self.omega) * (d_inv.T @ p @ d_inv)
        return np.asarray(_sym(out))

    def matrices(self, gain: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """(A_cl, B_cl, C_cl) of the scaled cascade for the scaled gain L'."""
        n, m = self.n, self.m
        a_cl = np.block([[self.a - gain @ self.c, np.zeros((n, m))], [self.bw @ self.f, self.aw]])
        b_cl = np.vstack([gain, np.zeros((m, 1))])
        c_cl = np.hstack([self.dw @ self.f, self.cw])
        return a_cl, b_cl, c_cl


CANON_BITS = 28
"""Bits kept of each scaled matrix (relative to its largest entry) by ``canonical``: the
same problem in other units differs by rounding (~1e−14), far below 2⁻²⁸ ≈ 4·10⁻⁹, so
both round to the same numbers; the perturbation is far below the design's back-off."""


def canonical(x: Any, bits: int = CANON_BITS) -> NDArray[np.float64]:
    """``x`` rounded to a grid of 2^(e − bits), 2^e ≥ max|x| (exact in binary).

    Parameters
    ----------
    x : array-like
        The values.
    bits : int
        Bits kept relative to the largest entry.
    """
    arr = np.asarray(x, dtype=float)
    top = float(np.max(np.abs(arr), initial=0.0))
    if top == 0.0 or not np.isfinite(top):
        return arr.copy()
    step = 2.0 ** (math.ceil(math.log2(top)) - bits)
    return np.asarray(np.round(arr / step) * step)


def _balanced(
    aw: NDArray[np.float64], bw: NDArray[np.float64], cw: NDArray[np.float64]
) -> NDArray[np.float64]:
    """S (x_w = S x_w') of the balanced realisation, signs by B_w' ≥ 0; diagonal if W is
    not minimal (singular Gramians), which only loses conditioning."""
    from scipy.linalg import solve_continuous_lyapunov

    try:
        wc = solve_continuous_lyapunov(aw, -bw @ bw.T)
        wo = solve_continuous_lyapunov(aw.T, -cw.T @ cw)
        lc = np.linalg.cholesky(_sym(wc))
        lo = np.linalg.cholesky(_sym(wo))
        u, sv, vt = np.linalg.svd(lo.T @ lc)
        if not (np.all(np.isfinite(sv)) and sv[-1] > 1e-10 * sv[0]):
            raise np.linalg.LinAlgError("nearly non-minimal")
        s = lc @ vt.T / np.sqrt(sv)
        s_inv = (u / np.sqrt(sv)).T @ lo.T
    except (np.linalg.LinAlgError, ValueError):
        b, c = np.abs(bw[:, 0]), np.linalg.norm(cw, axis=0)
        ok = (b > 0) & (c > 0)
        return np.diag(np.where(ok, np.sqrt(b / np.where(ok, c, 1.0)), 1.0))
    b_new, c_new = (s_inv @ bw)[:, 0], (cw @ s)[0]
    sign = np.where(b_new != 0, np.sign(b_new), np.where(c_new < 0, -1.0, 1.0))
    return np.asarray(s * sign[None, :])


def _scaled_weight(
    weight: Weight, omega: float, cs: float
) -> tuple[tuple[NDArray[np.float64], ...], NDArray[np.float64]]:
    """W in the scaled time and output, balanced, and S (x_w = S x_w')."""
    aw, bw, cw, dw = (np.asarray(m, dtype=float) for m in weight)
    aw, bw, cw, dw = aw / omega, bw / omega, cw / cs, dw / cs
    if not aw.shape[0]:
        return (aw, bw, cw, dw), np.zeros((0, 0))
    s = _balanced(aw, bw, cw)
    s_inv = np.linalg.inv(s)
    return (s_inv @ aw @ s, s_inv @ bw, cw @ s, dw), s


def cascade_data(
    model: DisturbanceModel, weight: Weight, *, canonical_data: bool = False
) -> CascadeData:
    """Scale the cascade: time by ω_s, harmonic states by |P̄1(jω_k)|^(−1/2), W balanced.

    Parameters
    ----------
    model : DisturbanceModel
        The re-parameterised model.
    weight : tuple of ndarray
        (A_w, B_w, C_w, D_w) of a stable weight.
    canonical_data : bool
        Round the scaled matrices with :func:`canonical` (the weighted design does; a
        certificate's own analysis does not need to).
    """
    omega = float(max(np.max(model.basis.frequencies), model.basis.fundamental))
    mags = np.abs(model.p1)
    t = model.basis.per_state(1.0 / np.sqrt(mags / np.exp(np.mean(np.log(mags)))))
    cs = float(np.linalg.norm(model.C_d[0] * t))
    w, sw = _scaled_weight(weight, omega, cs)
    mats = [model.A_d / omega, model.C_d * t / cs, model.F_d * t, *w]
    if canonical_data:
        mats = [canonical(x) for x in mats]
    return CascadeData(omega, cs, readonly(t), readonly(sw), *(readonly(x) for x in mats))


def weighted_norm(cd: CascadeData, gain: NDArray[np.float64]) -> float:
    """‖W K_L‖∞ of the scaled gain L' (the same number in every time unit).

    Parameters
    ----------
    cd : CascadeData
        The scaled cascade.
    gain : ndarray
        The scaled gain L'.
    """
    a_cl, b_cl, c_cl = cd.matrices(gain)
    if not np.max(np.linalg.eigvals(a_cl).real) < 0:
        return np.inf
    return float(hinf_norm((a_cl, b_cl, c_cl, np.zeros((1, 1))))[0])

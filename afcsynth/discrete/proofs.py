"""The rigorous LMI proofs of a discrete certificate: the BRL, the weighted cascade, the disk.

Each matrix is formed in the arithmetic ``arith`` (double, or extended as the fallback)
together with an entrywise bound on every rounding and data error, and proved positive
definite by :func:`afcsynth._rigorous.prove_pd` (Cholesky with a rigorous shift). The data
the caller passes are C_z with its enclosure radius e_c (from the stored continuous plant,
T_s and τ: :mod:`afcsynth.discrete.bounds`) and the correctly rounded A_z (mpmath).

* :func:`brl_lmi` — the discrete BRL of :mod:`afcsynth.discrete.hinf` at decay radius ρ:
  proves ‖F(zI − A_L)⁻¹L‖∞ < γ on |z| = 1 and spectral radius < ρ.
* :func:`check_weighted` — the same BRL at ρ = 1 on the cascade of K_L and W
  (:mod:`afcsynth.discrete.weighted`): A₀ = [[A_z, 0], [B_wF, A_w]], C₀ = [C_z, 0],
  L₀ = [L; 0], F₀ = [D_wF, C_w]; it proves ‖W K_L‖∞ < γ_W on the unit circle (and that
  the cascade, hence W, is stable).
* :func:`disk_lmi` / :func:`check_disk` — the LMI-region condition of the disk
  |z − c| < r (Chilali & Gahinet 1996, the disk as an LMI region):
  [[P, (P(A_L − cI))/r], [·ᵀ, P]] ≻ 0 ⇔ P − ĀᵀPĀ ≻ 0 with Ā = (A_L − cI)/r, i.e. every
  eigenvalue of A_L in the disk. The block P(A_L − cI) is formed as PA_z − (PL)C_z − cP,
  never through A_L.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._rigorous import (
    DOUBLE,
    EXTENDED,
    HAS_EXTENDED,
    PDProof,
    U,
    absf,
    accurate_matvec,
    gam,
    prove_pd,
    scaled,
)
from afcsynth.certificate.report import FailureCode

__all__ = ["ARITHMETICS", "brl_lmi", "check_disk", "check_weighted", "disk_lmi", "prove"]

ARITHMETICS = (DOUBLE, EXTENDED) if HAS_EXTENDED else (DOUBLE,)
"""Double first, extended precision as the fallback."""

Arr = NDArray[np.float64]
Fails = list[tuple[FailureCode, str]]


def prove(name: str, mat: NDArray[Any], err: Arr, arith: Any) -> PDProof:
    """:func:`afcsynth._rigorous.prove_pd` of ``mat`` ± ``err`` after diagonal scaling.

    Parameters
    ----------
    name : str
        The matrix's name (messages).
    mat : ndarray
        The symmetric matrix in ``arith``.
    err : ndarray
        Entrywise bound on its error.
    arith : Arithmetic
        DOUBLE or EXTENDED.
    """
    _, ms, e = scaled(name, mat, err)
    return prove_pd(ms, e, arith)


def _closed_loop_block(p: NDArray[Any], ll: Arr, a: Arr, c_z: Arr, e_c: Arr, r_a: Arr,
                       arith: Any) -> tuple[NDArray[Any], Arr, NDArray[Any], Arr]:  # fmt: skip
    """(S, err S, PL, err PL) with S = PA − (PL)C_z formed in ``arith``."""
    dt, u = arith.dtype, arith.u
    n = p.shape[0]
    pe = p.astype(dt)
    v, g_v = accurate_matvec(pe, ll.astype(dt), arith)
    pa = pe @ a.astype(dt)
    vc = v @ c_z.astype(dt)
    s = pa - vc
    abs_p = absf(pe)
    g_s = (
        gam(n, u) * (abs_p @ np.abs(a)) + abs_p @ r_a  # PA: rounding and data
        + u * absf(vc) + g_v @ (np.abs(c_z) + e_c) + absf(v) @ e_c  # (PL)C_z
        + u * absf(s)
    )  # fmt: skip
    return s, g_s, v, g_v


def brl_lmi(
    p: NDArray[Any], ll: Arr, a: Arr, c_z: Arr, e_c: Arr, f: Arr, gamma: float, rho: float,
    arith: Any, *, r_a: Arr | None = None, r_f: Arr | None = None,
) -> tuple[NDArray[Any], Arr]:  # fmt: skip
    """The BRL matrix of :mod:`afcsynth.discrete.hinf` in ``arith`` and its entrywise error.

    Parameters
    ----------
    p : ndarray
        The Lyapunov matrix.
    ll : ndarray
        The gain (column).
    a, c_z, f : ndarray
        A, C_z and the output row F of the system.
    e_c : ndarray
        Entrywise enclosure radius of C_z.
    gamma, rho : float
        The level γ and the decay radius ρ.
    arith : Arithmetic
        DOUBLE or EXTENDED.
    r_a, r_f : ndarray, optional
        Entrywise data errors of A and F (default 2u|A|, 2u|F|: correctly rounded data).
    """
    dt, u = arith.dtype, arith.u
    n = p.shape[0]
    r_a = 2.0 * U * np.abs(a) if r_a is None else r_a
    r_f = 2.0 * U * np.abs(f) if r_f is None else r_f
    s, g_s, v, g_v = _closed_loop_block(p, ll, a, c_z, e_c, r_a, arith)
    rd = dt(rho)
    top, yv = s / rd, v / rd
    g_top = g_s / rho * (1.0 + 2.0 * U) + u * absf(top)
    g_y = g_v / rho * (1.0 + 2.0 * U) + u * absf(yv)
    m = 2 * n + 2
    pe, fe = p.astype(dt), f.astype(dt)
    mat = np.zeros((m, m), dtype=dt)
    err = np.zeros((m, m))
    mat[:n, :n] = pe
    mat[n : 2 * n, n : 2 * n] = pe
    mat[:n, n : 2 * n], mat[n : 2 * n, :n] = top, top.T
    mat[:n, 2 * n : 2 * n + 1], mat[2 * n : 2 * n + 1, :n] = yv, yv.T
    mat[n : 2 * n, 2 * n + 1 :], mat[2 * n + 1 :, n : 2 * n] = fe.T, fe
    mat[2 * n, 2 * n] = mat[2 * n + 1, 2 * n + 1] = dt(gamma)
    err[:n, n : 2 * n], err[n : 2 * n, :n] = g_top, g_top.T
    err[:n, 2 * n : 2 * n + 1], err[2 * n : 2 * n + 1, :n] = g_y, g_y.T
    err[n : 2 * n, 2 * n + 1 :], err[2 * n + 1 :, n : 2 * n] = r_f.T, r_f
    return mat, err


def disk_lmi(
    p: NDArray[Any], ll: Arr, a_z: Arr, c_z: Arr, e_c: Arr, center: float, radius: float,
    arith: Any,
) -> tuple[NDArray[Any], Arr]:  # fmt: skip
    """[[P, P(A_L − cI)/r], [·ᵀ, P]] in ``arith`` and its entrywise error (module docstring).

    Parameters
    ----------
    p : ndarray
        P_disk.
    ll : ndarray
        The gain L.
    a_z, c_z : ndarray
        A_z (correctly rounded) and C_z.
    e_c : ndarray
        Enclosure radius of C_z.
    center, radius : float
        c and r of the disk.
    arith : Arithmetic
        DOUBLE or EXTENDED.
    """
    dt, u = arith.dtype, arith.u
    n = p.shape[0]
    s, g_s, _, _ = _closed_loop_block(p, ll, a_z, c_z, e_c, 2.0 * U * np.abs(a_z), arith)
    pe = p.astype(dt)
    cp = dt(center) * pe  # one rounding per entry (c and P are exact data)
    s2 = s - cp
    g_s2 = g_s + u * absf(cp) + u * absf(s2)
    top = s2 / dt(radius)
    g_top = g_s2 / radius * (1.0 + 2.0 * U) + u * absf(top)
    mat = np.zeros((2 * n, 2 * n), dtype=dt)
    err = np.zeros((2 * n, 2 * n))
    mat[:n, :n] = mat[n:, n:] = pe
    mat[:n, n:], mat[n:, :n] = top, top.T
    err[:n, n:], err[n:, :n] = g_top, g_top.T
    return mat, err


def _record(proofs: dict[str, PDProof], margins: dict[str, float], suffix: str,
            what: str) -> Fails:  # fmt: skip
    fails: Fails = []
    for name, q in proofs.items():
        key = f"{name}{suffix}"
        margins[f"lambda_min_{key}"] = q.lam_min
        margins[f"lambda_min_{key}_lower"] = q.lower
        margins[f"rounding_{key}"] = q.rounding
        if not q.proven:
            code = FailureCode.INDEFINITE if q.lam_min <= 0 else FailureCode.ROUNDING
            fails.append((code, f"{what}: {name} ≻ 0 is not proved (λ_min = {q.lam_min:.3g}, "
                          f"rounding shift {q.shift:.3g})"))  # fmt: skip
    return fails


def cascade(a_z: Arr, f: Arr, weight: tuple[Arr, ...]) -> tuple[Arr, Arr, Arr, Arr]:
    """(A₀, F₀) of the cascade of K_L and W and their entrywise data errors.

    A_z and F are correctly rounded (2u|·|, as :func:`brl_lmi`); B_wF and D_wF are one
    product of stored numbers each (a further rounding): 4u|B_w||F| covers both. A_w and
    C_w are data, exact.

    Parameters
    ----------
    a_z : ndarray
        A_z.
    f : ndarray
        The output row F (F_d, or F_dA_zᵀ in the current form).
    weight : tuple of ndarray
        (A_w, B_w, C_w, D_w).
    """
    aw, bw, cw, dw = weight
    n, m = a_z.shape[0], aw.shape[0]
    a0 = np.zeros((n + m, n + m))
    r_a = np.zeros((n + m, n + m))
    a0[:n, :n], a0[n:, :n], a0[n:, n:] = a_z, bw @ f, aw
    r_a[:n, :n], r_a[n:, :n] = 2.0 * U * np.abs(a_z), 4.0 * U * (np.abs(bw) @ np.abs(f))
    f0 = np.hstack([dw @ f, cw])
    r_f = np.hstack([4.0 * U * (np.abs(dw) @ np.abs(f)), np.zeros_like(cw)])
    return a0, f0, r_a, r_f


def check_weighted(claim: Any, ll: Arr, a_z: Arr, f: Arr, c_z: Arr, e_c: Arr,
                   margins: dict[str, float]) -> Fails:  # fmt: skip
    """Prove P_W ≻ 0 and the cascade BRL at γ_W (module docstring); cross-check the norm.

    Parameters
    ----------
    claim : WeightedClaim
        The weight, γ_W and P_W.
    ll : ndarray
        The gain L.
    a_z, f, c_z : ndarray
        A_z, F and C_z of the model.
    e_c : ndarray
        Enclosure radius of C_z.
    margins : dict
        Filled with ``*_weighted`` entries and ``weighted_hinf_norm``.
    """
    from afcsynth._checks import as_matrix
    from afcsynth.norms_discrete import hinf_norm_discrete

    n, m = a_z.shape[0], claim.A_w.shape[0]
    p = as_matrix("weighted.P", claim.P, (n + m, n + m))
    if not np.array_equal(p, p.T):
        return [(FailureCode.ASYMMETRIC, "weighted: P_W is not exactly symmetric")]
    a0, f0, r_a, r_f = cascade(a_z, f, claim.matrices)
    l0 = np.vstack([ll, np.zeros((m, 1))])
    c0, e0 = np.hstack([c_z, np.zeros((1, m))]), np.hstack([e_c, np.zeros((1, m))])
    proofs: dict[str, PDProof] = {}
    for arith in ARITHMETICS:
        proofs["P"] = prove("P_W", p.astype(arith.dtype), np.zeros(p.shape), arith)
        mat, err = brl_lmi(p, l0, a0, c0, e0, f0, claim.gamma, 1.0, arith, r_a=r_a, r_f=r_f)
        proofs["LMI"] = prove("LMI_W", mat, err, arith)
        if all(q.proven for q in proofs.values()):
            break
    fails = _record(proofs, margins, "_weighted", "||W K_L||inf")
    a_cl = a0 - l0 @ c0
    if not np.max(np.abs(np.linalg.eigvals(a_cl)), initial=0.0) < 1.0:
        why = "weighted: the cascade of K_L and W is not stable (a pole of W or of A_z - L C_z "
        fails.append((FailureCode.WEIGHT_UNSTABLE, why + "on or outside |z| = 1)"))
        return fails
    norm = hinf_norm_discrete((a_cl, l0, f0, np.zeros((1, 1))))[0]
    margins["weighted_hinf_norm"] = norm
    if not norm < claim.gamma:
        fails.append((FailureCode.GAMMA_BELOW_NORM,
                      f"‖W K_L‖∞ = {norm:.8g} is not below γ_W = {claim.gamma:.8g}"))  # fmt: skip
    return fails


def check_disk(claim: Any, ll: Arr, a_z: Arr, c_z: Arr, e_c: Arr,
               margins: dict[str, float]) -> Fails:  # fmt: skip
    """Prove P_disk ≻ 0 and the disk LMI (module docstring); cross-check the poles.

    Parameters
    ----------
    claim : DiskClaim
        (c, r) and P_disk.
    ll : ndarray
        The gain L.
    a_z, c_z : ndarray
        A_z and C_z.
    e_c : ndarray
        Enclosure radius of C_z.
    margins : dict
        Filled with ``*_disk`` entries and ``disk_pole_distance`` (max |λ − c|).
    """
    import math

    from afcsynth._checks import as_matrix
    from afcsynth.errors import RangeError

    c, r = claim.center, claim.radius
    if not (math.isfinite(c) and r > 0 and math.isfinite(r)):
        raise RangeError(f"disk |z − {c!r}| < {r!r} needs a finite centre and radius > 0")
    n = a_z.shape[0]
    p = as_matrix("disk.P", claim.P, (n, n))
    if not np.array_equal(p, p.T):
        return [(FailureCode.ASYMMETRIC, "disk: P_disk is not exactly symmetric")]
    proofs: dict[str, PDProof] = {}
    for arith in ARITHMETICS:
        proofs["P"] = prove("P_disk", p.astype(arith.dtype), np.zeros(p.shape), arith)
        mat, err = disk_lmi(p, ll, a_z, c_z, e_c, c, r, arith)
        proofs["LMI"] = prove("LMI_disk", mat, err, arith)
        if all(q.proven for q in proofs.values()):
            break
    fails = _record(proofs, margins, "_disk", f"disk |z - {c:.6g}| < {r:.6g}")
    dist = float(np.max(np.abs(np.linalg.eigvals(a_z - ll @ c_z) - c)))
    margins["disk_pole_distance"] = dist
    if not dist < r:
        fails.append((FailureCode.CONSTRAINT_VIOLATED, f"a pole of A_z - L C_z lies at "
                      f"distance {dist:.8g} from {c:.6g}, not inside the disk radius "
                      f"r = {r:.8g}"))  # fmt: skip
    return fails

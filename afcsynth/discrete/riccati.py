"""Discrete H∞ of L by Riccati equations, no SDP: design, infimum and certificate matrix.

**Design (the dual state-feedback game).** With a disk D = {|z − c| < r} (the decay
radius ρ is c = 0, r = ρ), substitute z = c + rw: K_L(z) = F(zI − A_L)⁻¹L becomes
F(wI − Ā + L̄C_z)⁻¹L̄ with Ā = (A_z − cI)/r and L̄ = L/r. Transposed, that is the w → u
map of the state feedback u = −L̄ᵀξ on

    ξ⁺ = Āᵀξ + Fᵀw + C_zᵀu,   z = [√ε ξ; u]

(the performance output is the control itself; the small state weight √ε makes the
Riccati equation regular when Ā has eigenvalues on the unit circle, as A_z does at
ρ = 1). The full-information H∞ problem (Green & Limebeer, *Linear Robust Control*, 1995,
§11.2, Thm 11.2.1; Stoorvogel, *The H∞ Control Problem*, 1992, Ch. 7) has a controller with
‖·‖∞ < γ iff the DARE

    X = ĀXĀᵀ + εI − ĀX B (R + BᵀXB)⁻¹ BᵀXĀᵀ,   B = [Fᵀ, C_zᵀ],  R = diag(−γ², 1)

has a stabilising solution X ⪰ 0 with γ² − FXFᵀ > 0 (``scipy.linalg.solve_discrete_are``
with the indefinite R; the weaker γ² − FXFᵀ + (FXC_zᵀ)²/(1 + C_zXC_zᵀ) > 0 is the
full-information condition, where u may see w). Then the one-step game
min_u max_w (|z|² − γ²|w|² + ξ⁺ᵀXξ⁺) is convex–concave, so its saddle-point u is a
function of ξ alone: u = −[(R + BᵀXB)⁻¹BᵀXĀᵀ]_u ξ, the *state-feedback* (not merely
full-information) controller; its row is L̄ᵀ, and L = rL̄. With ε → 0 the level tends to
the infimum over gains; :func:`riccati_infimum` bisects on γ with these conditions (and
the closed loop spectral radius < 1) as the test, in the coordinates of
:func:`afcsynth.discrete.hinf._scaling` (x_d = Tx′, C_z by its norm c: the same data the
SDP sees, so a plant ×10⁹ gives γ ×10⁻⁹ to rounding).

Why the disk gives the unit-circle claim: K_L is analytic outside D and vanishes at ∞, so
(maximum modulus) sup_{|z|=1}|K_L| ≤ sup_{|z−c|=r}|K_L| when D lies in the unit disk; the
decay radius is the case c = 0 of the ``shifted`` formulation (Re s < −α ↦ |z| < e^{−αT_s}).

**Certificate (analysis DARE for the fixed L).** For a Schur-stable A = A_L/ρ, B = L/ρ and
C = F with ‖C(zI − A)⁻¹B‖∞ < γ, the stabilising solution of

    P = AᵀPA + CᵀC/γ + AᵀPB(γ − BᵀPB)⁻¹BᵀPA + εI

(``solve_discrete_are(A, B, CᵀC/γ + εI, −γ)``) has P ≻ 0 and γ − BᵀPB > 0, and its Schur
complements make the discrete BRL matrix of :mod:`afcsynth.discrete.hinf` positive
definite — the matrix :class:`~afcsynth.discrete.certificate.DiscreteCertificate` stores
and :func:`~afcsynth.discrete.certificate.verify_discrete_certificate` proves. ε =
(γ² − ‖G‖²)/(2γh²), h = ‖(zI − A)⁻¹B‖∞, keeps the augmented output [C; √(εγ)I] below γ
(the discrete form of :func:`afcsynth.synthesis.weighted.riccati_certificate_matrix`).
That P sits on the edge of the feasible set (margin ~εI), too thin for the rigorous check
at 80 states, so :func:`brl_matrix` solves the DARE for an inner radius σρ < ρ at which the
norm is still below γ: at ρ the Stein part then has the margin (1 − σ²)AᵀPA as well.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from afcsynth.discrete.model import DiscreteModel

__all__ = ["brl_matrix", "disk_matrix", "riccati_feasible", "riccati_gain", "riccati_infimum"]

#: State weight of the design game in the scaled coordinates (C_z of norm 1, F of O(1)):
#: it moves the level by ~1e−8 relative (measured: the SDP infimum agrees to 1e−7).
STATE_WEIGHT = 1e-10

_GAMMA_CAP = 1e8  # scaled levels above this are "infeasible" (the disk is too small)


def _scaled(model: DiscreteModel) -> tuple[NDArray[np.float64], ...]:
    from afcsynth.discrete.hinf import _scaling

    t, c = _scaling(model)
    return model.A_z, model.C_z * t / c, model.F_out * t, t, np.array(c)


def _dare(
    a: NDArray[np.float64], b: NDArray[np.float64], q: NDArray[np.float64], r: NDArray[np.float64]
) -> NDArray[np.float64]:
    """X of AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q = 0: SLICOT's SB02OD when slycot is
    installed (2.5× faster than scipy at 80 states, the same X to 5·10⁻¹¹, measured),
    ``scipy.linalg.solve_discrete_are`` otherwise. Raises ``LinAlgError`` on failure; the
    callers check X ⪰ 0 and the closed loop themselves, so neither solver is trusted."""
    try:
        import slycot
    except ImportError:
        slycot = None
    if slycot is not None:
        n, m = b.shape
        try:
            out = slycot.sb02od(n, m, a, b, q, r, "D", L=np.zeros((n, m)), fact="N")
        except Exception as exc:  # SlycotArithmeticError, ValueError: no solution
            raise np.linalg.LinAlgError(str(exc)) from None
        return np.asarray(out[0], dtype=float)
    from scipy.linalg import solve_discrete_are

    return np.asarray(solve_discrete_are(a, b, q, r))


def _design_dare(
    a: NDArray[np.float64], cc: NDArray[np.float64], f: NDArray[np.float64],
    gamma: float, center: float, radius: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:  # fmt: skip
    """(L̄, X) of the state-feedback game at scaled level γ, or None (no DARE solution)."""
    n = a.shape[0]
    abar_t = (a - center * np.eye(n)).T / radius
    b = np.hstack([f.T, cc.T])
    r = np.diag([-(gamma**2), 1.0])
    try:
        x = _dare(abar_t, b, STATE_WEIGHT * np.eye(n), r)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(x)):
        return None
    x = (x + x.T) / 2
    try:
        k = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ abar_t)
    except np.linalg.LinAlgError:
        return None
    return np.asarray(k[1:2, :].T, dtype=float), np.asarray(x, dtype=float)


def _ok(
    a: NDArray[np.float64], cc: NDArray[np.float64], f: NDArray[np.float64],
    gamma: float, center: float, radius: float,
) -> NDArray[np.float64] | None:  # fmt: skip
    """L (scaled coordinates) meeting the existence conditions at level γ, or None."""
    out = _design_dare(a, cc, f, gamma, center, radius)
    if out is None:
        return None
    lbar, x = out
    w = np.linalg.eigvalsh(x)
    if w[0] < -1e-12 * max(1.0, abs(w[-1])):
        return None
    if not gamma**2 - (f @ x @ f.T)[0, 0] > 0:  # u must not see w: γ² − FXFᵀ > 0
        return None
    n = a.shape[0]
    a_cl = (a - center * np.eye(n)) / radius - lbar @ cc
    if not np.max(np.abs(np.linalg.eigvals(a_cl))) < 1.0:
        return None
    return radius * lbar


def riccati_gain(
    model: DiscreteModel, gamma: float, *, radius: float = 1.0, center: float = 0.0
) -> NDArray[np.float64] | None:
    """The central gain L at level γ in the disk |z − c| < r (module docstring), or None.

    Parameters
    ----------
    model : DiscreteModel
        The sampled model.
    gamma : float
        The level γ on ‖F(zI − A_L)⁻¹L‖∞ over the circle |z − c| = r.
    radius : float
        r (the decay radius ρ when ``center`` is 0).
    center : float
        c, a real centre (the disk must lie in the unit disk: |c| + r ≤ 1).
    """
    a, cc, f, t, c = _scaled(model)
    lbar = _ok(a, cc, f, gamma * float(c), center, radius)
    return None if lbar is None else t[:, None] * lbar / float(c)


def riccati_feasible(
    model: DiscreteModel, gamma: float, *, radius: float = 1.0, center: float = 0.0
) -> bool:
    """Whether a gain with ‖K_L‖∞ < γ on |z − c| = r and its poles in the disk exists.

    Parameters
    ----------
    model : DiscreteModel
        The sampled model.
    gamma : float
        The level γ.
    radius : float
        r (the decay radius ρ when ``center`` is 0).
    center : float
        c, the real centre.
    """
    return riccati_gain(model, gamma, radius=radius, center=center) is not None


def riccati_infimum(
    model: DiscreteModel,
    *,
    radius: float = 1.0,
    center: float = 0.0,
    rtol: float = 1e-8,
    upper: float | None = None,
) -> float:
    """γ*: the infimum level of the disk |z − c| < r by bisection on the DARE conditions.

    Starts at the interpolation bound max_k 1/|P̄1(e^{jω_kT_s})| (no gain beats it on the
    unit circle, hence on any circle of a disk inside it): if the floor·(1 + rtol) is
    feasible that is the answer (one DARE); otherwise doubles until feasible and bisects
    to ``rtol`` (~25 DAREs); ``math.inf`` when no level below 10⁸ (scaled) is feasible.

    Parameters
    ----------
    model : DiscreteModel
        The sampled model.
    radius : float
        r (the decay radius ρ when ``center`` is 0).
    center : float
        c, the real centre.
    rtol : float
        Relative width of the final bracket.
    upper : float, optional
        A level known to be feasible (unscaled): the bisection starts from [floor, upper].
    """
    a, cc, f, _, c = _scaled(model)
    scale = float(c)
    lo = model.interpolation_bound * scale * (1.0 - 1e-9)
    if _ok(a, cc, f, lo * (1.0 + rtol), center, radius) is not None:
        return lo * (1.0 + rtol) / scale  # at the floor (ρ = 1 in practice): 1 DARE
    hi = lo * 1.25 if upper is None else upper * scale
    while _ok(a, cc, f, hi, center, radius) is None:
        lo, hi = hi, 2.0 * hi
        if hi > _GAMMA_CAP:
            return math.inf
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if _ok(a, cc, f, mid, center, radius) is None:
            lo = mid
        else:
            hi = mid
    return hi / scale


def brl_matrix(
    model: DiscreteModel, gain: NDArray[np.float64], gamma: float, radius: float
) -> NDArray[np.float64] | None:
    """P ≻ 0 of the discrete BRL of :mod:`afcsynth.discrete.hinf` for the fixed ``gain``
    at level γ and decay radius ρ (the analysis DARE of the module docstring), or None.

    Computed in the scaled coordinates and mapped back (P = cT⁻¹P′T⁻¹), as the SDP is.

    Parameters
    ----------
    model : DiscreteModel
        The sampled model.
    gain : ndarray
        The predictor gain L (n×1).
    gamma : float
        The level γ (‖K_L‖∞ < γ on the unit circle is what P proves).
    radius : float
        ρ in (0, 1].
    """
    from afcsynth.norms_discrete import hinf_norm_discrete

    a, cc, f, t, c = _scaled(model)
    scale = float(c)
    lbar = scale * np.asarray(gain, dtype=float).reshape(-1, 1) / t[:, None]
    g = gamma * scale
    a_l = a - lbar @ cc
    spectral = float(np.max(np.abs(np.linalg.eigvals(a_l))))
    if not spectral < radius:
        return None
    norm = hinf_norm_discrete((a_l / radius, lbar / radius, f, np.zeros((1, 1))))[0]
    if not norm < g:
        return None

    # Solve the DARE at an inner radius σρ (σ < 1): P then has the margin (1 − σ²)P in the
    # Stein part at ρ, not only εI, which the rigorous check needs (C_z is known to ~1e−7
    # at the 40th harmonic). σ as far from 1 as the norm at σρ allows: bisection on k.
    def inner(k: int) -> float:
        return radius * (1.0 - 0.5**k * (1.0 - spectral / radius))

    def fits(k: int) -> bool:
        r = inner(k)
        return bool(hinf_norm_discrete((a_l / r, lbar / r, f, np.zeros((1, 1))))[0] < mid)

    mid = 0.5 * (norm + g)
    lo, hi = 0, 24
    if fits(1):
        hi = 1
    while hi - lo > 1:
        k = (lo + hi) // 2
        lo, hi = (lo, k) if fits(k) else (k, hi)
    for k in (hi, hi + 2, hi + 6):
        r = inner(k)
        p = _analysis_dare(a_l / r, lbar / r, f, g, mid)
        if p is not None:
            full = scale * p / np.outer(t, t)
            return np.asarray((full + full.T) / 2)
    return None


def disk_matrix(
    model: DiscreteModel, gain: NDArray[np.float64], center: float, radius: float
) -> NDArray[np.float64] | None:
    """P_disk ≻ 0 with r²P − (A_L − cI)ᵀP(A_L − cI) ≻ 0 for the fixed ``gain``, or None.

    The Stein equation ĀᵀPĀ − P + I = 0 for Ā = (A_L − cI)/r_in at the inner radius
    r_in = (max|λ − c| + r)/2, in the scaled coordinates of :func:`brl_matrix`: at r the
    Stein part is then P − (r_in/r)²(P − I) ⪰ (1 − (r_in/r)²)P, a margin the rigorous check
    of :func:`afcsynth.discrete.proofs.disk_lmi` can see. None if a pole is not inside.

    Parameters
    ----------
    model : DiscreteModel
        The sampled model.
    gain : ndarray
        The predictor gain L (n×1).
    center, radius : float
        c and r of the disk |z − c| < r.
    """
    from scipy.linalg import solve_discrete_lyapunov

    a, cc, _, t, c = _scaled(model)
    lbar = float(c) * np.asarray(gain, dtype=float).reshape(-1, 1) / t[:, None]
    shifted = a - lbar @ cc - center * np.eye(a.shape[0])
    dist = float(np.max(np.abs(np.linalg.eigvals(shifted))))
    if not dist < radius:
        return None
    abar = shifted / (0.5 * (dist + radius))
    p = solve_discrete_lyapunov(abar.T, np.eye(a.shape[0]))
    p = (p + p.T) / 2
    if not np.all(np.isfinite(p)) or np.linalg.eigvalsh(p)[0] <= 0:
        return None
    full = p / np.outer(t, t)
    return np.asarray((full + full.T) / 2)


def _analysis_dare(
    am: NDArray[np.float64], bm: NDArray[np.float64], f: NDArray[np.float64],
    level: float, below: float,
) -> NDArray[np.float64] | None:  # fmt: skip
    """The stabilising P of the BRL DARE at ``level`` if ‖f(zI − am)⁻¹bm‖∞ < ``below``."""
    from afcsynth.norms_discrete import hinf_norm_discrete

    n = am.shape[0]
    norm = hinf_norm_discrete((am, bm, f, np.zeros((1, 1))))[0]
    if not norm < below:
        return None
    h = hinf_norm_discrete((am, bm, np.eye(n), np.zeros((n, 1))))[0]
    eps = (level**2 - norm**2) / (2.0 * level * max(h, np.finfo(float).tiny) ** 2)
    try:
        p = _dare(am, bm, f.T @ f / level + eps * np.eye(n), -level * np.eye(1))
    except (np.linalg.LinAlgError, ValueError):
        return None
    p = (p + p.T) / 2
    if not np.all(np.isfinite(p)) or np.linalg.eigvalsh(p)[0] <= 0:
        return None
    if not (level - (bm.T @ p @ bm)[0, 0]) > 0:
        return None
    return np.asarray(p)

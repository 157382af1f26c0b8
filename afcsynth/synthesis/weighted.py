"""The weighted design ‖W K_L‖∞ < γ on the full weight–observer cascade (cvxpy, Clarabel).

The cascade of K_L (4.33) and the weight W has states (x_d, x_w)::

    A_cl = [[A_d − L_dC_d, 0], [B_wF_d, A_w]],  B_cl = [L_d; 0],  C_cl = [D_wF_d, C_w].

Its bounded real lemma with a *full* Lyapunov matrix P is exact (min γ = ‖W K_L‖∞ for a
fixed L_d), but the products P[L_d; 0] make it bilinear in (P, L_d): the change of
variable Y = P L_d of the unweighted LMI linearises it only for a block-diagonal
P = diag(P₁, P₂). That block-diagonal SDP (:func:`afcsynth.synthesis.lmi.hinf_sdp`) is
in practice no better than the product bound ‖W‖∞‖K_L‖∞ (on the grid converter: 1.006
against a true ‖W K_L‖∞ of 0.77 for the same gain) — a block-diagonal storage function
cannot see the phase of K_L against W. This module starts from a gain (the closed-form
shifted design, :func:`afcsynth.synthesis.hinf` ``weight=``) and descends on the true
objective:

1. *analysis step* (L_d fixed): the full-P BRL at the level γ_k(1 + slack), γ_k = ‖W K_L‖∞
   of the current gain, maximising the strictness margin (a centred P), with a separate
   decay Lyapunov matrix P_d when α > 0;
2. *gain step* (P, P_d fixed): the same LMIs are linear in L_d; minimise γ.

Each gain step's γ bounds the new ‖W K_L‖∞ (its P proves it), so the best gain seen is
kept; the slack shrinks when a round gains little, and the loop stops at the floor
max_k |W(jω_k)|/|P̄1(jω_k)| that no gain can beat. It is a local method (the problem is
bilinear), never claimed to reach the weighted optimum.

*Scaling.* Every step is solved in the time t' = ω_max t, with the harmonic states
balanced, C_d normalised and the weight in its balanced realisation (:class:`CascadeData`),
so Clarabel sees O(1) data with the plant in SI units.

*Unit invariance.* The analysis step's optimum is not unique (a maximal margin is reached
by many P), so which P Clarabel returns, and so the descent's path, hangs on rounding:
seconds and milliseconds differed by 4e−4 in the certified bound. The descent therefore
runs on *canonical* data: every scaled matrix is rounded to :data:`CANON_BITS` bits of
its largest entry (:func:`canonical`, exact in binary). A change of time unit changes the
scaled data by rounding only (~1e−14), which this rounding absorbs, so the SDPs, the
path and the gain L' are the same numbers; the certified bound (1 + backoff)‖W K_L‖∞ is
then computed on the exact data and agrees to ~1e−15. The rounding perturbs the problem
by ~1e−8 relative, far below the back-off (the start gain, an SDP solution when
constraints are imposed, is rounded to 12 bits: :func:`canonical_start`), and nothing
rests on it: the certificate
(:mod:`.weighted_cert`) is formed for the exact data and checked independently.
Limits: a scaled entry within ~1e−14 of a rounding boundary would round apart (odds
~1e−6 an entry), and a weight with two equal Hankel singular values has no unique
balanced realisation; either brings back the path dependence, not unsoundness.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from afcsynth.norms import hinf_norm
from afcsynth.reparam import DisturbanceModel
from afcsynth.synthesis._clarabel import solve as clarabel_solve
from afcsynth.synthesis._common import P_BOUND, STRICTNESS
from afcsynth.synthesis.regions import region_lmis
from afcsynth.synthesis.result import Status
from afcsynth.synthesis.weighted_data import (
    CANON_BITS,
    CascadeData,
    Weight,
    _scaled_weight,
    canonical,
    cascade_data,
    weighted_norm,
)

__all__ = [
    "CANON_BITS",
    "START_BITS",
    "CascadeData",
    "canonical",
    "canonical_start",
    "cascade_data",
    "descend",
    "descent_extras",
    "riccati_certificate_matrix",
    "weighted_norm",
]


def _sym(x: Any) -> Any:
    return (x + x.T) / 2


@dataclass(frozen=True)
class _Extras:
    """Constraints of the descent in scaled coordinates (see :mod:`.regions`)."""

    radius: float | None = None  # r/ω_s
    damping: float | None = None
    noise: tuple[tuple[NDArray[np.float64], ...], float] | None = None
    gain_bound: float | None = None  # on ‖T L'‖, = κ c/ω_s

    @property
    def regions(self) -> bool:
        return self.radius is not None or self.damping is not None


def descent_extras(model: DisturbanceModel, cd: CascadeData, cons: Any) -> _Extras:
    """The constraints of a design (:class:`~.regions.DesignConstraints`) for the descent.

    Parameters
    ----------
    model : DisturbanceModel
        The model.
    cd : CascadeData
        Its scaled cascade.
    cons : DesignConstraints or None
        The constraints.
    """
    if cons is None:
        return _Extras()
    noise = None
    if cons.noise_gain is not None:
        pl = model.plant
        mats = (pl.A, pl.B, pl.C, np.array([[pl.D]]))
        scaled, _ = _scaled_weight(mats, cd.omega, cd.c_scale)
        noise = (tuple(canonical(x) for x in scaled), float(cons.noise_gain))
    return _Extras(
        None if cons.pole_radius is None else float(canonical(cons.pole_radius / cd.omega)),
        cons.damping,
        noise,
        None if cons.gain_bound is None else cons.gain_bound * cd.c_scale / cd.omega,
    )


def _cascade_brl(pa: Any, pb: Any, c_cl: NDArray[np.float64], level: Any) -> Any:
    """The BRL matrix [[PA + AᵀP, PB, Cᵀ], [BᵀP, −γ, 0], [C, 0, −γ]] (symmetrised)."""
    zero = np.zeros((1, 1))
    g = -level * np.eye(1)
    brl = cp.bmat([[pa + pa.T, pb, c_cl.T], [pb.T, g, zero], [c_cl, zero, g]])
    return _sym(brl)


def _series(
    cd: CascadeData, w: tuple[NDArray[np.float64], ...], gain: Any
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(A0, E, C_cl) of K_L followed by w: A_cl = A0 − E L' [C_d', 0], B_cl = E L'."""
    aw, bw, cw, dw = w
    n, m = cd.n, aw.shape[0]
    a0 = np.block([[cd.a, np.zeros((n, m))], [bw @ cd.f, aw]])
    e = np.vstack([np.eye(n), np.zeros((m, n))])
    return a0, e, np.hstack([dw @ cd.f, cw])


def riccati_certificate_matrix(
    a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64], level: float
) -> NDArray[np.float64] | None:
    """P ≻ 0 with AᵀP + PA + PBBᵀP/γ + CᵀC/γ = −εI (the BRL at γ = ``level``, strictly).

    The stabilising solution of the Riccati equation for the output [C; √(εγ) I], which
    exists when ‖C(sI − A)⁻¹B‖∞ < γ; ε = (γ² − ‖G‖²)/(2γh²), h = ‖(sI − A)⁻¹B‖∞, keeps the
    augmented norm below γ. No SDP: accurate where the analysis SDP is not (a highly
    non-normal A_L, as the disk drive's fast gains give, leaves Clarabel inaccurate). It
    sits on the edge of the feasible set (a poor start for a gain step, fine for a proof).

    Parameters
    ----------
    a, b, c : ndarray
        A stable state space (D = 0).
    level : float
        γ.
    """
    from scipy.linalg import solve_continuous_are

    norm = float(hinf_norm((a, b, c, np.zeros((1, 1))))[0])
    if not norm < level:
        return None
    size = a.shape[0]
    h = float(hinf_norm((a, b, np.eye(size), np.zeros((size, 1))))[0])
    eps = (level**2 - norm**2) / (2.0 * level * max(h, np.finfo(float).tiny) ** 2)
    try:
        x = solve_continuous_are(a, b, c.T @ c / level + eps * np.eye(size), -level * np.eye(1))
    except (np.linalg.LinAlgError, ValueError):
        return None
    x = (x + x.T) / 2
    if not np.all(np.isfinite(x)) or np.linalg.eigvalsh(x)[0] <= 0:
        return None
    return np.asarray(x)


def _analysis(
    cd: CascadeData, gain: NDArray[np.float64], level: float, alpha: float, ex: _Extras
) -> dict[str, NDArray[np.float64]] | None:
    """Centred Lyapunov matrices proving every claim of the fixed scaled gain L', or None.

    One SDP maximising the sum of the margins t_i of P_i ⪰ t_iI (P_i ⪯ P_BOUND·I) and
    LMI_i ⪯ −t_iI, one margin per matrix (the problems are independent: a common margin let
    the tightest one — the decay LMI of a gain that just meets α — pin every other matrix
    to the edge, and the descent with a decay crawled: 14.2 → 11.3 in 12 rounds on the
    grid converter at α = 3.14 rad/s, against 14.2 → 3.76 with one margin each). The
    matrices: ``P`` (cascade BRL at ``level``), ``P_d`` (decay α'), ``P_disk`` and
    ``P_sector`` (regions), ``P_n`` (noise cascade). A centred P leaves the gain step
    room: the stabilising Riccati solution (an edge of the feasible set) or the mean of
    the two extreme ones let the descent gain only ~0.1 % a round on the grid
    converter, the centred P reaches the floor in a few rounds. The optimum is not
    unique: hence the canonical data (module docstring).
    """
    n = cd.n
    cons: list[Any] = []
    found: dict[str, Any] = {}
    margins: list[Any] = []

    def lyap(name: str, size: int) -> tuple[Any, Any]:
        p, t = cp.Variable((size, size), symmetric=True), cp.Variable()
        found[name] = p
        margins.append(t)
        cons.extend([t >= STRICTNESS, p >> t * np.eye(size), p << P_BOUND * np.eye(size)])
        return p, t

    def negdef(m: Any, t: Any) -> None:
        cons.append(m << -t * np.eye(m.shape[0]))

    a_cl, b_cl, c_cl = cd.matrices(gain)
    p, tp = lyap("P", n + cd.m)
    negdef(_cascade_brl(p @ a_cl, p @ b_cl, c_cl, level), tp)
    a_l = cd.a - gain @ cd.c
    if alpha > 0:
        pd, td = lyap("P_d", n)
        negdef(_sym(a_l.T @ pd + pd @ a_l + 2 * alpha * pd), td)
    if ex.radius is not None:
        pr, tr = lyap("P_disk", n)
        cons.extend(region_lmis(pr, pr @ a_l, ex.radius, None, tr))
    if ex.damping is not None:
        ps, ts = lyap("P_sector", n)
        cons.extend(region_lmis(ps, ps @ a_l, None, ex.damping, ts))
    if ex.noise is not None:
        wn, eta = ex.noise
        a0n, en, cn = _series(cd, wn, gain)
        an = a0n - en @ gain @ np.hstack([cd.c, np.zeros((1, wn[0].shape[0]))])
        pn, tn = lyap("P_n", n + wn[0].shape[0])
        negdef(_cascade_brl(pn @ an, pn @ en @ gain, cn, eta), tn)
    out = clarabel_solve(cp.Problem(cp.Maximize(sum(margins)), cons))
    if not out.success or any(v.value is None for v in found.values()):
        return None
    return {k: np.asarray(_sym(v.value)) for k, v in found.items()}


def _gain_step(
    cd: CascadeData, mats: dict[str, NDArray[np.float64]], alpha: float, ex: _Extras
) -> NDArray[np.float64] | None:
    """L' minimising γ of the cascade BRL with every Lyapunov matrix fixed."""
    n = cd.n
    y = cp.Variable((n, 1))
    g = cp.Variable()
    eps = STRICTNESS
    cons: list[Any] = []
    series: list[tuple[str, Weight, Any]] = [("P", (cd.aw, cd.bw, cd.cw, cd.dw), g)]
    if ex.noise is not None:
        series.append(("P_n", ex.noise[0], ex.noise[1]))
    for key, w, level in series:
        if key not in mats:
            continue
        p = mats[key]
        a0, e, c_cl = _series(cd, w, None)
        c0 = np.hstack([cd.c, np.zeros((1, w[0].shape[0]))])
        pe = p @ e
        brl = _cascade_brl(p @ a0 - pe @ y @ c0, pe @ y, c_cl, level)
        cons.append(brl << -eps * np.eye(brl.shape[0]))
    if "P_d" in mats:
        pd = mats["P_d"]
        x = pd @ cd.a - pd @ y @ cd.c
        cons.append(_sym(x + x.T + 2 * alpha * pd) << -eps * np.eye(n))
    for key, radius, damping in (("P_disk", ex.radius, None), ("P_sector", None, ex.damping)):
        if key in mats:
            pr = mats[key]
            cons.extend(region_lmis(pr, pr @ cd.a - pr @ y @ cd.c, radius, damping, eps))
    if ex.gain_bound is not None:
        cons.append(cp.norm(cp.multiply(cd.t, y[:, 0])) <= ex.gain_bound)
    out = clarabel_solve(cp.Problem(cp.Minimize(g), cons))
    # an inaccurate point is still a candidate: descend() keeps it only if its true
    # ‖W K_L‖∞ is lower and it meets the constraints (near the floor the disk drive's gain
    # steps end optimal_inaccurate from most starts)
    usable = out.success or out.status is Status.OPTIMAL_INACCURATE
    if not usable or y.value is None or not np.all(np.isfinite(y.value)):
        return None
    return np.asarray(y.value, dtype=float)


START_BITS = (12, 24)
"""Bits kept of the start gain (:func:`canonical_start`): the constrained start is an SDP
solution, the same in other units only to the solver's tolerance (~1e−8), which 12 bits
(2.4·10⁻⁴) absorb; 24 if the coarser rounding breaks a constraint."""


def canonical_start(
    cd: CascadeData, gain: NDArray[np.float64], alpha: float, feasible: Any = None
) -> NDArray[np.float64]:
    """The scaled start L' rounded (:func:`canonical`, relative to its largest entry: an
    SDP's error is) to :data:`START_BITS` bits, still meeting the decay and the
    constraints (else the next, finer rounding; else L' itself).

    Parameters
    ----------
    cd : CascadeData
        The (canonical) scaled cascade.
    gain : ndarray
        The start L' (scaled).
    alpha : float
        The scaled decay α' it must keep.
    feasible : callable, optional
        ``feasible(L')``: whether a gain meets the design's constraints.
    """
    for bits in START_BITS:
        trial = canonical(gain, bits)
        decay = -float(np.max(np.linalg.eigvals(cd.a - trial @ cd.c).real))
        if decay > alpha and (feasible is None or feasible(trial)):
            return trial
    return np.asarray(gain, dtype=float)


def descend(
    cd: CascadeData,
    gain: NDArray[np.float64],
    alpha: float,
    *,
    max_steps: int = 12,
    tol: float = 1e-3,
    slack: float = 1.0,
    min_slack: float = 1e-2,
    extras: _Extras | None = None,
    feasible: Any = None,
    floor: float = 0.0,
) -> tuple[NDArray[np.float64], list[float]]:
    """Alternate analysis and gain steps from the scaled gain ``gain``; the best L' and the
    history of ‖W K_L‖∞ (module docstring).

    Parameters
    ----------
    cd : CascadeData
        The scaled cascade.
    gain : ndarray
        The starting scaled gain L' (it must meet the constraints).
    alpha : float
        The scaled decay rate α' = α/ω_s the gains must keep.
    max_steps : int
        Most analysis/gain rounds.
    tol : float
        A round that improves ‖W K_L‖∞ by less than this (relative) shrinks the slack;
        the descent also stops within ``tol`` of ``floor``.
    slack : float
        The analysis step's level above the current norm, relative: room for the gain
        step (a level far above the norm centres P and allows long steps; on the grid
        converter slack 0.02 gains 1 % per round, slack 1 reaches the interpolation floor
        in five). It is divided by 4 after a round that improves by less than ``tol``.
    min_slack : float
        Stop when the slack falls below this.
    extras : _Extras, optional
        Constraints imposed in every gain step (:func:`descent_extras`).
    feasible : callable, optional
        ``feasible(L')`` says whether a gain meets the design's constraints (a plain
        check); a gain that fails it is not accepted.
    floor : float
        A lower bound on ‖W K_L‖∞ (the interpolation bound).
    """
    ex = extras if extras is not None else _Extras()
    best, best_norm = gain, weighted_norm(cd, gain)
    history = [best_norm]
    for _ in range(max_steps):
        if slack < min_slack or best_norm <= floor * (1.0 + tol):
            break
        new = None
        mats = _analysis(cd, best, best_norm * (1.0 + slack), alpha, ex)
        if mats is not None:
            new = _gain_step(cd, mats, alpha, ex)
        value = np.inf if new is None else weighted_norm(cd, new)
        if new is not None and alpha > 0:
            if not -np.max(np.linalg.eigvals(cd.a - new @ cd.c).real) > alpha:
                value = np.inf
        if new is not None and feasible is not None and not feasible(new):
            value = np.inf
        if value < best_norm:
            assert new is not None
            history.append(value)
            improved = value < best_norm * (1.0 - tol)
            best, best_norm = new, value
            if improved:
                continue
        slack /= 4.0  # a centred P at a lower level: smaller, surer steps
    return best, history

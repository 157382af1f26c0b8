"""Discrete H∞ synthesis of L by the bounded real lemma with a decay radius (cvxpy + Clarabel).

K_L(z) = F(zI − A_L)⁻¹L with A_L = A_z − LC_z and F = F_d (predictor) or F_dA_zᵀ (current
form; same modulus on |z| = 1, :mod:`afcsynth.discrete.model`). The discrete BRL
(de Souza & Xie 1992; the Schur-complement form of Gahinet & Apkarian 1994) for
(A_L/ρ, L/ρ, F) with Y = PL is linear in (P, Y, γ):

    [[P,          (PA_z − YC_z)/ρ,  Y/ρ,  0 ],
     [·ᵀ,         P,                0,    Fᵀ],
     [·ᵀ,         0,                γ,    0 ],
     [0,          F,                0,    γ ]] ≻ 0.

Its Schur complements give A_ρᵀPA_ρ − P + FᵀF/γ + … ≺ 0 with A_ρ = A_L/ρ: the LMI proves
‖F(ρzI − A_L)⁻¹L‖∞ < γ over |z| = 1, hence (maximum modulus on |z| ≥ ρ, where the
function is analytic and vanishes at ∞) ‖K_L‖∞ < γ on the unit circle *and* spectral
radius ρ(A_L) < ρ — the discrete counterpart of the ``shifted`` formulation of
:mod:`afcsynth.synthesis.lmi` (z = e^{sT_s} maps Re s < −α onto |z| < e^{−αT_s}).

The closed form of :mod:`afcsynth.synthesis.fast` does *not* carry over: there the best
Y is γC_dᵀ whatever P, because L enters the Schur complement only through Y and YYᵀ/γ.
In discrete time the complement contains LᵀPL = YᵀP⁻¹Y, so the best Y depends on P and
completing the square leads to the discrete H∞-filter Riccati equation, not to two Stein
equations. ``hinf_fast`` therefore has no discrete version; that Riccati equation is the
``method="riccati"`` route of :func:`dhinf` (:mod:`afcsynth.discrete.riccati`: no SDP, the
route ``"auto"`` takes above :data:`SDP_MAX_STATES` states, and the only one with a disk
region or a gain bound).

Strictness, scaling and back-off follow the continuous SDP: the infimum γ*(ρ) with the
non-strict LMI, then the design at a fixed γ maximising a margin t (every "≻ 0" as "⪰ tI",
P ⪯ 10⁶I) on a problem scaled per harmonic (x_d = Tx′, C_z by its norm c); the result
gets a :class:`~afcsynth.discrete.certificate.DiscreteCertificate` and is certified only
if that passes the independent check.
"""

from __future__ import annotations

import math
import time
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import positive
from afcsynth.discrete.certificate import DiscreteCertificate, verify_discrete_certificate
from afcsynth.discrete.model import DiscreteModel
from afcsynth.discrete.result import DiscreteGainDesign
from afcsynth.errors import (
    InfeasibleBoundError,
    RangeError,
    SynthesisError,
    UnsupportedSystemError,
)
from afcsynth.synthesis._clarabel import solve as clarabel_solve
from afcsynth.synthesis._common import COND_LIMIT, DEFAULT_BACKOFF, P_BOUND, STRICTNESS
from afcsynth.synthesis.result import Diagnostics, Status

__all__ = ["DHINF_METHODS", "SDP_MAX_STATES", "dhinf", "discrete_infimum"]

_MAX_RECOVERIES = 3

#: ``dhinf(method="auto")`` solves the SDP up to this many harmonic states and the Riccati
#: equations above (docs/synthesis.md "Discrete time": the measured crossover).
SDP_MAX_STATES = 12

DHINF_METHODS = ("auto", "riccati", "sdp")


def _scaling(model: DiscreteModel) -> tuple[NDArray[np.float64], float]:
    mags = np.abs(model.p1)
    t = model.basis.per_state(1.0 / np.sqrt(mags / np.exp(np.mean(np.log(mags)))))
    return t, float(np.linalg.norm(model.C_z[0] * t))


def _solve(
    model: DiscreteModel, radius: float, gamma_fixed: float | None = None
) -> tuple[Status, float, NDArray[np.float64] | None, NDArray[np.float64] | None, float, str]:
    """(status, γ, L, P, margin, message): the infimum (γ free) or the centred design."""
    n = model.size
    t, c = _scaling(model)
    a = model.A_z
    cc = model.C_z * t / c
    f = model.F_out * t
    p = cp.Variable((n, n), symmetric=True)
    y = cp.Variable((n, 1))
    cons: list[Any] = []
    if gamma_fixed is None:
        g: Any = cp.Variable()
        eps: Any = 0.0
        objective: Any = cp.Minimize(g)
    else:
        g = gamma_fixed * c
        eps = cp.Variable()
        objective = cp.Maximize(eps)
        cons += [eps >= STRICTNESS, p << P_BOUND * np.eye(n)]
    top = (p @ a - y @ cc) / radius
    z1, zn = np.zeros((1, 1)), np.zeros((n, 1))
    lmi = cp.bmat([
        [p, top, y / radius, zn],
        [top.T, p, zn, f.T],
        [y.T / radius, zn.T, g * np.eye(1), z1],
        [zn.T, f, z1, g * np.eye(1)],
    ])  # fmt: skip
    cons += [(lmi + lmi.T) / 2 >> eps * np.eye(2 * n + 2), p >> eps * np.eye(n)]
    out = clarabel_solve(cp.Problem(objective, cons))
    if out.error is not None or not out.success or p.value is None or y.value is None:
        return out.status, math.inf, None, None, 0.0, f"solver status {out.raw} {out.error or ''}"
    pv = (p.value + p.value.T) / 2
    cond = float(np.linalg.cond(pv))
    gain = t[:, None] * np.linalg.solve(pv, y.value) / c
    p_full = c * pv / np.outer(t, t)
    p_full = (p_full + p_full.T) / 2
    gamma = (float(g.value) if gamma_fixed is None else float(g)) / c
    if cond > COND_LIMIT:
        return Status.ILL_CONDITIONED, gamma, gain, p_full, 0.0, f"cond(P) = {cond:.2e}"
    margin = 0.0 if gamma_fixed is None else float(eps.value)
    return Status.OPTIMAL, gamma, gain, p_full, margin, f"optimal, cond(P) = {cond:.2e}"


def discrete_infimum(model: DiscreteModel, radius: float = 1.0) -> float:
    """γ*(ρ): the infimum of the discrete shifted BRL bound at decay radius ρ (one SDP).

    Parameters
    ----------
    model : DiscreteModel
        The sampled model.
    radius : float
        ρ in (0, 1].

    Raises
    ------
    SynthesisError
        If the solver does not report an optimal point.
    """
    rho = _radius(radius)
    status, gamma, *_rest, msg = _solve(model, rho)
    if status is not Status.OPTIMAL:
        raise SynthesisError(f"discrete LMI infimum failed: {msg}. {status.advice}", status.value)
    return gamma


def _radius(radius: float) -> float:
    rho = positive("radius", radius)
    if rho > 1.0:
        raise RangeError(f"radius ρ = {rho:g} must be in (0, 1]: the observer must be stable.")
    return rho


def _infeasible(target: float, floor: float, why: str) -> InfeasibleBoundError:
    return InfeasibleBoundError(
        f"‖K_L‖∞ < {target:.6g} (unit circle) cannot be met: {why} No gain goes below the "
        f"interpolation bound max_k 1/|P̄1(e^(jω_kT_s))| = {floor:.6g}.",
        requested=target,
        floor=floor,
    )


def _riccati_route(
    model: DiscreteModel, goal: float | None, radius: float | None, bo: float, rate_tol: float,
    center: float, gain_bound: float | None,
) -> tuple[Any, float, float, float, int, list[str]]:  # fmt: skip
    """(certificate, claim γ, ρ, γ*, DAREs, notes) by :mod:`.riccati`, no SDP.

    With ``center`` c ≠ 0 the design is for the disk |z − c| < r (r = ``radius``) and the
    certificate is at the enclosing radius |c| + r (maximum modulus: the bound on the
    circle |z − c| = r holds on |z| = |c| + r and on the unit circle).
    """
    from afcsynth.discrete import riccati as ric

    floor = model.interpolation_bound
    dares = 0

    def design(level: float, rho: float) -> NDArray[np.float64] | None:
        nonlocal dares
        dares += 1
        gain = ric.riccati_gain(model, level, radius=rho, center=center)
        if gain is not None and gain_bound is not None and np.linalg.norm(gain) > gain_bound:
            return None
        return gain

    if radius is not None:
        rho = _radius(radius)
        gamma_inf = ric.riccati_infimum(model, radius=rho, center=center)
        dares += 30
        if goal is not None and not gamma_inf * (1.0 + bo) < goal:
            raise _infeasible(goal, floor, f"at ρ = {rho:g} the infimum is {gamma_inf:.6g}.")
        claim = goal if goal is not None else gamma_inf * (1.0 + bo)
        level = math.sqrt(gamma_inf * claim)
    else:
        assert goal is not None
        ok = goal / (1.0 + bo)
        if design(ok, 1.0) is None:
            why = "even at ρ = 1 no gain meets it" + ("" if gain_bound is None else
                                                       f" with ‖L‖ ≤ {gain_bound:g}")  # fmt: skip
            raise _infeasible(goal, floor, why + " (Riccati test).")
        lo, hi = 0.0, model.basis.fundamental * model.sample_time  # rates −ln ρ
        while hi < 20.0 and design(ok, math.exp(-hi)) is not None:
            lo, hi = hi, 2.0 * hi
        while hi - lo > rate_tol * hi:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if design(ok, math.exp(-mid)) is not None else (lo, mid)
        rho, claim, level = math.exp(-lo), goal, ok
        gamma_inf = ric.riccati_infimum(model, radius=rho, rtol=1e-4, upper=ok)
        dares += 12
    gain = ric.riccati_gain(model, level, radius=rho, center=center)
    if gain is None:
        raise SynthesisError(f"the discrete H∞ Riccati equation has no solution at γ = "
                             f"{level:.8g}, ρ = {rho:.8g}", Status.SOLVER_ERROR.value)  # fmt: skip
    if gain_bound is not None and not np.linalg.norm(gain) <= gain_bound:
        raise InfeasibleBoundError(
            f"‖L‖ = {np.linalg.norm(gain):.6g} exceeds gain_bound = {gain_bound:g} at the "
            "given radius (the Riccati route checks, it cannot enforce it there): give a "
            "larger radius, or beta without radius so the radius is chosen to meet it.",
            requested=gain_bound, floor=float(np.linalg.norm(gain)),
        )  # fmt: skip
    outer = min(1.0, abs(center) + rho)
    notes: list[str] = []
    for attempt in range(_MAX_RECOVERIES + 1):
        p_mat = ric.brl_matrix(model, gain, claim, outer)
        why = "no analysis Riccati solution"
        if p_mat is not None:
            cert = DiscreteCertificate.for_model(model, gain, P=p_mat, gamma=claim, radius=outer)
            report = verify_discrete_certificate(cert)
            if report.success:
                return cert, claim, rho, gamma_inf, dares, notes
            why = str(report.first_failure)
        if attempt == _MAX_RECOVERIES:
            break
        if goal is None:
            claim *= 1.0 + bo
            notes.append(f"bound backed off to {claim:.8g} ({why})")
        else:
            outer = min(1.0, outer**0.9)
            notes.append(f"certified radius raised to {outer:.8g} ({why})")
    raise SynthesisError(
        f"the discrete Riccati gain does not pass the certificate check after "
        f"{'; '.join(notes)}", Status.UNCERTIFIED.value,
    )  # fmt: skip


_UNSUPPORTED = {
    "damping": "the image of a damping sector under z = e^(sT_s) is a logarithmic spiral "
    "region, not convex and not an LMI region: give disk=(c, r) instead",
    "pole_radius": "|s| < R maps to |ln z| < RT_s, not a disk: give disk=(c, r) instead",
    "noise_gain": "the discrete noise-gain LMI is not implemented",
}


def _with_disk(model: DiscreteModel, cert: Any, center: float,
               r: float) -> tuple[Any, str | None]:  # fmt: skip
    """``cert`` with the disk claim (c, r, P_disk) if it passes the check, else why not."""
    import dataclasses

    from afcsynth.discrete.certificate import DiskClaim
    from afcsynth.discrete.riccati import disk_matrix

    p = disk_matrix(model, cert.L, center, r)
    if p is None:
        return cert, "no Lyapunov matrix for the disk (a pole is not inside)"
    out = dataclasses.replace(cert, disk=DiskClaim(center, r, p), sha256=None)
    report = verify_discrete_certificate(out.stored())  # the claim as the file stores it
    return (out, None) if report.success else (cert, str(report.first_failure))


def _disk(disk: Any, radius: float | None) -> tuple[float, float]:
    if radius is not None:
        raise RangeError("give radius or disk=(c, r), not both: the disk sets the pole region.")
    try:
        c, r = (float(v) for v in disk)
    except (TypeError, ValueError):
        raise RangeError(f"disk must be a pair (c, r) of real numbers, got {disk!r}.") from None
    if not (r > 0 and math.isfinite(c) and abs(c) + r <= 1.0):
        raise RangeError(f"disk |z − {c:g}| < {r:g} must lie in the unit disk (|c| + r ≤ 1, "
                         "r > 0).")  # fmt: skip
    return c, r


def dhinf(
    model: DiscreteModel,
    *,
    beta: float | None = None,
    radius: float | None = None,
    backoff: float = DEFAULT_BACKOFF,
    rate_tol: float = 1e-2,
    method: str = "auto",
    disk: tuple[float, float] | None = None,
    gain_bound: float | None = None,
    weight: Any = None,
    damping: float | None = None,
    pole_radius: float | None = None,
    noise_gain: float | None = None,
) -> DiscreteGainDesign:
    """Discrete H∞ design of L: ‖K_L‖∞ < 1/β on the unit circle with spectral radius < ρ.

    With ``beta`` and no ``radius`` the smallest ρ (fastest decay) meeting the bound is
    found by bisection on the rate −ln ρ; with ``radius`` alone the bound is the infimum
    γ*(ρ) backed off by ``backoff``.

    Parameters
    ----------
    model : DiscreteModel
        The sampled model.
    beta : float, optional
        Uncertainty bound ‖Δ‖∞ < β on the unit circle: asks for ‖K_L‖∞ < 1/β.
    radius : float, optional
        Decay radius ρ in (0, 1].
    backoff : float
        Relative gap between the design bound and the infimum.
    rate_tol : float
        Relative tolerance of the bisection on −ln ρ.
    method : {"auto", "riccati", "sdp"}
        ``"sdp"``: the BRL SDP (cvxpy + Clarabel); ``"riccati"``: the H∞ Riccati
        equations of :mod:`afcsynth.discrete.riccati` (no SDP; the certificate's P from
        the analysis DARE of the found gain); ``"auto"``: the SDP up to
        :data:`SDP_MAX_STATES` states, Riccati above (and whenever ``disk`` or
        ``gain_bound`` is given).
    disk : tuple of float, optional
        (c, r): every pole of A_z − LC_z in |z − c| < r (real c, |c| + r ≤ 1), in place of
        ``radius``; Riccati route only. The bound ‖K_L‖∞ < γ is designed on the circle
        |z − c| = r; the certificate proves it on the unit circle with spectral radius
        below |c| + r, and carries the disk with its own Lyapunov matrix P_disk
        (:class:`~afcsynth.discrete.certificate.DiskClaim`), so the poles in the disk are
        proved too (``diagnostics.extra["disk_margin"]`` = r − max|λ − c|).
    gain_bound : float, optional
        ‖L‖₂ ≤ this. With ``beta`` and no ``radius``/``disk`` it is enforced (the fastest
        radius whose Riccati gain meets it); with a radius it is checked and refused.
    weight : control.TransferFunction or control.StateSpace, optional
        W(z) with dt = T_s bounding |Δ(e^{jωT_s})|: the gain is designed for the product
        bound (β = ‖W‖∞ unless beta/radius/disk is given) and ‖W K_L‖∞ on the unit
        circle is then proved on the full cascade (:mod:`afcsynth.discrete.weighted`) and
        stored in the certificate (W, γ_W, P_W), which re-proves it;
        ``diagnostics.extra["weighted"]`` records it. A continuous W is refused.
    damping, pole_radius, noise_gain : float, optional
        The continuous constraints of :func:`afcsynth.hinf`: refused (not None) with the
        reason — a damping sector and |s| < R have no convex (LMI-region) image in the
        z-plane; the discrete noise-gain LMI is not implemented.

    Returns
    -------
    DiscreteGainDesign
        With a :class:`DiscreteCertificate`; ``certified`` says whether it passed.

    Raises
    ------
    InfeasibleBoundError
        If 1/β is not reachable (names the interpolation bound).
    SynthesisError
        If the solver fails or the certificate cannot be made to pass.
    """
    if weight is not None:
        from afcsynth.discrete.weighted import attach_weighted, discrete_weight
        from afcsynth.norms_discrete import hinf_norm_discrete

        w_inf = hinf_norm_discrete(discrete_weight(weight, model.sample_time))[0]
        if beta is None and radius is None and disk is None:
            beta = w_inf
        design = dhinf(model, beta=beta, radius=radius, backoff=backoff, rate_tol=rate_tol,
                       method=method, disk=disk, gain_bound=gain_bound)  # fmt: skip
        return attach_weighted(design, weight, backoff=backoff)
    if beta is None and radius is None and disk is None:
        raise RangeError("dhinf needs beta and/or radius (or disk).")
    if method not in DHINF_METHODS:
        raise RangeError(f"method must be one of {DHINF_METHODS}, got {method!r}.")
    given = {"damping": damping, "pole_radius": pole_radius, "noise_gain": noise_gain}
    for key, value in given.items():
        if value is not None:
            raise UnsupportedSystemError(f"dhinf: {key} has no discrete version: "
                                         f"{_UNSUPPORTED[key]}.")  # fmt: skip
    center = 0.0
    if disk is not None:
        center, radius = _disk(disk, radius)
    bound = None if gain_bound is None else positive("gain_bound", gain_bound)
    constrained = disk is not None or bound is not None
    if constrained and method == "sdp":
        raise RangeError("disk and gain_bound are implemented on the Riccati route only: "
                         "use method='riccati' or 'auto'.")  # fmt: skip
    bo = positive("backoff", backoff)
    floor = model.interpolation_bound
    target = None if beta is None else 1.0 / positive("beta", beta)
    if target is not None and target <= floor:
        raise _infeasible(target, floor, "1/β is at or below the interpolation bound.")
    started, solves = time.perf_counter(), 0
    if method == "riccati" or constrained or (method == "auto" and model.size > SDP_MAX_STATES):
        goal0 = None if target is None else target / (1.0 + bo)
        cert, claim, rho, gamma_inf, dares, ric_notes = _riccati_route(
            model, goal0, radius, bo, rate_tol, center, bound
        )
        if disk is not None:  # the disk itself, proved: P_disk in the certificate
            cert, why = _with_disk(model, cert, center, rho)
            ric_notes = ric_notes + ([] if why is None else [f"disk NOT certified: {why}"])
        poles = np.linalg.eigvals(model.A_z - cert.L @ model.C_z)
        diag = Diagnostics(
            status=Status.OPTIMAL,
            solver="discrete H-infinity Riccati equations (scipy solve_discrete_are)",
            solve_time=time.perf_counter() - started,
            strictness=0.0,
            message=(
                f"discrete H-infinity Riccati: infimum gamma* = {gamma_inf:.8g}, design "
                f"bound {claim:.8g}, radius {rho:.8g}, ~{dares} DARE(s)"
                + "".join(f"; {n}" for n in ric_notes)
            ),
            extra={"gamma_inf": gamma_inf, "gamma": claim, "radius": rho, "dares": dares,
                   "interpolation_bound": floor, "recoveries": ric_notes, "route": "riccati",
                   "disk": None if disk is None else [center, rho],
                   "disk_margin": rho - float(np.max(np.abs(poles - center))),
                   "gain_norm": float(np.linalg.norm(cert.L)), "gain_bound": bound},
        )  # fmt: skip
        params = {"beta": beta, "radius": None if disk is not None else radius,
                  "backoff": bo, "method": "riccati", "disk": None if disk is None
                  else [center, rho], "gain_bound": bound}  # fmt: skip
        return DiscreteGainDesign(model, cert.L, "hinf", params, diag, cert)

    def run(rho: float, gamma_fixed: float | None = None) -> tuple[Any, ...]:
        nonlocal solves
        solves += 1
        return _solve(model, rho, gamma_fixed)

    goal = None if target is None else target / (1.0 + bo)
    if radius is not None:
        rho = _radius(radius)
        inf = run(rho)
        if inf[0] is not Status.OPTIMAL:
            raise SynthesisError(f"discrete LMI failed: {inf[-1]}", inf[0].value)
        if goal is not None and inf[1] * (1.0 + bo) >= goal:
            raise _infeasible(target or goal, floor, f"at ρ = {rho:g} the infimum is {inf[1]:.6g}.")
    else:
        assert goal is not None
        ok = goal / (1.0 + bo)
        inf = run(1.0)
        if inf[0] is not Status.OPTIMAL or inf[1] >= ok:
            raise _infeasible(goal, floor, f"even at ρ = 1 the LMI infimum is {inf[1]:.6g}.")
        lo, hi = 0.0, model.basis.fundamental * model.sample_time  # rates −ln ρ
        while True:
            trial = run(math.exp(-hi))
            if trial[0] is Status.OPTIMAL and trial[1] < ok and hi < 20.0:
                lo, inf, hi = hi, trial, 2.0 * hi
            else:
                break
        while hi - lo > rate_tol * hi:
            mid = 0.5 * (lo + hi)
            trial = run(math.exp(-mid))
            if trial[0] is Status.OPTIMAL and trial[1] < ok:
                lo, inf = mid, trial
            else:
                hi = mid
        rho = math.exp(-lo)
    gamma_inf = float(inf[1])
    design_gamma = goal if goal is not None else gamma_inf * (1.0 + bo)
    notes: list[str] = []
    for attempt in range(_MAX_RECOVERIES + 1):
        status, _, gain, p_mat, margin, msg = run(rho, design_gamma)
        if status is not Status.OPTIMAL or gain is None or p_mat is None:
            raise SynthesisError(
                f"discrete LMI design failed: {msg}. {status.advice}", status.value
            )
        cert = DiscreteCertificate.for_model(model, gain, P=p_mat, gamma=design_gamma, radius=rho)
        report = verify_discrete_certificate(cert)
        if report.success:
            break
        if attempt == _MAX_RECOVERIES:
            raise SynthesisError(
                f"the discrete LMI solution does not pass the certificate check "
                f"({report.first_failure}) after {'; '.join(notes)}",
                Status.UNCERTIFIED.value,
            )
        if goal is None:
            design_gamma *= 1.0 + bo
            notes.append(f"bound backed off to {design_gamma:.8g} ({report.first_failure})")
        else:
            rho = min(1.0, rho**0.9)
            notes.append(f"radius raised to {rho:.8g} ({report.first_failure})")
    diag = Diagnostics(
        status=Status.OPTIMAL,
        solver="CLARABEL via cvxpy",
        solve_time=time.perf_counter() - started,
        strictness=margin,
        message=(
            f"discrete shifted BRL: infimum gamma* = {gamma_inf:.8g}, design bound "
            f"{design_gamma:.8g}, radius {rho:.8g}, {solves} solve(s)"
            + "".join(f"; {n}" for n in notes)
        ),
        extra={"gamma_inf": gamma_inf, "gamma": design_gamma, "radius": rho, "solves": solves,
               "interpolation_bound": floor, "recoveries": notes, "route": "sdp"},
    )  # fmt: skip
    params = {"beta": beta, "radius": radius, "backoff": bo}
    return DiscreteGainDesign(model, cert.L, "hinf", params, diag, cert)

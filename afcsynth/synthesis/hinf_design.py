"""hinf(): LMI/H∞ synthesis of L_d (the SDP of :mod:`.lmi`) with its sound fallback chain.

When the SDP fails (any solver status but ``optimal``, or a P too ill-conditioned to
trust L_d = P⁻¹Y), the design is recovered without it: by the closed form of the
shifted LMI (:func:`afcsynth.synthesis.hinf_fast`), re-verified in the asked
formulation, or — with a weight — by the product bound ‖W‖∞‖K_L‖∞ of that closed form
(:mod:`afcsynth.synthesis.cascade`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import positive
from afcsynth.certificate import Certificate, verify_certificate
from afcsynth.errors import InfeasibleBoundError, RangeError, SynthesisError
from afcsynth.plant import weight_matrices
from afcsynth.reparam import DisturbanceModel
from afcsynth.synthesis import regions as rg
from afcsynth.synthesis import weighted as wtd
from afcsynth.synthesis._common import DEFAULT_BACKOFF, STRICTNESS
from afcsynth.synthesis.cascade import cascade_certificate
from afcsynth.synthesis.fast import hinf_fast
from afcsynth.synthesis.lmi import Formulation, hinf_sdp
from afcsynth.synthesis.regions import DesignConstraints, make_constraints
from afcsynth.synthesis.result import Diagnostics, GainDesign, Status
from afcsynth.synthesis.weighted_cert import certify_cascade

__all__ = ["MAX_SDP_STATES", "SdpCost", "hinf", "sdp_cost", "weighted_floor"]


def hinf(
    model: DisturbanceModel,
    *,
    beta: float | None = None,
    decay: float | None = None,
    weight: Any = None,
    formulation: Formulation = "shifted",
    backoff: float = DEFAULT_BACKOFF,
    decay_tol: float = 1e-4,
    pole_radius: float | None = None,
    damping: float | None = None,
    noise_gain: float | None = None,
    gain_bound: float | None = None,
) -> GainDesign:
    """LMI synthesis of L_d (bounded real lemma with Y = P L_d), cvxpy + Clarabel.

    Every design is made in two stages: the infimum γ* of the bound is found first (a
    minimum-γ LMI), then (P, Y) is re-solved at the design bound γ_b = γ*(1 + backoff),
    maximising the strictness margin. The infimum is in general approached only as
    ‖L_d‖ → ∞, so the back-off is what keeps the gain finite; γ* is reported in
    ``diagnostics.extra["gamma_inf"]``.

    Modes
    -----
    ``hinf(model, decay=α)``
        Minimise ‖K_L‖∞ subject to the decay rate α (default α = 0).
    ``hinf(model, beta=β)``
        Maximise the decay rate subject to ‖K_L‖∞ < 1/β: bisection on α for the largest
        decay with γ*(α)(1 + backoff) ≤ γ_b = (1/β)/(1 + backoff).
    ``hinf(model, beta=β, decay=α)``
        The design at decay α with bound γ_b = (1/β)/(1 + backoff), refused unless the
        LMI infimum is below it.
    ``hinf(model, weight=W, decay=α)``
        Minimise ‖W K_L‖∞ itself subject to the decay α (:mod:`.weighted`: from the
        closed-form design, a descent on the full weight–observer cascade, certified with
        a full Lyapunov matrix); robust to |Δ(jω)| ≤ |W(jω)| only if the certified bound
        is below 1, which the message says. Not together with ``beta``.

    Constraints (keyword options, :mod:`afcsynth.synthesis.regions`): ``pole_radius``,
    ``damping``, ``noise_gain`` and ``gain_bound`` are imposed as LMIs on the common P
    (conservative: the bound can only rise), re-checked on the gain, and recorded in
    ``diagnostics.extra["constraint_values"]``. With a weight, they are imposed in every
    gain step of the descent through their own Lyapunov matrices, from a start that meets
    them, and claimed in the certificate (re-checked by the verifier).
    Before solving, :func:`sdp_cost` refuses models above :data:`MAX_SDP_STATES`.

    Parameters
    ----------
    model : DisturbanceModel
        The re-parameterised model (:func:`afcsynth.reparameterize`).
    beta : float, optional
        Uncertainty bound β: ask for ‖K_L‖∞ < 1/β (Corollary 4.1).
    decay : float, optional
        Decay rate α: every observer pole has Re < −α.
    weight : transfer-function-like, optional
        A stable weight W: ask for ‖W K_L‖∞ < 1 (not together with ``beta``).
    formulation : {"shifted", "unshifted"}
        See the module docstring; ignored with a weight (always BRL + decay LMI).
    backoff : float
        Relative gap between the design bound and the infimum (default 1e-2).
    decay_tol : float
        Relative tolerance of the decay bisection.
    pole_radius : float, optional
        r (rad/s): every observer pole |λ| < r (for a sampled loop, keep r below the
        sample rate).
    damping : float, optional
        ζ ∈ (0, 1): every observer pole has damping ratio above ζ.
    noise_gain : float, optional
        η > 1: ‖P̄1 K_L‖∞ < η.
    gain_bound : float, optional
        κ: ‖L_d‖₂ < κ.

    Returns
    -------
    GainDesign
        With a certificate of the chosen formulation when the solver status is optimal.

    Raises
    ------
    InfeasibleBoundError
        If 1/β is at or below the interpolation bound (before any solve), or no decay
        rate meets the bound.
    SynthesisError
        If the solver fails or returns an inaccurate or ill-conditioned point; ``status``
        says which (``optimal_inaccurate``, ``solver_error``, ``ill_conditioned``, …).
        A failed SDP (any solver status but ``optimal``, or an optimal P too ill-conditioned
        to trust L = P⁻¹Y) is first recovered soundly:
        without a weight by the closed form of the shifted LMI
        (:func:`afcsynth.synthesis.hinf_fast`, decay > 0 or a bound needed), re-verified
        in the asked formulation; with a weight by the product bound ‖W‖∞‖K_L‖∞ of that
        closed form (:mod:`afcsynth.synthesis.cascade`). The diagnostics then say so.
    """
    limits = make_constraints(
        model, decay, pole_radius=pole_radius, damping=damping, noise_gain=noise_gain,
        gain_bound=gain_bound,
    )  # fmt: skip
    sdp_cost(model, weight=None if weight is None else weight_matrices(weight), refuse=True)
    if weight is not None:
        if beta is not None:
            raise RangeError(
                "give either beta or weight to hinf(), not both "
                "(a weight W sets the bound ‖W K_L‖∞ < 1)."
            )
        w = weight_matrices(weight)
        try:
            return _hinf_weighted(model, w, decay, positive("backoff", backoff), limits=limits)
        except SynthesisError as exc:
            if exc.status not in _RECOVERABLE or limits is not None:
                raise
            return _weighted_fallback(model, decay, w, backoff, exc)
    try:
        return hinf_sdp(
            model, beta=beta, decay=decay, weight=weight, formulation=formulation,
            backoff=backoff, decay_tol=decay_tol, limits=limits,
        )  # fmt: skip
    except SynthesisError as exc:
        if exc.status not in _RECOVERABLE or limits is not None:
            raise
        if weight is not None:
            return _weighted_fallback(model, decay, weight_matrices(weight), backoff, exc)
        if beta is None and not decay:
            raise
        failure = exc
    return _closed_form_fallback(model, beta, decay, formulation, backoff, failure)


def _weighted_fallback(
    model: DisturbanceModel,
    decay: float | None,
    w: tuple[NDArray[np.float64], ...],
    backoff: float,
    failure: SynthesisError,
) -> GainDesign:
    """Recover a failed weighted SDP by the product bound ‖W‖∞‖K_L‖∞ (synthesis.cascade).

    K_L is the closed-form shifted design at the asked decay (or at 10⁻³ω_1 for α = 0,
    which proves plain stability); its certificate and a small SDP on W alone give a
    block-diagonal weighted certificate, re-verified independently.
    """
    alpha = positive("decay", decay or 0.0, allow_zero=True)
    try:
        fast = hinf_fast(model, decay=alpha or 1e-3 * model.basis.fundamental, backoff=backoff)
        cert, bound = cascade_certificate(model, fast, (w[0], w[1], w[2], w[3]), alpha, backoff)
    except SynthesisError as exc:
        raise SynthesisError(
            f"{failure} The product-bound fallback failed as well: {exc}", failure.status
        ) from exc
    d = fast.diagnostics
    diag = Diagnostics(
        status=d.status,
        solver=f"closed form + product bound (Clarabel failed: {failure.status})",
        solve_time=d.solve_time,
        strictness=d.strictness,
        message=(
            f"the weighted design failed ({failure.status}); certified only the product "
            f"bound ‖W‖∞‖K_L‖∞ = {bound:.8g} of the closed-form shifted design, "
            + (
                "below 1: robust to |Δ(jω)| ≤ |W(jω)|"
                if bound < 1.0
                else "NOT below 1: no robustness to this W is claimed"
            )
            + "; "
            + d.message
        ),
        extra={**dict(d.extra), "gamma": bound, "sdp_failure": str(failure)},
    )
    params = {"beta": None, "decay": decay, "weight": [m.tolist() for m in w],
              "formulation": "weighted", "backoff": backoff,
              "fallback": "hinf_fast+cascade"}  # fmt: skip
    return GainDesign(model, fast.L, "hinf", params, diag, cert)


MAX_SDP_STATES = 81
"""Largest LMI (harmonic plus weight states) :func:`hinf` solves: N = 40 harmonics. The
dense SDP has ~n²/2 variables and an (n+2)×(n+2) LMI; Clarabel's cost grows like the
cube of the variable count, so N = 40 already takes minutes where :func:`hinf_fast`
takes milliseconds (docs/performance.md)."""


@dataclass(frozen=True)
class SdpCost:
    """The size of :func:`hinf`'s SDP, estimated before solving.

    Attributes
    ----------
    states : int
        n (+ the weight's states).
    lmi_size : int
        Rows of the bounded-real LMI (states + 2).
    variables : int
        Scalar unknowns of P and Y, ≈ n²/2.
    """

    states: int
    lmi_size: int
    variables: int


def sdp_cost(model: DisturbanceModel, *, weight: Any = None, refuse: bool = False) -> SdpCost:
    """Estimate the cost of :func:`hinf`'s SDP; with ``refuse``, refuse it above the limit.

    Parameters
    ----------
    model : DisturbanceModel
        The re-parameterised model.
    weight : tuple of ndarray, optional
        (A_w, B_w, C_w, D_w) of the weight.
    refuse : bool
        Raise :class:`~afcsynth.errors.RangeError` when the states exceed
        :data:`MAX_SDP_STATES`.
    """
    n = model.size + (0 if weight is None else int(np.shape(weight[0])[0]))
    cost = SdpCost(n, n + 2, n * (n + 1) // 2 + model.size + 1)
    if refuse and n > MAX_SDP_STATES:
        raise RangeError(
            f"hinf's SDP for {n} states (~{cost.variables} variables, a {cost.lmi_size}-row "
            f"LMI) is above the limit of {MAX_SDP_STATES} states; use hinf_fast (closed "
            "form, milliseconds) for this many harmonics."
        )
    return cost


_RECOVERABLE = {
    Status.SOLVER_ERROR.value,
    Status.OPTIMAL_INACCURATE.value,
    Status.INFEASIBLE.value,  # the LMIs here are always feasible for γ large enough
    Status.INFEASIBLE_INACCURATE.value,
    Status.USER_LIMIT.value,
    Status.ILL_CONDITIONED.value,  # cond(P) too large to trust L = P⁻¹Y
}
"""Solver outcomes after which :func:`hinf` tries the closed form of the shifted LMI."""


def _closed_form_fallback(
    model: DisturbanceModel,
    beta: float | None,
    decay: float | None,
    formulation: Formulation,
    backoff: float,
    failure: SynthesisError,
) -> GainDesign:
    """Recover a failed SDP with :func:`~afcsynth.synthesis.hinf_fast` (shifted LMI).

    Sound for both formulations: the shifted LMI implies the unshifted BRL (it differs by
    −2αP ≺ 0) and the decay LMI (its leading block), so a shifted (P, L_d) also certifies
    the unshifted claim — with the shifted formulation's smaller decay. The certificate
    is re-checked in the asked formulation; if that fails, the SDP failure is raised.
    """
    try:
        fast = hinf_fast(model, decay=decay or None, beta=beta, backoff=backoff)
    except InfeasibleBoundError:
        if formulation == "shifted":
            raise  # same LMI: the closed form's verdict is exact
        raise failure from None
    except SynthesisError as exc:
        raise SynthesisError(
            f"{failure} The closed form of the shifted LMI failed as well: {exc}", failure.status
        ) from exc
    cert = fast.certificate
    assert cert is not None
    if formulation == "unshifted":
        cert = Certificate.for_model(
            model, fast.L, gamma=cert.gamma, alpha=cert.alpha, formulation="unshifted",
            P=cert.P, method="hinf",
        )  # fmt: skip
        report = verify_certificate(cert)
        if not report.success:
            raise SynthesisError(
                f"{failure} The closed-form shifted design does not verify as an unshifted "
                f"certificate ({report.first_failure}).",
                failure.status,
            )
    d = fast.diagnostics
    conservative = (
        "; the decay is the shifted LMI's (at most the unshifted optimum)"
        if formulation == "unshifted"
        else ""
    )
    diag = Diagnostics(
        status=d.status,
        solver=f"closed form (Clarabel failed: {failure.status})",
        solve_time=d.solve_time,
        strictness=d.strictness,
        message=f"the SDP failed ({failure.status}); the shifted LMI solved in closed form"
        + conservative + ": " + d.message,
        extra={**dict(d.extra), "sdp_failure": str(failure)},
    )  # fmt: skip
    params = {"beta": beta, "decay": decay, "weight": None, "formulation": formulation,
              "backoff": backoff, "fallback": "hinf_fast"}  # fmt: skip
    return GainDesign(model, fast.L, "hinf", params, diag, cert)


def _weighted_start(
    model: DisturbanceModel,
    weight: tuple[NDArray[np.float64], ...],
    alpha: float,
    backoff: float,
    limits: DesignConstraints | None,
) -> tuple[NDArray[np.float64], str]:
    """The descent's start L_d: it must meet the constraints (or the design is refused)."""
    alpha_start = alpha or 1e-3 * model.basis.fundamental
    try:
        gain = hinf_fast(model, decay=alpha_start, backoff=backoff).L
        origin = "closed-form shifted design"
    except SynthesisError:
        gain = hinf_sdp(model, weight=weight, decay=alpha or None, backoff=backoff).L
        origin = "block-diagonal weighted SDP"
    if limits is None or not rg.check_constraints(model, gain, limits)[1]:
        return gain, origin
    why = "; ".join(rg.check_constraints(model, gain, limits)[1])
    try:
        design = hinf_sdp(model, decay=alpha_start, backoff=backoff, limits=limits)
    except SynthesisError as exc:
        raise SynthesisError(
            f"hinf(weight=W) with {limits.to_dict()}: no start meets the constraints (the "
            f"closed-form design fails them: {why}; the unweighted constrained design "
            f"failed: {exc}). Relax a constraint or the decay.",
            exc.status,
        ) from exc
    return design.L, "unweighted constrained LMI design"


def _hinf_weighted(
    model: DisturbanceModel,
    weight: tuple[NDArray[np.float64], ...],
    decay: float | None,
    backoff: float,
    *,
    max_steps: int = 12,
    limits: DesignConstraints | None = None,
) -> GainDesign:
    """hinf(model, weight=W, decay=α): start, descend on ‖W K_L‖∞, certify (full P).

    The start is the closed-form shifted design (:func:`~afcsynth.synthesis.hinf_fast`,
    at α or, for α = 0, at 10⁻³ω_1), which minimises ‖K_L‖∞ at that decay; if it fails,
    the block-diagonal weighted SDP (:func:`~afcsynth.synthesis.lmi.hinf_sdp`); with
    constraints it fails, the unweighted constrained LMI design. The descent runs on the
    canonical scaled data (:mod:`.weighted`: the same numbers in every time unit), the
    certificate (:mod:`.weighted_cert`) on the exact data. The certified bound is
    ‖W K_L‖∞(1 + backoff) of the best gain.

    Parameters
    ----------
    model : DisturbanceModel
        The re-parameterised model.
    weight : tuple of ndarray
        (A_w, B_w, C_w, D_w) of a stable, minimum-phase weight.
    decay : float or None
        The decay rate α (None: 0, stability only).
    backoff : float
        Relative gap between the certified bound and ‖W K_L‖∞ of the gain.
    max_steps : int
        Most descent rounds.
    limits : DesignConstraints, optional
        Pole regions, noise gain, gain bound (:mod:`.regions`).
    """
    started = time.perf_counter()
    alpha = 0.0 if decay is None else float(decay)
    cd = wtd.cascade_data(model, weight, canonical_data=True)
    start, origin = _weighted_start(model, weight, alpha, backoff, limits)
    floor = weighted_floor(model, weight)

    def feasible(scaled: NDArray[np.float64]) -> bool:
        return limits is None or not rg.check_constraints(model, cd.from_scaled(scaled), limits)[1]

    alpha_s = float(wtd.canonical(alpha / cd.omega))
    gain, history = wtd.descend(
        cd, wtd.canonical_start(cd, cd.to_scaled(start), alpha_s, feasible), alpha_s,
        max_steps=max_steps, floor=float(wtd.canonical(floor)),
        extras=wtd.descent_extras(model, cd, limits), feasible=feasible,
    )  # fmt: skip
    # ‖W K_L‖∞ of the final gain on the exact (unrounded) data: the canonical data differ
    # by ~1e−8 relative; this is the same number in every unit to ~1e−12
    value = wtd.weighted_norm(wtd.cascade_data(model, weight), gain)
    bound = value * (1.0 + backoff)
    cert = certify_cascade(model, cd, gain, weight, alpha, bound, constraints=limits)
    if cert is None:
        raise SynthesisError(
            f"the weighted design ‖W K_L‖∞ = {value:.6g} could not be certified "
            "(full-P analysis LMI and Riccati). " + Status.UNCERTIFIED.advice,
            Status.UNCERTIFIED.value,
        )
    verdict = (
        f"robust to |Δ(jω)| ≤ |W(jω)| (certified ‖W K_L‖∞ < {bound:.8g} < 1)"
        if bound < 1.0
        else f"NOT robust to this W: the certified ‖W K_L‖∞ < {bound:.8g} is not below 1"
    )
    extra: dict[str, Any] = {
        "gamma": bound,
        "gamma_inf": value,
        "decay": alpha,
        "history": list(history),
        "weighted_floor": floor,
        "start": origin,
        "interpolation_bound": model.interpolation_bound,
    }
    if limits is not None:
        extra["constraints"] = limits.to_dict()
        extra["constraint_values"] = rg.check_constraints(model, cert.L, limits)[0]
    diag = Diagnostics(
        status=Status.OPTIMAL,
        solver="CLARABEL via cvxpy (weighted descent, full P)",
        solve_time=time.perf_counter() - started,
        iterations=len(history) - 1,
        strictness=STRICTNESS,
        message=(
            f"weighted descent from the {origin}: ‖W K_L‖∞ {history[0]:.8g} → "
            f"{value:.8g} in {len(history) - 1} round(s) (interpolation floor "
            f"max_k |W(jω_k)|/|P̄1(jω_k)| = {floor:.8g}); {verdict}"
        ),
        extra=extra,
    )
    params = {"beta": None, "decay": decay, "weight": [m.tolist() for m in weight],
              "formulation": "weighted", "backoff": backoff,
              **({} if limits is None else limits.to_dict())}  # fmt: skip
    return GainDesign(model, cert.L, "hinf", params, diag, cert)


def weighted_floor(model: DisturbanceModel, weight: tuple[NDArray[np.float64], ...]) -> float:
    """max_k |W(jω_k)|/|P̄1(jω_k)|: no gain has a smaller ‖W K_L‖∞ (K_L(jω_k)P̄1(jω_k) = 1).

    Parameters
    ----------
    model : DisturbanceModel
        The model.
    weight : tuple of ndarray
        (A_w, B_w, C_w, D_w).
    """
    from afcsynth.lti import frequency_response

    w = np.asarray(model.basis.frequencies, dtype=float)
    resp = np.asarray(frequency_response(weight, w)).reshape(-1)
    return float(np.max(np.abs(resp) / np.abs(model.p1)))

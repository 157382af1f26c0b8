"""Frequency weights for discrete designs: the proof of ‖W K_L‖∞ < γ on the unit circle.

W bounds |Δ(e^{jωT_s})| of the *sampled* plant, a statement on the unit circle, so W is a
discrete system with dt = T_s (a ``control`` TransferFunction or StateSpace). A continuous
W is refused rather than converted: ZOH would change |W| between the harmonics and Tustin
warps the frequency axis (|W_d(e^{jωT_s})| = |W(j(2/T_s)tan(ωT_s/2))|), so either would
silently change the bound; ``control.sample_system(W, T_s, "tustin")`` with the warping in
mind is the user's call.

The cascade of K_L and W has states (x_d, x_w) and is the unweighted structure with
augmented data (Zhou, Doyle & Glover, *Robust and Optimal Control*, §4.7 for the series
connection)::

    A₀ = [[A_z, 0], [B_wF, A_w]],  C₀ = [C_z, 0],  L₀ = [L; 0],  F₀ = [D_wF, C_w],
    A_cl = A₀ − L₀C₀,   W K_L(z) = F₀(zI − A_cl)⁻¹L₀   (|F vs F_out| as in model.py).

So the full-P discrete BRL of the cascade is the LMI of :mod:`afcsynth.discrete.hinf` for
(A₀, C₀, L₀, F₀) at ρ = 1, and it is proved with the same rounding-aware Cholesky and the
same enclosure of C_z (:mod:`afcsynth.discrete.certificate`); P is the analysis DARE of
:func:`afcsynth.discrete.riccati.brl_matrix` on the cascade (inner-radius margin). This is
a proof for a *given* gain; the gain itself comes from the unweighted design (``dhinf``
with the product bound ‖W‖∞‖K_L‖∞ < 1 as the target, reported as such), not from a
weighted optimisation (the continuous descent of :mod:`afcsynth.synthesis.weighted` is not
carried over).

:func:`attach_weighted` (what ``dhinf(weight=W)`` does) stores W, γ_W and P_W in the
design's certificate (:class:`~afcsynth.discrete.certificate.WeightedClaim`): the proof is
run by :func:`afcsynth.discrete.proofs.check_weighted`, the function the certificate check
itself uses, so ``afcsynth certify`` re-proves exactly this from the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth.discrete.model import DiscreteModel
from afcsynth.errors import RangeError, UnsupportedSystemError

__all__ = ["WeightedDiscreteProof", "attach_weighted", "discrete_weight", "prove_weighted"]


def discrete_weight(weight: Any, sample_time: float) -> tuple[NDArray[np.float64], ...]:
    """(A_w, B_w, C_w, D_w) of a stable SISO discrete weight with dt = T_s.

    Parameters
    ----------
    weight : control.TransferFunction or control.StateSpace
        W(z), sampled at ``sample_time``.
    sample_time : float
        T_s of the design.

    Raises
    ------
    UnsupportedSystemError
        A continuous, non-SISO or unstable weight, or another sample time.
    """
    import control

    if not isinstance(weight, (control.TransferFunction, control.StateSpace)):
        raise UnsupportedSystemError(
            f"weight must be a control TransferFunction or StateSpace, got {type(weight).__name__}."
        )
    dt = weight.dt
    if dt is None or dt == 0 or dt is True:
        raise UnsupportedSystemError(
            "the weight is continuous-time: a discrete design needs W(z) with dt = T_s (it "
            "bounds |Δ(e^(jωT_s))|); sample it yourself, e.g. control.sample_system(W, T_s, "
            "'tustin'), minding the frequency warping."
        )
    if not math.isclose(float(dt), sample_time, rel_tol=1e-12):
        raise UnsupportedSystemError(
            f"the weight's dt = {float(dt):g} s is not the design's T_s = {sample_time:g} s."
        )
    ss = control.ss(weight)
    if ss.ninputs != 1 or ss.noutputs != 1:
        raise UnsupportedSystemError("the weight must be SISO.")
    a, b, c, d = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (ss.A, ss.B, ss.C, ss.D))
    if a.size and not np.max(np.abs(np.linalg.eigvals(a))) < 1.0:
        raise UnsupportedSystemError("the weight must be stable (every pole inside |z| = 1).")
    return a.reshape(ss.nstates, ss.nstates), b.reshape(-1, 1), c.reshape(1, -1), d.reshape(1, 1)


def _cascade(
    model: DiscreteModel, w: tuple[NDArray[np.float64], ...]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(A₀, F₀) of the module docstring."""
    aw, bw, cw, dw = w
    n, m = model.size, aw.shape[0]
    f = model.F_out
    a0 = np.zeros((n + m, n + m))
    a0[:n, :n], a0[n:, :n], a0[n:, n:] = model.A_z, bw @ f, aw
    return a0, np.hstack([dw @ f, cw])


@dataclass(frozen=True)
class WeightedDiscreteProof:
    """The outcome of :func:`prove_weighted`.

    Attributes
    ----------
    success : bool
        P ≻ 0 and the cascade BRL ≻ 0 were proved at ``level`` (rigorous, C_z enclosed).
    level : float
        The γ proved: ‖W K_L‖∞ < level on the unit circle.
    weighted_norm : float
        ‖W K_L‖∞ in floating point (:func:`afcsynth.norms_discrete.hinf_norm_discrete`).
    product_bound : float
        ‖W‖∞‖K_L‖∞, the cruder bound, for comparison.
    robust : bool
        ``success`` and level ≤ 1: the loop is robustly stable for |Δ| < |W| (small gain).
    reason : str or None
        Why not, if not ``success``.
    margins : dict
        λ_min and rounding of the two proofs.
    claim : WeightedClaim or None
        What the certificate stores (W, γ_W = ``level``, P_W) when ``success``.
    """

    success: bool
    level: float
    weighted_norm: float
    product_bound: float
    robust: bool
    reason: str | None
    margins: dict[str, float]
    claim: Any = None

    def summary(self) -> str:
        """One line naming the bounded quantity, discrete time, and the check."""
        if not self.success:
            return f"||W K_L||inf NOT certified: {self.reason}"
        return (
            f"certified (discrete time, unit circle): ||W K_L||inf < {self.level:.6g} "
            f"(floating point {self.weighted_norm:.6g}; product bound ||W||inf||K_L||inf = "
            f"{self.product_bound:.6g})" + ("; robust: < 1" if self.robust else "")
        )


def prove_weighted(
    model: DiscreteModel, L: Any, weight: Any, *, backoff: float = 1e-2
) -> WeightedDiscreteProof:
    """Prove ‖W K_L‖∞ < ‖W K_L‖∞(1 + backoff) on the unit circle for the gain ``L``.

    Parameters
    ----------
    model : DiscreteModel
        The sampled model (its stored continuous plant, T_s and τ rebuild C_z).
    L : array_like
        The predictor gain (n entries).
    weight : control.TransferFunction or control.StateSpace
        W(z) with dt = T_s (:func:`discrete_weight`).
    backoff : float
        Relative gap between the proved level and the floating-point norm, > 0.

    Returns
    -------
    WeightedDiscreteProof
    """
    from afcsynth.discrete.bounds import sampled_response_bound
    from afcsynth.discrete.certificate_data import WeightedClaim
    from afcsynth.discrete.proofs import check_weighted
    from afcsynth.discrete.riccati import _analysis_dare
    from afcsynth.discrete.sampling import harmonic_angles, rotation_matrix
    from afcsynth.norms_discrete import hinf_norm_discrete
    from afcsynth.reparam import harmonic_row

    if not (backoff > 0 and math.isfinite(backoff)):
        raise RangeError(f"backoff must be finite and > 0, got {backoff!r}.")
    w = discrete_weight(weight, model.sample_time)
    n = model.size
    gain = np.asarray(L, dtype=float).reshape(n, 1)
    a0, f0 = _cascade(model, w)
    size = a0.shape[0]
    l0 = np.vstack([gain, np.zeros((size - n, 1))])
    c0 = np.hstack([model.C_z, np.zeros((1, size - n))])
    a_cl = a0 - l0 @ c0
    zero = np.zeros((1, 1))
    k_norm = hinf_norm_discrete((model.A_z - gain @ model.C_z, gain, model.F_out, zero))[0]
    w_norm = hinf_norm_discrete(w)[0]
    norm = hinf_norm_discrete((a_cl, l0, f0, zero))[0]
    level = norm * (1.0 + backoff)

    def fail(why: str, margins: dict[str, float] | None = None) -> WeightedDiscreteProof:
        return WeightedDiscreteProof(False, math.inf, norm, k_norm * w_norm, False, why,
                                     margins or {})  # fmt: skip

    if not math.isfinite(norm):
        return fail("the cascade is not stable")
    # balance the harmonic and weight states (x = Tx′): the same scaling the design uses
    from afcsynth.discrete.hinf import _scaling

    t_h, _ = _scaling(model)
    t = np.concatenate([t_h, np.ones(size - n)])
    spectral = float(np.max(np.abs(np.linalg.eigvals(a_cl))))
    mid = 0.5 * (norm + level)
    p = None
    for k in range(1, 20):
        r = 1.0 - 0.5**k * (1.0 - spectral)
        ps = _analysis_dare(a_cl * t[None, :] / t[:, None] / r, l0 / t[:, None] / r,
                            f0 * t, level, mid)  # fmt: skip
        if ps is not None:
            p = ps / np.outer(t, t)
            break
    if p is None:
        return fail("no analysis Riccati solution for the cascade")
    claim = WeightedClaim.of(w, model.sample_time, level, p)
    # C_z rebuilt and enclosed from the stored continuous plant, and the cascade LMI proved,
    # by the very function the certificate check uses (afcsynth.discrete.proofs)
    pl, b = model.plant, model.basis
    p_hat, e = sampled_response_bound(pl.A, pl.B, pl.C, pl.D, model.sample_time, model.delay,
                                      harmonic_angles(b, model.sample_time))  # fmt: skip
    c_hat = np.asarray(harmonic_row(p_hat, b))
    margins: dict[str, float] = {"cd_error_bound": float(np.max(e)) if e.size else 0.0}
    a_z = np.asarray(rotation_matrix(b, model.sample_time))
    f = b.F_d if model.form == "predictor" else b.F_d @ a_z.T
    bad = check_weighted(claim, gain, a_z, f, c_hat, b.per_state(e).reshape(1, -1), margins)
    if bad:
        return fail("; ".join(why for _, why in bad), margins)
    return WeightedDiscreteProof(True, level, norm, k_norm * w_norm, level <= 1.0, None, margins,
                                 claim)  # fmt: skip


def attach_weighted(design: Any, weight: Any, *, backoff: float = 1e-2) -> Any:
    """``design`` with :func:`prove_weighted` of its gain stored in its certificate.

    The proof (W, γ_W, P_W: a :class:`~afcsynth.discrete.certificate.WeightedClaim`)
    goes into the design's :class:`~afcsynth.discrete.DiscreteCertificate`, so the file
    carries it and ``afcsynth certify`` re-proves it; ``diagnostics.extra["weighted"]``
    records the outcome, and ``certified`` there is True only when the certificate with
    the claim passes :func:`~afcsynth.discrete.verify_discrete_certificate`.

    Parameters
    ----------
    design : DiscreteGainDesign
        A discrete design.
    weight : control.TransferFunction or control.StateSpace
        W(z) with dt = T_s.
    backoff : float
        As :func:`prove_weighted`.
    """
    import dataclasses

    from afcsynth.discrete.certificate import verify_discrete_certificate

    proof = prove_weighted(design.model, design.L, weight, backoff=backoff)
    reason, cert = proof.reason, design.certificate
    if proof.success and cert is None:
        reason = "the design has no certificate to carry the weighted claim"
    elif proof.success:
        cert = dataclasses.replace(cert, weighted=proof.claim, sha256=None)
        report = verify_discrete_certificate(cert.stored(), gain=design.L)  # as the file has it
        if not report.success:
            reason, cert = f"the certificate check: {report.first_failure}", design.certificate
    stored = reason is None
    if stored:
        line = (
            f"certified (discrete time, unit circle, the sampled plant; stored in the "
            f"certificate and re-checked from it): {proof.summary().split(': ', 1)[1]}"
        )
    else:
        line = f"||W K_L||inf NOT certified: {reason}"
    extra = {**design.diagnostics.extra, "weighted": {
        "certified": stored, "level": proof.level if stored else math.inf,
        "weighted_norm": proof.weighted_norm, "product_bound": proof.product_bound,
        "robust": proof.robust and stored, "reason": reason, "summary": line}}  # fmt: skip
    diag = dataclasses.replace(design.diagnostics, extra=extra,
                               message=f"{design.diagnostics.message}; {line}")  # fmt: skip
    return dataclasses.replace(design, diagnostics=diag, certificate=cert)

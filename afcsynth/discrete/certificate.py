"""Discrete certificates: proof of ‖K_L‖∞ < γ on the unit circle and spectral radius < ρ.

A :class:`DiscreteCertificate` stores the continuous plant (A, B, C, D), the basis, the
sampling (T_s, τ, form), the predictor gain L, the Lyapunov matrix P, γ and ρ. The
verifier (:func:`verify_discrete_certificate`) trusts none of the synthesis:

1. P̄1(e^{jω_kT_s}) is rebuilt from the continuous plant, T_s and τ and *enclosed*
   (:mod:`afcsynth.discrete.bounds`: a rigorous matrix exponential and an a-posteriori
   resolvent bound), so C_z is known to ±e_k; A_z = Φ_d(T_s) is correctly rounded
   (mpmath), and so is F = F_dA_zᵀ of the current form.
2. P ≻ 0 and the discrete BRL matrix of :mod:`afcsynth.discrete.hinf` ≻ 0 are *proved*
   with the machinery of the continuous check (:func:`afcsynth._rigorous.prove_pd`:
   Cholesky with a rigorous shift, double then extended precision; P L by the
   compensated dot product :func:`afcsynth._rigorous.accurate_matvec`, and the
   closed-loop block formed as (PA_z − (PL)C_z)/ρ, never through A_z − LC_z), with an
   entrywise bound on every rounding and data error.
3. Cross-checks in floating point: the spectral radius of A_z − LC_z is below ρ, and
   ‖K_L‖∞ from :func:`afcsynth.norms_discrete.hinf_norm_discrete` is below γ.
3a. The optional claims (:mod:`afcsynth.discrete.certificate_data`), each proved the same
   way from the same enclosure of C_z (:mod:`afcsynth.discrete.proofs`): the weighted
   claim ‖W K_L‖∞ < γ_W (P_W ≻ 0 and the BRL of the K_L–W cascade at ρ = 1; W's dt
   must be T_s; cross-check: the cascade's norm below γ_W) and the disk claim (P_disk ≻ 0
   and the LMI-region condition of |z − c| < r; cross-check: every pole within r of c).
   A failing claim fails the certificate, with its reason.

4. The plant as the user described it (``source``: tf, zpk, modes, ss, loop — stored
   with the certificate, or given by ``certify --spec``): P̄1(z_k) is evaluated from those
   numbers by a second route (:mod:`afcsynth.discrete.source_response`: mpmath
   realisation and matrix exponential, two precisions), and the LMI of step 2 is proved
   again with the data error of C_z widened by |P̄1,user(z_k) − p̂_k| + the estimate of
   the mpmath error (and so are the weighted and disk LMIs). When it holds, the claim is
   about the user's plant; otherwise it is about the stored realisation only, and the
   report says by how much the two differ.

The ``controller`` block of a design file is arithmetic on the same data and is compared
with its recomputation, not proved.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from afcsynth._checks import as_matrix
from afcsynth._rigorous import PDProof, U
from afcsynth.certificate.report import CertificateReport, FailureCode, invalid, refused
from afcsynth.discrete.certificate_data import (
    DISCRETE_CERTIFICATE_KIND,
    DiscreteCertificate,
    DiskClaim,
    WeightedClaim,
    form_name,
)
from afcsynth.discrete.proofs import ARITHMETICS, brl_lmi, check_disk, check_weighted, prove
from afcsynth.errors import AfcsynthError, RangeError
from afcsynth.harmonics import HarmonicBasis
from afcsynth.lti.source import PlantSource
from afcsynth.reparam import harmonic_row

__all__ = [
    "DISCRETE_CERTIFICATE_KIND",
    "DiscreteCertificate",
    "DiscreteCertificateReport",
    "DiskClaim",
    "WeightedClaim",
    "verify_discrete_certificate",
]


@dataclass(frozen=True)
class DiscreteCertificateReport(CertificateReport):
    """A :class:`~afcsynth.certificate.CertificateReport` whose ``decay`` is the radius ρ
    and whose summary states the discrete claim (unit circle, T_s, τ, form).

    ``about_source`` is True when the claim is proved about the plant as the user described
    it, False when only about the stored realisation (``source_note`` says by how much the
    two differ), None when no description was available. ``weighted_bound`` is the γ_W
    proved (‖W K_L‖∞ < γ_W on the unit circle) and ``disk`` the (c, r) proved, when the
    certificate carries those claims and ``success``; otherwise None."""

    about_source: bool | None = None
    source_note: str = ""
    weighted_bound: float | None = None
    disk: tuple[float, float] | None = None

    @property
    def robust_to_weight(self) -> bool:
        """‖W K_L‖∞ < γ_W ≤ 1 was proved: robustly stable for every stable sampled Δ̄ with
        |Δ̄(e^{jωT_s})| ≤ |W(e^{jωT_s})| (small gain)."""
        return self.weighted_bound is not None and self.weighted_bound <= 1.0

    @property
    def proof(self) -> str:
        """A one-line description of how the claim was checked."""
        return self.method

    def summary(self) -> str:
        """One line: the discrete claim proved, or the first failure."""
        if not self.success:
            return f"INVALID: {self.first_failure}"
        if self.about_source is False:
            return (f"valid (discrete time) for the stored realisation only: {self.claim} "
                    f"({self.proof}); {self.source_note}")  # fmt: skip
        return f"valid (discrete time): {self.claim} ({self.proof})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready data, with ``about_source``, ``source_note``, ``weighted_bound``,
        ``robust_to_weight`` and ``disk``."""
        return {**super().to_dict(), "about_source": self.about_source,
                "source_note": self.source_note, "weighted_bound": self.weighted_bound,
                "robust_to_weight": self.robust_to_weight,
                "disk": None if self.disk is None else list(self.disk)}  # fmt: skip


_Ctx = dict[str, Any]


def _check(
    cert: DiscreteCertificate,
) -> tuple[list[tuple[FailureCode, str]], dict[str, float], _Ctx]:
    from afcsynth.discrete.bounds import sampled_response_bound
    from afcsynth.discrete.model import FORMS
    from afcsynth.discrete.sampling import check_nyquist, harmonic_angles, rotation_matrix
    from afcsynth.norms_discrete import hinf_norm_discrete

    fails: list[tuple[FailureCode, str]] = []
    if cert.form not in FORMS:
        raise RangeError(f"form {cert.form!r} is not one of {FORMS}")
    if not (cert.gamma > 0 and math.isfinite(cert.gamma)):
        raise RangeError(f"gamma must be finite and > 0, got {cert.gamma!r}")
    if not 0.0 < cert.radius <= 1.0:
        raise RangeError(f"radius must be in (0, 1], got {cert.radius!r}")
    basis = HarmonicBasis(cert.period, cert.harmonics, cert.dc)
    check_nyquist(basis, cert.sample_time)
    n = basis.size
    ll = as_matrix("L", cert.L, (n, 1))
    p = as_matrix("P", cert.P, (n, n))
    if not np.array_equal(p, p.T):
        return [(FailureCode.ASYMMETRIC, "P is not exactly symmetric")], {}, {}
    z = harmonic_angles(basis, cert.sample_time)
    p_hat, e = sampled_response_bound(
        cert.A, cert.B, cert.C, cert.D, cert.sample_time, cert.delay, z
    )
    margins: dict[str, float] = {"cd_error_bound": float(np.max(e)) if e.size else 0.0}
    if not np.all(np.isfinite(e)):
        return [(FailureCode.ILL_CONDITIONED, "P̄1(e^(jω_kT_s)) cannot be bounded rigorously "
                 "(zI − Φ is too ill-conditioned at a harmonic)")], margins, {}  # fmt: skip
    c_z = np.asarray(harmonic_row(p_hat, basis))
    e_c = basis.per_state(e).reshape(1, -1)
    a_z = np.asarray(rotation_matrix(basis, cert.sample_time))
    f = basis.F_d if cert.form == "predictor" else basis.F_d @ a_z.T
    ctx: _Ctx = {"basis": basis, "p": p, "L": ll, "A_z": a_z, "F": f, "p_hat": p_hat, "e": e}
    proofs: dict[str, PDProof] = {}
    for arith in ARITHMETICS:
        proofs["P"] = prove("P", p.astype(arith.dtype), np.zeros(p.shape), arith)
        mat, err = brl_lmi(p, ll, a_z, c_z, e_c, f, cert.gamma, cert.radius, arith)
        proofs["LMI"] = prove("LMI", mat, err, arith)
        if all(q.proven for q in proofs.values()):
            break
    for what, proof in proofs.items():
        margins[f"lambda_min_{what}"] = proof.lam_min
        margins[f"lambda_min_{what}_lower"] = proof.lower
        margins[f"rounding_{what}"] = proof.rounding
        if not proof.proven:
            code = FailureCode.INDEFINITE if proof.lam_min <= 0 else FailureCode.ROUNDING
            fails.append((code, f"{what} ≻ 0 is not proved (λ_min = {proof.lam_min:.3g}, "
                          f"rounding shift {proof.shift:.3g})"))  # fmt: skip
    a_l = a_z - ll @ c_z
    radius = float(np.max(np.abs(np.linalg.eigvals(a_l))))
    margins["spectral_radius"] = radius
    if not radius < cert.radius:
        why = f"spectral radius {radius:.8g} is not below ρ = {cert.radius:.8g}"
        fails.append((FailureCode.DECAY_NOT_MET, why))
    elif radius < 1.0:
        norm, peak = hinf_norm_discrete((a_l, ll, f, np.zeros((1, 1))), dt=cert.sample_time)
        margins["hinf_norm"], margins["hinf_peak_frequency"] = norm, peak
        if not norm < cert.gamma:
            fails.append((FailureCode.GAMMA_BELOW_NORM,
                          f"‖K_L‖∞ = {norm:.8g} is not below γ = {cert.gamma:.8g}"))  # fmt: skip
    return fails + _claims(cert, ctx, c_z, e_c, margins), margins, ctx


def _claims(cert: DiscreteCertificate, ctx: _Ctx, c_z: Any, e_c: Any,
            margins: dict[str, float]) -> list[tuple[FailureCode, str]]:  # fmt: skip
    """Step 3a of the module docstring: the weighted and disk claims, if stored."""
    fails: list[tuple[FailureCode, str]] = []
    w = cert.weighted
    if w is not None:
        if w.dt != cert.sample_time:
            raise RangeError(f"the weight's dt = {w.dt!r} s is not the certificate's T_s = "
                             f"{cert.sample_time!r} s")  # fmt: skip
        fails += check_weighted(w, ctx["L"], ctx["A_z"], ctx["F"], c_z, e_c, margins)
    if cert.disk is not None:
        fails += check_disk(cert.disk, ctx["L"], ctx["A_z"], c_z, e_c, margins)
    return fails


def _source_check(cert: DiscreteCertificate, source: PlantSource, ctx: _Ctx,
                  margins: dict[str, float]) -> tuple[bool, str]:  # fmt: skip
    """Step 4 of the module docstring: is the proof also about the plant as given?"""
    from afcsynth.discrete.source_response import sampled_source_response

    basis = ctx["basis"]
    user = sampled_source_response(
        source, sample_time=cert.sample_time, delay=cert.delay, period=cert.period,
        orders=basis.orders,
    )  # fmt: skip
    p_hat, e = ctx["p_hat"], ctx["e"]
    gap = np.abs(user.values - p_hat)
    rel = gap / np.abs(user.values)
    # |P̄1,user − p̂| ≤ gap + |user error| + the double rounding of the gap (covered by 4u)
    widened = e + (gap + user.error) * (1.0 + 4.0 * U)
    margins["source_mismatch"] = float(np.max(rel, initial=0.0))
    margins["source_error_estimate"] = float(np.max(user.error / np.abs(user.values), initial=0.0))
    c_z = np.asarray(harmonic_row(p_hat, basis))
    e_c = basis.per_state(widened).reshape(1, -1)
    proven = False
    for arith in ARITHMETICS:
        mat, err = brl_lmi(ctx["p"], ctx["L"], ctx["A_z"], c_z, e_c, ctx["F"], cert.gamma,
                           cert.radius, arith)  # fmt: skip
        if prove("LMI", mat, err, arith).proven:
            proven = True
            break
    if proven and (cert.weighted is not None or cert.disk is not None):
        proven = not _claims(cert, ctx, c_z, e_c, {})
    margins["source_proven"] = float(proven)
    k = int(np.argmax(rel))
    order = basis.orders[k]
    note = (f"the stored realisation differs from the plant as given ({form_name(source)}) "
            f"by {float(rel[k]):.3g} relative at harmonic {order} (P̄1(e^(jω_kT_s)) from the "
            f"user's numbers {complex(user.values[k]):.8g}, from the realisation "
            f"{complex(p_hat[k]):.8g})")  # fmt: skip
    if not proven:
        note += ": beyond what the proved LMI margin absorbs"
    return proven, note


def verify_discrete_certificate(
    cert: Any, *, gain: ArrayLike | None = None, source: PlantSource | None = None
) -> CertificateReport:
    """Check a discrete certificate independently (module docstring); never raises.

    Parameters
    ----------
    cert : DiscreteCertificate
        The certificate.
    gain : array_like, optional
        The gain the certificate must be about (a design's L); another one fails with
        ``gain_mismatch``.
    source : PlantSource, optional
        The plant as the user described it (e.g. read from the spec by ``certify
        --spec``); default: the certificate's own ``source``. The claim is made about it
        when the proof also holds for its sampled response (module docstring, step 4).

    Returns
    -------
    CertificateReport
        ``bound`` is γ and ``decay`` the radius ρ when ``success``.
    """
    start = time.perf_counter()
    if not isinstance(cert, DiscreteCertificate):
        return invalid(FailureCode.UNREADABLE, f"not a DiscreteCertificate ({type(cert).__name__})",
                       start, readable=False)  # fmt: skip
    pre: list[tuple[FailureCode, str]] = []
    if cert.sha256 is not None and cert.sha256 != cert.content_hash():
        pre.append((FailureCode.HASH_MISMATCH, "content hash mismatch: the certificate was edited"))
    src = source if source is not None else cert.source
    about: bool | None = None
    note = ""
    try:
        fails, margins, ctx = _check(cert)
        if src is not None and not fails and not pre:
            about, note = _source_check(cert, src, ctx, margins)
    except (AfcsynthError, ValueError, TypeError, IndexError, KeyError, ArithmeticError) as exc:
        return invalid(FailureCode.MALFORMED, f"malformed discrete certificate: {exc}", start)
    fails = pre + fails
    ok = not fails
    which = "plant" if about is None else ("source" if about else "realisation")
    report = DiscreteCertificateReport(
        success=ok,
        bound=cert.gamma if ok else math.inf,
        decay=cert.radius if ok else math.nan,
        margins=MappingProxyType(margins),
        first_failure=fails[0][1] if fails else None,
        failures=tuple(f for _, f in fails),
        failure_codes=tuple(c for c, _ in fails),
        method="discrete BRL: rounding-aware Cholesky (double/extended), rigorous expm "
        "and resolvent bounds for C_z; discrete H-infinity norm cross-check",
        claim=cert.claim(which, src),
        elapsed=time.perf_counter() - start,
        about_source=about,
        source_note=note if about is False else "",
        weighted_bound=cert.weighted.gamma if ok and cert.weighted is not None else None,
        disk=(cert.disk.center, cert.disk.radius) if ok and cert.disk is not None else None,
    )
    if gain is not None:
        g = np.asarray(gain, dtype=float).reshape(-1, 1)
        if g.shape != cert.L.shape or not np.array_equal(g, cert.L):
            return refused(report, FailureCode.GAIN_MISMATCH,
                           "the design's L differs from the gain in its certificate")  # fmt: skip
    return report

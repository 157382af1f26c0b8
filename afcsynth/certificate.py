"""Certificates: the data that proves a bound on ‖K_L‖∞ without trusting any solver.

A :class:`Certificate` holds the nominal plant P̄1 (its state space), the harmonic basis,
the gain L_d, the claimed bound γ, the decay rate α, the formulation and the Lyapunov
matrix P of the bounded real lemma (BRL). From these alone one can rebuild C_d (4.19),
the observer matrix A_L = A_d − L_d C_d and K_L(s) = F_d(sI − A_L)⁻¹L_d (4.33), and check

``shifted``   (decay α ≥ 0, A_s = A_L + αI)::

    P ≻ 0,   [[A_sᵀP + PA_s, P L_d, F_dᵀ],
              [L_dᵀP,        −γ,    0   ],
              [F_d,          0,     −γ  ]] ≺ 0

  which proves ‖K_L‖∞ < γ and Re λ(A_L) < −α (the top-left block is a Lyapunov
  inequality for A_L + αI);

``unshifted`` the same BRL with α = 0, plus the decay LMI A_LᵀP + PA_L + 2αP ≺ 0 on the
  same P. Every shifted certificate is also an unshifted one (the shifted matrix adds the
  positive term 2αP to the BRL and contains the decay LMI as its top-left block), so the
  shifted formulation is the more conservative of the two;

``weighted``  the BRL of the cascade W·K_L with the weight state space (A_w, B_w, C_w,
  D_w) appended, in states (x_d, x_w): A_cl = [[A_L, 0], [B_wF_d, A_w]], B_cl = [L_d; 0],
  C_cl = [D_wF_d, C_w]. It proves ‖W K_L‖∞ < γ (γ ≤ 1 for the weighted robustness test
  |Δ(jω)| ≤ |W(jω)|). When α > 0 the decay LMI A_LᵀP_d + P_dA_L + 2αP_d ≺ 0 must also
  hold on the leading n×n block P_d of P (any P, block diagonal or not).

``P_decay`` (optional, ``unshifted`` and ``weighted`` only): a second Lyapunov matrix that
proves the decay claim on its own, P_decay ≻ 0 and A_LᵀP_decay + P_decayA_L + 2αP_decay ≺ 0,
in place of the block of P. The two claims are independent facts, so separate matrices
are a valid (and less conservative) proof; :func:`afcsynth.synthesis.refine` uses it.

P must be exactly symmetric (producers store (P + Pᵀ)/2, which is exactly symmetric in
floating point).

The JSON form keeps every float exactly (Python's shortest round-trip repr) and carries a
SHA-256 content hash of its data, so an edited file is detected. A certificate in memory
may carry the same seal (:attr:`Certificate.sha256`, set by :meth:`Certificate.seal`
and by :meth:`Certificate.from_json`), so ``dataclasses.replace(cert, L=...)`` is detected
too.

Verification (:func:`verify_certificate`)
-----------------------------------------
The verifier trusts nothing but the plant data, the basis and the numbers L_d, P, γ, α:
C_d and A_d are rebuilt by afcsynth (:func:`afcsynth.reparameterize`), then

1. P ≻ 0 and LMI ≺ 0 are *proved* with floating-point arithmetic, not merely computed.

   *Cholesky with a rigorous shift.* For a symmetric floating matrix Â of order m
   whose floating Cholesky factorisation runs to completion, R̂ᵀR̂ = Â + ΔÂ with
   |ΔÂ| ≤ γ_{m+1}|R̂ᵀ||R̂| (Demmel 1989; Higham, *Accuracy and Stability of Numerical
   Algorithms*, Thm 10.3; valid for any order of the inner products, so for blocked
   LAPACK too), γ_k = ku/(1 − ku). Cauchy–Schwarz and ‖r_i‖² = â_ii + Δâ_ii give
   ‖ΔÂ‖₂ ≤ γ_{m+1}/(1 − γ_{m+1})·tr Â =: c. Hence if the factorisation of fl(Â − sI)
   succeeds, λ_min(Â) ≥ s − c − u·(max_i|â_ii| + s) (the diagonal shift rounds once).
   The shift s is taken from the floating λ_min(Â) (0.9·λ_min, or midway between the
   loss and λ_min), so the proven bound is close to the true margin.

   *Forming the matrix.* The matrix tested, M̂, is a floating evaluation of the exact
   M; ‖M − M̂‖₂ ≤ E, E = 2 × the largest row sum of an entrywise bound G ≥ |M − M̂|
   (G is symmetric and non-negative, so ‖G‖₂ ≤ ‖G‖∞). L_d enters only through
   v = P L_d, computed by a compensated dot product (Dot2: as accurate as twice the
   working precision), and the closed-loop term is formed as A_dᵀP + PA_d − C_dᵀvᵀ −
   vC_d, never through A_L = A_d − L_dC_d: for ill-conditioned P, |P||L_d| ≫ |P L_d|,
   and that route's rounding (~u|P||L_d||C_d|) buried the margins of wide-span problems
   (see :mod:`afcsynth._rigorous`). G collects (a) the rounding of every operation —
   the products A_dᵀP through the inner-product bound γ_m|A_d|ᵀ|P|, v, C_dᵀvᵀ, the
   sums — and (b) the error of the data:
   ω_k = k·2π/T carries ≤ 4u relative error, and each computed P̄1(jω_k) is bounded a
   posteriori (one step of iterative refinement and residuals in extended precision,
   σ_min(jω_kI − A) from the SVD less 100·n·u·‖·‖, the derivative for the frequency
   error); for Example 4.3's plant this bound is ≈ 2·10⁻¹⁵, a few ulps.

   *Precision.* The test runs in double (u = 2⁻⁵³, LAPACK Cholesky). When that cannot
   prove a margin the floating eigenvalues show, it is repeated with the matrix formed
   and factorised in numpy's 64-bit-mantissa ``longdouble`` (u = 2⁻⁶⁴, a textbook
   right-looking Cholesky), which proves margins ~2000 times thinner; the data error
   (b) is the same in both. Every bound is evaluated in floating point with a safety
   factor (×2 for E, 1 + 10⁻⁶ for the final inequality) covering the rounding of the
   bound itself. Underflow is ignored (entries below 10⁻³⁰⁰ play no role here).
2. γ is cross-checked by the Hamiltonian level-set test: H(γ) =
   [[A, BBᵀ/γ], [−CᵀC/γ, −Aᵀ]] has no imaginary eigenvalue iff γ is not a singular value
   of K(jω) at any ω; candidate crossings are confirmed with σ_max(K(jω)), which is also
   evaluated at the modelled frequencies (|K_L(jω_k)| = 1/|P̄1(jω_k)|) and the least
   damped poles. For models of at most :data:`FULL_NORM_MAX_STATES` states the norm
   itself is computed with :func:`afcsynth.norms.hinf_norm`, and a shifted certificate's
   stronger claim sup_ω |K_L(jω − α)| < γ is level-tested too. A claim the LMI proves but
   the Hamiltonian refutes makes the certificate invalid.

Nothing is solved to verify: for the 401-state model of N = 200 harmonics (a 403×403
LMI) the check takes about 1 s on two idle cores, dominated by the 802×802 Hamiltonian
eigenvalue problem (about 1 s more when the extended-precision fallback is needed;
LAPACK's threads make it several times slower on a loaded machine).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from afcsynth._checks import as_matrix, finite_scalar, readonly
from afcsynth._rigorous import (
    DOUBLE,
    EXTENDED,
    HAS_EXTENDED,
    Arith,
    PDProof,
    U,
    absf,
    brl,
    cd_error,
    closed_loop_lyapunov,
    prove_pd,
    scaled,
)
from afcsynth.errors import (
    AfcsynthError,
    DimensionError,
    InfeasibleBoundError,
    SpecError,
    SynthesisError,
)
from afcsynth.harmonics import HarmonicBasis
from afcsynth.norms import hinf_norm, sigma_max
from afcsynth.plant import Plant, weight_matrices
from afcsynth.poles import observer_poles
from afcsynth.reparam import DisturbanceModel, reparameterize

__all__ = [
    "CERTIFICATE_SCHEMA",
    "FORMULATIONS",
    "FULL_NORM_MAX_STATES",
    "Certificate",
    "CertificateReport",
    "certify_gain",
    "verify_certificate",
    "verify_certificate_file",
    "verify_certificate_json",
]

CERTIFICATE_SCHEMA = 1
FORMULATIONS = ("shifted", "unshifted", "weighted")
Formulation = Literal["shifted", "unshifted", "weighted"]

FULL_NORM_MAX_STATES = 120
"""Above this many states the verifier runs the Hamiltonian level test at γ only, not the
full H∞ norm computation (which needs several 2n×2n eigenvalue problems)."""

_PROOF = (
    "floating-point Cholesky of the LMI shifted by a rigorous bound on the Cholesky "
    "rounding (Demmel: gamma_{m+1}/(1-gamma_{m+1}) tr) plus the error of forming it "
    "(entrywise |A||P| inner-product bounds, P L_d by a compensated dot product, and "
    "a posteriori bounds on C_d, A_d), in "
    "double precision with an extended-precision (64-bit mantissa) fallback; "
    "H-infinity cross-check by Hamiltonian level sets"
)


def _mat(value: Any) -> NDArray[np.float64]:
    return readonly(np.atleast_2d(np.asarray(value, dtype=float)))


def _weight_from_data(weight: Any) -> tuple[NDArray[np.float64], ...]:
    """(A_w, B_w, C_w, D_w) from JSON lists, keeping the shapes of a static weight (n_w = 0)."""
    if len(weight) != 4:
        return tuple(_mat(w) for w in weight)
    aw = np.asarray(weight[0], dtype=float)
    aw = np.zeros((0, 0)) if aw.size == 0 else np.atleast_2d(aw)
    return (
        readonly(aw),
        readonly(np.asarray(weight[1], dtype=float).reshape(-1, 1)),
        readonly(np.asarray(weight[2], dtype=float).reshape(1, -1)),
        _mat(weight[3]),
    )


@dataclass(frozen=True, eq=False)
class Certificate:
    """Re-checkable evidence that ‖K_L‖∞ < γ (or ‖W K_L‖∞ < γ) for one gain L_d.

    Attributes
    ----------
    A, B, C, D : ndarray
        The nominal plant P̄1 = C(sI − A)⁻¹B + D, in the realisation used by the design.
    period, harmonics, dc
        The harmonic basis (rebuilt by the verifier; C_d is *not* trusted from the file).
    L : ndarray
        The gain L_d, n×1.
    gamma : float
        The claimed strict bound.
    alpha : float
        The claimed decay rate: every eigenvalue of A_d − L_d C_d has Re < −α.
    formulation : {"shifted", "unshifted", "weighted"}
        Which LMI the matrix P satisfies (see the module docstring).
    P : ndarray
        The Lyapunov matrix (n×n, or (n+n_w)×(n+n_w) for ``weighted``).
    weight : tuple of ndarray or None
        (A_w, B_w, C_w, D_w) of the weight W for ``weighted``.
    method : str
        The synthesis method that produced it (information only).
    sha256 : str or None
        The content hash recorded when the certificate was sealed or read from JSON
        (not part of :meth:`data`); the verifier compares it with the content.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: float
    period: float
    harmonics: tuple[int, ...]
    dc: bool
    L: NDArray[np.float64]
    gamma: float
    alpha: float
    formulation: Formulation
    P: NDArray[np.float64]
    weight: tuple[NDArray[np.float64], ...] | None = None
    method: str = ""
    schema_version: int = field(default=CERTIFICATE_SCHEMA)
    sha256: str | None = None
    P_decay: NDArray[np.float64] | None = None

    # ------------------------------------------------------------------ serialisation
    def data(self) -> dict[str, Any]:
        """The certificate as plain JSON-ready data, without the hash."""
        return {
            "schema_version": self.schema_version,
            "kind": "afcsynth-certificate",
            "plant": {
                "A": self.A.tolist(),
                "B": self.B.tolist(),
                "C": self.C.tolist(),
                "D": float(self.D),
            },
            "basis": {"period": self.period, "harmonics": list(self.harmonics), "dc": self.dc},
            "L": self.L.tolist(),
            "gamma": float(self.gamma),
            "alpha": float(self.alpha),
            "formulation": self.formulation,
            "P": self.P.tolist(),
            "weight": None if self.weight is None else [w.tolist() for w in self.weight],
            "method": self.method,
            **({} if self.P_decay is None else {"P_decay": self.P_decay.tolist()}),
        }

    def content_hash(self) -> str:
        """SHA-256 of the canonical JSON of :meth:`data`."""
        return _hash(self.data())

    def seal(self) -> Certificate:
        """A copy carrying :meth:`content_hash` in :attr:`sha256`, so edits are detected."""
        return dataclasses.replace(self, sha256=self.content_hash())

    def to_json(self) -> str:
        """JSON text with every float exact and the content hash."""
        doc = self.data()
        doc["sha256"] = _hash(doc)
        return json.dumps(doc, indent=1)

    @classmethod
    def from_data(cls, doc: dict[str, Any]) -> Certificate:
        """Rebuild from :meth:`data` (no validation beyond types: see verify_certificate)."""
        plant, basis = doc["plant"], doc["basis"]
        weight = doc.get("weight")
        return cls(
            A=_mat(plant["A"]) if np.size(plant["A"]) else readonly(np.zeros((0, 0))),
            B=readonly(np.asarray(plant["B"], dtype=float).reshape(-1, 1)),
            C=readonly(np.asarray(plant["C"], dtype=float).reshape(1, -1)),
            D=float(plant["D"]),
            period=float(basis["period"]),
            harmonics=tuple(int(k) for k in basis["harmonics"]),
            dc=bool(basis["dc"]),
            L=readonly(np.asarray(doc["L"], dtype=float).reshape(-1, 1)),
            gamma=float(doc["gamma"]),
            alpha=float(doc["alpha"]),
            formulation=doc["formulation"],
            P=_mat(doc["P"]),
            P_decay=None if doc.get("P_decay") is None else _mat(doc["P_decay"]),
            weight=None if weight is None else _weight_from_data(weight),
            method=str(doc.get("method", "")),
            schema_version=int(doc["schema_version"]),
        )

    @classmethod
    def for_model(
        cls,
        model: DisturbanceModel,
        L: NDArray[np.float64],
        *,
        gamma: float,
        alpha: float,
        formulation: Formulation,
        P: NDArray[np.float64],
        weight: tuple[NDArray[np.float64], ...] | None = None,
        method: str = "",
    ) -> Certificate:
        """A certificate carrying ``model``'s plant data and basis (what a designer writes)."""
        plant, basis = model.plant, model.basis
        return cls(
            A=plant.A, B=plant.B, C=plant.C, D=plant.D,
            period=basis.period, harmonics=basis.harmonics, dc=basis.dc,
            L=readonly(L), gamma=float(gamma), alpha=float(alpha), formulation=formulation,
            P=readonly(P), weight=weight, method=method,
        )  # fmt: skip

    @classmethod
    def from_json(cls, text: str) -> tuple[Certificate, str | None]:
        """Parse JSON text; returns the certificate and the hash stored in the file.

        The certificate also carries the stored hash in :attr:`sha256`.
        """
        doc = json.loads(text)
        stored = doc.pop("sha256", None)
        cert = cls.from_data(doc)
        if stored is not None:
            cert = dataclasses.replace(cert, sha256=str(stored))
        return cert, stored


def _hash(doc: dict[str, Any]) -> str:
    clean = {k: v for k, v in doc.items() if k != "sha256"}
    text = json.dumps(clean, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


# ====================================================================== verification
@dataclass(frozen=True)
class CertificateReport:
    """The outcome of :func:`verify_certificate`.

    Attributes
    ----------
    valid : bool
        Every condition was proved and no cross-check disagreed.
    bound : float
        The γ proven (``inf`` when nothing is proven).
    decay : float
        The decay rate α proven (``nan`` when nothing is proven).
    margins : mapping of str to float
        ``lambda_min_P`` and ``lambda_max_lmi`` (floating eigenvalues),
        ``lambda_min_P_lower`` and ``lambda_max_lmi_upper`` (the rigorous bounds, ``nan``
        when not proven), ``rounding_lmi`` (E) and ``shift_lmi`` (τ), ``hinf_norm`` and
        ``hinf_peak_frequency`` (``nan`` above :data:`FULL_NORM_MAX_STATES` states),
        ``hinf_lower_bound`` (the largest σ_max seen), ``spectral_abscissa``,
        ``cd_error_bound``, and for the decay LMI ``lambda_max_decay`` /
        ``lambda_max_decay_upper``.
    first_failure : str or None
        The first condition that failed and why.
    failures : tuple of str
        Every condition that failed, in the order checked.
    method : str
        How the conditions were proved.
    claim : str
        What a valid certificate proves, in words.
    readable : bool
        False when the input could not be parsed at all (JSON or types).
    elapsed : float
        Seconds spent.
    """

    valid: bool
    bound: float
    decay: float
    margins: Mapping[str, float]
    first_failure: str | None
    failures: tuple[str, ...] = ()
    method: str = _PROOF
    claim: str = ""
    readable: bool = True
    elapsed: float = 0.0

    @property
    def proof(self) -> str:
        """A one-line description of how the claim was checked."""
        bits = self.margins.get("bits_lmi")
        prec = "" if bits is None else f", LMI in {int(bits)}-bit arithmetic"
        return f"rounding-aware Cholesky of P and the LMI{prec}; Hamiltonian level test of γ"

    def summary(self) -> dict[str, Any]:
        """JSON-ready data (non-finite numbers become None)."""

        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "valid": self.valid,
            "bound": num(self.bound),
            "decay": num(self.decay),
            "claim": self.claim,
            "first_failure": self.first_failure,
            "failures": list(self.failures),
            "margins": {k: num(v) for k, v in self.margins.items()},
            "proof": self.proof,
            "method": self.method,
            "readable": self.readable,
            "elapsed": self.elapsed,
        }


def _invalid(reason: str, start: float, *, readable: bool = True) -> CertificateReport:
    return CertificateReport(
        valid=False,
        bound=math.inf,
        decay=math.nan,
        margins=MappingProxyType({}),
        first_failure=reason,
        failures=(reason,),
        readable=readable,
        elapsed=time.perf_counter() - start,
    )


@dataclass(frozen=True)
class _Data:
    """The rebuilt, validated content of a certificate."""

    model: DisturbanceModel
    L: NDArray[np.float64]
    P: NDArray[np.float64]
    gamma: float
    alpha: float
    formulation: str
    weight: tuple[NDArray[np.float64], ...] | None
    e_cd: NDArray[np.float64]  # |C_d(exact) − C_d(computed)| bound, 1×n
    P_decay: NDArray[np.float64] | None


def _conditions(data: _Data, arith: Arith) -> list[tuple[str, NDArray[Any], float]]:
    """The matrices to prove positive definite, formed in ``arith``, with error bounds.

    Returns (name, Â, E) with ‖A − Â‖₂ ≤ E for the exact A (exact data and arithmetic):
    P, −(the BRL matrix of the formulation) and, when required, −(the decay LMI). Every
    closed-loop product is formed through v = P L_d (:func:`afcsynth._rigorous.
    closed_loop_lyapunov`), so the error does not scale with |P||L_d|.
    """
    dt, u = arith.dtype, arith.u
    model = data.model
    n = model.size
    ad = model.A_d.astype(dt)
    cd = model.C_d.astype(dt)
    fd = model.F_d.astype(dt)
    ll = data.L.astype(dt)
    p = data.P.astype(dt)
    r_ad = 4.0 * U * np.abs(model.A_d)  # ω̂_k = fl(k·fl(2π/T)): ≤ 4u relative (module doc)
    out: list[tuple[str, NDArray[Any], float]] = [scaled("P", p, np.zeros(p.shape))]
    if data.formulation == "weighted":
        assert data.weight is not None
        aw, bw, cw, dw = (w.astype(dt) for w in data.weight)
        nw = aw.shape[0]
        a0 = np.block([[ad, np.zeros((n, nw), dtype=dt)], [bw @ fd, aw]])  # B_wF_d: exact
        r0 = np.zeros((n + nw, n + nw))
        r0[:n, :n] = r_ad
        b0 = np.vstack([ll, np.zeros((nw, 1), dtype=dt)])
        c0 = np.hstack([cd, np.zeros((1, nw), dtype=dt)])
        e_c0 = np.hstack([data.e_cd, np.zeros((1, nw))])
        c_out = np.hstack([dw @ fd, cw])  # D_w·(0 or 1): exact
    else:
        a0, r0, b0, c0, e_c0, c_out = ad, r_ad, ll, cd, data.e_cd, fd
    h, g_h, v, g_v = closed_loop_lyapunov(a0, r0, b0, c0, e_c0, p, arith)
    if data.formulation == "shifted" and data.alpha > 0:
        two_ap = dt(2.0 * data.alpha) * p
        h2 = h + two_ap
        g_h = g_h + u * absf(two_ap) + u * absf(h2)
        h = h2
    mat, err = brl(h, g_h, v, g_v, c_out, data.gamma, arith)
    out.append(scaled("LMI", -mat, err))
    if data.alpha > 0 and data.formulation in ("unshifted", "weighted"):
        if data.P_decay is None:
            pd = p[:n, :n]
        else:
            pd = data.P_decay.astype(dt)
            out.append(scaled("P_decay", pd, np.zeros(pd.shape)))
        hd, gd, _, _ = closed_loop_lyapunov(ad, r_ad, ll, cd, data.e_cd, pd, arith)
        two_ap = dt(2.0 * data.alpha) * pd
        dec = hd + two_ap
        gd = gd + u * absf(two_ap) + u * absf(dec)
        out.append(scaled("decay LMI", -dec, gd))
    return out


def _level_test(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    c: NDArray[np.float64],
    gamma: float,
    seeds: NDArray[np.float64],
    poles: NDArray[Any],
) -> tuple[bool, float, float]:
    """Hamiltonian test of ‖C(sI − A)⁻¹B‖∞ < γ (A Hurwitz with eigenvalues ``poles``, D = 0).

    Returns (passes, the largest σ_max found, where). Candidate imaginary eigenvalues of
    H(γ) are taken generously (|Re λ| ≤ 1e-6|λ| + 1e3·u‖H‖₁) and σ_max is evaluated at
    them, at their midpoints, at the poles' frequencies and at ``seeds``; the test fails
    when any σ_max reaches γ.
    """
    h = np.block([[a, (b @ b.T) / gamma], [-(c.T @ c) / gamma, -a.T]])
    lam = np.linalg.eigvals(h)
    hnorm = float(np.max(np.sum(np.abs(h), axis=0)))
    on_axis = np.abs(lam.real) <= 1e-6 * np.abs(lam) + 1e3 * U * hnorm
    ws = np.unique(np.abs(lam[on_axis].imag))
    test = np.concatenate([[0.0], ws, 0.5 * (ws[:-1] + ws[1:]), np.abs(poles.imag), seeds])
    sig = sigma_max((a, b, c, np.zeros((c.shape[0], b.shape[1]))), test)
    k = int(np.argmax(sig))
    best, where = float(sig[k]), float(test[k])
    return bool(best < gamma), best, where


def _rebuild(cert: Certificate) -> _Data:
    """Validate the certificate's data and rebuild the model; raises on malformed data."""
    if cert.schema_version != CERTIFICATE_SCHEMA:
        raise DimensionError(
            f"schema_version {cert.schema_version} is not supported (expected {CERTIFICATE_SCHEMA})"
        )
    if cert.formulation not in FORMULATIONS:
        raise DimensionError(f"formulation {cert.formulation!r} is not one of {FORMULATIONS}")
    gamma = finite_scalar("gamma", cert.gamma)
    alpha = finite_scalar("alpha", cert.alpha)
    if gamma <= 0.0:
        raise DimensionError(f"gamma must be > 0, got {gamma!r}")
    if alpha < 0.0:
        raise DimensionError(f"alpha must be ≥ 0, got {alpha!r}")
    plant = Plant(cert.A, cert.B, cert.C, D=cert.D)
    basis = HarmonicBasis(cert.period, cert.harmonics, cert.dc)
    model = reparameterize(plant, basis)
    n = model.size
    ll = as_matrix("L", cert.L, (n, 1))
    weight = None
    nw = 0
    if cert.formulation == "weighted":
        if cert.weight is None or len(cert.weight) != 4:
            raise DimensionError("a weighted certificate needs weight = (A_w, B_w, C_w, D_w)")
        aw0 = np.asarray(cert.weight[0], dtype=float)
        nw = 0 if aw0.size == 0 else aw0.shape[0]
        weight = (
            as_matrix("A_w", aw0, (nw, nw)) if nw else np.zeros((0, 0)),
            as_matrix("B_w", cert.weight[1], (nw, 1)) if nw else np.zeros((0, 1)),
            as_matrix("C_w", cert.weight[2], (1, nw)) if nw else np.zeros((1, 0)),
            as_matrix("D_w", cert.weight[3], (1, 1)),
        )
    p = as_matrix("P", cert.P, (n + nw, n + nw))
    e_cd = cd_error(model)
    p_decay = None
    if cert.P_decay is not None:
        if cert.formulation == "shifted":
            raise DimensionError("a shifted certificate proves its decay with P; give no P_decay")
        p_decay = as_matrix("P_decay", cert.P_decay, (n, n))
    return _Data(model, ll, p, gamma, alpha, cert.formulation, weight, e_cd, p_decay)


def _check(cert: Certificate, full_norm: bool | None) -> tuple[list[str], dict[str, float], str]:
    """Run every check on a certificate; raises only on malformed data."""
    data = _rebuild(cert)
    failures: list[str] = []
    margins: dict[str, float] = {"cd_error_bound": float(np.max(data.e_cd, initial=0.0))}
    model, ll, gamma, alpha = data.model, data.L, data.gamma, data.alpha
    n = model.size
    weighted = data.formulation == "weighted"
    name = "W K_L" if weighted else "K_L"
    claim = f"‖{name}‖∞ < {gamma:.10g}" + (
        f" and Re λ(A_d − L_d C_d) < −{alpha:.10g}" if alpha > 0 else ""
    )

    # --- floating-point cross-checks: stability, decay, H∞ (not the proof)
    a_l = model.A_d - ll @ model.C_d
    poles = observer_poles(model, ll)
    abscissa = float(np.max(poles.real))
    margins["spectral_abscissa"] = abscissa
    stable = abscissa < 0.0
    if not stable:
        failures.append(
            f"gain does not stabilise A_d − L_d C_d (spectral abscissa {abscissa:.6g} ≥ 0)"
        )
    elif alpha > 0 and not abscissa < -alpha:
        failures.append(
            f"claimed decay α = {alpha:.6g} is not met: the spectral abscissa of A_d − L_d C_d "
            f"is {abscissa:.6g} > −α"
        )
    fd = model.F_d
    if weighted:
        assert data.weight is not None
        aw, bw, cw, dw = data.weight
        nw = aw.shape[0]
        a_cl = np.block([[a_l, np.zeros((n, nw))], [bw @ fd, aw]])
        b_cl = np.vstack([ll, np.zeros((nw, 1))])
        c_cl = np.hstack([dw @ fd, cw])
        poles_w = np.asarray(np.linalg.eigvals(aw) if nw else np.zeros(0), dtype=complex)
        if nw and not np.max(poles_w.real) < 0:
            failures.append("the weight W is not stable, so ‖W K_L‖∞ is not finite")
            stable = False
        poles_cl = np.concatenate([poles, poles_w])
    else:
        nw = 0
        a_cl, b_cl, c_cl, poles_cl = a_l, ll, fd, poles
    use_full = (n + nw <= FULL_NORM_MAX_STATES) if full_norm is None else full_norm
    margins["hinf_norm"] = math.nan
    margins["hinf_peak_frequency"] = math.nan
    seeds = np.asarray(model.basis.frequencies, dtype=float)
    if stable:
        passes, seen, where = _level_test(a_cl, b_cl, c_cl, gamma, seeds, poles_cl)
        if use_full:
            value, peak = hinf_norm((a_cl, b_cl, c_cl, np.zeros((1, 1))))
            margins["hinf_norm"], margins["hinf_peak_frequency"] = value, peak
            if value > seen:
                seen, where = value, peak
        margins["hinf_lower_bound"] = seen
        margins["gamma_margin"] = gamma - seen
        if not passes or seen >= gamma:
            failures.append(
                f"claimed gamma {gamma:.6g} is below the H∞ norm {seen:.6g} of {name} "
                f"(reached at ω = {where:.6g} rad/s)"
            )
        # the stronger shifted claim sup_ω |K_L(jω − α)| < γ: for small models only (the
        # LMI proves it; this is one more 2n×2n eigenvalue problem)
        if data.formulation == "shifted" and alpha > 0 and use_full:
            a_s = a_l + alpha * np.eye(n)
            if abscissa + alpha < 0:
                ok_s, seen_s, where_s = _level_test(a_s, ll, fd, gamma, seeds, poles + alpha)
                margins["hinf_lower_bound_shifted"] = seen_s
                if not ok_s:
                    failures.append(
                        f"the shifted claim ‖K_L(s − α)‖∞ < {gamma:.6g} fails: σ_max reaches "
                        f"{seen_s:.6g} at ω = {where_s:.6g} rad/s"
                    )

    # --- the proof: P ≻ 0, LMI ≺ 0 (and the decay LMI), double first, extended if needed
    p = data.P
    asym = float(np.max(np.abs(p - p.T))) if p.size else 0.0
    if asym != 0.0:
        failures.append(f"P is not symmetric (max |P − Pᵀ| = {asym:.3g})")
        data = dataclasses.replace(data, P=(p + p.T) / 2.0)  # go on; it stays invalid
    extended: list[tuple[str, NDArray[Any], float]] | None = None
    for k, (what, mat, err) in enumerate(_conditions(data, DOUBLE)):
        proof = prove_pd(mat, err, DOUBLE)
        if not proof.proven and proof.lam_min > 0 and HAS_EXTENDED:
            if extended is None:
                extended = _conditions(data, EXTENDED)
            _, mat_e, err_e = extended[k]
            proof = prove_pd(mat_e, err_e, EXTENDED)
        _record(what, proof, margins, failures)
    return failures, margins, claim


_MARGIN_KEYS = {
    "P": ("lambda_min_P", "lambda_min_P_lower", "rounding_P", "shift_P", "bits_P"),
    "LMI": ("lambda_max_lmi", "lambda_max_lmi_upper", "rounding_lmi", "shift_lmi", "bits_lmi"),
    "P_decay": (
        "lambda_min_P_decay",
        "lambda_min_P_decay_lower",
        "rounding_P_decay",
        "shift_P_decay",
        "bits_P_decay",
    ),
    "decay LMI": (
        "lambda_max_decay",
        "lambda_max_decay_upper",
        "rounding_decay",
        "shift_decay",
        "bits_decay",
    ),
}


def _record(what: str, proof: PDProof, margins: dict[str, float], failures: list[str]) -> None:
    k_lam, k_bound, k_round, k_shift, k_bits = _MARGIN_KEYS[what]
    sign = 1.0 if what in ("P", "P_decay") else -1.0
    margins[k_lam] = sign * proof.lam_min
    margins[k_bound] = sign * proof.lower
    margins[k_round] = proof.rounding
    margins[k_shift] = proof.shift
    margins[k_bits] = 53.0 if proof.arith == "double" else 64.0
    if proof.proven:
        return
    if what in ("P", "P_decay"):
        if proof.lam_min <= 0.0:
            failures.append(f"{what} is not positive definite (λ_min = {proof.lam_min:.3g})")
        else:
            failures.append(
                f"{what} ≻ 0 is not provable: λ_min = {proof.lam_min:.3g} is below the "
                f"rounding shift {proof.shift:.3g}"
            )
        return
    lam_max = -proof.lam_min
    if lam_max >= 0.0:
        failures.append(f"{what} not negative definite (λ_max = {lam_max:.3g})")
    else:
        failures.append(
            f"{what} is negative definite in floating point (λ_max = {lam_max:.3g}) but not "
            f"provably: its margin is below the rounding bound {proof.shift:.3g} "
            f"({proof.arith} precision)"
        )


def verify_certificate(cert: Any, *, full_norm: bool | None = None) -> CertificateReport:
    """Check a certificate independently of the solver that produced it.

    The plant, basis, gain and Lyapunov matrix are taken from the certificate; C_d, A_d,
    F_d are rebuilt with :func:`afcsynth.reparameterize`. P ≻ 0 and the LMI of the
    certificate's formulation (see the module docstring) are proved with a rounding-aware
    Cholesky test, and γ is cross-checked with a Hamiltonian level-set test.

    Parameters
    ----------
    cert : Certificate
        The certificate (anything else is reported as invalid).
    full_norm : bool, optional
        Also compute ‖K_L‖∞ with :func:`afcsynth.norms.hinf_norm`; default: only up to
        :data:`FULL_NORM_MAX_STATES` states (above that the level test at γ decides).

    Returns
    -------
    CertificateReport
        Never raises for an invalid or malformed certificate: ``valid`` is False and
        ``first_failure`` names the condition. A stored seal (:attr:`Certificate.sha256`)
        that does not match the content is a failure ("content hash mismatch").

    Examples
    --------
    >>> import afcsynth as afc
    >>> m = afc.reparameterize(afc.Plant.from_tf(([1, 2, -24], [1, 9, 26, 24])),
    ...                        afc.HarmonicBasis(10.0, 1))
    >>> cert = certify_gain(m, 0.5 * m.C_d.T)
    >>> cert is not None and verify_certificate(cert).valid
    True
    """
    start = time.perf_counter()
    if not isinstance(cert, Certificate):
        return _invalid(f"not a Certificate (got {type(cert).__name__})", start, readable=False)
    seal_failure: list[str] = []
    try:
        if cert.sha256 is not None:
            actual = cert.content_hash()
            if actual != cert.sha256:
                seal_failure.append(
                    f"content hash mismatch (stored {str(cert.sha256)[:12]}…, content "
                    f"{actual[:12]}…): the certificate was edited after it was sealed"
                )
    except (TypeError, ValueError, AttributeError) as exc:
        seal_failure.append(f"content hash cannot be computed: {exc}")
    try:
        failures, margins, claim = _check(cert, full_norm)
    except (AfcsynthError, ValueError, TypeError, IndexError, KeyError, ArithmeticError) as exc:
        reason = f"malformed certificate: {exc}"
        report = _invalid(reason, start)
        return dataclasses.replace(
            report, first_failure=[*seal_failure, reason][0], failures=(*seal_failure, reason)
        )
    except Exception as exc:  # the contract: an invalid certificate never raises
        return _invalid(f"verification failed with an unexpected error: {exc!r}", start)
    failures = seal_failure + failures
    valid = not failures
    return CertificateReport(
        valid=valid,
        bound=float(cert.gamma) if valid else math.inf,
        decay=float(cert.alpha) if valid else math.nan,
        margins=MappingProxyType(margins),
        first_failure=failures[0] if failures else None,
        failures=tuple(failures),
        claim=claim,
        elapsed=time.perf_counter() - start,
    )


def _refused(report: CertificateReport, reason: str) -> CertificateReport:
    """The report made invalid by a failure found outside the mathematical check."""
    return dataclasses.replace(
        report, valid=False, bound=math.inf, decay=math.nan, first_failure=reason,
        failures=(reason, *report.failures),
    )  # fmt: skip


def verify_certificate_json(text: str, *, full_norm: bool | None = None) -> CertificateReport:
    """Verify certificate JSON text, including its stored SHA-256 content hash.

    Parameters
    ----------
    text : str
        The output of :meth:`Certificate.to_json`.
    full_norm : bool, optional
        See :func:`verify_certificate`.

    Returns
    -------
    CertificateReport
        ``readable`` is False when the text is not a certificate at all (bad JSON,
        missing fields, wrong types); a missing hash is a failure.
    """
    start = time.perf_counter()
    try:
        cert, stored = Certificate.from_json(text)
    except (ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
        return _invalid(f"unreadable certificate: {exc!r}", start, readable=False)
    report = verify_certificate(cert, full_norm=full_norm)
    if stored is None:
        return _refused(report, "no sha256 content hash stored in the file")
    return report


def verify_certificate_file(text: str, *, full_norm: bool | None = None) -> CertificateReport:
    """Verify the text of a certificate file or of a design file holding a certificate.

    A certificate (``"kind": "afcsynth-certificate"``, from :meth:`Certificate.to_json`)
    is checked as by :func:`verify_certificate_json`, hash included. A design file
    (``"kind": "afcsynth-design"``, from ``GainDesign.to_json`` or ``afcsynth design
    --out``) embeds the certificate's data without a hash; its ``L`` must equal the
    certificate's L_d exactly, and the certificate is then verified.

    Parameters
    ----------
    text : str
        The file's content.
    full_norm : bool, optional
        See :func:`verify_certificate`.

    Returns
    -------
    CertificateReport
        For a readable file; an invalid certificate is a report, never an exception. A
        design without a certificate is reported as invalid ("no certificate").

    Raises
    ------
    SpecError
        If the text is not JSON, or not an afcsynth certificate or design (the CLI's
        "unreadable" case).
    """
    start = time.perf_counter()
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise SpecError(f"not JSON ({exc})", "certificate") from exc
    kind = doc.get("kind") if isinstance(doc, dict) else None
    if kind == "afcsynth-certificate":
        report = verify_certificate_json(text, full_norm=full_norm)
        if not report.readable:
            raise SpecError(str(report.first_failure), "certificate")
        return report
    if kind != "afcsynth-design":
        raise SpecError(
            f"expected an afcsynth certificate or design file, got kind = {kind!r}",
            "certificate",
        )
    data = doc.get("certificate")
    if data is None:
        return _invalid(f"no certificate in this design (method {doc.get('method')!r})", start)
    try:
        cert = Certificate.from_data(data)
        design_l = np.asarray(doc["L"], dtype=float).reshape(-1, 1)
    except (ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
        raise SpecError(f"the embedded certificate cannot be read: {exc!r}", "certificate") from exc
    report = verify_certificate(cert, full_norm=full_norm)
    if design_l.shape != cert.L.shape or not np.array_equal(design_l, cert.L):
        return _refused(report, "the design's L_d differs from the gain in its certificate")
    return report


# ====================================================================== certify_gain
GAIN_STRICTNESS = 1e-7
"""ε of the strict inequalities of :func:`certify_gain` on the normalised problem: ten
times Clarabel's feasibility tolerance (1e-8)."""
GAMMA_BACKOFF = 1e-6
"""Relative increase of the minimal γ before it is written into the certificate."""
P_BOUND = 1e6
"""Upper bound on P' (normalised problem) when the margin is maximised at a fixed γ."""


def certify_gain(
    model: DisturbanceModel,
    L: ArrayLike,
    *,
    alpha: float = 0.0,
    formulation: Formulation = "shifted",
    gamma: float | None = None,
    weight: Any = None,
    raise_on_failure: bool = False,
) -> Certificate | None:
    """Certify a given gain: the analysis LMI of the module docstring with L_d fixed.

    For designs that come without a certificate (eigenvalue assignment, Kalman, gradient)
    this finds P — and the smallest γ when ``gamma`` is None — with cvxpy and Clarabel, so
    that :func:`verify_certificate` proves ‖K_L‖∞ < γ (or ‖W K_L‖∞ < γ) and the decay α.

    The problem is solved in time-scaled coordinates (s' = s/ω_s, ω_s the largest modelled
    frequency; the LMI matrix is unchanged with P = P'/ω_s), with margins P' ⪰ εI and
    LMI ⪯ −εI, ε = :data:`GAIN_STRICTNESS`·max(1, γ_0) (γ_0 the H∞ norm of the system).
    At a given γ the common margin is maximised instead (P' ⪯ :data:`P_BOUND`·I). The
    minimal γ is increased by the factor 1 + :data:`GAMMA_BACKOFF`, and the result is
    verified before it is returned. Clarabel's dense SDP makes this practical up to about
    60 harmonic states (N = 30 takes ~15 s); larger models need a closed-form P.

    Parameters
    ----------
    model : DisturbanceModel
    L : array_like
        The gain L_d (n×1).
    alpha : float
        The decay rate to certify (≥ 0).
    formulation : {"shifted", "unshifted", "weighted"}
        ``weighted`` needs ``weight``; a weight implies ``weighted``.
    gamma : float, optional
        A bound to certify; by default the smallest the formulation allows.
    weight : transfer-function-like, optional
        A stable weight W for ‖W K_L‖∞ < γ.
    raise_on_failure : bool
        Raise the typed errors below instead of returning None.

    Returns
    -------
    Certificate or None
        Sealed (:meth:`Certificate.seal`) and verified; None when the gain cannot be
        certified (a result is never returned unverified).

    Raises
    ------
    DimensionError, NonFiniteError, UnstablePlantError
        Always, for mis-shaped or non-finite inputs or an unstable weight.
    InfeasibleBoundError
        With ``raise_on_failure``, if no certificate can exist: A_d − L_dC_d is not Hurwitz
        with decay α, ``gamma`` is not above the (shifted or weighted) H∞ norm, or the
        solver proves the LMI infeasible.
    SynthesisError
        With ``raise_on_failure``, if the solver does not report ``optimal`` (``.status``
        says what it reported) or its answer does not pass :func:`verify_certificate`
        (status ``"uncertified"``).
    """
    try:
        return _certify(model, L, alpha, formulation, gamma, weight)
    except (InfeasibleBoundError, SynthesisError):
        if raise_on_failure:
            raise
        return None


def _certify(
    model: DisturbanceModel,
    L: ArrayLike,
    alpha: float,
    formulation: Formulation,
    gamma: float | None,
    weight: Any,
) -> Certificate:
    import cvxpy as cp  # imported here: verification alone never needs a solver

    n = model.size
    ll = as_matrix("L", L, (n, 1))
    a = finite_scalar("alpha", alpha)
    if a < 0:
        raise DimensionError(f"alpha must be ≥ 0, got {alpha!r}.")
    if weight is not None:
        formulation = "weighted"
    if formulation not in FORMULATIONS:
        raise DimensionError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}.")
    if formulation == "weighted" and weight is None:
        raise DimensionError("formulation='weighted' needs a weight W.")
    g_fixed = None
    if gamma is not None:
        g_fixed = finite_scalar("gamma", gamma)
        if g_fixed <= 0:
            raise DimensionError(f"gamma must be > 0, got {gamma!r}.")
    floor = model.interpolation_bound
    a_l = model.A_d - ll @ model.C_d
    poles = observer_poles(model, ll)
    abscissa = float(np.max(poles.real))
    if not abscissa < -a:
        raise InfeasibleBoundError(
            f"A_d − L_d C_d has spectral abscissa {abscissa:.6g}, so no certificate with decay "
            f"α = {a:.6g} exists; use a stabilising gain or a smaller decay.",
            requested=math.inf if g_fixed is None else g_fixed,
            floor=floor,
        )
    fd = model.F_d
    if formulation == "weighted":
        aw, bw, cw, dw = weight_matrices(weight)
        nw = aw.shape[0]
        a_cl = np.block([[a_l, np.zeros((n, nw))], [bw @ fd, aw]])
        b_cl = np.vstack([ll, np.zeros((nw, 1))])
        c_cl = np.hstack([dw @ fd, cw])
        w_tuple: tuple[NDArray[np.float64], ...] | None = (aw, bw, cw, dw)
    else:
        nw = 0
        a_cl, b_cl, c_cl, w_tuple = a_l, ll, fd, None
    brl_a = a_cl + a * np.eye(n) if formulation == "shifted" else a_cl
    g0, _ = hinf_norm((brl_a, b_cl, c_cl, np.zeros((1, 1))))
    if g_fixed is not None and not g_fixed > g0:
        raise InfeasibleBoundError(
            f"γ = {g_fixed:.6g} is not above the H∞ norm {g0:.6g} of the "
            f"{'shifted ' if formulation == 'shifted' and a > 0 else ''}"
            f"{'W K_L' if formulation == 'weighted' else 'K_L'} of this gain (interpolation "
            f"bound {floor:.6g}); certify a larger γ.",
            requested=g_fixed,
            floor=floor,
        )
    omega_s = float(max(np.max(model.basis.frequencies), model.basis.fundamental))
    m = n + nw
    eps = GAIN_STRICTNESS * max(1.0, g0)
    asc = brl_a / omega_s
    bsc = b_cl / omega_s
    p = cp.Variable((m, m), symmetric=True)
    if g_fixed is None:
        g_var: Any = cp.Variable()
        t: Any = eps
        objective: Any = cp.Minimize(g_var)
        extra: list[Any] = []
    else:
        # at a fixed γ, centre P: maximise the common margin t ≥ ε with P bounded
        g_var = g_fixed
        t = cp.Variable()
        objective = cp.Maximize(t)
        extra = [t >= eps, p << P_BOUND * np.eye(m)]
    zero = np.zeros((1, 1))
    brl = cp.bmat(
        [
            [asc.T @ p + p @ asc, p @ bsc, c_cl.T],
            [bsc.T @ p, -g_var * np.eye(1), zero],
            [c_cl, zero, -g_var * np.eye(1)],
        ]
    )
    cons = [p >> t * np.eye(m), (brl + brl.T) / 2 << -t * np.eye(m + 2), *extra]
    if a > 0 and formulation != "shifted":
        al_sc = a_l / omega_s
        pd = p[:n, :n]
        dec = al_sc.T @ pd + pd @ al_sc + 2 * (a / omega_s) * pd
        cons.append((dec + dec.T) / 2 << -t * np.eye(n))
    prob = cp.Problem(objective, cons)
    try:
        prob.solve(solver=cp.CLARABEL, tol_feas=1e-8, tol_gap_abs=1e-8, tol_gap_rel=1e-8)
    except cp.SolverError as exc:
        raise SynthesisError(
            f"Clarabel failed on the analysis LMI ({exc}); try another formulation or "
            "rescale the plant.",
            status="solver_error",
        ) from exc
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise InfeasibleBoundError(
            f"the {formulation} analysis LMI is infeasible for this gain "
            f"(solver status {prob.status}); allow a larger γ or a smaller decay.",
            requested=math.inf if g_fixed is None else g_fixed,
            floor=floor,
        )
    if prob.status != cp.OPTIMAL or p.value is None:
        raise SynthesisError(
            f"the analysis LMI was not solved to optimality (status {prob.status}); the "
            "gain is not certified. Try formulation='unshifted', a smaller decay, or a "
            "better-scaled plant.",
            status=str(prob.status),
        )
    pv = np.asarray(p.value, dtype=float) / omega_s
    pv = (pv + pv.T) / 2.0
    g_out = g_fixed if g_fixed is not None else float(g_var.value) * (1.0 + GAMMA_BACKOFF)
    cert = Certificate.for_model(
        model,
        ll,
        gamma=g_out,
        alpha=a,
        formulation=formulation,
        P=pv,
        weight=w_tuple,
        method="certify_gain",
    ).seal()
    report = verify_certificate(cert)
    if not report.valid:
        raise SynthesisError(
            f"the solver's answer does not verify: {report.first_failure}. The gain is not "
            "certified; try a slightly larger gamma or another formulation.",
            status="uncertified",
        )
    return cert

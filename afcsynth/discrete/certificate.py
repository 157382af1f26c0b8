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

4. The plant as the user described it (``source``: tf, zpk, modes, ss, loop — stored
   with the certificate, or given by ``certify --spec``): P̄1(z_k) is evaluated from those
   numbers by a second route (:mod:`afcsynth.discrete.source_response`: mpmath
   realisation and matrix exponential, two precisions), and the LMI of step 2 is proved
   again with the data error of C_z widened by |P̄1,user(z_k) − p̂_k| + the estimate of
   the mpmath error. When it holds, the claim is about the user's plant; otherwise it is
   about the stored realisation only, and the report says by how much the two differ.

The ``controller`` block of a design file is arithmetic on the same data and is compared
with its recomputation, not proved.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from afcsynth._checks import as_matrix, readonly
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
from afcsynth.certificate.report import CertificateReport, FailureCode, invalid, refused
from afcsynth.errors import AfcsynthError, RangeError
from afcsynth.harmonics import HarmonicBasis
from afcsynth.lti.source import PlantSource
from afcsynth.reparam import harmonic_row

__all__ = [
    "DISCRETE_CERTIFICATE_KIND",
    "DiscreteCertificate",
    "DiscreteCertificateReport",
    "verify_discrete_certificate",
]

DISCRETE_CERTIFICATE_KIND = "afcsynth-discrete-certificate"

_FIELDS = ("A", "B", "C", "D", "period", "harmonics", "dc", "sample_time", "delay", "form",
           "L", "P", "gamma", "radius", "method")  # fmt: skip


@dataclass(frozen=True, eq=False)
class DiscreteCertificate:
    """The data that proves the discrete claim (module docstring).

    Attributes
    ----------
    A, B, C : ndarray
        The continuous plant's state space (n×n, n×1, 1×n).
    D : float
        Its feedthrough.
    period : float
        T of the harmonic basis.
    harmonics : tuple of int
        The harmonic set.
    dc : bool
        Whether the DC term is modelled.
    sample_time, delay : float
        T_s and τ in seconds.
    form : str
        ``"predictor"`` or ``"current"``.
    L : ndarray
        The predictor gain (n_d×1).
    P : ndarray
        The Lyapunov matrix (exactly symmetric).
    gamma : float
        The claimed bound on ‖K_L‖∞ (unit circle).
    radius : float
        The claimed bound ρ on the spectral radius of A_z − LC_z.
    method : str
        The producing method.
    sha256 : str or None
        Content hash (set by :meth:`to_dict`, checked when present).
    source : PlantSource or None
        The plant's u → y path as the user described it (None in files written before it
        was stored: the claim is then about the realisation unless a spec supplies it).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: float
    period: float
    harmonics: tuple[int, ...]
    dc: bool
    sample_time: float
    delay: float
    form: str
    L: NDArray[np.float64]
    P: NDArray[np.float64]
    gamma: float
    radius: float
    method: str = "hinf"
    sha256: str | None = None
    source: PlantSource | None = None

    @classmethod
    def for_model(
        cls, model: Any, L: ArrayLike, *, P: ArrayLike, gamma: float, radius: float
    ) -> DiscreteCertificate:
        """The certificate of gain ``L`` on a :class:`~afcsynth.discrete.DiscreteModel`.

        Parameters
        ----------
        model : DiscreteModel
            The sampled model.
        L : array_like
            The predictor gain.
        P : array_like
            The Lyapunov matrix (symmetrised here).
        gamma : float
            The bound γ.
        radius : float
            The decay radius ρ.
        """
        pl, b = model.plant, model.basis
        p = np.asarray(P, dtype=float)
        source = getattr(pl, "source", None)
        return cls(
            readonly(pl.A), readonly(pl.B), readonly(pl.C), float(pl.D), b.period, b.harmonics,
            b.dc, model.sample_time, model.delay, model.form,
            readonly(np.asarray(L, dtype=float).reshape(-1, 1)), readonly((p + p.T) / 2),
            float(gamma), float(radius),
            source=source if isinstance(source, PlantSource) else None,
        )  # fmt: skip

    def _content(self) -> dict[str, Any]:
        extra = {} if self.source is None else {"source": self.source.to_dict()}
        return {
            "A": self.A.tolist(), "B": self.B[:, 0].tolist(), "C": self.C[0].tolist(),
            "D": self.D, "period": self.period, "harmonics": list(self.harmonics),
            "dc": self.dc, "sample_time": self.sample_time, "delay": self.delay,
            "form": self.form, "L": self.L[:, 0].tolist(), "P": self.P.tolist(),
            "gamma": self.gamma, "radius": self.radius, "method": self.method, **extra,
        }  # fmt: skip

    def content_hash(self) -> str:
        """SHA-256 of the canonical JSON of the content (floats exact)."""
        text = json.dumps(self._content(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form with ``kind`` and the content hash."""
        return {"kind": DISCRETE_CERTIFICATE_KIND, **self._content(), "sha256": self.content_hash()}

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]) -> DiscreteCertificate:
        """Read :meth:`to_dict` back (the hash is kept for the check, not verified here).

        Parameters
        ----------
        doc : mapping
            The dictionary.
        """
        missing = [k for k in _FIELDS if k not in doc]
        if missing:
            raise KeyError(f"discrete certificate lacks {missing}")
        a = np.asarray(doc["A"], dtype=float)
        n = a.shape[0] if a.size else 0
        return cls(
            readonly(a.reshape(n, n)), readonly(np.asarray(doc["B"], float).reshape(n, 1)),
            readonly(np.asarray(doc["C"], float).reshape(1, n)), float(doc["D"]),
            float(doc["period"]), tuple(int(k) for k in doc["harmonics"]), bool(doc["dc"]),
            float(doc["sample_time"]), float(doc["delay"]), str(doc["form"]),
            readonly(np.asarray(doc["L"], float).reshape(-1, 1)),
            readonly(np.asarray(doc["P"], float)), float(doc["gamma"]), float(doc["radius"]),
            str(doc["method"]), None if doc.get("sha256") is None else str(doc["sha256"]),
            None if doc.get("source") is None else _read_source(doc["source"]),
        )  # fmt: skip

    def claim(self, about: str = "plant", source: PlantSource | None = None) -> str:
        """What the certificate proves, in words.

        Parameters
        ----------
        about : str
            Which plant was sampled: ``"plant"`` (unqualified), ``"source"`` (the plant as
            the user described it, named by its form) or ``"realisation"`` (the stored
            (A, B, C, D) only).
        source : PlantSource, optional
            The description named for ``"source"`` (default: :attr:`source`).
        """
        what = {
            "plant": "plant",
            "source": f"the plant as given ({_form_name(source or self.source)})",
            "realisation": "the stored realisation (A, B, C, D) of the plant",
        }[about]
        return (
            f"||K_L||inf < {self.gamma:.6g} on the unit circle and spectral radius of "
            f"A_z - L C_z < {self.radius:.6g}: discrete DOB-AFC ({self.form} form), {what} "
            f"sampled by zero-order hold at T_s = {self.sample_time:g} s with input delay "
            f"{self.delay:g} s"
        )


def _read_source(value: Any) -> PlantSource:
    if not isinstance(value, Mapping) or not isinstance(value.get("data"), Mapping):
        raise ValueError("source must be {'form': ..., 'data': {...}}")
    return PlantSource.from_dict(value)


def _form_name(source: PlantSource | None) -> str:
    if source is None:
        return "unknown form"
    if source.form == "loop":
        inner = "/".join(str(source.data[k]["form"]) for k in ("G", "C") if k in source.data)
        return f"loop G/(1 + CG), {inner}"
    return source.form


@dataclass(frozen=True)
class DiscreteCertificateReport(CertificateReport):
    """A :class:`~afcsynth.certificate.CertificateReport` whose ``decay`` is the radius ρ
    and whose summary states the discrete claim (unit circle, T_s, τ, form).

    ``about_source`` is True when the claim is proved about the plant as the user described
    it, False when only about the stored realisation (``source_note`` says by how much the
    two differ), None when no description was available."""

    about_source: bool | None = None
    source_note: str = ""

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
        """JSON-ready data, with ``about_source`` and ``source_note``."""
        return {**super().to_dict(), "about_source": self.about_source,
                "source_note": self.source_note}  # fmt: skip


def _lmi(
    p: NDArray[Any], ll: NDArray[Any], a_z: NDArray[np.float64], c_z: NDArray[np.float64],
    e_c: NDArray[np.float64], f: NDArray[np.float64], gamma: float, rho: float, arith: Any,
) -> tuple[NDArray[Any], NDArray[np.float64]]:  # fmt: skip
    """The BRL matrix of :mod:`afcsynth.discrete.hinf` in ``arith`` and its entrywise error."""
    dt, u = arith.dtype, arith.u
    n = p.shape[0]
    pe, le = p.astype(dt), ll.astype(dt)
    ae, ce, fe = a_z.astype(dt), c_z.astype(dt), f.astype(dt)
    r_a, r_f = 2.0 * U * np.abs(a_z), 2.0 * U * np.abs(f)  # correctly rounded data
    v, g_v = accurate_matvec(pe, le, arith)
    pa = pe @ ae
    vc = v @ ce
    s = pa - vc
    abs_p = absf(pe)
    g_s = (
        gam(n, u) * (abs_p @ np.abs(a_z)) + abs_p @ r_a  # PA_z: rounding and data
        + u * absf(vc) + g_v @ (np.abs(c_z) + e_c) + absf(v) @ e_c  # (PL)C_z
        + u * absf(s)
    )  # fmt: skip
    rd = dt(rho)
    top, yv = s / rd, v / rd
    g_top = g_s / rho * (1.0 + 2.0 * U) + u * absf(top)
    g_y = g_v / rho * (1.0 + 2.0 * U) + u * absf(yv)
    m = 2 * n + 2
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


def _prove(name: str, mat: NDArray[Any], err: NDArray[np.float64], arith: Any) -> PDProof:
    _, ms, e = scaled(name, mat, err)
    return prove_pd(ms, e, arith)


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
    for arith in (DOUBLE, EXTENDED) if HAS_EXTENDED else (DOUBLE,):
        proofs["P"] = _prove("P", p.astype(arith.dtype), np.zeros(p.shape), arith)
        mat, err = _lmi(p, ll, a_z, c_z, e_c, f, cert.gamma, cert.radius, arith)
        proofs["LMI"] = _prove("LMI", mat, err, arith)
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
    return fails, margins, ctx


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
    for arith in (DOUBLE, EXTENDED) if HAS_EXTENDED else (DOUBLE,):
        mat, err = _lmi(ctx["p"], ctx["L"], ctx["A_z"], c_z, e_c, ctx["F"], cert.gamma,
                        cert.radius, arith)  # fmt: skip
        if _prove("LMI", mat, err, arith).proven:
            proven = True
            break
    margins["source_proven"] = float(proven)
    k = int(np.argmax(rel))
    order = basis.orders[k]
    note = (f"the stored realisation differs from the plant as given ({_form_name(source)}) "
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
    )
    if gain is not None:
        g = np.asarray(gain, dtype=float).reshape(-1, 1)
        if g.shape != cert.L.shape or not np.array_equal(g, cert.L):
            return refused(report, FailureCode.GAIN_MISMATCH,
                           "the design's L differs from the gain in its certificate")  # fmt: skip
    return report

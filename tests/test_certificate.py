"""Tests of afcsynth.certificate (Certificate JSON, verify_certificate) and its producer
afcsynth.synthesis.certify_gain.

The verifier is tested against independent floating-point checks (eigenvalues of the LMI,
H∞ norms on dense grids), against tampering, malformed data, and at 401 states.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time

import numpy as np
import pytest
import scipy.linalg as sl
from benchmark_plants import HDD_GAIN, HDD_HZ, HDD_KP, HDD_ZETA, hdd_matrices

import afcsynth as afc
from afcsynth import _rigorous as rig
from afcsynth.certificate import (
    Certificate,
    FailureCode,
    verify_certificate,
    verify_certificate_file,
    verify_certificate_json,
)
from afcsynth.certificate.response import cd_error
from afcsynth.errors import (
    DimensionError,
    InfeasibleBoundError,
    RangeError,
    SpecError,
    UnstablePlantError,
)
from afcsynth.norms import hinf_norm, sigma_max
from afcsynth.synthesis.certify import certify_gain

P1_NMP = ([1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0])
L_PLACE = np.array([-1.7453, -3.5941, 0.5483, -3.8680, 0.5144, -3.3161, -0.9722])[:, None]


@pytest.fixture(scope="module")
def model3() -> afc.DisturbanceModel:
    """Example 4.3: P1 = (s+6)(s−4)/((s+2)(s+3)(s+4)), T = 10 s, N = 3, DC."""
    return afc.reparameterize(afc.Plant.from_tf(P1_NMP), afc.HarmonicBasis(10.0, 3))


@pytest.fixture(scope="module")
def cert43(model3: afc.DisturbanceModel) -> Certificate:
    """certify_gain on the thesis's placement gain of Example 4.3 (case 2)."""
    cert = certify_gain(model3, L_PLACE)
    assert cert is not None
    return cert


def _certify(*args: object, **kwargs: object) -> Certificate:
    cert = certify_gain(*args, raise_on_failure=True, **kwargs)  # type: ignore[arg-type]
    assert cert is not None
    return cert


def _k_l(model: afc.DisturbanceModel, ll: np.ndarray) -> tuple:
    return (model.A_d - ll @ model.C_d, ll, model.F_d, 0.0)


def _lmi_eigs(cert: Certificate) -> tuple[float, float, float]:
    """Independent plain floating check: λ_min(P), λ_max(BRL), ‖K_L‖∞ (shifted, 1 block)."""
    model = afc.reparameterize(
        afc.Plant(cert.A, cert.B, cert.C, D=cert.D),
        afc.HarmonicBasis(cert.period, cert.harmonics, cert.dc),
    )
    a = model.A_d - cert.L @ model.C_d + cert.alpha * np.eye(model.size)
    p = cert.P
    m = np.block(
        [
            [a.T @ p + p @ a, p @ cert.L, model.F_d.T],
            [cert.L.T @ p, -cert.gamma * np.eye(1), np.zeros((1, 1))],
            [model.F_d, np.zeros((1, 1)), -cert.gamma * np.eye(1)],
        ]
    )
    m = (m + m.T) / 2
    norm = hinf_norm(_k_l(model, cert.L))[0]
    return float(np.linalg.eigvalsh((p + p.T) / 2)[0]), float(np.linalg.eigvalsh(m)[-1]), norm


# ---------------------------------------------------------------------- certify_gain
def test_example_4_3_placement_gain_certified(
    model3: afc.DisturbanceModel, cert43: Certificate
) -> None:
    report = verify_certificate(cert43)
    assert report.success, report.failures
    assert report.first_failure is None
    true_norm, _ = hinf_norm(_k_l(model3, L_PLACE))
    dense = float(np.max(sigma_max(_k_l(model3, L_PLACE), np.linspace(0, 20, 400001))))
    assert true_norm == pytest.approx(dense, rel=1e-8)
    assert true_norm == pytest.approx(4.10114, abs=1e-5)
    # γ just above the true norm: the LMI optimum backed off by 1e-6
    assert cert43.gamma > true_norm
    assert cert43.gamma / true_norm - 1 < 1e-5
    assert report.bound == cert43.gamma
    assert report.decay == 0.0
    assert report.margins["lambda_max_lmi_upper"] < 0 < report.margins["lambda_min_P_lower"]
    assert report.margins["hinf_norm"] == pytest.approx(true_norm, rel=1e-8)
    lam_p, lam_m, _ = _lmi_eigs(cert43)
    assert report.margins["lambda_min_P_lower"] <= lam_p
    assert report.margins["lambda_max_lmi_upper"] >= lam_m
    assert cert43.sha256 == cert43.content_hash()
    assert "Cholesky" in report.proof


@pytest.mark.parametrize(
    "kwargs",
    [
        {"formulation": "unshifted"},
        {"alpha": 0.3},
        {"alpha": 0.3, "formulation": "unshifted"},
        {"gamma": 5.0},
        {"weight": ([0.5], [1.0, 1.0])},
        {"weight": ([0.5], [1.0, 1.0]), "alpha": 0.2},
    ],
    ids=str,
)
def test_certify_gain_formulations(model3: afc.DisturbanceModel, kwargs: dict) -> None:
    cert = _certify(model3, L_PLACE, **kwargs)
    report = verify_certificate(cert)
    assert report.success, report.failures
    norm = hinf_norm(_k_l(model3, L_PLACE))[0]
    if "weight" in kwargs:
        assert cert.formulation == "weighted"
        w = np.geomspace(1e-3, 100, 200001)
        wk = sigma_max(_k_l(model3, L_PLACE), w) * 0.5 / np.abs(1j * w + 1)
        assert cert.gamma > np.max(wk)
    else:
        assert cert.gamma > norm
    if kwargs.get("alpha"):
        assert report.decay == kwargs["alpha"]
        assert report.margins["spectral_abscissa"] < -kwargs["alpha"]
    if kwargs.get("gamma"):
        assert cert.gamma == kwargs["gamma"]


def test_shifted_is_more_conservative(model3: afc.DisturbanceModel) -> None:
    """For the same decay the shifted optimum is never below the unshifted one, and it
    bounds the shifted system ‖K_L(s − α)‖∞."""
    shifted = _certify(model3, L_PLACE, alpha=0.3)
    unshifted = _certify(model3, L_PLACE, alpha=0.3, formulation="unshifted")
    assert shifted.gamma >= unshifted.gamma
    a_l = model3.A_d - L_PLACE @ model3.C_d
    s_norm = hinf_norm((a_l + 0.3 * np.eye(7), L_PLACE, model3.F_d, 0.0))[0]
    assert shifted.gamma == pytest.approx(s_norm, rel=1e-4)
    assert shifted.gamma > s_norm


def test_certify_gain_errors(model3: afc.DisturbanceModel) -> None:
    norm = hinf_norm(_k_l(model3, L_PLACE))[0]
    impossible = [
        ({"L": L_PLACE, "gamma": 0.99 * norm}, "not above"),
        ({"L": -0.5 * model3.C_d.T}, "spectral abscissa"),
        ({"L": L_PLACE, "alpha": 0.7}, "decay"),  # the poles sit at Re = −0.628
    ]
    for kwargs, match in impossible:
        gain = kwargs.pop("L")
        assert certify_gain(model3, gain, **kwargs) is None  # the default: None
        with pytest.raises(InfeasibleBoundError, match=match):
            certify_gain(model3, gain, raise_on_failure=True, **kwargs)
    # invalid input always raises
    with pytest.raises(RangeError, match="weight"):
        certify_gain(model3, L_PLACE, formulation="weighted")
    with pytest.raises(RangeError):
        certify_gain(model3, L_PLACE, formulation="other")  # type: ignore[arg-type]
    with pytest.raises(UnstablePlantError):
        certify_gain(model3, L_PLACE, weight=([1.0], [1.0, -2.0]))
    with pytest.raises(DimensionError):
        certify_gain(model3, np.ones(3))


def test_certify_gradient_gain(model3: afc.DisturbanceModel) -> None:
    """The gradient gain L_d = γC_dᵀ (Example 4.3, case 1) certified without a decay."""
    ll = 0.496 * model3.C_d.T
    cert = _certify(model3, ll, formulation="unshifted")
    assert verify_certificate(cert).success
    assert cert.gamma > hinf_norm(_k_l(model3, ll))[0]


# ---------------------------------------------------------------------- tampering
def test_tampering_a_sealed_certificate_fails(cert43: Certificate) -> None:
    p = cert43.P.copy()
    p[0, 0] *= 1 + 1e-3
    ll = cert43.L.copy()
    ll[3, 0] *= 1 - 1e-3
    a = cert43.A.copy()
    a[1, 0] *= 1 + 1e-3
    edits = {
        "P": {"P": p},
        "L": {"L": ll},
        "gamma": {"gamma": cert43.gamma * 0.99},
        "plant": {"A": a},
        "gamma_up": {"gamma": cert43.gamma * 1.01},  # a true claim, but not the sealed one
    }
    for what, change in edits.items():
        report = verify_certificate(dataclasses.replace(cert43, **change))
        assert not report.success, what
        assert report.first_failure is not None
        assert report.first_failure.startswith("content hash mismatch"), what


def _forge(cert: Certificate, **change: object) -> Certificate:
    """An edit whose hash is recomputed: only the mathematics can catch it."""
    return dataclasses.replace(cert, sha256=None, **change).seal()


def test_forged_edits_are_caught_by_the_mathematics(cert43: Certificate) -> None:
    p = cert43.P.copy()
    p[0, 0] *= 1 + 1e-3
    r = verify_certificate(_forge(cert43, P=p))
    assert not r.success and any("LMI not negative definite" in f for f in r.failures)

    ll = cert43.L.copy()
    ll[0, 0] *= 1 + 1e-3
    r = verify_certificate(_forge(cert43, L=ll))
    assert not r.success and any("LMI not negative definite" in f for f in r.failures)

    r = verify_certificate(_forge(cert43, gamma=cert43.gamma * 0.99))
    assert r.first_failure is not None
    assert r.first_failure.startswith("claimed gamma 4.06013 is below the H∞ norm 4.10114")
    assert any("LMI not negative definite" in f for f in r.failures)

    a = cert43.A.copy()
    a[2, 0] *= 1 + 1e-3
    # the claim is about the plant the user gave (its tf): an edited realisation no longer
    # reproduces it, and the check says so before any LMI
    r = verify_certificate(_forge(cert43, A=a))
    assert not r.success and FailureCode.SOURCE_MISMATCH in r.failure_codes
    # the edited matrices as the plant itself (no separate description): C_d changes and
    # the mathematics catches it
    r = verify_certificate(_forge(cert43, A=a, source=None))
    assert not r.success and any("LMI not negative definite" in f for f in r.failures)

    r = verify_certificate(_forge(cert43, D=1e-3))
    assert not r.success

    q = cert43.P.copy()
    q[1, 2] *= 1 + 1e-3  # one triangle only
    r = verify_certificate(_forge(cert43, P=q))
    assert not r.success and any(f.startswith("P is not symmetric") for f in r.failures)


def test_verdict_agrees_with_independent_check(cert43: Certificate) -> None:
    """Every single-entry ±1e-3 relative edit of L and (symmetrically) of P, forged with a
    fresh hash. Soundness: whatever the verifier accepts passes a plain eigenvalue and
    H∞ check; whatever plainly fails is rejected. (Most edits break the proof; the few
    that do not are genuine proofs of the bound for the edited numbers.)"""
    caught = 0
    n = cert43.L.shape[0]
    edits: list[dict] = []
    for i in range(n):
        for s in (1 + 1e-3, 1 - 1e-3):
            ll = cert43.L.copy()
            ll[i, 0] *= s
            edits.append({"L": ll})
            for j in range(i, n):
                p = cert43.P.copy()
                p[i, j] *= s
                p[j, i] = p[i, j]
                edits.append({"P": p})
    mathematical = {
        FailureCode.UNSTABLE,
        FailureCode.GAMMA_BELOW_NORM,
        FailureCode.SHIFTED_CLAIM,
        FailureCode.INDEFINITE,
        FailureCode.ROUNDING,
    }
    for change in edits:
        forged = _forge(cert43, **change)
        report = verify_certificate(forged)
        lam_p, lam_m, norm = _lmi_eigs(forged)
        caught += not report.success
        if report.success:
            assert lam_p > 0 and lam_m < 0 and norm < forged.gamma
            assert report.bound == forged.gamma and not report.failure_codes
        else:  # the fresh hash passes: only a mathematical condition can have failed
            assert report.failure in mathematical, report.failures
            assert len(report.failure_codes) == len(report.failures)
        if lam_m > 1e-12 or norm >= forged.gamma or lam_p <= 0:
            assert not report.success
    assert caught >= 60


# ---------------------------------------------------------------------- JSON
def test_json_round_trip_is_exact(cert43: Certificate) -> None:
    text = cert43.to_json()
    back, stored = Certificate.from_json(text)
    assert stored == cert43.content_hash() == back.sha256
    for name in ("A", "B", "C", "L", "P"):
        np.testing.assert_array_equal(getattr(back, name), getattr(cert43, name))
        assert np.array_equal(getattr(back, name), getattr(cert43, name))
    for name in ("D", "period", "gamma", "alpha", "harmonics", "dc", "formulation", "method"):
        assert getattr(back, name) == getattr(cert43, name)
    assert back.content_hash() == cert43.content_hash()
    assert verify_certificate_json(text).success
    w = _certify(cert43_model(cert43), cert43.L, weight=([0.5], [1.0, 1.0]))
    back_w, _ = Certificate.from_json(w.to_json())
    assert back_w.weight is not None and w.weight is not None
    for x, y in zip(back_w.weight, w.weight, strict=True):
        assert np.array_equal(x, y)
    assert verify_certificate_json(w.to_json()).success
    # a static weight (no weight states) keeps its empty shapes through JSON
    s = _certify(cert43_model(cert43), cert43.L, weight=([0.2], [1.0]))
    back_s, _ = Certificate.from_json(s.to_json())
    assert s.weight is not None and back_s.weight is not None
    assert [x.shape for x in back_s.weight] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert verify_certificate_json(s.to_json()).success
    assert s.gamma == pytest.approx(
        0.2 * hinf_norm(_k_l(cert43_model(cert43), cert43.L))[0], rel=1e-5
    )


def cert43_model(cert: Certificate) -> afc.DisturbanceModel:
    return afc.reparameterize(
        afc.Plant(cert.A, cert.B, cert.C, D=cert.D),
        afc.HarmonicBasis(cert.period, cert.harmonics, cert.dc),
    )


def test_json_tampering(cert43: Certificate) -> None:
    doc = json.loads(cert43.to_json())
    doc["P"][2][2] *= 1 + 1e-3
    report = verify_certificate_json(json.dumps(doc))
    assert not report.success
    assert report.first_failure is not None
    assert report.first_failure.startswith("content hash mismatch")
    doc = json.loads(cert43.to_json())
    doc["gamma"] *= 0.99
    report = verify_certificate_json(json.dumps(doc))
    assert report.first_failure.startswith("content hash mismatch")
    assert any("below the H∞ norm" in f for f in report.failures)
    doc = json.loads(cert43.to_json())
    del doc["sha256"]
    report = verify_certificate_json(json.dumps(doc))
    assert (
        not report.success and report.first_failure == "no sha256 content hash stored in the file"
    )


@pytest.mark.parametrize(
    "text", ["not json", "[]", '{"kind": "afcsynth-certificate"}', '{"plant": 3}']
)
def test_unreadable_json_is_reported(text: str) -> None:
    report = verify_certificate_json(text)
    assert not report.success and not report.readable
    assert report.first_failure is not None and report.first_failure.startswith("unreadable")
    with pytest.raises(SpecError):
        verify_certificate_file(text)


def test_verify_certificate_file(cert43: Certificate) -> None:
    from afcsynth.synthesis import Diagnostics, GainDesign, Status

    assert verify_certificate_file(cert43.to_json()).success
    model = cert43_model(cert43)
    design = GainDesign(model, cert43.L, "place", {}, Diagnostics(Status.OPTIMAL), cert43)
    assert verify_certificate_file(design.to_json()).success
    doc = design.to_dict()
    doc["L"][0] *= 1 + 1e-3  # a design whose gain is not the certified one
    report = verify_certificate_file(json.dumps(doc))
    assert report.first_failure == "the design's L_d differs from the gain in its certificate"
    bare = GainDesign(model, cert43.L, "place", {}, Diagnostics(Status.OPTIMAL), None)
    report = verify_certificate_file(bare.to_json())
    assert not report.success and report.readable
    summary = report.to_dict()
    json.dumps(summary, allow_nan=False)
    assert summary["success"] is False and summary["bound"] is None
    assert report.failure is FailureCode.NO_CERTIFICATE
    assert report.summary().startswith("INVALID: no certificate")


# ---------------------------------------------------------------------- malformed input
@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ({"L": np.ones((3, 1))}, "malformed certificate: L must have shape"),
        ({"P": np.full((7, 7), np.nan)}, "malformed certificate: P contains NaN"),
        ({"formulation": "other"}, "malformed certificate: formulation"),
        ({"gamma": -1.0}, "malformed certificate: gamma must be > 0"),
        ({"gamma": math.inf}, "malformed certificate: gamma must be finite"),
        ({"alpha": -0.1}, "malformed certificate: alpha"),
        ({"formulation": "weighted"}, "malformed certificate: a weighted certificate"),
        ({"period": -1.0}, "malformed certificate: period"),
        ({"A": np.diag([1.0, -2.0, -3.0])}, "malformed certificate: the re-parameterisation"),
        ({"schema_version": 7}, "malformed certificate: schema_version 7"),
    ],
    ids=lambda x: str(x)[:30],
)
def test_malformed_certificates_do_not_raise(
    cert43: Certificate, change: dict, reason: str
) -> None:
    report = verify_certificate(dataclasses.replace(cert43, sha256=None, **change))
    assert not report.success
    assert report.bound == math.inf
    assert report.first_failure is not None and report.first_failure.startswith(reason), (
        report.first_failure
    )


def test_not_a_certificate() -> None:
    report = verify_certificate({"gamma": 1.0})
    assert not report.success and not report.readable


def test_unstable_gain_and_wrong_decay(cert43: Certificate, model3: afc.DisturbanceModel) -> None:
    report = verify_certificate(_forge(cert43, L=-cert43.L))
    assert report.first_failure is not None
    assert report.first_failure.startswith("gain does not stabilise")
    report = verify_certificate(_forge(cert43, alpha=0.7))
    assert report.first_failure is not None
    assert report.first_failure.startswith("claimed decay α = 0.7 is not met")


# ---------------------------------------------------------------------- the PD proof
def test_prove_pd_is_sound_and_tight() -> None:
    rng = np.random.default_rng(0)
    q, _ = np.linalg.qr(rng.standard_normal((60, 60)))
    lam = np.geomspace(1e-6, 1e3, 60)
    a = (q * lam) @ q.T
    a = (a + a.T) / 2
    proof = rig.prove_pd(a, 0.0)
    exact_min = float(np.linalg.eigvalsh(a)[0])
    assert proof.proven
    assert 0.5 * exact_min < proof.lower <= exact_min
    # a margin far below the rounding level cannot be proved, in either sign
    for tiny in (1e-18, -1e-18):
        assert not rig.prove_pd(np.diag([1.0, tiny]), 0.0).proven
    assert not rig.prove_pd(np.diag([1.0, 1e-3]), 1e-2).proven  # the formation error wins
    assert rig.prove_pd(np.diag([1.0, 1e-3]), 1e-4).proven


@pytest.mark.skipif(not rig.HAS_EXTENDED, reason="numpy longdouble is plain double here")
def test_extended_precision_fallback() -> None:
    a = np.diag([1.0, 1.0, 1e-17])
    assert not rig.prove_pd(a, 0.0, rig.DOUBLE).proven
    proof = rig.prove_pd(a, 0.0, rig.EXTENDED)
    assert proof.proven and 0 < proof.lower <= 1e-17


def test_cd_error_bound_is_tight_and_covers_the_error(model3: afc.DisturbanceModel) -> None:
    """The a posteriori bound on |P̄1(jω_k) − p̂_k| vs the closed-form value in extended
    precision (the factored transfer function, a different formula)."""
    bound = cd_error(model3)
    s = 1j * np.asarray(model3.basis.frequencies, dtype=np.longdouble)
    ref = (s + 6) * (s - 4) / ((s + 2) * (s + 3) * (s + 4))
    err = np.abs(ref - model3.p1.astype(np.clongdouble)).astype(float)
    e = np.concatenate([[bound[0, 0]], bound[0, 1::2]])
    assert np.all(err <= e)
    assert np.max(e) < 1e-14


# ---------------------------------------------------------------------- 401 states
def _closed_form_certificate(
    model: afc.DisturbanceModel, alpha: float
) -> tuple[Certificate, float]:
    """A shifted certificate without an SDP solver: with A_α = A_d + αI (antistable),
    X_C, X_F solve A_αᵀX + XA_α = C_dᵀC_d, F_dᵀF_d; P = γX_C − X_F/γ − εI ≻ 0 for
    γ > √λ_max(X_F, X_C), and L_d = γP⁻¹C_dᵀ makes the shifted BRL hold with margin
    (completing the square: the Schur complement is −εI·2α)."""
    n = model.size
    a_alpha = model.A_d + alpha * np.eye(n)
    xc = sl.solve_continuous_lyapunov(a_alpha.T, model.C_d.T @ model.C_d)
    xf = sl.solve_continuous_lyapunov(a_alpha.T, model.F_d.T @ model.F_d)
    xc, xf = (xc + xc.T) / 2, (xf + xf.T) / 2
    gamma = 1.05 * math.sqrt(sl.eigh(xf, xc, eigvals_only=True)[-1])
    p = gamma * xc - xf / gamma
    p = p - 0.5 * np.linalg.eigvalsh(p)[0] * np.eye(n)
    p = (p + p.T) / 2
    gain = gamma * np.linalg.solve(p, model.C_d.T)
    plant = model.plant
    cert = Certificate(
        A=plant.A,
        B=plant.B,
        C=plant.C,
        D=plant.D,
        period=model.basis.period,
        harmonics=model.basis.harmonics,
        dc=model.basis.dc,
        L=gain,
        gamma=gamma,
        alpha=alpha,
        formulation="shifted",
        P=p,
        method="closed form (test)",
    ).seal()
    return cert, gamma


def test_401_state_certificate_verifies_in_seconds() -> None:
    """N = 200 harmonics on Example 4.3's plant: a 403×403 LMI."""
    model = afc.reparameterize(afc.Plant.from_tf(P1_NMP), afc.HarmonicBasis(10.0, 200))
    assert model.size == 401
    cert, gamma = _closed_form_certificate(model, alpha=0.05)
    start = time.perf_counter()
    report = verify_certificate(cert)
    elapsed = time.perf_counter() - start
    assert report.success, report.failures
    # about 1.5 s on an idle two-core machine; generous for a loaded one
    assert elapsed < 15.0
    assert report.margins["lambda_max_lmi_upper"] < 0
    # above HAMILTONIAN_MAX_STATES the cross-check is the O(n)-per-frequency grid; the
    # eigenvalue and Hamiltonian cross-checks still run when asked for (full_norm=True)
    full = verify_certificate(cert, full_norm=True)
    assert full.success, full.failures
    assert full.margins["spectral_abscissa"] < -0.05
    assert math.isnan(report.margins["spectral_abscissa"])
    # the bound must exceed the interpolation bound |K_L(jω_k)| = 1/|P̄1(jω_k)|
    for rep in (report, full):
        assert rep.margins["hinf_lower_bound"] >= model.interpolation_bound * (1 - 1e-9)
        assert gamma > rep.margins["hinf_lower_bound"]
    # the grid sees the peak the Hamiltonian test and hinf_norm find, to 1e-3 relative
    assert report.margins["hinf_lower_bound"] == pytest.approx(full.margins["hinf_norm"], rel=1e-3)
    # and the same certificate with γ lowered below σ_max(K_L(jω)) at the largest harmonic
    low = 0.999 * model.interpolation_bound
    forged = verify_certificate(_forge(cert, gamma=low))
    assert not forged.success
    assert forged.first_failure is not None and "below the H∞ norm" in forged.first_failure


# ------------------------------------------------------------------ real plants (issue 14)
HDD_DECAY = 2 * np.pi * 5


def _hdd_companion() -> tuple[afc.Plant, dict[str, list[float]]]:
    """The same plant realised by hand in companion form from the multiplied-out num/den."""
    # num/den multiplied out from the modal sum: Σ g_i Π_{j≠i}(s² + 2ζ_jω_j s + ω_j²)
    w = 2 * np.pi * HDD_HZ
    quads = [np.array([1.0, 2 * z * wi, wi * wi]) for wi, z in zip(w, HDD_ZETA, strict=True)]
    num = np.zeros(2 * len(quads) - 1)
    for i, g in enumerate(HDD_KP * HDD_GAIN):
        term = np.array([g])
        for j, q in enumerate(quads):
            if j != i:
                term = np.polymul(term, q)
        num = np.polyadd(num, term)
    den = np.array([1.0])
    for q in quads:
        den = np.polymul(den, q)
    n = den.size - 1
    num = np.concatenate([np.zeros(n - num.size + 1), num])[1:]  # strictly proper, length n
    a_c = np.zeros((n, n))
    a_c[0, :] = -den[1:]
    a_c[1:, :-1] = np.eye(n - 1)
    b_c = np.zeros((n, 1))
    b_c[0, 0] = 1.0
    return afc.Plant(a_c, b_c, num.reshape(1, -1)), {"num": num.tolist(), "den": den.tolist()}


def _independent_gamma_star(model: afc.DisturbanceModel, alpha: float) -> float:
    """γ*(α)² = λ_max(X_F, X_C), X solved by Bartels–Stewart (scipy), not the modal form."""
    a_al = model.A_d + alpha * np.eye(model.size)
    xc = sl.solve_continuous_lyapunov(a_al.T, model.C_d.T @ model.C_d)
    xf = sl.solve_continuous_lyapunov(a_al.T, model.F_d.T @ model.F_d)
    return float(np.sqrt(sl.eigh((xf + xf.T) / 2, (xc + xc.T) / 2, eigvals_only=True)[-1]))


def _hdd_basis() -> afc.HarmonicBasis:
    return afc.HarmonicBasis(1.0 / 120.0, 3, dc=False)


def test_disk_drive_modal_certifies_with_the_gramian_infimum() -> None:
    a, b, c = hdd_matrices()
    model = afc.reparameterize(afc.Plant(a, b, c), _hdd_basis())
    s = 1j * model.basis.frequencies
    w = 2 * np.pi * HDD_HZ
    direct = sum(
        HDD_KP * g / (s * s + 2 * z * wi * s + wi * wi)
        for wi, z, g in zip(w, HDD_ZETA, HDD_GAIN, strict=True)
    )
    assert np.allclose(model.p1, direct, rtol=1e-12, atol=0.0)
    # CPU seconds, not wall: the limits are about this code, not the machine's other load
    start = time.process_time()
    design = afc.synthesis.hinf_fast(model, decay=HDD_DECAY)
    report = verify_certificate(design.certificate)
    assert time.process_time() - start < 2.0
    assert report.success, report.first_failure
    star = _independent_gamma_star(model, HDD_DECAY)
    assert design.diagnostics.extra["gamma_inf"] == pytest.approx(star, rel=1e-8)
    assert report.margins["p1_relative_error_bound"] < 1e-12
    start = time.process_time()
    d = afc.synthesis.hinf(model, decay=HDD_DECAY)
    assert d.certified and time.process_time() - start < 2.0
    # hinf's bound is the closed-form infimum (polished), backed off: same as hinf_fast
    assert d.certificate.gamma == pytest.approx(design.certificate.gamma, rel=1e-9)
    start = time.process_time()
    d = afc.synthesis.refine(model, beta=1.0 / (2.0 * model.interpolation_bound), max_rounds=2)
    assert d.certified, d.diagnostics.message
    assert time.process_time() - start < 3.0


def test_disk_drive_companion_form_certifies_about_the_users_tf() -> None:
    from afcsynth.lti.source import PlantSource

    plant, tf = _hdd_companion()
    assert np.max(np.abs(plant.A)) > 1e60  # the denominator's coefficients
    object.__setattr__(plant, "_source", PlantSource("tf", tf))  # as Plant.from_tf records it
    model = afc.reparameterize(plant, _hdd_basis())
    a, b, c = hdd_matrices()
    modal = afc.reparameterize(afc.Plant(a, b, c), _hdd_basis())
    assert np.allclose(model.C_d, modal.C_d, rtol=1e-10, atol=0.0)
    design = afc.synthesis.hinf_fast(model, decay=HDD_DECAY)
    cert = design.certificate
    assert cert is not None and cert.source is not None and cert.source.form == "tf"
    report = verify_certificate(cert)
    assert report.success, report.first_failure
    assert report.margins["p1_relative_error_bound"] < 1e-12  # Horner in extended precision
    star = _independent_gamma_star(modal, HDD_DECAY)
    assert design.diagnostics.extra["gamma_inf"] == pytest.approx(star, rel=1e-8)
    # the claim is the user's: JSON keeps the source, schema 2, and reads back exactly
    again, stored = Certificate.from_json(cert.to_json())
    assert stored is not None and again.source == cert.source and again.schema_version == 2
    assert verify_certificate_json(cert.to_json()).success
    # a realisation that does not match the description is refused, with its code
    twice = PlantSource("tf", {**tf, "num": [2 * x for x in tf["num"]]})
    bad = dataclasses.replace(cert, source=twice, sha256=None)
    rep = verify_certificate(bad)
    assert not rep.success and FailureCode.SOURCE_MISMATCH in rep.failure_codes


def test_schema_1_certificates_are_still_read(cert43: Certificate) -> None:
    doc = cert43.data()
    doc["schema_version"] = 1
    doc["sha256"] = __import__("afcsynth.certificate.data", fromlist=["_hash"])._hash(doc)
    report = verify_certificate_json(json.dumps(doc))
    assert report.success, report.first_failure


def test_an_ill_conditioned_plant_is_named_not_an_infinite_bound(cert43: Certificate) -> None:
    from afcsynth.lti.source import PlantSource

    # the plant as "given": an integrator at the DC harmonic — its value cannot be bounded
    src = PlantSource("tf", {"num": [1.0], "den": [1.0, 0.0]})
    bad = dataclasses.replace(cert43, source=src, sha256=None)
    report = verify_certificate(bad)
    assert not report.success
    assert report.failure_codes[0] is FailureCode.ILL_CONDITIONED
    assert "give the plant as modes" in report.first_failure
    assert "inf" not in report.first_failure.replace("infinite", "")

"""The weighted claim ‖W K_L‖∞ < γ_W and the z-plane disk, stored in the discrete
certificate and re-proved from the file (issue 17, items 3–4).

The model is the disk drive of ``hdd_sampled`` (T_s = 37.9 µs, τ = 10 µs) with harmonics
1–3 of 120 Hz. Independent numbers: |W K_L| by direct evaluation of the two transfer
functions on 40 001 points of the upper unit circle (python-control, not the cascade
realisation the proof uses), and the pole distance from the eigenvalues of the model that
``from_json`` rebuilds from the stored continuous plant.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import control
import numpy as np
import pytest

import afcsynth as afc
from afcsynth.certificate.document import seal_document
from afcsynth.certificate.report import FailureCode
from afcsynth.discrete import dhinf, discretize
from afcsynth.discrete.certificate import DiscreteCertificate, WeightedClaim
from afcsynth.discrete.result import DiscreteGainDesign
from afcsynth.discrete.verify import verify_discrete_file
from afcsynth.harmonics import HarmonicBasis

HDD = Path(__file__).resolve().parents[1] / "afcsynth" / "examples" / "hdd_sampled.toml"
TS, TAU = 37.9e-6, 10e-6
DISK = (0.5, 0.49)


@pytest.fixture(scope="module")
def hdd3() -> Any:
    p = afc.load_spec(HDD).stable_plant
    basis = HarmonicBasis(1 / 120.0, (1, 2, 3), False)
    return discretize(p, basis, sample_time=TS, delay=TAU)


@pytest.fixture(scope="module")
def weight() -> Any:
    # 2 at z = −1 (high frequency), 0.02 at the harmonics (z ≈ 1): tighter than the product
    return control.tf([1.0, -0.98], [1.0, 0.0], TS)


@pytest.fixture(scope="module")
def weighted(hdd3: Any, weight: Any) -> DiscreteGainDesign:
    return dhinf(hdd3, weight=weight)


@pytest.fixture(scope="module")
def disked(hdd3: Any) -> DiscreteGainDesign:
    return dhinf(hdd3, disk=DISK)


def _edit(text: str, change: Any) -> str:
    """The file with ``change`` applied to its certificate, resealed (certificate hash and
    document hash), so only the proof can object."""
    doc = json.loads(text)
    change(doc["certificate"])
    doc["certificate"] = DiscreteCertificate.from_dict(doc["certificate"]).to_dict()
    return seal_document(doc)


def _dense_weighted(design: DiscreteGainDesign, weight: Any) -> float:
    z = np.exp(1j * np.linspace(0.0, np.pi, 40001))
    k = design.K_L
    return float(np.max(np.abs(weight(z) * k(z))))  # type: ignore[operator]


def test_weighted_claim_round_trips_and_is_re_proved_from_the_file(weighted: Any) -> None:
    claim = weighted.certificate.weighted
    assert isinstance(claim, WeightedClaim) and weighted.certified
    text = weighted.to_json()
    back = DiscreteGainDesign.from_json(text)
    got = back.certificate.weighted
    assert got is not None and got.gamma == claim.gamma and got.dt == TS
    for a, b in zip(got.matrices, claim.matrices, strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(got.P, claim.P) and got.P.shape == (7, 7)  # 6 harmonic + 1 weight
    assert back.to_json() == text  # the round trip is exact
    report = verify_discrete_file(text)
    assert report.success and report.weighted_bound == claim.gamma and report.robust_to_weight
    assert "||W K_L||inf < " in report.claim and "|Δ̄(e^(jωT_s))| ≤ |W" in report.claim
    assert report.margins["lambda_min_LMI_weighted_lower"] > 0
    assert back.certified and "certified (discrete time)" in back.summary()
    assert "||W K_L||inf" in back.summary()
    rec = weighted.diagnostics.extra["weighted"]
    assert rec["certified"] and "re-checked from it" in rec["summary"]


def test_weighted_level_against_a_dense_unit_circle_evaluation(weighted: Any, weight: Any) -> None:
    level = weighted.certificate.weighted.gamma
    dense = _dense_weighted(DiscreteGainDesign.from_json(weighted.to_json()), weight)
    assert dense <= level and level < 1.02 * dense  # measured: level = 1.0100 × dense
    assert level < 0.5 * weighted.diagnostics.extra["weighted"]["product_bound"]


def test_disk_claim_round_trips_and_is_re_proved_from_the_file(disked: Any) -> None:
    disk = disked.certificate.disk
    assert disk is not None and (disk.center, disk.radius) == DISK and disked.certified
    text = disked.to_json()
    back = DiscreteGainDesign.from_json(text)
    report = verify_discrete_file(text)
    assert report.success and report.disk == DISK
    assert "every pole of A_z - L C_z in |z - 0.5| < 0.49" in report.claim
    dist = float(np.max(np.abs(back.poles - DISK[0])))
    assert report.margins["disk_pole_distance"] == pytest.approx(dist, rel=1e-9) and dist < 0.49
    assert report.margins["lambda_min_LMI_disk_lower"] > 0


def test_a_tampered_weighted_proof_fails_with_the_reason(weighted: Any) -> None:
    text = weighted.to_json()

    def flip(cert: dict[str, Any]) -> None:  # an off-diagonal entry of P_W, kept symmetric
        p = cert["weighted"]["P"]
        p[0][6] = p[6][0] = 10.0 * (abs(p[0][6]) + np.sqrt(p[0][0] * p[6][6]))

    report = verify_discrete_file(_edit(text, flip))
    assert not report.success and report.first_failure.startswith("||W K_L||inf:")
    assert "not proved" in report.first_failure

    norm = weighted.diagnostics.extra["weighted"]["weighted_norm"]

    def lower(cert: dict[str, Any]) -> None:
        cert["weighted"]["gamma"] = 0.98 * norm

    report = verify_discrete_file(_edit(text, lower))
    assert not report.success and FailureCode.GAMMA_BELOW_NORM in report.failure_codes
    assert any("is not below γ_W" in f for f in report.failures)
    # not resealed: the seal covers the weighted claim
    doc = json.loads(text)
    doc["certificate"]["weighted"]["gamma"] *= 0.5
    report = verify_discrete_file(json.dumps(doc))
    assert not report.success and report.failure_codes == (FailureCode.HASH_MISMATCH,)


def test_a_disk_radius_below_the_pole_distance_fails_with_the_reason(disked: Any) -> None:
    dist = float(np.max(np.abs(disked.poles - DISK[0])))

    def shrink(cert: dict[str, Any]) -> None:
        cert["disk"]["radius"] = 0.999 * dist

    report = verify_discrete_file(_edit(disked.to_json(), shrink))
    assert not report.success and FailureCode.CONSTRAINT_VIOLATED in report.failure_codes
    assert any("not inside the disk" in f for f in report.failures)
    assert report.first_failure.startswith("disk |z - 0.5| < ")  # the LMI is not proved either


def test_a_weight_at_another_sample_time_is_malformed(weighted: Any) -> None:
    def other(cert: dict[str, Any]) -> None:
        cert["weighted"]["dt"] = 2 * TS

    report = verify_discrete_file(_edit(weighted.to_json(), other))
    assert not report.success and report.failure_codes == (FailureCode.MALFORMED,)
    assert "is not the certificate's T_s" in report.first_failure


def test_a_file_without_the_new_fields_still_reads_and_verifies(weighted: Any) -> None:
    doc = json.loads(weighted.to_json())
    doc["certificate"].pop("weighted")
    old = DiscreteCertificate.from_dict(doc["certificate"])
    assert old.weighted is None and old.disk is None
    doc["certificate"] = old.to_dict()
    assert set(doc["certificate"]) == {"kind", "A", "B", "C", "D", "period", "harmonics", "dc",
                                       "sample_time", "delay", "form", "L", "P", "gamma",
                                       "radius", "method", "source", "sha256"}  # fmt: skip
    report = verify_discrete_file(seal_document(doc))
    assert report.success and report.weighted_bound is None and report.disk is None
    assert "W K_L" not in report.claim


@pytest.mark.parametrize(
    ("change", "field", "match"),
    [
        (lambda c: c["weighted"].__setitem__("gamma", "0.1"), "certificate.weighted.gamma",
         "must be a number"),
        (lambda c: c["weighted"].__setitem__("B_w", [1.0, 2.0]), "certificate.weighted.B_w",
         "2 entries for 1 weight states"),
        (lambda c: c["weighted"].pop("P"), "certificate.weighted", "missing P"),
        (lambda c: c["weighted"].__setitem__("extra", 1), "certificate.weighted", "unknown key"),
        (lambda c: c.__setitem__("disk", {"center": 0.5, "radius": -0.1, "P": [[1.0]]}),
         "certificate.disk.radius", "must be > 0"),
    ],
)  # fmt: skip
def test_the_new_fields_are_read_strictly(weighted: Any, change: Any, field: str,
                                          match: str) -> None:  # fmt: skip
    doc = json.loads(weighted.to_json())
    change(doc["certificate"])
    with pytest.raises(afc.SpecError, match="cannot be read") as info:
        verify_discrete_file(seal_document(doc))
    assert field in str(info.value) and match in str(info.value)


def test_certify_cli_prints_the_weighted_claim_or_why_not(weighted: Any, tmp_path: Any,
                                                         capsys: Any) -> None:  # fmt: skip
    from afcsynth.cli import main as cli_main

    good, bad = tmp_path / "w.json", tmp_path / "bad.json"
    good.write_text(weighted.to_json())
    assert cli_main(["certify", str(good)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("valid (discrete time)") and "||W K_L||inf < " in out

    def lower(cert: dict[str, Any]) -> None:
        cert["weighted"]["gamma"] *= 0.5

    bad.write_text(_edit(weighted.to_json(), lower))
    assert cli_main(["certify", str(bad)]) == 1
    assert "INVALID: ||W K_L||inf:" in capsys.readouterr().out


def test_a_level_above_one_is_stored_without_a_robustness_claim(weighted: Any,
                                                                weight: Any) -> None:  # fmt: skip
    from afcsynth.discrete.weighted import attach_weighted

    big = attach_weighted(weighted, 100.0 * weight)  # the same gain, W ×100: γ_W ≈ 1.40
    report = big.certificate_report
    assert big.certified and report.weighted_bound > 1.0 and not report.robust_to_weight
    assert "no robustness claim against |Δ̄| ≤ |W|" in report.claim
    assert report.weighted_bound == pytest.approx(100.0 * weighted.certificate.weighted.gamma,
                                                  rel=1e-9)  # fmt: skip
    assert not big.diagnostics.extra["weighted"]["robust"]


def test_current_form_weighted_claim_is_re_proved_from_the_file(hdd3: Any, weight: Any) -> None:
    cur = discretize(hdd3.plant, hdd3.basis, sample_time=TS, delay=TAU, form="current")
    design = dhinf(cur, weight=weight)
    text = design.to_json()
    report = verify_discrete_file(text)
    level = design.certificate.weighted.gamma
    dense = _dense_weighted(DiscreteGainDesign.from_json(text), weight)
    assert report.success and report.weighted_bound == level
    assert dense <= level < 1.02 * dense


def test_a_constant_weight_is_stored_with_no_weight_states(hdd3: Any) -> None:
    w = control.tf([30.0], [1.0], TS)  # W = 30: γ_W = 30‖K_L‖∞(1 + backoff)
    design = dhinf(hdd3, weight=w)
    text = design.to_json()
    claim = DiscreteGainDesign.from_json(text).certificate.weighted
    assert claim.A_w.shape == (0, 0) and claim.P.shape == (6, 6)
    report = verify_discrete_file(text)
    k_norm = report.margins["hinf_norm"]
    assert report.success and report.weighted_bound == pytest.approx(30.0 * k_norm * 1.01, rel=1e-6)


def test_a_lyapunov_matrix_of_the_wrong_size_is_malformed(weighted: Any) -> None:
    def shrink(cert: dict[str, Any]) -> None:
        cert["weighted"]["P"] = [row[:-1] for row in cert["weighted"]["P"][:-1]]

    report = verify_discrete_file(_edit(weighted.to_json(), shrink))
    assert not report.success and report.failure_codes == (FailureCode.MALFORMED,)
    assert "weighted.P" in report.first_failure


def test_the_summary_says_certified_only_when_the_check_passes(weighted: Any) -> None:
    import dataclasses

    claim = dataclasses.replace(
        weighted.certificate.weighted, gamma=0.5 * weighted.certificate.weighted.gamma
    )
    bad = dataclasses.replace(
        weighted, certificate=dataclasses.replace(weighted.certificate, weighted=claim)
    )
    line = bad.summary()
    assert (
        not bad.certified and "NOT certified: ||W K_L||inf:" in line and "certified (" not in line
    )
    assert weighted.summary().count("certified (discrete time)") == 1

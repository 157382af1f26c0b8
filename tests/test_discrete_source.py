"""The discrete claim about the user's own plant description (issue 17 item 4, brief v17).

The sampled response of the user's description (mpmath realisation and matrix
exponential) is checked against the closed-form ZOH-with-delay formula of a partial-fraction
expansion; the certificate's claim names the plant as given only when the proved LMI
margin absorbs the difference to the stored realisation.
"""

from __future__ import annotations

import json
from dataclasses import replace
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

import afcsynth as afc
from afcsynth.discrete import (
    DiscreteCertificate,
    sample_plant,
    verify_discrete_certificate,
    verify_discrete_file,
)
from afcsynth.discrete.sampling import harmonic_angles
from afcsynth.discrete.source_response import sampled_source_response
from afcsynth.lti.source import PlantSource


def _residue_zoh(num: list[float], den: list[float], ts: float, tau: float, z: Any) -> Any:
    """ZOH with delay τ = mT + τ′ of a strictly proper P with simple poles, in closed form.

    Step response g(t) = Σ r_i(e^{p_i t} − 1)/p_i; the pulse response is g(kT − τ) −
    g((k−1)T − τ), so P̄(z) = z^{−(m+e)}[−Σ r_i/p_i + Σ (r_i/p_i)e^{p_iδ}(z − 1)/(z − e^{p_iT})]
    with e = [τ′ > 0] and δ = T − τ′ (δ = 0 when τ′ = 0).
    """
    from scipy.signal import residue

    r, p, k = residue(num, den)
    assert len(k) == 0 or np.all(k == 0)
    fr = Fraction(tau) - int(Fraction(tau) // Fraction(ts)) * Fraction(ts)
    m = int(Fraction(tau) // Fraction(ts))
    e, delta = (1, ts - float(fr)) if fr > 0 else (0, 0.0)
    zz = np.asarray(z, dtype=complex)
    out = np.zeros(zz.shape, dtype=complex)
    for ri, pi in zip(r, p, strict=True):
        out += -ri / pi + ri / pi * np.exp(pi * delta) * (zz - 1) / (zz - np.exp(pi * ts))
    return out * zz ** (-(m + e))


def test_sampled_response_of_the_description_matches_the_residue_closed_form() -> None:
    # (s + 3)/((s + 1)(s + 2)(s + 5)) as tf, zpk and (scaled) modal data; T_s = 0.1, τ = 0.13
    num, den = [1.0, 3.0], [1.0, 8.0, 17.0, 10.0]
    basis = afc.HarmonicBasis(2.0, [1, 2, 5], dc=True)
    z = harmonic_angles(basis, 0.1)
    ref = _residue_zoh(num, den, 0.1, 0.13, z)
    forms = [
        PlantSource("tf", {"num": num, "den": den}),
        PlantSource(
            "zpk", {"zeros": [[-3.0, 0.0]], "poles": [[-1.0, 0], [-2.0, 0], [-5.0, 0]], "gain": 1.0}
        ),
    ]
    for src in forms:
        got = sampled_source_response(src, sample_time=0.1, delay=0.13, period=2.0,
                                      orders=basis.orders)  # fmt: skip
        assert np.max(np.abs(got.values - ref) / np.abs(ref)) < 1e-12, src.form
        assert np.all(got.error < 1e-15 * np.abs(ref) + 1e-15)
    # a lightly damped mode 100/(s² + 0.2 s + 100) against the stored-realisation route
    modes = PlantSource("modes", {"frequencies": [10.0], "damping": [0.01], "gains": [100.0]})
    plant = afc.Plant.from_tf(([100.0], [1.0, 0.2, 100.0]))
    for tau in (0.0, 0.05, 0.2):  # no delay, a fraction, two whole samples
        got = sampled_source_response(modes, sample_time=0.1, delay=tau, period=2.0,
                                      orders=basis.orders)  # fmt: skip
        mine = sample_plant(plant, sample_time=0.1, delay=tau).response(z)
        assert np.max(np.abs(got.values - mine) / np.abs(mine)) < 1e-11, tau


def test_hdd_claim_is_about_the_plant_as_given(hdd: Any) -> None:
    problem, design = hdd
    cert = design.certificate
    assert cert is not None and cert.source is not None and cert.source.form == "loop"
    report = design.certificate_report
    assert report.success and report.about_source is True
    assert report.margins["source_mismatch"] <= 1e-9  # measured 3.0e-14
    assert report.margins["source_proven"] == 1.0
    assert "the plant as given (loop G/(1 + CG), modes/zpk)" in report.claim
    # the user's P̄1 against the realisation's, by the two routes
    user = sampled_source_response(cert.source, sample_time=cert.sample_time, delay=cert.delay,
                                   period=cert.period, orders=problem.basis.orders)  # fmt: skip
    sampled = sample_plant(problem.stable_plant, sample_time=cert.sample_time, delay=cert.delay)
    stored = sampled.response(harmonic_angles(problem.basis, cert.sample_time))
    assert np.max(np.abs(user.values - stored) / np.abs(stored)) < 1e-9
    # the file keeps the description and the check reads it back
    back = DiscreteCertificate.from_dict(json.loads(design.to_json())["certificate"])
    assert back.source == cert.source
    assert verify_discrete_file(design.to_json()).about_source is True  # type: ignore[attr-defined]


def test_a_tampered_realisation_is_caught_and_the_claim_downgraded(hdd: Any) -> None:
    _, design = hdd
    cert = design.certificate
    # a slightly different plant in the stored realisation, hash recomputed by the forger
    forged = replace(cert, B=np.asarray(cert.B) * (1.0 + 1e-4), sha256=None)
    rep = verify_discrete_certificate(forged)
    assert rep.success  # the proof still holds for what is stored …
    assert rep.about_source is False  # … but not for the plant the user gave
    assert rep.margins["source_mismatch"] == pytest.approx(1e-4, rel=1e-6)
    assert rep.margins["source_proven"] == 0.0
    assert "the stored realisation (A, B, C, D)" in rep.claim
    text = rep.summary()
    assert "stored realisation only" in text and "0.0001 relative at harmonic 1" in text
    assert "beyond what the proved LMI margin absorbs" in text
    # a change far below the proved margin is absorbed: the claim stays about the user's plant
    a = np.array(cert.A)
    a[0, 0] *= 1.0 + 1e-9
    tiny = verify_discrete_certificate(replace(cert, A=a, sha256=None))
    assert tiny.about_source is True and 0 < tiny.margins["source_mismatch"] < 1e-10
    # without any description the claim is unqualified (files written before this change)
    old = verify_discrete_certificate(replace(cert, source=None, sha256=None))
    assert old.success and old.about_source is None and "the plant as given" not in old.claim
    # ... and a spec's description supplies it (what certify --spec does)
    src = afc.load_spec("hdd_sampled").stable_plant.source
    given = verify_discrete_certificate(replace(cert, source=None, sha256=None), source=src)
    assert given.about_source is True


def test_certify_spec_reads_the_description_from_the_spec(hdd: Any, tmp_path: Any,
                                                         capsys: Any) -> None:  # fmt: skip
    from afcsynth.certificate.document import seal_document
    from afcsynth.cli import main as cli_main

    _, design = hdd
    doc = json.loads(design.to_json())
    doc["certificate"].pop("source")  # a file written before the description was stored
    body = DiscreteCertificate.from_dict(doc["certificate"])
    doc["certificate"] = body.to_dict()
    path = tmp_path / "old.json"
    path.write_text(seal_document(doc) + "\n")
    assert cli_main(["certify", str(path)]) == 0
    plain = capsys.readouterr().out
    assert "the plant as given" not in plain
    assert cli_main(["certify", str(path), "--spec", "hdd_sampled"]) == 0
    assert "the plant as given (loop G/(1 + CG), modes/zpk)" in capsys.readouterr().out

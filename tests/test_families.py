"""Families of plants (issue 15): spec entries, samplers, measured CSV, verify --family.

Independent checks: members read from the spec equal the transfer functions written
by studies/make_families.py (python-control), the fitted W covers every member on 10⁵
frequencies, a loop that settles to more error than no AFC is judged failed, and the
measured-data verdict equals max_k |K_L(jω_k)Δ_i(jω_k)| computed directly.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import control
import numpy as np
import pytest

import afcsynth as afc
from afcsynth import synthesis as syn
from afcsynth.cli import main
from afcsynth.lti import frequency_response
from afcsynth.robust import Verdict, verify_robustness
from afcsynth.robust.family import PlantFamily
from afcsynth.robust.family_check import family_command, load_family, verify_family
from afcsynth.robust.verify import _base_loop
from afcsynth.spec import parse_spec
from afcsynth.spec_family import read_response_csv

# Example 4.3's plant as matrices with a large initial state: the first period is
# dominated by the plant's transient, so an AFC that amplifies the unmodelled 5th
# harmonic still has tail RMS < head RMS (the old "converged") but more than no AFC.
UNMODELLED = """
name = "unmodelled harmonic"
[plant]
A = [[-9.0, -26.0, -24.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
B = [1.0, 0.0, 0.0]
C = [1.0, 2.0, -24.0]
x0 = [200.0, 0.0, 0.0]
[disturbance]
period = 10.0
harmonics = 3
dc = true
signal = { kind = "fourier", dc = 0.0, harmonics = [5], cos = [1.0], sin = [0.0] }
[simulation]
t_final = 100.0
"""


def test_a_loop_worse_than_no_afc_has_failed() -> None:
    prob = parse_spec(tomllib.loads(UNMODELLED))
    design = syn.design(prob.model(), "place", sigma=2.0)
    rep = verify_robustness(prob, design, beta=0.01, samples=3, structured=False, worst_case=False)
    t = rep.table
    assert np.all(t.abscissa < 0) and np.all(t.rms_tail < t.rms_head)  # stable, "decaying"
    # the no-AFC error of the 5th harmonic: |P2(jω5)|/√2 (P2 = P1 here, d at the input)
    w5 = np.array([2 * math.pi * 5 / 10.0])
    p = prob.plant
    base = abs(frequency_response((p.A, p.G, p.C, np.array([[p.J]])), w5)[0]) / math.sqrt(2)
    assert t.baseline_tail == pytest.approx(base, rel=2e-2)
    assert np.all(t.rms_tail > 3 * t.baseline_tail)
    assert all(v is Verdict.WORSE for v in t.verdicts)
    assert rep.worse == 3 and not rep.robust and rep.exit_code == 1
    assert "worse than no AFC" in rep.summary()
    old = verify_robustness(
        prob, design, beta=0.01, samples=3, structured=False, worst_case=False, baseline=False
    )
    assert old.converged == 3  # what verify said before


def test_hdd_family_members_are_the_benchmark_perturbations() -> None:
    prob = afc.load_spec("hdd_family")
    fam = prob.uncertainty.family
    assert fam is not None and len(fam.members) == 10 and fam.order == 2
    hz = np.array([90.0, 4100.0, 8200.0, 12300.0, 16400.0, 3000.0, 5000.0])
    zeta = [0.5, 0.02, 0.02, 0.02, 0.02, 0.005, 0.001]
    gain = [1.0, -1.0, 1.0, -1.0, 1.0, 0.01, 0.03]
    kp = 0.9512 / (1e-3 * 2.54e-7)
    modes = [
        control.ss(control.tf([kp * 1.1 * gi], [1.0, 2 * zi * wi, wi**2]))
        for wi, zi, gi in zip(2 * np.pi * np.r_[hz[0], hz[1:] * 1.15], zeta, gain, strict=True)
    ]
    g = modes[0]
    for m in modes[1:]:
        g = control.parallel(g, m)  # state space throughout: tf products lose digits here
    c = control.ss(
        control.zpk([-880.0, -440.0], [0.0, -22000.0, -13200 + 13470j, -13200 - 13470j], 8.873e6)
    )
    p1 = control.feedback(g, c)
    w = np.array([2 * np.pi * 120.0, 2 * np.pi * 3000.0, 2 * np.pi * 4700.0])
    mine = frequency_response(fam.members[-1], w)  # resonances x1.15, gain x1.1
    np.testing.assert_allclose(mine, frequency_response(p1, w), rtol=1e-6)
    assert fam.names[-1] == "resonances x1.15, gain x1.1"


def test_sampler_corners_and_uniform_are_seeded() -> None:
    def build(k: float, tau: float) -> control.TransferFunction:
        return control.tf([k], [tau, 1.0])

    nominal = control.tf([1.0], [1.0, 1.0])
    corners = PlantFamily.from_sampler(
        nominal, build, {"k": (0.9, 1.1), "tau": (0.8, 1.2)}, method="corners"
    )
    assert len(corners) == 4 and corners.names[0] == "k=0.9, tau=0.8"
    a = PlantFamily.from_sampler(nominal, build, {"k": (0.9, 1.1), "tau": (0.8, 1.2)}, seed=3)
    b = PlantFamily.from_sampler(nominal, build, {"k": (0.9, 1.1), "tau": (0.8, 1.2)}, seed=3)
    assert a.names == b.names and len(a) == 10
    uset = corners.uncertainty(1)
    dense = np.geomspace(1e-4, 1e4, 100_000)
    bound = uset.bound(dense)
    for k in (0.9, 1.1):
        for tau in (0.8, 1.2):
            d = np.abs(frequency_response(control.ss(build(k, tau) - nominal), dense))
            assert np.all(d <= bound)
    mult = PlantFamily.from_sampler(
        nominal, build, {"k": (0.9, 1.1), "tau": (1.0, 1.0)}, method="corners",
        relative="multiplicative",
    )  # fmt: skip
    np.testing.assert_allclose(np.abs(mult.delta_response([0.0])), 0.1, rtol=1e-12)


def _csv(path: Path, prob: afc.Problem, fam: PlantFamily, kind: str) -> None:
    f_hz = np.geomspace(10.0, 2000.0, 80)
    resp = np.column_stack([m.freqresp(2 * np.pi * f_hz) for m in fam.members])
    names = [f"m{i}" for i in range(resp.shape[1])]
    if kind == "reim":
        head = ["frequency_hz", *(f"{p}_{n}" for n in names for p in ("re", "im"))]
        cols = [c for i in range(resp.shape[1]) for c in (resp[:, i].real, resp[:, i].imag)]
    else:
        head = ["frequency_hz", *(c for n in names for c in (f"mag_{n}", f"phase_deg_{n}"))]
        cols = [
            c
            for i in range(resp.shape[1])
            for c in (np.abs(resp[:, i]), np.rad2deg(np.angle(resp[:, i])))
        ]
    rows = np.column_stack([f_hz, *cols])
    text = "# measured\n" + ",".join(head) + "\n"
    text += "\n".join(",".join(f"{x:.17g}" for x in r) for r in rows) + "\n"
    path.write_text(text)


@pytest.mark.parametrize("kind", ["reim", "magphase"])
def test_measured_csv_and_verify_family_cli(tmp_path: Path, kind: str) -> None:
    prob = afc.load_spec("grid_lcl_family")
    fam = load_family(prob, afc.spec.resolve_spec_path("grid_lcl_family"))
    csv_path = tmp_path / "measured.csv"
    _csv(csv_path, prob, fam, kind)
    meas = read_response_csv(csv_path)
    assert meas.responses.shape == (80, 8)
    np.testing.assert_allclose(
        meas.responses[:, 2], fam.members[2].freqresp(meas.frequency), rtol=1e-12
    )
    design = syn.design(prob.model(), "place", sigma=300.0)
    out = tmp_path / "d.json"
    out.write_text(design.to_json())
    report, code = family_command("grid_lcl_family", out, csv_path)
    assert report.measured and len(report.members) == 8
    kl = frequency_response(design.K_L, meas.frequency)
    p0 = frequency_response(prob.stable_plant, meas.frequency)
    direct = np.abs(kl[:, None] * (meas.responses - p0[:, None])).max(axis=0)
    np.testing.assert_allclose([m.kl_delta for m in report.members], direct, rtol=1e-9)
    assert code == (0 if np.all(direct < 1) else 1)
    assert "measured frequencies only" in report.summary()


def test_verify_family_cli_on_the_converter(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    prob = afc.load_spec("grid_lcl_family")
    design = syn.design(prob.model(), "place", sigma=300.0)
    out = tmp_path / "d.json"
    out.write_text(design.to_json())
    code = main(["verify", "grid_lcl_family", "--design", str(out), "--family",
                 str(afc.spec.resolve_spec_path("grid_lcl_family")), "--json"])  # fmt: skip
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["members"]) == 8 and code in (0, 1)
    for m in doc["members"]:
        assert m["success"] == (m["verdict"] == "converged")
        if m["success"]:
            assert m["abscissa"] < 0 and m["rms_tail"] <= m["baseline_tail"] * (1 + 1e-6)
    bad = tmp_path / "bad.toml"
    bad.write_text("[uncertainty]\nbeta = 1.0\n")
    assert main(["verify", "grid_lcl_family", "--design", str(out), "--family", str(bad)]) == 2


def _end_to_end(name: str, order: int) -> syn.GainDesign:
    prob = afc.load_spec(name)
    model = prob.model()
    fam = PlantFamily.from_spec(prob.stable_plant, prob.uncertainty.family)
    uset = fam.uncertainty(order, focus=model.basis.omega)  # tight at the harmonics
    fit = uset.fit
    assert fit is not None and fit.rigorous and fit.coverage >= 1.0
    dense = np.geomspace(1e-2, 1e7, 100_000)
    bound = uset.bound(dense)
    p0 = frequency_response(prob.stable_plant, dense)
    for m in fam.members:
        assert np.all(np.abs(frequency_response(m, dense) - p0) <= bound)
    weight = uset.weight
    assert weight is not None
    design = syn.design(model, "hinf", weight=weight.to_tf())
    cert = design.certificate
    assert design.certified and cert is not None and cert.formulation == "weighted"
    assert afc.verify_certificate(cert).success  # the rigorous check, re-run here
    small_gain = uset.small_gain_index(design.K_L)[0]
    assert small_gain < cert.gamma < 1.0  # ‖W K_L‖∞ < 1 for the family's own W, certified
    rep = verify_family(
        model, design.L, fam, _base_loop(prob, model), uncertainty=uset,
        t_final=prob.simulation.t_final, method="hinf",
    )  # fmt: skip
    assert rep.small_gain == pytest.approx(small_gain, rel=1e-9)
    assert f"||W K_L||inf = {small_gain:.6g}" in rep.summary()  # the margin is reported
    k_l = control.ss(*model.observer_matrices(design.L))
    for m, delta in zip(rep.members, fam.deltas(), strict=True):
        assert m.abscissa < 0 and m.kl_delta < 1.0 and m.success, m
        # the loop K_L–Δ_i closed here by python-control, either sign: stable eigenvalues
        for sign in (1, -1):
            loop = control.feedback(k_l, delta.to_ss(), sign=sign)
            assert np.max(np.linalg.eigvals(loop.A).real) < 0, (m.name, sign)
    return design


def test_converter_family_weighted_design_end_to_end() -> None:
    _end_to_end("grid_lcl_family", 2)


@pytest.mark.slow
def test_disk_drive_family_weighted_design_end_to_end() -> None:
    """Issue 15's check on the disk drive (was a strict xfail: the fitted W's companion
    realisation left the full-P proof inaccurate; the cascade is now balanced)."""
    design = _end_to_end("hdd_family", 2)
    assert design.certificate.gamma == pytest.approx(0.0705427, rel=1e-4)


def test_study_tradeoff_cli_on_any_spec(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["study", "tradeoff", "4.3", "--json", "--figures", str(tmp_path)])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and (tmp_path / "tradeoff.png").exists()
    model = afc.load_spec("4.3").model()
    p1 = frequency_response(model.plant, model.basis.omega)
    floor = float(np.max(1.0 / np.abs(p1)))  # K_L(jω_k)P̄1(jω_k) = 1: no gain goes below
    pts = doc["points"]
    assert {p["method"] for p in pts} == {"hinf_fast", "hinf", "place"}
    for p in pts:
        if p["method"] == "place":
            assert p["decay"] == pytest.approx(p["sigma"], rel=1e-6)
        if math.isfinite(p["hinf_KL"]):
            assert p["hinf_KL"] >= floor * (1 - 1e-9)
        if p["certified"]:
            assert p["hinf_KL"] <= p["gamma"] * (1 + 1e-9) and p["hinf_KL"] < 2.0


def test_family_spec_errors_name_the_field(tmp_path: Path) -> None:
    base = afc.spec.resolve_spec_path("4.3").read_text()
    head = base.split("[uncertainty]")[0]
    tail = "[controller]" + base.split("[controller]")[1]

    def load(unc: str) -> afc.Problem:
        path = tmp_path / "s.toml"
        path.write_text(head + unc + "\n" + tail)
        return afc.load_spec(path)

    prob = load("[uncertainty]\n[[uncertainty.family]]\nP1 = { num = [1.1, 2.2, -26.4], "
                "den = [1, 9, 26, 24] }\n")  # fmt: skip
    assert prob.uncertainty.family is not None and len(prob.uncertainty.family.members) == 1
    with pytest.raises(afc.SpecError, match=r"uncertainty.family\[0\]"):
        load("[uncertainty]\n[[uncertainty.family]]\nP1 = { num = [1.0], den = [] }\n")
    with pytest.raises(afc.SpecError, match="exactly one of family"):
        load('[uncertainty]\nmeasured = "x.csv"\n[[uncertainty.family]]\nP1 = { num = [1], '
             "den = [1, 1] }\n")  # fmt: skip
    (tmp_path / "bad.csv").write_text("frequency_hz,re_a,im_b\n1,2,3\n2,3,4\n")
    with pytest.raises(afc.SpecError, match="re_X, im_X"):
        load('[uncertainty]\nmeasured = "bad.csv"\n')
    (tmp_path / "ok.csv").write_text("frequency_hz,mag_a,phase_deg_a\n1,2,90\n2,3,0\n")
    meas = load('[uncertainty]\nmeasured = "ok.csv"\n').uncertainty.family.measured
    np.testing.assert_allclose(meas.responses[:, 0], [2j, 3.0], atol=1e-15)
    np.testing.assert_allclose(meas.frequency, [2 * np.pi, 4 * np.pi])

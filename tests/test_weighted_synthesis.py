"""Weighted synthesis (issue 15 item 2): hinf(weight=W) minimises ‖W K_L‖∞ itself.

Checked against independent computations: ``afcsynth.hinf_norm`` of the series W·K_L built
with python-control, the interpolation floor max_k |W(jω_k)|/|P̄1(jω_k)| (a closed form no
gain can beat), and the block-diagonal SDP, which is no better than the product bound.
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest

import afcsynth as afc
from afcsynth.lti import frequency_response, weight_matrices
from afcsynth.synthesis import weighted as wtd
from afcsynth.synthesis.hinf_design import _weighted_fallback, sdp_cost, weighted_floor
from afcsynth.synthesis.lmi import hinf_sdp

W43 = ([0.4, 0.4], [1.0, 2.0])  # 0.4 (s + 1)/(s + 2)
# the order-2 W fitted from the disk-drive family (tests/test_families.py), to 9 digits
W_HDD = ([3.20212851, 4.35874425e6, 1.48328302e8], [1.0, 5725.75741, 3.36498478e8])


def _converter(
    unit: float = 1.0, spec: str = "grid_lcl_converter"
) -> tuple[afc.DisturbanceModel, tuple[list[float], list[float]]]:
    """The grid converter (SI units, or time in ``unit`` seconds) and a rising weight."""
    m = afc.load_spec(spec).model()
    if unit != 1.0:
        pl, b = m.plant, m.basis
        plant = afc.Plant(pl.A * unit, pl.B * unit, pl.C, D=pl.D)
        m = afc.reparameterize(plant, afc.HarmonicBasis(b.period / unit, b.harmonics, b.dc))
    wa, wb = 2 * math.pi * 500 * unit, 2 * math.pi * 5000 * unit
    return m, ([0.005 / wa, 0.005], [1 / wb, 1.0])  # 0.005 (s/ωa + 1)/(s/ωb + 1)


def _independent(design: afc.synthesis.GainDesign, weight: tuple) -> float:
    return float(afc.hinf_norm(control.tf(*weight) * design.K_L)[0])


def test_example_4_3_weighted_design_beats_the_block_diagonal_sdp() -> None:
    m = afc.load_spec("4.3").model()
    d = afc.synthesis.hinf(m, weight=W43, decay=0.05)
    assert d.certified and d.certificate.formulation == "weighted"
    true = _independent(d, W43)
    floor = weighted_floor(m, weight_matrices(W43))
    # |W(jω_k)|/|P̄1(jω_k)| by hand at the worst harmonic
    w = m.basis.frequencies
    by_hand = np.abs(0.4 * (1j * w + 1) / (1j * w + 2)) / np.abs(m.p1)
    assert floor == pytest.approx(float(np.max(by_hand)), rel=1e-12)
    assert floor <= true < d.certificate.gamma <= true * 1.01 * (1 + 1e-9)
    assert true < floor * 1.01  # within 1 % of what no gain can beat
    block = hinf_sdp(m, weight=W43, decay=0.05).certificate.gamma
    assert d.certificate.gamma < 0.75 * block  # 0.486 against the block-diagonal 0.657
    assert d.spectral_abscissa < -0.05
    assert "robust to |Δ(jω)| ≤ |W(jω)|" in d.diagnostics.message


def test_grid_converter_in_si_units_certifies_the_weighted_bound() -> None:
    m, weight = _converter()
    d = afc.synthesis.hinf(m, weight=weight, decay=2 * math.pi * 5)
    assert d.certified
    true = _independent(d, weight)
    floor = weighted_floor(m, weight_matrices(weight))
    assert floor == pytest.approx(0.16200318, rel=1e-6)
    assert floor <= true < d.certificate.gamma < 0.17  # the product bound is 0.997
    w_norm = 0.05  # |W(j∞)| = 0.005·ωb/ωa
    assert afc.hinf_norm(d.K_L)[0] * w_norm > 5 * d.certificate.gamma


def test_block_diagonal_sdp_is_about_the_product_bound() -> None:
    """Why the descent exists: diag(P₁, P₂) cannot see the phase of K_L against W."""
    m, weight = _converter()
    d = hinf_sdp(m, weight=weight, decay=2 * math.pi * 5)
    product = 0.05 * m.interpolation_bound  # ‖W‖∞ × the smallest possible ‖K_L‖∞
    assert d.certificate.gamma >= 0.99 * product
    assert _independent(d, weight) < 0.8 * d.certificate.gamma


def _example_4_3_in(unit: float) -> afc.DisturbanceModel:
    m = afc.load_spec("4.3").model()
    pl, b = m.plant, m.basis
    return afc.reparameterize(
        afc.Plant(pl.A * unit, pl.B * unit, pl.C, D=pl.D),
        afc.HarmonicBasis(b.period / unit, b.harmonics, b.dc),
    )


def test_seconds_and_milliseconds_give_the_same_weighted_bound_on_the_converter() -> None:
    out = []
    for unit in (1.0, 1e-3):
        m, weight = _converter(unit)
        d = afc.synthesis.hinf(m, weight=weight, decay=2 * math.pi * 5 * unit)
        cd = wtd.cascade_data(m, weight_matrices(weight), canonical_data=True)
        out.append((d, cd))
    (s, cd_s), (ms, cd_ms) = out
    # the canonical scaled data (what every SDP of the descent sees) are the same numbers
    for field in ("a", "c", "f", "aw", "bw", "cw", "dw"):
        np.testing.assert_array_equal(getattr(cd_s, field), getattr(cd_ms, field))
    assert s.diagnostics.extra["history"] == ms.diagnostics.extra["history"]
    g_s, g_ms = s.certificate.gamma, ms.certificate.gamma
    assert abs(g_s - g_ms) / g_s < 1e-6  # 2.2e−15 in one run (4e−4 before: issue 15)
    # the same gain: L_d(ms) = L_d(s)·1e−3 (x_d keeps its units, time is 10³ slower)
    np.testing.assert_allclose(ms.L, s.L * 1e-3, rtol=1e-9)
    true_s, true_ms = _independent(s, _converter()[1]), _independent(ms, _converter(1e-3)[1])
    assert abs(true_s - true_ms) / true_s < 1e-6
    assert g_s == pytest.approx(true_s * 1.01, rel=1e-9)


def test_seconds_and_milliseconds_on_the_converter_family_nominal() -> None:
    """grid_lcl_family's nominal plant (L_g = 0.15 mH), SI units against milliseconds."""
    g = []
    for unit in (1.0, 1e-3):
        m, weight = _converter(unit, "grid_lcl_family")
        d = afc.synthesis.hinf(m, weight=weight, decay=2 * math.pi * 5 * unit)
        assert d.certified
        g.append(d.certificate.gamma)
        if unit == 1.0:  # the bound is the gain's own ‖W K_L‖∞ backed off, nothing looser
            true = _independent(d, weight)
            assert g[0] == pytest.approx(true * 1.01, rel=1e-9)
            assert weighted_floor(m, weight_matrices(weight)) <= true < 0.17
    # 0.160214–0.160333 across hinf_norm versions (the descent is local); 3.5e−16 apart here
    assert abs(g[0] - g[1]) / g[0] < 1e-6


def test_seconds_and_milliseconds_give_the_same_weighted_bound_on_example_4_3() -> None:
    m, ms_model = _example_4_3_in(1.0), _example_4_3_in(1e-3)
    w_ms = ([0.4, 0.4e-3], [1.0, 2e-3])  # 0.4 (s + 1)/(s + 2) with s in 1/ms
    s43 = afc.synthesis.hinf(m, weight=W43, decay=0.05)
    ms43 = afc.synthesis.hinf(ms_model, weight=w_ms, decay=0.05e-3)
    g_s, g_ms = s43.certificate.gamma, ms43.certificate.gamma
    assert abs(g_s - g_ms) / g_s < 1e-6  # 1.1e−16 in one run (4.4e−4 before)
    assert g_s == pytest.approx(1.01 * _independent(s43, W43), rel=1e-9)
    assert afc.verify_certificate(ms43.certificate).success


def test_constrained_weighted_design_is_unit_invariant_too() -> None:
    """The constrained start is an SDP solution (the same in ms only to the solver's
    tolerance): rounded to 12 bits it is the same numbers, and so is the descent."""
    g = []
    for unit, w in ((1.0, W43), (1e-3, ([0.4, 0.4e-3], [1.0, 2e-3]))):
        d = afc.synthesis.hinf(
            _example_4_3_in(unit), weight=w, decay=0.05 * unit, pole_radius=1.5 * unit
        )
        assert d.diagnostics.extra["start"] == "unweighted constrained LMI design"
        g.append(d.certificate.gamma)
    assert abs(g[0] - g[1]) / g[0] < 1e-6  # 7e−15 in one run (1.9e−3 with a 24-bit start)


def test_canonical_rounding_is_exact_and_absorbs_rounding_noise() -> None:
    x = np.array([[3.0, -1e-17], [0.1, 2.0 / 3.0]])
    y = wtd.canonical(x)
    step = 2.0 ** (2 - wtd.CANON_BITS)  # 2² ≥ max|x| = 3
    assert np.all(np.abs(y - x) <= step / 2) and y[0, 1] == 0.0
    assert np.all(np.round(y / step) * step == y)  # on the grid exactly
    np.testing.assert_array_equal(wtd.canonical(x * (1 + 1e-14)), y)
    np.testing.assert_array_equal(wtd.canonical(np.zeros(3)), np.zeros(3))


def test_weight_is_balanced_in_the_scaled_cascade() -> None:
    """The disk drive's fitted W as a transfer function: a companion realisation with
    entries up to 3.4·10⁸, where the full-P proof failed (the old xfail of issue 15)."""
    m = afc.load_spec("hdd_family").model()
    cd = wtd.cascade_data(m, weight_matrices(W_HDD))
    sys = control.ss(cd.aw, cd.bw, cd.cw, cd.dw)
    wc, wo = control.gram(sys, "c"), control.gram(sys, "o")
    np.testing.assert_allclose(wc, wo, atol=1e-12 * np.max(wc))
    np.testing.assert_allclose(wc, np.diag(np.diag(wc)), atol=1e-12 * np.max(wc))
    assert np.all(cd.bw > 0) and np.max(np.abs(cd.aw)) < 10
    # the same W: scaled back (t' = ω_s t, output / c) it has the user's response
    w = np.array([100.0, 2000.0, 2e4])
    mine = frequency_response((cd.aw, cd.bw, cd.cw, cd.dw), w / cd.omega) * cd.c_scale
    np.testing.assert_allclose(mine, frequency_response(weight_matrices(W_HDD), w), rtol=1e-10)


def test_disk_drive_weighted_design_certified_on_the_nominal_model() -> None:
    """The quick slice of the disk-drive end-to-end test: the fitted W (coefficients
    pinned), the nominal model; the certificate passes the rigorous check."""
    m = afc.load_spec("hdd_family").model()
    d = afc.synthesis.hinf(m, weight=W_HDD)
    cert = d.certificate
    assert d.certified and cert.formulation == "weighted"
    report = afc.verify_certificate(cert)
    assert report.success and report.margins["lambda_max_lmi"] < 0
    floor = weighted_floor(m, weight_matrices(W_HDD))
    true = _independent(d, W_HDD)
    assert floor == pytest.approx(0.069843848, rel=1e-6)
    assert floor <= true < floor * (1 + 1e-4)  # the descent reaches the floor (1.2e−5)
    assert cert.gamma == pytest.approx(0.0705427, rel=1e-5) and cert.gamma < 1
    assert d.spectral_abscissa < 0


def test_product_bound_is_reported_as_what_it_is() -> None:
    m = afc.load_spec("4.3").model()
    big = ([2.0, 2.0], [1.0, 2.0])  # ‖W‖∞ = 2: the product bound is above 1
    fail = afc.SynthesisError("forced", "solver_error")
    d = _weighted_fallback(m, 0.05, weight_matrices(big), 1e-2, fail)
    assert "product bound ‖W‖∞‖K_L‖∞ =" in d.diagnostics.message
    assert "NOT below 1" in d.diagnostics.message and "robust to" not in d.diagnostics.message
    assert d.certificate.gamma > 1.0


def test_sdp_cost_refuses_many_harmonics_and_points_to_hinf_fast() -> None:
    plant = afc.Plant.from_tf(([1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0]))
    small = afc.reparameterize(plant, afc.HarmonicBasis(10.0, 3))
    cost = sdp_cost(small)
    assert (cost.states, cost.lmi_size, cost.variables) == (7, 9, 28 + 8)
    big = afc.reparameterize(plant, afc.HarmonicBasis(10.0, 41))
    with pytest.raises(afc.RangeError, match="hinf_fast"):
        afc.synthesis.hinf(big, decay=0.1)


# ---------------------------------------------------------------- constraints with a weight
P1_43 = control.tf([1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0])  # Example 4.3's P1, by hand


def _poles_by_hand(m: afc.DisturbanceModel, gain: np.ndarray) -> np.ndarray:
    return np.linalg.eigvals(m.A_d - gain @ m.C_d)


@pytest.fixture(scope="module")
def free_43() -> afc.synthesis.GainDesign:
    """The unconstrained weighted design of Example 4.3 (γ = 0.48603, max |λ| = 1.53)."""
    return afc.synthesis.hinf(afc.load_spec("4.3").model(), weight=W43, decay=0.05)


@pytest.mark.parametrize("radius", [2.0, 1.5])
def test_pole_radius_with_a_weight_keeps_the_poles_and_only_raises_the_bound(
    free_43: afc.synthesis.GainDesign, radius: float
) -> None:
    m = free_43.model
    d = afc.synthesis.hinf(m, weight=W43, decay=0.05, pole_radius=radius)
    cert = d.certificate
    assert d.certified and cert.formulation == "weighted"
    assert cert.constraints == {"pole_radius": radius}
    assert afc.verify_certificate(cert).success
    poles = _poles_by_hand(m, d.L)
    assert np.max(np.abs(poles)) < radius and np.max(poles.real) < -0.05
    # the descent is local: an active radius costs (0.6358 at r = 1.5), an inactive one can
    # end a hair below the unconstrained run (0.48579 against 0.48603 at r = 2)
    assert cert.gamma >= free_43.certificate.gamma * (1 - 1e-3)
    if radius == 1.5:
        assert cert.gamma > 1.2 * free_43.certificate.gamma
    assert cert.gamma == pytest.approx(1.01 * _independent(d, W43), rel=1e-9)
    # the claim is re-checked by the verifier: the same certificate claiming a radius
    # below the fastest pole fails
    bad = dataclasses.replace(cert, constraints={"pole_radius": 1.0}, sha256=None)
    assert not afc.verify_certificate(bad).success


def test_noise_gain_with_a_weight_holds_by_an_independent_norm(
    free_43: afc.synthesis.GainDesign,
) -> None:
    m = free_43.model
    assert afc.hinf_norm(P1_43 * free_43.K_L)[0] > 1.3  # 1.46: the bound below is active
    d = afc.synthesis.hinf(m, weight=W43, decay=0.05, noise_gain=1.2)
    assert d.certified and d.certificate.constraints == {"noise_gain": 1.2}
    assert afc.hinf_norm(P1_43 * d.K_L)[0] < 1.2  # 1.088
    assert d.certificate.gamma >= free_43.certificate.gamma  # 0.61222
    assert d.diagnostics.extra["constraint_values"]["noise_gain"] == pytest.approx(
        afc.hinf_norm(P1_43 * d.K_L)[0], rel=1e-6
    )


def test_gain_bound_with_a_weight(free_43: afc.synthesis.GainDesign) -> None:
    assert np.linalg.norm(free_43.L) > 2.0  # 3.83
    d = afc.synthesis.hinf(free_43.model, weight=W43, decay=0.05, gain_bound=0.5)
    assert d.certified and np.linalg.norm(d.L) < 0.5
    assert d.certificate.gamma >= free_43.certificate.gamma * (1 - 1e-3)  # 0.48591: local


def test_a_radius_no_start_meets_is_refused_with_the_reason(
    free_43: afc.synthesis.GainDesign,
) -> None:
    with pytest.raises(afc.SynthesisError, match="no start meets the constraints"):
        afc.synthesis.hinf(free_43.model, weight=W43, decay=0.05, pole_radius=0.3)

"""Discrete H∞ by Riccati equations (issue 17 item 3, no SDP): infimum, gain, certificate.

Checked against the SDP of :mod:`afcsynth.discrete.hinf` (a second method), the
interpolation bound (a closed form), hinf_norm_discrete (checked against AB13DD in
test_discrete.py) and the independent certificate check; the plant ×10⁹ must scale γ by
exactly 10⁻⁹ (to rounding).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import afcsynth as afc
from afcsynth.discrete import (
    DiscreteGainDesign,
    dhinf,
    discrete_infimum,
    discretize,
    verify_discrete_file,
)
from afcsynth.discrete import riccati as ric
from afcsynth.harmonics import HarmonicBasis
from afcsynth.norms_discrete import hinf_norm_discrete

HDD = Path(__file__).resolve().parents[1] / "afcsynth" / "examples" / "hdd_sampled.toml"
TS, TAU = 37.9e-6, 10e-6


def _hdd(n_harmonics: int, gain: float = 1.0) -> afc.discrete.DiscreteModel:
    p = afc.load_spec(HDD).stable_plant
    p = p.plant if isinstance(p, afc.StabilizedPlant) else p
    if gain != 1.0:
        p = afc.Plant(p.A, p.B, p.C * gain, D=p.D * gain)
    basis = HarmonicBasis(1 / 120.0, tuple(range(1, n_harmonics + 1)), False)
    return discretize(p, basis, sample_time=TS, delay=TAU)


@pytest.fixture(scope="module")
def hdd3() -> afc.discrete.DiscreteModel:
    return _hdd(3)


def _shifted_norm(model: afc.discrete.DiscreteModel, gain: np.ndarray, rho: float) -> float:
    a_l = (model.A_z - gain @ model.C_z) / rho
    return hinf_norm_discrete((a_l, gain / rho, model.F_out, np.zeros((1, 1))))[0]


@pytest.mark.parametrize("rho", [0.999, 0.99, 0.97])
def test_riccati_infimum_equals_the_sdp_infimum(hdd3, rho) -> None:  # type: ignore[no-untyped-def]
    g_ric = ric.riccati_infimum(hdd3, radius=rho)
    g_sdp = discrete_infimum(hdd3, rho)
    assert g_ric == pytest.approx(g_sdp, rel=1e-6)
    # the infimum is a real boundary: a gain a hair above, none a hair below
    gain = ric.riccati_gain(hdd3, g_ric * (1 + 1e-6), radius=rho)
    assert gain is not None and _shifted_norm(hdd3, gain, rho) < g_ric * (1 + 1e-6)
    assert not ric.riccati_feasible(hdd3, g_ric * (1 - 1e-6), radius=rho)


def test_at_radius_one_the_infimum_is_the_interpolation_bound(hdd3) -> None:  # type: ignore[no-untyped-def]
    g = ric.riccati_infimum(hdd3, radius=1.0)
    assert g == pytest.approx(hdd3.interpolation_bound, rel=2e-8)
    gain = ric.riccati_gain(hdd3, 2 * g)
    assert gain is not None
    # K_L(e^{jθ_k})P̄1(e^{jθ_k}) = 1, so the norm cannot beat the floor; it sits on it
    assert hinf_norm_discrete(hdd3.K_L(gain))[0] == pytest.approx(g, rel=1e-8)


def test_riccati_dhinf_matches_the_sdp_design_at_n3(hdd3) -> None:  # type: ignore[no-untyped-def]
    sdp = dhinf(hdd3, radius=0.99, method="sdp")
    ricd = dhinf(hdd3, radius=0.99, method="riccati")
    assert sdp.certified and ricd.certified
    g_sdp, g_ric = sdp.diagnostics.extra["gamma"], ricd.diagnostics.extra["gamma"]
    assert g_ric == pytest.approx(g_sdp, rel=1e-6)
    rep = ricd.certificate_report
    assert rep is not None and rep.success and rep.bound == g_ric and rep.decay == 0.99
    assert hinf_norm_discrete(ricd.K_L)[0] < g_ric and ricd.spectral_radius < 0.99
    # with a bound and no radius: the Riccati test decides the radius, and is certified
    fast = dhinf(hdd3, beta=40.0, method="riccati")
    assert (
        fast.certified and hinf_norm_discrete(fast.K_L)[0] < fast.certificate_report.bound < 1 / 40
    )  # type: ignore[union-attr]


def test_gamma_scales_exactly_as_one_over_the_plant_gain() -> None:
    # the disk drive has a 1e-3-damped mode (5 kHz); the copy is ×1e9 in gain
    base, big = _hdd(3), _hdd(3, gain=1e9)
    g1 = ric.riccati_infimum(base, radius=0.99)
    g2 = ric.riccati_infimum(big, radius=0.99)
    assert g2 * 1e9 == pytest.approx(g1, rel=1e-9)
    d = dhinf(big, radius=0.99, method="riccati")
    assert d.certified and d.certificate_report.bound * 1e9 == pytest.approx(g1 * 1.01, rel=1e-8)  # type: ignore[union-attr]


def test_auto_takes_the_riccati_route_above_the_crossover_and_the_file_rechecks() -> None:
    from afcsynth.discrete.hinf import SDP_MAX_STATES

    model = _hdd(SDP_MAX_STATES // 2 + 1)
    d = dhinf(model, radius=0.995)
    assert d.diagnostics.extra["route"] == "riccati" and d.certified
    assert verify_discrete_file(d.to_json()).success
    back = DiscreteGainDesign.from_json(d.to_json())
    assert np.array_equal(back.L, d.L)
    assert _shifted_norm(model, d.L, 0.995) < d.diagnostics.extra["gamma"]


def test_unknown_method_is_refused(hdd3) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(afc.errors.RangeError, match="method"):
        dhinf(hdd3, radius=0.99, method="lmi")


@pytest.mark.slow
def test_forty_harmonic_disk_drive_is_certified_without_an_sdp() -> None:
    model = _hdd(40)
    assert model.size == 80 and 40 * 120 < 0.5 / TS
    d = dhinf(model, beta=10.0)
    rep = d.certificate_report
    assert d.certified and rep is not None and rep.success and rep.bound < 0.1
    assert hinf_norm_discrete(d.K_L)[0] < rep.bound
    assert model.interpolation_bound < d.diagnostics.extra["gamma_inf"] < rep.bound
    assert math.isfinite(d.diagnostics.extra["radius"]) and d.spectral_radius < rep.decay


def test_disk_region_is_met_and_its_circle_bound_holds(hdd3) -> None:  # type: ignore[no-untyped-def]
    c, r = 0.5, 0.49
    d = dhinf(hdd3, disk=(c, r))
    rep = d.certificate_report
    assert d.certified and rep is not None and rep.decay == pytest.approx(c + r)
    poles = np.linalg.eigvals(hdd3.A_z - d.L @ hdd3.C_z)
    assert np.max(np.abs(poles - c)) < r and d.diagnostics.extra["disk_margin"] > 0
    gamma = d.diagnostics.extra["gamma"]
    assert gamma == pytest.approx(1.01 * ric.riccati_infimum(hdd3, radius=r, center=c), rel=1e-9)
    # the bound on the circle |z − c| = r by dense evaluation (a second method), and the
    # unit circle below it (maximum modulus)
    z = c + r * np.exp(1j * np.linspace(0.0, np.pi, 20001))
    a_l, b, f = hdd3.A_z - d.L @ hdd3.C_z, d.L, hdd3.F_out
    vals = [abs((f @ np.linalg.solve(zz * np.eye(hdd3.size) - a_l, b))[0, 0]) for zz in z]
    assert max(vals) < gamma and hinf_norm_discrete(d.K_L)[0] < max(vals)


def test_gain_bound_is_enforced_with_beta_and_refused_at_a_fixed_radius(hdd3) -> None:  # type: ignore[no-untyped-def]
    free = dhinf(hdd3, beta=40.0, method="riccati")
    cap = 0.5 * float(np.linalg.norm(free.L))
    capped = dhinf(hdd3, beta=40.0, gain_bound=cap)
    assert capped.certified and np.linalg.norm(capped.L) <= cap
    assert capped.diagnostics.extra["radius"] > free.diagnostics.extra["radius"]  # slower
    with pytest.raises(afc.errors.InfeasibleBoundError, match="gain_bound"):
        dhinf(hdd3, radius=0.95, gain_bound=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"radius": 0.99, "damping": 0.5}, afc.errors.UnsupportedSystemError, "not convex"),
        ({"radius": 0.99, "pole_radius": 10.0}, afc.errors.UnsupportedSystemError, "not a disk"),
        ({"radius": 0.99, "noise_gain": 1.0}, afc.errors.UnsupportedSystemError, "noise"),
        ({"disk": (0.6, 0.5)}, afc.errors.RangeError, "unit disk"),
        ({"disk": (0.5, 0.4), "radius": 0.9}, afc.errors.RangeError, "not both"),
        ({"disk": (0.5, 0.4), "method": "sdp"}, afc.errors.RangeError, "Riccati route"),
    ],
)
def test_regions_that_do_not_carry_over_are_refused(hdd3, kwargs, error, match) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error, match=match):
        dhinf(hdd3, **kwargs)


# ---------------------------------------------------------------------- weights
def _dense_weighted(model, gain, weight) -> float:  # type: ignore[no-untyped-def]
    theta = np.linspace(0.0, np.pi, 40001)
    k = model.K_L(gain)
    return float(np.max(np.abs(weight(np.exp(1j * theta)) * k(np.exp(1j * theta)))))


def test_weighted_cascade_bound_is_proved_and_tighter_than_the_product(hdd3) -> None:  # type: ignore[no-untyped-def]
    import control

    from afcsynth.discrete.weighted import prove_weighted

    d = dhinf(hdd3, beta=40.0)
    # a weight that is large where |K_L| is small: 2 at z = −1, 0.02 at the harmonics
    w = control.tf([1.0, -0.98], [1.0, 0.0], TS)
    proof = prove_weighted(hdd3, d.L, w)
    dense = _dense_weighted(hdd3, d.L, w)
    assert proof.success and proof.weighted_norm == pytest.approx(dense, rel=1e-6)
    assert dense < proof.level == pytest.approx(1.01 * proof.weighted_norm)
    assert proof.level < 0.85 * proof.product_bound and proof.robust  # 0.0262 vs 0.0325
    assert "||W K_L||inf" in proof.summary() and "discrete time" in proof.summary()
    # through dhinf: the product bound sets β = ‖W‖∞, the cascade proof is attached
    dw = dhinf(hdd3, weight=w)
    rec = dw.diagnostics.extra["weighted"]
    assert dw.certified and rec["certified"] and rec["level"] < 1.0
    assert rec["weighted_norm"] == pytest.approx(_dense_weighted(hdd3, dw.L, w), rel=1e-6)


def test_continuous_or_mismatched_weights_are_refused(hdd3) -> None:  # type: ignore[no-untyped-def]
    import control

    with pytest.raises(afc.errors.UnsupportedSystemError, match="continuous-time"):
        dhinf(hdd3, weight=control.tf([1.0], [1.0, 1.0]))
    with pytest.raises(afc.errors.UnsupportedSystemError, match="dt"):
        dhinf(hdd3, weight=control.tf([1.0], [1.0, 0.5], 2 * TS))
    with pytest.raises(afc.errors.UnsupportedSystemError, match="stable"):
        dhinf(hdd3, weight=control.tf([1.0], [1.0, -1.5], TS))


def test_cli_passes_the_gain_bound_and_refuses_the_sector_by_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    from afcsynth.cli import main

    monkeypatch.chdir(tmp_path)
    args = ["design", str(HDD), "--method", "hinf", "--gain-bound", "0.03", "--json"]
    assert main(args) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["certified"] and np.linalg.norm(doc["L"]) <= 0.03
    assert main(["design", str(HDD), "--method", "hinf", "--damping", "0.5"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("afcsynth: error:") and "damping" in err and "not convex" in err
    assert len(err.strip().splitlines()) == 1

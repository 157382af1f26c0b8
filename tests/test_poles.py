"""Observer poles polished on the secular equation, against 60-digit eigenvalues."""

from __future__ import annotations

import importlib

import mpmath as mp
import numpy as np
import pytest

import afcsynth as afc
from afcsynth.poles import modal_form, observer_poles
from reliability.synthesis import campaign_case


def _reference_abscissa(model: afc.DisturbanceModel, gain: np.ndarray) -> float:
    with mp.workdps(60):
        m = mp.matrix(model.A_d.tolist()) - mp.matrix(gain.tolist()) * mp.matrix(model.C_d.tolist())
        return max(float(mp.re(e)) for e in mp.eig(m, left=False, right=False))


def _model(case: int) -> afc.DisturbanceModel:
    plant, basis, _ = campaign_case(20261213, case)
    return afc.reparameterize(plant, basis)


def test_modal_form_diagonalises_a_d() -> None:
    m = _model(0)
    v, lam = modal_form(m)
    assert np.max(np.abs(v @ np.diag(lam) @ np.conj(v).T - m.A_d)) < 1e-13
    assert np.max(np.abs(np.conj(v).T @ v - np.eye(m.size))) < 1e-15


@pytest.mark.parametrize("case", [153, 362])
@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e3])
def test_wide_span_gradient_poles_match_high_precision(case: int, scale: float) -> None:
    """|P̄1| spans ~1e9 here: eig reports these stable observers as unstable."""
    m = _model(case)
    gain = scale / float(np.sum(m.C_d**2)) * m.C_d.T
    ref = _reference_abscissa(m, gain)
    assert ref < 0
    got = float(np.max(observer_poles(m, gain).real))
    assert got == pytest.approx(ref, rel=1e-6)
    eig = float(np.max(np.linalg.eigvals(m.A_d - gain @ m.C_d).real))
    assert abs(eig - ref) > 10 * abs(ref)  # why the polishing is needed


def test_polishing_keeps_well_conditioned_poles() -> None:
    m = afc.reparameterize(
        afc.Plant.from_tf(([1, 2, -24], [1, 9, 26, 24])), afc.HarmonicBasis(10.0, 3)
    )
    d = afc.synthesis.place(m)
    want = afc.synthesis.default_poles(m)
    dist = np.abs(d.poles[:, None] - want[None, :])
    assert np.max(np.min(dist, axis=1)) < 1e-12 and np.max(np.min(dist, axis=0)) < 1e-12


def test_best_gradient_gamma_on_a_wide_span_plant() -> None:
    """Case 153: the search used to settle on γ ≈ 8e−16 with a computed decay of 0."""
    m = _model(153)
    d = afc.synthesis.best_gradient_gamma(m)
    ref = _reference_abscissa(m, d.L)
    assert ref < 0 and d.spectral_abscissa == pytest.approx(ref, rel=1e-6)


def _hamiltonian_abscissa(model: afc.DisturbanceModel, r: float) -> float:
    """Stable-half abscissa of the filter Hamiltonian [[A_dᵀ, −C_dᵀC_d/r], [−I, −A_d]]
    (Q = I), formed and solved in 60 digits from the floating-point data."""
    n = model.size
    with mp.workdps(60):
        a, c = mp.matrix(model.A_d.tolist()), mp.matrix(model.C_d.tolist())
        cc = c.T * c / mp.mpf(r)
        h = mp.zeros(2 * n, 2 * n)
        for i in range(n):
            for j in range(n):
                h[i, j], h[i, n + j], h[n + i, n + j] = a[j, i], -cc[i, j], -a[i, j]
            h[n + i, i] = -1
        ev = sorted((complex(e) for e in mp.eig(h, left=False, right=False)), key=lambda z: z.real)
    return max(z.real for z in ev[:n])


@pytest.mark.parametrize("case", [153, 755])
def test_kalman_spectral_route_matches_high_precision(case: int) -> None:
    """|P̄1| spans ~1e9: scipy's Riccati solution keeps a 1e−8 residual and puts the
    slowest pole at −5.6e−9 (case 153); the spectral-factor roots are exact."""
    m = _model(case)
    d = afc.synthesis.kalman(m, 1.0, 1e-2)
    assert "spectral-factor" in d.diagnostics.message
    assert d.spectral_abscissa == pytest.approx(_hamiltonian_abscissa(m, 1e-2), rel=1e-9)


def test_kalman_spectral_route_agrees_with_riccati_when_both_work() -> None:
    km = importlib.import_module("afcsynth.synthesis.kalman")  # the module, not the function

    m = afc.reparameterize(
        afc.Plant.from_tf(([1, 2, -24], [1, 9, 26, 24])), afc.HarmonicBasis(10.0, 3)
    )
    q, r = km.process_covariance(m, 1.0), 1e-2
    t = km._balancing(m, q, r)
    weights = km._modal_weights(m, q)
    assert weights is not None
    d = km._spectral_kalman(m, weights, r, m.A_d, m.C_d * t, q / np.outer(t, t), {}, "forced", 0.0)
    ref = afc.synthesis.kalman(m, 1.0, r)  # scipy's Riccati solver: an independent method
    assert "scipy" in ref.diagnostics.solver
    assert np.max(np.abs(d.L - ref.L)) <= 1e-12 * np.max(np.abs(ref.L))

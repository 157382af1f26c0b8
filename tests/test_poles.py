"""Observer poles polished on the secular equation, against 60-digit eigenvalues."""

from __future__ import annotations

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

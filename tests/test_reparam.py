"""Re-parameterisation (Section 3.3): M1 (3.16), C_d (4.19), ψ1 (3.23), Lemma 3.2."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import afcsynth as afc
from tests.conftest import P1_NMP, TRAPEZOID, TRIANGLE

# Example 4.3's printed C_d
C_D_PRINTED = [-1.0000, -0.7070, 0.6178, -0.1670, 0.7803, 0.2046, 0.6126]


def test_c_d_of_example_4_3_matches_the_thesis(nmp_plant: afc.Plant) -> None:
    model = afc.reparameterize(nmp_plant, afc.HarmonicBasis(10.0, 3, dc=True))
    np.testing.assert_allclose(model.C_d[0], C_D_PRINTED, atol=5e-5)
    assert model.interpolation_bound == pytest.approx(1.548268, rel=1e-6)


def test_m1_and_c_d_agree_with_direct_evaluation(nmp_plant: afc.Plant) -> None:
    basis = afc.HarmonicBasis(10.0, 3)
    model = afc.reparameterize(nmp_plant, basis)
    for i, w in enumerate(basis.omega):
        g = np.polyval(P1_NMP[0], 1j * w) / np.polyval(P1_NMP[1], 1j * w)
        blk = model.M1[1 + 2 * i : 3 + 2 * i, 1 + 2 * i : 3 + 2 * i]
        np.testing.assert_allclose(blk, [[g.real, -g.imag], [g.imag, g.real]], rtol=1e-13)
    # ψ1ᵀ(t)θ = C_d Φ(t) θ  (4.18)
    theta = np.arange(1.0, 8.0)
    for t in (0.0, 1.7, 8.3):
        lhs = model.psi1(t) @ theta
        rhs = (model.C_d @ basis.transition(t) @ theta).item()
        assert lhs == pytest.approx(rhs, rel=1e-13)


def test_psi1_is_the_steady_state_response_of_p1(nmp_plant: afc.Plant) -> None:
    """ψ1(t) = P1(s)φ(t) at steady state (3.23), by an independent ODE integration."""
    basis = afc.HarmonicBasis(10.0, 3)
    model = afc.reparameterize(nmp_plant, basis)
    a, b, c = nmp_plant.A, nmp_plant.B[:, 0], nmp_plant.C[0]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return (a @ x.reshape(3, -1) + np.outer(b, basis.regressor(t))).ravel()

    t_end = 30.0  # slowest pole -2: transient e^{-60}
    sol = solve_ivp(
        rhs,
        (0, t_end),
        np.zeros(3 * basis.size),
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
        dense_output=True,
    )
    for t in (27.0, 28.9, 30.0):
        y = c @ sol.sol(t).reshape(3, -1)
        np.testing.assert_allclose(y, model.psi1(t), atol=1e-8)


def test_lemma_3_2_in_the_frequency_domain(nmp_plant_p2: afc.Plant) -> None:
    """P1(jω_k)·θ_k = P2(jω_k)·θ_d,k − θ_r,k in complex form at every basis harmonic."""
    basis = afc.HarmonicBasis(10.0, 4)
    model = afc.reparameterize(nmp_plant_p2, basis)
    theta = model.equivalent_disturbance(TRAPEZOID, TRIANGLE)
    td, tr = afc.project(TRAPEZOID, basis), afc.project(TRIANGLE, basis)

    def cplx(v: np.ndarray) -> np.ndarray:
        return np.concatenate(([v[0]], v[1::2] - 1j * v[2::2]))

    lhs = model.p1 * cplx(theta)
    rhs = model.p2 * cplx(td) - cplx(tr)
    np.testing.assert_allclose(lhs, rhs, atol=1e-13)
    assert np.any(np.abs(model.p2 - model.p1) > 0.1)  # P2 really differs from P1


def test_lemma_3_2_by_simulation(nmp_plant_p2: afc.Plant) -> None:
    """Steady state of P1[φᵀθ] equals P2[d] − r in time (d, r truncated to the basis)."""
    basis = afc.HarmonicBasis(10.0, 4)
    model = afc.reparameterize(nmp_plant_p2, basis)
    theta = model.equivalent_disturbance(TRAPEZOID, TRIANGLE)
    td, tr = afc.project(TRAPEZOID, basis), afc.project(TRIANGLE, basis)
    p = nmp_plant_p2
    a, b, g, c = p.A, p.B[:, 0], p.G[:, 0], p.C[0]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        phi = basis.regressor(t)
        return np.concatenate((a @ x[:3] + b * (phi @ theta), a @ x[3:] + g * (phi @ td)))

    sol = solve_ivp(
        rhs, (0, 40.0), np.zeros(6), method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True
    )
    t = np.linspace(30.0, 40.0, 41)
    x = sol.sol(t)
    y1 = c @ x[:3]
    y2 = c @ x[3:] + p.J * (basis.regressor(t) @ td) - basis.regressor(t) @ tr
    np.testing.assert_allclose(y1, y2, atol=1e-8)
    assert np.max(np.abs(y1)) > 0.5


def test_zeros_on_a_harmonic_are_refused_naming_it() -> None:
    w2 = 2 * 2 * math.pi / 10.0
    num = np.polymul([1.0, 0.0, w2**2], [1.0, 5.0])  # zeros at ±jω_2
    den = np.polymul(np.polymul([1, 1], [1, 2]), [1, 3, 4])
    plant = afc.Plant.from_tf((num, den))
    with pytest.raises(afc.AssumptionA33Error, match="harmonic 2") as info:
        afc.reparameterize(plant, afc.HarmonicBasis(10.0, 3))
    assert info.value.harmonic == 2
    assert isinstance(info.value, afc.UnobservablePairError)
    # the same plant without harmonic 2 is fine
    afc.reparameterize(plant, afc.HarmonicBasis(10.0, [1, 3]))


def test_zero_dc_gain_is_refused_as_harmonic_0() -> None:
    plant = afc.Plant.from_tf(([1.0, 0.0], [1.0, 3.0, 2.0]))  # s/((s+1)(s+2))
    with pytest.raises(afc.AssumptionA33Error, match=r"harmonic 0.*dc=False"):
        afc.reparameterize(plant, afc.HarmonicBasis(1.0, 2, dc=True))
    afc.reparameterize(plant, afc.HarmonicBasis(1.0, 2, dc=False))


def test_estimator_checks_assumption_a34() -> None:
    prob = afc.load_spec("3.8")
    assert prob.injection is not None
    est = afc.reparameterize_estimator(prob.injection, prob.basis)
    assert est.M_W2.shape == (9, 9)
    # d enters at G with W2 having a zero at s = 2: fine; a plant whose W2 vanishes at DC is not
    p = afc.Plant([[-1.0]], [1.0], [1.0], G=[0.0], J=0.0)
    inj = p.output_injection(F=[0.0])
    with pytest.raises(afc.AssumptionA34Error, match="harmonic 0"):
        afc.reparameterize_estimator(inj, afc.HarmonicBasis(1.0, 1))


# ---------------------------------------------------------------- property tests
@st.composite
def stable_plants(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    n_real = draw(st.integers(0, 3))
    n_pair = draw(st.integers(0 if n_real else 1, 2))
    poles = [-draw(st.floats(0.05, 20.0)) for _ in range(n_real)]
    for _ in range(n_pair):
        re, im = -draw(st.floats(0.05, 10.0)), draw(st.floats(0.1, 20.0))
        poles += [complex(re, im), complex(re, -im)]
    nz = draw(st.integers(0, len(poles) - 1))
    zeros = [draw(st.floats(0.05, 10.0)) * draw(st.sampled_from([-1.0, 1.0])) for _ in range(nz)]
    gain = draw(st.floats(0.1, 10.0)) * draw(st.sampled_from([-1.0, 1.0]))
    return gain * np.real(np.poly(zeros)), np.real(np.poly(poles))


@settings(max_examples=60, deadline=None)
@given(tf=stable_plants(), period=st.floats(0.5, 50.0), n=st.integers(1, 6))
def test_det_m1_is_product_of_gains_3_17(
    tf: tuple[np.ndarray, np.ndarray], period: float, n: int
) -> None:
    plant = afc.Plant.from_tf(tf)
    basis = afc.HarmonicBasis(period, n)
    gains = plant.p1(basis.frequencies)
    m1 = afc.reparam.harmonic_matrix(gains, basis)
    logdet = np.linalg.slogdet(m1)
    expected = np.log(abs(gains[0].real)) + 2 * np.sum(np.log(np.abs(gains[1:])))
    assert logdet[1] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert logdet[0] == np.sign(gains[0].real)
    try:
        model = afc.reparameterize(plant, basis)
    except afc.AssumptionA33Error as exc:  # only for a numerically vanishing gain
        assert np.abs(gains[basis.orders.index(exc.harmonic)]) <= 1e-10 * np.abs(gains).max()
    else:
        assert np.all(np.abs(gains) > 0)
        np.testing.assert_allclose(
            model.M1 @ np.linalg.inv(model.M1), np.eye(basis.size), atol=1e-8
        )


@settings(max_examples=40, deadline=None)
@given(tf=stable_plants(), k=st.integers(1, 4), period=st.floats(1.0, 20.0))
# two realisation bugs hypothesis found: a cancellation against a double pole, and a
# zero pair split over two sections of a quadruple pole (tests/test_realise.py)
@example(tf=(np.array([-1.0, -1.0]), np.array([1.0, 2.0, 5.0])), k=1, period=1.0)
@example(tf=(np.array([-1.0, -3.0, -2.0]), np.array([1.0, 6.0, 9.0, 4.0])), k=1, period=1.0)
# an exact zero at ±jω_1 evaluated to 1.05e−10 of the largest gain (above the relative
# threshold): reparameterize compares such a gain with its rounding error as well
@example(
    tf=(np.array([-1.0]), np.array([1.0, 61.05941995989552, 1774.2817764574029,
        34699.80170558323, 481477.1662105037, 4325174.281855502, 22070077.952522423,
        49299294.86558956])),
    k=1, period=1.0,
)  # fmt: skip
def test_m1_is_singular_exactly_when_a_gain_vanishes(
    tf: tuple[np.ndarray, np.ndarray], k: int, period: float
) -> None:
    wk = 2 * math.pi * k / period
    num = np.polymul(tf[0], [1.0, 0.0, wk**2])
    den = np.polymul(tf[1], [1.0, 2.0, 1.0])  # keep it proper
    plant = afc.Plant.from_tf((num, den))
    basis = afc.HarmonicBasis(period, 4)
    gains = plant.p1(basis.frequencies)
    m1 = afc.reparam.harmonic_matrix(gains, basis)
    assert abs(np.linalg.det(m1[2 * k - 1 : 2 * k + 1, 2 * k - 1 : 2 * k + 1])) < 1e-20 * max(
        1.0, float(np.abs(gains).max()) ** 2
    )
    with pytest.raises(afc.AssumptionA33Error) as info:
        afc.reparameterize(plant, basis)
    assert info.value.harmonic == k


@settings(max_examples=40, deadline=None)
@given(
    tf=stable_plants(),
    g=st.lists(st.floats(-5, 5), min_size=8, max_size=8),
    j=st.floats(-3, 3),
)
def test_regression_form_is_independent_of_where_d_enters_3_24(
    tf: tuple[np.ndarray, np.ndarray], g: list[float], j: float
) -> None:
    base = afc.Plant.from_tf(tf)
    n = base.order
    other = afc.Plant(base.A, base.B, base.C, G=np.array(g[:n]), J=j, D=base.D)
    basis = afc.HarmonicBasis(7.0, 3)
    try:
        m_in = afc.reparameterize(base, basis)
    except afc.AssumptionA33Error:
        # a drawn plant whose gain rolls off by 1e10 across the harmonics: out of scope here
        assume(False)
    m_any = afc.reparameterize(other, basis)
    np.testing.assert_array_equal(m_in.C_d, m_any.C_d)
    np.testing.assert_array_equal(m_in.M1, m_any.M1)
    np.testing.assert_array_equal(m_in.A_d, m_any.A_d)
    # disturbance at the input (G = B, J = D): θ = θ_d − M1⁻ᵀθ_r
    rng = np.random.default_rng(0)
    td, tr = rng.normal(size=basis.size), rng.normal(size=basis.size)
    expected = td - np.linalg.solve(m_in.M1.T, tr)
    np.testing.assert_allclose(m_in.equivalent_theta(td, tr), expected, rtol=1e-9, atol=1e-9)


def test_equivalent_theta_rejects_wrong_sizes(nmp_plant: afc.Plant) -> None:
    model = afc.reparameterize(nmp_plant, afc.HarmonicBasis(10.0, 3))
    with pytest.raises(afc.DimensionError, match="theta_d must have 7 entries"):
        model.equivalent_theta([1.0, 2.0])


def test_model_arrays_are_read_only(nmp_plant: afc.Plant) -> None:
    model = afc.reparameterize(nmp_plant, afc.HarmonicBasis(10.0, 3))
    for arr in (model.C_d, model.M1, model.A_d, model.F_d, model.p1):
        with pytest.raises(ValueError):
            arr[0] = 1.0


def test_observer_matrices_are_eq_4_33(nmp_plant: afc.Plant) -> None:
    model = afc.reparameterize(nmp_plant, afc.HarmonicBasis(10.0, 3))
    gain = np.linspace(0.3, -0.4, model.size).reshape(-1, 1)
    a_l, l_d, f_d, d = model.observer_matrices(gain)
    np.testing.assert_array_equal(a_l, model.A_d - gain @ model.C_d)  # A_L of (4.33)
    np.testing.assert_array_equal(l_d, gain)
    np.testing.assert_array_equal(f_d, model.F_d)
    np.testing.assert_array_equal(d, [[0.0]])
    for out in (a_l, l_d, f_d, d):
        assert not out.flags.writeable
    # a 1-D gain is the same column
    np.testing.assert_array_equal(model.observer_matrices(gain.ravel())[0], a_l)
    k = model.K_L(gain)
    w = np.array([0.1, 0.7, 2.0])
    want = [(model.F_d @ np.linalg.solve(1j * x * np.eye(model.size) - a_l, gain))[0, 0] for x in w]
    np.testing.assert_allclose([complex(k(1j * x)) for x in w], want, rtol=1e-12)
    with pytest.raises(afc.DimensionError, match=r"L must have shape \(7, 1\)"):
        model.observer_matrices(np.ones(6))
    with pytest.raises(afc.NonFiniteError, match="L contains NaN"):
        model.observer_matrices(np.full(7, np.nan))

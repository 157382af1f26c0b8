"""Tests of afcsynth.norms: H-infinity norm (level-set algorithm) and sigma_max."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.linalg

from afcsynth.errors import DimensionError, ImproperSystemError, NonFiniteError
from afcsynth.norms import UnsupportedSystemError, hinf_norm, sigma_max

ABCD = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def random_stable(
    rng: np.random.Generator,
    n: int,
    p: int = 1,
    m: int = 1,
    zeta_min: float = 1e-2,
    d_prob: float = 0.5,
) -> ABCD:
    """Random stable (A, B, C, D): modal blocks under a random well-conditioned similarity.

    Complex pairs have natural frequency in [0.1, 10] and damping log-uniform in
    [zeta_min, 1); real poles lie in [-10, -0.1].
    """
    blocks = []
    k = 0
    while k < n:
        if n - k >= 2 and rng.random() < 0.6:
            wn = 10.0 ** rng.uniform(-1.0, 1.0)
            zeta = min(10.0 ** rng.uniform(math.log10(zeta_min), 0.0), 0.999)
            re, im = -zeta * wn, wn * math.sqrt(1.0 - zeta * zeta)
            blocks.append(np.array([[re, im], [-im, re]]))
            k += 2
        else:
            blocks.append(np.array([[-(10.0 ** rng.uniform(-1.0, 1.0))]]))
            k += 1
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    t = q @ np.diag(10.0 ** rng.uniform(-0.5, 0.5, n))
    a = np.linalg.solve(t, scipy.linalg.block_diag(*blocks) @ t)
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((p, n))
    d = rng.standard_normal((p, m)) if rng.random() < d_prob else np.zeros((p, m))
    return a, b, c, d


def ab13dd_norm(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    """Reference value from SLICOT AB13DD (through slycot).

    tol=1e-10 (python-control's default); with tol=1e-12 AB13DD was seen to return a
    value 0.14 % too small (at a frequency where sigma_max is exactly that value) on one
    of these random systems.
    """
    from slycot import ab13dd

    n = a.shape[0]
    p, m = d.shape
    jobd = "D" if np.any(d) else "Z"
    gpeak, _ = ab13dd("C", "I", "S", jobd, n, m, p, a, np.eye(n), b, c, d, 1e-10)
    return float(gpeak)


def assert_reproduces(system: object, value: float, peak: float, rtol: float = 1e-8) -> None:
    """sigma_max at the returned peak frequency gives the returned value."""
    at_peak = float(sigma_max(system, [peak])[0])
    assert at_peak == pytest.approx(value, rel=rtol)


# --------------------------------------------------------------------------
# Closed-form cases
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "system",
    [
        control.tf([1.0], [1.0, 1.0, 1.0]),
        control.ss(control.tf([1.0], [1.0, 1.0, 1.0])),
        ([[0.0, 1.0], [-1.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], 0.0),
    ],
    ids=["tf", "ss", "tuple"],
)
def test_second_order_resonance(system: object) -> None:
    value, peak = hinf_norm(system)
    assert value == pytest.approx(2.0 / math.sqrt(3.0), rel=1e-8)
    # The maximum is flat, so the argmax is only determined to ~sqrt(eps).
    assert peak == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-6)
    assert_reproduces(system, value, peak)


def test_first_order_peaks_at_dc() -> None:
    value, peak = hinf_norm(control.tf([1.0], [1.0, 1.0]))
    assert value == pytest.approx(1.0, rel=1e-12)
    assert peak == 0.0


@pytest.mark.parametrize(
    ("system", "pole_freq"),
    [
        (control.tf([1.0], [1.0, 0.0, 1.0]), 1.0),  # poles on the axis at +-j
        (control.tf([1.0], [1.0, -1.0]), 0.0),  # unstable real pole
        (control.tf([1.0], [1.0, 0.0]), 0.0),  # integrator
        (control.tf([1.0], [1.0, -0.2, 4.0]), math.sqrt(4.0 - 0.01)),  # unstable pair
        (([[0.0, 2.0], [-2.0, 0.0]], [[1.0], [0.0]], [[1.0, 0.0]], 0.0), 2.0),
    ],
)
def test_not_strictly_stable_is_infinite(system: object, pole_freq: float) -> None:
    value, peak = hinf_norm(system)
    assert value == math.inf
    assert peak == pytest.approx(pole_freq, rel=1e-12, abs=1e-12)


def test_lightly_damped_but_stable() -> None:
    # Poles at -5e-10 +- j: stable, peak 1/(2 zeta sqrt(1 - zeta^2)) = 1e9 at w ~ 1.
    for system in (
        control.tf([1.0], [1.0, 1e-9, 1.0]),
        ([[0.0, 1.0], [-1.0, -1e-9]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]]),
        control.ss(control.tf([1.0], [1.0, 1e-9, 1.0])),  # realization perturbed by TD04AD
    ):
        value, peak = hinf_norm(system)
        assert value == pytest.approx(1e9, rel=1e-6)
        assert peak == pytest.approx(1.0, abs=1e-6)
        assert_reproduces(system, value, peak)


def test_lightly_damped_exact_from_coefficients() -> None:
    # The 2x2 mode is kept as given (exact trace), so the response is exact here.
    system = control.tf([1.0], [1.0, 1e-9, 1.0])
    value, peak = hinf_norm(system)
    assert value == pytest.approx(1e9, rel=1e-12)
    assert peak == pytest.approx(1.0, abs=1e-9)
    assert sigma_max(system, [1.0])[0] == pytest.approx(1e9, rel=1e-12)


def test_slicot_ab13dd_documented_example() -> None:
    # SLICOT-Reference examples/data/AB13DD.dat (N=6, M=1, P=1, continuous, E=I,
    # JOBD='D' with D=0); examples/results/AB13DD.res:
    #   L_infty norm 0.5000000001D+06, peak frequency 0.1414213562D+01.
    a = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            [-0.5, -0.0002, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, -0.00002, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0, -2.0, -0.000002],
        ]
    )
    b = np.array([[1.0], [0.0], [1.0], [0.0], [1.0], [0.0]])
    c = np.array([[1.0, 0.0, 1.0, 0.0, 1.0, 0.0]])
    d = np.array([[0.0]])
    value, peak = hinf_norm((a, b, c, d))
    assert value == pytest.approx(5.000000001e5, rel=1e-9)
    assert peak == pytest.approx(1.414213562, rel=1e-9)
    assert_reproduces((a, b, c, d), value, peak)
    # Same through python-control objects.
    assert hinf_norm(control.ss(a, b, c, d))[0] == pytest.approx(value, rel=1e-12)


def test_triple_lightly_damped_pole_against_factored_evaluation() -> None:
    # (s^2 + 0.3 s + 2) / (s^2 + 1e-3 s + 1)^3 from its expanded coefficients; the
    # reference maximizes the factored form, which is evaluated accurately.
    den = np.polymul(np.polymul([1.0, 1e-3, 1.0], [1.0, 1e-3, 1.0]), [1.0, 1e-3, 1.0])
    system = control.tf([1.0, 0.3, 2.0], den)

    def factored(w: np.ndarray) -> np.ndarray:
        s = 1j * w
        return np.abs((s * s + 0.3 * s + 2.0) / ((1.0 - w) * (1.0 + w) + 1e-3 * s) ** 3)

    grid = np.linspace(0.999999, 1.000001, 20001)
    ref = float(np.max(factored(grid)))
    value, peak = hinf_norm(system)
    assert value == pytest.approx(ref, rel=1e-7)
    assert value >= ref * (1.0 - 1e-8)
    assert_reproduces(system, value, peak)


# --------------------------------------------------------------------------
# Feedthrough, static and degenerate systems
# --------------------------------------------------------------------------


def test_peak_at_infinity() -> None:
    value, peak = hinf_norm(control.tf([1.0, 1.0], [1.0, 2.0]))  # |G| rises to |D| = 1
    assert value == pytest.approx(1.0, rel=1e-12)
    assert peak == math.inf
    assert_reproduces(control.tf([1.0, 1.0], [1.0, 2.0]), value, peak)


def test_feedthrough_with_dc_peak() -> None:
    value, peak = hinf_norm(control.tf([1.0, 3.0], [1.0, 2.0]))  # 1.5 at DC, 1 at inf
    assert value == pytest.approx(1.5, rel=1e-12)
    assert peak == 0.0


def test_mimo_feedthrough_dominates() -> None:
    system = ([[-1.0]], [[1.0, 0.0]], [[1.0], [0.0]], [[0.0, 0.0], [0.0, 5.0]])
    value, _ = hinf_norm(system)
    assert value == pytest.approx(5.0, rel=1e-12)


@pytest.mark.parametrize(
    ("system", "expected"),
    [
        (control.ss([], [], [], [[3.0, 4.0]]), 5.0),
        (([], [], [], 2.0), 2.0),
        (control.tf([2.0], [4.0]), 0.5),
        (([[-1.0]], [[0.0]], [[1.0]], [[2.0]]), 2.0),  # B = 0: flat response
        (([[-1.0]], [[0.0]], [[1.0]], 0.0), 0.0),  # identically zero
    ],
)
def test_static_and_flat_systems(system: object, expected: float) -> None:
    value, peak = hinf_norm(system)
    assert value == pytest.approx(expected, rel=1e-12, abs=0.0)
    assert peak == 0.0


def test_mimo_closed_form() -> None:
    # G = diag(1/(s+1), 2/(s^2 + 0.2 s + 1)): sigma_max = max of the two moduli.
    a = scipy.linalg.block_diag([[-1.0]], [[0.0, 1.0], [-1.0, -0.2]])
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 2.0]])
    c = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    value, peak = hinf_norm((a, b, c, np.zeros((2, 2))))
    zeta = 0.1
    assert value == pytest.approx(2.0 / (2.0 * zeta * math.sqrt(1.0 - zeta**2)), rel=1e-8)
    assert peak == pytest.approx(math.sqrt(1.0 - 2.0 * zeta**2), rel=1e-6)


# --------------------------------------------------------------------------
# Cross-check against SLICOT AB13DD
# --------------------------------------------------------------------------


def test_random_systems_agree_with_ab13dd() -> None:
    pytest.importorskip("slycot")
    rng = np.random.default_rng(20240613)
    worst = 0.0
    for i in range(200):
        n = int(rng.integers(1, 9))
        p, m = (2, 2) if i % 8 == 0 else (1, 1)
        system = random_stable(rng, n, p, m)
        value, peak = hinf_norm(system)
        ref = ab13dd_norm(*system)
        worst = max(worst, abs(value - ref) / ref)
        assert value == pytest.approx(ref, rel=1e-6), (i, system)
        assert_reproduces(system, value, peak, rtol=1e-12)
    assert worst < 1e-6


def test_lightly_damped_random_systems_agree_with_ab13dd() -> None:
    pytest.importorskip("slycot")
    rng = np.random.default_rng(77)
    for i in range(60):
        n = int(rng.integers(2, 9))
        p, m = (2, 2) if i % 6 == 0 else (1, 1)
        system = random_stable(rng, n, p, m, zeta_min=1e-4)
        value, peak = hinf_norm(system)
        assert value == pytest.approx(ab13dd_norm(*system), rel=1e-6), (i, system)
        assert_reproduces(system, value, peak, rtol=1e-12)


def test_mimo_transfer_function_agrees_with_ab13dd() -> None:
    pytest.importorskip("slycot")
    g = control.tf(
        [[[1.0], [1.0]], [[2.0], [1.0, 1.0]]],
        [[[1.0, 1.0], [1.0, 2.0]], [[1.0, 3.0], [1.0, 0.4, 1.0]]],
    )
    value, _ = hinf_norm(g)
    ss = control.ss(g)
    assert value == pytest.approx(ab13dd_norm(ss.A, ss.B, ss.C, ss.D), rel=1e-8)


# --------------------------------------------------------------------------
# Lower-bound property and scaling invariance
# --------------------------------------------------------------------------


def test_not_below_dense_grid_maximum() -> None:
    rng = np.random.default_rng(5)
    grid = np.concatenate([[0.0], np.geomspace(1e-3, 1e3, 2000), [np.inf]])
    for i in range(100):
        n = int(rng.integers(1, 9))
        p, m = (2, 2) if i % 5 == 0 else (1, 1)
        system = random_stable(rng, n, p, m, zeta_min=1e-3)
        value, _ = hinf_norm(system)
        assert value >= float(np.max(sigma_max(system, grid))) * (1.0 - 1e-9), (i, system)


def test_badly_scaled_state_coordinates() -> None:
    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(2, 9))
        a, b, c, d = random_stable(rng, n, zeta_min=1e-3)
        ref, _ = hinf_norm((a, b, c, d))
        s = 10.0 ** np.linspace(-4.0, 4.0, n)
        rng.shuffle(s)
        scaled = (a * (s[None, :] / s[:, None]), b / s[:, None], c * s[None, :], d)
        value, peak = hinf_norm(scaled)
        assert value == pytest.approx(ref, rel=1e-7)
        assert_reproduces(scaled, value, peak)


def test_time_scaling_invariance() -> None:
    # G(s / 1e6) with damping 5e-10: stable, same peak value, frequency scaled.
    value, peak = hinf_norm(control.tf([1e-12], [1.0, 1e-15, 1e-12]))
    assert value == pytest.approx(1e9, rel=1e-9)
    assert peak == pytest.approx(1e-6, rel=1e-6)


# --------------------------------------------------------------------------
# sigma_max
# --------------------------------------------------------------------------


def test_sigma_max_matches_python_control() -> None:
    rng = np.random.default_rng(3)
    w = np.geomspace(1e-2, 1e2, 300)
    for p, m in [(1, 1), (2, 3), (3, 1)]:
        a, b, c, d = random_stable(rng, 12, p, m, zeta_min=1e-2, d_prob=1.0)
        resp = np.moveaxis(np.asarray(control.ss(a, b, c, d)(1j * w)).reshape(p, m, -1), -1, 0)
        ref = np.linalg.svd(resp, compute_uv=False)[:, 0]
        assert np.allclose(sigma_max((a, b, c, d), w), ref, rtol=1e-9, atol=0.0)


def test_sigma_max_shapes_and_special_frequencies() -> None:
    g = control.tf([1.0, 1.0], [1.0, 2.0])
    out = sigma_max(g, [[0.0, 1.0], [np.inf, -1.0]])
    assert out.shape == (2, 2)
    assert out[0, 0] == pytest.approx(0.5)
    assert out[1, 0] == pytest.approx(1.0)  # D
    assert out[0, 1] == pytest.approx(out[1, 1])  # real system: symmetric in w
    assert out[0, 1] == pytest.approx(math.sqrt(2.0 / 5.0))
    assert sigma_max(control.tf([1.0], [1.0, 0.0, 1.0]), [1.0])[0] == math.inf


def test_sigma_max_accurate_next_to_lightly_damped_pole() -> None:
    zeta = 1e-7
    g = control.tf([1.0], [1.0, 2.0 * zeta, 1.0])
    w = 1.0 + np.array([-1e-6, -1e-7, 0.0, 1e-7, 1e-6])
    # (1 - w)(1 + w) is free of cancellation, so this is accurate to a few ulps.
    exact = 1.0 / np.abs((1.0 - w) * (1.0 + w) + 2j * zeta * w)
    got = sigma_max(g, w)
    # At w = 1 the mode is hit exactly; elsewhere the response's condition number with
    # respect to w itself is |p| / |jw - p| ~ 1e7, so ~1e7 * eps is the attainable accuracy.
    assert got[2] == pytest.approx(exact[2], rel=1e-14)
    assert np.allclose(got, exact, rtol=1e-8, atol=0.0)


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------

GOOD_A = [[-1.0]]


@pytest.mark.parametrize(
    ("system", "error", "match"),
    [
        (([[np.nan]], [[1.0]], [[1.0]], 0.0), NonFiniteError, "A contains a non-finite"),
        ((GOOD_A, [[np.inf]], [[1.0]], 0.0), NonFiniteError, "B contains a non-finite"),
        ((GOOD_A, [[1.0]], [[1.0]], [[np.nan]]), NonFiniteError, "D contains"),
        (([[-1.0, 0.0]], [[1.0]], [[1.0]], 0.0), DimensionError, "A must be square"),
        ((GOOD_A, [[1.0], [2.0]], [[1.0]], 0.0), DimensionError, "B has shape"),
        ((GOOD_A, [[1.0]], [[1.0, 2.0]], 0.0), DimensionError, "C has shape"),
        ((GOOD_A, [[1.0]], [[1.0]], [[1.0, 2.0]]), DimensionError, "D has shape"),
        ((GOOD_A, [[1.0]], [[1.0]]), DimensionError, "length 3"),
        ((GOOD_A, [["x"]], [[1.0]], 0.0), DimensionError, "B has non-numeric"),
        (([[-1j]], [[1.0]], [[1.0]], 0.0), UnsupportedSystemError, "complex"),
        (control.tf([1.0, 2.0, 3.0], [1.0, 1.0]), ImproperSystemError, "improper"),
        ("1/(s+1)", UnsupportedSystemError, "unsupported system type str"),
    ],
)
def test_bad_input_raises_value_error(system: object, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        hinf_norm(system)
    with pytest.raises(ValueError):
        sigma_max(system, [1.0])


@pytest.mark.parametrize("rtol", [0.0, -1e-8, 1.0, math.nan, "tight"])
def test_bad_rtol_raises(rtol: object) -> None:
    with pytest.raises(ValueError, match="rtol"):
        hinf_norm(control.tf([1.0], [1.0, 1.0]), rtol=rtol)  # type: ignore[arg-type]


def test_sigma_max_rejects_nan_frequency() -> None:
    with pytest.raises(ValueError, match="w contains NaN"):
        sigma_max(control.tf([1.0], [1.0, 1.0]), [1.0, math.nan])


def test_every_input_form_gives_the_same_norm() -> None:
    """hinf_norm and sigma_max read systems through afcsynth.lti.state_space."""
    import afcsynth as afc

    num, den = [1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0]
    want = hinf_norm(control.tf(num, den))
    for system in ((num, den), afc.Plant.from_tf((num, den)), control.ss(control.tf(num, den))):
        got = hinf_norm(system)
        assert got[0] == pytest.approx(want[0], rel=1e-12)
        assert got[1] == pytest.approx(want[1], rel=1e-6)
        np.testing.assert_allclose(
            sigma_max(system, [0.0, 1.0]), sigma_max((num, den), [0.0, 1.0]), rtol=1e-12
        )


def test_discrete_systems_go_to_the_unit_circle_norm() -> None:
    """hinf_norm of a python-control system with dt > 0 is the discrete norm
    (afcsynth.norms_discrete); sigma_max, an s-plane evaluation, still refuses it."""
    from afcsynth.norms_discrete import hinf_norm_discrete

    sys_d = control.ss([[0.5, 0.2], [0.0, -0.3]], [[1.0], [1.0]], [[1.0, 0.0]], 0.0, 0.1)
    value, peak = hinf_norm(sys_d)
    want = hinf_norm_discrete(sys_d)
    assert value == pytest.approx(want[0], rel=1e-9) and peak == pytest.approx(want[1])
    # |G(e^{jθ})| on a fine grid never exceeds it, and reaches it
    theta = np.linspace(0.0, np.pi, 20001)
    grid = np.abs(np.asarray(control.frequency_response(sys_d, theta / 0.1).complex).ravel())
    assert grid.max() <= value * (1 + 1e-9) and grid.max() >= value * (1 - 1e-6)
    with pytest.raises(UnsupportedSystemError, match=r"dt=0\.1"):
        sigma_max(sys_d, [1.0])


@pytest.mark.parametrize("compiled", [False, True])
def test_a_peak_narrower_than_the_level_tests_crossings(
    monkeypatch: pytest.MonkeyPatch, compiled: bool
) -> None:
    """A 12-state modal system (one input, two outputs, six lightly damped modes, gain
    ~7e5) whose peak at 5.0927647 rad/s is narrower than the accuracy of the crossings the
    level test flags at (1 + rtol)·γ (5.092758 and 5.092773): their midpoint misses it.
    Both paths used to call the flags artefacts and return 4.1e−6 below the norm (AB13DD
    is 2.8e−6 low on it); Brent (Python) or a golden-section search (kernel) between the
    crossings finds the peak. Reference: a 20 001-point grid within ±1e−6 of the peak."""
    from afcsynth import _norm_compiled, norms
    from benchmarks import norms_plants

    if compiled and not _norm_compiled.AVAILABLE:
        pytest.skip("afcsynth._hinf_small not built")
    monkeypatch.setattr(norms, "COMPILED", compiled)
    rng = np.random.default_rng(5)
    for i in range(93):
        system = norms_plants.block_triangular(rng, i)  # the 93rd is the case
    value, peak = hinf_norm(system)
    grid = np.linspace(peak * (1 - 1e-6), peak * (1 + 1e-6), 20001)
    best = float(np.max(sigma_max(system, grid)))
    assert value >= best * (1 - 1e-8)
    assert value == pytest.approx(best, rel=1e-12)
    assert value == pytest.approx(683994.3154369928, rel=1e-12)
    assert_reproduces(system, value, peak, rtol=1e-12)

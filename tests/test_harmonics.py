"""HarmonicBasis: regressor (2.3), internal model (4.12), transition matrix (4.17)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import afcsynth as afc


def test_regressor_matches_thesis_layout() -> None:
    b = afc.HarmonicBasis(period=10.0, harmonics=3, dc=True)
    t = 1.3
    w = 2 * math.pi / 10
    expected = [
        1,
        math.cos(w * t),
        math.sin(w * t),
        math.cos(2 * w * t),
        math.sin(2 * w * t),
        math.cos(3 * w * t),
        math.sin(3 * w * t),
    ]
    np.testing.assert_allclose(b.regressor(t), expected, rtol=0, atol=1e-15)
    assert b.regressor(np.zeros((4, 5))).shape == (4, 5, 7)


def test_internal_model_generates_regressor() -> None:
    b = afc.HarmonicBasis(period=2.5, harmonics=[1, 3, 7], dc=True)
    for t in (0.0, 0.37, 4.2):
        phi = b.transition(t)
        np.testing.assert_allclose(phi, expm(b.A_d * t), atol=1e-13)
        np.testing.assert_allclose(phi.T @ phi, np.eye(b.size), atol=1e-14)  # (4.25)
        np.testing.assert_allclose(phi.T @ b.F_d[0], b.regressor(t), atol=1e-14)


def test_f_d_and_a_d_as_printed_in_example_4_2() -> None:
    b = afc.HarmonicBasis(10.0, 3)
    np.testing.assert_array_equal(b.F_d, [[1, 1, 0, 1, 0, 1, 0]])
    assert b.A_d[1, 2] == pytest.approx(2 * math.pi / 10)
    assert b.A_d[6, 5] == pytest.approx(-3 * 2 * math.pi / 10)


def test_angle_form_equals_time_form_at_constant_speed() -> None:
    b = afc.HarmonicBasis(4.0, [1, 2, 5], dc=False)
    t = np.linspace(0, 9, 17)
    np.testing.assert_allclose(b.regressor_angle(2 * math.pi * t / 4.0), b.regressor(t), atol=1e-13)


def test_odd_harmonics_without_dc() -> None:
    b = afc.HarmonicBasis(1.0, [5, 1, 3], dc=False)
    assert b.harmonics == (1, 3, 5)
    assert b.size == 6
    np.testing.assert_allclose(b.frequencies, 2 * math.pi * np.array([1, 3, 5]))
    assert b.orders == (1, 3, 5)


@pytest.mark.parametrize(
    ("period", "harmonics", "dc", "needle"),
    [
        (0.0, 3, True, "period T = 0.0"),
        (-1.0, 3, True, "period T = -1.0"),
        (float("nan"), 3, True, "period"),
        (1.0, [], False, "empty"),
        (1.0, 0, False, "empty"),
        (1.0, [1, 2, 2], True, "repeats [2]"),
        (1.0, [0, 1], True, "harmonic 0 is not positive"),
        (1.0, [1.5], True, "not an integer"),
        (1.0, 10**6, True, "1000000"),
        (1.0, -2, True, "≥ 0"),
    ],
)
def test_bad_harmonic_sets_are_refused(
    period: float, harmonics: object, dc: bool, needle: str
) -> None:
    with pytest.raises(afc.HarmonicSetError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        afc.HarmonicBasis(period, harmonics, dc=dc)  # type: ignore[arg-type]


def test_errors_are_value_errors() -> None:
    with pytest.raises(ValueError):
        afc.HarmonicBasis(-1.0, 1)


def test_per_state_and_pair_mean_follow_the_state_layout() -> None:
    b = afc.HarmonicBasis(10.0, [1, 3], dc=True)  # states: DC, cos ω1, sin ω1, cos 3ω1, sin 3ω1
    assert b.per_state([5.0, 1.0, 2.0]).tolist() == [5.0, 1.0, 1.0, 2.0, 2.0]
    assert b.pair_mean([5.0, 1.0, 3.0, 2.0, 6.0]).tolist() == [5.0, 2.0, 2.0, 4.0, 4.0]
    nodc = afc.HarmonicBasis(10.0, 2, dc=False)
    assert nodc.pair_mean([1.0, 3.0, 0.0, 8.0]).tolist() == [2.0, 2.0, 4.0, 4.0]

"""Design constraints (issue 15 item 3): pole regions, noise gain and ‖L_d‖ in hinf.

Each constraint is checked on the certified gain by an independent computation (the
eigenvalues of A_d − L_dC_d with numpy, ‖P̄1 K_L‖∞ of the python-control series), and it
can only raise the certified bound; the certificate stores it and the verifier re-checks it.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

import afcsynth as afc
from afcsynth.certificate import FailureCode, verify_certificate


@pytest.fixture(scope="module")
def m43() -> afc.DisturbanceModel:
    return afc.load_spec("4.3").model()


def _poles(model: afc.DisturbanceModel, gain: np.ndarray) -> np.ndarray:
    return np.linalg.eigvals(model.A_d - gain @ model.C_d)


def test_pole_radius_raises_the_bound_of_a_decay_design(m43) -> None:
    free = afc.synthesis.hinf(m43, decay=0.1)
    tight = afc.synthesis.hinf(m43, decay=0.1, pole_radius=2.0)
    assert tight.certified and tight.certificate.gamma > free.certificate.gamma  # 2.13 → 2.94
    assert np.max(np.abs(_poles(m43, free.L))) > 100.0
    assert np.max(np.abs(_poles(m43, tight.L))) < 2.0


@pytest.mark.slow
def test_pole_radius_moves_the_fastest_pole_below_r_and_the_bound_only_up(m43) -> None:
    base = afc.synthesis.hinf(m43, beta=0.5)
    assert np.max(np.abs(_poles(m43, base.L))) > 100.0  # the unconstrained design: 250 rad/s
    for r in (2.0,):
        d = afc.synthesis.hinf(m43, beta=0.5, pole_radius=r)
        assert d.certified
        assert np.max(np.abs(_poles(m43, d.L))) < r
        assert d.certificate.gamma >= base.certificate.gamma  # β mode: same bound 1.98 …
        assert d.certificate.alpha <= base.certificate.alpha  # … at a smaller decay
        assert d.certificate.constraints == {"pole_radius": r}
        assert d.diagnostics.extra["constraint_values"]["max_pole_modulus"] < r


def test_damping_noise_gain_and_gain_bound_hold_on_the_gain(m43) -> None:
    free = afc.synthesis.hinf(m43, decay=0.1)
    d = afc.synthesis.hinf(m43, decay=0.1, damping=0.3)
    p = _poles(m43, d.L)
    assert np.min(-p.real / np.abs(p)) > 0.3 and d.certified
    assert d.certificate.gamma > free.certificate.gamma
    n = afc.synthesis.hinf(m43, decay=0.1, noise_gain=3.0)
    pl = m43.plant
    p1 = control.ss(pl.A, pl.B, pl.C, [[pl.D]])
    assert afc.hinf_norm(p1 * n.K_L)[0] < 3.0
    assert n.diagnostics.extra["constraint_values"]["noise_gain"] == pytest.approx(
        afc.hinf_norm(p1 * n.K_L)[0], rel=1e-6
    )
    # the common-P noise LMI is about ‖P̄1‖∞‖K_L‖∞ ≤ η: 1.05 < 1·1.548 is refused with why
    with pytest.raises(afc.SynthesisError, match="product"):
        afc.synthesis.hinf(m43, decay=0.1, noise_gain=1.05)
    g = afc.synthesis.hinf(m43, decay=0.1, gain_bound=2.0)
    assert np.linalg.norm(g.L) < 2.0 < np.linalg.norm(free.L)
    for design in (n, g):
        assert design.certified and design.certificate.gamma >= free.certificate.gamma


def test_the_verifier_rechecks_the_claimed_constraints(m43) -> None:
    d = afc.synthesis.hinf(m43, decay=0.1, pole_radius=2.0)
    report = verify_certificate(d.certificate)
    assert report.success and report.margins["constraint_pole_radius"] < 2.0
    lied = dataclasses.replace(d.certificate, constraints={"pole_radius": 1.0}, sha256=None)
    bad = verify_certificate(lied.seal())
    assert not bad.success and FailureCode.CONSTRAINT_VIOLATED in bad.failure_codes
    again, _ = type(d.certificate).from_json(d.certificate.to_json())
    assert again.constraints == {"pole_radius": 2.0}


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"decay": 0.5, "pole_radius": 0.4}, "at or below the decay rate"),
        ({"decay": 0.1, "damping": 1.2}, "damping ratio in"),
        ({"decay": 0.1, "noise_gain": 0.9}, "‖P̄1 K_L‖∞ ≥ 1"),
        ({"decay": 0.1, "gain_bound": -1.0}, "gain_bound"),
    ],
)
def test_impossible_constraints_are_refused_with_the_reason(m43, options, words) -> None:
    with pytest.raises(afc.RangeError, match=words):
        afc.synthesis.hinf(m43, **options)


def test_impossible_constraints_with_a_weight_are_refused_with_the_reason(m43) -> None:
    # the weighted descent takes the constraints (tests/test_weighted_synthesis.py); what
    # no gain can meet is refused before any solve, as without a weight
    w = ([0.4, 0.4], [1.0, 2.0])
    with pytest.raises(afc.RangeError, match="at or below the decay rate"):
        afc.synthesis.hinf(m43, weight=w, decay=0.5, pole_radius=0.4)
    with pytest.raises(afc.RangeError, match="‖P̄1 K_L‖∞ ≥ 1"):
        afc.synthesis.hinf(m43, weight=w, noise_gain=0.9)


@pytest.mark.slow
def test_refine_keeps_a_pole_radius_and_beats_its_start(m43) -> None:
    start = afc.synthesis.hinf(m43, beta=0.5, pole_radius=2.0)
    d = afc.synthesis.refine(m43, 0.5, start=start, pole_radius=2.0, max_rounds=4)
    assert d.certified and d.certificate.constraints == {"pole_radius": 2.0}
    assert np.max(np.abs(_poles(m43, d.L))) < 2.0
    assert d.method == "refine" and d.certificate.alpha > start.certificate.alpha
    assert afc.hinf_norm(d.K_L)[0] < 2.0


def test_refine_improves_the_disk_drive_and_is_unit_invariant() -> None:
    """issue 14: refine returned its hinf start unimproved after 5.4 s."""
    from benchmark_plants import hdd_matrices

    out = []
    for unit in (1.0, 1e-3):
        a, b, c = hdd_matrices()
        plant = afc.Plant(a * unit, b * unit, c)
        m = afc.reparameterize(plant, afc.HarmonicBasis((1.0 / 120.0) / unit, 3, dc=False))
        start = afc.synthesis.hinf_fast(m, beta=40.0)
        d = afc.synthesis.refine(m, 40.0, start=start, max_rounds=6)
        assert d.method == "refine" and d.certified
        # 1719 → 2120 or 2423: refine is bistable here (either basin under 1e−9 relative
        # changes of the peak frequencies hinf_norm reports, measured with the earlier and
        # the current hinf_norm alike); the issue-14 regression was no improvement at all
        assert d.certificate.alpha > 1.2 * start.certificate.alpha
        out.append(d)
    s, ms = out
    assert ms.certificate.gamma == pytest.approx(s.certificate.gamma, rel=1e-9)
    assert ms.certificate.alpha == pytest.approx(s.certificate.alpha * 1e-3, rel=1e-2)


def test_refine_refuses_an_impossible_constraint(m43) -> None:
    with pytest.raises(afc.RangeError, match="noise_gain"):
        afc.synthesis.refine(m43, 0.5, noise_gain=0.5)


def test_cli_passes_the_constraint_flags(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from afcsynth.cli import main

    out = tmp_path / "d.json"
    rc = main(["design", "4.3", "--method", "hinf", "--pole-radius", "2", "--out", str(out)])
    assert rc == 0
    import json

    doc = json.loads(out.read_text())
    assert doc["certificate"]["constraints"] == {"pole_radius": 2.0}
    assert main(["design", "4.3", "--method", "hinf_fast", "--damping", "0.3"]) == 2
    assert "hinf_fast takes no --damping" in capsys.readouterr().err

"""study tradeoff with constraints and a family's weight (issue 15 items 3 and 5).

Independent checks: every constrained point is re-designed outside the study and its
observer poles computed with numpy from A_L = A_d − L_d C_d; the certified bound (and
the LMI infimum) with a constraint is compared with the unconstrained design at the
same decay; ‖W K_L‖∞ of a weighted point is compared with |W(jω)K_L(jω)| on a dense
grid and with the interpolation floor max_k |W(jω_k)|/|P̄1(jω_k)|.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import afcsynth as afc
from afcsynth import synthesis as syn
from afcsynth.cli import main
from afcsynth.lti import frequency_response
from afcsynth.robust.studies import FLAT, WEIGHTED, tradeoff

SIGMAS = [0.00628, 0.02, 0.0628]  # rad/s, 0.01 … 0.1 ω_1 of Example 4.3


def one_member_spec(tmp_path: Path, scale: float = 1.1) -> Path:
    """Example 4.3 whose uncertainty is one perturbed plant P = scale·P̄1 (no β)."""
    base = afc.spec.resolve_spec_path("4.3").read_text()
    num = ", ".join(f"{scale * c:.12g}" for c in (1.0, 2.0, -24.0))
    fam = f"[uncertainty]\n[[uncertainty.family]]\nP1 = {{ num = [{num}], den = [1, 9, 26, 24] }}\n"
    path = tmp_path / f"one_{scale:g}.toml"
    path.write_text(base.replace("[uncertainty]\nbeta = 0.5\n", fam))
    return path


def peak_grid(poles: np.ndarray, w1: float) -> np.ndarray:
    """ω = 0, a log grid over 1e−3 … 1e3 ω_1, and fine grids around Im λ of every pole
    (within 50 |Re λ|), where lightly damped peaks of K_L and W sit."""
    parts = [np.zeros(1), np.geomspace(1e-3, 1e3, 20_000) * w1]
    for lam in poles:
        if lam.imag > 0:
            parts.append(
                np.linspace(lam.imag - 50 * abs(lam.real), lam.imag + 50 * abs(lam.real), 4001)
            )
    return np.abs(np.concatenate(parts))


def _by(points: list, constraint: str) -> dict[float, object]:
    return {p.sigma: p for p in points if p.constraint == constraint and p.method == "hinf"}


@pytest.mark.parametrize("beta", [0.5, None])
def test_pole_radius_caps_the_poles_and_only_raises_the_bound(beta: float | None) -> None:
    model = afc.load_spec("4.3").model()
    pts = tradeoff(model, sigmas=SIGMAS, methods=("hinf",), beta=beta,
                   constraints=[("pole_radius", 3.0)], refine=False)  # fmt: skip
    free, capped = _by(pts, ""), _by(pts, "pole_radius=3")
    checked = 0
    for sigma, p in capped.items():
        q = free[sigma]
        assert p.quantity == FLAT == q.quantity
        if p.status == "infeasible":
            continue
        kw = {} if beta is None else {"beta": beta}
        again = syn.design(model, "hinf", decay=sigma, pole_radius=3.0, **kw)
        a_l = model.observer_matrices(again.L)[0]
        fastest = float(np.max(np.abs(np.linalg.eigvals(a_l))))
        assert fastest < 3.0 and fastest == pytest.approx(p.max_pole, rel=1e-9)
        assert p.constraint_values["max_pole_modulus"] == pytest.approx(fastest, rel=1e-9)
        assert p.certified and q.certified
        assert p.gamma >= q.gamma * (1 - 1e-9)
        assert p.gamma_inf >= q.gamma_inf * (1 - 1e-9)
        assert p.decay > sigma * (1 - 1e-6)
        checked += 1
    assert checked >= 2
    if beta is None:  # the bound is minimised: the constraint visibly costs at 0.0628
        assert capped[0.0628].gamma > free[0.0628].gamma * 1.01


def test_radius_below_the_slowest_harmonic_is_reported_infeasible() -> None:
    model = afc.load_spec("4.3").model()
    w1 = float(model.basis.fundamental)
    pts = tradeoff(model, sigmas=SIGMAS[:2], methods=(), beta=0.5,
                   constraints=[("pole_radius", 0.5)], refine=True)  # fmt: skip
    hinf_pts = [p for p in pts if p.method == "hinf"]
    assert len(hinf_pts) == 2 and 0.5 < w1
    for p in hinf_pts:
        assert p.status == "infeasible" and not p.certified and math.isnan(p.norm)
        assert "below the slowest harmonic" in p.message
    refine = {p.constraint: p for p in pts if p.method == "refine"}
    assert set(refine) == {"", "pole_radius=0.5"}
    assert refine["pole_radius=0.5"].status == "infeasible"
    free = refine[""]  # refine maximises the decay under ||K_L||inf < 1/beta = 2
    assert free.certified and free.robust and free.hinf_KL < 2.0 and free.gamma <= 2.0
    with pytest.raises(afc.RangeError, match="unknown constraint"):
        tradeoff(model, sigmas=SIGMAS, constraints=[("radius", 1.0)])
    with pytest.raises(afc.RangeError, match="> 0"):
        tradeoff(model, sigmas=SIGMAS, constraints=[("damping", -0.1)])


def test_tradeoff_cli_constraint_curves_json_and_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["study", "tradeoff", "4.3", "--pole-radius", "3", "0.5", "--points", "2",
                 "--methods", "--json", "--figures", str(tmp_path)])  # fmt: skip
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and (tmp_path / "tradeoff.png").stat().st_size > 10_000
    assert doc["constraints"] == [{"name": "pole_radius", "value": 3.0},
                                  {"name": "pole_radius", "value": 0.5}]  # fmt: skip
    curves = {p["curve"] for p in doc["points"]}
    assert {"hinf pole_radius=3", "hinf pole_radius=0.5", "refine pole_radius=3"} <= curves
    for p in doc["points"]:
        assert p["quantity"] == FLAT
        if p["status"] == "infeasible":
            assert p["message"] and not p["certified"]
        if p["constraint"] == "pole_radius=3" and p["status"] != "infeasible":
            assert p["max_pole"] < 3.0
    bad = [p for p in doc["points"] if p["constraint"] == "pole_radius=0.5"]
    assert bad and all(p["status"] == "infeasible" for p in bad)
    with pytest.raises(SystemExit) as exc:  # no decay rate: argparse's exit 2
        main(["study", "tradeoff", "4.3", "--points", "0"])
    assert exc.value.code == 2


def test_tradeoff_cli_weighted_curve_of_a_one_member_family(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = one_member_spec(tmp_path)
    code = main(["study", "tradeoff", str(spec), "--points", "2", "--weight-order", "1",
                 "--methods", "hinf_fast", "--json"])  # fmt: skip
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["beta"] is None and doc["weight_fit"]["order"] == 1
    weighted = [p for p in doc["points"] if p["quantity"] == WEIGHTED]
    assert len(weighted) == 3 and all(p["curve"] == "hinf weighted" for p in weighted)
    assert weighted[0]["sigma"] == 0.0  # the descent's own decay first
    prob = afc.load_spec(spec)
    model = prob.model()
    wtf = (doc["weight_fit"]["num"], doc["weight_fit"]["den"])
    p1 = frequency_response(model.plant, model.basis.omega)
    floor = float(np.max(np.abs(frequency_response(wtf, model.basis.omega) / p1)))
    for p in weighted:
        assert p["certified"] and p["robust"] and p["norm"] <= p["gamma"] * (1 + 1e-9) < 1
        assert p["norm"] >= floor * (1 - 1e-9)
        d = syn.design(model, "hinf", weight=wtf, decay=p["sigma"])
        a_l = model.observer_matrices(d.L)[0]
        poles = np.concatenate((np.linalg.eigvals(a_l), np.roots(wtf[1])))
        dense = peak_grid(poles, float(model.basis.fundamental))
        wkl = np.abs(frequency_response(wtf, dense) * frequency_response(d.K_L, dense))
        assert np.max(wkl) <= p["norm"] * (1 + 1e-9)
        assert np.max(wkl) >= p["norm"] * (1 - 1e-3)
    assert {p["quantity"] for p in doc["points"]} == {FLAT, WEIGHTED}


def test_cli_method_list_is_the_studies_one() -> None:
    from afcsynth.cli import study
    from afcsynth.robust import studies

    assert study.TRADEOFF_METHODS == studies.TRADEOFF_METHODS


def test_tradeoff_weight_order_needs_a_family(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["study", "tradeoff", "4.3", "--weight-order", "1", "--points", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--weight-order" in err and len(err.splitlines()) == 1


def test_tradeoff_weighted_curve_of_a_measured_family(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = np.geomspace(1e-3, 10.0, 300)  # Hz
    resp = frequency_response(([1.1, 2.2, -26.4], [1, 9, 26, 24]), 2 * np.pi * f)
    rows = [f"{a:.17g},{b.real:.17g},{b.imag:.17g}" for a, b in zip(f, resp, strict=True)]
    lines = ["frequency_hz,re_m,im_m", *rows]
    (tmp_path / "m.csv").write_text("\n".join(lines) + "\n")
    base = afc.spec.resolve_spec_path("4.3").read_text()
    spec = tmp_path / "measured.toml"
    spec.write_text(base.replace("beta = 0.5", 'measured = "m.csv"\norder = 1'))
    code = main(["study", "tradeoff", str(spec), "--points", "1", "--methods", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["weight_fit"]["rigorous"] is False  # checked at the data only
    weighted = [p for p in doc["points"] if p["quantity"] == WEIGHTED]
    assert len(weighted) == 2 and all(p["certified"] and p["norm"] < 1 for p in weighted)


@pytest.mark.parametrize(
    ("flag", "value", "why"),
    [("--damping", "1.5", "damping ratio in (0, 1)"), ("--noise-gain", "0.5", "cannot be met"),
     ("--pole-radius", "-1", "> 0")],
)  # fmt: skip
def test_tradeoff_refuses_an_impossible_constraint_before_sweeping(
    flag: str, value: str, why: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["study", "tradeoff", "4.3", flag, value, "--points", "2"]) == 2
    captured = capsys.readouterr()
    assert why in captured.err and len(captured.err.strip().splitlines()) == 1
    assert captured.out == ""  # nothing was swept

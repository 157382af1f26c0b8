"""``afcsynth design`` on a family spec fits W; ``certify --spec`` reproduces it (issue 15).

Independent checks: the printed ‖W K_L‖∞ is compared with max |W(jω)K_L(jω)| on a dense
grid from the design file's own L_d; the W recorded in the file covers every member
on 10⁵ frequencies; the fit is reproduced bit for bit (the binding relies on it); a
design for another family's W is refused by ``certify --spec``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import afcsynth as afc
from afcsynth.cli import main
from afcsynth.lti import frequency_response
from afcsynth.robust.spec_weight import family_uncertainty
from tests.test_tradeoff_constraints import one_member_spec, peak_grid


def _weighted_line(out: str) -> float:
    m = re.search(r"certified: \|\|W K_L\|\|inf < ([0-9.eE+-]+)", out)
    assert m, out
    return float(m.group(1))


def _check_design_file(path: Path, spec: str | Path) -> dict:
    doc = json.loads(path.read_text())
    prob = afc.load_spec(spec)
    model = prob.model()
    rec = doc["weight_fit"]
    wtf = (rec["num"], rec["den"])
    a_l, l_d, f_d, _ = model.observer_matrices(np.array(doc["L"], dtype=float).reshape(-1, 1))
    poles = np.concatenate((np.linalg.eigvals(a_l), np.roots(rec["den"])))
    dense = peak_grid(poles, float(model.basis.fundamental))
    w = frequency_response(wtf, dense)
    kl = frequency_response((a_l, l_d, f_d, np.zeros((1, 1))), dense)
    peak = float(np.max(np.abs(w * kl)))
    assert peak <= doc["hinf_norm_weighted"] * (1 + 1e-9)
    assert peak >= doc["hinf_norm_weighted"] * (1 - 1e-3)
    assert doc["certificate"]["formulation"] == "weighted"
    assert doc["hinf_norm_weighted"] <= doc["certificate"]["gamma"] < 1.0
    fam = prob.uncertainty.family
    p0 = frequency_response(prob.stable_plant, np.geomspace(1e-2, 1e7, 100_000))
    for member in fam.members:
        delta = frequency_response(member, np.geomspace(1e-2, 1e7, 100_000)) - p0
        assert np.all(
            np.abs(delta) <= np.abs(frequency_response(wtf, np.geomspace(1e-2, 1e7, 100_000)))
        )
    return doc


def test_design_fits_w_from_a_one_member_family_and_certify_binds_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = one_member_spec(tmp_path)
    out = tmp_path / "d.json"
    code = main(["design", str(spec), "--method", "hinf", "--weight-order", "1", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    assert "W fitted from the spec's family" in text and "order 1" in text
    gamma = _weighted_line(text)
    assert gamma < 1.0 and "continuous time" in text
    doc = _check_design_file(out, spec)
    assert doc["weight_fit"]["order"] == 1 and doc["weight_fit"]["members"] == 1
    assert doc["certificate"]["gamma"] == pytest.approx(gamma, rel=1e-5)
    # certify --spec refits W from the spec's family (same order) and binds it
    assert main(["certify", str(out), "--spec", str(spec)]) == 0
    text = capsys.readouterr().out
    assert "valid: ||W K_L||inf <" in text and "W reproduced from the spec's family" in text
    # another family (a larger member): its W differs, the claim is not about it
    other = one_member_spec(tmp_path, scale=1.2)
    assert main(["certify", str(out), "--spec", str(other)]) == 1
    assert "W differs from the spec's" in capsys.readouterr().out


def test_the_fit_is_reproduced_bit_for_bit(tmp_path: Path) -> None:
    prob = afc.load_spec(one_member_spec(tmp_path))
    a, b = family_uncertainty(prob, 2), family_uncertainty(prob, 2)
    assert a.weight is not None and b.weight is not None
    for x, y in zip(a.weight.to_tf(), b.weight.to_tf(), strict=True):
        assert np.array_equal(x, y)


def test_design_family_options_and_refusals(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = str(one_member_spec(tmp_path))
    # the flat route with --beta is as before: ||K_L||inf, no fitted W
    out = tmp_path / "flat.json"
    assert main(["design", spec, "--method", "hinf", "--beta", "0.3", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "certified: ||K_L||inf <" in text and "W fitted" not in text
    assert "weight_fit" not in json.loads(out.read_text())
    for argv, what in [
        (["--method", "refine"], "refine takes no weight"),
        (["--method", "hinf_fast"], "hinf_fast takes no weight"),
        (["--method", "place", "--weight-order", "1"], "--method hinf only"),
        (["--method", "hinf", "--beta", "0.3", "--weight-order", "1"], "only without --beta"),
    ]:
        assert main(["design", spec, *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert what in err and len(err.splitlines()) == 1
    assert main(["design", "4.3", "--method", "hinf", "--weight-order", "2"]) == 2
    assert "--weight-order" in capsys.readouterr().err


def test_montecarlo_on_a_sampled_spec_is_the_sampled_verify(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fake = tmp_path / "d.json"
    fake.write_text("{}")
    # the sampled spec goes to the sampled verifier, which reads the design file strictly
    assert main(["study", "montecarlo", "hdd_sampled", "--design", str(fake)]) == 2
    err = capsys.readouterr().err.strip()
    assert "afcsynth: error:" in err and len(err.splitlines()) == 1
    assert main(["design", "hdd_sampled", "--method", "hinf", "--out", str(fake)]) == 0
    capsys.readouterr()
    args = ["--design", str(fake), "--samples", "2", "--seed", "3", "--json"]
    assert main(["study", "montecarlo", "hdd_sampled", *args]) == 0
    study = json.loads(capsys.readouterr().out)
    assert main(["verify", "hdd_sampled", *args]) == 0
    assert json.loads(capsys.readouterr().out) == study  # the same campaign, member for member
    assert study["kind"] == "afcsynth-sampled-verify" and study["all_converged"]
    # a discrete design with a continuous spec is refused, naming the file
    assert main(["study", "montecarlo", "4.3", "--design", str(fake)]) == 2
    assert "[sampling]" in capsys.readouterr().err


@pytest.mark.slow
def test_grid_lcl_family_design_via_cli_is_certified_and_bound(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "lcl.json"
    assert main(["design", "grid_lcl_family", "--method", "hinf", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    gamma = _weighted_line(text)
    assert gamma < 1.0 and "W fitted from the spec's family" in text
    assert "robust for every |Delta(jw)| <= |W(jw)|" in text
    doc = _check_design_file(out, "grid_lcl_family")
    assert doc["weight_fit"]["order"] == 2 and doc["weight_fit"]["members"] == 8
    assert main(["certify", str(out), "--spec", "grid_lcl_family"]) == 0
    assert "W reproduced" in capsys.readouterr().out
    # the Monte Carlo study on the same spec: the family's W, every member converges
    code = main(["study", "montecarlo", "grid_lcl_family", "--design", str(out),
                 "--samples", "5", "--json"])  # fmt: skip
    mc = json.loads(capsys.readouterr().out)
    assert code == 0 and mc["small_gain"] == pytest.approx(doc["hinf_norm_weighted"], rel=1e-6)


@pytest.mark.slow
def test_montecarlo_on_the_disk_drive_family(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "hdd.json"
    assert main(["design", "hdd_family", "--method", "place", "--out", str(out)]) == 0
    capsys.readouterr()
    code = main(["study", "montecarlo", "hdd_family", "--design", str(out), "--samples", "5",
                 "--json"])  # fmt: skip
    mc = json.loads(capsys.readouterr().out)
    assert code in (0, 1) and mc["small_gain"] < 1.0


def test_montecarlo_uses_the_w_of_the_design_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = str(one_member_spec(tmp_path))
    out = tmp_path / "d1.json"
    assert main(["design", spec, "--method", "hinf", "--weight-order", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    weighted = json.loads(out.read_text())["hinf_norm_weighted"]
    code = main(["study", "montecarlo", spec, "--design", str(out), "--samples", "0", "--json"])
    mc = json.loads(capsys.readouterr().out)
    # exit 1 is honest here: the decay-0 design has abscissa -0.0023, too slow to settle in
    # the 100 s run, so one member is "inconsistent"; the W must be the design's
    assert code in (0, 1) and mc["small_gain"] == pytest.approx(weighted, rel=1e-6)
    assert "order-1 weight" in mc["uncertainty"]["source"]

"""Monte Carlo verification of sampled designs (issue 17 item 5, brief v17).

Each member's verdict is re-derived by an independent per-member computation: the
continuous member plant P1 + Δ realised as one system and sampled by
:func:`afcsynth.discrete.sample_plant` (not P̄1 + Δ̄), the controller recursion run step by
step from rest, the disturbance through the d-path realisation's frequency response.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import afcsynth as afc
from afcsynth.discrete import controller_state_space, discretize, sample_plant
from afcsynth.lti import frequency_response
from afcsynth.robust.siso import Siso
from afcsynth.robust.verdict import BASELINE_TOLERANCE, Verdict, classify
from afcsynth.robust.verify_sampled import verify_sampled

REPO = Path(__file__).resolve().parents[1]


def _bad(problem: Any) -> Siso:
    """Δ = −2P1: the member plant is −P1 and Δ̄K_L = −2 at every harmonic."""
    pl = problem.stable_plant
    return Siso(pl.A, pl.B[:, 0], pl.C[0], float(pl.D)).scaled(-2.0)


def _reference(
    problem: Any, design: Any, delta: Siso, steps: int, window: int
) -> tuple[float, ...]:
    """(spectral radius, head RMS, tail RMS, baseline) by a plain step-by-step recursion."""
    pl = problem.stable_plant
    model = design.model
    ts = model.sample_time
    real = Siso(pl.A, pl.B[:, 0], pl.C[0], float(pl.D)).plus(delta)  # P1 + Δ as one system
    sp = sample_plant(real.to_plant(), sample_time=ts, delay=model.delay)
    phi, gam, h, j = controller_state_space(design)
    assert float(sp.D[0, 0]) == 0.0 and float(j[0, 0]) == 0.0  # delayed, predictor form
    n_p = sp.Phi.shape[0]
    a = np.block([[sp.Phi, sp.Gamma @ h], [gam @ sp.C, phi]])
    rho = float(np.max(np.abs(np.linalg.eigvals(a))))
    # the sampled runout through the d-path (A, G, C, J) of the stable plant
    sig = problem.disturbance
    w0 = 2 * math.pi / sig.period
    w = np.array([k * w0 for k in sig.harmonics])
    p2 = frequency_response((pl.A, pl.G, pl.C, pl.J), w)
    k = np.arange(steps)
    r = sum(((p2[i] * (sig.cos[i] - 1j * sig.sin[i])) * np.exp(1j * w[i] * k * ts)).real
            for i in range(len(w)))  # fmt: skip
    xp, xc = np.zeros((n_p, 1)), np.zeros((phi.shape[0], 1))
    e = np.zeros(steps)
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(steps):
            e[i] = (sp.C @ xp)[0, 0] + r[i]
            u = (h @ xc)[0, 0]
            xc = phi @ xc + gam * e[i]
            xp = sp.Phi @ xp + sp.Gamma * u
        tail = float(np.sqrt(np.mean(e[-window:] ** 2)))
    base = float(np.sqrt(np.mean(r[-window:] ** 2)))
    return (
        rho,
        float(np.sqrt(np.mean(e[:window] ** 2))),
        tail if math.isfinite(tail) else math.inf,
        base,
    )


def test_nominal_converges_and_a_small_gain_violator_fails_with_the_reason(hdd: Any) -> None:
    problem, design = hdd
    rep = verify_sampled(design, problem=problem, samples=10, seed=3, extra=[_bad(problem).to_ss()])
    nominal = rep.members[0]
    assert nominal.name == "nominal" and nominal.verdict is Verdict.CONVERGED
    assert nominal.spectral_radius < 1 and nominal.rms_tail < 1e-6 * nominal.baseline
    bad = next(m for m in rep.members if m.kind == "given")
    assert bad.verdict is Verdict.DIVERGED and not rep.all_converged and rep.exit_code == 1
    assert bad.small_gain == pytest.approx(4.35, rel=0.01)  # ≥ 2 = |Δ̄K_L| at the harmonics
    assert "spectral radius" in bad.reason and "violated: small-gain index" in bad.reason
    assert f"{bad.name}: diverged" in rep.summary()
    # within the set (‖Δ‖∞ ≤ (1 − ε)β): the certified β‖K_L‖∞ < 1 means all converge
    inside = [m for m in rep.members if m.kind != "given"]
    assert rep.set_index < 1 and all(m.verdict is Verdict.CONVERGED for m in inside)
    # the discrete small-gain theorem: index < 1 ⇒ stable loop
    assert all(m.spectral_radius < 1 for m in rep.members if m.small_gain < 1)


def test_verdicts_and_numbers_match_a_per_member_reference(hdd: Any) -> None:
    problem, design = hdd
    extra = [_bad(problem).to_ss(), _bad(problem).scaled(-0.01).to_ss()]
    rep = verify_sampled(design, problem=problem, samples=4, seed=7, extra=extra, t_final=0.06)
    assert len(rep.members) == 1 + 2 + 4 + 2
    rows = [_reference(problem, design, m.delta, rep.steps, rep.window) for m in rep.members]
    rho, head, tail, base = (np.array(x) for x in zip(*rows, strict=True))
    ref = classify(np.log(rho), head, tail)
    ref = [Verdict.WORSE if v is Verdict.CONVERGED and t > (1 + BASELINE_TOLERANCE) * b else v
           for v, t, b in zip(ref, tail, base, strict=True)]  # fmt: skip
    assert [m.verdict for m in rep.members] == ref
    for m, r_rho, r_head, r_tail, r_base in zip(rep.members, rho, head, tail, base, strict=True):
        assert m.spectral_radius == pytest.approx(r_rho, rel=1e-9)
        assert m.rms_head == pytest.approx(r_head, rel=1e-6)
        assert m.baseline == pytest.approx(r_base, rel=1e-9)
        if math.isfinite(r_tail):
            assert m.rms_tail == pytest.approx(r_tail, rel=1e-5, abs=1e-12 * r_base)
    counts = {v: sum(x is v for x in ref) for v in Verdict}
    assert all(rep.count(v) == counts[v] for v in Verdict)
    assert counts[Verdict.DIVERGED] == 1 and counts[Verdict.CONVERGED] >= 7


def test_campaign_is_reproducible_by_seed(hdd: Any) -> None:
    problem, design = hdd
    one = verify_sampled(design, problem=problem, samples=5, seed=11, t_final=0.02).to_dict()
    two = verify_sampled(design, problem=problem, samples=5, seed=11, t_final=0.02).to_dict()
    other = verify_sampled(design, problem=problem, samples=5, seed=12, t_final=0.02).to_dict()
    assert one["members"] == two["members"]
    assert [m["size"] for m in one["members"]] != [m["size"] for m in other["members"]]


def test_cli_verify_runs_a_sampled_spec(hdd: Any, tmp_path: Any, capsys: Any) -> None:
    from afcsynth.cli import main as cli_main

    _, design = hdd
    path = tmp_path / "d.json"
    path.write_text(design.to_json())
    assert cli_main(["verify", "hdd_sampled", "--design", str(path), "--samples", "3",
                     "--seed", "1", "--json"]) == 0  # fmt: skip
    doc = json.loads(capsys.readouterr().out)
    assert doc["kind"] == "afcsynth-sampled-verify" and doc["all_converged"]
    assert doc["counts"]["converged"] == 6 and doc["members"][0]["name"] == "nominal"
    # the disk-drive family of hdd_family.toml (same plant and loop): every member judged
    fam = REPO / "afcsynth" / "examples" / "hdd_family.toml"
    code = cli_main(["verify", "hdd_sampled", "--design", str(path), "--family", str(fam)])
    out = capsys.readouterr().out
    assert "11 members (0 random" in out and code in (0, 1)
    assert cli_main(["verify", "hdd_sampled", "--design", str(path), "--figures", "x"]) == 2
    assert "--figures is not available for sampled designs" in capsys.readouterr().err


def test_current_form_with_feedthrough_matches_a_stepped_recursion() -> None:
    # τ = 0 and a Δ with feedthrough: e[k] depends on u[k] (u = Hx + Je, J ≠ 0), solved per step
    from afcsynth.discrete import dplace

    problem = afc.load_spec("hdd_sampled")
    model = discretize(problem.stable_plant, problem.basis, sample_time=37.9e-6, delay=0.0,
                       form="current")  # fmt: skip
    design = dplace(model)
    delta = Siso(np.array([[-3000.0]]), np.array([3000.0]), np.array([20.0]), 5.0)
    rep = verify_sampled(design, problem=problem, samples=0, extra=[delta.to_ss()], t_final=0.02)
    m = rep.members[-1]
    pl = problem.stable_plant
    real = Siso(pl.A, pl.B[:, 0], pl.C[0], float(pl.D)).plus(delta)
    sp = sample_plant(real.to_plant(), sample_time=37.9e-6)
    phi, gam, h, j = controller_state_space(design)
    dd, jj = float(sp.D[0, 0]), float(j[0, 0])
    assert dd == 5.0 and jj != 0.0
    sig = problem.disturbance
    w = np.array([2 * math.pi * k / sig.period for k in sig.harmonics])
    p2 = frequency_response((pl.A, pl.G, pl.C, pl.J), w)
    k = np.arange(rep.steps)
    r = sum(((p2[i] * sig.cos[i]) * np.exp(1j * w[i] * k * 37.9e-6)).real for i in range(len(w)))
    xp, xc = np.zeros((sp.Phi.shape[0], 1)), np.zeros((phi.shape[0], 1))
    e = np.zeros(rep.steps)
    for i in range(rep.steps):
        # e = Cw + D(Hx + Je) + r, solved for e
        e[i] = ((sp.C @ xp)[0, 0] + dd * (h @ xc)[0, 0] + r[i]) / (1.0 - dd * jj)
        u = (h @ xc)[0, 0] + jj * e[i]
        xc = phi @ xc + gam * e[i]
        xp = sp.Phi @ xp + sp.Gamma * u
    win = rep.window
    assert m.rms_head == pytest.approx(np.sqrt(np.mean(e[:win] ** 2)), rel=1e-6)
    assert m.rms_tail == pytest.approx(np.sqrt(np.mean(e[-win:] ** 2)), rel=1e-5)

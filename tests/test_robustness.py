"""Robustness verification (Section 4.4): Monte Carlo and worst-case Δ, in-process or on Dask.

The reference facts are the thesis's: Corollary 4.1 (‖K_L‖∞ < 1/β ⇒ convergence for
every stable ‖Δ‖∞ < β), Example 4.3's plant and eigenvalue-placement gain
(‖K_L‖∞ ≈ 4.10 > 1/β = 2), Example 3.6's Δ = −0.5/(s+1)·P1 with γ = 0.15. Every
batched number is checked against an independent route (python-control frequency
responses, the simulator's own loop assembly and exact engine, ``error_map``).
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import control
import numpy as np
import pytest
from matplotlib.figure import Figure

import afcsynth as afc
from afcsynth import synthesis as syn
from afcsynth.analysis import error_map, frequency_response, robust_stability
from afcsynth.cli import main as cli_main
from afcsynth.controllers import DobAfc
from afcsynth.errors import SpecError, UnstablePlantError
from afcsynth.robust import (
    DeltaSpec,
    ExecutorError,
    RobustnessReport,
    Siso,
    UncertaintySet,
    Verdict,
    as_siso,
    classify,
    construct_destabilizer,
    fit_weight,
    loop_data,
    random_deltas,
    shapes,
    structured_deltas,
    verify_command,
    verify_robustness,
    worst_case_search,
)
from afcsynth.robust.batch import (
    DeltaStack,
    abscissa,
    assemble,
    nyquist_margin,
    propagate,
)
from afcsynth.robust.evaluate import realise
from afcsynth.robust.plots import plot_nyquist, plot_rms_histogram
from afcsynth.robust.verify import _base_loop
from afcsynth.simulate import Loop
from afcsynth.simulate.engine_exact import closed_loop_matrices
from tests.conftest import P1_NMP

BETA = 0.5
REPO = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------- shared fixtures
@pytest.fixture(scope="module")
def problem() -> afc.Problem:
    return afc.load_spec("4.3")


@pytest.fixture(scope="module")
def model(problem: afc.Problem) -> afc.DisturbanceModel:
    return problem.model()


@pytest.fixture(scope="module")
def fast(model: afc.DisturbanceModel) -> syn.GainDesign:
    return syn.hinf_fast(model, beta=BETA)


@pytest.fixture(scope="module")
def placed(model: afc.DisturbanceModel) -> syn.GainDesign:
    return syn.place(model)


@pytest.fixture(scope="module")
def fast_report(problem: afc.Problem, fast: syn.GainDesign) -> RobustnessReport:
    return verify_robustness(problem, fast, beta=BETA, samples=200, seed=0)


@pytest.fixture(scope="module")
def place_report(problem: afc.Problem, placed: syn.GainDesign) -> RobustnessReport:
    return verify_robustness(problem, placed, beta=BETA, samples=40, seed=0)


def _data(problem: afc.Problem, design: syn.GainDesign, uset: UncertaintySet | None = None):
    model = design.model
    uset = uset or UncertaintySet.norm_bound(BETA)
    return loop_data(model, design.L, uset, _base_loop(problem, model), t_final=100.0)


def _ss_norm(delta: Siso) -> float:
    return afc.hinf_norm(delta.to_ss())[0]


# ---------------------------------------------------------------------- building blocks
def test_siso_algebra_matches_python_control() -> None:
    g1 = Siso([[-1.0, 2.0], [-2.0, -1.0]], [1.0, 0.5], [0.3, -0.2], 0.1)
    g2 = Siso([[-3.0]], [1.0], [2.0], -0.4)
    w = np.array([0.0, 0.3, 1.0, 2.2, 10.0])
    ref1 = frequency_response(g1.to_ss(), w)
    ref2 = frequency_response(g2.to_ss(), w)
    assert np.allclose(g1.freqresp(w), ref1, rtol=1e-13)
    assert np.allclose(g1.then(g2).freqresp(w), ref1 * ref2, rtol=1e-12)
    assert np.allclose(g1.plus(g2).freqresp(w), ref1 + ref2, rtol=1e-12)
    num, den = g1.to_tf()
    assert np.allclose(np.polyval(num, 1j * w) / np.polyval(den, 1j * w), ref1, rtol=1e-12)
    assert Siso.static(-0.3).hinf() == (0.3, 0.0)
    assert as_siso(P1_NMP).freqresp(np.array([0.0]))[0] == pytest.approx(-1.0)


@pytest.mark.parametrize("phase", np.linspace(-math.pi, math.pi, 13))
def test_allpass_with_phase_hits_the_phase_with_the_exact_norm(phase: float) -> None:
    w = 2.6273
    ap = shapes.allpass_with_phase(w, phase, 0.37)
    value = ap.freqresp(np.array([w]))[0]
    assert abs(value) == pytest.approx(0.37, rel=1e-12)
    assert abs(np.angle(value * np.exp(-1j * phase))) < 2.5e-3
    assert ap.hinf()[0] == pytest.approx(0.37, rel=1e-8)
    assert ap.is_stable()


def test_resonance_and_biquad_shapes() -> None:
    res = shapes.resonance(1.3, 0.02, math.radians(60.0), 0.8)
    v = res.freqresp(np.array([1.3]))[0]
    assert v == pytest.approx(0.8 * np.exp(1j * math.radians(60.0)), rel=1e-12)
    bq = shapes.biquad(0.2, 1.5, 0.3, -0.7, 0.4)
    s = 1j * np.array([0.0, 0.9, 4.0])
    w0sq = 0.2**2 + 1.5**2
    ref = (0.3 * s**2 - 0.7 * math.sqrt(w0sq) * s + 0.4 * w0sq) / (s**2 + 0.4 * s + w0sq)
    assert np.allclose(bq.freqresp(s.imag), ref, rtol=1e-12)


def test_uncertainty_sets(fast: syn.GainDesign) -> None:
    u = UncertaintySet.norm_bound(BETA)
    assert u.contains(([0.49], [1.0])) and not u.contains(([0.51], [1.0]))
    assert u.size(([-0.5, -1.0, 12.0], [1, 10, 35, 50, 24])) == pytest.approx(1.0, abs=1e-9)
    assert not u.contains(([1.0], [1.0, -1.0]))  # unstable Δ is outside
    index, _ = u.small_gain_index(fast.K_L)
    assert index == pytest.approx(BETA * robust_stability(fast.model, fast.L, beta=BETA).norm)
    with pytest.raises(UnstablePlantError):
        UncertaintySet.weighted(([1.0], [1.0, -2.0]))
    w = UncertaintySet.weighted(([0.5, 0.2], [1.0, 1.0]))
    member = w.embed(shapes.lag(3.0, 0.9))
    assert w.size(member) == pytest.approx(0.9, rel=1e-6)
    with pytest.raises(afc.RangeError, match="beta must be > 0"):
        UncertaintySet.norm_bound(-1.0)


def _family() -> list[control.TransferFunction]:
    p1 = control.tf(*P1_NMP)
    out = []
    for k in (0.9, 1.0, 1.1):
        for tau in (0.0, 0.05, 0.1):
            if (k, tau) != (1.0, 0.0):
                out.append(k * p1 * control.tf([1.0], [tau, 1.0]))
    return out


def test_family_gives_beta_and_a_covering_weight() -> None:
    family = _family()
    dense = np.geomspace(1e-3, 1e3, 200_001)
    p1 = frequency_response(control.ss(control.tf(*P1_NMP)), dense)
    peaks = [np.abs(frequency_response(control.ss(p), dense) - p1).max() for p in family]
    ub = UncertaintySet.from_family(P1_NMP, family, kind="norm")
    assert ub.beta == pytest.approx(max(peaks) * (1 + 1e-6), rel=1e-8)
    assert all(ub.contains(m) for m in ub.members)
    fine = np.geomspace(1e-3, 1e4, 5000)
    for order in (1, 2):
        uw = UncertaintySet.from_family(P1_NMP, family, kind="weight", order=order)
        fit = uw.fit
        assert fit is not None and fit.coverage >= 1.0 and fit.exact
        assert uw.weight is not None and uw.weight.is_stable() and uw.weight.order == order
        bound = uw.bound(fine)
        for m in uw.members:
            assert np.all(np.abs(m.freqresp(fine)) <= bound * (1 + 1e-9))
            assert uw.size(m) < 1.0
        assert fit.tightness < (1.2 if order == 2 else 1.5)  # a real fit, not a huge bound
    second = fit_weight(list(ub.members), 2)
    assert second.weight.order == 2


def test_random_members_are_seeded_and_scaled_into_the_set(
    problem: afc.Problem, fast: syn.GainDesign
) -> None:
    a = random_deltas(np.random.default_rng(5), 60, band=(0.06, 40.0))
    b = random_deltas(np.random.default_rng(5), 60, band=(0.06, 40.0))
    c = random_deltas(np.random.default_rng(6), 60, band=(0.06, 40.0))
    assert all(np.array_equal(x.system.A, y.system.A) for x, y in zip(a, b, strict=True))
    assert not all(
        x.system.A.shape == y.system.A.shape and np.array_equal(x.system.A, y.system.A)
        for x, y in zip(a, c, strict=True)
    )
    assert {s.system.order for s in a} == {1, 2, 3, 4}
    assert 0.3 < np.mean([s.target == 1 - 1e-3 for s in a]) < 0.7  # half on the boundary
    data = _data(problem, fast)
    for spec in a[:25]:
        delta, size, norm = realise(data, spec)
        assert delta.is_stable()
        measured = _ss_norm(delta)
        assert measured < BETA * (1 - 1e-3) * (1 + 1e-7)
        assert measured == pytest.approx(norm, rel=1e-7) and size < 1.0


def test_weighted_members_stay_below_the_weight(problem: afc.Problem, fast: syn.GainDesign) -> None:
    uw = UncertaintySet.from_family(P1_NMP, _family(), kind="weight", order=2)
    data = _data(problem, fast, uw)
    w = np.geomspace(1e-3, 1e3, 3000)
    specs = random_deltas(np.random.default_rng(1), 20, band=(0.06, 40.0))
    for spec in specs:
        delta, size, _ = realise(data, spec)
        assert np.all(np.abs(delta.freqresp(w)) <= size * uw.bound(w) * (1 + 1e-7))


def test_structured_members(fast: syn.GainDesign) -> None:
    om = list(fast.model.basis.omega)
    peak = afc.hinf_norm(fast.K_L)[1]
    freqs = [*om, peak]
    g = frequency_response(fast.K_L, np.array(freqs)) * BETA
    specs = structured_deltas(freqs, list(g), om)
    kinds = {s.kind for s in specs}
    assert kinds == {"gain", "lag", "allpass", "resonance", "aligned"}
    assert len({s.name for s in specs}) == len(specs)
    aligned = [s for s in specs if s.kind == "aligned"]
    assert len(aligned) == len(freqs)
    for spec, w, gw in zip(aligned, freqs, g, strict=True):
        # Δ̃(jω) points K_L Δ straight at −1
        v = gw * spec.system.freqresp(np.array([w]))[0]
        assert abs(np.angle(-v)) < 2.5e-3


# ---------------------------------------------------------------------- batched loop
@pytest.mark.parametrize("spec_name", ["4.3", "3.6"])
def test_batched_loop_is_the_simulators_loop(spec_name: str) -> None:
    prob = afc.load_spec(spec_name)
    model = prob.model()
    design = syn.gradient(model, 0.15)
    data = loop_data(
        model, design.L, UncertaintySet.norm_bound(BETA), _base_loop(prob, model), t_final=60.0
    )
    deltas = [
        Siso.static(-0.3),
        shapes.lag(2.0, 0.4),
        Siso([[-1.0, 2.0], [-2.0, -1.0]], [1.0, 0.3], [0.2, -0.1], 0.1),
    ]
    for delta in deltas:
        stack = DeltaStack.of([delta])
        f, g, he, d_ew = assemble(data, stack)
        loop = Loop.from_problem(prob, delta=delta.to_plant())
        f_ref, g_ref = closed_loop_matrices(loop, DobAfc(model, design.L), True)
        assert np.array_equal(f[0], f_ref) and np.array_equal(g[0], g_ref)
        poles = error_map(model, design.L, delta.to_ss()).poles
        assert abscissa(f)[0] == pytest.approx(float(np.max(poles.real)), abs=1e-9)
        head, tail = propagate(data, f, g, he, d_ew)
        sim = afc.simulate(prob, design, delta=delta.to_plant(), t_final=60.0)
        period = model.basis.period
        # trapezoidal rule on the batch's grid against the simulator's Gauss quadrature
        assert head[0] == pytest.approx(sim.rms("e", 0.0, period), rel=5e-3)
        assert tail[0] == pytest.approx(sim.rms("e", 60.0 - period, 60.0), rel=5e-3)


def test_nyquist_margin_is_the_distance_of_K_L_delta_to_minus_one(
    problem: afc.Problem, fast: syn.GainDesign
) -> None:
    data = _data(problem, fast)
    deltas = [shapes.allpass(1.7, -0.45), shapes.resonance(2.0, 0.05, 1.0, 0.4)]
    for delta in deltas:
        got = nyquist_margin(data, DeltaStack.of([delta]))[0]
        ref = np.abs(1 + frequency_response(fast.K_L, data.w) * delta.freqresp(data.w)).min()
        assert got == pytest.approx(ref, rel=1e-9)


def test_verdicts() -> None:
    v = classify(np.array([-0.1, 0.2, -0.1, 0.2, -1.0]), np.array([1, 1, 1, 1, 0.0]),
                 np.array([0.1, 5, 2, 0.5, 0.0]))  # fmt: skip
    assert v == [
        Verdict.CONVERGED,
        Verdict.DIVERGED,
        Verdict.INCONSISTENT,
        Verdict.INCONSISTENT,
        Verdict.CONVERGED,
    ]
    assert "t_final" in Verdict.INCONSISTENT.advice


# ---------------------------------------------------------------------- Example 4.3, β = 0.5
def test_certified_design_survives_random_and_structured_members(
    fast: syn.GainDesign, fast_report: RobustnessReport
) -> None:
    r = fast_report
    assert fast.certified and r.certified
    assert r.hinf_KL < 1 / BETA and r.small_gain < 1.0
    assert r.random_samples == 200 and len(r.table.select("random")) == 200
    assert r.samples > 200 and r.all_converged and r.converged == r.samples
    assert r.diverged == 0 and r.inconsistent == 0 and r.exit_code == 0
    assert r.success is True and r.to_dict()["success"] is True
    for kind in ("gain", "lag", "allpass", "resonance", "aligned"):
        assert r.table.select(kind) and all(s.converged for s in r.table.select(kind))
    # small-gain theorem: |1 + K_LΔ| ≥ 1 − ‖K_L‖‖Δ‖ — the worst member attains nearly that
    assert np.all(r.table.margin >= 1.0 - r.table.small_gain - 1e-9)
    assert 0.0 < r.worst_margin < 0.05
    assert r.worst_sample.kind == "aligned"
    assert np.all(r.table.delta_norm < BETA)
    assert r.worst_abscissa < 0.0


def test_worst_case_search_on_the_certified_design_still_converges(
    fast_report: RobustnessReport,
) -> None:
    wc = fast_report.worst_case
    assert wc is not None and wc.method == "searched"
    assert wc.measured_size < 1.0 and _ss_norm(wc.delta) < BETA
    assert wc.abscissa < 0.0 and wc.converged
    # the search finds a slower loop than the nominal one
    assert wc.abscissa > fast_report.nominal_abscissa
    tr = wc.trace
    assert tr is not None and tr.engine == "exact"
    assert tr.rms("e", 90.0, 100.0) < 0.2 * tr.rms("e", 0.0, 10.0)


def test_placement_design_is_destabilised_by_a_constructed_delta(
    problem: afc.Problem, placed: syn.GainDesign, place_report: RobustnessReport
) -> None:
    assert afc.hinf_norm(placed.K_L)[0] == pytest.approx(4.10, abs=0.01)
    data = _data(problem, placed)
    minimal = construct_destabilizer(data, amplitudes=1)
    assert minimal is not None
    # the smallest member of the construction: (1 + 2 %)/‖K_L‖∞ ≈ 0.249, well inside β
    norm = _ss_norm(minimal.delta)
    assert norm == pytest.approx(1.02 / afc.hinf_norm(placed.K_L)[0], rel=1e-6) and norm < BETA
    assert minimal.abscissa > 0.0
    assert not error_map(placed.model, placed.L, minimal.delta.to_ss()).internally_stable

    wc = place_report.worst_case
    assert wc is not None and wc.method == "constructed"
    assert _ss_norm(wc.delta) < BETA and wc.measured_size < 1.0
    assert not error_map(placed.model, placed.L, wc.delta.to_ss()).internally_stable
    assert wc.sample.verdict is Verdict.DIVERGED
    tr = wc.trace
    assert tr is not None and tr.engine == "exact"
    first, last = tr.rms("e", 0.0, 10.0), tr.rms("e", tr.t_final - 10.0, tr.t_final)
    assert last > 1e6 * first  # the tail RMS grows: the loop diverges
    # the same Δ, simulated independently through the public entry point
    sim = afc.simulate(problem, placed, delta=wc.delta.to_plant(), t_final=50.0)
    assert sim.rms("e", 40.0, 50.0) > 1e3 * sim.rms("e", 0.0, 10.0)
    assert place_report.exit_code == 1 and not place_report.robust
    assert place_report.success is False
    assert any(s.verdict is Verdict.DIVERGED for s in place_report.table.select("aligned"))
    assert place_report.worst_margin < 0.0 and place_report.worst_abscissa > 0.0


def test_no_destabiliser_exists_for_the_certified_design(
    problem: afc.Problem, fast: syn.GainDesign
) -> None:
    data = _data(problem, fast)
    assert construct_destabilizer(data) is None
    wc = worst_case_search(data, list(fast.model.basis.omega), starts=1, maxfev=40)
    assert wc.abscissa < 0.0 and wc.measured_size < 1.0


# ---------------------------------------------------------------------- Example 3.6
def test_example_3_6_thesis_uncertainty_converges() -> None:
    prob = afc.load_spec("3.6")
    model = prob.model()
    assert model.basis.harmonics == (1, 2, 3, 4)
    design = syn.gradient(model, 0.15)
    r = verify_robustness(prob, design, samples=0, structured=False, worst_case=False)
    [given] = r.table.select("given")
    assert given.delta_norm == pytest.approx(0.5, abs=1e-9)  # attained at ω = 0
    assert given.abscissa < 0.0 and given.verdict is Verdict.CONVERGED
    assert r.small_gain < 1.0 and r.exit_code == 0  # Theorem 3.7: ‖K_γ‖∞ < 2
    sim = afc.simulate(prob, design, delta=prob.uncertainty.delta)
    assert sim.rms("e", 90.0, 100.0) < 0.2 * sim.rms("e", 0.0, 10.0)


# ---------------------------------------------------------------------- executors
@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    pytest.importorskip("distributed")
    from benchmarks.common import local_cluster

    with local_cluster(2) as (client, _):  # two processes × 1 thread, the checkout on their path
        yield str(client.scheduler.address)


def _same_report(a: RobustnessReport, b: RobustnessReport) -> None:
    assert (a.samples, a.converged, a.diverged, a.inconsistent) == (
        b.samples,
        b.converged,
        b.diverged,
        b.inconsistent,
    )
    assert a.table.names == b.table.names and a.table.verdicts == b.table.verdicts
    for col in ("size", "delta_norm", "abscissa", "margin", "rms_head", "rms_tail"):
        assert np.allclose(getattr(a.table, col), getattr(b.table, col), rtol=1e-12, atol=0)
    assert a.worst_index == b.worst_index and a.worst_margin == pytest.approx(b.worst_margin)


def test_two_worker_cluster_gives_the_in_process_report(
    problem: afc.Problem, fast: syn.GainDesign, cluster: str
) -> None:
    assert cluster.startswith("tcp://127.0.0.1:")
    kw: dict[str, Any] = {
        "beta": BETA,
        "samples": 120,
        "seed": 11,
        "chunk_size": 40,
        "worst_case": False,
    }
    local = verify_robustness(problem, fast, **kw)
    remote = verify_robustness(problem, fast, scheduler=cluster, **kw)
    assert local.executor.mode == "synchronous"
    assert remote.executor.mode == "distributed" and remote.executor.workers == 2
    assert remote.executor.chunks == local.executor.chunks > 2
    _same_report(local, remote)
    assert remote.all_converged


def test_threads_scheduler_and_bad_schedulers(problem: afc.Problem, fast: syn.GainDesign) -> None:
    kw: dict[str, Any] = {
        "samples": 30,
        "seed": 2,
        "chunk_size": 20,
        "worst_case": False,
        "structured": False,
    }
    a = verify_robustness(problem, fast, **kw)
    b = verify_robustness(problem, fast, scheduler="threads", **kw)
    _same_report(a, b)
    with pytest.raises(ExecutorError):
        verify_robustness(problem, fast, scheduler="nowhere", **kw)
    with pytest.raises(ExecutorError):
        verify_robustness(problem, fast, scheduler=42, **kw)


# ---------------------------------------------------------------------- CLI helper, report
def _design_file(tmp_path: Path, method: str) -> Path:
    out = tmp_path / f"{method}.json"
    args = ["design", "4.3", "--method", method, "--out", str(out)]
    if method == "fast":
        args += ["--beta", "0.5"]
    assert cli_main(args) == 0
    return out


def test_verify_command_reads_design_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = _design_file(tmp_path, "fast")
    bad = _design_file(tmp_path, "place")
    capsys.readouterr()
    report, code = verify_command("4.3", good, samples=20, seed=0, scheduler=None)
    assert code == 0 and report.certified is True and report.method == "hinf_fast"
    assert report.random_samples == 20
    report, code = verify_command("4.3", bad, samples=20, seed=0, scheduler=None)
    assert code == 1 and report.certified is None and report.diverged > 0
    doc = json.loads(bad.read_text())
    doc["basis"]["harmonics"] = [1, 2]
    doc.pop("sha256")  # as an older file without the content hash (which refuses the edit)
    other = tmp_path / "other.json"
    other.write_text(json.dumps(doc))
    with pytest.raises(SpecError, match="basis"):
        verify_command("4.3", other, samples=5, seed=0, scheduler=None)
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(SpecError):
        verify_command("4.3", tmp_path / "junk.json", samples=5, seed=0, scheduler=None)


def test_report_is_frozen_and_json_ready(fast_report: RobustnessReport) -> None:
    doc = json.loads(json.dumps(fast_report.to_dict()))
    assert doc["samples"] == fast_report.samples and doc["converged"] == fast_report.converged
    assert doc["worst_case"]["method"] == "searched" and "trace" in doc["worst_case"]
    assert doc["corollary_4_1"] is True
    assert "converged" in fast_report.summary()
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast_report.seed = 3  # type: ignore[misc]
    with pytest.raises(ValueError):
        fast_report.table.abscissa[0] = 1.0
    row = fast_report.table.row(0)
    assert row.name == fast_report.table.names[0] and isinstance(row.delta, Siso)
    assert fast_report.samples_per_second > 0


def test_figures(fast_report: RobustnessReport, place_report: RobustnessReport) -> None:
    for fig in (
        plot_nyquist(place_report, count=3),
        plot_nyquist(fast_report),
        plot_rms_histogram(fast_report),
        plot_rms_histogram(place_report),
    ):
        assert isinstance(fig, Figure)
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        assert buf.getvalue()[:4] == b"\x89PNG"


def test_extra_members_and_model_input(model: afc.DisturbanceModel, fast: syn.GainDesign) -> None:
    extra = [([0.2], [1.0, 1.0]), shapes.allpass(3.0, 0.45)]
    r = verify_robustness(
        model, fast.L, beta=BETA, samples=5, seed=0, structured=False, worst_case=False,
        extra=extra, t_final=40.0,
    )  # fmt: skip
    assert [s.kind for s in r.table][:2] == ["given", "given"]
    assert r.method == "gain" and r.all_converged and r.t_final == 40.0
    assert isinstance(r.table.deltas[1], Siso)
    # given members are measured as given, not rescaled: ‖0.2/(s+1)‖∞ = 0.2 (at ω = 0) and
    # the all-pass 0.45(3 − s)/(3 + s) has |Δ(jω)| = 0.45 at every ω; size = ‖Δ‖∞/β
    assert r.table.delta_norm[:2] == pytest.approx([0.2, 0.45], rel=1e-9)
    assert r.table.size[:2] == pytest.approx([0.2 / BETA, 0.45 / BETA], rel=1e-9)
    # target=None means "absolute": realise() keeps the system, a target rescales it
    data = _data(afc.load_spec("4.3"), fast)
    delta, size, norm = realise(data, DeltaSpec("x", "given", shapes.gain(0.1), None))
    assert (delta.D, size, norm) == pytest.approx((0.1, 0.1 / BETA, 0.1), rel=1e-12)
    delta, size, norm = realise(data, DeltaSpec("y", "gain", shapes.gain(0.1), 0.8))
    assert (abs(delta.D), size, norm) == pytest.approx((0.8 * BETA, 0.8, 0.8 * BETA), rel=1e-12)


# ---------------------------------------------------------------------- long campaign
@pytest.mark.slow
def test_certified_design_survives_1000_random_members(
    problem: afc.Problem, fast: syn.GainDesign
) -> None:
    r = verify_robustness(problem, fast, beta=BETA, samples=1000, seed=1, worst_case=False)
    assert r.random_samples == 1000 and r.all_converged
    assert np.all(r.table.margin >= 1.0 - r.table.small_gain - 1e-9)

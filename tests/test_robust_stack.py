"""The batched Monte Carlo path against the per-member one (issue 18, item 4).

* :func:`stack_hinf` against :func:`afcsynth.hinf_norm`, member by member, on random and
  structured Δ̃ and on the hard cases (a peak at ω = ∞, ζ = 1e−4, a zero B, unstable);
* :func:`propagate` (windows per batched product) against :func:`propagate_stepwise`
  (one mat-vec per step, the former implementation) and both against the exact engine;
* :func:`evaluate_chunk` against a per-member path (hinf_norm, one closed loop, its own
  eigenvalues, the stepwise run): identical verdicts for the same seed;
* a quick throughput sanity check (batched ≥ 3× the per-member path; the 5,000
  members/s target is a slow test in tests/test_benchmarks_perf.py).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import afcsynth as afc
from afcsynth import synthesis as syn
from afcsynth.robust import UncertaintySet, loop_data, structured_deltas
from afcsynth.robust.batch import DeltaStack, assemble, nyquist_margin
from afcsynth.robust.evaluate import evaluate_chunk, realise, realise_all
from afcsynth.robust.hinf_stack import stack_hinf, stack_response
from afcsynth.robust.propagation import propagate, propagate_stepwise
from afcsynth.robust.sampling import DeltaSpec, random_deltas
from afcsynth.robust.siso import Siso
from afcsynth.robust.verdict import classify
from afcsynth.robust.verify import _base_loop, _members
from afcsynth.simulate import Loop

BETA = 0.5


@pytest.fixture(scope="module")
def problem() -> afc.Problem:
    return afc.load_spec("4.3")


@pytest.fixture(scope="module")
def design(problem: afc.Problem) -> syn.GainDesign:
    return syn.hinf_fast(problem.model(), beta=BETA)


@pytest.fixture(scope="module")
def data(problem: afc.Problem, design: syn.GainDesign):
    model = design.model
    uset = UncertaintySet.norm_bound(BETA)
    return loop_data(model, design.L, uset, _base_loop(problem, model), t_final=100.0)


def _stack(systems: list[Siso]) -> tuple[np.ndarray, ...]:
    dz = DeltaStack.of(systems)
    return dz.A, dz.B, dz.C, dz.D


# ---------------------------------------------------------------------- the stacked norm
def test_stack_hinf_matches_hinf_norm_member_by_member() -> None:
    rng = np.random.default_rng(7)
    specs = random_deltas(rng, 400, band=(0.05, 50.0), orders=(1, 2, 3, 4))
    specs += structured_deltas([0.6, 1.3, 2.6], [1 + 1j, -0.5j, 2.0], [0.6, 1.3, 2.6])
    worst = 0.0
    for k in sorted({s.system.order for s in specs}):
        systems = [s.system for s in specs if s.system.order == k]
        values, peaks = stack_hinf(*_stack(systems))
        for sys_, v, w in zip(systems, values, peaks, strict=True):
            ref = afc.hinf_norm(sys_.abcd())[0]
            # the certificate: within rtol = 1e-8 of hinf_norm's value, which is itself
            # within 1e-8 of the norm; in practice they agree to ~1e-11
            assert ref / (1 + 1e-8) <= v * (1 + 1e-8) and v <= ref * (1 + 1e-8)
            # attained at the returned frequency
            at = sys_.freqresp(np.array([w]))[0] if math.isfinite(w) else sys_.D
            attained = abs(complex(at))
            assert attained == pytest.approx(v, rel=1e-12)
            worst = max(worst, abs(v - ref) / ref)
    assert worst < 1e-9


def test_stack_hinf_hard_cases() -> None:
    cases = [
        Siso([[-1.0]], [1.0], [-1.0], 1.0),  # s/(s+1): supremum at ω = ∞, |D| = 1
        Siso([[-1e-4, 1.0], [-1.0, -1e-4]], [0.0, 1.0], [1.0, 0.0], 0.0),  # ζ = 1e-4
        Siso([[-2.0]], [0.0], [3.0], 0.25),  # B = 0: the norm is |D|
        Siso([[-1.0, 5.0], [0.0, -1.0]], [0.0, 1.0], [1.0, 0.0], 0.0),  # defective A
    ]
    for s in cases:
        v, w = stack_hinf(*_stack([s]))
        assert v[0] == pytest.approx(afc.hinf_norm(s.abcd())[0], rel=1e-9)
    # ζ = 1e-4 resonance: the norm is 1/(2ζ√(1−ζ²)) ≈ 5000 (closed form for 1/(s²+2ζs+1)
    # with ω_n = 1 after the similarity above); checked against the solve at its peak
    v, w = stack_hinf(*_stack([cases[1]]))
    assert abs(stack_response(*_stack([cases[1]]), w[:, None])[0, 0]) == pytest.approx(v[0])
    unstable = Siso([[0.5]], [1.0], [1.0], 0.0)
    v, w = stack_hinf(*_stack([unstable]))
    assert v[0] == math.inf


def test_stack_response_is_the_transfer_function() -> None:
    s = Siso([[-1.0, 2.0], [-2.0, -1.0]], [1.0, 0.5], [0.3, -1.0], 0.1)
    w = np.array([[0.0, 0.5, 3.0, np.inf]])
    got = stack_response(*_stack([s]), w)[0]
    jw = 1j * w[0, :3]
    ref = [s.C @ np.linalg.solve(x * np.eye(2) - s.A, s.B) + s.D for x in jw]
    np.testing.assert_allclose(got[:3], ref, rtol=1e-14)
    assert got[3] == s.D


def test_realise_all_matches_realise(data) -> None:
    rng = np.random.default_rng(3)
    specs = random_deltas(rng, 120, band=(0.05, 50.0))
    specs.append(DeltaSpec("given", "given", Siso([[-1.0]], [1.0], [0.2], 0.0), None))
    batched = realise_all(data, specs)
    for spec, (delta, size, norm) in zip(specs, batched, strict=True):
        ref_delta, ref_size, ref_norm = realise(data, spec)
        assert size == ref_size and norm == pytest.approx(ref_norm, rel=1e-12)
        np.testing.assert_allclose(delta.C, ref_delta.C, rtol=1e-9)
        assert delta.D == pytest.approx(ref_delta.D, rel=1e-9, abs=1e-300)
    bad = [DeltaSpec("unstable", "random", Siso([[1.0]], [1.0], [1.0]), 0.5)]
    with pytest.raises(afc.RangeError, match="unstable"):
        realise_all(data, bad)


# ---------------------------------------------------------------------- the runs
def test_window_propagation_matches_the_stepwise_loop(data) -> None:
    rng = np.random.default_rng(5)
    specs = random_deltas(rng, 60, band=(0.05, 50.0), orders=(2,))
    deltas = [r[0] for r in realise_all(data, specs)]
    stack = DeltaStack.of(deltas)
    f, g, he, d_ew = assemble(data, stack)
    head, tail = propagate(data, f, g, he, d_ew)
    head_ref, tail_ref = propagate_stepwise(data, f, g, he, d_ew)
    np.testing.assert_allclose(head, head_ref, rtol=1e-11)
    # the tail RMS of a converging loop is ~1e-9 of the head: compare on the head's scale
    assert np.max(np.abs(tail - tail_ref) / head_ref) < 1e-11


def test_piecewise_linear_inputs_take_the_stepwise_loop() -> None:
    problem = afc.load_spec("3.2")
    model = problem.model()
    design = syn.hinf_fast(model, beta=0.2)
    loop = Loop.from_problem(problem, delta=None)
    data = loop_data(model, design.L, UncertaintySet.norm_bound(0.2), loop, t_final=60.0)
    assert data.pwl
    stack = DeltaStack.of([Siso([[-2.0]], [1.0], [0.3]), Siso([[-1.0]], [1.0], [0.1])])
    f, g, he, d_ew = assemble(data, stack)
    a = propagate(data, f, g, he, d_ew)
    b = propagate_stepwise(data, f, g, he, d_ew)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_window_rms_against_the_exact_engine(problem: afc.Problem, design, data) -> None:
    """The head RMS of the nominal loop (Δ = 0) against afc.simulate on a 0.01 s grid."""
    stack = DeltaStack.of([Siso.static(0.0)])
    f, g, he, d_ew = assemble(data, stack)
    head, _ = propagate(data, f, g, he, d_ew)
    res = afc.simulate(problem, controller=design, t_final=10.0, dt=0.01)
    e = np.asarray(res.e)
    t = np.asarray(res.t)
    rms = math.sqrt(np.trapezoid(e * e, t) / 10.0)
    # two trapezoid rules on different grids (0.05 s and 0.01 s): agree to O(h²)
    assert head[0] == pytest.approx(rms, rel=2e-3)


# ---------------------------------------------------------------------- verdicts
def _per_member(data, specs: list[DeltaSpec]) -> tuple[list, np.ndarray]:
    """hinf_norm per member, one closed loop each, its own eigenvalues, the stepwise run."""
    verdicts, absc = [], []
    for spec in specs:
        delta, _, _ = realise(data, spec)
        f, g, he, d_ew = assemble(data, DeltaStack.of([delta]))
        a = float(np.max(np.linalg.eigvals(f[0]).real))
        head, tail = propagate_stepwise(data, f, g, he, d_ew)
        verdicts += classify(np.array([a]), head, tail)
        absc.append(a)
    return verdicts, np.array(absc)


def test_batched_verdicts_equal_the_per_member_path(problem, data) -> None:
    model = problem.model()
    specs = _members(
        problem,
        data,
        model,
        data.uncertainty,
        samples=50,
        seed=0,
        structured=True,
        extra=(),
        orders=(0, 1, 2, 3, 4),
        eps=1e-3,
    )
    table = evaluate_chunk(data, specs)
    verdicts, absc = _per_member(data, specs)
    assert list(table.verdicts) == verdicts
    np.testing.assert_allclose(table.abscissa, absc, rtol=1e-9, atol=1e-12)
    # the margins of the stack against a direct evaluation of 1 + K_L Δ
    deltas = [r[0] for r in realise_all(data, specs[:10])]
    for delta, m in zip(deltas, table.margin[:10], strict=True):
        direct = np.min(np.abs(1.0 + data.k_jw * delta.freqresp(data.w)))
        assert abs(m) == pytest.approx(direct, rel=1e-9)
    assert nyquist_margin(data, DeltaStack.of(deltas[:1]))[0] == pytest.approx(abs(table.margin[0]))


def test_batched_path_is_faster_than_the_per_member_path(data) -> None:
    from afcsynth._threads import blas_threads

    rng = np.random.default_rng(11)
    specs = random_deltas(rng, 100, band=(0.05, 50.0))
    # BLAS pinned as verify_robustness pins it (run_chunks): CPU time, which this compares,
    # otherwise counts the spinning of idle BLAS threads (0.03-0.8 s for the same call)
    with blas_threads(1):
        t0 = time.process_time()
        evaluate_chunk(data, specs)
        batched = time.process_time() - t0
        t0 = time.process_time()
        _per_member(data, specs[:20])
        per_member = (time.process_time() - t0) * 5
    assert per_member / batched > 3.0, (per_member, batched)

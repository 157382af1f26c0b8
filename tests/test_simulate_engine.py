"""The exact engine without a loop over steps, its chunks and ``decimate`` (issue 18, item 5).

* the block-power propagation against exp(A_S t)·S0 evaluated directly (scipy expm, one
  per check time) on Example 4.3 and on the HDD plant, and in chunks against one piece;
* piecewise-linear inputs (Example 3.2's triangle and trapezoid) against the ODE engine
  at a tight tolerance;
* ``decimate``: the kept samples are the full run's, the RMS over windows on the kept
  grid equals the full run's quadrature, other edges are refused, and memory does not
  grow with the horizon (tracemalloc).
"""

from __future__ import annotations

import sys
import tracemalloc

import numpy as np
import pytest
from scipy.linalg import expm

import afcsynth as afc
from afcsynth import synthesis as syn
from afcsynth.controllers.from_spec import dob_afc_from_gain
from afcsynth.simulate import Loop
from afcsynth.simulate.engine_exact import iter_exact, propagate_exact
from afcsynth.simulate.result import Deferred
from afcsynth.simulate.timeline import build_timeline
from benchmarks.exo_sim_bench import autonomous_loop, design_for


@pytest.fixture(scope="module")
def example_43() -> tuple[afc.Problem, syn.GainDesign]:
    problem = afc.load_spec("4.3")
    return problem, syn.place(problem.model())


@pytest.mark.parametrize(
    ("spec", "t_final", "dt"),
    [("4.3", 100.0, 0.01), ("afcsynth/examples/hdd_track_following.toml", 0.5, 1e-4)],
)
def test_engine_matches_the_matrix_exponential_at_every_check_time(
    spec: str, t_final: float, dt: float
) -> None:
    problem = afc.load_spec(spec)
    design = design_for(problem)
    a_s, c_e, s0 = autonomous_loop(problem, design)
    res = afc.simulate(problem, design, t_final=t_final, dt=dt)
    check = np.unique(np.linspace(0, res.t.size - 1, 60).astype(int))
    ref = np.array([c_e @ (expm(a_s * res.t[i]) @ s0) for i in check])
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(np.asarray(res.e)[check] - ref)) / scale < 1e-9


def test_chunks_join_into_the_one_piece_trajectory(example_43) -> None:
    problem, design = example_43
    loop = Loop.from_problem(problem)
    block = dob_afc_from_gain(design.model, design)
    tl = build_timeline(20.0, 0.01, loop.exo.breakpoints(20.0), block.freeze)
    whole = propagate_exact(loop, block, tl)
    pieces = list(iter_exact(loop, block, tl, chunk=333))
    joined = np.concatenate([p[1][:-1] for p in pieces] + [pieces[-1][1][-1:]])
    scale = np.max(np.abs(whole.at_events))
    assert np.max(np.abs(joined - whole.at_events)) / scale < 1e-12
    nodes = np.concatenate([p[2] for p in pieces])
    assert np.max(np.abs(nodes - whole.nodes())) / scale < 1e-12


def test_piecewise_linear_inputs_against_the_ode_engine() -> None:
    problem = afc.load_spec("3.2")
    design = syn.hinf_fast(problem.model(), beta=0.2)
    exact = afc.simulate(problem, design, t_final=30.0)
    ode = afc.simulate(problem, design, t_final=30.0, engine="ode", rtol=1e-12, atol=1e-14)
    assert exact.engine == "exact" and exact.stats["pwl_inputs"] > 0
    assert np.max(np.abs(exact.e - ode.e)) < 1e-8 * max(1.0, float(np.max(np.abs(ode.e))))
    assert exact.rms("e", 20, 30) == pytest.approx(ode.rms("e", 20, 30), rel=1e-6)


def test_decimated_run_keeps_the_full_runs_samples_and_rms(example_43) -> None:
    problem, design = example_43
    full = afc.simulate(problem, design, t_final=100.0, dt=0.01)
    dec = afc.simulate(problem, design, t_final=100.0, dt=0.01, decimate=10)
    assert dec.t.size == 1001 and dec.t[-1] == 100.0 and dec.stats["decimate"] == 10
    np.testing.assert_allclose(dec.t, full.t[::10], rtol=0, atol=1e-12)
    np.testing.assert_allclose(dec.e, full.e[::10], rtol=0, atol=1e-13)
    np.testing.assert_allclose(dec.plant_state, full.plant_state[::10], rtol=0, atol=1e-12)
    for w in [(0.0, 100.0), (0.5, 10.2), (30.0, 40.0)]:
        assert dec.rms("e", *w) == pytest.approx(full.rms("e", *w), rel=1e-12)
        assert dec.rms("u", *w) == pytest.approx(full.rms("u", *w), rel=1e-12)
    with pytest.raises(afc.RangeError, match="not a kept sample"):
        dec.rms("e", 70.05, 100.0)
    for bad in (0, 2.5, True):
        with pytest.raises(afc.RangeError, match="decimate"):
            afc.simulate(problem, design, t_final=1.0, decimate=bad)


def test_decimated_memory_does_not_grow_with_the_horizon(example_43) -> None:
    problem, design = example_43

    def peak(t_final: float) -> float:
        tracemalloc.start()
        afc.simulate(problem, design, t_final=t_final, dt=0.01, decimate=1000)
        out = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return out

    short, long = peak(400.0), peak(1200.0)  # 4e4 and 1.2e5 steps, 3 and 8 chunks
    # the timeline's event arrays grow (~30 bytes a step); the chunks do not
    assert long - short < 40 * 8e4, (short, long)


@pytest.mark.slow
def test_a_million_steps_in_constant_memory(example_43) -> None:
    problem, design = example_43
    tracemalloc.start()
    res = afc.simulate(problem, design, t_final=10_000.0, dt=0.01, decimate=1000)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert res.t.size == 1001 and peak < 100e6, peak
    assert sys.getsizeof(res.e) < 20_000


# ---------------------------------------------------------------- doubling, deferral, inputs
def test_doubling_equals_one_step_at_a_time(example_43) -> None:
    """Rows [2^b, 2^(b+1)) from rows [0, 2^b) and M^(2^b): the same states as m mat-vecs."""
    from afcsynth.simulate.engine_exact import _run_states, _Steps

    problem, design = example_43
    loop = Loop.from_problem(problem)
    block = dob_afc_from_gain(design.model, design)
    tl = build_timeline(10.0, 0.01, loop.exo.breakpoints(10.0), block.freeze)
    steps = _Steps(loop, block, tl)
    out = np.zeros((1001, steps.na))
    out[0, : steps.ns] = np.concatenate((loop.side.z0, block.initial_state(), loop.exo.harmonic.x0))
    ref = out.copy()
    for k in range(1000):
        ref[k + 1] = steps.full[0] @ ref[k]
    _run_states(steps, 0, out)
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(out - ref)) / scale < 1e-13


def test_deferred_estimates_equal_a_direct_evaluation(example_43) -> None:
    """d̂1, θ̂ (eq. 4.26), d1 and θ are computed on first read; they equal the block's own
    estimates and the loop's d1 evaluated from the result's states."""
    problem, design = example_43
    res = afc.simulate(problem, design, t_final=20.0)
    assert isinstance(res.__dict__["_value_theta_hat"], Deferred)
    xc = np.asarray(res.controller_state)
    est = res.controller.estimates(res.t, xc, res.e_m)
    np.testing.assert_array_equal(res.d_hat, est.d_hat)
    np.testing.assert_array_equal(res.theta_hat, est.theta_hat)
    eq = res.loop.equivalent_disturbance(res.controller.basis)
    assert res.d1_kind == eq.kind == "input"  # d enters at the input: d1 = d
    np.testing.assert_array_equal(res.theta, eq.theta)
    d1 = eq.value(res.t)  # the signal itself; res.d1 = d read from the exosystem
    assert np.max(np.abs(res.d1 - d1)) <= 1e-13 * np.max(np.abs(d1))
    np.testing.assert_array_equal(res.d_error, res.d1 - res.d_hat)
    assert not res.theta_hat.flags.writeable and res.theta_hat is res.theta_hat


@pytest.mark.parametrize(
    ("spec", "t_final", "dt"),
    [("4.3", 100.0, 0.01), ("afcsynth/examples/hdd_track_following.toml", 0.5, 1e-4)],
)
def test_fourier_inputs_from_the_exosystem_equal_the_signals(
    spec: str, t_final: float, dt: float
) -> None:
    """The exact engine reads d (and r) at the samples as W x_h of the propagated
    exosystem; they equal the signals evaluated directly to the propagation's rounding
    (measured 9e-12 relative over 5000 steps of the disk drive's runout, 120–360 Hz)."""
    problem = afc.load_spec(spec)
    res = afc.simulate(problem, design_for(problem), t_final=t_final, dt=dt)
    d = res.loop.disturbance.value(res.t)
    assert np.max(np.abs(res.d - d)) <= 3e-11 * np.max(np.abs(d))
    q = res.quadrature  # at the quadrature nodes too (the RMS reads them)
    at_nodes = res.loop.disturbance.value(q.starts[:, None] + q.lengths[:, None] * q.unit_nodes)
    assert np.max(np.abs(q.values["d"] - at_nodes)) <= 3e-11 * np.max(np.abs(d))


def test_the_usual_grid_is_the_general_partition_without_insertions() -> None:
    """No breakpoint off the grid: the events are the samples themselves; the general
    merge (sort, interval lengths) gives the same partition."""
    from afcsynth.simulate.timeline import _merge

    tl = build_timeline(3.0, 0.01, np.array([1.0]), ((2.0, 2.5),))
    grid = np.asarray(tl.events)
    times, sample, h, cuts = _merge(
        grid, np.full(grid.size - 1, 0.01), np.zeros(0), np.array([100, 200, 250])
    )
    np.testing.assert_array_equal(times, tl.events)
    np.testing.assert_array_equal(sample, tl.is_sample)
    np.testing.assert_array_equal(h, tl.h)
    np.testing.assert_array_equal(cuts, tl.cuts)
    assert np.all(tl.h == 0.01) and tl.cuts.tolist() == [0, 100, 200, 250, 300]
    assert int(np.sum(~tl.adapting)) == 50

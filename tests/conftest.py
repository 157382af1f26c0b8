"""Shared fixtures: the thesis's plants."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

import afcsynth as afc

# Examples 3.2-4.3: P1 = (s+6)(s-4)/((s+2)(s+3)(s+4)), P2 = (s+1)(s-1)/(same)
P1_NMP = ([1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0])
P2_NMP = ([1.0, 0.0, -1.0], [1.0, 9.0, 26.0, 24.0])
TRAPEZOID = afc.PiecewiseLinearSignal([0.0, 2.5, 7.5, 10.0], [0.0, 2.0, 2.0, 0.0])  # (3.39)
TRIANGLE = afc.PiecewiseLinearSignal([0.0, 5.0, 10.0], [-3.0, 3.0, -3.0])  # (3.40)

# CI (.ci/run sets AFCSYNTH_CI) draws the property tests' examples from a fixed sequence, so
# its verdict is reproducible; a local run explores new examples every time, and what it
# finds is pinned as an @example next to the test (tests/test_reparam.py has three).
settings.register_profile("ci", derandomize=True)
if os.environ.get("AFCSYNTH_CI"):
    settings.load_profile("ci")


@pytest.fixture
def nmp_plant() -> afc.Plant:
    return afc.Plant.from_tf(P1_NMP)


@pytest.fixture
def nmp_plant_p2() -> afc.Plant:
    return afc.Plant.from_tf(P1_NMP, P2_NMP)


@pytest.fixture(scope="session")
def hdd() -> tuple[afc.Problem, object]:
    """hdd_sampled's problem and its discrete ``dhinf`` design at β = 40 (T_s = 37.9 µs,
    τ = 10 µs): shared by the sampled-data source and verification tests."""
    from afcsynth.discrete import dhinf, discretize

    problem = afc.load_spec("hdd_sampled")
    smp = problem.sampling
    assert smp is not None
    model = discretize(problem.stable_plant, problem.basis, sample_time=smp.period,
                       delay=smp.delay, form=smp.form)  # fmt: skip
    return problem, dhinf(model, beta=40.0)

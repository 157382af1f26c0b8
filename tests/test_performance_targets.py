"""Issue 18's targets for the certified path, as ratios to one Cholesky of the same order.

Absolute times on a shared 2-core machine vary fivefold with the load, so the quick tests
compare `hinf_fast` + its rigorous check with one LAPACK Cholesky factorisation of the
LMI's order timed in the same test (the floor the issue names), with generous factors;
the slow ones run N = 2000 and the benchmark module's quick mode.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import afcsynth as afc
from afcsynth._structured import cholesky_lower
from afcsynth._threads import blas_threads

P1 = ([1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0])  # Example 4.3's plant


def _best(fn, repeats: int) -> tuple[float, object]:  # type: ignore[no-untyped-def]
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _ratio(n_harm: int, repeats: int) -> tuple[float, float, afc.synthesis.GainDesign]:
    m = afc.reparameterize(afc.Plant.from_tf(P1), afc.HarmonicBasis(10.0, n_harm))
    a = np.random.default_rng(0).standard_normal((m.size + 2, m.size + 2))
    spd = a @ a.T + m.size * np.eye(m.size + 2)
    with blas_threads(m.size + 2):  # the threads hinf_fast itself runs with (load-aware)
        t_chol, _ = _best(lambda: cholesky_lower(spd), 5)
    t_both, design = _best(lambda: afc.synthesis.hinf_fast(m, decay=0.05), repeats)
    return t_both, t_chol, design  # type: ignore[return-value]


def test_n200_design_and_check_cost_a_few_hundred_choleskys() -> None:
    """N = 200 (401 states): design + rigorous check; < 0.1 s on an idle machine here."""
    t_both, t_chol, design = _ratio(200, 3)
    assert design.certified
    assert design.certificate_report is not None
    assert design.certificate_report.margins["lambda_max_lmi_upper"] < 0
    # measured 90–280 Choleskys of order 403 (1 ms each) under load; the dense path was
    # ~1000 (0.7 s) and the Hamiltonian cross-check alone ~400
    assert t_both < 1000 * t_chol or t_both < 0.1
    assert t_both < 2.0


@pytest.mark.slow
def test_n2000_design_and_check_cost_about_fifteen_choleskys() -> None:
    """N = 2000 (4001 states): < 10 s on this machine idle (0.6 s per Cholesky)."""
    t_both, t_chol, design = _ratio(2000, 1)
    assert design.certified
    assert t_both < 30 * t_chol


@pytest.mark.slow
def test_limit_benchmark_quick_mode_runs() -> None:
    from benchmarks import limit_bench

    res = limit_bench.run(quick=True)
    assert all(r["default"]["certified"] and r["single"]["certified"] for r in res["rows"])
    assert all(r["default_over_single"] < 3.0 for r in res["rows"])
    assert all(o["rel_ab13dd"] < 1e-6 for o in res["orders"])
    assert "## The certified path at the limit" in "\n".join(limit_bench.section(res))

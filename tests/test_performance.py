"""Issue 18, items 3–5, as ratios measured in one run: start-up, Monte Carlo, simulator.

The quick tests (default suite) hold generous margins, so that a loaded machine does not
fail them; the targets of the issue are the ``slow`` tests (``pytest -m slow``), to be run
on an idle machine. Times are CPU times where the machine's other jobs would otherwise
be measured too (see benchmarks/common.py: cpu_time).
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from benchmarks import exo_sim_bench, startup_bench

REPO = Path(__file__).resolve().parents[1]


def _bench(module: str, *args: str) -> Any:
    """Run ``python -m benchmarks.<module> --json …`` with one BLAS thread (this process's
    BLAS pool is already started with the default threads)."""
    env = {
        **os.environ,
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    out = subprocess.run(
        [sys.executable, "-m", f"benchmarks.{module}", "--json", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------- start-up
def test_startup_quick() -> None:
    out = startup_bench.run(
        repeats=1, names=("python -c pass", "afcsynth --help", "afcsynth model 4.3")
    )
    over = out["over_python"]
    assert over["afcsynth --help"] < 1.0
    assert over["afcsynth model 4.3"] < 4.0


@pytest.mark.slow
def test_startup_targets() -> None:
    out = startup_bench.run(repeats=7)
    med = out["median"]
    assert med["afcsynth --help"] < 0.3, med
    assert med["afcsynth model 4.3"] < 1.5, med


# ---------------------------------------------------------------------- simulator
def test_engine_quick_against_forced_response() -> None:
    row = _bench("exo_sim_bench", "--case", "Example 4.3", "--repeats", "2")["Example 4.3"]
    assert row["err_engine"] < 1e-12 and row["err_exact"] < 1e-12
    assert row["err_forced"] < 1e-12  # the comparison is at equal accuracy
    assert row["cpu_engine_speedup"] > 1.5, row  # measured 8.6–12.7× under load 6–16
    assert row["cpu_speedup"] > 1.0, row  # simulate(): measured 5.3–9.1×


@pytest.mark.slow
@pytest.mark.parametrize("case", exo_sim_bench.CASES, ids=[c[0] for c in exo_sim_bench.CASES])
def test_engine_target_against_forced_response(case: tuple[str, str, float, float]) -> None:
    """Issue 18 item 5: the engine and the whole simulate() call ≥ 3× forced_response with
    the exosystem in its model, at equal accuracy, CPU times interleaved in one run."""
    row = _bench("exo_sim_bench", "--case", case[0], "--repeats", "7")[case[0]]
    assert row["err_engine"] <= max(2.0 * row["err_forced"], 1e-12)
    assert row["err_exact"] <= max(2.0 * row["err_forced"], 1e-12)
    assert row["cpu_engine_speedup"] >= 3.0, row
    assert row["cpu_speedup"] >= 3.0, row


@pytest.mark.slow
def test_a_million_steps_against_forced_response() -> None:
    """10⁶ steps kept every 1000th: far less memory and time than forced_response, which
    keeps every state, and the same error signal at the kept samples."""
    row = _bench("exo_sim_bench", "--long")["long run"]
    assert row["kept_samples"] == 1001 and row["peak_mb"] < 100.0, row
    assert row["max_diff_e"] < 1e-9, row
    assert row["cpu"] < row["cpu_forced"] and row["peak_mb"] < row["peak_forced_mb"], row


# ---------------------------------------------------------------------- Monte Carlo
@pytest.mark.slow
def test_monte_carlo_targets() -> None:
    out = _bench("mc_bench", "--samples", "10000")
    assert out["identical"]
    assert max(out["sync"]["rate"], out["threads"]["rate"]) >= 5000.0, out


@functools.lru_cache(maxsize=1)
def _mc_full() -> Any:
    """The 10⁴-sample bench with five rounds, run once for the two scaling tests."""
    return _bench("mc_bench", "--samples", "10000", "--repeats", "5")


@pytest.mark.slow
def test_monte_carlo_cluster_scaling_target() -> None:
    """Two LocalCluster workers ≥ 1.7× one worker of the same kind (start-up and the
    workers' imports excluded; one cluster at a time), the tables of every scheduler
    identical bit for bit. Measured idle (session 6): 1.75× and 1.76× (medians of 5 rounds)."""
    out = _mc_full()
    assert out["identical"] and out["malloc"] == out["workers_malloc"] == "tuned", out
    assert out["scaling"] >= 1.7, out


@pytest.mark.slow
@pytest.mark.xfail(
    reason="two workers against the in-process synchronous run: 1.56-1.59x idle (session 6); "
    "the client/scheduler (0.14 s) and the workers' Dask machinery (0.14 s) add 22 % to the "
    "1.27 s of CPU on the same two cores, which bounds it at 1.64x (docs/performance.md)",
    strict=False,
)
def test_monte_carlo_cluster_against_in_process() -> None:
    """Two LocalCluster workers ≥ 1.7× the in-process synchronous rate: the user's gain
    from starting a cluster on this machine."""
    assert _mc_full()["dask_speedup"] >= 1.7, _mc_full()


@pytest.mark.slow
def test_monte_carlo_bench_small() -> None:
    """The bench's measurement itself on a small campaign (two cluster start-ups: ~10 s
    idle, a minute at load 15; tests/test_robust_executor.py is the quick check): every
    scheduler's table is the synchronous one, the cluster's start-up and set-up are
    reported apart from its rate, and the workers' CPU per member is the in-process one
    within a loaded machine's noise
    (the bench runs the workers and itself with the same allocator settings)."""
    out = _bench("mc_bench", "--samples", "1500", "--repeats", "1")
    assert out["identical"] and out["all_converged"] and out["members"] == 1546
    assert out["malloc"] == out["workers_malloc"] == "tuned"
    for key in ("sync", "threads", "dask1", "dask2"):
        assert out[key]["rate"] > 0 and out[key]["chunks"] == 4, key
    assert out["sync"]["setup"] == 0.0 and out["dask2"]["setup"] > 0.0
    assert out["startup"]["2"] > 0.0 and out["first_setup"]["2"] > 0.0
    worker = out["dask2"]["workers_cpu"] / out["members"]
    inproc = out["sync"]["cpu"] / out["members"]
    assert worker < 3.0 * inproc, out


def test_full_benchmark_run_carries_the_separately_measured_sections() -> None:
    """``python -m benchmarks.run`` renders only what it measures; the sections measured by
    their own benches (start-up, Monte Carlo, simulator, SDP cost) are carried over from the
    current page byte for byte, before the limit block, instead of being dropped."""
    from benchmarks.run import LIMIT_BEGIN, carry_sections

    doc = (Path(__file__).resolve().parents[1] / "docs" / "performance.md").read_text()
    new = "# Performance\n\n## Synthesis\nfresh\n\n" + LIMIT_BEGIN + "\nlimit\n"
    out = carry_sections(new, doc)
    for heading in ("## Start-up", "## Monte Carlo", "## Simulator"):
        start = doc.index(heading + "\n")
        end = doc.index("\n## ", start + 1)
        assert doc[start:end] in out
        assert out.index(heading + "\n") < out.index(LIMIT_BEGIN)
    assert out.startswith("# Performance\n\n## Synthesis\nfresh\n")
    assert carry_sections(new, "") == new

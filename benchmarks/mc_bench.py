"""Monte Carlo members per second for Example 4.3, in-process and on Dask (issue 18, item 4).

The campaign of ``verify_robustness(model, hinf_fast design, beta=0.5, samples=N, seed=0)``
(10046 members for N = 10 000: the random ones and the structured ones), evaluated by
:func:`afcsynth.robust.executor.run_chunks` — what ``verify_robustness`` runs, without
the baseline runs and the worst case around it — on four schedulers:

* ``sync``: in-process, Dask's synchronous scheduler (the default), one core;
* ``threads``: in-process, Dask's thread pool (NumPy releases the GIL in the batched
  kernels, so it may already use both cores);
* ``dask1``, ``dask2``: a process LocalCluster of 1 and of 2 workers × 1 thread, one
  at a time, started afresh in every round (an idle second cluster's scheduler, nanny and
  worker would share the two cores with the one measured); its start-up (``startup``,
  timed to the last worker joining) and its first campaign's set-up (the workers'
  imports, ``first_setup``) are reported apart, the least over the rounds.

The schedulers take turns for ``--repeats`` rounds, so that every round compares them
under the same load; a row keeps the round of its highest rate (the least disturbed), the
ratios are medians of the per-round ratios. Each row has the executor's wall time and
rate, and the CPU seconds per member of this process (the client, and the scheduler of a
LocalCluster) and of the workers: on a loaded machine the CPU per member measures the
cluster's overhead where the wall time measures the other jobs. Two scaling ratios,
both with start-up and set-up excluded: ``dask_speedup`` = rate(2 workers) /
rate(in-process synchronous) — what a user gains from the cluster — and ``scaling`` =
rate(2 workers) / rate(1 worker). The tables of all four must be identical bit for bit
(``identical``).

The bench runs itself, and its workers, with :data:`benchmarks.common.MALLOC_ENV`
(it re-executes itself with it unless ``--default-malloc``): Dask's nanny would otherwise
give the workers a different allocator behaviour from this process's (see there).
The per-member path (hinf_norm per member and one loop at a time,
tests/test_robust_stack.py's reference) is timed on a subset for the batched speed-up.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from typing import Any

import numpy as np

import afcsynth as afc
from afcsynth import synthesis as syn
from benchmarks.common import MALLOC_ENV, local_cluster

P1 = ([1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0])  # Example 4.3's plant
BETA = 0.5
TARGET = 5000.0
SCALING_TARGET = 1.7
COLUMNS = ("size", "delta_norm", "abscissa", "margin", "rms_head", "rms_tail")


def _inputs(samples: int) -> tuple[Any, Any, Any, list[Any]]:
    """(model, design, loop data, members) of verify_robustness's campaign."""
    from afcsynth.robust import UncertaintySet, loop_data
    from afcsynth.robust.sampling import DEFAULT_EPS, DEFAULT_ORDERS
    from afcsynth.robust.verify import _base_loop, _members

    model = afc.reparameterize(afc.Plant.from_tf(P1), afc.HarmonicBasis(10.0, 3))
    design = syn.hinf_fast(model, beta=BETA)
    uset = UncertaintySet.norm_bound(BETA)
    data = loop_data(model, design.L, uset, _base_loop(model, model), t_final=100.0)
    specs = _members(
        model,
        data,
        model,
        uset,
        samples=samples,
        seed=0,
        structured=True,
        extra=(),
        orders=DEFAULT_ORDERS,
        eps=DEFAULT_EPS,
    )
    return model, design, data, specs


def _worker_cpu() -> float:
    """This process's CPU seconds (run in every worker by ``Client.run``)."""
    return time.process_time()


def _campaign(data: Any, specs: list[Any], scheduler: Any) -> dict[str, Any]:
    from afcsynth.robust.executor import run_chunks

    client = scheduler if hasattr(scheduler, "run") else None
    w0 = client.run(_worker_cpu) if client is not None else {}
    c0 = time.process_time()
    table, info = run_chunks(data, specs, scheduler=scheduler)
    cpu = time.process_time() - c0
    w1 = client.run(_worker_cpu) if client is not None else {}
    workers_cpu = sum(w1[k] - w0[k] for k in w0)
    n = len(specs)
    return {
        "members": n,
        "wall": info.wall_time,
        "setup": info.setup_time,
        "rate": n / info.wall_time,
        "cpu": cpu,
        "workers_cpu": workers_cpu,
        "cpu_us_per_member": 1e6 * (cpu + workers_cpu) / n,
        "chunks": info.chunks,
        "load": os.getloadavg()[0],
        "table": table,
    }


def _same(a: Any, b: Any) -> bool:
    return (
        a.names == b.names
        and a.verdicts == b.verdicts
        and all(np.array_equal(getattr(a, c), getattr(b, c)) for c in COLUMNS)
    )


def per_member_rate(model: Any, design: Any, count: int = 100) -> float:
    """Members per second of the per-member path (hinf_norm, one loop, stepwise run)."""
    from afcsynth.robust import UncertaintySet, loop_data
    from afcsynth.robust.batch import DeltaStack, assemble
    from afcsynth.robust.evaluate import realise
    from afcsynth.robust.propagation import propagate_stepwise
    from afcsynth.robust.sampling import random_deltas
    from afcsynth.robust.verify import _base_loop

    data = loop_data(
        model, design.L, UncertaintySet.norm_bound(BETA), _base_loop(model, model), t_final=100.0
    )
    specs = random_deltas(np.random.default_rng(0), count, band=(0.05, 50.0))
    t0 = time.perf_counter()
    for spec in specs:
        delta, _, _ = realise(data, spec)
        f, g, he, d_ew = assemble(data, DeltaStack.of([delta]))
        np.linalg.eigvals(f[0])
        propagate_stepwise(data, f, g, he, d_ew)
    return count / (time.perf_counter() - t0)


def malloc_tuned() -> bool:
    """Whether this process was started with :data:`MALLOC_ENV`."""
    return all(os.environ.get(k) == v for k, v in MALLOC_ENV.items())


def run(
    samples: int = 10_000, cluster: bool = True, repeats: int = 3, tuned: bool = True
) -> dict[str, Any]:
    """The measurements (module docstring); ``tuned``: workers with :data:`MALLOC_ENV`."""
    model, design, data, specs = _inputs(samples)
    _campaign(data, specs[:1000], None)  # warm-up: imports, caches
    out: dict[str, Any] = {
        "samples": samples,
        "members": len(specs),
        "malloc": "tuned" if malloc_tuned() else "default",
        "workers_malloc": "tuned" if tuned else "default",
        "load_before": os.getloadavg()[0],
    }
    env = MALLOC_ENV if tuned else None
    local: dict[str, Any] = {"sync": None, "threads": "threads"}
    keys = [*local, "dask1", "dask2"] if cluster else list(local)
    rounds: dict[str, list[dict[str, Any]]] = {k: [] for k in keys}
    startup: dict[str, list[float]] = {"1": [], "2": []}
    first: dict[str, list[float]] = {"1": [], "2": []}
    for _ in range(repeats):
        for key, sch in local.items():
            rounds[key].append(_campaign(data, specs, sch))
        if not cluster:
            continue
        # one cluster at a time, started afresh each round: an idle second cluster's
        # scheduler, nanny and worker would run on the same two cores
        for count in ("1", "2"):
            with local_cluster(int(count), env=env) as (client, seconds):
                startup[count].append(seconds)
                first[count].append(_campaign(data, specs[:1000], client)["setup"])
                rounds[f"dask{count}"].append(_campaign(data, specs, client))
    if cluster:
        out["startup"] = {k: min(v) for k, v in startup.items()}
        out["first_setup"] = {k: min(v) for k, v in first.items()}
    ref = rounds["sync"][0]["table"]
    out["identical"] = all(_same(ref, r["table"]) for rows in rounds.values() for r in rows)
    out["all_converged"] = all(v.value == "converged" for v in ref.verdicts)

    def ratio(a: str, b: str) -> float:
        return statistics.median(
            x["rate"] / y["rate"] for x, y in zip(rounds[a], rounds[b], strict=True)
        )

    for key, rows in rounds.items():
        best = max(rows, key=lambda r: r["rate"])
        best.pop("table")
        out[key] = best | {"rates": [r["rate"] for r in rows]}
    out["threads_speedup"] = ratio("threads", "sync")
    if cluster:
        out["dask_speedup"] = ratio("dask2", "sync")
        out["scaling"] = ratio("dask2", "dask1")
        out["dask1_vs_sync"] = ratio("dask1", "sync")
        out["cpu_overhead"] = out["dask2"]["cpu_us_per_member"] / out["sync"]["cpu_us_per_member"]
    out["per_member"] = per_member_rate(model, design)
    out["cpu_rate"] = 1e6 / out["sync"]["cpu_us_per_member"]
    out["load_after"] = os.getloadavg()[0]
    return out


def main(argv: list[str] | None = None) -> None:
    """``python -m benchmarks.mc_bench [--json] [--samples N] [--repeats R] [--no-cluster]
    [--default-malloc]``."""
    import argparse
    import json

    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-cluster", action="store_true")
    ap.add_argument(
        "--default-malloc",
        action="store_true",
        help="keep this process's allocator settings and the nanny's for the workers",
    )
    args = ap.parse_args(argv)
    if not args.default_malloc and not malloc_tuned():
        # glibc reads these at start-up only: run again with them
        env = {**os.environ, **MALLOC_ENV}
        argv_now = sys.argv[1:] if argv is None else argv
        os.execve(sys.executable, [sys.executable, "-m", "benchmarks.mc_bench", *argv_now], env)
    res = run(
        args.samples,
        cluster=not args.no_cluster,
        repeats=args.repeats,
        tuned=not args.default_malloc,
    )
    if args.json:
        print(json.dumps(res))
        return
    for k, v in res.items():
        print(k, v)


if __name__ == "__main__":
    main()

"""Monte Carlo throughput of verify_robustness: in-process and on a two-worker Dask cluster.

Example 4.3's model (N = 3) with the ``hinf_fast`` gain for β = 0.5. Throughput is the
report's ``samples_per_second``: evaluated members (random plus structured) per second
of executor wall time, which for the cluster includes scattering the shared loop data
but not starting the cluster.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import numpy as np

import afcsynth as afc
from afcsynth import synthesis as syn

P1 = ([1.0, 2.0, -24.0], [1.0, 9.0, 26.0, 24.0])  # Example 4.3's plant
BETA = 0.5
REPO = str(Path(__file__).resolve().parents[1])


def _row(report: afc.RobustnessReport, total: float) -> dict[str, Any]:
    return {
        "members": report.samples,
        "random": report.random_samples,
        "wall": report.executor.wall_time,
        "total": total,
        "rate": report.samples_per_second,
        "all_converged": report.all_converged,
        "mode": report.executor.mode,
        "workers": report.executor.workers,
    }


def run(samples: int = 2000) -> dict[str, Any]:
    from distributed import Client, LocalCluster

    model = afc.reparameterize(afc.Plant.from_tf(P1), afc.HarmonicBasis(10.0, 3))
    design = syn.hinf_fast(model, beta=BETA)

    def campaign(scheduler: Any) -> dict[str, Any]:
        t0 = time.perf_counter()
        rep = afc.verify_robustness(
            model, design, beta=BETA, samples=samples, seed=0, scheduler=scheduler
        )
        return _row(rep, time.perf_counter() - t0) | {"table": rep.table}

    local = campaign(None)
    # spawned workers import afcsynth and the benchmarks from the checkout
    path = os.environ.get("PYTHONPATH", "")
    if REPO not in path.split(os.pathsep):
        os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (REPO, path) if p)
    t0 = time.perf_counter()
    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
        ) as cluster,
        Client(cluster) as client,
    ):
        client.wait_for_workers(2)
        startup = time.perf_counter() - t0
        dist = campaign(client)
    a, b = local.pop("table"), dist.pop("table")
    same = a.verdicts == b.verdicts and bool(np.array_equal(a.abscissa, b.abscissa))
    return {
        "samples": samples,
        "local": local,
        "dask": dist,
        "startup": startup,
        "speedup": dist["rate"] / local["rate"],
        "identical": same,
    }

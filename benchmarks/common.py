"""Timing helpers: medians of repeated runs, fitted growth exponents."""

from __future__ import annotations

import contextlib
import os
import statistics
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["MALLOC_ENV", "cpu_time", "fit_exponent", "local_cluster", "median_time"]


def median_time(
    fn: Callable[[], Any], repeats: int = 5, min_repeats: int = 1, budget: float = 20.0
) -> tuple[float, Any]:
    """Median wall time of ``fn()`` over up to ``repeats`` runs (fewer if over ``budget`` s)."""
    times: list[float] = []
    result: Any = None
    start = time.perf_counter()
    for k in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
        if k + 1 >= min_repeats and time.perf_counter() - start > budget:
            break
    return statistics.median(times), result


def cpu_time(fn: Callable[[], Any], repeats: int = 5) -> float:
    """Least CPU time (``time.process_time``) of ``fn()`` over ``repeats`` runs.

    On a shared machine wall time measures the other jobs as much as ``fn``; the CPU time
    of this process (single-threaded BLAS) is what ``fn`` itself costs, and its minimum
    over runs is the least disturbed one.
    """
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def fit_exponent(sizes: list[float], times: list[float]) -> float:
    """Least-squares slope of log(time) against log(size)."""
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


REPO = str(Path(__file__).resolve().parents[1])
"""The checkout: spawned Dask workers import afcsynth and the benchmarks from it."""


@contextlib.contextmanager
def _restored(saved: dict[str, str | None]) -> Iterator[None]:
    """Put the environment variables ``saved`` back as they were on leaving."""
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


MALLOC_ENV = {"MALLOC_TRIM_THRESHOLD_": "67108864", "MALLOC_MMAP_THRESHOLD_": "33554432"}
"""glibc malloc settings for the Monte Carlo processes (workers and in-process alike).

Dask's nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536`` (to hand memory
back to the OS); in glibc any explicit threshold also freezes the mmap threshold at
128 KiB, so every batched array of a chunk (a few hundred KiB to MiB) is a fresh mmap
whose pages fault in on first touch: measured 45 minor page faults per member in a
worker against 24 in a plain process, and 0 with these settings (64 MiB trim, 32 MiB
mmap threshold). The Monte Carlo bench runs its own process and its workers with them, so
the cluster and in-process rates compare the same allocator.
"""


@contextlib.contextmanager
def local_cluster(
    workers: int = 2, env: dict[str, str] | None = None
) -> Iterator[tuple[Any, float]]:
    """A process-based Dask LocalCluster on loopback, one thread per worker, and the
    seconds its start-up took (timed to the last worker joining, so campaigns run on it
    are measured without it). The checkout is put on the workers' PYTHONPATH.

    Parameters
    ----------
    workers : int
        Worker processes.
    env : dict, optional
        Extra environment of the worker processes (e.g. :data:`MALLOC_ENV`), set before
        they start (``distributed.nanny.pre-spawn-environ``, which glibc's malloc needs)
        over the nanny's own.
    """
    import dask
    from distributed import Client, LocalCluster

    path = os.environ.get("PYTHONPATH", "")
    if REPO not in path.split(os.pathsep):
        os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (REPO, path) if p)
    extra = dict(env or {})
    spawn = {**dask.config.get("distributed.nanny.pre-spawn-environ", {}), **extra}
    # the nanny lets this process's own environment win over the config: set both
    saved = {k: os.environ.get(k) for k in extra}
    os.environ.update(extra)
    t0 = time.perf_counter()
    with (
        _restored(saved),
        dask.config.set({"distributed.nanny.pre-spawn-environ": spawn}),
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
        ) as cluster,
        Client(cluster) as client,
    ):
        client.wait_for_workers(workers)
        yield client, time.perf_counter() - t0

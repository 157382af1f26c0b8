"""Dispatch the chunks of a campaign through Dask: in-process, or on a cluster.

``scheduler`` selects where :func:`afcsynth.robust.evaluate.evaluate_chunk` runs:

=====================================  =================================================
``None`` or ``"synchronous"``          the default: Dask's synchronous scheduler, in this
                                       process and thread, no ports, no workers to start;
                                       deterministic and free of start-up cost, which is
                                       what a library call and a test want
``"threads"``                          Dask's local thread pool (NumPy releases the GIL
                                       in the batched kernels, so 2 cores help a little)
``"tcp://host:port"`` (any ``://``)    a ``distributed`` scheduler at that address: a
                                       ``Client`` is opened for the run and closed after
a ``distributed.Client``               that client (left open)
a cluster (``.scheduler_address``)     a client on that cluster (closed after)
=====================================  =================================================

On a cluster the set-up comes first and is timed apart from the evaluation
(:attr:`ExecutorInfo.setup_time`): every worker imports the evaluation modules
(:func:`afcsynth.robust.wire.warm_worker`) and receives the shared
:class:`~afcsynth.robust.batch.LoopData` once (``Client.scatter`` with
``broadcast=True``). Each task then carries only its chunk of members, and its rows come
back, in the compact form of :mod:`afcsynth.robust.wire` (stacked arrays, not one object
per member: the client shares the cores with the workers of a local cluster), with BLAS
pinned to one thread in the worker. In-process, BLAS is pinned around the whole
computation (:func:`afcsynth._threads.blas_threads`).

The chunks are ``chunk_size`` consecutive members whatever the scheduler, never sized by
the workers' count or throughput: the batched kernels' last bits depend on a stack's
size, so fixed chunks are what make a cluster's numbers the in-process numbers bit for
bit. The default, :data:`CHUNK_SIZE` = 500 members (about 70 ms of work), is where the
batched kernels are cheapest per member (measured 183, 147, 132, 140, 156 µs per member
of Example 4.3 for chunks of 100, 250, 500, 1000, 2000) and leaves 21 tasks for
Example 4.3's 10 046-member campaign to balance over the workers. A tqdm bar counts
evaluated members when ``progress=True``.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from afcsynth._threads import blas_threads
from afcsynth.errors import AfcsynthError
from afcsynth.robust.batch import LoopData
from afcsynth.robust.evaluate import evaluate_chunk
from afcsynth.robust.gc_freeze import objects_frozen
from afcsynth.robust.sampling import DeltaSpec
from afcsynth.robust.verdict import SampleTable
from afcsynth.robust.wire import join_rows, pack_members, remote_chunk, unpack_part, warm_worker

__all__ = ["CHUNK_SIZE", "ExecutorError", "ExecutorInfo", "run_chunks"]

_LOCAL = {
    None: "synchronous",
    "synchronous": "synchronous",
    "sync": "synchronous",
    "threads": "threads",
}

CHUNK_SIZE = 500
"""Default members per task (see the module docstring for the measurement)."""

CONNECT_TIMEOUT = 3.0
"""Seconds to wait for a Dask scheduler before giving up with a clear message."""


class ExecutorError(AfcsynthError, ValueError):
    """The ``scheduler`` argument names nothing the executor can use."""


@dataclass(frozen=True)
class ExecutorInfo:
    """Where and how the campaign ran.

    Attributes
    ----------
    mode : str
        ``synchronous``, ``threads`` or ``distributed``.
    address : str or None
        The distributed scheduler's address.
    workers : int
        Workers of the cluster (1 for the synchronous scheduler).
    chunks, chunk_size : int
        Number of tasks and members per task.
    wall_time : float
        Seconds spent evaluating the members (excluding the worst-case analysis and the
        set-up): from the first task sent to the finished table.
    setup_time : float
        Seconds before that: connecting to the cluster, importing the evaluation modules
        in its workers and sending them the loop data (0 in-process).
    """

    mode: str
    address: str | None
    workers: int
    chunks: int
    chunk_size: int
    wall_time: float
    setup_time: float = 0.0


def _progress(bar: Any, prefix: str) -> Any:
    """A Dask callback advancing ``bar`` when a chunk task of the local scheduler finishes.

    Dask is imported here, not at module level, so importing :mod:`afcsynth.robust` (for
    its report or sampling types) does not load Dask.
    """
    from dask.callbacks import Callback

    class _Progress(Callback):
        def _posttask(self, key: Any, result: Any, dsk: Any, state: Any, worker_id: Any) -> None:
            name = key[0] if isinstance(key, tuple) else key
            if isinstance(name, str) and name.startswith(prefix):
                bar.update(len(result))

    return _Progress()


def _run_local(
    mode: str, data: LoopData, chunks: Sequence[Sequence[DeltaSpec]], bar: Any
) -> list[SampleTable]:
    import dask

    prefix = f"robust-chunk-{uuid.uuid4().hex}"
    shared = dask.delayed(data, name=f"robust-data-{uuid.uuid4().hex}", traverse=False)
    tasks = [
        dask.delayed(evaluate_chunk, name=f"{prefix}-{i}", pure=False)(
            shared, dask.delayed(list(chunk), name=f"{prefix}-in-{i}", traverse=False)
        )
        for i, chunk in enumerate(chunks)
    ]
    with _progress(bar, prefix), blas_threads(_states(data)):
        out = dask.compute(*tasks, scheduler=mode)
    return list(out)


def _states(data: LoopData) -> int:
    """The order of the loop without Δ (what :func:`blas_threads` sizes BLAS by)."""
    return int(data.A.shape[0]) + int(data.Ac.shape[0])


def _client(scheduler: Any) -> tuple[Any, bool]:
    """(client, whether we own it)."""
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    if isinstance(scheduler, str):
        try:
            return Client(scheduler, set_as_default=False, timeout=CONNECT_TIMEOUT), True
        except (OSError, TimeoutError) as exc:
            raise ExecutorError(
                f"scheduler = {scheduler!r}: no Dask scheduler answered within "
                f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__}); start one (dask scheduler) or "
                "leave --scheduler out to run in-process."
            ) from None
    if hasattr(scheduler, "scheduler_address"):
        return Client(scheduler, set_as_default=False), True
    raise ExecutorError(
        f"scheduler = {scheduler!r}: pass None (in-process), 'threads', a scheduler address "
        "such as 'tcp://127.0.0.1:8786', a distributed.Client or a cluster."
    )


def _setup(client: Any, data: LoopData) -> Any:
    """Import the evaluation modules in every worker and send them the loop data once."""
    client.run(warm_worker)
    [shared] = client.scatter([data], broadcast=True, hash=False)
    return shared


def _run_distributed(
    client: Any,
    shared: Any,
    specs: Sequence[DeltaSpec],
    chunks: Sequence[Sequence[DeltaSpec]],
    bar: Any,
) -> SampleTable:
    from distributed import as_completed

    prefix = f"robust-chunk-{uuid.uuid4().hex}"
    futures = [
        client.submit(remote_chunk, shared, pack_members(chunk), key=f"{prefix}-{i}", pure=False)
        for i, chunk in enumerate(chunks)
    ]
    done: dict[str, Any] = {}
    for fut, result in as_completed(futures, with_results=True, loop=client.loop):
        done[fut.key] = unpack_part(result)  # while the workers go on
        bar.update(result.deltas.count)
    parts = [done[fut.key] for fut in futures]
    client.cancel(futures)
    return join_rows(parts, specs)


def run_chunks(
    data: LoopData,
    specs: Sequence[DeltaSpec],
    *,
    scheduler: Any = None,
    chunk_size: int = CHUNK_SIZE,
    progress: bool = False,
) -> tuple[SampleTable, ExecutorInfo]:
    """Evaluate every member, ``chunk_size`` per task, on the chosen scheduler.

    Parameters
    ----------
    data : LoopData
        The shared loop data (sent once to a cluster).
    specs : sequence of DeltaSpec
        The members.
    scheduler : None, str, distributed.Client or a cluster
        Where the chunks run (see the module docstring's table).
    chunk_size : int
        Members per task, ≥ 1 (the same chunks on every scheduler).
    progress : bool
        Show a tqdm bar counting evaluated members.

    Returns
    -------
    (SampleTable, ExecutorInfo)
        The rows are in the order of ``specs`` whatever the scheduler.

    Raises
    ------
    ExecutorError
        For an unusable ``scheduler`` or ``chunk_size < 1``.
    """
    if chunk_size < 1:
        raise ExecutorError(f"chunk_size must be ≥ 1, got {chunk_size}.")
    from tqdm.auto import tqdm

    chunks = [list(specs[i : i + chunk_size]) for i in range(0, len(specs), chunk_size)]
    setup = 0.0
    bar = tqdm(total=len(specs), unit="Δ", desc="robustness", disable=not progress)
    with objects_frozen():  # the collector skips the heap that exists (gc_freeze)
        try:
            if scheduler is None or (isinstance(scheduler, str) and scheduler in _LOCAL):
                mode = _LOCAL[scheduler]
                start = time.perf_counter()
                parts = _run_local(mode, data, chunks, bar) if chunks else []
                table = SampleTable.concatenate(parts)
                address, workers = None, 1
            elif isinstance(scheduler, str) and "://" not in scheduler:
                raise ExecutorError(
                    f"scheduler = {scheduler!r} is neither 'synchronous', 'threads' nor an "
                    "address such as 'tcp://127.0.0.1:8786'."
                )
            else:
                begin = time.perf_counter()
                client, owned = _client(scheduler)
                try:
                    shared = _setup(client, data)
                    start = time.perf_counter()
                    setup = start - begin
                    table = _run_distributed(client, shared, specs, chunks, bar)
                    wall = time.perf_counter() - start
                    client.cancel([shared])
                    address = str(client.scheduler.address)
                    workers = len(client.scheduler_info().get("workers", {}))
                finally:
                    if owned:
                        client.close()
                mode = "distributed"
        finally:
            bar.close()
    if mode != "distributed":
        wall = time.perf_counter() - start
    info = ExecutorInfo(mode, address, workers, len(chunks), chunk_size, wall, setup)
    return table, info

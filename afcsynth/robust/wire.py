"""The compact form in which a campaign's members and rows travel to and from a Dask worker.

A chunk of :class:`~afcsynth.robust.sampling.DeltaSpec` is a list of small Python objects
(a :class:`~afcsynth.robust.siso.Siso` with four arrays each), and so is the
:class:`~afcsynth.robust.verdict.SampleTable` that comes back (one realised Δ per row).
Pickling them object by object costs the client — which shares the cores with the workers
on a local cluster — about as much per member as a tenth of the evaluation itself
(issue 18, item 4). Here they travel as a few stacked arrays per order instead:

* :func:`pack_members` / :func:`unpack_members` — names, kinds, targets (NaN for an
  absolute member) and the realisations stacked by order;
* :func:`remote_chunk` — what a worker runs: unpack, :func:`afcsynth.robust.evaluate.
  evaluate_chunk` with BLAS pinned (:func:`afcsynth._threads.blas_threads`), and pack the
  rows as one float block, the verdicts and the realised Δ stacked by order;
* :func:`unpack_part` and :func:`join_rows` — the client's side: each chunk unpacked as
  it arrives, the table built once from all of them.

The realisations are rebuilt from the same floats (views of the stacked arrays, read-only),
so a table evaluated on a worker is bit for bit the one evaluated in-process.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth.robust.siso import Siso
from afcsynth.robust.verdict import FLOAT_COLUMNS, SampleTable

__all__ = [
    "PackedMembers",
    "PackedRows",
    "PackedSystems",
    "RowsPart",
    "join_rows",
    "pack_members",
    "pack_systems",
    "remote_chunk",
    "unpack_members",
    "unpack_part",
    "unpack_systems",
    "warm_worker",
]

FloatArray = NDArray[np.float64]

ROW_COLUMNS = FLOAT_COLUMNS[:-1]
"""The float columns of a packed row block, in the order of its rows (the table's, without
``baseline_tail``)."""


@dataclass(frozen=True)
class PackedSystems:
    """Realisations grouped by order.

    Attributes
    ----------
    count : int
        Number of systems.
    groups : tuple of (ndarray, ndarray, ndarray, ndarray, ndarray)
        Per order k: the positions (int64), A (b, k, k), B (b, k), C (b, k), D (b,).
    """

    count: int
    groups: tuple[tuple[NDArray[np.int64], FloatArray, FloatArray, FloatArray, FloatArray], ...]


def pack_systems(systems: Sequence[Siso]) -> PackedSystems:
    """Stack ``systems`` by order (one set of arrays per order).

    Parameters
    ----------
    systems : sequence of Siso
        The realisations.
    """
    orders = np.fromiter((s.order for s in systems), dtype=np.int64, count=len(systems))
    groups = []
    for k in np.unique(orders).tolist():
        idx = np.flatnonzero(orders == k)
        sel = [systems[i] for i in idx.tolist()]
        b = len(sel)
        groups.append(
            (
                idx,
                np.array([s.A for s in sel], dtype=float).reshape(b, k, k),
                np.array([s.B for s in sel], dtype=float).reshape(b, k),
                np.array([s.C for s in sel], dtype=float).reshape(b, k),
                np.array([s.D for s in sel], dtype=float),
            )
        )
    return PackedSystems(len(systems), tuple(groups))


def _trusted(a: FloatArray, b: FloatArray, c: FloatArray, d: float) -> Siso:
    """A Siso of arrays that already passed its checks (read-only views, no copy)."""
    out = object.__new__(Siso)
    out.__dict__.update(A=a, B=b, C=c, D=d)  # one call for the frozen fields
    return out


def unpack_systems(packed: PackedSystems) -> list[Siso]:
    """The realisations of :func:`pack_systems`, in their original order.

    Parameters
    ----------
    packed : PackedSystems
        The stacked realisations.
    """
    out: list[Any] = [None] * packed.count
    for idx, a, b, c, d in packed.groups:
        for arr in (a, b, c):
            arr.setflags(write=False)
        for j, (i, dj) in enumerate(zip(idx.tolist(), d.tolist(), strict=True)):
            out[i] = _trusted(a[j], b[j], c[j], dj)
    return out


@dataclass(frozen=True)
class PackedMembers:
    """A chunk of members: names, kinds, targets (NaN: absolute) and the stacked Δ."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    targets: FloatArray
    systems: PackedSystems


def pack_members(specs: Sequence[Any]) -> PackedMembers:
    """The compact form of a chunk of :class:`~afcsynth.robust.sampling.DeltaSpec`.

    Parameters
    ----------
    specs : sequence of DeltaSpec
        The members.
    """
    targets = np.array([math.nan if s.target is None else s.target for s in specs], dtype=float)
    return PackedMembers(
        tuple(s.name for s in specs),
        tuple(s.kind for s in specs),
        targets,
        pack_systems([s.system for s in specs]),
    )


def unpack_members(packed: PackedMembers) -> list[Any]:
    """The DeltaSpec list of :func:`pack_members` (the same floats).

    Parameters
    ----------
    packed : PackedMembers
        The compact chunk.
    """
    from afcsynth.robust.sampling import DeltaSpec

    systems = unpack_systems(packed.systems)
    return [
        DeltaSpec(name, kind, system, None if math.isnan(t) else t)
        for name, kind, system, t in zip(
            packed.names, packed.kinds, systems, packed.targets.tolist(), strict=True
        )
    ]


@dataclass(frozen=True)
class PackedRows:
    """A chunk's rows: the float columns (ROW_COLUMNS × n), verdict values, realised Δ."""

    columns: FloatArray
    verdicts: tuple[str, ...]
    deltas: PackedSystems


def remote_chunk(data: Any, packed: PackedMembers) -> PackedRows:
    """Evaluate a packed chunk (on a worker) and pack its rows.

    BLAS is pinned by :func:`afcsynth._threads.blas_threads` for the loop's size (one
    thread at these sizes), whatever the worker's environment, and the allocator's
    thresholds raised for the chunk where Dask's nanny fixed them
    (:func:`afcsynth.robust.allocator.roomy_heap`); the cyclic collector leaves the
    worker's own objects alone meanwhile (:func:`afcsynth.robust.gc_freeze.objects_frozen`).

    Parameters
    ----------
    data : LoopData
        The shared loop (scattered once to every worker).
    packed : PackedMembers
        The chunk.
    """
    from afcsynth._threads import blas_threads
    from afcsynth.robust.allocator import roomy_heap
    from afcsynth.robust.evaluate import evaluate_chunk
    from afcsynth.robust.gc_freeze import objects_frozen

    states = int(np.shape(data.A)[0]) + int(np.shape(data.Ac)[0])
    with objects_frozen(), roomy_heap(), blas_threads(states):
        specs = unpack_members(packed)
        table = evaluate_chunk(data, specs)
    columns = np.stack([np.asarray(getattr(table, c), dtype=float) for c in ROW_COLUMNS])
    return PackedRows(columns, tuple(v.value for v in table.verdicts), pack_systems(table.deltas))


@dataclass(frozen=True)
class RowsPart:
    """A chunk's rows unpacked on the client (:func:`unpack_part`), ready to be joined."""

    columns: FloatArray
    verdicts: tuple[str, ...]
    orders: NDArray[np.int64]
    deltas: list[Siso]


def unpack_part(part: PackedRows) -> RowsPart:
    """The rows of one packed chunk, unpacked (done as each chunk arrives, so that the
    client's work overlaps the workers' instead of following the last chunk).

    Parameters
    ----------
    part : PackedRows
        What :func:`remote_chunk` returned for the chunk.
    """
    order = np.empty(part.deltas.count, dtype=np.int64)
    for idx, a, *_ in part.deltas.groups:
        order[idx] = a.shape[1]
    return RowsPart(part.columns, part.verdicts, order, unpack_systems(part.deltas))


def join_rows(parts: Sequence[RowsPart], specs: Sequence[Any]) -> SampleTable:
    """The SampleTable of the unpacked chunks ``parts`` of ``specs`` (in order), built once.

    Parameters
    ----------
    parts : sequence of RowsPart
        :func:`unpack_part` of what :func:`remote_chunk` returned for consecutive chunks
        of ``specs``.
    specs : sequence of DeltaSpec
        The members (their names and kinds).
    """
    if parts:
        block = np.concatenate([p.columns for p in parts], axis=1)
        orders = np.concatenate([p.orders for p in parts])
    else:
        block = np.zeros((len(ROW_COLUMNS), 0))
        orders = np.zeros(0, dtype=np.int64)
    cols = {name: block[i] for i, name in enumerate(ROW_COLUMNS)}
    return SampleTable.build(
        names=[s.name for s in specs],
        kinds=[s.kind for s in specs],
        orders=orders,
        verdicts=[v for p in parts for v in p.verdicts],
        deltas=[x for p in parts for x in p.deltas],
        **cols,
    )


def warm_worker() -> int:
    """Import the evaluation modules in a worker (outside the timed evaluation); its pid.

    Returns
    -------
    int
        The worker's process id.
    """
    import os

    import afcsynth._threads
    import afcsynth.robust.evaluate  # loads control, scipy.linalg

    afcsynth._threads._controller()
    return os.getpid()

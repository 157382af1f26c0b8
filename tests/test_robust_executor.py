"""The campaign's executor (issue 18, item 4): the compact wire form and the cluster path.

The reference is the in-process synchronous scheduler: the same seed must give the same
table bit for bit on Dask's thread pool and on a two-worker process cluster (the chunks
do not depend on the scheduler, and the wire form carries the same floats), for the norm
set and for a weighted set (whose realised Δ have more states than the drawn ones).
"""

from __future__ import annotations

import os
import pickle
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import afcsynth as afc
from afcsynth import synthesis as syn
from afcsynth.robust import UncertaintySet, loop_data, verify_robustness
from afcsynth.robust.evaluate import evaluate_chunk
from afcsynth.robust.executor import CHUNK_SIZE, run_chunks
from afcsynth.robust.verdict import SampleTable
from afcsynth.robust.verify import _base_loop, _members
from afcsynth.robust.wire import (
    join_rows,
    pack_members,
    pack_systems,
    remote_chunk,
    unpack_members,
    unpack_part,
    unpack_systems,
    warm_worker,
)

REPO = Path(__file__).resolve().parents[1]
BETA = 0.5
WEIGHT = ([0.5, 0.1], [1.0, 1.0])  # |W| from 0.1 at ω = 0 to 0.5 at high frequency
COLUMNS = ("size", "delta_norm", "abscissa", "margin", "small_gain", "rms_head", "rms_tail")


@pytest.fixture(scope="module")
def problem() -> afc.Problem:
    return afc.load_spec("4.3")


@pytest.fixture(scope="module")
def fast(problem: afc.Problem) -> syn.GainDesign:
    return syn.hinf_fast(problem.model(), beta=BETA)


def _campaign(problem: afc.Problem, fast: syn.GainDesign, uset: UncertaintySet) -> tuple[Any, Any]:
    model = fast.model
    data = loop_data(model, fast.L, uset, _base_loop(problem, model), t_final=20.0)
    specs = _members(
        problem,
        data,
        model,
        uset,
        samples=60,
        seed=5,
        structured=True,
        extra=[([0.3], [1.0, 2.0])],
        orders=(1, 2, 3, 4),
        eps=1e-3,
    )
    return data, specs


def _assert_same_table(a: SampleTable, b: SampleTable) -> None:
    assert a.names == b.names and a.kinds == b.kinds and a.verdicts == b.verdicts
    assert np.array_equal(a.orders, b.orders)
    for col in COLUMNS:
        assert np.array_equal(getattr(a, col), getattr(b, col), equal_nan=True), col
    for x, y in zip(a.deltas, b.deltas, strict=True):
        assert x.order == y.order and x.D == y.D
        for m in ("A", "B", "C"):
            assert np.array_equal(getattr(x, m), getattr(y, m))
            assert not getattr(y, m).flags.writeable


def test_wire_round_trip_and_remote_chunk_is_evaluate_chunk(
    problem: afc.Problem, fast: syn.GainDesign
) -> None:
    data, specs = _campaign(problem, fast, UncertaintySet.norm_bound(BETA))
    orders = {s.system.order for s in specs}
    assert {0, 1, 4} <= orders  # static gains, lags and the random orders all travel
    back = unpack_members(pickle.loads(pickle.dumps(pack_members(specs))))
    assert [s.name for s in back] == [s.name for s in specs]
    assert [s.kind for s in back] == [s.kind for s in specs]
    assert [s.target for s in back] == [s.target for s in specs]  # None stays None
    assert any(s.target is None for s in back) and any(s.target is not None for s in back)
    for x, y in zip(specs, back, strict=True):
        assert np.array_equal(x.system.A, y.system.A) and x.system.D == y.system.D
        assert np.array_equal(x.system.C, y.system.C)
    systems = [s.system for s in specs]
    assert len(unpack_systems(pack_systems(systems))) == len(systems)
    # a worker's packed rows rebuild the in-process table exactly
    chunks = [specs[i : i + 25] for i in range(0, len(specs), 25)]
    ref = SampleTable.concatenate([evaluate_chunk(data, c) for c in chunks])
    parts = [pickle.loads(pickle.dumps(remote_chunk(data, pack_members(c)))) for c in chunks]
    _assert_same_table(ref, join_rows([unpack_part(p) for p in parts], specs))
    assert len(join_rows([], [])) == 0


def test_threads_give_the_synchronous_table_bit_for_bit(
    problem: afc.Problem, fast: syn.GainDesign
) -> None:
    data, specs = _campaign(problem, fast, UncertaintySet.norm_bound(BETA))
    a, ia = run_chunks(data, specs, chunk_size=17)
    b, ib = run_chunks(data, specs, scheduler="threads", chunk_size=17)
    _assert_same_table(a, b)
    assert ia.chunks == ib.chunks == -(-len(specs) // 17)
    assert ia.setup_time == ib.setup_time == 0.0 and ia.wall_time > 0.0


def test_default_chunk_size() -> None:
    import inspect

    assert CHUNK_SIZE == 500
    sig = inspect.signature(verify_robustness)
    assert sig.parameters["chunk_size"].default == CHUNK_SIZE
    assert inspect.signature(run_chunks).parameters["chunk_size"].default == CHUNK_SIZE


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    pytest.importorskip("distributed")
    from benchmarks.common import local_cluster

    with local_cluster(2) as (client, _):  # two processes × 1 thread, the checkout on their path
        client.run(warm_worker)  # the workers' imports, outside the tests' time
        yield client


@pytest.mark.parametrize("kind", ["norm", "weight"])
def test_two_worker_cluster_gives_the_synchronous_table_bit_for_bit(
    problem: afc.Problem, fast: syn.GainDesign, cluster: Any, kind: str
) -> None:
    uset = UncertaintySet.norm_bound(BETA) if kind == "norm" else UncertaintySet.weighted(WEIGHT)
    data, specs = _campaign(problem, fast, uset)
    local, li = run_chunks(data, specs, chunk_size=20)
    remote, ri = run_chunks(data, specs, scheduler=cluster, chunk_size=20)
    _assert_same_table(local, remote)
    assert ri.mode == "distributed" and ri.workers == 2 and ri.chunks == li.chunks > 2
    assert ri.setup_time > 0.0 and ri.wall_time > 0.0
    if kind == "weight":  # the realised Δ = W·Δ̃ carries W's state
        drawn = np.array([s.system.order for s in specs])
        scaled = np.array([s.target is not None for s in specs])
        assert np.array_equal(remote.orders[scaled], drawn[scaled] + 1)
        assert np.array_equal(remote.orders[~scaled], drawn[~scaled]) and (~scaled).any()
    # the loop data and the chunks are released on the workers afterwards (asynchronously)
    deadline = time.monotonic() + 10.0
    while cluster.who_has() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not cluster.who_has()


_FAULTS = """
import json, resource, numpy as np
from afcsynth.robust.allocator import roomy_heap

def faults():
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(50):
        a = np.ones(1 << 17)  # 1 MiB, above the fixed 128 KiB mmap threshold
        del a
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

outside = faults()
with roomy_heap() as raised:
    faults()  # the heap grows once
    inside = faults()
print(json.dumps({"raised": raised, "outside": outside, "inside": inside, "after": faults()}))
"""


@pytest.mark.parametrize("nanny", [True, False])
def test_roomy_heap_only_where_dasks_nanny_fixed_the_thresholds(nanny: bool) -> None:
    """With the nanny's MALLOC_TRIM_THRESHOLD_ a 1 MiB array faults in all 256 of its pages
    on every allocation; inside roomy_heap it reuses the heap (no faults), and the nanny's
    thresholds are back afterwards. Without that variable (adaptive thresholds) it does
    nothing."""
    import json
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])
    if nanny:
        env["MALLOC_TRIM_THRESHOLD_"] = "65536"
    res = subprocess.run(
        [sys.executable, "-c", _FAULTS], env=env, capture_output=True, text=True, check=True
    )
    out = json.loads(res.stdout)
    assert out["raised"] is nanny
    if nanny:
        assert out["outside"] >= 50 * 200 and out["after"] >= 50 * 200, out
        assert out["inside"] < 100, out

"""The RMS quadrature of a decimated run: running integrals at the kept samples.

A run with ``decimate = k`` keeps every k-th output sample (:func:`afcsynth.simulate.simulate`)
and, so that memory stays proportional to what is kept, does not keep the trajectory at
the quadrature nodes either: while the chunks are propagated, the Gauss–Legendre rule of
each interval is applied at once and only the integral of s² between consecutive kept
samples is recorded, for every scalar signal. ∫_{t0}^{t1} s² dt is the sum of those
segments — exact to the same quadrature, and free of the cancellation a running total
would suffer in a late window of a decaying e — for windows whose edges are kept
samples; other edges are refused (the nodes of the interval they cut are gone).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import readonly
from afcsynth.controllers.base import LTIController
from afcsynth.errors import RangeError
from afcsynth.simulate.engine_exact import iter_exact
from afcsynth.simulate.evaluate import evaluate, inputs_from_exosystem
from afcsynth.simulate.loop import EquivalentDisturbance, Loop
from afcsynth.simulate.result import Quadrature, SimResult
from afcsynth.simulate.timeline import Timeline

__all__ = ["KeptQuadrature", "simulate_kept"]


@dataclass(frozen=True, eq=False)
class KeptQuadrature(Quadrature):
    """A :class:`Quadrature` holding the integrals of s² between the kept samples.

    Attributes
    ----------
    times : ndarray (K,)
        The kept sample times (first 0, last t_final).
    segments : mapping of str to ndarray (K,)
        ∫ s² dt from the previous kept sample to each kept sample (0 at the first).
    step : float
        The spacing of the kept samples (for the error message).
    """

    times: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    segments: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)
    step: float = 0.0

    def _index(self, t: float) -> int:
        i = int(np.argmin(np.abs(self.times - t)))
        if abs(self.times[i] - t) > 1e-9 * max(self.step, 1e-300) + 1e-12 * abs(t):
            raise RangeError(
                f"the RMS window edge {t:g} s is not a kept sample of this decimated run "
                f"(every {self.step:g} s); choose edges on that grid or simulate with "
                "decimate=1."
            )
        return i

    def integral_of_square(self, name: str, t0: float, t1: float) -> float:
        """The sum of the segments between t0 and t1 for ``name`` (edges on kept samples).

        Parameters
        ----------
        name : str
            A scalar signal.
        t0, t1 : float
            The window's edges, kept sample times.
        """
        seg = self.segments[name]
        return float(np.sum(seg[self._index(t0) + 1 : self._index(t1) + 1]))


def simulate_kept(
    loop: Loop,
    block: LTIController,
    tl: Timeline,
    decimate: int,
    *,
    result: Callable[..., SimResult],
    chunk: int,
) -> SimResult:
    """The exact engine in chunks, keeping every ``decimate``-th sample and the integrals of
    the squared signals between them (:class:`KeptQuadrature`).

    Parameters
    ----------
    loop : Loop
        The plant and its signals (exact-capable).
    block : LTIController
        The LTI block.
    tl : Timeline
        The time partition.
    decimate : int
        Keep every ``decimate``-th output sample (and the last).
    result : callable
        Assembles the :class:`SimResult` (``afcsynth.simulate.run._result``).
    chunk : int
        Intervals per chunk.
    """

    start = time.perf_counter()
    d1_of_loop = loop.equivalent_disturbance(block.basis)

    def eq() -> EquivalentDisturbance:
        return d1_of_loop

    sample_idx = np.flatnonzero(tl.is_sample)
    keep = np.zeros(tl.events.size, dtype=bool)
    keep[sample_idx[::decimate]] = True
    keep[sample_idx[-1]] = True
    kept_t: list[NDArray[np.float64]] = []
    kept_x: list[NDArray[np.float64]] = []
    kept_run: list[dict[str, NDArray[np.float64]]] = []
    pending: dict[str, float] = {}  # integral since the last kept sample
    weights = np.asarray(tl.unit_weights)
    for lo, at_events, at_nodes, exo_nodes in iter_exact(loop, block, tl, chunk=chunk):
        hi = lo + at_nodes.shape[0]
        node_t = tl.events[lo:hi, None] + tl.h[lo:hi, None] * tl.unit_nodes
        per = {
            k: tl.h[lo:hi] * ((v * v) @ weights)
            for k, v in evaluate(
                loop, block, eq, node_t, at_nodes, inputs_from_exosystem(loop, node_t, exo_nodes)
            )
            .scalars()
            .items()
        }
        # the integral from the previous kept sample up to each kept event of the chunk
        # (segments, not a running total: a late window of a decaying e would cancel)
        ev = np.arange(lo, hi + 1)
        sel = keep[ev] & ((ev < hi) | (hi == tl.h.size))
        pos = np.flatnonzero(sel)
        seg: dict[str, NDArray[np.float64]] = {}
        bounds = np.concatenate(([0], pos))
        empty = np.diff(np.concatenate((bounds, [hi - lo + 1]))) == 0
        for k, v in per.items():
            # sums[j]: the intervals from bounds[j] to bounds[j + 1] (the last: to the end)
            sums = np.add.reduceat(np.append(v, 0.0), bounds)
            sums[empty] = 0.0
            seg[k] = sums[: pos.size].copy()
            if pos.size:
                seg[k][0] += pending.get(k, 0.0)
                pending[k] = float(sums[pos.size])
            else:
                pending[k] = pending.get(k, 0.0) + float(sums[0])
        kept_t.append(tl.events[ev[sel]])
        kept_x.append(at_events[sel])
        kept_run.append(seg)
    t = np.concatenate(kept_t)
    states = np.concatenate(kept_x)
    segments = {k: readonly(np.concatenate([r[k] for r in kept_run])) for k in kept_run[0]}
    at_t = evaluate(loop, block, eq, t, states)
    quad = KeptQuadrature(
        tl.events[:0],
        tl.h[:0],
        tl.unit_nodes,
        tl.unit_weights,
        {},
        times=readonly(t),
        segments=segments,
        step=float(decimate * tl.h[0]) if tl.h.size else 0.0,
    )
    stats = {
        "engine": "exact",
        "wall_time": time.perf_counter() - start,
        "intervals": int(tl.h.size),
        "decimate": decimate,
        "kept_samples": int(t.size),
    }
    return result(loop, block, "exact", eq, t, at_t, states, quad, stats)

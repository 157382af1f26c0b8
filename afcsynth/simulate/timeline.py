"""The time partition both engines share: output grid, breakpoints, quadrature nodes.

Events are the output samples t_i = i·dt plus every breakpoint of a piecewise-linear
input and every freeze-window edge. A breakpoint within 1e-9·dt of a sample is that
sample (the two floats name the same instant); any other breakpoint becomes an extra
event, so no interval ever straddles a breakpoint. Between two consecutive samples the
step is exactly dt, which keeps the propagation free of accumulated rounding in t.

Every interval carries ``QUAD_NODES`` Gauss–Legendre nodes: the engines evaluate the
trajectory there, and :meth:`afcsynth.simulate.SimResult.rms` integrates by quadrature
(exact for polynomials of degree 7 on each interval, and each interval is smooth).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import readonly
from afcsynth.errors import RangeError

__all__ = ["QUAD_NODES", "Timeline", "build_timeline"]

QUAD_NODES = 4
_SNAP = 1e-9


@dataclass(frozen=True, eq=False)
class Timeline:
    """Events, interval lengths, adaptation modes, ODE segments and quadrature nodes.

    Attributes
    ----------
    events : ndarray (E,)
        Sorted event times.
    is_sample : ndarray of bool (E,)
        Which events are output samples.
    h : ndarray (E−1,)
        Interval lengths (exactly dt between consecutive samples).
    adapting : ndarray of bool (E−1,)
        The controller's adaptation mode on each interval.
    cuts : ndarray of int
        Event indices where the equations change (breakpoints, freeze edges), including
        the first and last event; the ODE engine integrates cut to cut.
    unit_nodes, unit_weights : ndarray (q,)
        The nodes in [0, 1] and their weights (summing to 1).
    """

    events: NDArray[np.float64]
    is_sample: NDArray[np.bool_]
    h: NDArray[np.float64]
    adapting: NDArray[np.bool_]
    cuts: NDArray[np.intp]
    unit_nodes: NDArray[np.float64]
    unit_weights: NDArray[np.float64]

    @property
    def nodes(self) -> NDArray[np.float64]:
        """(E−1, q): the Gauss–Legendre nodes of each interval (made when asked for, so a
        long chunked run does not hold them)."""
        return np.asarray(self.events[:-1, None] + self.h[:, None] * self.unit_nodes)

    @property
    def samples(self) -> NDArray[np.float64]:
        """The output grid."""
        return np.asarray(self.events[self.is_sample])


@functools.cache
def _unit_rule() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The Gauss–Legendre nodes and weights on [0, 1] (read-only, made once)."""
    x, w = np.polynomial.legendre.leggauss(QUAD_NODES)
    return readonly((x + 1.0) / 2.0), readonly(w / 2.0)


def build_timeline(
    t_final: float,
    dt: float,
    breakpoints: NDArray[np.float64],
    freeze: tuple[tuple[float, float], ...] = (),
) -> Timeline:
    """Partition [0, t_final] (see the module docstring).

    ``freeze`` are the controller's drop-out windows [t0, t1): an interval is frozen when
    its midpoint lies in one (the rule of :meth:`Controller.adapting`).
    """
    if not (math.isfinite(t_final) and t_final > 0.0):
        raise RangeError(f"t_final = {t_final!r} must be a finite time > 0.")
    if not (math.isfinite(dt) and 0.0 < dt <= t_final):
        raise RangeError(f"dt = {dt!r} must be in (0, t_final = {t_final:g}].")
    n = math.floor(t_final / dt + _SNAP)
    if n > 10_000_000:
        raise RangeError(f"t_final/dt = {t_final / dt:.3g} samples; at most 1e7 are supported.")
    grid: NDArray[np.float64] = np.arange(n + 1, dtype=float) * dt
    steps = np.full(n, dt)
    if t_final - grid[-1] > _SNAP * dt:
        grid = np.append(grid, t_final)
        steps = np.append(steps, t_final - grid[-2])
    else:
        grid[-1] = t_final
    tol = _SNAP * dt
    extra = np.unique(
        np.concatenate(
            (
                np.asarray(breakpoints, dtype=float),
                np.array([v for w in freeze for v in w], dtype=float),
            )
        )
    )
    extra = extra[(extra > tol) & (extra < t_final - tol)]
    idx = np.clip(np.rint(extra / dt).astype(np.intp), 0, grid.size - 1)
    on_grid = np.abs(grid[idx] - extra) <= tol
    cut_samples = idx[on_grid]
    inserted = extra[~on_grid]

    if inserted.size:
        times, sample, h, cuts = _merge(grid, steps, inserted, cut_samples)
    else:  # the usual grid: the events are the samples (no sort, no copies)
        times, sample, h = grid, np.ones(grid.size, bool), steps
        cuts = np.unique(np.concatenate(([0, grid.size - 1], cut_samples))).astype(np.intp)
    if np.any(h <= 0.0):
        raise RangeError("the event times are not strictly increasing; check the breakpoints.")

    unit_nodes, unit_weights = _unit_rule()
    modes = np.ones(h.size, bool)
    if freeze:
        mids = times[:-1] + 0.5 * h
        for t0, t1 in freeze:
            modes &= ~((mids >= t0) & (mids < t1))
    return Timeline(
        _frozen(times),
        _frozen(sample),
        _frozen(h),
        _frozen(modes),
        _frozen(cuts),
        unit_nodes,
        unit_weights,
    )


def _frozen(a: NDArray[Any]) -> NDArray[Any]:
    """``a`` (made here, referenced nowhere else) made read-only in place."""
    a.setflags(write=False)
    return a


def _merge(
    grid: NDArray[np.float64],
    steps: NDArray[np.float64],
    inserted: NDArray[np.float64],
    cut_samples: NDArray[np.intp],
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64], NDArray[np.intp]]:
    """Events, sample flags, interval lengths and cut indices with extra events inserted."""
    times = np.concatenate((grid, inserted))
    sample = np.concatenate((np.ones(grid.size, bool), np.zeros(inserted.size, bool)))
    gidx = np.concatenate((np.arange(grid.size), np.full(inserted.size, -1)))
    is_cut = np.zeros(times.size, bool)
    is_cut[cut_samples] = True
    is_cut[grid.size :] = True
    order = np.argsort(times, kind="stable")
    times, sample, gidx, is_cut = times[order], sample[order], gidx[order], is_cut[order]
    is_cut[0] = is_cut[-1] = True
    h = np.diff(times)
    both = sample[:-1] & sample[1:]
    h[both] = steps[gidx[:-1][both]]
    return times, sample, h, np.flatnonzero(is_cut).astype(np.intp)

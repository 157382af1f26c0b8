"""Exact propagation of an LTI closed loop with harmonic and piecewise-linear inputs.

The loop state X = (z, x_c) is augmented with the harmonic exosystem x_h of the Fourier
inputs, S = (X, x_h), so that Ṡ = A_S S + B_S p(t) where p collects the piecewise-linear
inputs. On an interval free of breakpoints p(t) = p_k + m_k (t − t_k) exactly, and

    M_h = expm(h·[[A_S, B_S, 0], [0, 0, I], [0, 0, 0]]) = [[Φ, Γ1, Γ2], [0, I, hI], [0, 0, I]]

maps the augmented state a_k = (S_k, p_k, m_k) to a_{k+1} with no step-size tolerance
involved (the first-order-hold form of the matrix-exponential method). Between two
breakpoints the augmented state is autonomous, a_{k+j} = M_h^j a_k, so a run of m equal
steps needs no loop over its steps: by doubling, rows [2^b, 2^(b+1)) of the run's state
array are rows [0, 2^b) times (M^(2^b))ᵀ — log₂ m products written in place, and log₂ m
squarings cached per step matrix (:func:`_run_states`). One matrix is computed per
distinct (interval length, adaptation mode) and reused, plus one per quadrature-node
fraction for the RMS quadrature; the states at the nodes, the exosystem's included, are
one batched product per step matrix as well. (A block diagonalisation of M was measured
and not adopted: its real-Schur set-up alone costs about half the doubling products here,
and the states at every sample cost n² per step again; docs/performance.md.)

:func:`iter_exact` yields the trajectory in chunks of events (constant memory for any
horizon; :func:`afcsynth.simulate.simulate` with ``decimate`` keeps only what it needs);
:func:`propagate_exact` concatenates them.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from afcsynth.controllers.base import LTIController
from afcsynth.errors import SimulationError
from afcsynth.simulate.loop import Loop
from afcsynth.simulate.timeline import Timeline
from afcsynth.simulate.trajectory import Trajectory

__all__ = ["closed_loop_matrices", "iter_exact", "propagate_exact"]


def closed_loop_matrices(
    loop: Loop, controller: LTIController, adapting: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(F, G_w) of the closed loop Ẋ = F X + G_w w, X = (z, x_c), w = (d, r, ξ).

    u = C_c x_c + D_c e_m is closed algebraically with e_m = C_e z + D_eu u + D_mw w.
    """
    side = loop.side
    bm = controller.state_space(adapting)
    k = side.loop_gain(bm.D)
    kz = k * bm.D * side.C_e
    kc = k * bm.C[0]
    kw = k * bm.D * side.D_mw
    cm_z = side.C_e + side.D_eu * kz
    cm_c = side.D_eu * kc
    dm_w = side.D_mw + side.D_eu * kw
    f = np.block(
        [
            [side.A + np.outer(side.B_u, kz), np.outer(side.B_u, kc)],
            [bm.B @ cm_z[None, :], bm.A + bm.B @ cm_c[None, :]],
        ]
    )
    g = np.vstack((side.B_w + np.outer(side.B_u, kw), bm.B @ dm_w[None, :]))
    return f, g


def _augmented(
    loop: Loop, controller: LTIController, adapting: bool
) -> tuple[NDArray[np.float64], int, int]:
    """The FOH generator [[A_S, B_S, 0], [0, 0, I], [0, 0, 0]], dim S, number of PWL inputs."""
    f, g = closed_loop_matrices(loop, controller, adapting)
    exo = loop.exo
    hx = exo.harmonic
    pw = list(exo.pwl_channels)
    nx, nh, npw = f.shape[0], hx.size, len(pw)
    ns = nx + nh
    m = np.zeros((ns + 2 * npw, ns + 2 * npw))
    m[:nx, :nx] = f
    m[:nx, nx:ns] = g @ hx.W
    m[nx:ns, nx:ns] = hx.A
    m[:nx, ns : ns + npw] = g[:, pw]
    m[ns : ns + npw, ns + npw :] = np.eye(npw)
    return m, ns, npw


class _Steps:
    """The step matrices of one loop: M_u (full FOH) and the node blocks of each key."""

    def __init__(self, loop: Loop, controller: LTIController, tl: Timeline) -> None:
        modes = [bool(v) for v in np.unique(tl.adapting)]
        gens = {mode: _augmented(loop, controller, mode) for mode in modes}
        _, self.ns, self.npw = gens[modes[0]]
        self.na = self.ns + 2 * self.npw
        self.nx = self.ns - loop.exo.harmonic.size
        h = np.asarray(tl.h)
        if h.size and len(modes) == 1 and np.all(h == h[0]):  # the usual grid: one key
            kid = np.broadcast_to(np.intp(0), h.size)  # no memory per step
            keys = {(modes[0], float(h[0])): 0}
        else:
            hs, hid = np.unique(h, return_inverse=True)
            code = 2 * hid.reshape(-1) + tl.adapting
            codes, kid = np.unique(code, return_inverse=True)
            keys = {(bool(c % 2), float(hs[c // 2])): u for u, c in enumerate(codes.tolist())}
        self.kid = np.asarray(kid, dtype=np.intp).reshape(-1)
        self.cut = np.zeros(tl.h.size + 1, dtype=bool)  # events where the equations change
        self.cut[np.asarray(tl.cuts)] = True
        self._gens, self._keys, self._fractions = gens, keys, tl.unit_nodes
        self.full = np.empty((len(keys), self.na, self.na))
        for (adapting, step), u in keys.items():
            self.full[u] = expm(gens[adapting][0] * step)
        self._nodes: NDArray[np.float64] | None = None
        self._squares: dict[int, list[NDArray[np.float64]]] = {}

    @property
    def nodes(self) -> NDArray[np.float64]:
        """(keys, q, ns, na): the maps a_k ↦ (X, x_h) at the quadrature nodes (made on first
        use)."""
        if self._nodes is None:
            fr = self._fractions
            out = np.empty((len(self._keys), fr.size, self.ns, self.na))
            for (adapting, step), u in self._keys.items():
                for j, frac in enumerate(fr):
                    out[u, j] = expm(self._gens[adapting][0] * (frac * step))[: self.ns]
            self._nodes = out
        return self._nodes

    def square(self, u: int, b: int) -> NDArray[np.float64]:
        """M_u^(2^b), by repeated squaring (cached per key)."""
        sq = self._squares.setdefault(u, [self.full[u]])
        while len(sq) <= b:
            sq.append(sq[-1] @ sq[-1])
        return sq[b]


def _run_states(steps: _Steps, u: int, out: NDArray[np.float64]) -> None:
    """Fill ``out`` (m + 1, na), whose row 0 is a0, with a0, M a0, …, M^m a0 by doubling:
    rows [2^b, 2^(b+1)) are rows [0, 2^b) times (M^(2^b))ᵀ, one product each."""
    rows = out.shape[0]
    have, b = 1, 0
    while have < rows:
        take = min(have, rows - have)
        np.matmul(out[:take], steps.square(u, b).T, out=out[have : have + take])
        have += take
        b += 1


def _runs(steps: _Steps, tl: Timeline, lo: int, hi: int) -> list[tuple[int, int, int]]:
    """(key, first interval, one past the last) of the runs of equal steps in [lo, hi)."""
    kid = steps.kid[lo:hi]
    edge = np.flatnonzero((np.diff(kid) != 0) | steps.cut[lo + 1 : hi]) + 1
    starts = np.concatenate(([0], edge))
    ends = np.concatenate((edge, [kid.size]))
    return [(int(kid[a]), lo + int(a), lo + int(b)) for a, b in zip(starts, ends, strict=True)]


def iter_exact(
    loop: Loop, controller: LTIController, tl: Timeline, *, chunk: int = 1 << 16
) -> Iterator[tuple[int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]:
    """The exact trajectory in chunks: (first interval i0, states at i0 … i1, node states,
    exosystem states at the nodes).

    Each chunk covers at most ``chunk`` intervals; its states (z, x_c) include both ends
    (the last is the next chunk's first), the node states are (i1 − i0, q, n) and the
    exosystem's x_h there (i1 − i0, q, n_h). Memory is that of one chunk whatever the
    horizon.

    Parameters
    ----------
    loop : Loop
        The plant and its signals (exact-capable).
    controller : LTIController
        The LTI block.
    tl : Timeline
        The time partition.
    chunk : int
        Intervals per chunk, ≥ 1.

    Raises
    ------
    SimulationError
        If the loop is unstable enough for the state to overflow.
    """
    steps = _Steps(loop, controller, tl)
    for lo, aug in _chunks(steps, loop, controller, tl, chunk):
        nodes = _nodes(steps, lo, aug)
        yield lo, aug[:, : steps.nx], nodes[..., : steps.nx], nodes[..., steps.nx :]


def _chunks(
    steps: _Steps, loop: Loop, controller: LTIController, tl: Timeline, chunk: int
) -> Iterator[tuple[int, NDArray[np.float64]]]:
    exo = loop.exo
    n_int = tl.h.size
    ns, npw = steps.ns, steps.npw
    size = max(1, int(chunk))
    state = np.concatenate((loop.side.z0, controller.initial_state(), exo.harmonic.x0))
    for lo in range(0, n_int, size):
        hi = min(n_int, lo + size)
        p0, slope = exo.pwl_lines(tl.events[lo:hi], tl.h[lo:hi])
        aug = np.empty((hi - lo + 1, steps.na))
        aug[0, :ns] = state
        with np.errstate(over="ignore", invalid="ignore"):
            for u, i0, i1 in _runs(steps, tl, lo, hi):
                aug[i0 - lo, ns : ns + npw] = p0[i0 - lo]
                aug[i0 - lo, ns + npw :] = slope[i0 - lo]
                _run_states(steps, u, aug[i0 - lo : i1 - lo + 1])
        # the drive of each interval as pwl_lines gives it (a run carries it forward)
        aug[:-1, ns : ns + npw] = p0
        aug[:-1, ns + npw :] = slope
        aug[-1, ns:] = aug[-2, ns:] if hi > lo else 0.0
        if not np.all(np.isfinite(aug[:, :ns])):
            bad_row = int(np.argmin(np.all(np.isfinite(aug[:, :ns]), axis=1)))
            raise SimulationError(
                f"the closed loop diverged (non-finite state by t = {tl.events[lo + bad_row]:g} "
                "s): it is unstable. Check λ(A_d − L_d C_d), the plant and Δ (Corollary 4.1: "
                "‖K_L Δ‖∞ < 1)."
            )
        state = aug[-1, :ns].copy()
        yield lo, aug


def _nodes(steps: _Steps, lo: int, aug: NDArray[np.float64]) -> NDArray[np.float64]:
    """(len(aug) − 1, q, ns): the states (X, x_h) at the quadrature nodes of intervals lo,
    lo + 1, …"""
    m = aug.shape[0] - 1
    kid = steps.kid[lo : lo + m]
    nodes = np.empty((m, steps.nodes.shape[1], steps.ns))
    for u in np.unique(kid):
        sel = np.flatnonzero(kid == u)
        blk = steps.nodes[u].reshape(-1, steps.na)  # (q·ns, na)
        nodes[sel] = (aug[sel] @ blk.T).reshape(sel.size, -1, steps.ns)
    return nodes


def propagate_exact(loop: Loop, controller: LTIController, tl: Timeline) -> Trajectory:
    """Propagate the loop over ``tl`` exactly (see the module docstring).

    The states at the quadrature nodes are computed when first asked for
    (:meth:`Trajectory.nodes`), from the augmented states kept for that purpose.

    Parameters
    ----------
    loop : Loop
        The plant and its signals (exact-capable).
    controller : LTIController
        The LTI block.
    tl : Timeline
        The time partition.

    Raises
    ------
    SimulationError
        If the loop is unstable enough for the state to overflow.
    """
    start = time.perf_counter()
    steps = _Steps(loop, controller, tl)
    parts = [aug for _, aug in _chunks(steps, loop, controller, tl, tl.h.size)]
    aug = parts[0]
    exo = loop.exo
    stats = {
        "engine": "exact",
        "wall_time": time.perf_counter() - start,
        "intervals": int(tl.h.size),
        "step_matrices": int(steps.full.shape[0]),
        "augmented_order": steps.na,
        "pwl_inputs": steps.npw,
        "exosystem_order": exo.harmonic.size,
    }
    both = functools.cache(lambda: _nodes(steps, 0, aug))
    return Trajectory(
        aug[:, : steps.nx],
        lambda: both()[..., : steps.nx],
        stats,
        aug[:, steps.nx : steps.ns],
        lambda: both()[..., steps.nx :],
    )

"""Exact propagation of an LTI closed loop with harmonic and piecewise-linear inputs.

The loop state X = (z, x_c) is augmented with the harmonic exosystem x_h of the Fourier
inputs, S = (X, x_h), so that Ṡ = A_S S + B_S p(t) where p collects the piecewise-linear
inputs. On an interval free of breakpoints p(t) = p_k + m_k (t − t_k) exactly, and

    expm(h·[[A_S, B_S, 0], [0, 0, I], [0, 0, 0]]) = [[Φ, Γ1, Γ2], [0, I, hI], [0, 0, I]]

gives S(t_k + h) = Φ S_k + Γ1 p_k + Γ2 m_k with no step-size tolerance involved (the
first-order-hold form of the matrix-exponential method). One such matrix is computed per
distinct (interval length, adaptation mode) and reused; on a uniform grid whose
breakpoints fall on samples that is a single matrix per mode, plus one per quadrature
node fraction for the RMS quadrature.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from afcsynth.controllers.base import LTIController
from afcsynth.errors import SimulationError
from afcsynth.simulate.loop import Loop
from afcsynth.simulate.timeline import Timeline
from afcsynth.simulate.trajectory import Trajectory

__all__ = ["closed_loop_matrices", "propagate_exact"]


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


def propagate_exact(loop: Loop, controller: LTIController, tl: Timeline) -> Trajectory:
    """Propagate the loop over ``tl`` exactly (see the module docstring).

    Raises
    ------
    SimulationError
        If the loop is unstable enough for the state to overflow.
    """
    start = time.perf_counter()
    exo = loop.exo
    gens = {mode: _augmented(loop, controller, mode) for mode in set(tl.adapting.tolist())}
    _, ns, npw = next(iter(gens.values()))
    nx = loop.side.order + controller.n_states
    n_int = tl.h.size
    p0, slope = exo.pwl_lines(tl.events[:-1], tl.h)

    keys: dict[tuple[bool, float], int] = {}
    kid = np.empty(n_int, dtype=np.intp)
    for i, (mode, h) in enumerate(zip(tl.adapting.tolist(), tl.h.tolist(), strict=True)):
        kid[i] = keys.setdefault((mode, h), len(keys))

    q = tl.unit_nodes.size
    fractions = np.concatenate(([1.0], tl.unit_nodes))
    # steps[j, u] = expm(M_u · fractions[j] · h_u), row 0 the full step
    steps = np.empty((q + 1, len(keys), ns, ns + 2 * npw))
    for (mode, h), u in keys.items():
        gen = gens[mode][0]
        for j, frac in enumerate(fractions):
            steps[j, u] = expm(gen * (frac * h))[:ns]

    forcing = np.zeros((n_int, ns))
    if npw:
        drive = np.concatenate((p0, slope), axis=1)
        for u in range(len(keys)):
            sel = kid == u
            forcing[sel] = drive[sel] @ steps[0, u][:, ns:].T
    phis = np.ascontiguousarray(steps[0, :, :, :ns])

    s = np.empty((n_int + 1, ns))
    hx = exo.harmonic
    s[0] = np.concatenate((loop.side.z0, controller.initial_state(), hx.x0))
    with np.errstate(over="ignore", invalid="ignore"):
        if len(keys) == 1:
            phi = phis[0]
            for i in range(n_int):
                s[i + 1] = phi @ s[i] + forcing[i]
        else:
            for i in range(n_int):
                s[i + 1] = phis[kid[i]] @ s[i] + forcing[i]
    if not np.all(np.isfinite(s)):
        bad = float(tl.events[int(np.argmin(np.all(np.isfinite(s), axis=1)))])
        raise SimulationError(
            f"the closed loop diverged (non-finite state by t = {bad:g} s): it is unstable. "
            "Check λ(A_d − L_d C_d), the plant and Δ (Corollary 4.1: ‖K_L Δ‖∞ < 1)."
        )

    nodes = np.empty((n_int, q, nx))
    for u in range(len(keys)):
        sel = kid == u
        base = s[:-1][sel]
        for j in range(q):
            blk = steps[j + 1, u]
            val = base @ blk[:nx, :ns].T
            if npw:
                val += np.concatenate((p0[sel], slope[sel]), axis=1) @ blk[:nx, ns:].T
            nodes[sel, j] = val
    stats = {
        "engine": "exact",
        "wall_time": time.perf_counter() - start,
        "intervals": n_int,
        "step_matrices": len(keys),
        "augmented_order": ns + 2 * npw,
        "pwl_inputs": npw,
        "exosystem_order": hx.size,
    }
    return Trajectory(s[:, :nx], nodes, stats)

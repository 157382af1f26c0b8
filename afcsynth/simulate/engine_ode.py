"""ODE engine for time-varying and nonlinear blocks: scipy ``solve_ivp`` (DOP853).

The loop is integrated segment by segment between the timeline's cuts (breakpoints of
piecewise-linear inputs and freeze-window edges), so the right-hand side is smooth on
every call and a piecewise-linear input is exactly its segment's line. The solution is
read at the output samples and at the quadrature nodes through the solver's dense
output (its 7th-order interpolant, within the tolerance).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from afcsynth.controllers.base import Controller
from afcsynth.errors import SimulationError
from afcsynth.simulate.loop import Loop
from afcsynth.simulate.timeline import Timeline
from afcsynth.simulate.trajectory import Trajectory

__all__ = ["DEFAULT_ATOL", "DEFAULT_RTOL", "propagate_ode"]

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12


def _rhs(
    loop: Loop,
    controller: Controller,
    adapting: bool,
    pwl_start: float,
    pwl_v0: NDArray[np.float64],
    pwl_slope: NDArray[np.float64],
) -> Callable[[float, NDArray[np.float64]], NDArray[np.float64]]:
    side, exo = loop.side, loop.exo
    hx = exo.harmonic
    nz = side.order
    pw = list(exo.pwl_channels)
    general = [(i, exo.signals[i]) for i in exo.general_channels]
    dc = controller.feedthrough()
    kg = side.loop_gain(dc)
    a, bu, bw, ce = side.A, side.B_u, side.B_w, side.C_e
    deu, dmw = side.D_eu, side.D_mw

    def rhs(t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        z, xc = y[:nz], y[nz:]
        w = hx.W @ hx.state(t)
        if pw:
            w[pw] += pwl_v0 + pwl_slope * (t - pwl_start)
        for i, sig in general:
            w[i] += float(sig.value(t))
        e_open = float(ce @ z + dmw @ w)
        u = kg * (float(controller.control(t, xc)) + dc * e_open)
        e_m = e_open + deu * u
        out = np.empty_like(y)
        out[:nz] = a @ z + bu * u + bw @ w
        out[nz:] = controller.derivative(t, xc, e_m, adapting)
        return out

    return rhs


def propagate_ode(
    loop: Loop,
    controller: Controller,
    tl: Timeline,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "DOP853",
) -> Trajectory:
    """Integrate the loop over ``tl`` (see the module docstring).

    Raises
    ------
    SimulationError
        If the solver fails on a segment (the message names it and the solver's reason).
    """
    start = time.perf_counter()
    exo = loop.exo
    nz, nc = loop.side.order, controller.n_states
    n_int, q = tl.h.size, tl.unit_nodes.size
    at_events = np.empty((n_int + 1, nz + nc))
    at_nodes = np.empty((n_int, q, nz + nc))
    y = np.concatenate((loop.side.z0, controller.initial_state()))
    at_events[0] = y
    nfev = 0
    cuts = tl.cuts.tolist()
    for ca, cb in itertools.pairwise(cuts):
        t0, t1 = float(tl.events[ca]), float(tl.events[cb])
        v0, slope = exo.pwl_lines(np.array([t0]), np.array([t1 - t0]))
        fun = _rhs(loop, controller, bool(tl.adapting[ca]), t0, v0[0], slope[0])
        grid = np.concatenate((tl.events[ca:cb, None], tl.nodes[ca:cb]), axis=1).reshape(-1)
        t_eval = np.append(grid, t1)
        sol = solve_ivp(fun, (t0, t1), y, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
        if sol.status != 0 or sol.y.shape[1] != t_eval.size:
            raise SimulationError(
                f"the ODE solver failed on [{t0:g}, {t1:g}] s: {sol.message} Try a looser "
                "rtol/atol, a smaller adaptation gain, or check that the loop is stable.",
                str(sol.message),
            )
        ys = sol.y.T
        body = ys[:-1].reshape(cb - ca, q + 1, nz + nc)
        at_events[ca + 1 : cb + 1] = np.concatenate((body[1:, 0], ys[-1:]), axis=0)
        at_nodes[ca:cb] = body[:, 1:]
        y = ys[-1]
        if not np.all(np.isfinite(y)):
            raise SimulationError(f"the loop state became non-finite by t = {t1:g} s.")
        nfev += int(sol.nfev)
    stats = {
        "engine": "ode",
        "method": method,
        "rtol": rtol,
        "atol": atol,
        "wall_time": time.perf_counter() - start,
        "intervals": n_int,
        "segments": len(cuts) - 1,
        "nfev": nfev,
    }
    return Trajectory(at_events, at_nodes, stats)

"""Every signal of a closed loop from its states: e, u, y, the inputs, the estimates.

The loop's outputs are fixed linear maps of the state (z, x_c) and the inputs w = (d, r, ξ)
(u closed algebraically, e = C_e z + D_eu u + D_ew w), evaluated for all times at once
as a few mat-vec products. The exact engine propagates the harmonic exosystem with the
loop, so its Fourier inputs at the samples are W x_h, one product and no trigonometric
function (:func:`inputs_from_exosystem`). The estimates (d̂1, θ̂ of eq. 4.26) and d1 need
the regressor Φ(t) at every time — most of the cost of evaluating every signal — and are
handed to :class:`~afcsynth.simulate.SimResult` deferred (computed when first read).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import readonly
from afcsynth.controllers.base import Controller
from afcsynth.simulate.loop import EquivalentDisturbance, Loop
from afcsynth.simulate.result import SCALAR_SIGNALS, Deferred

__all__ = ["NodeSignals", "Signals", "estimates", "evaluate", "inputs_from_exosystem", "outputs"]


@dataclass(frozen=True)
class Signals:
    """Every signal of the loop at some times (any shape)."""

    e: NDArray[np.float64]
    e_m: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    r: NDArray[np.float64]
    d: NDArray[np.float64]
    noise: NDArray[np.float64]
    d1: Any
    d_hat: Any
    d_error: Any
    theta_hat: Any
    v: NDArray[np.float64]

    def scalars(self) -> dict[str, NDArray[np.float64]]:
        """The scalar signals that exist, by name (for the RMS quadrature)."""
        out = {k: getattr(self, k) for k in SCALAR_SIGNALS}
        return {k: readonly(v) for k, v in out.items() if v is not None}


def inputs_from_exosystem(
    loop: Loop, t: NDArray[np.float64], x_h: NDArray[np.float64]
) -> NDArray[np.float64]:
    """w = (d, r, ξ) at the times ``t`` from the propagated exosystem state ``x_h``.

    W x_h for the Fourier channels (equal to the signals' own values to the rounding of
    the propagation), the piecewise-linear channels from the signals themselves (exactly
    as the other engines see them).
    """
    exo = loop.exo
    w = x_h @ exo.harmonic.W.T
    for i in exo.pwl_channels:
        w[..., i] = exo.signals[i].value(t)
    return np.asarray(w)


def outputs(
    loop: Loop,
    controller: Controller,
    t: NDArray[np.float64],
    states: NDArray[np.float64],
    w: NDArray[np.float64] | None = None,
) -> dict[str, NDArray[np.float64]]:
    """e, e_m, y, u, r, d, noise, v at the times ``t`` (any shape) from the states
    (t.shape + (n,)) and the inputs there (evaluated from the signals if not given)."""
    side = loop.side
    nz = side.order
    z, xc = states[..., :nz], states[..., nz:]
    if w is None:
        w = loop.exo.value(t)
    dc = controller.feedthrough()
    ze = z @ side.C_e
    u = side.loop_gain(dc) * (controller.control(t, xc) + dc * (ze + w @ side.D_mw))
    e = ze + side.D_eu * u + w @ side.D_ew
    return {
        "e": e,
        "e_m": e - w[..., 2],
        "y": e + w[..., 1],
        "u": loop.plant_input(u, z),
        "r": w[..., 1],
        "d": w[..., 0],
        "noise": w[..., 2],
        "v": u,
    }


def estimates(
    loop: Loop,
    controller: Controller,
    eq: Callable[[], EquivalentDisturbance],
    t: NDArray[np.float64],
    states: NDArray[np.float64],
    e_m: NDArray[np.float64],
    w: NDArray[np.float64] | None = None,
) -> dict[str, Any]:
    """d1, d̂1, d1 − d̂1 and θ̂ at the times ``t`` (d1 and d1 − d̂1 None where undefined);
    ``eq`` returns the loop's :class:`EquivalentDisturbance`; ``w`` the inputs, if known
    (d1 = d when d enters at the plant input)."""
    est = controller.estimates(t, states[..., loop.side.order :], e_m)
    d1_of_loop = eq()
    d1: NDArray[np.float64] | None
    if w is not None and d1_of_loop.kind == "input" and d1_of_loop._signal is loop.disturbance:
        d1 = w[..., 0]  # d1 = d, as the loop's inputs already give it
    else:
        d1 = d1_of_loop.value(t)
    return {
        "d1": d1,
        "d_hat": est.d_hat,
        "d_error": None if d1 is None else d1 - est.d_hat,
        "theta_hat": est.theta_hat,
    }


def evaluate(
    loop: Loop,
    controller: Controller,
    eq: Callable[[], EquivalentDisturbance],
    t: NDArray[np.float64],
    states: NDArray[np.float64],
    w: NDArray[np.float64] | None = None,
    *,
    defer: bool = False,
) -> Signals:
    """Every signal at the times ``t`` from the states; with ``defer`` the estimates are
    :class:`Deferred` (one evaluation of the block's estimates when the first is read).
    ``eq`` returns the loop's d1 (called only when d1 is evaluated)."""
    if w is None:
        w = loop.exo.value(t)
    out = outputs(loop, controller, t, states, w)
    e_m = out["e_m"]
    if not defer:
        return Signals(**out, **estimates(loop, controller, eq, t, states, e_m, w))
    once = cache(lambda: estimates(loop, controller, eq, t, states, e_m, w))

    def read(name: str) -> Deferred:
        def get() -> Any:
            v = once()[name]
            return None if v is None else readonly(v)

        return Deferred(get)

    return Signals(
        **out,
        d1=read("d1"),
        d_hat=read("d_hat"),
        d_error=read("d_error"),
        theta_hat=read("theta_hat"),
    )


class NodeSignals(Mapping[str, NDArray[np.float64]]):
    """The scalar signals at the quadrature nodes, evaluated when first read (an RMS)."""

    def __init__(self, compute: Callable[[], Signals]) -> None:
        self._compute: Callable[[], Signals] | None = compute
        self._values: dict[str, NDArray[np.float64]] = {}

    def _load(self) -> dict[str, NDArray[np.float64]]:
        if self._compute is not None:
            self._values = self._compute().scalars()
            self._compute = None
        return self._values

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self._load()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._load())

    def __len__(self) -> int:
        return len(self._load())

"""SimResult: the frozen record of one closed-loop simulation.

Signals are sampled on the output grid. RMS values are not computed from those samples:
every interval of the timeline also carries the trajectory at 4 Gauss–Legendre nodes
(exact matrix exponentials in the exact engine, the solver's solution in the ODE engine),
and :meth:`SimResult.rms` integrates e² (or any scalar signal squared) by that
quadrature — degree-7 exact on each interval, and no interval straddles a breakpoint.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth.controllers.base import Controller
from afcsynth.errors import RangeError, UnsupportedSystemError
from afcsynth.simulate.loop import Loop

__all__ = ["LAZY_FIELDS", "SCALAR_SIGNALS", "Deferred", "Quadrature", "SimResult"]

SCALAR_SIGNALS = ("e", "e_m", "y", "u", "r", "d", "noise", "d1", "d_hat", "d_error", "v")
"""Names accepted by :meth:`SimResult.rms` and :meth:`SimResult.signal`."""


@dataclass(frozen=True, eq=False)
class Quadrature:
    """Gauss–Legendre data: interval starts and lengths, unit nodes/weights, node values."""

    starts: NDArray[np.float64]
    lengths: NDArray[np.float64]
    unit_nodes: NDArray[np.float64]
    unit_weights: NDArray[np.float64]
    values: Mapping[str, NDArray[np.float64]]

    def integral_of_square(self, name: str, t0: float, t1: float) -> float:
        """∫_{t0}^{t1} s(t)² dt for the signal ``name``.

        Intervals inside [t0, t1] use the Gauss rule; an interval cut by t0 or t1 uses the
        interpolating polynomial through its nodes, squared and integrated exactly.
        """
        f = self.values[name]
        a, h = self.starts, self.lengths
        b = a + h
        tol = 1e-9 * float(h.min())
        inside = (a >= t0 - tol) & (b <= t1 + tol)
        total = float(np.sum(h[inside] * ((f[inside] ** 2) @ self.unit_weights)))
        partial = np.flatnonzero(~inside & (b > t0) & (a < t1))
        poly = np.polynomial.polynomial
        for i in partial:
            c = poly.polyfit(self.unit_nodes, f[i], self.unit_nodes.size - 1)
            anti = poly.polyint(poly.polymul(c, c))
            lo = (max(a[i], t0) - a[i]) / h[i]
            hi = (min(b[i], t1) - a[i]) / h[i]
            total += float(h[i] * (poly.polyval(hi, anti) - poly.polyval(lo, anti)))
        return total


@dataclass(frozen=True, eq=False)
class SimResult:
    """One closed-loop simulation, eqs. (3.51)/(3.6) with a controller block.

    Attributes
    ----------
    t : ndarray (K,)
        Output grid (s).
    e, y, u : ndarray (K,)
        Error e = y − r, output y and the plant input u.
    v : ndarray (K,) or None
        The block's output. On a stabilised plant (eqs. 3.43–3.50) that is the
        feedforward v and u = v − K x̂ (eq. 3.43); otherwise v = u.
    r, d, noise : ndarray (K,)
        Reference, disturbance (as it enters the plant) and measurement noise ξ
        (zeros when absent).
    e_m : ndarray (K,)
        What the controller saw, e_m = e − ξ.
    d1 : ndarray (K,) or None
        The equivalent input disturbance (see :attr:`d1_kind`), None if unavailable.
    d_hat : ndarray (K,)
        The block's estimate d̂1.
    d_error : ndarray (K,) or None
        d1 − d̂1.
    theta_hat : ndarray (K, n) or None
        θ̂ (eq. 4.26 for DOB-AFC), None when the scheme has none.
    theta : ndarray (n,) or None
        The true θ of Lemma 3.2 / eq. (3.13) on the block's basis, where defined.
    plant_state, controller_state : ndarray
        z = (x, x_Δ) and the block's state on the grid.
    engine : str
        ``"exact"`` or ``"ode"``.
    d1_kind : str
        ``"input"``, ``"lemma_3_2"``, ``"none"`` or ``"unavailable"``.
    stats : mapping
        Engine diagnostics (wall time, intervals, step matrices or nfev, tolerances).
    loop, controller :
        The inputs that produced the result.
    quadrature : Quadrature
        Gauss–Legendre nodes and signal values on every interval, for :meth:`rms`.

    Notes
    -----
    The fields of :data:`LAZY_FIELDS` (d1, d̂1, d1 − d̂1, θ̂: the estimates, whose
    evaluation needs the regressor Φ(t) at every sample; θ and the kind of d1, which need
    the loop's harmonic matrices) may be handed to the constructor as :class:`Deferred`;
    they are then computed when first read, once.
    """

    t: NDArray[np.float64]
    e: NDArray[np.float64]
    e_m: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    r: NDArray[np.float64]
    d: NDArray[np.float64]
    noise: NDArray[np.float64]
    d1: NDArray[np.float64] | None
    d_hat: NDArray[np.float64]
    d_error: NDArray[np.float64] | None
    theta_hat: NDArray[np.float64] | None
    theta: NDArray[np.float64] | None
    plant_state: NDArray[np.float64]
    controller_state: NDArray[np.float64]
    engine: str
    d1_kind: str
    loop: Loop
    controller: Controller
    quadrature: Quadrature = field(repr=False)
    stats: Mapping[str, Any] = field(default_factory=dict)
    v: NDArray[np.float64] | None = None

    @property
    def t_final(self) -> float:
        """The last time of the grid."""
        return float(self.t[-1])

    @property
    def scheme(self) -> str:
        """The controller's scheme name."""
        return self.controller.scheme

    def signal(self, name: str) -> NDArray[np.float64]:
        """The sampled scalar signal ``name`` (one of :data:`SCALAR_SIGNALS`).

        Parameters
        ----------
        name : str
            The signal, e.g. ``"e"`` or ``"d_error"``.

        Raises
        ------
        RangeError
            For a name not in :data:`SCALAR_SIGNALS`.
        UnsupportedSystemError
            For d1 or d1 − d̂1 where the loop does not define d1.
        """
        if name not in SCALAR_SIGNALS:
            raise RangeError(f"unknown signal {name!r}; choose one of {', '.join(SCALAR_SIGNALS)}.")
        value = getattr(self, name)
        if value is None:
            raise UnsupportedSystemError(
                f"{name} is not available for this loop (d1_kind = {self.d1_kind!r}): d1 is "
                "defined when d enters at the input with r = 0, or d and r are periodic "
                "with the basis period (Lemma 3.2)."
            )
        return np.asarray(value)

    def _window(self, t0: float | None, t1: float | None) -> tuple[float, float]:
        lo = 0.0 if t0 is None else float(t0)
        hi = self.t_final if t1 is None else float(t1)
        if not (0.0 <= lo < hi <= self.t_final * (1 + 1e-12)):
            raise RangeError(
                f"the window [{lo:g}, {hi:g}] must satisfy 0 ≤ t0 < t1 ≤ t_final = "
                f"{self.t_final:g}."
            )
        return lo, min(hi, self.t_final)

    def rms(self, name: str = "e", t0: float | None = None, t1: float | None = None) -> float:
        """Root mean square sqrt((1/(t1−t0)) ∫ s² dt) of a scalar signal over [t0, t1].

        Computed by Gauss–Legendre quadrature on the exact trajectory (module docstring),
        not from the grid samples. The thesis's windows are [70, 100] s.

        Parameters
        ----------
        name : str
            One of :data:`SCALAR_SIGNALS` (``"e"``, ``"u"``, ``"d_error"``, …).
        t0, t1 : float, optional
            The window; the whole run by default.
        """
        self.signal(name)
        lo, hi = self._window(t0, t1)
        return math.sqrt(max(self.quadrature.integral_of_square(name, lo, hi), 0.0) / (hi - lo))

    def max_abs(self, name: str = "e", t0: float | None = None, t1: float | None = None) -> float:
        """max |s(t)| over the grid samples in [t0, t1].

        Parameters
        ----------
        name : str
            One of :data:`SCALAR_SIGNALS` (``"e"``, ``"u"``, ``"d_error"``, …).
        t0, t1 : float, optional
            The window; the whole run by default.
        """
        s = self.signal(name)
        lo, hi = self._window(t0, t1)
        sel = (self.t >= lo) & (self.t <= hi)
        return float(np.max(np.abs(s[sel])))

    def _repr_html_(self) -> str:
        """The Jupyter view: a table of the key numbers and a small embedded figure
        (:func:`afcsynth.report.notebook.simulation_view`)."""
        from afcsynth.report.notebook import simulation_view

        return simulation_view(self)

    def to_dict(self, window: tuple[float, float] = (70.0, 100.0)) -> dict[str, Any]:
        """JSON-ready numbers: scheme, engine, RMS of e and d1 − d̂1 over ``window``.

        Parameters
        ----------
        window : (float, float)
            [t0, t1] of the RMS values, in seconds.
        """
        lo, hi = window
        out: dict[str, Any] = {
            "scheme": self.scheme,
            "engine": self.engine,
            "t_final": self.t_final,
            "rms_window": [lo, hi],
            "rms_e": self.rms("e", lo, hi),
            "wall_time": float(self.stats.get("wall_time", float("nan"))),
        }
        if self.d_error is not None:
            out["rms_d_error"] = self.rms("d_error", lo, hi)
        return out

    def summary(self, window: tuple[float, float] = (70.0, 100.0)) -> str:
        """A few human lines: scheme, engine, RMS of e (and of d1 − d̂1) over ``window``.

        The same numbers as :meth:`to_dict`.

        Parameters
        ----------
        window : (float, float)
            [t0, t1] of the RMS values, in seconds.
        """
        doc = self.to_dict(window)
        lo, hi = window
        lines = [
            f"{doc['scheme']} ({doc['engine']} engine), {doc['t_final']:g} s simulated in "
            f"{doc['wall_time']:.3g} s",
            f"RMS e over [{lo:g}, {hi:g}] s = {doc['rms_e']:.6g}",
        ]
        if "rms_d_error" in doc:
            lines.append(f"RMS d1 - d1hat over [{lo:g}, {hi:g}] s = {doc['rms_d_error']:.6g}")
        return "\n".join(lines)


LAZY_FIELDS = ("d1", "d_hat", "d_error", "theta_hat", "theta", "d1_kind")
"""The :class:`SimResult` fields that may be :class:`Deferred`."""


class Deferred:
    """A :class:`SimResult` field computed when first read.

    Parameters
    ----------
    compute : callable
        Returns the value (called at most once).
    """

    __slots__ = ("compute",)

    def __init__(self, compute: Callable[[], Any]) -> None:
        self.compute = compute


def _lazy_field(name: str) -> property:
    key = "_value_" + name

    def get(self: SimResult) -> Any:
        value = self.__dict__[key]
        if isinstance(value, Deferred):
            value = value.compute()
            self.__dict__[key] = value
        return value

    def put(self: SimResult, value: Any) -> None:  # the dataclass __init__ only (frozen)
        self.__dict__[key] = value

    return property(get, put, doc=f"The field {name!r} (computed on first read if deferred).")


for _name in LAZY_FIELDS:
    setattr(SimResult, _name, _lazy_field(_name))

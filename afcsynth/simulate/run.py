"""simulate(): assemble the loop, pick an engine, evaluate every signal, return SimResult."""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import finite_scalar
from afcsynth.codegen.controller import DiscreteController
from afcsynth.controllers.base import Controller, LTIController
from afcsynth.controllers.from_spec import controller_from_spec, dob_afc_from_gain
from afcsynth.controllers.repetitive import DelayController
from afcsynth.errors import RangeError, UnsupportedSystemError
from afcsynth.harmonics import HarmonicBasis
from afcsynth.plant import Plant, StabilizedPlant
from afcsynth.reparam import DisturbanceModel, reparameterize
from afcsynth.simulate.engine_delay import propagate_delay
from afcsynth.simulate.engine_exact import propagate_exact
from afcsynth.simulate.engine_ode import DEFAULT_ATOL, DEFAULT_RTOL, propagate_ode
from afcsynth.simulate.evaluate import NodeSignals, Signals, evaluate, inputs_from_exosystem
from afcsynth.simulate.loop import EquivalentDisturbance, Loop, as_loop
from afcsynth.simulate.result import Deferred, Quadrature, SimResult
from afcsynth.simulate.timeline import Timeline, build_timeline
from afcsynth.simulate.trajectory import Trajectory
from afcsynth.spec import Problem
from afcsynth.synthesis.result import GainDesign

__all__ = ["Engine", "choose_engine", "simulate"]

Engine = Literal["auto", "exact", "ode", "delay"]

CHUNK = 1 << 13
"""Intervals per chunk of a decimated exact run (its memory is a few MB per chunk)."""


def _nominal_model(system: Any, loop: Loop, basis: HarmonicBasis | None) -> DisturbanceModel:
    if basis is None and isinstance(system, Problem):
        return system.model()
    if basis is None:
        raise RangeError(
            "a bare gain L_d needs the harmonic basis: pass basis=HarmonicBasis(...), or a "
            "GainDesign (which carries its model), or a controller block."
        )
    return reparameterize(loop.plant, basis)


def _as_controller(
    system: Any, loop: Loop, controller: Any, basis: HarmonicBasis | None
) -> Controller:
    if isinstance(controller, Controller):
        return controller
    if controller is None:
        if isinstance(system, Problem):
            return controller_from_spec(system)
        raise RangeError(
            "no controller: pass a block from afcsynth.controllers, a GainDesign or an L_d array."
        )
    if isinstance(controller, GainDesign):
        return dob_afc_from_gain(controller.model, controller)
    return dob_afc_from_gain(_nominal_model(system, loop, basis), controller)


def _is_discrete(controller: Any) -> bool:
    """A discrete controller: the codegen contract's object, its dict, or a design dict."""
    if isinstance(controller, DiscreteController):
        return True
    return isinstance(controller, dict) and (
        controller.get("form") == "discrete_ss" or "controller" in controller
    )


def choose_engine(loop: Loop, controller: Controller, engine: Engine = "auto") -> str:
    """``"exact"`` when the block is LTI and every input is Fourier or piecewise-linear;
    ``"delay"`` for a block with a delay line (repetitive control, Chapter 2).

    Parameters
    ----------
    loop : Loop
        The plant and its signals.
    controller : Controller
        The block.
    engine : {"auto", "exact", "ode", "delay"}
        The engine asked for; ``"auto"`` picks the exact one whenever it applies.

    Returns
    -------
    str
        The engine that will run.

    Raises
    ------
    UnsupportedSystemError
        If ``engine="exact"`` (or another engine than the delay engine for a delay block)
        is asked for a loop it cannot propagate.
    RangeError
        If the engine name is unknown.
    """
    if isinstance(controller, DelayController):
        if engine not in ("auto", "delay"):
            raise UnsupportedSystemError(
                f"the {controller.scheme} block has a delay line e^(-sT); only the delay "
                "engine runs it: use engine='auto'."
            )
        if not loop.exo.exact_capable:
            raise UnsupportedSystemError(
                "the delay engine needs Fourier or piecewise-linear inputs (d, r, xi)."
            )
        return "delay"
    exact_ok = controller.is_lti and loop.exo.exact_capable
    if engine == "auto":
        return "exact" if exact_ok else "ode"
    if engine == "exact" and not exact_ok:
        why = (
            f"the {controller.scheme} block is time-varying"
            if not controller.is_lti
            else "an input is neither a Fourier nor a piecewise-linear signal"
        )
        raise UnsupportedSystemError(
            f"the exact engine cannot run this loop: {why}. Use engine='ode'."
        )
    if engine not in ("exact", "ode"):
        raise RangeError(f"engine = {engine!r}; choose 'auto', 'exact' or 'ode'.")
    return engine


def _frozen(v: Any) -> NDArray[np.float64]:
    """A read-only view of ``v`` (made by this run and referenced nowhere else)."""
    out = np.asarray(v, dtype=float).view()
    out.setflags(write=False)
    return out


def _at_nodes(
    loop: Loop,
    block: Controller,
    eq: Callable[[], EquivalentDisturbance],
    tl: Timeline,
    traj: Trajectory,
) -> Signals:
    """Every signal at the quadrature nodes (the inputs from the exosystem if propagated)."""
    t = np.asarray(tl.nodes)
    w = None if traj.exo_at_nodes is None else inputs_from_exosystem(loop, t, traj.exo_at_nodes())
    return evaluate(loop, block, eq, t, traj.nodes(), w)


def _later(compute: Callable[[], Any]) -> Any:
    """A :class:`Deferred` field value (typed Any: the field reads as its computed value)."""
    return Deferred(compute)


def _ro(v: Any) -> Any:
    if v is None or isinstance(v, Deferred):
        return v
    return _frozen(v)


def simulate(
    system: Problem | Loop | Plant | StabilizedPlant,
    controller: Any = None,
    *,
    disturbance: Any = None,
    reference: Any = None,
    noise: Any = None,
    delta: Any = None,
    delta_on_disturbance: bool | None = None,
    x0: Any = None,
    basis: HarmonicBasis | None = None,
    t_final: float | None = None,
    dt: float | None = None,
    engine: Engine = "auto",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    decimate: int = 1,
) -> SimResult:
    """Simulate a periodic-disturbance loop closed by one controller block.

    Parameters
    ----------
    system : Problem, Loop, Plant or StabilizedPlant
        A spec (``load_spec("4.3")``: plant, d, r, angle, Δ, x0, horizon), a prepared
        :class:`Loop`, or a nominal plant (with the signals given as keywords).
    controller : Controller, GainDesign, array_like, DiscreteController, mapping or None
        A block from :mod:`afcsynth.controllers`; a ``GainDesign`` or an n×1 L_d, both
        meaning the DOB-AFC (4.28); ``None`` builds the spec's ``[controller]`` scheme. A
        discrete controller (:class:`afcsynth.codegen.DiscreteController`, its
        ``"controller"`` object or a discrete design dict) runs in
        :func:`~afcsynth.simulate.simulate_sampled` (sample-instant output; ``dt``,
        ``engine``, ``basis``, ``rtol`` and ``atol`` do not apply).
    disturbance, reference, noise : signal, optional
        d, r, ξ; with a Problem they replace the spec's. ξ enters as e_m = e − ξ (3.57).
    delta, delta_on_disturbance, x0 :
        The additive plant error Δ(s) (3.52) and its input, the plant's initial state
        (see :class:`Loop`).
    basis : HarmonicBasis, optional
        Needed only for a bare L_d without a Problem.
    t_final, dt : float, optional
        Horizon and output step (default: the spec's, else 100 s and 0.01 s).
    engine : {"auto", "exact", "ode", "delay"}
        ``auto`` takes the exact engine for an LTI block with Fourier/piecewise-linear
        inputs, the delay engine for a block with a delay line (repetitive control,
        :mod:`afcsynth.simulate.engine_delay`), otherwise the ODE engine (DOP853).
    rtol, atol : float
        Tolerances of the ODE engine (the exact engine has none).
    decimate : int
        Keep every ``decimate``-th output sample (and the last). With the exact engine
        the run is then propagated in chunks and keeps nothing else: memory is
        proportional to the samples kept whatever the horizon (10⁶ steps and more), and
        :meth:`SimResult.rms` takes windows whose edges are kept samples
        (:mod:`afcsynth.simulate.kept`). Other engines compute every sample and drop the
        rest.

    Returns
    -------
    SimResult

    Raises
    ------
    UnsupportedSystemError
        For a loop the chosen engine cannot run (e.g. ``engine="exact"`` with a
        time-varying block).
    RangeError
        For an unknown engine name, tolerances outside (0, 1), a bare gain without its
        basis, or no controller at all.
    SimulationError
        If the ODE solver fails.

    Examples
    --------
    >>> import afcsynth as afc
    >>> from afcsynth.simulate import simulate
    >>> L = [-1.7453, -3.5941, 0.5483, -3.8680, 0.5144, -3.3161, -0.9722]
    >>> res = simulate(afc.load_spec("4.3"), L)
    >>> res.engine, res.rms("e", 70, 100) < 1e-9
    ('exact', True)
    """
    if _is_discrete(controller):
        from afcsynth.simulate.engine_sampled import simulate_sampled

        return simulate_sampled(
            system,
            controller,
            t_final=t_final,
            disturbance=disturbance,
            reference=reference,
            noise=noise,
            delta=delta,
            delta_on_disturbance=delta_on_disturbance,
            x0=x0,
        )
    loop = as_loop(
        system,
        {
            "disturbance": disturbance,
            "reference": reference,
            "noise": noise,
            "delta": delta,
            "delta_on_disturbance": delta_on_disturbance,
            "x0": x0,
        },
    )
    block = _as_controller(system, loop, controller, basis)
    sim = system.simulation if isinstance(system, Problem) else None
    tf = finite_scalar(
        "t_final", t_final if t_final is not None else (sim.t_final if sim else 100.0)
    )
    step = finite_scalar("dt", dt if dt is not None else (sim.dt if sim else 0.01))
    if not (0.0 < rtol < 1.0 and atol > 0.0):
        raise RangeError(f"rtol = {rtol!r} must be in (0, 1) and atol = {atol!r} > 0.")
    if isinstance(decimate, bool) or not isinstance(decimate, int | np.integer) or decimate < 1:
        raise RangeError(f"decimate = {decimate!r} must be an integer ≥ 1 (1 keeps every sample).")
    decimate = int(decimate)
    chosen = choose_engine(loop, block, engine)
    tl: Timeline = build_timeline(tf, step, loop.exo.breakpoints(tf), block.freeze)
    traj: Trajectory
    if chosen == "exact" and decimate > 1:
        assert isinstance(block, LTIController)
        from afcsynth.simulate.kept import simulate_kept

        return simulate_kept(loop, block, tl, decimate, result=_result, chunk=CHUNK)
    if chosen == "exact":
        assert isinstance(block, LTIController)
        traj = propagate_exact(loop, block, tl)
    elif chosen == "delay":
        assert isinstance(block, DelayController)
        traj = propagate_delay(loop, block, tl)
    else:
        traj = propagate_ode(loop, block, tl, rtol=rtol, atol=atol)
    eq = functools.cache(lambda: loop.equivalent_disturbance(block.basis))  # for d1, θ only
    samples = np.asarray(tl.is_sample).copy()
    if decimate > 1:  # the engines without chunks: every sample computed, most dropped
        idx = np.flatnonzero(samples)
        samples[idx] = False
        samples[idx[::decimate]] = True
        samples[idx[-1]] = True
    every = bool(np.all(samples))  # no extra events: the samples are the events (no copy)
    t = tl.events if every else tl.events[samples]
    states = traj.at_events if every else traj.at_events[samples]
    x_h = traj.exo_at_events
    w = None
    if x_h is not None:
        w = inputs_from_exosystem(loop, t, x_h if every else x_h[samples])
    at_t = evaluate(loop, block, eq, t, states, w, defer=True)
    nodes = NodeSignals(lambda: _at_nodes(loop, block, eq, tl, traj))
    quad = Quadrature(tl.events[:-1], tl.h, tl.unit_nodes, tl.unit_weights, nodes)
    return _result(loop, block, chosen, eq, t, at_t, states, quad, traj.stats)


def _result(
    loop: Loop,
    block: Controller,
    engine: str,
    eq: Callable[[], EquivalentDisturbance],
    t: NDArray[np.float64],
    at_t: Signals,
    states: NDArray[np.float64],
    quad: Quadrature,
    stats: Mapping[str, Any],
) -> SimResult:
    """The record; every array a read-only view of what the engines and :mod:`evaluate` made
    for this run (no copies: at 10⁴ samples of a 49-state loop the copies cost more than the
    propagation)."""
    nz = loop.side.order
    return SimResult(
        t=_frozen(t),
        e=_frozen(at_t.e),
        e_m=_frozen(at_t.e_m),
        y=_frozen(at_t.y),
        u=_frozen(at_t.u),
        r=_frozen(at_t.r),
        d=_frozen(at_t.d),
        noise=_frozen(at_t.noise),
        d1=_ro(at_t.d1),
        d_hat=_ro(at_t.d_hat),
        d_error=_ro(at_t.d_error),
        theta_hat=_ro(at_t.theta_hat),
        theta=_later(lambda: _ro(eq().theta)),
        plant_state=_frozen(states[:, :nz]),
        controller_state=_frozen(states[:, nz:]),
        engine=engine,
        d1_kind=_later(lambda: eq().kind),
        loop=loop,
        controller=block,
        quadrature=quad,
        stats=dict(stats),
        v=_frozen(at_t.v),
    )

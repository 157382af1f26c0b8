"""Studies for any spec file: decay rate against the certified bound, per synthesis family.

:func:`tradeoff` sweeps the decay rate σ of each method (``hinf_fast``, ``hinf`` with
``decay = σ``, ``place`` with ``sigma = σ``) on the problem's model and records, per
design, the observer's decay −max Re λ(A_L), ‖K_L‖∞ (eq. 4.33, by
:func:`afcsynth.hinf_norm`), and whether the design's certificate passed the
independent check (the bound it certifies is then γ ≥ ‖K_L‖∞; ``place`` has none).
Corollary 4.1 needs ‖K_L‖∞ < 1/β.

Constraints (issue 15 item 3, :mod:`afcsynth.synthesis.regions`): each
``(name, value)`` of ``constraints`` adds one curve, ``hinf`` with that constraint at
every σ, and one ``refine`` point with it (the largest decay under ‖K_L‖∞ < 1/β, when β
is known). A constraint is an LMI on the same P as the bounded real lemma, so the
lowest provable bound at a decay, ``gamma_inf``, can only rise against the
unconstrained curve. A weight (``weighted``, e.g. fitted to the spec's family by
:func:`afcsynth.robust.spec_weight.family_uncertainty`) adds the curve of
``hinf(weight=W, decay=σ)``, whose points bound ‖W K_L‖∞ instead: every point names
its ``quantity``. A design that fails is kept as an ``infeasible`` point with the reason.
:func:`afcsynth.robust.tradeoff_plot.plot_tradeoff` draws the points.
``afcsynth study tradeoff SPEC`` and ``afcsynth study montecarlo SPEC --design D`` are
the command-line front ends (:mod:`afcsynth.cli.study`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from afcsynth.errors import AfcsynthError, RangeError
from afcsynth.norms import hinf_norm

__all__ = [
    "CONSTRAINTS",
    "FLAT",
    "TRADEOFF_METHODS",
    "WEIGHTED",
    "TradeoffPoint",
    "plot_tradeoff",
    "tradeoff",
]

TRADEOFF_METHODS = ("hinf_fast", "hinf", "place")
"""The families swept by :func:`tradeoff`."""

CONSTRAINTS = ("pole_radius", "damping", "noise_gain", "gain_bound")
"""The constraints a curve can add (the options of ``hinf`` and ``refine``)."""

FLAT = "||K_L||inf"
"""The quantity a flat-β design bounds (Corollary 4.1: robust when below 1/β)."""
WEIGHTED = "||W K_L||inf"
"""The quantity a weighted design bounds (robust to |Δ| ≤ |W| when below 1)."""


@dataclass(frozen=True)
class TradeoffPoint:
    """One design of the sweep.

    Attributes
    ----------
    method : str
    sigma : float
        The requested decay rate (rad/s); NaN for ``refine``, which maximises it.
    decay : float
        −max Re λ(A_L) of the design (NaN if the design failed).
    hinf_KL : float
        ‖K_L‖∞ (NaN if the design failed).
    certified : bool
        Whether the design's certificate passed the independent check.
    gamma : float
        The certified bound γ on :attr:`quantity` (NaN without a certificate).
    message : str
        Why a design failed ("" otherwise).
    constraint : str
        ``"pole_radius=3"`` and the like, "" for none.
    quantity : str
        What :attr:`gamma` and :attr:`norm` bound: :data:`FLAT` or :data:`WEIGHTED`.
    norm : float
        The value of :attr:`quantity` for the design (by :func:`afcsynth.hinf_norm`).
    gamma_inf : float
        The LMI infimum of the bound at this decay (``hinf``; NaN otherwise).
    max_pole : float
        max |λ(A_L)| (rad/s).
    constraint_values : dict
        The constraint re-checked on the gain
        (:func:`afcsynth.synthesis.regions.check_constraints`).
    status : str
        ``certified``, ``not certified``, ``no claim`` (``place``), ``constraint violated``
        or ``infeasible``.
    robust : bool or None
        Certified and implying robustness: γβ ≤ 1 (flat; None without β) or γ < 1
        (weighted).
    """

    method: str
    sigma: float
    decay: float
    hinf_KL: float
    certified: bool
    gamma: float
    message: str = ""
    constraint: str = ""
    quantity: str = FLAT
    norm: float = math.nan
    gamma_inf: float = math.nan
    max_pole: float = math.nan
    constraint_values: dict[str, float] = field(default_factory=dict)
    status: str = ""
    robust: bool | None = None

    @property
    def curve(self) -> str:
        """The curve's label: method, constraint, and the weight's quantity."""
        parts = [self.method]
        if self.constraint:
            parts.append(self.constraint)
        if self.quantity == WEIGHTED:
            parts.append("weighted")
        return " ".join(parts)


@dataclass(frozen=True)
class _Curve:
    method: str
    constraint: tuple[str, float] | None = None
    weight: Any = None  # an UncertaintySet


def _options(curve: _Curve, sigma: float, beta: float | None) -> dict[str, Any]:
    if curve.method == "place":
        return {"sigma": sigma}
    opts: dict[str, Any] = {}
    if curve.method == "refine":
        opts["beta"] = beta
    elif curve.weight is not None:
        opts.update(weight=curve.weight.weight.to_tf(), decay=sigma)
    else:
        opts["decay"] = sigma
        if beta is not None:
            opts["beta"] = beta
    if curve.constraint is not None:
        opts[curve.constraint[0]] = curve.constraint[1]
    return opts


def _label(constraint: tuple[str, float] | None) -> str:
    return "" if constraint is None else f"{constraint[0]}={constraint[1]:g}"


def _point(model: Any, curve: _Curve, sigma: float, beta: float | None) -> TradeoffPoint:
    from afcsynth.synthesis import design
    from afcsynth.synthesis.regions import DesignConstraints, check_constraints

    quantity = FLAT if curve.weight is None else WEIGHTED
    label = _label(curve.constraint)
    try:
        d = design(model, curve.method, **_options(curve, sigma, beta))
    except AfcsynthError as exc:
        msg = str(exc).splitlines()[0][:300]
        slow = float(np.min(model.basis.omega))
        if curve.constraint is not None and curve.constraint[0] == "pole_radius":
            if curve.constraint[1] < slow:
                msg = (f"pole_radius {curve.constraint[1]:g} rad/s is below the slowest "
                       f"harmonic w_1 = {slow:.6g} rad/s; {msg}")  # fmt: skip
        return TradeoffPoint(curve.method, sigma, math.nan, math.nan, False, math.nan, msg,
                             label, quantity, status="infeasible")  # fmt: skip
    kl = float(hinf_norm(d.K_L)[0])
    norm = kl if curve.weight is None else float(curve.weight.small_gain_index(d.K_L)[0])
    cert = d.certificate
    gamma = float(cert.gamma) if cert is not None else math.nan
    values: dict[str, float] = {}
    bad: list[str] = []
    if curve.constraint is not None:
        cons = DesignConstraints(**{curve.constraint[0]: curve.constraint[1]})
        values, bad = check_constraints(model, np.asarray(d.L, dtype=float), cons)
    certified = bool(d.certified)
    if bad:
        status = "constraint violated"
    elif cert is None:
        status = "no claim"
    else:
        status = "certified" if certified else "not certified"
    robust: bool | None = None
    if certified and curve.weight is not None:
        robust = gamma < 1.0
    elif certified and beta is not None:
        robust = gamma * beta <= 1.0
    elif beta is not None or curve.weight is not None:
        robust = False
    extra = getattr(d.diagnostics, "extra", None) or {}
    return TradeoffPoint(
        curve.method, sigma, -float(d.spectral_abscissa), kl, certified, gamma,
        "; ".join(bad), label, quantity, norm, float(extra.get("gamma_inf", math.nan)),
        float(np.max(np.abs(d.poles))), values, status, robust,
    )  # fmt: skip


def _curves(
    methods: Sequence[str],
    constraints: Sequence[tuple[str, float]],
    weighted: Any,
) -> list[_Curve]:
    out = [_Curve(m) for m in methods]
    out += [_Curve("hinf", c) for c in constraints]
    if weighted is not None:
        out.append(_Curve("hinf", None, weighted))
    return out


def _checked(constraints: Sequence[tuple[str, float]]) -> list[tuple[str, float]]:
    out = []
    for item in constraints:
        name, value = item
        if name not in CONSTRAINTS:
            raise RangeError(f"unknown constraint {name!r}; choose from {', '.join(CONSTRAINTS)}.")
        v = float(value)
        if not (math.isfinite(v) and v > 0):
            raise RangeError(f"{name} = {value!r} must be a finite number > 0.")
        out.append((str(name), v))
    return out


def tradeoff(
    model: Any,
    *,
    sigmas: Sequence[float] | None = None,
    methods: Sequence[str] = TRADEOFF_METHODS,
    beta: float | None = None,
    constraints: Sequence[tuple[str, float]] = (),
    weighted: Any = None,
    refine: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> list[TradeoffPoint]:
    """Decay rate against the certified bound for each method, constraint and weight.

    Parameters
    ----------
    model : DisturbanceModel
        The problem's model.
    sigmas : sequence of float, optional
        Decay rates (rad/s); default 12 log-spaced values from 0.01 to 1 times the
        fundamental ω_1.
    methods : sequence of str
        Among :data:`TRADEOFF_METHODS` (the unconstrained flat-β curves).
    beta : float, optional
        The bound asked of ``hinf`` / ``hinf_fast`` / ``refine`` (‖K_L‖∞ < 1/β); default
        none (``hinf`` then minimises the bound at each σ, and ``refine`` is skipped).
    constraints : sequence of (str, float)
        One ``hinf`` curve per entry, e.g. ``[("pole_radius", 3.0), ("damping", 0.2)]``
        (names in :data:`CONSTRAINTS`).
    weighted : UncertaintySet, optional
        A weight set {|Δ| ≤ |W|}: adds the curve of ``hinf(weight=W, decay=σ)`` over
        σ = 0 and ``sigmas``, whose points bound ‖W K_L‖∞.
    refine : bool
        With β and constraints, add one ``refine`` point per constraint and one without.
    progress : callable, optional
        ``progress(done, total)`` after each design.

    Returns
    -------
    list of TradeoffPoint

    Raises
    ------
    RangeError
        For an unknown method or constraint, or a non-positive σ or constraint value.
    """
    for m in methods:
        if m not in TRADEOFF_METHODS:
            raise RangeError(f"unknown method {m!r}; choose from {', '.join(TRADEOFF_METHODS)}.")
    cons = _checked(constraints)
    w1 = float(model.basis.fundamental)
    grid = list(np.geomspace(0.01, 1.0, 12) * w1) if sigmas is None else list(sigmas)
    if any(not (s > 0) for s in grid):
        raise RangeError("every decay rate sigma must be > 0 rad/s.")
    curves = _curves(methods, cons, weighted)
    singles = [_Curve("refine", c) for c in [None, *cons]] if refine and beta and cons else []
    # the weighted curve starts at σ = 0: the descent's own decay (it is not monotone in σ)
    total = len(grid) * len(curves) + len(singles) + (weighted is not None)
    out: list[TradeoffPoint] = []
    for curve in curves:
        for sigma in [0.0, *grid] if curve.weight is not None else grid:
            out.append(_point(model, curve, float(sigma), beta))
            if progress is not None:
                progress(len(out), total)
    for curve in singles:
        out.append(_point(model, curve, math.nan, beta))
        if progress is not None:
            progress(len(out), total)
    return out


def rows(points: Sequence[TradeoffPoint]) -> list[dict[str, Any]]:
    """The points as JSON-ready dictionaries (with their ``curve`` label)."""
    return [{**asdict(p), "curve": p.curve} for p in points]


def plot_tradeoff(points: Sequence[TradeoffPoint], *, beta: float | None = None) -> Any:
    """Decay rate against the bounded quantity (:mod:`afcsynth.robust.tradeoff_plot`).

    Parameters
    ----------
    points : sequence of TradeoffPoint
        From :func:`tradeoff`.
    beta : float, optional
        Draws Corollary 4.1's limit ‖K_L‖∞ = 1/β.
    """
    from afcsynth.robust.tradeoff_plot import plot_tradeoff as plot

    return plot(points, beta=beta)

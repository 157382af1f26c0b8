"""The figure of :func:`afcsynth.robust.studies.tradeoff`: decay rate against the bound.

One panel per bounded quantity (‖K_L‖∞ for the flat-β curves, ‖W K_L‖∞ for a weighted
curve), one colour per constraint value (the unconstrained curves share the first),
one line style per method; filled dots are designs whose certificate passed the
independent check, ``refine`` points are stars, and an infeasible design is an ``x``
at its requested decay on the panel's right edge (its reason is in the JSON rows).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_tradeoff"]

_STYLE = {"hinf": "-", "hinf_fast": "--", "place": ":", "refine": ""}
_COLOURS = ("#1f4e9c", "#c0392b", "#2e8b57", "#8e44ad", "#e08a00", "#16a085", "#7f5539")


def _colour_of(points: Sequence[Any]) -> dict[str, str]:
    labels = list(dict.fromkeys(p.constraint for p in points))
    if "" in labels:
        labels.remove("")
    labels.insert(0, "")
    return {c: _COLOURS[i % len(_COLOURS)] for i, c in enumerate(labels)}


def _panel(ax: Any, points: Sequence[Any], colour: dict[str, str], limit: float | None) -> None:
    quantity = points[0].quantity
    for curve in dict.fromkeys(p.curve for p in points):
        every = [p for p in points if p.curve == curve]
        c = colour[every[0].constraint] if quantity.startswith("||K") else _COLOURS[4]
        ps = [p for p in every if math.isfinite(p.norm)]
        if not ps:  # named in the legend all the same, in its colour
            ax.plot([], [], "x", color=c, label=f"{curve}: no feasible design")
            continue
        method = ps[0].method
        if method == "refine":
            ax.plot([p.norm for p in ps], [p.decay for p in ps], "*", ms=11, color=c,
                    mec="k", mew=0.5, label=curve)  # fmt: skip
            continue
        ax.plot([p.norm for p in ps], [p.decay for p in ps], _STYLE.get(method, "-"),
                color=c, label=curve)  # fmt: skip
        cert = [p for p in ps if p.certified]
        ax.plot([p.norm for p in cert], [p.decay for p in cert], "o", ms=4, color=c)
    if limit is not None:
        ax.axvline(limit, color="k", ls="--", lw=0.8, label=f"{quantity} = {limit:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    bad = [p for p in points if p.status == "infeasible" and p.sigma > 0]
    if bad:  # a strip of x marks at the right, inside the axes, one column per curve
        left, right = ax.get_xlim()
        curves = list(dict.fromkeys(p.curve for p in bad))
        step = (right / left) ** 0.035 if left > 0 else 1.0
        for i, p in enumerate(bad):
            c = colour.get(p.constraint, "k") if quantity.startswith("||K") else _COLOURS[4]
            x = right * step ** (1 + curves.index(p.curve))
            label = "x: infeasible at that decay (reason in JSON)" if i == 0 else None
            ax.plot([x], [p.sigma], "x", color=c, ms=5, label=label)
        ax.set_xlim(left, right * step ** (len(curves) + 1))
    _ticks(ax)
    ax.set_xlabel(f"{quantity} of the design (dots: certified)", fontsize=9)
    ax.set_ylabel("decay -max Re lambda(A_L) (rad/s)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))


def _ticks(ax: Any) -> None:
    """Plain numbers on the log x axis; the 2…9 ticks labelled only within a decade."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    left, right = ax.get_xlim()
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    ax.xaxis.set_major_formatter(plain)
    narrow = left > 0 and right / left < 12.0
    ax.xaxis.set_minor_formatter(plain if narrow else NullFormatter())


def plot_tradeoff(points: Sequence[Any], *, beta: float | None = None) -> Figure:
    """Decay rate against the bounded quantity, one panel per quantity.

    Parameters
    ----------
    points : sequence of TradeoffPoint
        From :func:`afcsynth.robust.studies.tradeoff`.
    beta : float, optional
        Draws Corollary 4.1's limit ‖K_L‖∞ = 1/β on the flat panel.
    """
    from afcsynth import plots_style

    quantities = list(dict.fromkeys(p.quantity for p in points)) or ["||K_L||inf"]
    fig = plots_style.figure(len(quantities), 1, height=4.0)
    colour = _colour_of(points)
    for ax, q in zip(fig.axes, quantities, strict=True):
        ps = [p for p in points if p.quantity == q]
        if not ps:
            continue
        flat = q.startswith("||K")
        limit = (1.0 / beta if beta else None) if flat else 1.0
        _panel(ax, ps, colour, limit)
        ax.set_title(("flat bound: " if flat else "weight fitted from the family: ") + q,
                     fontsize=9)  # fmt: skip
    return fig

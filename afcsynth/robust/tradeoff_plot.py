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
        ps = [p for p in points if p.curve == curve and math.isfinite(p.norm)]
        if not ps:
            continue
        c = colour[ps[0].constraint] if quantity.startswith("||K") else _COLOURS[4]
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
    bad = [p for p in points if p.status == "infeasible" and math.isfinite(p.sigma)]
    if bad:
        left, right = ax.get_xlim()
        curves = list(dict.fromkeys(p.curve for p in bad))
        step = (right / left) ** 0.012 if left > 0 else 1.0
        for i, p in enumerate(bad):
            c = colour.get(p.constraint, "k") if quantity.startswith("||K") else _COLOURS[4]
            x = right * step ** curves.index(p.curve)
            label = "x: infeasible at that decay (reason in JSON)" if i == 0 else None
            ax.plot([x], [p.sigma], "x", color=c, ms=6, clip_on=False, label=label)
        ax.set_xlim(left, right)
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(f"{quantity} of the design (dots: certified)", fontsize=9)
    ax.set_ylabel("decay -max Re lambda(A_L) (rad/s)")
    ax.legend(fontsize=7)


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
    fig = plots_style.figure(1, len(quantities), height=4.2)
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

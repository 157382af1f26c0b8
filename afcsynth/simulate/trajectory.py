"""What an engine hands back: loop states at the events and at the quadrature nodes."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """States (z, x_c) stacked as columns: ``at_events`` (E, n) and the nodes (E−1, q, n).

    ``at_nodes`` is the array, or a function computing it on first use (the exact engine
    defers the node states until an RMS is asked for); :meth:`nodes` returns the array.
    ``exo_at_events`` (E, n_h) is the harmonic exosystem's state x_h at the events when the
    engine propagated it (the exact engine), so that the Fourier inputs there are
    W x_h without evaluating a trigonometric function; None otherwise. ``exo_at_nodes``
    returns x_h at the quadrature nodes, (E−1, q, n_h), likewise.
    """

    at_events: NDArray[np.float64]
    at_nodes: NDArray[np.float64] | Callable[[], NDArray[np.float64]]
    stats: Mapping[str, Any] = field(default_factory=dict)
    exo_at_events: NDArray[np.float64] | None = None
    exo_at_nodes: Callable[[], NDArray[np.float64]] | None = None

    def nodes(self) -> NDArray[np.float64]:
        """The states at the quadrature nodes, (E−1, q, n), computed once."""
        if callable(self.at_nodes):
            object.__setattr__(self, "at_nodes", np.asarray(self.at_nodes()))
        assert not callable(self.at_nodes)
        return self.at_nodes

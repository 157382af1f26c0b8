"""What an engine hands back: loop states at the events and at the quadrature nodes."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """States (z, x_c) stacked as columns: ``at_events`` (E, n), ``at_nodes`` (E−1, q, n)."""

    at_events: NDArray[np.float64]
    at_nodes: NDArray[np.float64]
    stats: Mapping[str, Any] = field(default_factory=dict)

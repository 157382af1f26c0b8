"""Validation shared by the synthesis methods."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth.errors import DimensionError, NonFiniteError

__all__ = ["as_poles"]


def as_poles(
    name: str, poles: Sequence[complex] | NDArray[Any], size: int
) -> NDArray[np.complex128]:
    """Validate poles: ``size`` finite values, conjugate-closed, in the open left half-plane."""
    try:
        p = np.asarray(poles, dtype=complex).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise DimensionError(f"{name} must be a list of complex numbers, got {poles!r}.") from exc
    if p.size != size:
        raise DimensionError(f"{name} must list {size} poles (one per state), got {p.size}.")
    if not np.all(np.isfinite(p)):
        raise NonFiniteError(f"{name} must be finite, got {p.tolist()!r}.")
    if np.any(p.real >= 0):
        bad = p[p.real >= 0]
        raise DimensionError(
            f"{name} {bad.tolist()!r} are not in the open left half-plane; the observer "
            "error (4.22) must decay, so every pole needs Re < 0."
        )
    conj = np.sort_complex(np.conj(p))
    if not np.allclose(np.sort_complex(p), conj, rtol=1e-9, atol=1e-12):
        raise DimensionError(
            f"{name} {p.tolist()!r} is not closed under conjugation; a real gain needs "
            "complex poles in conjugate pairs."
        )
    return p

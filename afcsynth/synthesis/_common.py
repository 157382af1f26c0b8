"""Validation and the modal form of A_d, shared by the synthesis methods."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth.errors import DimensionError, NonFiniteError
from afcsynth.reparam import DisturbanceModel

__all__ = ["as_poles", "modal_form"]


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


def modal_form(
    model: DisturbanceModel,
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """V (block-diagonal unitary) and the eigenvalues λ = 0 (DC), ±jω_k with A_d = VΛVᴴ."""
    n = model.size
    v = np.zeros((n, n), dtype=complex)
    lam = np.zeros(n, dtype=complex)
    off = 0
    if model.basis.dc:
        v[0, 0] = 1.0
        off = 1
    r = 1.0 / math.sqrt(2.0)
    for i, w in enumerate(model.basis.omega):
        j = off + 2 * i
        v[j, j], v[j, j + 1] = r, r
        v[j + 1, j], v[j + 1, j + 1] = 1j * r, -1j * r
        lam[j], lam[j + 1] = 1j * w, -1j * w
    return v, lam

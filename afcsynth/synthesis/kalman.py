"""Steady-state Kalman gain for the harmonic disturbance model (thesis Section 4.3)."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_continuous_are

from afcsynth._checks import positive, readonly
from afcsynth.errors import DimensionError, SynthesisError
from afcsynth.reparam import DisturbanceModel
from afcsynth.synthesis.design import Diagnostics, GainDesign, Status

__all__ = ["kalman", "process_covariance"]


def process_covariance(
    model: DisturbanceModel, process_noise: float | Sequence[float] | NDArray[np.float64]
) -> NDArray[np.float64]:
    """Q for ẋ_d = A_d x_d + w: a scalar, one weight per harmonic (DC first), or a matrix.

    A per-harmonic weight q_k is applied to both the cos and sin state of harmonic k, so
    the model treats every phase alike.
    """
    n = model.size
    q = np.asarray(process_noise, dtype=float)
    if not np.all(np.isfinite(q)):
        raise DimensionError(f"process_noise must be finite, got {q.tolist()!r}.")
    orders = model.basis.orders
    if q.ndim == 0:
        mat = float(q) * np.eye(n)
    elif q.ndim == 1:
        if q.size != len(orders):
            raise DimensionError(
                f"process_noise has {q.size} weights but the basis has {len(orders)} "
                f"harmonics {list(orders)} (the DC term counts as harmonic 0)."
            )
        diag = [q[0]] if model.basis.dc else []
        for w in q[int(model.basis.dc) :]:
            diag += [w, w]
        mat = np.diag(diag)
    elif q.shape == (n, n):
        mat = q
    else:
        raise DimensionError(f"process_noise must be a scalar, a vector or {n}×{n}, got {q.shape}.")
    if not np.allclose(mat, mat.T) or np.min(np.linalg.eigvalsh((mat + mat.T) / 2)) <= 0:
        raise DimensionError(
            "process_noise must be symmetric positive definite (every harmonic needs a "
            "positive weight, otherwise its mode is not excited and the Riccati equation "
            "has no stabilising solution)."
        )
    return (mat + mat.T) / 2


def kalman(
    model: DisturbanceModel,
    process_noise: float | Sequence[float] | NDArray[np.float64] = 1.0,
    measurement_noise: float = 1.0,
) -> GainDesign:
    """L_d = Σ C_dᵀ/R with Σ the stabilising solution of A_dΣ + ΣA_dᵀ − ΣC_dᵀC_dΣ/R + Q = 0.

    The harmonic model ẋ_d = A_d x_d + w, e − P̄1u = C_d x_d + v (eq. 4.20) with
    E[wwᵀ] = Q, E[v²] = R, solved with scipy's algebraic Riccati solver. Only the ratio
    Q/R matters; a larger ratio gives a faster, less noise-robust observer.
    """
    q = process_covariance(model, process_noise)
    r = positive("measurement_noise", measurement_noise)
    start = time.perf_counter()
    try:
        sigma = solve_continuous_are(model.A_d.T, model.C_d.T, q, np.array([[r]]))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SynthesisError(
            f"the Kalman Riccati equation has no solution: {exc}", "solver_error"
        ) from exc
    sigma = np.asarray(sigma, dtype=float)
    gain = sigma @ model.C_d.T / r
    a_l = model.A_d - gain @ model.C_d
    residual = (
        model.A_d @ sigma + sigma @ model.A_d.T - sigma @ model.C_d.T @ model.C_d @ sigma / r + q
    )
    rel = float(np.linalg.norm(residual)) / max(1.0, float(np.linalg.norm(q)))
    if np.max(np.linalg.eigvals(a_l).real) >= 0:
        raise SynthesisError(
            "the Riccati solution does not stabilise A_d − L_d C_d", "solver_error"
        )
    diag = Diagnostics(
        status=Status.CLOSED_FORM,
        solver="scipy.linalg.solve_continuous_are",
        solve_time=time.perf_counter() - start,
        message=f"Riccati residual {rel:.1e} (relative)",
        extra={"riccati_residual": rel, "covariance": sigma.tolist()},
    )
    params = {"process_noise": q.tolist(), "measurement_noise": r}
    return GainDesign(model, readonly(gain), "kalman", params, diag)

"""Steady-state Kalman gain for the harmonic disturbance model (thesis Section 4.3)."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_continuous_are

from afcsynth._checks import positive, readonly
from afcsynth.errors import DimensionError, SynthesisError
from afcsynth.poles import observer_poles
from afcsynth.reparam import DisturbanceModel
from afcsynth.synthesis.design import Diagnostics, GainDesign, Status

__all__ = ["RICCATI_RTOL", "kalman", "process_covariance"]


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


RICCATI_RTOL = 1e-10
"""Largest relative residual of the (balanced) Riccati equation accepted."""


def _balancing(model: DisturbanceModel, q: NDArray[np.float64], r: float) -> NDArray[np.float64]:
    """Per-harmonic state scaling t_k = (q_k r/‖c_k‖²)^(1/4).

    In x_d = diag(t) x' the Hamiltonian's coupling blocks C'ᵀC'/r and Q' have equal size
    on every harmonic, so a harmonic with |P̄1(jω_k)| ~ 1e−9 is as well resolved as one
    with |P̄1| ~ 1; the scaling commutes with A_d (constant on each cos/sin pair).
    """
    cd = model.C_d[0]
    qd = np.diag(q)
    off = int(model.basis.dc)
    c2 = cd**2
    c2[off::2] = c2[off::2] + c2[off + 1 :: 2]
    c2[off + 1 :: 2] = c2[off::2]
    qd = qd.copy()
    qd[off::2] = 0.5 * (qd[off::2] + qd[off + 1 :: 2])
    qd[off + 1 :: 2] = qd[off::2]
    return np.asarray((qd * r / c2) ** 0.25)


def kalman(
    model: DisturbanceModel,
    process_noise: float | Sequence[float] | NDArray[np.float64] = 1.0,
    measurement_noise: float = 1.0,
) -> GainDesign:
    """L_d = Σ C_dᵀ/R with Σ the stabilising solution of A_dΣ + ΣA_dᵀ − ΣC_dᵀC_dΣ/R + Q = 0.

    The harmonic model ẋ_d = A_d x_d + w, e − P̄1u = C_d x_d + v (eq. 4.20) with
    E[wwᵀ] = Q, E[v²] = R, solved with scipy's algebraic Riccati solver. Only the ratio
    Q/R matters; a larger ratio gives a faster, less noise-robust observer.

    The equation is solved in per-harmonic balanced coordinates (see ``_balancing``)
    and refused unless its relative residual is below :data:`RICCATI_RTOL` and the gain
    stabilises A_d − L_dC_d.
    """
    q = process_covariance(model, process_noise)
    r = positive("measurement_noise", measurement_noise)
    start = time.perf_counter()
    t = _balancing(model, q, r)
    a = model.A_d
    c = model.C_d * t  # x_d = T x', T = diag(t) commutes with A_d
    qs = q / np.outer(t, t)
    try:
        sig = np.asarray(solve_continuous_are(a.T, c.T, qs, np.array([[r]])), dtype=float)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SynthesisError(
            f"the Kalman Riccati equation has no solution: {exc}", Status.SOLVER_ERROR.value
        ) from exc
    sig = (sig + sig.T) / 2
    sc = sig @ c.T
    residual = a @ sig + sig @ a.T - sc @ sc.T / r + qs
    scale = 2 * np.linalg.norm(a) * np.linalg.norm(sig) + np.linalg.norm(sc) ** 2 / r
    rel = float(np.linalg.norm(residual) / (scale + np.linalg.norm(qs)))
    gain = t[:, None] * sc / r  # L_d = Σ C_dᵀ/r with Σ = T Σ' T
    sigma = sig * np.outer(t, t)
    abscissa = float(np.max(observer_poles(model, gain).real))
    if rel > RICCATI_RTOL or not abscissa < 0:
        raise SynthesisError(
            f"the Riccati solution is not accurate enough to trust: relative residual "
            f"{rel:.1e} (limit {RICCATI_RTOL:.0e}), spectral abscissa of A_d − L_dC_d "
            f"{abscissa:.3g}. The Kalman poles are too close to the harmonic frequencies for "
            "double precision (|P̄1(jω_k)|²·Q/R tiny against ω_k): raise the process noise "
            "of the weak harmonics or use hinf_fast.",
            Status.ILL_CONDITIONED.value,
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

"""The certificate of a weighted design: a full Lyapunov matrix of the weight–observer
cascade, proving ‖W K_L‖∞ < γ, a decay matrix P_d, and the design constraints as claims.

The gain comes from the descent of :mod:`afcsynth.synthesis.weighted`; the proof is
formed for the user's model, in the balanced scaled coordinates of
:class:`~afcsynth.synthesis.weighted.CascadeData` (*not* rounded: the canonical data of
the descent are for making the gain unit invariant, the proof is for the exact data),
mapped back to the user's coordinates and checked by
:func:`afcsynth.certificate.verify_certificate`. Two candidates for P, in order:

1. the analysis SDP at the level γ (the largest common margin, a centred P);
2. the stabilising solution of the strict BRL Riccati equation at γ
   (:func:`~afcsynth.synthesis.weighted.riccati_certificate_matrix`), no SDP: accurate
   where the SDP is not (a highly non-normal A_L).

The decay α is proved by the SDP's own P_d, or else by the Lyapunov solution of
(A_L + αI)ᵀP_d + P_d(A_L + αI) = −I in the scaled coordinates. The constraints
(``pole_radius``, ``damping``, ``noise_gain``, ``gain_bound``) are stored in the
certificate as claims and re-checked by the verifier on the gain, exactly as for the
unweighted constrained designs (:mod:`afcsynth.certificate.side_checks`); the gain
step imposed them through separate Lyapunov matrices of the cascade's regions, which
are the design's evidence, not part of the certificate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import readonly
from afcsynth.certificate import Certificate, verify_certificate
from afcsynth.reparam import DisturbanceModel
from afcsynth.synthesis import weighted as wtd

__all__ = ["certify_cascade"]


def _candidates(
    cd: wtd.CascadeData, gain: NDArray[np.float64], gamma: float, alpha: float
) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64] | None]]:
    """(P', P_d') candidates in scaled coordinates: the analysis SDP, then Riccati."""
    from scipy.linalg import solve_continuous_lyapunov

    mats = wtd._analysis(cd, gain, gamma, alpha / cd.omega, wtd._Extras())
    pd = None if mats is None else mats.get("P_d")
    if pd is None and alpha > 0:
        a_shift = cd.a - gain @ cd.c + (alpha / cd.omega) * np.eye(cd.n)
        try:
            pd = np.asarray(solve_continuous_lyapunov(a_shift.T, -np.eye(cd.n)))
        except (np.linalg.LinAlgError, ValueError):
            pd = None
    if mats is not None:
        yield mats["P"], pd
    a_cl, b_cl, c_cl = cd.matrices(gain)
    p_r = wtd.riccati_certificate_matrix(a_cl, b_cl, c_cl, gamma)
    if p_r is not None:
        yield p_r, pd


def certify_cascade(
    model: DisturbanceModel,
    cd: wtd.CascadeData,
    gain: NDArray[np.float64],
    weight: wtd.Weight,
    alpha: float,
    gamma: float,
    method: str = "hinf",
    *,
    constraints: Any = None,
) -> Certificate | None:
    """The certificate of ‖W K_L‖∞ < γ and decay α for the scaled gain L', or None.

    Parameters
    ----------
    model : DisturbanceModel
        The model in the user's units.
    cd : CascadeData
        Its scaled cascade (the descent's; canonical or not: only its coordinates are used).
    gain : ndarray
        The scaled gain L'.
    weight : tuple of ndarray
        (A_w, B_w, C_w, D_w) in the user's units.
    alpha : float
        The decay rate claimed (user's units).
    gamma : float
        The bound claimed.
    method : str
        The producing method, recorded in the certificate.
    constraints : DesignConstraints, optional
        Claimed in the certificate (re-checked by the verifier on the gain).
    """
    exact = wtd.cascade_data(model, weight)  # the same coordinates, unrounded data
    claims = None if constraints is None else constraints.to_dict() or None
    ll = readonly(cd.from_scaled(gain))
    for p, pd in _candidates(exact, gain, gamma, alpha):
        cert = Certificate.for_model(
            model, ll, gamma=gamma, alpha=alpha, formulation="weighted",
            P=readonly(exact.user_lyapunov(p)), weight=weight, method=method,
        )  # fmt: skip
        extra: dict[str, Any] = {"constraints": claims}
        if pd is not None and alpha > 0:
            p_dec = pd / np.outer(exact.t, exact.t)
            extra["P_decay"] = readonly((p_dec + p_dec.T) / 2)
        cert = dataclasses.replace(cert, sha256=None, **extra).seal()
        if verify_certificate(cert).success:
            return cert
    return None

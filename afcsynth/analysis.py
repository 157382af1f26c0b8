"""Closed-loop analysis of gradient AFC and DOB-AFC: K_γ, K_L, robust stability, root loci.

Two controllers map the equivalent disturbance to the control error (Sections 3.7, 4.4):

* the gradient AFC (3.57) gives ũ = (u_f + (1 − K_γP̄1)d̃1 + K_γ(ξ − ε))/(1 + K_γΔ) with
  K_γ = Γ/(1 + Γ_F) (3.63)–(3.68);
* the DOB-AFC (4.29)–(4.30) gives e = P1(u_f + (1 − K_LP̄1)d1 + K_Lξ)/(1 + K_LΔ) with
  K_L = F_d(sI − A_d + L_dC_d)⁻¹L_d (4.33)–(4.36).

Both are internally stable when the nominal loop is and, by the small-gain theorem, stay
stable for every stable additive uncertainty ‖Δ‖∞ < β when ‖K‖∞ < 1/β (Theorem 3.7,
Corollary 4.1). Gradient AFC is the DOB-AFC with L_d = γC_dᵀ (Section 4.3): then
K_L = K_γ exactly, and the closed-loop poles, the roots of 1 + Γ_F(s), are the
eigenvalues of A_d − γC_dᵀC_d (Table 3.1).

H∞ norms come from :func:`afcsynth.norms.hinf_norm` (Hamiltonian level-set method).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar

from afcsynth._checks import as_matrix, positive, readonly
from afcsynth.errors import DimensionError, ImproperSystemError, NonFiniteError, UnstablePlantError
from afcsynth.norms import hinf_norm
from afcsynth.plant import Plant
from afcsynth.poles import observer_poles
from afcsynth.reparam import DisturbanceModel

__all__ = [
    "K_L",
    "ErrorMap",
    "Gamma",
    "GammaOptimum",
    "Gamma_F",
    "K_gamma",
    "RobustStabilityReport",
    "RootLocusTable",
    "error_map",
    "fastest_gradient_gamma",
    "frequency_response",
    "interpolation_bound",
    "noise_path",
    "rejection",
    "robust_stability",
    "robust_stability_gradient",
    "root_locus_table",
    "sort_poles",
]

TransferLike = Any
"""A ``control.TransferFunction``, a SISO ``control.StateSpace`` or a ``(num, den)`` pair."""


# ---------------------------------------------------------------------- small helpers
def _gain(model: DisturbanceModel, L: ArrayLike) -> NDArray[np.float64]:
    return as_matrix("L", L, (model.size, 1))


def _realise(name: str, system: TransferLike) -> Plant:
    """A SISO transfer-function-like object as a :class:`Plant` (its P1 is ``system``)."""
    try:
        return Plant.from_tf(system)
    except (DimensionError, ImproperSystemError, NonFiniteError) as exc:
        raise type(exc)(f"{name}: {exc}") from exc


def frequency_response(system: control.StateSpace, w: ArrayLike) -> NDArray[np.complex128]:
    """G(jω) of a SISO ``control.StateSpace`` at the frequencies ``w`` (one solve each).

    Parameters
    ----------
    system : control.StateSpace
        SISO, continuous time.
    w : array_like
        Frequencies in rad/s.

    Returns
    -------
    ndarray of complex
        With the shape of ``w``.
    """
    a, b = np.asarray(system.A, float), np.asarray(system.B, float)
    c, d = np.asarray(system.C, float), float(np.asarray(system.D).item())
    ww = np.asarray(w, dtype=float)
    flat = ww.reshape(-1)
    if a.shape[0] == 0:
        return np.asarray(np.full(ww.shape, d), dtype=complex)
    mats = 1j * flat[:, None, None] * np.eye(a.shape[0]) - a
    sol = np.linalg.solve(mats, np.broadcast_to(b, (flat.size, *b.shape)))
    out: NDArray[np.complex128] = np.asarray((c @ sol)[:, 0, 0] + d, dtype=complex)
    return out.reshape(ww.shape)


# ---------------------------------------------------------------------- K_L, Γ, Γ_F, K_γ
def K_L(model: DisturbanceModel, L: ArrayLike) -> control.StateSpace:
    """The DOB-AFC controller K_L(s) = F_d(sI − A_d + L_dC_d)⁻¹L_d of eq. (4.33).

    Parameters
    ----------
    model : DisturbanceModel
    L : array_like
        The observer gain L_d (n×1 or n entries).

    Returns
    -------
    control.StateSpace
        The realisation (A_d − L_dC_d, L_d, F_d, 0).
    """
    ll = _gain(model, L)
    return control.ss(model.A_d - ll @ model.C_d, ll, model.F_d, [[0.0]])


def _harmonic_sum(
    model: DisturbanceModel, dc_coef: float, coefs: Sequence[tuple[float, float]]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(A, B, C) of c_0/s + Σ_i (a_i s + b_i)/(s² + ω_i²), term by term.

    Each term (a s + b)/(s² + ω²) is realised as A = [[0, ω], [−ω, 0]], B = [0, 1]ᵀ,
    C = [b/ω, a]: then C(sI − A)⁻¹B = (b + a s)/(s² + ω²). All terms share (A, B), so the
    feedback of :func:`K_gamma` can be formed on the states directly.
    """
    basis = model.basis
    n = basis.size
    a = np.zeros((n, n))
    b = np.zeros((n, 1))
    c = np.zeros((1, n))
    off = 0
    if basis.dc:
        b[0, 0] = 1.0
        c[0, 0] = dc_coef
        off = 1
    for i, (w, (ai, bi)) in enumerate(zip(basis.omega, coefs, strict=True)):
        j = off + 2 * i
        a[j, j + 1], a[j + 1, j] = w, -w
        b[j + 1, 0] = 1.0
        c[0, j], c[0, j + 1] = bi / w, ai
    return a, b, c


def _gamma_parts(
    model: DisturbanceModel, gamma: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    g = positive("gamma", gamma)
    p = model.p1
    off = int(model.basis.dc)
    dc = g * float(p[0].real) if model.basis.dc else 0.0
    dc_f = g * float(abs(p[0]) ** 2) if model.basis.dc else 0.0
    harm = p[off:]
    w = model.basis.omega
    gam = [(g * float(q.real), g * float(q.imag) * wi) for q, wi in zip(harm, w, strict=True)]
    gam_f = [(g * float(abs(q) ** 2), 0.0) for q in harm]
    a, b, c_gamma = _harmonic_sum(model, dc, gam)
    _, _, c_f = _harmonic_sum(model, dc_f, gam_f)
    return a, b, c_gamma, c_f


def Gamma(model: DisturbanceModel, gamma: float) -> control.StateSpace:
    """Γ(s) = γp̄_0,c/s + Σ_i γ(p̄_i,c s + p̄_i,s ω_i)/(s² + ω_i²) of eq. (3.64).

    p̄_i,c + j p̄_i,s = P̄1(jω_i) (eq. 3.56). Γ is the Laplace transform of
    γ φᵀ(t)ψ̄1(0) = γ(p̄_0,c + Σ p̄_i,c cos ω_i t + p̄_i,s sin ω_i t), the kernel of the
    convolution in (3.63): ũ = u_f + d̃1 − Γh.

    Parameters
    ----------
    model : DisturbanceModel
    gamma : float
        The adaptation gain γ > 0 of (3.57).

    Returns
    -------
    control.StateSpace
        A realisation built term by term from (3.64) (not from (A_d, C_d, F_d)).
    """
    a, b, c, _ = _gamma_parts(model, gamma)
    return control.ss(a, b, c, [[0.0]])


def Gamma_F(model: DisturbanceModel, gamma: float) -> control.StateSpace:
    """Γ_F(s) = γ|P̄1(0)|²/s + Σ_i γ|P̄1(jω_i)|² s/(s² + ω_i²), eq. (3.66) corrected.

    The thesis prints P̄1²(jω_i) in (3.65)–(3.66), a complex number for ω_i > 0, so the
    printed Γ_F would not even be a real transfer function. The kernel of (3.65) is
    ψ̄1ᵀ(t)ψ̄1(τ): by (3.56) each harmonic contributes the 2-vector
    |P̄1(jω_i)|·[cos(ω_i t + ∠P̄1), sin(ω_i t + ∠P̄1)], and the product of two of them is
    |P̄1(jω_i)|² cos ω_i(t − τ). So the correct weight is |P̄1(jω_i)|², the γ'_i of the
    proof of Lemma 3.6 (3.69), and it is what is used here. Equivalently
    Γ_F(s) = γ C_d(sI − A_d)⁻¹C_dᵀ.

    Note that the thesis's Table 3.1 was evidently computed with the weight |P̄1(jω_i)|
    (not squared): see :func:`root_locus_table`.

    Parameters
    ----------
    model : DisturbanceModel
    gamma : float
        The adaptation gain γ > 0.

    Returns
    -------
    control.StateSpace
    """
    a, b, _, c = _gamma_parts(model, gamma)
    return control.ss(a, b, c, [[0.0]])


def K_gamma(model: DisturbanceModel, gamma: float) -> control.StateSpace:
    """The gradient-AFC controller K_γ(s) = Γ(s)/(1 + Γ_F(s)) of eq. (3.68).

    Signs: from (3.61), (3.63) and (3.65), h = (P̄1d̃1 + Δũ + ε − ξ)/(1 + Γ_F) and
    ũ = u_f + d̃1 − K_γ(P̄1d̃1 + Δũ + ε − ξ), which is (3.67). The loop of Figure 3.21 is
    the negative feedback of K_γ and Δ; the thesis's ‖−Γ/(1 + Γ_F)‖∞ of Example 3.6 is
    the same number as ‖K_γ‖∞.

    Γ and Γ_F are realised on the same (A, B) (:func:`Gamma`, :func:`Gamma_F`), so
    v = (1 + Γ_F)⁻¹u is the state feedback x' = (A − BC_F)x + Bu and
    K_γ = (A − BC_F, B, C_Γ, 0), with no polynomial arithmetic.

    Parameters
    ----------
    model : DisturbanceModel
    gamma : float
        The adaptation gain γ > 0.

    Returns
    -------
    control.StateSpace
        Equal, as a transfer function, to :func:`K_L` with L_d = γC_dᵀ (Section 4.3).
    """
    a, b, c_gamma, c_f = _gamma_parts(model, gamma)
    return control.ss(a - b @ c_f, b, c_gamma, [[0.0]])


# ---------------------------------------------------------------------- closed-loop maps
def rejection(model: DisturbanceModel, L: ArrayLike) -> control.StateSpace:
    """1 − K_L(s)P̄1(s), the map d1 → ũ of (4.36); it vanishes at every jω_k.

    Parameters
    ----------
    model : DisturbanceModel
    L : array_like
        The gain L_d.

    Returns
    -------
    control.StateSpace
        Of order n + n_p (K_L in series with the nominal plant).
    """
    series = control.series(model.plant.P1, K_L(model, L))
    return control.ss(series.A, series.B, -series.C, 1.0 - series.D)


def noise_path(model: DisturbanceModel, L: ArrayLike) -> control.StateSpace:
    """P̄1(s)K_L(s), the nominal map from measurement noise ξ to e in (4.36) (Δ = 0).

    Parameters
    ----------
    model : DisturbanceModel
    L : array_like
        The gain L_d.

    Returns
    -------
    control.StateSpace
    """
    return control.series(K_L(model, L), model.plant.P1)


@dataclass(frozen=True, eq=False)
class ErrorMap:
    """The DOB-AFC loop with the true plant P1 = P̄1 + Δ, eqs. (4.29)–(4.36).

    Attributes
    ----------
    closed_loop : control.StateSpace
        Inputs (u_f, d1, ξ), outputs (e, u), states (x_P̄1, x_Δ, x_model, x̂_d): the
        plant, the controller's copy of P̄1 that filters u, and the observer (4.29).
    model : DisturbanceModel
    L : ndarray
        The gain L_d.
    delta : control.StateSpace
        The additive uncertainty Δ (zero when none was given).
    """

    closed_loop: control.StateSpace
    model: DisturbanceModel
    L: NDArray[np.float64]
    delta: control.StateSpace

    def _path(self, inp: int, out: int = 0) -> control.StateSpace:
        s = self.closed_loop
        return control.ss(s.A, s.B[:, [inp]], s.C[[out], :], s.D[[out]][:, [inp]])

    @property
    def from_uf(self) -> control.StateSpace:
        """u_f → e, P1/(1 + K_LΔ) in (4.36)."""
        return self._path(0)

    @property
    def from_d1(self) -> control.StateSpace:
        """d1 → e, P1(1 − K_LP̄1)/(1 + K_LΔ) in (4.36)."""
        return self._path(1)

    @property
    def from_xi(self) -> control.StateSpace:
        """ξ → e, P1K_L/(1 + K_LΔ) in (4.36)."""
        return self._path(2)

    @property
    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of the closed loop: λ(Ā) ∪ λ(A_Δ) ∪ the loop's own poles."""
        return np.asarray(np.linalg.eigvals(self.closed_loop.A), dtype=complex)

    @property
    def internally_stable(self) -> bool:
        """Whether every closed-loop eigenvalue has a negative real part."""
        return bool(np.all(self.poles.real < 0.0))


def error_map(model: DisturbanceModel, L: ArrayLike, delta: TransferLike | None = None) -> ErrorMap:
    """The closed-loop maps of eq. (4.36) with an additive uncertainty Δ.

    The loop is assembled from its blocks, not from (4.36), so it is an internally stable
    realisation whenever the loop is: the true plant e = (P̄1 + Δ)(u + d1), the
    observer x̂_d' = A_dx̂_d + L_d(e − ξ − P̄1u − C_dx̂_d) (4.29) and u = u_f − F_dx̂_d
    (4.30). Its transfer functions equal e = P1(u_f + (1 − K_LP̄1)d1 + K_Lξ)/(1 + K_LΔ).

    Parameters
    ----------
    model : DisturbanceModel
        Its plant is the nominal P̄1.
    L : array_like
        The gain L_d.
    delta : control.TransferFunction, control.StateSpace, (num, den) or None
        The additive uncertainty Δ(s) of (3.52); ``None`` means Δ = 0.

    Returns
    -------
    ErrorMap
    """
    ll = _gain(model, L)
    nom = model.plant
    dl = _realise("delta", delta) if delta is not None else Plant(np.zeros((0, 0)), [], [])
    ab, bb, cb, db = nom.A, nom.B, nom.C, nom.D
    az, bz, cz, dz = dl.A, dl.B, dl.C, dl.D
    ad, cd, fd = model.A_d, model.C_d, model.F_d
    n_p, n_z = ab.shape[0], az.shape[0]
    # the true plant P̄1 + Δ in parallel form
    a_p = np.block([[ab, np.zeros((n_p, n_z))], [np.zeros((n_z, n_p)), az]])
    b_p = np.vstack([bb, bz])
    c_p = np.hstack([cb, cz])
    d_p = db + dz
    z = np.zeros
    n_x = n_p + n_z
    a = np.block(
        [
            [a_p, z((n_x, n_p)), -b_p @ fd],
            [z((n_p, n_x)), ab, -bb @ fd],
            [ll @ c_p, -ll @ cb, ad - ll @ cd - dz * (ll @ fd)],
        ]
    )
    # inputs (u_f, d1, ξ)
    b = np.block(
        [
            [b_p, b_p, z((n_x, 1))],
            [bb, z((n_p, 1)), z((n_p, 1))],
            [dz * ll, d_p * ll, -ll],
        ]
    )
    # outputs (e, u)
    c = np.block([[c_p, z((1, n_p)), -d_p * fd], [z((1, n_x + n_p)), -fd]])
    d = np.array([[d_p, d_p, 0.0], [1.0, 0.0, 0.0]])
    sys = control.ss(a, b, c, d)
    delta_ss = control.ss(az, bz, cz, [[dz]]) if n_z else control.ss([], [], [], [[dz]])
    return ErrorMap(sys, model, ll, delta_ss)


def interpolation_bound(model: DisturbanceModel) -> float:
    """max_k 1/|P̄1(jω_k)|, a lower bound on ‖K_L‖∞ for every gain L_d.

    K_L(jω_k)P̄1(jω_k) = 1 at each modelled frequency (the zeros of (4.36)'s
    1 − K_LP̄1), so ‖K_L‖∞ ≥ |K_L(jω_k)| = 1/|P̄1(jω_k)|. Corollary 4.1 can therefore
    only be met for β < min_k |P̄1(jω_k)|.

    Parameters
    ----------
    model : DisturbanceModel

    Returns
    -------
    float
    """
    return float(model.interpolation_bound)


# ---------------------------------------------------------------------- robust stability
@dataclass(frozen=True)
class RobustStabilityReport:
    """The small-gain test of Theorem 3.7 / Corollary 4.1 for one controller.

    Attributes
    ----------
    controller : str
        ``"K_gamma"`` (gradient AFC, Theorem 3.7) or ``"K_L"`` (DOB-AFC, Corollary 4.1).
    test : str
        ``"beta"`` (‖K‖∞ < 1/β) or ``"weight"`` (‖WK‖∞ < 1, for |Δ(jω)| ≤ |W(jω)|).
    norm : float
        ‖K‖∞ or ‖WK‖∞ (``inf`` if the controller is unstable).
    peak_frequency : float
        Where the norm is attained (rad/s).
    required : float
        1/β or 1.
    margin : float
        ``required − norm``: > 0 means the test passes.
    satisfied : bool
        ``norm < required``.
    beta : float or None
        The uncertainty bound of the β test.
    """

    controller: str
    test: str
    norm: float
    peak_frequency: float
    required: float
    margin: float
    satisfied: bool
    beta: float | None = None


def _small_gain(
    controller: str,
    k: control.StateSpace,
    beta: float | None,
    weight: TransferLike | None,
) -> RobustStabilityReport:
    if (beta is None) == (weight is None):
        raise DimensionError(
            "give exactly one of beta (‖Δ‖∞ < β) or weight (|Δ(jω)| ≤ |W(jω)|) to the "
            "robust-stability test."
        )
    if beta is not None:
        b = positive("beta", beta)
        value, peak = hinf_norm(k)
        required = 1.0 / b
        return RobustStabilityReport(
            controller, "beta", value, peak, required, required - value, value < required, b
        )
    w = _realise("weight", weight)
    if not w.is_stable():
        raise UnstablePlantError(
            f"the weight W must be stable for the small-gain test; its poles are "
            f"{np.array2string(w.poles(), precision=4)}."
        )
    wk = control.series(k, w.P1)
    value, peak = hinf_norm(wk)
    return RobustStabilityReport(controller, "weight", value, peak, 1.0, 1.0 - value, value < 1.0)


def robust_stability_gradient(
    model: DisturbanceModel,
    gamma: float,
    beta: float | None = None,
    weight: TransferLike | None = None,
) -> RobustStabilityReport:
    """Theorem 3.7: gradient AFC is robustly stable if ‖K_γ‖∞ < 1/β.

    Parameters
    ----------
    model : DisturbanceModel
    gamma : float
        The adaptation gain γ > 0.
    beta : float, optional
        The bound ‖Δ‖∞ < β of (3.52).
    weight : transfer-function-like, optional
        A stable W with |Δ(jω)| ≤ |W(jω)|; the test is then ‖WK_γ‖∞ < 1.

    Returns
    -------
    RobustStabilityReport

    Raises
    ------
    DimensionError, NonFiniteError
        Unless exactly one of ``beta``/``weight`` is given, β is finite and > 0, γ > 0.
    UnstablePlantError
        If the weight is unstable.

    Examples
    --------
    Example 3.6 (γ = 0.15, β = 0.5):

    >>> import afcsynth as afc
    >>> m = afc.reparameterize(afc.Plant.from_tf(([1, 2, -24], [1, 9, 26, 24])),
    ...                        afc.HarmonicBasis(10.0, 4))
    >>> r = robust_stability_gradient(m, 0.15, beta=0.5)
    >>> round(r.norm, 4), r.satisfied
    (1.9791, True)
    """
    return _small_gain("K_gamma", K_gamma(model, gamma), beta, weight)


def robust_stability(
    model: DisturbanceModel,
    L: ArrayLike,
    beta: float | None = None,
    weight: TransferLike | None = None,
) -> RobustStabilityReport:
    """Corollary 4.1: the DOB-AFC is robustly stable if ‖K_L‖∞ < 1/β.

    Parameters
    ----------
    model : DisturbanceModel
    L : array_like
        The gain L_d.
    beta : float, optional
        The bound ‖Δ‖∞ < β.
    weight : transfer-function-like, optional
        A stable W with |Δ(jω)| ≤ |W(jω)|; the test is then ‖WK_L‖∞ < 1.

    Returns
    -------
    RobustStabilityReport
        ``norm`` is ``inf`` (and the test fails) if A_d − L_dC_d is not Hurwitz.

    Raises
    ------
    DimensionError, NonFiniteError
        Unless exactly one of ``beta``/``weight`` is given and β is finite and > 0.
    UnstablePlantError
        If the weight is unstable.
    """
    return _small_gain("K_L", K_L(model, L), beta, weight)


# ---------------------------------------------------------------------- root locus
def sort_poles(poles: ArrayLike, *, tol: float = 1e-9) -> NDArray[np.complex128]:
    """Order poles as the columns "pole 1, pole 2, …" of Table 3.1.

    Real poles first (largest real part first), then the complex pairs from the highest
    to the lowest frequency, each pair with +Im before −Im. A pole counts as real when
    |Im p| ≤ tol·max(1, |p|); its imaginary part is then set to 0.

    Parameters
    ----------
    poles : array_like of complex
    tol : float

    Returns
    -------
    ndarray of complex
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    real_mask = np.abs(p.imag) <= tol * np.maximum(1.0, np.abs(p))
    real = np.sort(p[real_mask].real)[::-1].astype(complex)
    cplx = p[~real_mask]
    order = np.lexsort((-cplx.imag, -np.abs(cplx.imag)))
    return np.concatenate([real, cplx[order]])


@dataclass(frozen=True, eq=False)
class RootLocusTable:
    """Closed-loop poles of 1 + Γ_F(s) versus the adaptation gain γ (Table 3.1).

    Attributes
    ----------
    gammas : ndarray
        The adaptation gains, shape (m,).
    poles : ndarray of complex
        Shape (m, n); row i holds λ(A_d − γ_iC_dᵀC_d) in the order of :func:`sort_poles`
        (column 0 is the thesis's "pole 1").
    """

    gammas: NDArray[np.float64]
    poles: NDArray[np.complex128]

    @property
    def abscissa(self) -> NDArray[np.float64]:
        """max Re λ for each γ; its negative is the convergence rate."""
        return readonly(np.max(self.poles.real, axis=1))

    def format(self, digits: int = 4) -> str:
        """The table as text in the thesis's column order (pole n, …, pole 1, γ)."""
        lines = []
        for g, row in zip(self.gammas, self.poles, strict=True):
            cells = [f"{p.real:.{digits}f}{p.imag:+.{digits}f}j" for p in row[::-1]]
            lines.append("  ".join([*cells, f"{g:.{digits}f}"]))
        n = self.poles.shape[1]
        head = "  ".join([*(f"pole {k}" for k in range(n, 0, -1)), "gamma"])
        return "\n".join([head, *lines])


def _gradient_poles(model: DisturbanceModel, gamma: float) -> NDArray[np.complex128]:
    return observer_poles(model, gamma * model.C_d.T)


def root_locus_table(model: DisturbanceModel, gammas: ArrayLike) -> RootLocusTable:
    """The closed-loop poles of gradient AFC, the roots of 1 + Γ_F(s), for each γ.

    The numerator of 1 + Γ_F(s) is the characteristic polynomial of A_d − γC_dᵀC_d
    (Γ_F = γC_d(sI − A_d)⁻¹C_dᵀ), so the poles are computed as eigenvalues, which is
    better conditioned than polynomial roots.

    The thesis's Table 3.1 (Example 3.2, N = 4, T = 10 s, DC) does not match these
    poles: it is reproduced, to its printed digits, by the weights γ|P̄1(jω_i)| instead of
    γ|P̄1(jω_i)|² in Γ_F (e.g. at γ = 0.4957 the real pole is −1.1801 there, −0.9910
    here). The correct weights are confirmed by Example 4.3, whose printed gradient
    poles for N = 3, γ = 0.496 are exactly λ(A_d − γC_dᵀC_d).

    Parameters
    ----------
    model : DisturbanceModel
    gammas : array_like
        Adaptation gains γ ≥ 0.

    Returns
    -------
    RootLocusTable
    """
    g = np.atleast_1d(np.asarray(gammas, dtype=float)).reshape(-1)
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise DimensionError(f"gammas must be finite and ≥ 0, got {g.tolist()!r}.")
    rows = [sort_poles(_gradient_poles(model, float(x))) for x in g]
    poles = np.array(rows, dtype=complex).reshape(g.size, model.size)
    return RootLocusTable(readonly(g), readonly(poles, complex))


@dataclass(frozen=True)
class GammaOptimum:
    """The adaptation gain of fastest gradient-AFC convergence.

    Attributes
    ----------
    gamma : float
        The minimiser of the spectral abscissa max Re λ(A_d − γC_dᵀC_d).
    abscissa : float
        The minimum (negative: −abscissa is the convergence rate).
    bounds : tuple of float
        The search interval.
    evaluations : int
        Eigenvalue computations used.
    """

    gamma: float
    abscissa: float
    bounds: tuple[float, float]
    evaluations: int


def fastest_gradient_gamma(
    model: DisturbanceModel,
    bounds: tuple[float, float] = (1e-3, 10.0),
    *,
    grid: int = 200,
    xtol: float = 1e-10,
) -> GammaOptimum:
    """The γ that minimises the spectral abscissa of A_d − γC_dᵀC_d (Section 3.7).

    The abscissa is a maximum over root-locus branches, hence non-smooth and possibly
    multimodal; a log-spaced grid over ``bounds`` locates the best cell, and a bounded
    Brent search polishes it inside the neighbouring grid points.

    For Example 3.2 (N = 4, DC) the minimiser is γ ≈ 0.6015 (abscissa −0.04287). The
    thesis's "near γ = 0.496" is read off its Table 3.1, which was computed with the
    unsquared weights |P̄1(jω_i)| (whose optimum is γ ≈ 0.461, abscissa −0.0663); with
    the correct Γ_F, γ = 0.496 gives abscissa −0.0420.

    Parameters
    ----------
    model : DisturbanceModel
    bounds : (float, float)
        The search interval 0 < γ_lo < γ_hi.
    grid : int
        Number of coarse grid points (≥ 3).
    xtol : float
        Absolute tolerance of the Brent search.

    Returns
    -------
    GammaOptimum
    """
    lo, hi = (positive("bounds[0]", bounds[0]), positive("bounds[1]", bounds[1]))
    if not lo < hi:
        raise DimensionError(f"bounds must satisfy 0 < lo < hi, got {bounds!r}.")
    if grid < 3:
        raise DimensionError(f"grid must be ≥ 3, got {grid}.")
    count = 0

    def abscissa(g: float) -> float:
        nonlocal count
        count += 1
        return float(np.max(_gradient_poles(model, g).real))

    gs = np.geomspace(lo, hi, grid)
    vals = np.array([abscissa(float(g)) for g in gs])
    k = int(np.argmin(vals))
    a, b = float(gs[max(k - 1, 0)]), float(gs[min(k + 1, grid - 1)])
    res = minimize_scalar(abscissa, bounds=(a, b), method="bounded", options={"xatol": xtol})
    best_g, best_v = float(gs[k]), float(vals[k])
    if res.success and float(res.fun) <= best_v:
        best_g, best_v = float(res.x), float(res.fun)
    if not math.isfinite(best_v):
        raise DimensionError("the spectral abscissa is not finite on the search interval.")
    return GammaOptimum(best_g, best_v, (lo, hi), count)

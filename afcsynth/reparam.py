"""The re-parameterisation of Section 3.3: M1, C_d, ψ1(t) and the equivalent disturbance θ.

For a stable plant (3.8) and a harmonic basis, the steady-state response of P1 to the
regressor is P1[φ(t)] = M1 φ(t) (eq. 3.14) with M1 of eq. (3.16); the filtered regressor
is ψ1(t) = M1 φ(t) (eq. 3.23) and, in observer coordinates, ψ1ᵀ(t)θ = C_d x_d(t) with
C_d of eq. (4.19). Lemma 3.2 turns a disturbance d entering through P2 and a reference r
into one equivalent input disturbance d1 = φᵀθ with θ = M1⁻ᵀ(M2ᵀθ_d − θ_r).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from afcsynth._checks import as_matrix, as_vector, readonly
from afcsynth.errors import AssumptionA33Error, AssumptionA34Error
from afcsynth.harmonics import HarmonicBasis
from afcsynth.plant import OutputInjection, Plant, StabilizedPlant
from afcsynth.signals import PeriodicSignal, project

if TYPE_CHECKING:
    import control

__all__ = [
    "A33_RTOL",
    "DisturbanceModel",
    "EstimatorModel",
    "harmonic_matrix",
    "harmonic_row",
    "reparameterize",
    "reparameterize_estimator",
]

A33_RTOL = 1e-10
"""Default threshold: |P1(jω_k)| ≤ A33_RTOL · max_j |P1(jω_j)| counts as a zero (A3.3)."""


def harmonic_matrix(gains: ArrayLike, basis: HarmonicBasis) -> NDArray[np.float64]:
    """M of eq. (3.16) from the complex gains P(jω) at ``basis.frequencies``.

    ``M = diag(p_0, [[p_kc, −p_ks], [p_ks, p_kc]], …)`` with p_kc + j p_ks = P(jω_k), so
    that the steady-state response of P to φ(t) is M φ(t) (eq. 3.14).

    Parameters
    ----------
    gains : array_like of complex
        P(jω_k) at ``basis.frequencies``.
    basis : HarmonicBasis
        Gives the layout (DC term first, then a cos/sin pair per harmonic).

    Returns
    -------
    ndarray
        n×n, read-only.
    """
    g = np.asarray(gains, dtype=complex)
    m = np.zeros((basis.size, basis.size))
    off = 0
    if basis.dc:
        m[0, 0] = g[0].real
        off = 1
    for i in range(len(basis.harmonics)):
        j = off + 2 * i
        pc, ps = g[off + i].real, g[off + i].imag
        m[j, j], m[j, j + 1] = pc, -ps
        m[j + 1, j], m[j + 1, j + 1] = ps, pc
    return readonly(m)


def harmonic_row(gains: ArrayLike, basis: HarmonicBasis) -> NDArray[np.float64]:
    """The row C_d = [p_0c, p_1c, p_1s, …] of eq. (4.19) from the gains at ``basis.frequencies``.

    Parameters
    ----------
    gains : array_like of complex
        P(jω_k) at ``basis.frequencies``.
    basis : HarmonicBasis
        Gives the layout of the row.

    Returns
    -------
    ndarray
        1×n, read-only.
    """
    g = np.asarray(gains, dtype=complex)
    row = np.empty((1, basis.size))
    off = 0
    if basis.dc:
        row[0, 0] = g[0].real
        off = 1
    row[0, off::2] = g[off:].real
    row[0, off + 1 :: 2] = g[off:].imag
    return readonly(row)


def rounding_floor(
    abc: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], w: float
) -> float:
    """First-order rounding error of C(jωI − A)⁻¹B computed in double precision.

    With x = (jωI − A)⁻¹B and yᴴ = C(jωI − A)⁻¹, perturbations of A, B, C of relative size
    u (the unit round-off) change the value by at most u(‖y‖‖A‖‖x‖ + ‖C‖‖x‖ + ‖y‖‖B‖) to
    first order; the order n covers the accumulation of the solve. A computed gain below
    this is indistinguishable from zero (a zero of P1 on the axis: Remark 3.1).

    Parameters
    ----------
    abc : tuple of ndarray
        (A, B, C) of the realisation the gain was computed from.
    w : float
        The frequency in rad/s.
    """
    a, b, c = abc
    m = 1j * w * np.eye(a.shape[0]) - a
    try:
        x = np.linalg.solve(m, b)
        y = np.linalg.solve(m.conj().T, c.conj().T)
    except np.linalg.LinAlgError:  # jω is an eigenvalue: nothing is resolved there
        return np.inf
    nx, ny = float(np.linalg.norm(x)), float(np.linalg.norm(y))
    size = a.shape[0] * float(np.finfo(float).eps)
    return size * (ny * float(np.linalg.norm(a, 2)) * nx + float(np.linalg.norm(c)) * nx
                   + ny * float(np.linalg.norm(b)))  # fmt: skip


def _check_nonzero(
    gains: NDArray[np.complex128],
    basis: HarmonicBasis,
    rtol: float,
    name: str,
    assumption: str,
    abc: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> None:
    mags = np.abs(gains)
    scale = float(mags.max()) if mags.size else 0.0
    for k, w, mag in zip(basis.orders, basis.frequencies, mags, strict=True):
        # a gain far below the others may be the rounding residue of an exact zero
        floor = rounding_floor(abc, w) if abc is not None and mag < 1e-6 * scale else 0.0
        if mag == 0.0 or mag <= rtol * scale or mag <= floor:
            ratio = mag / scale if scale > 0 else 0.0
            keep = [h for h in basis.orders if h != k]
            remedy = (
                "drop the DC term (dc=False)"
                if k == 0
                else f"drop harmonic {k} from the basis (harmonics={[h for h in keep if h]})"
            )
            msg = (
                f"Assumption {assumption} fails at harmonic {k} (ω = {w:.6g} rad/s): "
                f"|{name}(jω_{k})| = {mag:.3e}, {ratio:.1e} times the largest harmonic gain "
                f"(threshold {rtol:g}"
                + (f"; rounding error of its evaluation ≈ {floor:.1e}" if mag <= floor else "")
                + f"). Either {name} has a zero at or near s = ±jω_{k} or it "
                "rolls off by more than that across the harmonic set; either way this "
                f"harmonic cannot be produced at the output (Remark 3.1) and the {k}-th mode "
                f"of (A_d, C_d) is unobservable in double precision. Either {remedy}, or "
                "change the plant."
            )
            cls = AssumptionA33Error if assumption == "A3.3" else AssumptionA34Error
            raise cls(msg, harmonic=k)


@dataclass(frozen=True, eq=False)
class DisturbanceModel:
    """The re-parameterised model of a stable plant on a harmonic basis (Section 3.3, 4.2).

    Build it with :func:`reparameterize`. All arrays are read-only.

    Attributes
    ----------
    plant : Plant
        The (stable) plant, with P1 used in the regressor and P2 in Lemma 3.2.
    basis : HarmonicBasis
        Period, harmonic set and DC term.
    p1, p2 : ndarray of complex
        P1(jω_k), P2(jω_k) at ``basis.frequencies``.
    """

    plant: Plant
    basis: HarmonicBasis
    p1: NDArray[np.complex128]
    p2: NDArray[np.complex128]

    @cached_property
    def M1(self) -> NDArray[np.float64]:
        """M1 of eq. (3.16): P1[φ(t)] = M1 φ(t) in steady state."""
        return harmonic_matrix(self.p1, self.basis)

    @cached_property
    def M2(self) -> NDArray[np.float64]:
        """M2, the same matrix for P2 (proof of Lemma 3.2, eq. 3.19)."""
        return harmonic_matrix(self.p2, self.basis)

    @cached_property
    def C_d(self) -> NDArray[np.float64]:
        """C_d of eq. (4.19), a 1×n row: ψ1ᵀ(t)θ = C_d x_d(t) (eq. 4.18)."""
        return harmonic_row(self.p1, self.basis)

    @property
    def A_d(self) -> NDArray[np.float64]:
        """A_d of eq. (4.12)."""
        return self.basis.A_d

    @property
    def F_d(self) -> NDArray[np.float64]:
        """F_d of eq. (4.12)."""
        return self.basis.F_d

    @property
    def size(self) -> int:
        """Number of harmonic states n = 2N (+1)."""
        return self.basis.size

    @cached_property
    def interpolation_bound(self) -> float:
        """max_k 1/|P1(jω_k)|: no K_L can have ‖K_L‖∞ below it, since K_L(jω_k)P1(jω_k) = 1."""
        return float(np.max(1.0 / np.abs(self.p1)))

    def observer_matrices(
        self, L: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(A_L, L_d, F_d, D) of the DOB-AFC controller K_L(s) = F_d(sI − A_L)⁻¹L_d.

        A_L = A_d − L_dC_d is the error dynamics of the disturbance observer (4.22) and
        the state matrix of K_L (eq. 4.33); D = 0.

        Parameters
        ----------
        L : array_like
            The observer gain L_d, n×1 or n entries (n = :attr:`size`).

        Returns
        -------
        A_L, L_d, F_d, D : ndarray
            n×n, n×1, 1×n and 1×1 (zero), read-only.

        Raises
        ------
        DimensionError, NonFiniteError
            If ``L`` does not have n finite entries.

        Examples
        --------
        >>> from afcsynth import HarmonicBasis, Plant
        >>> model = reparameterize(Plant.from_tf(([1.0], [1.0, 1.0])), HarmonicBasis(1.0, 1))
        >>> a_l, l_d, f_d, d = model.observer_matrices([1.0, 0.0, 0.0])
        >>> bool((a_l == model.A_d - l_d @ model.C_d).all()), d.tolist()
        (True, [[0.0]])
        """
        ll = as_matrix("L", L, (self.size, 1))
        a_l = readonly(self.A_d - ll @ self.C_d)
        return a_l, ll, readonly(self.F_d), readonly(np.zeros((1, 1)))

    def K_L(self, L: ArrayLike) -> control.StateSpace:
        """K_L(s) = F_d(sI − A_d + L_dC_d)⁻¹L_d of eq. (4.33) as a ``control.StateSpace``.

        Parameters
        ----------
        L : array_like
            The observer gain L_d, n×1 or n entries.

        Returns
        -------
        control.StateSpace
            The realisation :meth:`observer_matrices` (A_d − L_dC_d, L_d, F_d, 0).
        """
        import control

        return control.ss(*self.observer_matrices(L))

    def psi1(self, t: ArrayLike) -> NDArray[np.float64]:
        """ψ1(t) = M1 φ(t) of eq. (3.23); shape ``t.shape + (n,)``.

        Parameters
        ----------
        t : array_like
            Times in seconds.
        """
        return np.asarray(self.basis.regressor(t) @ self.M1.T)

    def equivalent_theta(
        self, theta_d: ArrayLike | None = None, theta_r: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """θ = M1⁻ᵀ(M2ᵀθ_d − θ_r) of Lemma 3.2 from parameter vectors (eq. 2.4 order).

        Parameters
        ----------
        theta_d : array_like, optional
            Fourier coefficients of the disturbance d (n entries); ``None`` is zero.
        theta_r : array_like, optional
            Fourier coefficients of the reference r (n entries); ``None`` is zero.
        """
        n = self.size
        td = np.zeros(n) if theta_d is None else as_vector("theta_d", theta_d, n)
        tr = np.zeros(n) if theta_r is None else as_vector("theta_r", theta_r, n)
        return readonly(np.linalg.solve(self.M1.T, self.M2.T @ td - tr))

    def equivalent_disturbance(
        self, d: PeriodicSignal | None = None, r: PeriodicSignal | None = None
    ) -> NDArray[np.float64]:
        """θ of Lemma 3.2 for a disturbance signal ``d`` and a reference signal ``r``.

        The signals' Fourier coefficients on the basis harmonics are computed exactly
        (:func:`afcsynth.signals.project`); harmonics outside the basis are the residual
        d̃ of eq. (3.54) and do not enter θ.

        Parameters
        ----------
        d : PeriodicSignal, optional
            The disturbance entering through P2; ``None`` is zero.
        r : PeriodicSignal, optional
            The reference; ``None`` is zero.
        """
        td = None if d is None else project(d, self.basis)
        tr = None if r is None else project(r, self.basis)
        return self.equivalent_theta(td, tr)


def reparameterize(
    plant: Plant | StabilizedPlant, basis: HarmonicBasis, *, a33_rtol: float = A33_RTOL
) -> DisturbanceModel:
    """Re-parameterise a stable plant on a harmonic basis (Section 3.3).

    Parameters
    ----------
    plant : Plant or StabilizedPlant
        A stable plant; an open-loop unstable one must be stabilised first
        (:meth:`Plant.stabilize`, eqs. 3.43–3.49).
    basis : HarmonicBasis
        Period, harmonics and DC term.
    a33_rtol : float
        |P1(jω_k)| at or below ``a33_rtol`` times the largest harmonic gain counts as a
        violation of Assumption A3.3.

    Returns
    -------
    DisturbanceModel

    Raises
    ------
    UnstablePlantError
        If A has an eigenvalue with Re ≥ 0 (the message says how to stabilise it).
    AssumptionA33Error
        If P1(jω_k) = 0 or is negligible for some harmonic k; ``.harmonic`` names it.

    Examples
    --------
    >>> from afcsynth import HarmonicBasis, Plant
    >>> p = Plant.from_tf(([1, 2, -24], [1, 9, 26, 24]))
    >>> model = reparameterize(p, HarmonicBasis(10.0, 3))
    >>> [round(float(x), 4) for x in model.C_d[0]]
    [-1.0, -0.707, 0.6178, -0.167, 0.7803, 0.2046, 0.6126]
    """
    stable = plant.plant if isinstance(plant, StabilizedPlant) else plant
    stable.require_stable()
    p1 = readonly(stable.p1(basis.frequencies), complex)
    _check_nonzero(p1, basis, a33_rtol, "P1", "A3.3", (stable.A, stable.B, stable.C))
    p2 = readonly(stable.p2(basis.frequencies), complex)
    return DisturbanceModel(stable, basis, p1, p2)


@dataclass(frozen=True, eq=False)
class EstimatorModel:
    """The regressor of the adaptive disturbance estimator, eqs. (3.83)–(3.87).

    ψ2(t) = M_W2 φ(t) (eq. 3.85) is the steady-state response of W2 to φ.
    """

    injection: OutputInjection
    basis: HarmonicBasis
    w2: NDArray[np.complex128]

    @cached_property
    def M_W2(self) -> NDArray[np.float64]:
        """The harmonic matrix of W2 (eq. 3.16 applied to W2)."""
        return harmonic_matrix(self.w2, self.basis)

    def psi2(self, t: ArrayLike) -> NDArray[np.float64]:
        """ψ2(t) of eq. (3.85).

        Parameters
        ----------
        t : array_like
            Times in seconds.
        """
        return np.asarray(self.basis.regressor(t) @ self.M_W2.T)


def reparameterize_estimator(
    injection: OutputInjection, basis: HarmonicBasis, *, rtol: float = A33_RTOL
) -> EstimatorModel:
    """Regressor data of the disturbance estimator (3.87), checking Assumption A3.4.

    Parameters
    ----------
    injection : OutputInjection
        The output-injection form whose W2 (eq. 3.82) filters the regressor.
    basis : HarmonicBasis
        Period, harmonics and DC term.
    rtol : float
        |W2(jω_k)| at or below ``rtol`` times the largest harmonic gain violates A3.4.

    Returns
    -------
    EstimatorModel

    Raises
    ------
    AssumptionA34Error
        If W2(jω_k) is zero or negligible for some harmonic k.
    """
    w2 = readonly(injection.plant.p2(basis.frequencies), complex)
    _check_nonzero(w2, basis, rtol, "W2", "A3.4")
    return EstimatorModel(injection, basis, w2)

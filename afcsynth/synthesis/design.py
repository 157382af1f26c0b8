"""GainDesign: the frozen result every synthesis method returns (DOB-AFC gain L_d, eq. 4.28)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from afcsynth.certificate import Certificate, CertificateReport
from afcsynth.poles import observer_poles
from afcsynth.reparam import DisturbanceModel

__all__ = ["Diagnostics", "GainDesign", "Status", "observer_matrix"]


class Status(StrEnum):
    """Typed outcome of a synthesis; the value is the word, :attr:`advice` says what to do."""

    OPTIMAL = "optimal"
    CLOSED_FORM = "closed_form"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    INFEASIBLE = "infeasible"
    INFEASIBLE_INACCURATE = "infeasible_inaccurate"
    USER_LIMIT = "user_limit"
    SOLVER_ERROR = "solver_error"
    ILL_CONDITIONED = "ill_conditioned"
    UNCERTIFIED = "uncertified"

    @property
    def advice(self) -> str:
        """What the status means for the user."""
        return _ADVICE[self]


_ADVICE = {
    Status.OPTIMAL: "The solver reports an optimal point; the certificate decides the claim.",
    Status.CLOSED_FORM: "Computed from an exact formula, no iterative solver involved.",
    Status.OPTIMAL_INACCURATE: (
        "The solver stopped at a point of reduced accuracy; the gain is not certified. "
        "Try hinf_fast (no solver), a looser decay or bound, or check the plant's scaling."
    ),
    Status.INFEASIBLE: "The LMI is infeasible: no gain meets the request in this formulation.",
    Status.INFEASIBLE_INACCURATE: (
        "The solver suspects infeasibility but could not prove it; relax the request."
    ),
    Status.USER_LIMIT: "The solver hit an iteration or time limit; raise it or relax the request.",
    Status.SOLVER_ERROR: "The solver failed; try hinf_fast or rescale the problem.",
    Status.ILL_CONDITIONED: (
        "The Lyapunov matrix P is too ill-conditioned for L = P⁻¹Y to be trusted; "
        "back the request off (a slightly larger bound or smaller decay)."
    ),
    Status.UNCERTIFIED: "The gain was computed but its certificate did not pass the check.",
}


@dataclass(frozen=True)
class Diagnostics:
    """What the synthesis did: solver, status, time, iterations, LMI strictness."""

    status: Status
    solver: str | None = None
    solve_time: float = 0.0
    iterations: int | None = None
    strictness: float | None = None
    message: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "status": self.status.value,
            "solver": self.solver,
            "solve_time": self.solve_time,
            "iterations": self.iterations,
            "strictness": self.strictness,
            "message": self.message,
            "extra": dict(self.extra),
        }


def observer_matrix(model: DisturbanceModel, L: NDArray[np.float64]) -> NDArray[np.float64]:
    """A_d − L_d C_d, the error dynamics of the disturbance observer (4.22)."""
    return np.asarray(model.A_d - L @ model.C_d)


@dataclass(frozen=True, eq=False)
class GainDesign:
    """A DOB-AFC observer gain L_d with everything that produced and characterises it.

    Attributes
    ----------
    model : DisturbanceModel
        The re-parameterised model the gain was designed on.
    L : ndarray
        L_d, an n×1 read-only column (eq. 4.21).
    method : str
        ``place``, ``kalman``, ``gradient``, ``hinf``, ``hinf_fast``, ``refine``, …
    parameters : mapping
        The method's inputs (poles, γ, β, α, noise weights, …).
    diagnostics : Diagnostics
        Solver status, time, iterations and LMI strictness.
    certificate : Certificate or None
        Evidence for a bound on ‖K_L‖∞, where the method yields one.
    """

    model: DisturbanceModel
    L: NDArray[np.float64]
    method: str
    parameters: Mapping[str, Any]
    diagnostics: Diagnostics
    certificate: Certificate | None = None

    @cached_property
    def certificate_report(self) -> CertificateReport | None:
        """The independent check of :attr:`certificate` (None without a certificate)."""
        if self.certificate is None:
            return None
        from afcsynth.certificate import verify_certificate

        return verify_certificate(self.certificate)

    @property
    def certified(self) -> bool:
        """True only when the certificate passes the independent ``verify_certificate``."""
        report = self.certificate_report
        return bool(report is not None and report.valid)

    @property
    def A_L(self) -> NDArray[np.float64]:
        """A_d − L_d C_d."""
        return observer_matrix(self.model, self.L)

    @property
    def poles(self) -> NDArray[np.complex128]:
        """Observer (DOB-AFC closed-loop) poles λ(A_d − L_d C_d), polished on the secular
        equation (:func:`afcsynth.poles.observer_poles`)."""
        return observer_poles(self.model, self.L)

    @property
    def spectral_abscissa(self) -> float:
        """max Re λ(A_d − L_d C_d); its negative is the convergence rate."""
        return float(np.max(self.poles.real))

    @property
    def K_L(self) -> control.StateSpace:
        """K_L(s) = F_d(sI − A_d + L_d C_d)⁻¹L_d of eq. (4.33)."""
        return control.ss(self.A_L, self.L, self.model.F_d, [[0.0]])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready data: gain, poles, method, parameters, diagnostics, certificate."""
        basis = self.model.basis
        return {
            "kind": "afcsynth-design",
            "method": self.method,
            "parameters": _jsonable(self.parameters),
            "basis": {"period": basis.period, "harmonics": list(basis.harmonics), "dc": basis.dc},
            "L": self.L[:, 0].tolist(),
            "poles": [[p.real, p.imag] for p in self.poles],
            "spectral_abscissa": self.spectral_abscissa,
            "diagnostics": self.diagnostics.as_dict(),
            "certificate": None
            if self.certificate is None
            else json.loads(self.certificate.to_json()),
        }

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text (floats exact)."""
        return json.dumps(self.to_dict(), indent=1)


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, complex | np.complexfloating):
        return [float(value.real), float(value.imag)]
    if isinstance(value, np.floating | np.integer):
        return value.item()
    return value

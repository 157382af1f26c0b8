"""DiscreteGainDesign: the frozen result of a discrete synthesis, with JSON round trip.

A discrete design file has ``"kind": "afcsynth-discrete-design"``, the continuous plant,
the basis, the sampling (T_s, τ, form), the predictor gain L, diagnostics, the
certificate (or null) and the ``"controller"`` block of
:func:`afcsynth.discrete.controller_matrices` (the contract with the code generator).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth import jsonfile
from afcsynth.certificate.report import CertificateReport
from afcsynth.discrete.certificate import DiscreteCertificate, verify_discrete_certificate
from afcsynth.discrete.model import DiscreteModel, discretize
from afcsynth.errors import AfcsynthError, SpecError
from afcsynth.harmonics import HarmonicBasis
from afcsynth.plant import Plant
from afcsynth.synthesis.result import Diagnostics, _jsonable, problem_fields

__all__ = ["DISCRETE_DESIGN_KIND", "DiscreteGainDesign"]

DISCRETE_DESIGN_KIND = "afcsynth-discrete-design"
"""The ``kind`` of a discrete design's JSON."""


@dataclass(frozen=True, eq=False)
class DiscreteGainDesign:
    """A discrete DOB-AFC observer gain with what produced and characterises it.

    Attributes
    ----------
    model : DiscreteModel
        The sampled model the gain was designed on.
    L : ndarray
        The predictor-form gain L (n×1, read-only); the current form's M is A_zᵀL.
    method : str
        ``place``, ``kalman`` or ``hinf``.
    parameters : mapping
        The method's inputs.
    diagnostics : Diagnostics
        Solver, status, time and messages.
    certificate : DiscreteCertificate or None
        Evidence for ‖K_L‖∞ < γ on the unit circle and spectral radius < ρ.
    """

    model: DiscreteModel
    L: NDArray[np.float64]
    method: str
    parameters: Mapping[str, Any]
    diagnostics: Diagnostics
    certificate: DiscreteCertificate | None = None

    @cached_property
    def certificate_report(self) -> CertificateReport | None:
        """The independent check of :attr:`certificate` as the design file stores it
        (:meth:`DiscreteCertificate.stored`); None without one."""
        if self.certificate is None:
            return None
        return verify_discrete_certificate(self.certificate.stored(), gain=self.L)

    @property
    def certified(self) -> bool:
        """True only when the certificate passes :func:`verify_discrete_certificate`."""
        report = self.certificate_report
        return bool(report is not None and report.success)

    def summary(self) -> str:
        """One line: the method, and the claim certified (‖K_L‖∞ and, when stored,
        ‖W K_L‖∞ and the disk; discrete time, unit circle, the sampled plant) only when the
        certificate passes :func:`verify_discrete_certificate`; else why not."""
        m = self.model
        head = (f"discrete {self.method} ({m.form} form, T_s = {m.sample_time:g} s, delay "
                f"{m.delay:g} s), spectral radius {self.spectral_radius:.6g}")  # fmt: skip
        report = self.certificate_report
        if report is None:
            return f"{head}: no certificate (this method makes no robustness claim)"
        if report.success:
            return f"{head}: certified (discrete time): {report.claim}"
        return f"{head}: NOT certified: {report.first_failure}"

    @property
    def poles(self) -> NDArray[np.complex128]:
        """λ(A_z − LC_z), the observer poles in the z-plane."""
        return np.asarray(np.linalg.eigvals(self.A_L), dtype=complex)

    @property
    def A_L(self) -> NDArray[np.float64]:
        """A_z − LC_z."""
        return self.model.A_z - self.L @ self.model.C_z

    @property
    def spectral_radius(self) -> float:
        """max |λ(A_z − LC_z)|; the error shrinks by about this factor per sample."""
        return float(np.max(np.abs(self.poles)))

    @property
    def success(self) -> bool:
        """A Schur-stable observer, certified when it carries a certificate."""
        return self.spectral_radius < 1.0 and (self.certificate is None or self.certified)

    @property
    def K_L(self) -> object:
        """K_L(z) as a python-control ``StateSpace`` with ``dt = T_s``."""
        return self.model.K_L(self.L)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready data, with the ``controller`` block of :func:`controller_matrices`."""
        from afcsynth.discrete.observer import controller_matrices

        m = self.model
        return {
            "kind": DISCRETE_DESIGN_KIND,
            "method": self.method,
            "parameters": _jsonable(self.parameters),
            **problem_fields(m),
            "sampling": {"sample_time": m.sample_time, "delay": m.delay, "form": m.form},
            "L": self.L[:, 0].tolist(),
            "poles": [[p.real, p.imag] for p in self.poles],
            "spectral_radius": self.spectral_radius,
            "diagnostics": self.diagnostics.to_dict(),
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "controller": controller_matrices(self),
        }

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text (floats exact)."""
        from afcsynth.certificate.document import seal_document

        return seal_document(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> DiscreteGainDesign:
        """Read a design back from :meth:`to_json`; the model is rebuilt from the stored
        continuous plant, basis and sampling (so C_z and A_z are recomputed).

        Parameters
        ----------
        text : str
            The JSON text.

        Raises
        ------
        SpecError
            If the text is not a readable discrete design.
        """
        try:
            doc = jsonfile.loads(text)
        except SpecError as exc:
            raise SpecError(str(exc), "design") from exc
        if not isinstance(doc, dict) or doc.get("kind") != DISCRETE_DESIGN_KIND:
            raise SpecError(f"is not an {DISCRETE_DESIGN_KIND} file", "kind")
        from afcsynth.certificate.document import document_seal_failure

        edited = document_seal_failure(doc)
        if edited is not None:
            raise SpecError(edited, "sha256")
        try:
            model = model_from_doc(doc)
            gain = np.asarray(doc["L"], dtype=float).reshape(-1, 1)
            if gain.shape[0] != model.size:
                raise SpecError(f"has {gain.shape[0]} gains for {model.size} states", "L")
            gain.setflags(write=False)
            cert = doc.get("certificate")
            return cls(
                model=model,
                L=gain,
                method=str(doc["method"]),
                parameters=dict(doc.get("parameters") or {}),
                diagnostics=Diagnostics.from_dict(doc["diagnostics"]),
                certificate=None if cert is None else DiscreteCertificate.from_dict(cert),
            )
        except SpecError:
            raise
        except (AfcsynthError, KeyError, TypeError, ValueError, AttributeError) as exc:
            raise SpecError(f"is not a readable discrete design ({exc!r})", "design") from exc


def model_from_doc(doc: Mapping[str, Any]) -> DiscreteModel:
    """The :class:`DiscreteModel` of a design document's plant, basis and sampling.

    Parameters
    ----------
    doc : mapping
        A parsed discrete design (or certificate) document.
    """
    p = doc["plant"]
    plant = Plant(p["A"], p["B"], p["C"], G=p.get("G"), J=p.get("J"), D=p["D"])
    b = doc["basis"]
    basis = HarmonicBasis(float(b["period"]), tuple(int(k) for k in b["harmonics"]), bool(b["dc"]))
    s = doc["sampling"]
    return discretize(
        plant,
        basis,
        sample_time=float(s["sample_time"]),
        delay=float(s["delay"]),
        form=str(s["form"]),  # type: ignore[arg-type]
    )

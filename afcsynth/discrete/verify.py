"""Check a discrete design or certificate file (the ``afcsynth certify`` path; no solver)."""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np

from afcsynth import jsonfile
from afcsynth.certificate.report import CertificateReport, FailureCode, invalid, refused
from afcsynth.discrete.certificate import (
    DISCRETE_CERTIFICATE_KIND,
    DiscreteCertificate,
    verify_discrete_certificate,
)
from afcsynth.errors import SpecError
from afcsynth.lti.source import PlantSource

__all__ = ["CONTROLLER_RTOL", "is_discrete_document", "verify_discrete_file"]

DISCRETE_KINDS = ("afcsynth-discrete-design", DISCRETE_CERTIFICATE_KIND)
CONTROLLER_RTOL = 1e-9
"""Largest relative difference between a stored ``controller`` block and its recomputation
from the stored plant, sampling and gain (the expm of another machine may differ by ulps)."""


def is_discrete_document(text: str) -> bool:
    """Whether ``text`` is JSON with a discrete ``kind`` (cheap pre-check for dispatch).

    Parameters
    ----------
    text : str
        A file's content.
    """
    if '"afcsynth-discrete-' not in text:  # cheap, and never parses hostile nesting twice
        return False
    try:
        doc = jsonfile.loads(text)
    except SpecError:
        return False
    return isinstance(doc, dict) and doc.get("kind") in DISCRETE_KINDS


def _controller_mismatch(doc: dict[str, Any]) -> str | None:
    from afcsynth.discrete.observer import controller_state_space
    from afcsynth.discrete.result import DiscreteGainDesign

    stored = doc.get("controller")
    if stored is None:
        return None
    design = DiscreteGainDesign.from_json(json.dumps(doc))
    fresh = controller_state_space(design)
    for key, mat in zip(("Phi", "Gamma", "H", "J"), fresh, strict=True):
        got = np.asarray(stored[key], dtype=float)
        if got.shape != mat.shape:
            return f"controller.{key} has shape {got.shape}, expected {mat.shape}"
        scale = max(float(np.max(np.abs(mat))) if mat.size else 0.0, 1e-300)
        diff = float(np.max(np.abs(got - mat))) if mat.size else 0.0
        if diff > CONTROLLER_RTOL * scale:
            return f"controller.{key} differs from its recomputation by {diff / scale:.3g} relative"
    return None


def verify_discrete_file(text: str, *, source: PlantSource | None = None) -> CertificateReport:
    """Verify a discrete design file (its certificate, gain and controller block) or a
    discrete certificate file.

    Parameters
    ----------
    text : str
        The file's content.
    source : PlantSource, optional
        The plant as the user described it (``certify --spec`` reads it from the spec);
        default: the one stored in the certificate. The claim is about it when the proof
        also holds for it (:func:`~afcsynth.discrete.verify_discrete_certificate`).

    Raises
    ------
    SpecError
        If the text is not a discrete design or certificate at all.
    """
    start = time.perf_counter()
    try:
        doc = jsonfile.loads(text)
    except SpecError as exc:
        raise SpecError(str(exc), "certificate") from exc
    if not isinstance(doc, dict) or doc.get("kind") not in DISCRETE_KINDS:
        raise SpecError("is not a discrete afcsynth design or certificate", "certificate")
    from afcsynth.certificate.document import document_seal_failure

    edited = document_seal_failure(doc)
    if edited is not None:  # the whole-file hash of 'afcsynth design --out'
        return invalid(FailureCode.HASH_MISMATCH, edited, start)
    try:
        body = doc if doc["kind"] == DISCRETE_CERTIFICATE_KIND else doc.get("certificate")
        if body is None:
            none = f"no certificate in this design (method {doc.get('method')!r})"
            return invalid(FailureCode.NO_CERTIFICATE, none, start)
        cert = DiscreteCertificate.from_dict(body)
    except SpecError as exc:  # names the field (strict reading, afcsynth.jsonfile)
        raise SpecError(f"the discrete certificate cannot be read: {exc}", "certificate") from exc
    except (KeyError, TypeError, ValueError) as exc:
        raise SpecError(f"the discrete certificate cannot be read: {exc!r}", "certificate") from exc
    if doc["kind"] == DISCRETE_CERTIFICATE_KIND:
        return verify_discrete_certificate(cert, source=source)
    report = verify_discrete_certificate(cert, gain=doc.get("L"), source=source)
    if report.success:
        why: str | None
        try:
            why = _controller_mismatch(doc)
        except (SpecError, KeyError, TypeError, ValueError) as exc:
            why = f"controller block cannot be recomputed: {exc}"
        if why is not None:
            return refused(report, FailureCode.MALFORMED, why)
    return report

"""``afcsynth certify``: check a design or certificate file independently, and with
``--spec`` that its claim is about the spec's problem."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from afcsynth import files
from afcsynth.cli._args import EXIT_INVALID, EXIT_OK
from afcsynth.errors import SpecError


def _cmd_certify(args: argparse.Namespace) -> int:
    from afcsynth.certificate import verify_certificate_file
    from afcsynth.certificate.binding import bind_file
    from afcsynth.certificate.document import read_document
    from afcsynth.certificate.identity import certificate_identity

    text = files.read_text(args.design)
    problem = None
    if args.spec is not None:
        from afcsynth.spec import load_spec

        problem = load_spec(args.spec)
    from afcsynth.discrete.verify import is_discrete_document

    if is_discrete_document(text):
        return _certify_discrete(text, problem, args)
    try:
        if problem is not None:
            unc = problem.uncertainty
            weight, note = unc.weight, ""
            if unc.beta is None and weight is None and unc.family is not None:
                weight, note = _family_weight(problem, text)
            binding = bind_file(text, problem.model(), beta=unc.beta, weight=weight)
            doc, lines, ok = binding.to_dict(), binding.summary(), binding.success
            if note:
                doc["weight_from_family"] = note
                lines += "\n" + note
        else:
            report = verify_certificate_file(text)
            if not report.readable:
                raise SpecError(f"is not a design or certificate file: {report.first_failure}")
            doc, lines, ok = report.to_dict(), report.summary(), report.success
            cert = _certificate(read_document(text, ("afcsynth-design", "afcsynth-certificate")))
            if cert is not None:
                doc["problem"] = certificate_identity(cert)
                lines += "\n" + doc["problem"]
    except SpecError as exc:
        raise SpecError(str(exc), args.design) from exc
    if args.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(lines)
    return EXIT_OK if ok else EXIT_INVALID


def _certify_discrete(text: str, problem: Any, args: argparse.Namespace) -> int:
    """A sampled-data design or certificate: its own check, and with ``--spec`` the
    binding to the spec's sampled problem (exit 1 saying what differs)."""
    from afcsynth.certificate import verify_certificate_file

    if problem is not None and problem.sampling is not None:
        from afcsynth.discrete.verify import verify_discrete_file

        # the claim about the plant as the spec describes it (not only the stored one)
        report = verify_discrete_file(text, source=problem.stable_plant.source)
    else:
        report = verify_certificate_file(text)
    if not report.readable:
        raise SpecError(f"is not a design or certificate file: {report.first_failure}", args.design)
    doc, lines, ok = report.to_dict(), report.summary(), report.success
    if problem is not None:
        from afcsynth.cli._sampled import sampled_mismatch
        from afcsynth.discrete.result import DiscreteGainDesign

        if problem.sampling is None:
            why: str | None = "is a sampled-data design; the spec has no [sampling] table"
        else:
            try:
                why = sampled_mismatch(problem, DiscreteGainDesign.from_json(text))
            except SpecError as exc:  # a discrete certificate file has no design to bind
                why = str(exc)
        doc["bound_to_spec"] = why is None
        if why is not None:
            doc["binding_failure"] = why
            lines += f"\nnot about the spec's problem: {why}"
            ok = False
    if args.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(lines)
    return EXIT_OK if ok else EXIT_INVALID


def _family_weight(problem: Any, text: str) -> tuple[Any, str]:
    """The W of a spec whose uncertainty is a family alone, reproduced by the same fit as
    ``design`` (:mod:`afcsynth.robust.spec_weight`; the order from the design file's
    ``weight_fit``, else the spec's), and the line that says so."""
    from afcsynth.certificate.document import read_document
    from afcsynth.robust.spec_weight import family_order, family_uncertainty

    doc = read_document(text, ("afcsynth-design", "afcsynth-certificate"))
    rec = doc.get("weight_fit")
    order = rec.get("order") if isinstance(rec, dict) else None
    if order is not None and (isinstance(order, bool) or not isinstance(order, int)):
        raise SpecError(f"weight_fit.order must be a whole number, got {order!r}")
    order = family_order(problem, order)
    uset = family_uncertainty(problem, order)
    assert uset.weight is not None
    return uset.weight.to_tf(), (
        f"W reproduced from the spec's family (order {order}, the fit of 'afcsynth design'): "
        f"{uset.source}"
    )


def _certificate(doc: dict[str, Any]) -> Any:
    from afcsynth.certificate.data import Certificate

    if doc.get("kind") == "afcsynth-certificate":
        return Certificate.from_data(doc)
    data = doc.get("certificate")
    return None if data is None else Certificate.from_data(data)


def register(sub: Any) -> None:
    """Add the ``certify`` subcommand to ``sub``."""
    c = sub.add_parser("certify", help="check a design or certificate file independently")
    c.add_argument("design", help="a DESIGN.json written by 'afcsynth design' or a certificate")
    c.add_argument(
        "--spec",
        help="a spec file: also require the claim to be about its plant, basis and "
        "uncertainty (exit 1 saying what differs)",
    )
    c.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    c.set_defaults(func=_cmd_certify)

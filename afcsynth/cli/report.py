"""``afcsynth report``: one self-contained HTML page showing a design (issue 19)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from afcsynth import files
from afcsynth.cli._args import EXIT_OK, MAX_SAMPLES, samples, seed, show_progress
from afcsynth.errors import SpecError


def _cmd_report(args: argparse.Namespace) -> int:
    from afcsynth.report import build_report
    from afcsynth.spec import load_spec
    from afcsynth.synthesis import GainDesign

    inputs = [args.spec, args.design]
    files.check_output(args.out, inputs=inputs)
    problem = load_spec(args.spec)
    if problem.sampling is not None:
        return _sampled(problem, args)
    text = files.read_text(args.design)  # its error names the file already
    try:
        design = GainDesign.from_json(text, model=problem.model())
    except SpecError as exc:
        raise SpecError(str(exc), args.design) from exc
    report = build_report(
        problem,
        design,
        samples=args.samples,
        seed=args.seed,
        hz=args.hz,
        progress=show_progress(args),
    )
    files.write_text(args.out, report.html, inputs=inputs)
    cert = design.certificate_report
    rob = report.robustness
    doc = {
        "out": args.out,
        "figures": list(report.figures),
        "certified": design.certified,
        "certificate": None if cert is None else cert.summary(),
        "robust": None if rob is None else rob.success,
        "samples": None if rob is None else rob.samples,
    }
    if args.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
        return EXIT_OK
    if cert is None:
        print(f"{problem.name}: {design.method} gain, no certificate (no robustness claim)")
    elif cert.success:
        quantity = "||W K_L||inf" if "W K_L" in cert.claim else "||K_L||inf"
        print(
            f"{problem.name}: certified {quantity} < {cert.bound:.6g} for this plant "
            f"(continuous time; checked independently)"
        )
    else:
        print(f"{problem.name}: NOT certified: {cert.first_failure}")
    if rob is not None:
        print(f"robustness: {rob.converged}/{rob.samples} members converged")
    print(f"report written to {args.out} ({len(report.figures)} figures)")
    return EXIT_OK


def _sampled(problem: Any, args: argparse.Namespace) -> int:
    """The report of a discrete design on its [sampling] spec (z-plane, unit circle)."""
    from afcsynth.cli._sampled import read_sampled_design
    from afcsynth.report.sampled import build_sampled_report

    design = read_sampled_design(problem, args.design)
    report = build_sampled_report(problem, design, hz=args.hz, progress=show_progress(args))
    files.write_text(args.out, report.html, inputs=[args.spec, args.design])
    cert = design.certificate_report
    doc = {
        "out": args.out,
        "figures": list(report.figures),
        "certified": bool(cert is not None and cert.success),
        "claim": None if cert is None else cert.summary(),
        "sampled": True,
    }
    if args.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"report written to {args.out} ({len(report.figures)} figures, sampled data)")
    return EXIT_OK


def register(sub: Any) -> None:
    """Add the ``report`` subcommand to ``sub``."""
    r = sub.add_parser("report", help="write a self-contained HTML report of a design")
    r.add_argument("spec", help="a spec file (TOML) or a built-in example name")
    r.add_argument("--design", required=True, help="a DESIGN.json from 'afcsynth design'")
    r.add_argument("--out", required=True, help="the HTML file to write")
    r.add_argument(
        "--samples",
        type=samples,
        default=200,
        help=f"random uncertainty samples of the robustness section (0 to {MAX_SAMPLES})",
    )
    r.add_argument("--seed", type=seed, default=0, help="seed of the random members (≥ 0)")
    r.add_argument("--hz", action="store_true", help="frequency axes in Hz instead of rad/s")
    r.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    r.set_defaults(func=_cmd_report)

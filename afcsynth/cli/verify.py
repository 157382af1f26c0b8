"""``afcsynth verify``: Monte Carlo and worst-case robustness check of a design."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from afcsynth import files
from afcsynth.cli._args import MAX_SAMPLES, samples, seed, show_progress


def _cmd_verify(args: argparse.Namespace) -> int:
    from afcsynth.spec import load_spec

    problem = load_spec(args.spec)
    if problem.sampling is not None:
        return _cmd_sampled(args, problem)
    from afcsynth.robust import verify_command
    from afcsynth.robust.plots import plot_nyquist, plot_rms_histogram

    if args.family:
        return _cmd_family(args)
    if args.figures:
        files.check_folder(args.figures)
    report, code = verify_command(
        args.spec, args.design, samples=args.samples, seed=args.seed,
        scheduler=args.scheduler, progress=show_progress(args),
    )  # fmt: skip
    doc = report.to_dict()
    doc["problem"] = _identity(args.spec)
    if args.figures:
        Path(args.figures).mkdir(exist_ok=True)
        files.save_figure(plot_nyquist(report), Path(args.figures) / "nyquist.png")
        files.save_figure(plot_rms_histogram(report), Path(args.figures) / "tail_rms.png")
        doc["figures"] = [str(Path(args.figures) / f) for f in ("nyquist.png", "tail_rms.png")]
    if args.json:
        json.dump(doc, sys.stdout, default=float)
        sys.stdout.write("\n")
    else:
        print(report.summary())
        print(doc["problem"])
        if args.figures:
            print(f"figures written to {args.figures}")
    return code


def _identity(spec: str) -> str:
    """The one-line identity of the spec's problem (as ``design`` and ``certify`` print it)."""
    from afcsynth.certificate.identity import model_identity
    from afcsynth.spec import load_spec

    return model_identity(load_spec(spec).model())


def _cmd_sampled(args: argparse.Namespace, problem: Any) -> int:
    """A spec with ``[sampling]``: the discrete design judged on sampled uncertain plants
    (:func:`afcsynth.robust.verify_sampled.verify_sampled`)."""
    from afcsynth.cli._sampled import read_sampled_design
    from afcsynth.errors import SpecError
    from afcsynth.robust.verify_sampled import verify_sampled

    for flag, value in (("--figures", args.figures), ("--scheduler", args.scheduler)):
        if value:
            raise SpecError(f"{flag} is not available for sampled designs; drop it", flag)
    design = read_sampled_design(problem, args.design)
    unc = problem.uncertainty
    family: tuple[Any, ...] = ()
    fam = None
    if args.family:
        from afcsynth.robust.family_check import load_family

        fam = load_family(problem, args.family)
    elif unc.beta is None and unc.weight is None and unc.family is not None:
        from afcsynth.robust.family import PlantFamily

        fam = PlantFamily.from_spec(problem.stable_plant, unc.family)
    if fam is not None:
        if fam.measured:
            raise SpecError("a measured family has no models to sample; give plant members",
                            args.family or "uncertainty.family")  # fmt: skip
        family = tuple(zip(fam.names, fam.deltas(), strict=True))
    elif unc.beta is None and unc.weight is None and unc.delta is None:
        raise SpecError("has no beta, weight, delta or family; add [uncertainty] beta = ...",
                        "uncertainty")  # fmt: skip
    report = verify_sampled(
        design, problem=problem, samples=0 if fam is not None else args.samples,
        seed=args.seed, family=family, progress=show_progress(args), spec_set=fam is None,
    )  # fmt: skip
    if args.json:
        doc = report.to_dict()
        doc["problem"] = problem.name
        json.dump(doc, sys.stdout, default=float)
        sys.stdout.write("\n")
    else:
        print(report.summary())
        print(f"problem: {problem.name}")
    return report.exit_code


def _cmd_family(args: argparse.Namespace) -> int:
    from afcsynth.robust.family_check import family_command

    report, code = family_command(args.spec, args.design, args.family)
    if args.json:
        json.dump(report.to_dict(), sys.stdout, default=float)
        sys.stdout.write("\n")
    else:
        print(report.summary())
    return code


def register(sub: Any) -> None:
    """Add the ``verify`` subcommand to ``sub``."""
    v = sub.add_parser("verify", help="Monte Carlo and worst-case robustness check of a design")
    v.add_argument("spec", help="a spec file (its [uncertainty] gives beta or the weight)")
    v.add_argument("--design", required=True, help="a DESIGN.json from 'afcsynth design'")
    v.add_argument(
        "--samples",
        type=samples,
        default=1000,
        help=f"random uncertainty samples (0 to {MAX_SAMPLES})",
    )
    v.add_argument("--seed", type=seed, default=0, help="seed of the random members (≥ 0)")
    v.add_argument("--scheduler", help="a Dask scheduler address, e.g. tcp://127.0.0.1:8786")
    v.add_argument("--figures", help="write the Nyquist and tail-RMS figures to this folder")
    v.add_argument(
        "--family",
        help="judge every member of a family instead: a spec/TOML with [[uncertainty.family]] "
        "or a CSV of measured responses (judged by the small-gain test only)",
    )
    v.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    v.set_defaults(func=_cmd_verify)

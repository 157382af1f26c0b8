"""``afcsynth design``: synthesise the DOB-AFC gain L_d of a spec file."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Any

from afcsynth import files
from afcsynth.cli._args import (
    EXIT_INVALID,
    EXIT_OK,
    parse_poles,
    show_progress,
    stage_bar,
    whole,
)
from afcsynth.errors import SpecError

if TYPE_CHECKING:
    from afcsynth.spec import Problem
    from afcsynth.synthesis import GainDesign


def _spec_poles(problem: Problem) -> list[complex] | None:
    raw = problem.controller.get("poles")
    if raw is None:
        return None
    return [complex(str(p).replace("i", "j")) for p in raw]


METHOD_ALIASES = {"fast": "hinf_fast"}
"""Deprecated ``--method`` spellings and the API name each stands for."""


def _method(args: argparse.Namespace) -> str:
    """The API method name of ``--method``; a deprecated alias warns on stderr."""
    method = str(args.method)
    if method in METHOD_ALIASES:
        new = METHOD_ALIASES[method]
        print(f"afcsynth: warning: --method {method} is deprecated; use {new}", file=sys.stderr)
        return new
    return method


def _family_weight(problem: Problem, args: argparse.Namespace, method: str) -> Any:
    """The set of the W fitted to the spec's family when the design needs one, else None.

    A spec whose uncertainty is a family alone (no β, no W) and no ``--beta``: ``hinf``
    designs with the fitted W (:mod:`afcsynth.robust.spec_weight`); ``hinf_fast`` and
    ``refine`` take no weight, which is refused with the way out.
    """
    from afcsynth.robust.spec_weight import needs_family_weight

    if args.beta is not None or not needs_family_weight(problem):
        if args.weight_order is not None:
            raise SpecError(
                "--weight-order fits W from the spec's [[uncertainty.family]] and applies "
                "only without --beta, to a spec with a family and no beta or weight",
                "--weight-order",
            )
        return None
    if method == "refine" or (method == "hinf_fast" and args.decay is None):
        raise SpecError(
            f"{method} takes no weight, and this spec's uncertainty is a plant family: use "
            "--method hinf (W fitted from the family) or give --beta for the flat bound",
            "--method",
        )
    if method != "hinf":
        if args.weight_order is not None:
            raise SpecError("--weight-order applies to --method hinf only", "--weight-order")
        return None
    from afcsynth.robust.spec_weight import family_uncertainty

    return family_uncertainty(problem, args.weight_order)


def _options(
    problem: Problem, args: argparse.Namespace, method: str, fitted: Any = None
) -> dict[str, Any]:
    """The keyword options of ``synthesis.design`` for ``method`` from the flags and spec."""
    beta = args.beta if args.beta is not None else problem.uncertainty.beta
    weight = problem.uncertainty.weight
    if fitted is not None:
        weight = fitted.weight.to_tf()
    if method == "place":
        if args.poles and args.sigma is not None:
            raise SpecError("give --poles or --sigma, not both", "--sigma")
        if args.sigma is not None:  # the flag wins over the spec's poles
            return {"poles": None, "sigma": args.sigma}
        poles = parse_poles(args.poles) if args.poles else _spec_poles(problem)
        return {"poles": poles, "sigma": None}
    if method == "gradient":
        gamma = args.gamma
        if gamma is None:
            gamma = problem.controller.get("gamma", problem.controller.get("gradient_gamma"))
        if gamma is None:
            raise SpecError(
                "the gradient method needs --gamma (or controller.gamma in the spec)", "--gamma"
            )
        return {"gamma": float(gamma)}
    if method == "kalman":  # process_noise None: the rule of kalman.default_process_noise
        return {"process_noise": args.process_noise, "measurement_noise": args.measurement_noise}
    backoff = {} if args.backoff is None else {"backoff": args.backoff}
    limits = {
        name: value
        for name in ("pole_radius", "damping", "noise_gain", "gain_bound")
        if (value := getattr(args, name, None)) is not None
    }
    if limits and method == "hinf_fast":
        flags = ", ".join("--" + k.replace("_", "-") for k in limits)
        raise SpecError(f"hinf_fast takes no {flags} (closed form); use hinf or refine", flags)
    if method == "hinf":
        common = {"formulation": args.formulation, **backoff, **limits}
        if weight is not None and args.beta is None:
            return {"weight": weight, "decay": args.decay or 0.0, **common}
        if beta is None and args.decay is None:
            raise SpecError("hinf needs --beta (or uncertainty.beta) and/or --decay", "--beta")
        return {"beta": beta, "decay": args.decay, **common}
    if method == "hinf_fast":
        if weight is not None and args.beta is None:
            raise SpecError(
                "hinf_fast has no weight: its closed form does not extend to the weighted "
                "cascade (docs/synthesis.md); use --method hinf",
                "--method",
            )
        if beta is None and args.decay is None:
            raise SpecError("hinf_fast needs --beta (or uncertainty.beta) and/or --decay", "--beta")
        return {"decay": args.decay, "beta": beta, **backoff}
    if beta is None:
        raise SpecError("refine needs --beta (or uncertainty.beta in the spec)", "--beta")
    return {"beta": beta, **backoff, **limits}


def _cmd_design(args: argparse.Namespace) -> int:
    import numpy as np

    from afcsynth.certificate.document import seal_document
    from afcsynth.certificate.identity import model_identity
    from afcsynth.norms import hinf_norm
    from afcsynth.spec import load_spec
    from afcsynth.synthesis import design as synthesise

    if args.out:
        files.check_output(args.out, inputs=[args.spec])
    if args.plot:
        files.check_figure(args.plot, inputs=[args.spec])
    problem = load_spec(args.spec)
    method = _method(args)
    if problem.sampling is not None:  # a sampled-data spec: the discrete design
        from afcsynth.cli._sampled import design_sampled

        return design_sampled(problem, args, method)
    fitted = _family_weight(problem, args, method)
    options = _options(problem, args, method, fitted)
    with stage_bar("design", ("synthesis", "check"), enabled=show_progress(args)) as bar:
        bar.set_postfix_str(method)
        design: GainDesign = synthesise(problem.model(), method, **options)
        bar.update()
        bar.set_postfix_str("independent certificate check")
        report = design.certificate_report
        bar.update()
    failed = report is not None and not report.success
    if failed and not args.allow_uncertified:
        assert report is not None
        print(
            f"afcsynth: error: {method} computed a gain but its certificate failed the "
            f"independent check ({report.first_failure}); nothing written. Give "
            "--allow-uncertified to keep it marked as uncertified.",
            file=sys.stderr,
        )
        return EXIT_INVALID
    doc = design.to_dict()
    doc["spec"] = problem.source
    doc["certified"] = design.certified
    doc["uncertified"] = failed
    doc["success"] = design.success
    doc["certificate_check"] = None if report is None else report.to_dict()
    doc["hinf_norm"] = hinf_norm(design.K_L)[0]
    doc["problem"] = model_identity(design.model)
    if fitted is not None:
        from afcsynth.robust.spec_weight import family_order, fit_record

        doc["weight_fit"] = fit_record(fitted, family_order(problem, args.weight_order))
        doc["hinf_norm_weighted"] = fitted.small_gain_index(design.K_L)[0]
    if args.out:
        files.write_text(args.out, seal_document(doc) + "\n", inputs=[args.spec])
    if args.plot:
        _plot(design, problem, args)
        doc["plot"] = args.plot
    if args.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
        return EXIT_OK
    d = design.diagnostics
    print(f"{problem.name}: method {design.method} — {d.status.value}: {d.message}")
    print("L_d = [" + " ".join(f"{x:.6g}" for x in design.L[:, 0]) + "]")
    print(f"observer poles: {np.array2string(np.sort_complex(design.poles), precision=4)}")
    print(
        f"spectral abscissa {design.spectral_abscissa:.6g}; ||K_L||inf = {doc['hinf_norm']:.6g}"
        f" (interpolation bound {design.model.interpolation_bound:.6g})"
    )
    if fitted is not None:
        _print_fit(doc["weight_fit"], doc["hinf_norm_weighted"])
    if report is None:
        print("no certificate (this method makes no robustness claim)")
    elif report.success:
        print(f"certified: {report.summary().removeprefix('valid: ')}")
        print(doc["problem"])
        if fitted is not None:
            robust = "below 1" if report.bound < 1.0 else "NOT below 1"
            print(
                f"||W K_L||inf < {report.bound:.6g} is {robust}: "
                + ("robust" if report.bound < 1.0 else "no robustness claimed")
                + " for every |Delta(jw)| <= |W(jw)|, which covers every family member"
            )
    else:
        print(f"NOT certified (kept: --allow-uncertified): {report.first_failure}")
    if args.plot:
        print(f"figures written to {args.plot}")
    if args.out:
        print(f"design written to {args.out}")
    else:
        print("design not written; give --out design.json")
    return EXIT_OK


def _print_fit(rec: dict[str, Any], weighted: float) -> None:
    """What ``design`` says about a W fitted from the spec's family."""
    how = "proved at every frequency" if rec["rigorous"] else "checked at the data points"
    print(
        f"W fitted from the spec's family (no beta or weight given): order {rec['order']}, "
        f"|W|/max_i|Delta_i| median {rec['median_ratio']:.3g}, max {rec['max_ratio']:.3g} "
        f"(cover {how}); ||W K_L||inf = {weighted:.6g} for the nominal plant"
    )


def _plot(design: GainDesign, problem: Problem, args: argparse.Namespace) -> None:
    """The frequency-domain figures of ``design --plot`` in one file."""
    from afcsynth.report.figures import plot_design

    files.save_figure(plot_design(design, problem.uncertainty, hz=args.hz), args.plot)


def register(sub: Any) -> None:
    """Add the ``design`` subcommand to ``sub``."""
    d = sub.add_parser("design", help="design the DOB-AFC gain L_d for a spec file")
    d.add_argument("spec", help="a spec file (TOML) or a built-in example name")
    d.add_argument(
        "--method",
        required=True,
        choices=["place", "kalman", "gradient", "hinf", "hinf_fast", "refine", "fast"],
        help="the synthesis method (names as in afcsynth.synthesis; 'fast' is a deprecated "
        "alias of hinf_fast)",
    )
    d.add_argument(
        "--poles",
        help="comma-separated poles for place, e.g. --poles -1,-2±3j (± gives the conjugate "
        "pair) or --poles -0.63,-0.63+0.63j,-0.63-0.63j",
    )
    d.add_argument("--sigma", type=float, help="decay of the default pole rule of place")
    d.add_argument("--gamma", type=float, help="adaptation gain of the gradient method")
    d.add_argument("--beta", type=float, help="uncertainty bound: ask for ||K_L||inf < 1/beta")
    d.add_argument("--decay", type=float, help="decay rate alpha for hinf / hinf_fast")
    d.add_argument("--formulation", choices=["shifted", "unshifted"], default="shifted")
    d.add_argument(
        "--backoff",
        type=float,
        help="relative gap above the LMI infimum (default: the API's, 1e-2)",
    )
    d.add_argument(
        "--process-noise",
        type=float,
        help="Kalman process weight Q (default: q_k = (w0/|P1(jw_k)|)^2 per harmonic, "
        "afcsynth.synthesis.kalman.default_process_noise)",
    )
    d.add_argument(
        "--measurement-noise", type=float, default=1.0, help="Kalman measurement weight R"
    )
    d.add_argument(
        "--pole-radius", type=float, help="hinf/refine: every observer pole |s| < R (rad/s)"
    )
    d.add_argument(
        "--damping", type=float, help="hinf/refine: every observer pole damping ratio > Z"
    )
    d.add_argument("--noise-gain", type=float, help="hinf/refine: ||P1 K_L||inf < ETA (> 1)")
    d.add_argument("--gain-bound", type=float, help="hinf/refine: ||L_d|| < KAPPA")
    d.add_argument(
        "--weight-order",
        type=lambda text: whole(text, 8),
        metavar="N",
        help="hinf on a spec whose uncertainty is a plant family (no beta, no --beta): the "
        "order 0-8 of the W fitted to the family (default: [uncertainty] order, else 2)",
    )
    d.add_argument("--out", help="write the design and its certificate to this JSON file")
    d.add_argument(
        "--allow-uncertified",
        action="store_true",
        help="keep a gain whose certificate failed the independent check (marked "
        "'uncertified' in the file); without it that is an error (exit 1, no file)",
    )
    d.add_argument("--plot", help="draw the frequency-domain figures to this PNG/SVG/PDF file")
    d.add_argument("--hz", action="store_true", help="frequency axes in Hz instead of rad/s")
    d.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    d.set_defaults(func=_cmd_design)

"""``afcsynth study``: the trade-off and Monte Carlo studies for any spec file."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from afcsynth import files
from afcsynth.cli._args import MAX_SAMPLES, samples, seed, whole
from afcsynth.errors import SpecError

TRADEOFF_METHODS = ("hinf_fast", "hinf", "place")
"""afcsynth.robust.studies.TRADEOFF_METHODS (not imported: building the parser stays light)."""


def _bar(args: argparse.Namespace) -> Any:
    if args.json or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    bar = tqdm(file=sys.stderr, desc="designs")

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    return update


def _points(text: str) -> int:
    """--points: a whole number from 1 to 200."""
    value = whole(text, 200)
    if value < 1:
        raise argparse.ArgumentTypeError("needs at least 1 decay rate")
    return value


def _constraints(args: argparse.Namespace) -> list[tuple[str, float]]:
    """The (name, value) of every ``--pole-radius R …`` style option, in that order."""
    from afcsynth.robust.studies import CONSTRAINTS

    return [(name, v) for name in CONSTRAINTS for v in (getattr(args, name) or [])]


def _cmd_tradeoff(args: argparse.Namespace) -> int:
    import numpy as np

    from afcsynth.robust.spec_weight import family_order, fit_record, needs_family_weight
    from afcsynth.robust.studies import FLAT, WEIGHTED, plot_tradeoff, rows, tradeoff
    from afcsynth.spec import load_spec

    if args.figures:
        files.check_folder(args.figures)
    problem = load_spec(args.spec)
    if problem.sampling is not None:
        raise SpecError(
            "study tradeoff sweeps the continuous-time design; this spec has a [sampling] "
            "table (remove it, or design the sampled loop with 'afcsynth design')",
            "sampling",
        )
    beta = problem.uncertainty.beta
    model = problem.model()
    weighted, record = None, None
    if args.weight_order is not None and not needs_family_weight(problem):
        raise SpecError(
            "--weight-order fits W to the spec's [[uncertainty.family]]; this spec has "
            "none, or a beta or weight of its own",
            "--weight-order",
        )
    if needs_family_weight(problem) and not args.no_weighted:
        from afcsynth.robust.spec_weight import family_uncertainty

        order = family_order(problem, args.weight_order)
        weighted = family_uncertainty(problem, order)
        record = fit_record(weighted, order)
    from afcsynth.synthesis.regions import make_constraints

    for name, value in _constraints(args):  # what no gain can meet: refused before the sweep
        make_constraints(model, None, **{name: value})
    sigmas = list(np.geomspace(0.01, 1.0, args.points) * model.basis.fundamental)
    points = tradeoff(
        model, sigmas=sigmas, methods=args.methods, beta=beta, constraints=_constraints(args),
        weighted=weighted, progress=_bar(args),
    )  # fmt: skip
    doc: dict[str, Any] = {
        "spec": str(args.spec),
        "beta": beta,
        "quantities": {FLAT: "flat-beta designs (robust when < 1/beta)",
                       WEIGHTED: "weighted designs (robust to |Delta| <= |W| when < 1)"},
        "weight_fit": record,
        "constraints": [{"name": n, "value": v} for n, v in _constraints(args)],
        "points": rows(points),
    }  # fmt: skip
    if args.figures:
        Path(args.figures).mkdir(exist_ok=True)
        path = Path(args.figures) / "tradeoff.png"
        files.save_figure(plot_tradeoff(points, beta=beta), path)
        doc["figures"] = [str(path)]
    if args.json:
        json.dump(doc, sys.stdout, default=float)
        sys.stdout.write("\n")
        return 0
    if record is not None:
        print(f"W fitted from the spec's family: {record['source']}")
    print(f"{'curve':28s} {'sigma':>9s} {'decay':>9s} {'bounded':>12s} {'value':>9s} "
          f"{'gamma':>9s}  status")  # fmt: skip
    for p in points:
        tail = p.status if p.status != "infeasible" else f"infeasible: {p.message[:70]}"
        if p.robust is not None and p.status == "certified":
            tail += " (robust)" if p.robust else " (not robust at this beta / W)"
        print(f"{p.curve[:28]:28s} {p.sigma:9.4g} {p.decay:9.4g} {p.quantity:>12s} "
              f"{p.norm:9.5g} {p.gamma:9.5g}  {tail}")  # fmt: skip
    if args.figures:
        print(f"figures written to {args.figures}")
    return 0


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from afcsynth.cli.verify import _cmd_sampled, _cmd_verify
    from afcsynth.discrete.verify import is_discrete_document
    from afcsynth.spec import load_spec

    problem = load_spec(args.spec)
    args.family = None
    args.scheduler = None
    if problem.sampling is not None:  # the sampled loop on sampled members (as verify does)
        return _cmd_sampled(args, problem)
    if is_discrete_document(files.read_text(args.design)):
        raise SpecError(
            "a sampled-data design needs its spec's [sampling] table; give the spec it was "
            "designed from",
            str(args.design),
        )
    return _cmd_verify(args)


def register(sub: Any) -> None:
    """Add the ``study`` subcommand to ``sub``."""
    st = sub.add_parser("study", help="trade-off and Monte Carlo studies for any spec file")
    inner = st.add_subparsers(dest="study", required=True)
    t = inner.add_parser(
        "tradeoff",
        help="decay rate against the certified bound for hinf_fast, hinf, place, the "
        "constraints and the family's weight",
    )
    t.add_argument("spec", help="a spec file or a built-in example name")
    for flag, meta, text in (
        ("--pole-radius", "R", "a curve of hinf with every observer pole |s| < R (rad/s)"),
        ("--damping", "Z", "a curve of hinf with every observer pole damping ratio > Z"),
        ("--noise-gain", "ETA", "a curve of hinf with ||P1 K_L||inf < ETA (> 1)"),
        ("--gain-bound", "K", "a curve of hinf with ||L_d|| < K"),
    ):
        t.add_argument(
            flag, type=float, nargs="+", metavar=meta,
            help=text + "; one curve per value, and a refine point per value with beta",
        )  # fmt: skip
    t.add_argument(
        "--points", type=_points, default=12, metavar="N",
        help="decay rates swept, log-spaced from 0.01 to 1 times w_1 (default 12)",
    )  # fmt: skip
    t.add_argument(
        "--methods", nargs="*", choices=list(TRADEOFF_METHODS), default=list(TRADEOFF_METHODS),
        help="the unconstrained flat-beta curves (default all; none with a bare --methods)",
    )  # fmt: skip
    t.add_argument(
        "--weight-order", type=lambda text: whole(text, 8), metavar="N",
        help="order 0-8 of the W fitted to the spec's family (default: [uncertainty] order)",
    )  # fmt: skip
    t.add_argument(
        "--no-weighted", action="store_true",
        help="skip the weighted curve of a spec whose uncertainty is a family",
    )  # fmt: skip
    t.add_argument("--figures", help="write tradeoff.png to this folder")
    t.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    t.set_defaults(func=_cmd_tradeoff)
    m = inner.add_parser("montecarlo", help="Monte Carlo and worst-case check of a design")
    m.add_argument("spec", help="a spec file (its [uncertainty] gives beta, W or the family)")
    m.add_argument("--design", required=True, help="a DESIGN.json from 'afcsynth design'")
    m.add_argument(
        "--samples", type=samples, default=500, help=f"random members (0 to {MAX_SAMPLES})"
    )
    m.add_argument("--seed", type=seed, default=0, help="seed of the random members (≥ 0)")
    m.add_argument("--figures", help="write the Nyquist and tail-RMS figures to this folder")
    m.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    m.set_defaults(func=_cmd_montecarlo)

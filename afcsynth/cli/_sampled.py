"""The sampled-data branch of ``afcsynth design``: a spec with a ``[sampling]`` table."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING, Any

from afcsynth import files
from afcsynth.cli._args import EXIT_OK, parse_poles
from afcsynth.errors import SpecError

if TYPE_CHECKING:
    from afcsynth.spec import Problem


def _options(problem: Problem, args: argparse.Namespace, method: str, ts: float) -> dict[str, Any]:
    if method == "place":
        if args.poles and args.sigma is not None:
            raise SpecError("give --poles or --sigma, not both", "--sigma")
        if args.poles:  # z-plane poles, as the discrete design places them
            return {"poles": parse_poles(args.poles)}
        return {"sigma": args.sigma}
    if method == "kalman":
        return {"process_noise": args.process_noise, "measurement_noise": args.measurement_noise}
    if method == "hinf":
        beta = args.beta if args.beta is not None else problem.uncertainty.beta
        if problem.uncertainty.weight is not None and args.beta is None:
            raise SpecError(
                "the spec's weight bounds |Δ(jω)| of the continuous plant, a sampled design "
                "needs W(z) bounding |Δ(e^(jωT_s))|: give --beta, or "
                "afcsynth.discrete.dhinf(model, weight=W) with dt = T_s from Python",
                "uncertainty.weight",
            )
        radius = None if args.decay is None else math.exp(-float(args.decay) * ts)
        if beta is None and radius is None:
            raise SpecError("hinf needs --beta (or uncertainty.beta) and/or --decay", "--beta")
        backoff = {} if args.backoff is None else {"backoff": args.backoff}
        # regions: the gain bound carries over, the others are refused by dhinf by name
        regions = {
            key: getattr(args, key)
            for key in ("gain_bound", "pole_radius", "damping", "noise_gain")
            if getattr(args, key, None) is not None
        }
        return {"beta": beta, "radius": radius, **backoff, **regions}
    raise SpecError(
        f"--method {method} has no discrete-time version; for a spec with [sampling] use "
        "place, kalman or hinf",
        "--method",
    )


def sampled_model(problem: Problem) -> Any:
    """The :class:`~afcsynth.discrete.DiscreteModel` of a spec with a ``[sampling]`` table.

    Parameters
    ----------
    problem : Problem
        The spec, with ``sampling`` set.
    """
    from afcsynth.discrete import discretize

    smp = problem.sampling
    assert smp is not None
    return discretize(
        problem.stable_plant, problem.basis, sample_time=smp.period, delay=smp.delay,
        form=smp.form,  # type: ignore[arg-type]
    )  # fmt: skip


def sampled_mismatch(problem: Problem, design: Any) -> str | None:
    """What differs between a discrete design's problem and the spec's, or None.

    Bound means: the same basis, sample time, delay and observer form, and the same
    P̄1(e^{jω_kT_s}) to the bit (the sampled plant rebuilt from the spec and from the file).

    Parameters
    ----------
    problem : Problem
        The spec, with ``sampling`` set.
    design : DiscreteGainDesign
        The design read from its file.
    """
    import numpy as np

    mine, theirs = sampled_model(problem), design.model
    checks = (
        ("the period and harmonics", mine.basis == theirs.basis),
        ("the sample time", mine.sample_time == theirs.sample_time),
        ("the input delay", mine.delay == theirs.delay),
        ("the observer form", mine.form == theirs.form),
        ("P1 at the harmonics", bool(np.array_equal(mine.p1, theirs.p1))),
    )
    for what, same in checks:
        if not same:
            return (
                f"is a design for another problem: {what} in the file and in the spec are "
                "not the same"
            )
    return None


def read_sampled_design(problem: Problem, path: str) -> Any:
    """The discrete design file ``path``, refused unless it is for this spec's problem
    (:func:`sampled_mismatch`).

    Parameters
    ----------
    problem : Problem
        The spec, with ``sampling`` set.
    path : str
        The design file.
    """
    from afcsynth.discrete.result import DiscreteGainDesign

    text = files.read_text(path)  # its error names the file already
    try:
        design = DiscreteGainDesign.from_json(text)
    except SpecError as exc:
        raise SpecError(str(exc), path) from exc
    why = sampled_mismatch(problem, design)
    if why is not None:
        raise SpecError(why, path)
    return design


def design_sampled(problem: Problem, args: argparse.Namespace, method: str) -> int:
    """Design, print and optionally write the discrete DOB-AFC of a sampled spec.

    Parameters
    ----------
    problem : Problem
        The spec, with ``sampling`` set.
    args : argparse.Namespace
        The ``design`` flags.
    method : str
        The API method name.
    """
    import numpy as np

    from afcsynth.discrete import design_discrete

    smp = problem.sampling
    assert smp is not None
    model = sampled_model(problem)
    design = design_discrete(model, method, **_options(problem, args, method, smp.period))
    report = design.certificate_report
    doc = design.to_dict()
    doc["spec"] = problem.source
    doc["certified"] = design.certified
    doc["success"] = design.success
    doc["certificate_check"] = None if report is None else report.to_dict()
    from afcsynth.norms_discrete import hinf_norm_discrete

    doc["hinf_norm"] = hinf_norm_discrete(design.K_L)[0]
    if args.out:
        from afcsynth.certificate.document import seal_document

        files.write_text(args.out, seal_document(doc) + "\n", inputs=[args.spec])
    if args.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
        return EXIT_OK
    d = design.diagnostics
    print(
        f"{problem.name}: discrete {method} ({smp.form} form, T_s = {smp.period:g} s, "
        f"delay {smp.delay:g} s) — {d.status.value}: {d.message}"
    )
    print("L = [" + " ".join(f"{x:.6g}" for x in design.L[:, 0]) + "]")
    print(f"observer poles (z-plane): {np.array2string(design.poles, precision=6)}")
    print(
        f"spectral radius {design.spectral_radius:.6g}; ||K_L||inf (unit circle) = "
        f"{doc['hinf_norm']:.6g} (interpolation bound {model.interpolation_bound:.6g})"
    )
    if report is None:
        print("no certificate (this method makes no robustness claim)")
    elif report.success:
        print(f"certified (discrete time): {report.claim}")
    else:
        print(f"NOT certified: {report.first_failure}")
    if args.out:
        print(f"design written to {args.out}")
    return EXIT_OK

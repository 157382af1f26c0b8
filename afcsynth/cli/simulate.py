"""``afcsynth simulate``: simulate a spec's loop with a designed gain or its own scheme."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from afcsynth import files
from afcsynth.cli._args import EXIT_OK, show_progress, stage_bar
from afcsynth.errors import SpecError


def _cmd_simulate(args: argparse.Namespace) -> int:
    import numpy as np

    from afcsynth.simulate import simulate
    from afcsynth.simulate.plots import plot_time_response
    from afcsynth.spec import load_spec
    from afcsynth.synthesis import GainDesign

    if args.plot:
        files.check_figure(args.plot, inputs=[args.spec, *([args.design] if args.design else [])])
    problem = load_spec(args.spec)
    controller: Any = None
    if args.design is not None and problem.sampling is not None:
        from afcsynth.cli._sampled import read_sampled_design
        from afcsynth.discrete import controller_matrices

        controller = controller_matrices(read_sampled_design(problem, args.design))
    elif args.design is not None:
        text = files.read_text(args.design)  # its error names the file already
        try:
            controller = GainDesign.from_json(text, model=problem.model())
        except SpecError as exc:
            raise SpecError(str(exc), args.design) from exc
    stages = ("simulation", *(("without AFC", "figure") if args.plot else ()))
    with stage_bar("simulate", stages, enabled=show_progress(args)) as bar:
        bar.set_postfix_str("with AFC")
        result = simulate(problem, controller)
        bar.update()
        summary = result.to_dict(problem.simulation.rms_window)
        summary["spec"] = problem.source
        summary["design"] = args.design
        if args.plot:
            # the loop without AFC: the DOB-AFC with L_d = 0, whose estimate stays 0
            bar.set_postfix_str("without AFC")
            baseline = simulate(problem, np.zeros((problem.model().size, 1)))
            bar.update()
            files.save_figure(plot_time_response(result, baseline), args.plot)
            bar.update()
            summary["plot"] = args.plot
            summary["rms_e_without_afc"] = baseline.rms("e", *problem.simulation.rms_window)
    if args.json:
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        lo, hi = summary["rms_window"]
        print(
            f"{problem.name}: {summary['scheme']} ({summary['engine']} engine), "
            f"{summary['t_final']:g} s simulated in {summary['wall_time']:.3g} s"
        )
        print(f"RMS e over [{lo:g}, {hi:g}] s = {summary['rms_e']:.6g}")
        if "rms_d_error" in summary:
            print(f"RMS d1 - d1hat over [{lo:g}, {hi:g}] s = {summary['rms_d_error']:.6g}")
        if "rms_e_without_afc" in summary:
            print(f"RMS e without AFC over [{lo:g}, {hi:g}] s = {summary['rms_e_without_afc']:.6g}")
        if args.plot:
            print(f"figure written to {args.plot}")
    return EXIT_OK


def register(sub: Any) -> None:
    """Add the ``simulate`` subcommand to ``sub``."""
    sm = sub.add_parser(
        "simulate", help="simulate a spec's loop (with a designed gain, or its scheme)"
    )
    sm.add_argument("spec", help="a spec file (TOML) or a built-in example name")
    sm.add_argument("--design", help="a DESIGN.json from 'afcsynth design': simulate its DOB-AFC")
    sm.add_argument(
        "--plot",
        help="draw e, u and d1 - d1hat with and without AFC and the log envelope to this "
        "PNG/SVG/PDF file",
    )
    sm.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    sm.set_defaults(func=_cmd_simulate)

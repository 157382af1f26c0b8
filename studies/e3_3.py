"""Example 3.3: least-squares AFC (3.41)–(3.42) against a disturbance periodic in a shaft
angle of time-varying speed, α(t) = t + sin(0.5πt), with γ = 50.

The thesis prints RMS e = 0.0015 and RMS d1 − d̂1 = 0.0022 over 70–100 s; Figures 3.13
(e), 3.14 (d1 and its estimate) and 3.15 (θ̂).

Run alone: ``python studies/e3_3.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import afcsynth as afc
from afcsynth.reproduce import Row, least_squares_rows, retitle, run_standalone, save_figure
from afcsynth.simulate import plots

EXAMPLE = "3.3"


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.3 and Figures 3.13–3.15 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    res = afc.simulate(problem)
    rows = least_squares_rows(EXAMPLE, problem, res, "0.0015", "0.0022", quick=quick)
    figures = [
        (
            plots.plot_error(res),
            "fig3_13",
            "Figure 3.13: Output error e(t)",
            "Figure 3.13 — output error e(t), Example 3.3 (γ = 50).",
        ),
        (
            plots.plot_disturbance(res),
            "fig3_14",
            r"Figure 3.14: Disturbance $d_1(t)$ and estimated disturbance $\hat d_1(t)$",
            "Figure 3.14 — d1 (dotted) and its estimate (solid), Example 3.3.",
        ),
        (
            plots.plot_parameters(res),
            "fig3_15",
            r"Figure 3.15: Trajectory of the parameter estimation $\hat\theta(t)$",
            "Figure 3.15 — parameter estimate θ̂(t), true θ dotted, Example 3.3.",
        ),
    ]
    for fig, name, title, caption in figures:
        save_figure(retitle(fig, title), out_dir, name, EXAMPLE, caption, quick=quick)
    return rows


if __name__ == "__main__":
    run_standalone(run)

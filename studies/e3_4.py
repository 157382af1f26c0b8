"""Example 3.4: Example 3.3 with the adaptation gain γ = 5000.

The thesis prints RMS e = 6.1904e-5 and RMS d1 − d̂1 = 9.7019e-5 over 70–100 s (typeset
"6.1904^-5", "9.7019^-5"); Figures 3.16 (e) and 3.17 (d1 and its estimate).

Run alone: ``python studies/e3_4.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import afcsynth as afc
from afcsynth.reproduce import Row, least_squares_rows, retitle, run_standalone, save_figure
from afcsynth.simulate import plots

EXAMPLE = "3.4"


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.4 and Figures 3.16–3.17 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    res = afc.simulate(problem)
    rows = least_squares_rows(EXAMPLE, problem, res, "6.1904e-5", "9.7019e-5", quick=quick)
    fig = retitle(plots.plot_error(res), "Figure 3.16: Output error e(t)")
    save_figure(
        fig,
        out_dir,
        "fig3_16",
        EXAMPLE,
        "Figure 3.16 — output error e(t), Example 3.4 (γ = 5000).",
        quick=quick,
    )
    fig = retitle(
        plots.plot_disturbance(res),
        r"Figure 3.17: Disturbance $d_1(t)$ and estimated disturbance $\hat d_1(t)$",
    )
    save_figure(
        fig,
        out_dir,
        "fig3_17",
        EXAMPLE,
        "Figure 3.17 — d1 (dotted) and its estimate (solid), Example 3.4.",
        quick=quick,
    )
    return rows


if __name__ == "__main__":
    run_standalone(run)

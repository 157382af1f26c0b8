"""Example 3.2: gradient AFC (3.34) on a non-minimum-phase plant, d through P2 ≠ P1, and a
triangle reference.

The thesis prints RMS e = 0.0697 over 70–100 s for N = 4 and γ = 0.45; Figures 3.10
(the disturbance d), 3.11 (r and y) and 3.12 (u).

Run alone: ``python studies/e3_2.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import afcsynth as afc
from afcsynth.reproduce import (
    Row,
    gradient_rms_row,
    new_figure,
    retitle,
    run_standalone,
    save_figure,
)
from afcsynth.simulate import plots

EXAMPLE = "3.2"


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.2 and Figures 3.10–3.12 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    gamma = float(problem.controller["gamma"])
    res = afc.simulate(problem)
    rows = [gradient_rms_row(EXAMPLE, "0.0697", problem, res, gamma)]
    assert problem.disturbance is not None
    t = np.linspace(0.0, 40.0, 4001)
    fig, ax = new_figure("Figure 3.10: Periodic disturbance d(t)", "d(t)")
    ax.plot(t, problem.disturbance.value(t), color="k", lw=0.9)
    save_figure(
        fig,
        out_dir,
        "fig3_10",
        EXAMPLE,
        "Figure 3.10 — the periodic disturbance d(t) of eq. (3.39), T = 10 s.",
        quick=quick,
    )
    fig = retitle(
        plots.plot_output(res), "Figure 3.11: Trajectory of the reference signal r(t) and y(t)"
    )
    save_figure(
        fig,
        out_dir,
        "fig3_11",
        EXAMPLE,
        "Figure 3.11 — reference r(t) (dotted) and output y(t) (solid), Example 3.2.",
        quick=quick,
    )
    fig = retitle(plots.plot_control(res), "Figure 3.12: Trajectory of the control input u(t)")
    save_figure(
        fig,
        out_dir,
        "fig3_12",
        EXAMPLE,
        "Figure 3.12 — control input u(t), Example 3.2.",
        quick=quick,
    )
    return rows


if __name__ == "__main__":
    run_standalone(run)

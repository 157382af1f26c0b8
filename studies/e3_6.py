"""Example 3.6: the gradient AFC of Example 3.2 with γ = 0.15 on the true plant
P1 = P̄1 + Δ, Δ = −0.5/(s + 1)·P̄1.

The thesis shows Figure 3.24 (r and y under the uncertainty) and states that the loop
is stable and tracks; the robust-stability number ‖K_γ‖∞ = 1.9531 < 2 is in
``e3_6_robust_gain.py``.

Run alone: ``python studies/e3_6.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import afcsynth as afc
from afcsynth import analysis, synthesis
from afcsynth.reproduce import Row, claim, not_printed, retitle, run_standalone, save_figure
from afcsynth.simulate import plots

EXAMPLE = "3.6"


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.6 and Figure 3.24 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    model = problem.model()
    gamma = float(problem.controller["gamma"])
    assert problem.uncertainty.delta is not None
    loop = analysis.error_map(model, synthesis.gradient(model, gamma).L, problem.uncertainty.delta)
    abscissa = float(np.max(loop.poles.real))
    res = afc.simulate(problem)
    t0, t1 = problem.simulation.rms_window
    rows = [
        claim(
            EXAMPLE,
            "closed loop with Δ (Theorem 3.7)",
            "stable",
            f"stable, max Re λ = {abscissa:.4f}" if loop.internally_stable else "unstable",
            loop.internally_stable,
            note=(
                "Eigenvalues of the loop assembled from its blocks (true plant P̄1 + Δ, the "
                "observer form of the gradient law with L_d = γC_dᵀ), analysis.error_map."
            ),
        ),
        not_printed(
            EXAMPLE,
            f"RMS e, {t0:g}–{t1:g} s, with Δ",
            f"{res.rms('e', t0, t1):.4f}",
            f"For reference (Example 3.2 without Δ and with γ = 0.45 prints 0.0697). Slow "
            f"convergence, as the thesis remarks: max Re λ = {abscissa:.4f}.",
        ),
    ]
    fig = retitle(
        plots.plot_output(res),
        "Figure 3.24: Trajectory of r(t) and y(t) under model with uncertainty",
    )
    save_figure(
        fig,
        out_dir,
        "fig3_24",
        EXAMPLE,
        "Figure 3.24 — reference r(t) (dotted) and output y(t) (solid) on the true plant "
        "P̄1 + Δ, γ = 0.15, Example 3.6.",
        quick=quick,
    )
    return rows


if __name__ == "__main__":
    run_standalone(run)

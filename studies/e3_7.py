"""Example 3.7: the adaptive disturbance estimator (3.87) on a stable plant with u = 0 and
F = 0 (so W3 = 0), regressor [1, cos 0.4πt, sin 0.4πt, cos πt, sin πt], γ = 30.

The thesis prints RMS d − d̂ = 1.9615e-8 over 700–1000 s; Figures 3.26 (the true
disturbance) and 3.27 (|d − d̂| on log–log axes).

Run alone: ``python studies/e3_7.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import afcsynth as afc
from afcsynth import synthesis
from afcsynth.reproduce import (
    Row,
    estimation_rms,
    integrator_noise_row,
    new_figure,
    run_standalone,
    save_figure,
    try_simulate,
)

EXAMPLE = "3.7"


def slowest_estimator_pole(problem: afc.Problem, gamma: float) -> float:
    """max Re λ(A_d − γC_WᵀC_W): the estimator's error dynamics (3.89) in the coordinates
    x̂_d = Φθ̂_d, with C_W the row (4.19) of W2 (Section 4.3 with P1 replaced by W2)."""
    assert problem.injection is not None
    w = problem.injection.plant
    model = afc.reparameterize(afc.Plant(w.A, w.G, w.C), problem.basis)
    return synthesis.gradient(model, gamma).spectral_abscissa


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.7 and Figures 3.26–3.27 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    t0, t1 = problem.simulation.rms_window
    gamma = float(problem.controller["gamma"])
    sigma = slowest_estimator_pole(problem, gamma)
    rows = [
        integrator_noise_row(
            EXAMPLE,
            f"RMS d − d̂, {t0:g}–{t1:g} s",
            "1.9615e-8",
            problem,
            None,
            lambda res: estimation_rms(res, t0, t1)[0],
            quick=quick,
            note=(
                "d is in the model span, so this is pure transient: the slowest pole of the "
                f"estimator's error dynamics is {sigma:.5f} (envelope "
                f"e^{{{sigma:.4f}·{t0:g}}} = {np.exp(sigma * t0):.1e}); the value depends on "
                "initial states the thesis does not state (x(0) = [1 1 1]ᵀ is given; θ̂(0) = 0 "
                "and filters at rest are assumed)."
            ),
        )
    ]
    assert problem.disturbance is not None
    t = np.linspace(0.0, 20.0, 2001)
    fig, ax = new_figure("Figure 3.26: Time history of the true disturbance d(t)", "d(t)")
    ax.plot(t, problem.disturbance.value(t), color="k", lw=0.9)
    save_figure(
        fig,
        out_dir,
        "fig3_26",
        EXAMPLE,
        "Figure 3.26 — the true disturbance d(t) = 2 + 3cos(0.4πt) + sin(πt), Example 3.7.",
        quick=quick,
    )
    res, _ = try_simulate(problem)
    if res is not None:
        err = np.abs(res.d - res.d_hat)
        keep = (res.t > 0) & (err > 0)
        fig, ax = new_figure(
            r"Figure 3.27: Disturbance estimation error $|d(t) - \hat d(t)|$",
            r"$|d - \hat d|$",
        )
        ax.loglog(res.t[keep], err[keep], color="k", lw=0.8)
        save_figure(
            fig,
            out_dir,
            "fig3_27",
            EXAMPLE,
            "Figure 3.27 — |d(t) − d̂(t)| on log–log axes, Example 3.7.",
            quick=quick,
        )
    return rows


if __name__ == "__main__":
    run_standalone(run)

"""Example 4.3: DOB-AFC by eigenvalue assignment against the gradient AFC with γ = 0.496.

The thesis prints C_d of eq. (4.19) for N = 3, the gradient gain L_d = γC_dᵀ and its
poles (Case 1), the placed gain L_d and its poles (Case 2), and RMS e over 70–100 s
(1.9017e-9 with placement, 0.0020 with the gradient AFC); Figures 4.10 (e of both) and
4.11 (d1 and both estimates).

Run alone: ``python studies/e4_3.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import afcsynth as afc
from afcsynth import synthesis
from afcsynth.reproduce import (
    Printed,
    Row,
    compare,
    exact,
    integrator_noise_row,
    retitle,
    run_standalone,
    save_figure,
)
from afcsynth.simulate import plots

EXAMPLE = "4.3"
C_D = ["-1.0000", "-0.7070", "0.6178", "-0.1670", "0.7803", "0.2046", "0.6126"]
L_GRADIENT = ["-0.4960", "-0.3507", "0.3064", "-0.0828", "0.3870", "0.1015", "0.3039"]
POLES_GRADIENT = [
    "-0.9619",
    "-0.0579+1.8307j",
    "-0.0579-1.8307j",
    "-0.1012+0.4884j",
    "-0.1012-0.4884j",
    "-0.0880+1.1666j",
    "-0.0880-1.1666j",
]
L_PLACE = ["-1.7453", "-3.5941", "0.5483", "-3.8680", "0.5144", "-3.3161", "-0.9722"]
GAMMA = 0.496


def _placed_poles(w: float) -> list[Printed]:
    names = ["-ω", "-ω+jω", "-ω-jω", "-ω+j2ω", "-ω-j2ω", "-ω+j3ω", "-ω-j3ω"]
    values = [complex(-w, 0.0)] + [complex(-w, s * k * w) for k in (1, 2, 3) for s in (1, -1)]
    return [exact(v, n) for v, n in zip(values, names, strict=True)]


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 4.3 and Figures 4.10–4.11 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    model = problem.model()
    w1 = problem.basis.fundamental
    t0, t1 = problem.simulation.rms_window
    rows = [
        compare(EXAMPLE, "C_d (4.19), N = 3", C_D, model.C_d[0]),
    ]
    grad = synthesis.gradient(model, GAMMA)
    rows += [
        compare(EXAMPLE, "Case 1: L_d = γC_dᵀ, γ = 0.496", L_GRADIENT, grad.L[:, 0]),
        compare(EXAMPLE, "Case 1: λ(A_d − L_dC_d)", POLES_GRADIENT, grad.poles, as_set=True),
    ]
    poles = [complex(x) for x in problem.controller["poles"]]
    placed = synthesis.place(model, poles)
    rows += [
        compare(EXAMPLE, "Case 2: L_d by eigenvalue assignment", L_PLACE, placed.L[:, 0]),
        compare(
            EXAMPLE,
            "Case 2: λ(A_d − L_dC_d), ω = 2π/10",
            _placed_poles(w1),
            placed.poles,
            as_set=True,
        ),
    ]

    def rms_e(res: afc.SimResult) -> float:
        return res.rms("e", t0, t1)

    rows.append(
        integrator_noise_row(
            EXAMPLE,
            f"Case 2 (DOB-AFC): RMS e, {t0:g}–{t1:g} s",
            "1.9017e-9",
            problem,
            placed,
            rms_e,
            quick=quick,
        )
    )
    res_place = afc.simulate(problem, placed)
    res_grad = afc.simulate(problem, grad)
    # the same gain as the time-varying gradient block (3.34) on the ODE engine
    as_gradient = dataclasses.replace(
        problem, controller={"scheme": "gradient", "gamma": GAMMA, "regressor": "steady_state"}
    )
    res_ode = afc.simulate(as_gradient)
    filtered = dataclasses.replace(
        as_gradient, controller={**as_gradient.controller, "regressor": "filtered"}
    )
    v_exact, v_ode = rms_e(res_grad), rms_e(res_ode)
    v_filtered = rms_e(afc.simulate(filtered))
    envelope = float(np.exp(grad.spectral_abscissa * t0))
    agree = abs(v_exact - v_ode) <= 1e-6 * v_exact
    rows.append(
        compare(
            EXAMPLE,
            f"Case 1 (gradient AFC): RMS e, {t0:g}–{t1:g} s",
            "0.0020",
            v_exact,
            confirmed=agree,
            note=(
                f"Two engines agree: the exact engine with L_d = γC_dᵀ gives {v_exact:.6g}, "
                f"the time-varying gradient block (3.34) on the ODE engine {v_ode:.6g}. The "
                "disturbance is in the model span, so this RMS is pure transient: the "
                f"slowest pole is {grad.spectral_abscissa:.4f} (envelope "
                f"e^{{{grad.spectral_abscissa:.4f}·{t0:g}}} = {envelope:.3f}), and the value "
                "depends on initial conditions the thesis does not state (θ̂(0) = 0 and a "
                "plant at rest are assumed). Filtering φ through P̄1 from rest instead of "
                f"ψ1 = M1φ gives {v_filtered:.4g}; neither gives the printed 0.0020."
            ),
        )
    )
    labels = ["DOB-AFC (eigenvalue assignment)", f"gradient AFC (γ = {GAMMA:g})"]
    fig = retitle(
        plots.plot_error([res_place, res_grad], labels),
        "Figure 4.10: Output error e(t): DOB-AFC solid, gradient AFC dashed",
    )
    save_figure(
        fig,
        out_dir,
        "fig4_10",
        EXAMPLE,
        "Figure 4.10 — output error e(t) of the DOB-AFC (solid) and the gradient AFC "
        "(dashed), Example 4.3.",
        quick=quick,
    )
    fig = retitle(
        plots.plot_disturbance([res_place, res_grad], labels),
        "Figure 4.11: Trajectory of the periodic disturbance d1",
    )
    save_figure(
        fig,
        out_dir,
        "fig4_11",
        EXAMPLE,
        "Figure 4.11 — d1 (dotted) with the DOB-AFC (solid) and gradient AFC (dashed) "
        "estimates, Example 4.3.",
        quick=quick,
    )
    return rows


if __name__ == "__main__":
    run_standalone(run)

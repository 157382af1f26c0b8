"""Example 4.2: the unknown-input disturbance observer (4.13)–(4.14) on a non-minimum-phase
plant.

The thesis prints the augmented gain L (plant states first, then the 2N + 1 disturbance
states), the poles it assigns to (4.14) — written λ(A_d − L_dC_d) in the thesis, though
they are the eigenvalues of the augmented matrix (4.14) — and RMS e = 4.1609e-9 over
70–100 s; Figures 4.7 (e) and 4.8 (d1 and its estimate).

Run alone: ``python studies/e4_2.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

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
    try_simulate,
)
from afcsynth.simulate import plots

EXAMPLE = "4.2"
L_AUG = [
    "4.3982",
    "60.3980",
    "216.5932",
    "-1.7453",
    "-3.5941",
    "0.5483",
    "-3.8680",
    "0.5144",
    "-3.3161",
    "-0.9722",
]


def _poles(w: float) -> list[Printed]:
    names = ["-2", "-3", "-4", "-ω", "-ω+jω", "-ω-jω", "-ω+j2ω", "-ω-j2ω", "-ω+j3ω", "-ω-j3ω"]
    values = [complex(-2), complex(-3), complex(-4), complex(-w)]
    values += [complex(-w, s * k * w) for k in (1, 2, 3) for s in (1, -1)]
    return [exact(v, n) for v, n in zip(values, names, strict=True)]


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 4.2 and Figures 4.7–4.8 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    model = problem.model()
    t0, t1 = problem.simulation.rms_window
    design = synthesis.uido(model, [complex(x) for x in problem.controller["poles"]])
    rows = [
        compare(
            EXAMPLE,
            "augmented observer gain L (4.13)",
            L_AUG,
            design.L[:, 0],
            note=(
                "Plant states in afcsynth's observer canonical form (Plant.from_tf), which "
                "reproduces the printed gain (the plant part depends on the state coordinates). "
                "Its disturbance part equals the DOB-AFC gain of Example 4.3, Case 2."
            ),
        ),
        compare(
            EXAMPLE,
            "poles of (4.14), ω = 2π/10",
            _poles(problem.basis.fundamental),
            design.poles,
            as_set=True,
        ),
        integrator_noise_row(
            EXAMPLE,
            f"RMS e, {t0:g}–{t1:g} s",
            "4.1609e-9",
            problem,
            None,
            lambda res: res.rms("e", t0, t1),
            quick=quick,
        ),
    ]
    res, _ = try_simulate(problem)
    if res is not None:
        fig = retitle(plots.plot_error(res), "Figure 4.7: Output error e(t)")
        save_figure(
            fig,
            out_dir,
            "fig4_07",
            EXAMPLE,
            "Figure 4.7 — output error e(t), Example 4.2.",
            quick=quick,
        )
        fig = retitle(
            plots.plot_disturbance(res), "Figure 4.8: Trajectory of the periodic disturbance d1"
        )
        save_figure(
            fig,
            out_dir,
            "fig4_08",
            EXAMPLE,
            "Figure 4.8 — d1 (dotted) and its estimate (solid), Example 4.2.",
            quick=quick,
        )
    return rows


if __name__ == "__main__":
    run_standalone(run)

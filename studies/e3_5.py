"""Example 3.5: gradient AFC on an open-loop unstable, non-minimum-phase plant stabilised by
observer-based state feedback (3.43)–(3.49).

The thesis prints the input–output description y = (s − 5)/((s + 1)(s + 2)(s − 0.1)) u +
(s − 2)/(…) d, the gains L = [3.1 9.3 6.2]ᵀ (λ(A − LC) = {−1, −2, −3}) and
K = [0.8855 −1.1449 −1.4490] (λ(A − BK) = {−2, −3, −4}), and RMS e = 0.0680 over
70–100 s for N = 4, γ = 5; Figures 3.18 (r and y) and 3.19 (u).

Run alone: ``python studies/e3_5.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import afcsynth as afc
from afcsynth.reproduce import (
    Row,
    compare,
    exact,
    gradient_rms_row,
    new_figure,
    retitle,
    run_standalone,
    save_figure,
    transfer_row,
)
from afcsynth.simulate import plots

EXAMPLE = "3.5"
K_PRINTED = ["0.8855", "-1.1449", "-1.4490"]


def transfer_rows(example: str, plant: afc.Plant, u_zero: float, d_zero: float) -> list[Row]:
    """y = (s − u_zero)/((s + 1)(s + 2)(s − 0.1)) u + (s − d_zero)/(…) d, as printed.

    Shared with Example 3.8 (same A, C, G; B differs in sign).
    """
    poles = [exact(-1.0, "-1"), exact(-2.0, "-2"), exact(0.1, "0.1")]
    return [
        transfer_row(example, f"{name}: zero, poles, gain", sys_, [exact(z, f"{z:g}")], poles)
        for name, sys_, z in (("P1 (u → y)", plant.P1, u_zero), ("P2 (d → y)", plant.P2, d_zero))
    ]


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.5 and Figures 3.18–3.19 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    plant, stab = problem.plant, problem.stabilized
    assert stab is not None
    rows = transfer_rows(EXAMPLE, plant, 5.0, 2.0)
    designed = plant.stabilize(state_poles=[-2.0, -3.0, -4.0], L=stab.L)
    rows += [
        compare(
            EXAMPLE,
            "K with λ(A − BK) = {−2, −3, −4}",
            K_PRINTED,
            designed.K[0],
            note="afcsynth places the poles (Plant.stabilize); the spec uses the printed K.",
        ),
        compare(
            EXAMPLE,
            "λ(A − LC), L = [3.1 9.3 6.2]ᵀ",
            [exact(-1.0, "-1"), exact(-2.0, "-2"), exact(-3.0, "-3")],
            stab.observer_poles,
            as_set=True,
        ),
    ]
    gamma = float(problem.controller["gamma"])
    res = afc.simulate(problem)
    rows.append(gradient_rms_row(EXAMPLE, "0.0680", problem, res, gamma))
    fig = retitle(
        plots.plot_output(res), "Figure 3.18: Trajectory of the reference r(t) and output y(t)"
    )
    save_figure(
        fig,
        out_dir,
        "fig3_18",
        EXAMPLE,
        "Figure 3.18 — reference r(t) (dotted) and output y(t) (solid), Example 3.5.",
        quick=quick,
    )
    # the simulated input of a stabilised loop is v (3.43); the plant input is v − Kx̂,
    # with the loop states (x, x̃) and x̂ = x − x̃
    n = plant.order
    x, x_err = res.plant_state[:, :n], res.plant_state[:, n : 2 * n]
    u = res.u - (x - x_err) @ stab.K[0]
    fig, ax = new_figure("Figure 3.19: Trajectory of the control input u(t)", "u(t)")
    ax.plot(res.t, u, color="k", lw=0.9, label=r"$u = v - K\hat{x}$")
    ax.plot(res.t, res.u, color="k", lw=0.7, linestyle="--", label="AFC part v")
    ax.legend(fontsize="small")
    save_figure(
        fig,
        out_dir,
        "fig3_19",
        EXAMPLE,
        "Figure 3.19 — plant input u(t) = v(t) − Kx̂(t) (solid) and its AFC part v (dashed), "
        "Example 3.5.",
        quick=quick,
    )
    return rows


if __name__ == "__main__":
    run_standalone(run)

"""Example 3.8: the adaptive disturbance estimator (3.87) and the robust state observer
(3.90) on an open-loop unstable plant with u = 0.

The thesis prints the input–output description y = (s + 5)/((s + 1)(s + 2)(s − 0.1)) u +
(s − 2)/(…) d, F = [3.1 9.3 6.2]ᵀ with λ(A − FC) = {−1, −2, −3}, and over 70–100 s
RMS d − d̂ = 0.0358 and RMS ‖x − x̂‖ = 0.0440 (N = 4, γ = 3, L = F); Figures 3.28 (x),
3.29 (d and d̂) and 3.30 (‖x − x̂‖).

Run alone: ``python studies/e3_8.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import afcsynth as afc
from afcsynth import analysis, synthesis
from afcsynth.reproduce import (
    CLOSE_RTOL,
    Row,
    compare,
    estimation_rms,
    exact,
    new_figure,
    not_available,
    run_standalone,
    save_figure,
    transfer_row,
    try_simulate,
)

EXAMPLE = "3.8"


def steady_state_errors(
    problem: afc.Problem, gamma: float, harmonics: int = 4000
) -> tuple[float, float, float, float]:
    """Periodic steady state of d − d̂ and ‖x − x̂‖ from Fourier series, the smallest gain
    |1 − K_W W2| on the harmonics outside the basis, and the slowest estimator pole.

    In the coordinates x̂_d = Φθ̂_d the estimator is LTI: d̂ = K_W W2 d with
    K_W = F_d(sI − A_d + γC_WᵀC_W)⁻¹γC_Wᵀ (eq. 4.33 with P1 replaced by W2), so harmonic
    k of d − d̂ is (1 − K_W W2)(jω_k) d_k; the observer error of (3.90) obeys
    x̃' = (A − LC)x̃ + (G − LJ)(d − d̂).
    """
    assert problem.injection is not None and problem.disturbance is not None
    w = problem.injection.plant
    model = afc.reparameterize(afc.Plant(w.A, w.G, w.C), problem.basis)
    design = synthesis.gradient(model, gamma)
    k_w = analysis.K_L(model, design.L)
    k = np.arange(1, harmonics + 1)
    om = k * problem.basis.fundamental
    e_d = (1.0 - analysis.frequency_response(k_w, om) * model.plant.p1(om)) * (
        problem.disturbance.fourier(k)
    )
    p = problem.plant
    ll = np.asarray(problem.controller["observer_L"], dtype=float).reshape(-1, 1)
    a_l, g_l = p.A - ll @ p.C, p.G - ll * p.J
    x_k = (
        np.array([np.linalg.solve(1j * wk * np.eye(p.order) - a_l, g_l[:, 0]) for wk in om])
        * e_d[:, None]
    )
    outside = ~np.isin(k, np.asarray(problem.basis.harmonics))
    gain = np.abs(1.0 - analysis.frequency_response(k_w, om) * model.plant.p1(om))[outside]
    rms_d = float(np.sqrt(np.sum(np.abs(e_d) ** 2) / 2.0))
    rms_x = float(np.sqrt(np.sum(np.abs(x_k) ** 2) / 2.0))
    return rms_d, rms_x, float(gain.min()), design.spectral_abscissa


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.8 and Figures 3.28–3.30 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    assert problem.injection is not None
    plant = problem.plant
    t0, t1 = problem.simulation.rms_window
    gamma = float(problem.controller["gamma"])
    poles = [exact(-1.0, "-1"), exact(-2.0, "-2"), exact(0.1, "0.1")]
    rows = [
        transfer_row(
            EXAMPLE, "P1 (u → y): zero, poles, gain", plant.P1, [exact(-5.0, "-5")], poles
        ),
        transfer_row(EXAMPLE, "P2 (d → y): zero, poles, gain", plant.P2, [exact(2.0, "2")], poles),
        compare(
            EXAMPLE,
            "λ(A − FC), F = [3.1 9.3 6.2]ᵀ",
            [exact(-1.0, "-1"), exact(-2.0, "-2"), exact(-3.0, "-3")],
            np.linalg.eigvals(problem.injection.plant.A),
            as_set=True,
        ),
    ]
    res, why = try_simulate(problem)
    if res is None:
        rows += [
            not_available(EXAMPLE, f"RMS d − d̂, {t0:g}–{t1:g} s", "0.0358", why),
            not_available(EXAMPLE, f"RMS ‖x − x̂‖, {t0:g}–{t1:g} s", "0.0440", why),
        ]
        return rows
    rms_d, rms_x = estimation_rms(res, t0, t1)
    ss_d, ss_x, min_gain, sigma = steady_state_errors(problem, gamma)
    # the plant is unstable (u = 0) and its states grow like e^{0.1t}: beyond ~200 s no
    # engine resolves d − d̂ against them, so the approach to the steady state is shown at
    # 170–200 s
    late, _ = try_simulate(problem, t_final=200.0)
    assert late is not None
    late_d, late_x = estimation_rms(late, 170.0, 200.0)
    if quick:
        ode_d, ode_x = None, None
    else:
        ode, _ = try_simulate(problem, engine="ode", rtol=1e-10, atol=1e-13)
        assert ode is not None
        ode_d, ode_x = estimation_rms(ode, t0, t1)
    n_basis = max(problem.basis.harmonics)
    for quantity, thesis, value, ss, late_v, ode_v in (
        (f"RMS d − d̂, {t0:g}–{t1:g} s", "0.0358", rms_d, ss_d, late_d, ode_d),
        (f"RMS ‖x − x̂‖, {t0:g}–{t1:g} s", "0.0440", rms_x, ss_x, late_x, ode_x),
    ):
        if value is None or late_v is None:
            rows.append(
                not_available(EXAMPLE, quantity, thesis, "afcsynth reports no state error.")
            )
            continue
        floor = ss * min_gain
        explained = floor > float(thesis) * (1.0 + CLOSE_RTOL)
        confirm = (
            f"{res.engine} engine {value:.6g}, ODE engine at rtol 1e-10 {ode_v:.6g}. "
            if ode_v is not None
            else f"{res.engine} engine. "
        )
        tail = (
            f"That steady state consists of the harmonics of d above N = {n_basis}, which the "
            f"estimator passes with |1 − K_W W2| ≥ {min_gain:.4f}; over whole periods they are "
            "orthogonal to the modelled harmonics where the transient lives, so no window of "
            f"this loop gets much below {floor:.4f}, above the printed {thesis}."
            if explained
            else f"The printed {thesis} lies between the steady state and afcsynth's "
            "transient-laden 70–100 s value; it depends on initial states the thesis does not "
            "state (x(0) = [1 1 1]ᵀ is given; x̂(0) = 0, θ̂(0) = 0 and filters at rest are "
            "assumed)."
        )
        rows.append(
            compare(
                EXAMPLE,
                quantity,
                thesis,
                value,
                explained=explained,
                confirmed=ode_v is not None and abs(ode_v - value) <= 1e-4 * value,
                note=(
                    confirm
                    + f"The Fourier series of the LTI-equivalent estimator gives the periodic "
                    f"steady state {ss:.4f}, which the loop approaches slowly ({late_v:.4f} over "
                    f"170–200 s; the slowest estimator pole is {sigma:.4f}), so the 70–100 s value "
                    "still carries transient. " + tail
                ),
            )
        )
    n = plant.order
    fig, ax = new_figure("Figure 3.28: Time histories of the state x(t) (u = 0)", "x(t)")
    for j, style in zip(range(n), ("-", "--", "-."), strict=False):
        ax.plot(
            res.t, res.plant_state[:, j], color="k", linestyle=style, lw=0.9, label=f"$x_{j + 1}$"
        )
    ax.legend(fontsize="small")
    save_figure(
        fig,
        out_dir,
        "fig3_28",
        EXAMPLE,
        "Figure 3.28 — the states of the unstable plant with u = 0, Example 3.8.",
        quick=quick,
    )
    fig, ax = new_figure(
        r"Figure 3.29: Trajectory of the disturbance d(t) and the estimate $\hat d(t)$", ""
    )
    ax.plot(res.t, res.d, color="k", linestyle=":", lw=1.2, label="d(t)")
    ax.plot(res.t, res.d_hat, color="k", lw=0.9, label=r"$\hat d(t)$")
    ax.legend(fontsize="small")
    save_figure(
        fig,
        out_dir,
        "fig3_29",
        EXAMPLE,
        "Figure 3.29 — d(t) (dotted) and its estimate d̂(t) (solid), Example 3.8.",
        quick=quick,
    )
    estimate = getattr(res.controller, "state_estimate", None)
    if estimate is not None:
        err = np.linalg.norm(res.plant_state[:, :n] - estimate(res.controller_state), axis=1)
        fig, ax = new_figure(
            r"Figure 3.30: Norm of the state estimation error $\|x(t) - \hat x(t)\|$",
            r"$\|x - \hat x\|$",
        )
        ax.plot(res.t, err, color="k", lw=0.9)
        save_figure(
            fig,
            out_dir,
            "fig3_30",
            EXAMPLE,
            "Figure 3.30 — ‖x(t) − x̂(t)‖ of the robust observer (3.90), Example 3.8.",
            quick=quick,
        )
    return rows


if __name__ == "__main__":
    run_standalone(run)

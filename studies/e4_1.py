"""Example 4.1: the conventional disturbance observer with the Q-filter 8/(s + 8) (4.1).

The thesis prints no numbers: Figures 4.2–4.5 show e and d1 with its estimate for a
disturbance of low harmonics (Case 1) and one with an added 3 sin(15t) (Case 2), and it
concludes that the DOB only attenuates a periodic disturbance, the more poorly the higher
its frequencies. With the exact model the estimate is d̂1 = Q d1, so in steady state
e = P1(1 − Q)d1 and d1 − d̂1 = (1 − Q)d1 harmonic by harmonic; that is the independent
check of the simulation here.

Run alone: ``python studies/e4_1.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np

import afcsynth as afc
from afcsynth.reproduce import (
    Row,
    claim,
    not_available,
    retitle,
    run_standalone,
    save_figure,
    try_simulate,
)
from afcsynth.simulate import plots

EXAMPLE = "4.1"
CASES = (("4.1_case1", "Case 1", (2, 3)), ("4.1_case2", "Case 2", (4, 5)))
"""Spec, case, and the numbers of the thesis's figures of e and of d1 (Figures 4.2–4.5)."""


def dob_steady_state(
    problem: afc.Problem, window: tuple[float, float], harmonics: int = 60
) -> tuple[float, float]:
    """RMS over ``window`` of the steady states e = P1(1 − Q)d1 and d1 − d̂1 = (1 − Q)d1.

    The window (30 s) is not a whole number of periods (2π s), so the sums of harmonics
    are evaluated on a fine grid over it and integrated (trapezoidal rule, 60001 points).
    """
    assert problem.disturbance is not None
    q = problem.controller["Q"]
    q_tf = control.tf(q["num"], q["den"])
    k = np.arange(0, harmonics + 1)
    w = k * problem.basis.fundamental
    d_k = problem.disturbance.fourier(np.maximum(k, 1)).astype(complex)
    d_k[0] = problem.disturbance.mean()
    one_minus_q = 1.0 - np.array([complex(control.evalfr(q_tf, 1j * x)) for x in w])
    t = np.linspace(window[0], window[1], 60001)
    phase = np.exp(1j * np.outer(t, w))

    def rms(coef: np.ndarray) -> float:
        sig = (phase @ coef).real
        return float(np.sqrt(np.trapezoid(sig**2, t) / (window[1] - window[0])))

    return rms(problem.plant.p1(w) * one_minus_q * d_k), rms(one_minus_q * d_k)


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 4.1 (both cases) and Figures 4.2–4.5 (see the module docstring)."""
    rows: list[Row] = []
    values: dict[str, tuple[float, float]] = {}
    for spec, case, (fig_e, fig_d) in CASES:
        problem = afc.load_spec(spec)
        t0, t1 = problem.simulation.rms_window
        res, why = try_simulate(problem)
        quantity = f"{case}: e does not vanish (attenuation only), RMS e {t0:g}–{t1:g} s"
        if res is None:
            rows.append(not_available(EXAMPLE, quantity, "attenuation only", why))
            continue
        rms_e, rms_d = res.rms("e", t0, t1), res.rms("d_error", t0, t1)
        ss_e, ss_d = dob_steady_state(problem, (t0, t1))
        values[case] = (rms_e, rms_d)
        rows.append(
            claim(
                EXAMPLE,
                quantity,
                "attenuation only (no number printed)",
                f"RMS e = {rms_e:.4f}, RMS d1 − d̂1 = {rms_d:.4f}",
                rms_e > 1e-3,
                note=(
                    f"{res.engine} engine. Independent steady state with d̂1 = Qd1: RMS e = "
                    f"{ss_e:.6f}, RMS d1 − d̂1 = {ss_d:.6f} (the simulation: {rms_e:.6f}, "
                    f"{rms_d:.6f})."
                ),
            )
        )
        label = f"Example 4.1, {case}"
        fig = retitle(plots.plot_error(res), f"Figure 4.{fig_e}: Output error e(t), {case}")
        save_figure(
            fig,
            out_dir,
            f"fig4_{fig_e:02d}",
            EXAMPLE,
            f"Figure 4.{fig_e} — output error e(t), {label} (Q = 8/(s + 8)).",
            quick=quick,
        )
        fig = retitle(
            plots.plot_disturbance(res),
            f"Figure 4.{fig_d}: Time history of the disturbance $d_1$ and the estimate, {case}",
        )
        save_figure(
            fig,
            out_dir,
            f"fig4_{fig_d:02d}",
            EXAMPLE,
            f"Figure 4.{fig_d} — d1 (dotted) and its DOB estimate (solid), {label}.",
            quick=quick,
        )
    if len(values) == 2:
        (e1, d1), (e2, d2) = values["Case 1"], values["Case 2"]
        rows.append(
            claim(
                EXAMPLE,
                "the high-frequency component makes it worse (Case 2 vs Case 1)",
                "worse with 3 sin(15t)",
                f"RMS d1 − d̂1: {d1:.4f} → {d2:.4f}; RMS e: {e1:.4f} → {e2:.4f}",
                d2 > d1 and e2 > e1,
            )
        )
    return rows


if __name__ == "__main__":
    run_standalone(run)

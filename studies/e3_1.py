"""Example 3.1: conventional AFC with the pseudo-gradient law (3.29) on an SPR plant.

The thesis prints RMS e = 7.1387e-8 over 70–100 s for γ = 5 with the regressor
[1, cos t, sin t, …, sin 3t]; Figures 3.7 (e) and 3.8 (d1 and its estimate).

The independent check: with u = −φᵀθ̂ the law θ̂' = γφe is the LTI controller
u = −γ(1/s + Σ_k s/(s² + k²))e of eq. (3.31), so e = P1d1/(1 + γP1C0) is computed here
with python-control alone (no afcsynth code), and its closed-loop poles give the decay.

Run alone: ``python studies/e3_1.py [OUT_DIR] [--quick]``.
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np

import afcsynth as afc
from afcsynth.reproduce import (
    Row,
    compare,
    format_sweep,
    retitle,
    rms_vs_tolerance,
    run_standalone,
    save_figure,
)
from afcsynth.simulate import plots

EXAMPLE = "3.1"


def _lti_rms(
    p1: control.TransferFunction,
    gamma: float,
    omegas: list[float],
    d1: np.ndarray,
    t: np.ndarray,
    window: tuple[float, float],
    *,
    dc: bool = True,
    phase: list[float] | None = None,
) -> tuple[float, float]:
    """RMS e over ``window`` and the slowest pole of the LTI equivalent (3.31).

    ``phase`` shifts each regressor pair by α_k (the phase-advanced regressor of Section
    3.4), giving γ(s cos α_k − ω_k sin α_k)/(s² + ω_k²).
    """
    s = control.tf("s")
    c0 = 1 / s if dc else 0 * s
    for k, w in enumerate(omegas):
        a = 0.0 if phase is None else phase[k]
        c0 = c0 + (s * np.cos(a) - w * np.sin(a)) / (s**2 + w**2)
    loop = control.feedback(p1, gamma * c0)
    e = np.asarray(control.forced_response(control.ss(loop), t, d1).outputs)
    sel = (t >= window[0]) & (t <= window[1])
    rms = float(np.sqrt(np.trapezoid(e[sel] ** 2, t[sel]) / (window[1] - window[0])))
    return rms, float(np.max(control.poles(loop).real))


def run(out_dir: Path, quick: bool = False) -> list[Row]:
    """Rows of Example 3.1 and Figures 3.7–3.8 (see the module docstring)."""
    problem = afc.load_spec(EXAMPLE)
    t0, t1 = problem.simulation.rms_window
    gamma = float(problem.controller["gamma"])
    res = afc.simulate(problem)
    value = res.rms("e", t0, t1)

    p1 = control.ss2tf(problem.plant.P1)
    omegas = [float(w) for w in problem.basis.omega]
    dt = 2e-3 if quick else 1e-3
    t = np.arange(0.0, t1 + dt / 2, dt)
    assert problem.disturbance is not None
    d1 = np.asarray(problem.disturbance.value(t))
    lti, slowest = _lti_rms(p1, gamma, omegas, d1, t, (t0, t1))
    alternatives = ""
    if not quick:
        no_dc, _ = _lti_rms(p1, gamma, omegas, d1, t, (t0, t1), dc=False)
        phases = [float(np.angle(control.evalfr(p1, 1j * w))) for w in omegas]
        advanced, _ = _lti_rms(p1, gamma, omegas, d1, t, (t0, t1), phase=phases)
        alternatives = (
            "Alternatives the thesis's text allows do not give the print either: without the "
            f"DC regressor {no_dc:.3g}; with the phase-advanced regressor of Section 3.4 "
            f"(α_k = ∠P1(jω_k)) {advanced:.3g}."
        )
    sweep = (
        []
        if quick
        else rms_vs_tolerance(problem, None, lambda r: r.rms("e", t0, t1), (1e-8, 1e-12))
    )
    confirmed = abs(lti - value) <= 1e-3 * value
    note = (
        f"Independent LTI computation of (3.31) with python-control (forced response, "
        f"dt = {dt:g} s): {lti:.6g}; slowest closed-loop pole {slowest:.4f}, so the error "
        f"envelope at {t0:g} s is about e^{{{slowest:.3f}·{t0:g}}} = "
        f"{np.exp(slowest * t0):.1e} of its start. "
        + (f"afcsynth's ODE engine: {format_sweep(sweep)}. " if sweep else "")
        + alternatives
    )
    rows = [
        compare(
            EXAMPLE,
            f"RMS e, {t0:g}–{t1:g} s (γ = {gamma:g})",
            "7.1387e-8",
            value,
            confirmed=confirmed,
            note=note,
        )
    ]
    fig = retitle(plots.plot_error(res), "Figure 3.7: Output error e(t)")
    save_figure(
        fig,
        out_dir,
        "fig3_07",
        EXAMPLE,
        "Figure 3.7 — output error e(t), Example 3.1.",
        quick=quick,
    )
    fig = retitle(
        plots.plot_disturbance(res),
        r"Figure 3.8: Time history of the disturbance $d_1(t)$ and the estimate $\hat d_1(t)$",
    )
    save_figure(
        fig,
        out_dir,
        "fig3_08",
        EXAMPLE,
        "Figure 3.8 — d1 (dotted) and its estimate (solid), Example 3.1.",
        quick=quick,
    )
    return rows


if __name__ == "__main__":
    run_standalone(run)

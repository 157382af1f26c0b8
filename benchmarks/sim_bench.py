"""The exact engine against python-control's forced_response and input_output_response.

Example 4.3's DOB-AFC loop with the thesis's placement gain, 100 s. The closed loop is
assembled here by hand as one state space (plant, the controller's internal copy of
P̄1, the observer x̂_d) driven by d1(t), so python-control integrates the same system.
The reference is an independent DOP853 integration at rtol 1e-13.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np
from scipy.integrate import solve_ivp

import afcsynth as afc
from afcsynth import synthesis as syn
from benchmarks.common import median_time


def _closed_loop(problem: afc.Problem, design: syn.GainDesign) -> control.StateSpace:
    p = problem.plant
    m = design.model
    n, k = p.order, m.size
    a, b, c = p.A, p.B, p.C
    ll, ad, cd, fd = design.L, m.A_d, m.C_d, m.F_d
    # states: x (plant), z (internal copy of P̄1 driven by u), xd (observer); u = −F_d xd
    big = np.block(
        [
            [a, np.zeros((n, n)), -b @ fd],
            [np.zeros((n, n)), a, -b @ fd],
            [ll @ c, -ll @ c, ad - ll @ cd],
        ]
    )
    bin_ = np.vstack([b, np.zeros((n, 1)), np.zeros((k, 1))])
    cout = np.hstack([c, np.zeros((1, n)), np.zeros((1, k))])
    return control.ss(big, bin_, cout, [[0.0]])


def run(t_final: float = 100.0, dt: float = 0.01) -> dict[str, Any]:
    problem = afc.load_spec("4.3")
    design = syn.place(problem.model())
    assert problem.disturbance is not None
    d1 = problem.disturbance
    t = np.arange(0.0, t_final + dt / 2, dt)
    sys = _closed_loop(problem, design)

    t_exact, res = median_time(lambda: afc.simulate(problem, design, t_final=t_final, dt=dt))
    e_exact = np.interp(t, res.t, res.e)
    u = d1.value(t)
    t_forced, fr = median_time(lambda: control.forced_response(sys, t, u), repeats=3)
    sol_io = control.nlsys(sys)
    t_io, io = median_time(
        lambda: control.input_output_response(
            sol_io, t, u, solve_ivp_method="RK45", solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12}
        ),
        repeats=1,
    )

    def rhs(tt: float, x: np.ndarray) -> np.ndarray:
        return sys.A @ x + sys.B[:, 0] * d1.value(tt)

    ref = solve_ivp(
        rhs, (0, t_final), np.zeros(sys.nstates), method="DOP853", rtol=1e-13, atol=1e-15, t_eval=t
    )
    e_ref = (sys.C @ ref.y)[0]
    err = {
        "exact": float(np.max(np.abs(e_exact - e_ref))),
        "forced_response": float(np.max(np.abs(np.asarray(fr.outputs).ravel() - e_ref))),
        "input_output_response": float(np.max(np.abs(np.asarray(io.outputs).ravel() - e_ref))),
    }
    return {
        "t_exact": t_exact,
        "t_forced": t_forced,
        "t_io": t_io,
        "ratio_io": t_io / t_exact,
        "ratio_forced": t_forced / t_exact,
        "errors": err,
    }

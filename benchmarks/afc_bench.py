"""The adaptive schemes of Examples 3.2 and 3.3 against ``control.input_output_response``.

``afc.simulate(problem)`` runs the spec's time-varying controller on the ODE engine
(DOP853 at rtol 1e-10, restarted at every breakpoint of the signals). The same
equations are written out here from the thesis, independently of afcsynth's blocks:

* Example 3.2, gradient AFC (3.34), (3.38), (3.57) in its time-varying form, states
  [x (plant), θ̂, x̄ (internal copy of P̄1)]::

      u = −φᵀ(t)θ̂,   ẋ = Ax + Bu + G d(t),   e = Cx + Du + J d(t) − r(t)
      x̄' = Ax̄ + Bu,  θ̂' = γ ψ1 (e − C x̄ − Du − ψ1ᵀθ̂),   ψ1 = M1 φ(t)

* Example 3.3, least-squares AFC (3.41)–(3.42) with φ(α(t)) and the filtered regressor
  ψ1 = P̄1(s)[φ(α(t))], states [x, θ̂, Ω, x̄, X_f]::

      X_f' = A X_f + B φᵀ,   ψ1 = C X_f + D φ,   θ̂' = γ Ωψ1 (e − C x̄ − Du − ψ1ᵀθ̂)
      Ω' = γηΩ − γ (Ωψ1)(Ωψ1)ᵀ

One right-hand side serves ``control.nlsys`` (``input_output_response``, RK45 at rtol
1e-10, the signals evaluated inside ``updfcn`` so no input interpolation limits it) and
the reference (``solve_ivp`` DOP853 at rtol 1e-13, restarted at the breakpoints).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

import afcsynth as afc
from afcsynth.controllers.gradient import GradientAfc
from afcsynth.controllers.regressor import Regressor
from benchmarks.common import median_time

Rhs = Callable[[float, NDArray[np.float64]], NDArray[np.float64]]


def _phi_factory(problem: afc.Problem) -> Callable[[float], NDArray[np.float64]]:
    """φ(t) = [1, cos kϑ, sin kϑ, …] with ϑ = 2π/T · (α(t) or t), written out."""
    basis = problem.basis
    w0 = 2.0 * np.pi / basis.period
    k = np.asarray(basis.harmonics, dtype=float)
    angle = problem.angle
    off = int(basis.dc)

    def phi(t: float) -> NDArray[np.float64]:
        a = w0 * (float(angle.angle(t)) if angle is not None else t)
        out = np.empty(basis.size)
        if basis.dc:
            out[0] = 1.0
        out[off::2] = np.cos(k * a)
        out[off + 1 :: 2] = np.sin(k * a)
        return out

    # the hand-written regressor must be afcsynth's, or the comparison is meaningless
    ts = np.linspace(0.0, 7.0, 8)
    mine = np.array([phi(float(t)) for t in ts])
    assert np.allclose(mine, Regressor(basis, angle).phi(ts), atol=1e-12)
    return phi


def _signals(problem: afc.Problem) -> tuple[Callable[[float], float], Callable[[float], float]]:
    dist, ref, angle = problem.disturbance, problem.reference, problem.angle

    def d(t: float) -> float:
        if dist is None:
            return 0.0
        return float(dist.value(angle.angle(t) if angle is not None else t))

    def r(t: float) -> float:
        return 0.0 if ref is None else float(ref.value(t))

    return d, r


def _gradient_rhs(problem: afc.Problem) -> tuple[Rhs, Callable[..., float], int]:
    p, nom = problem.plant, problem.model()
    a, b, c, g, dd, j = p.A, p.B[:, 0], p.C[0], p.G[:, 0], p.D, p.J
    an, bn, cn, dn = nom.plant.A, nom.plant.B[:, 0], nom.plant.C[0], nom.plant.D
    m1 = nom.M1
    gam = float(problem.controller["gamma"])
    phi = _phi_factory(problem)
    d, r = _signals(problem)
    nx, n, nb = p.order, nom.size, nom.plant.order

    def rhs(t: float, s: NDArray[np.float64]) -> NDArray[np.float64]:
        x, th, xb = s[:nx], s[nx : nx + n], s[nx + n :]
        ph = phi(t)
        u = -float(ph @ th)
        dt_ = d(t)
        e = float(c @ x) + dd * u + j * dt_ - r(t)
        psi = m1 @ ph
        w = e - float(cn @ xb) - dn * u
        return np.concatenate(
            (a @ x + b * u + g * dt_, gam * psi * (w - float(psi @ th)), an @ xb + bn * u)
        )

    def err(t: float, s: NDArray[np.float64]) -> float:
        th = s[nx : nx + n]
        u = -float(phi(t) @ th)
        return float(c @ s[:nx]) + dd * u + j * d(t) - r(t)

    return rhs, err, nx + n + nb


def _least_squares_rhs(problem: afc.Problem) -> tuple[Rhs, Callable[..., float], int]:
    p, nom = problem.plant, problem.model()
    assert problem.controller.get("regressor") == "filtered"
    a, b, c, g, dd, j = p.A, p.B[:, 0], p.C[0], p.G[:, 0], p.D, p.J
    an, bn, cn, dn = nom.plant.A, nom.plant.B[:, 0], nom.plant.C[0], nom.plant.D
    gam = float(problem.controller["gamma"])
    eta = float(problem.controller.get("forgetting", 0.0))
    phi = _phi_factory(problem)
    d, r = _signals(problem)
    nx, n, nb = p.order, nom.size, nom.plant.order
    i_th, i_om, i_xb = nx, nx + n, nx + n + n * n
    i_f = i_xb + nb

    def rhs(t: float, s: NDArray[np.float64]) -> NDArray[np.float64]:
        x, th = s[:nx], s[i_th:i_om]
        om = s[i_om:i_xb].reshape(n, n)
        xb, xf = s[i_xb:i_f], s[i_f:].reshape(nb, n)
        ph = phi(t)
        u = -float(ph @ th)
        dt_ = d(t)
        e = float(c @ x) + dd * u + j * dt_ - r(t)
        psi = cn @ xf + dn * ph
        w = e - float(cn @ xb) - dn * u
        opsi = om @ psi
        return np.concatenate(
            (
                a @ x + b * u + g * dt_,
                gam * opsi * (w - float(psi @ th)),
                (gam * eta * om - gam * np.outer(opsi, opsi)).reshape(-1),
                an @ xb + bn * u,
                (an @ xf + np.outer(bn, ph)).reshape(-1),
            )
        )

    def err(t: float, s: NDArray[np.float64]) -> float:
        u = -float(phi(t) @ s[i_th:i_om])
        return float(c @ s[:nx]) + dd * u + j * d(t) - r(t)

    return rhs, err, i_f + nb * n


def _x0(problem: afc.Problem, size: int) -> NDArray[np.float64]:
    x0 = np.zeros(size)
    if problem.controller.get("scheme") == "least_squares":
        n, nx = problem.model().size, problem.plant.order
        om = float(problem.controller.get("omega0", 1.0)) * np.eye(n)
        x0[nx + n : nx + n + n * n] = om.reshape(-1)
    return x0


def _reference(
    rhs: Rhs, x0: NDArray[np.float64], t: NDArray[np.float64], cuts: NDArray[np.float64]
) -> NDArray[np.float64]:
    """DOP853 at rtol 1e-13, restarted at every breakpoint of the signals."""
    edges = np.unique(np.concatenate(([t[0]], cuts[(cuts > t[0]) & (cuts < t[-1])], [t[-1]])))
    out = np.empty((t.size, x0.size))
    y = x0
    for t0, t1 in itertools.pairwise(edges):
        mask = (t >= t0) & (t < t1)
        grid = np.append(t[mask], t1)
        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-13, atol=1e-15, t_eval=grid)
        assert sol.status == 0, sol.message
        out[mask] = sol.y[:, :-1].T
        y = sol.y[:, -1]
    out[-1] = y
    return out


def _case(
    name: str, builder: Callable[..., tuple[Rhs, Callable[..., float], int]]
) -> dict[str, Any]:
    problem = afc.load_spec(name)
    rhs, err, size = builder(problem)
    x0 = _x0(problem, size)
    t_afc, res = median_time(lambda: afc.simulate(problem), repeats=3)
    t = np.asarray(res.t)
    sys = control.nlsys(
        lambda tt, x, u, params: rhs(tt, x),
        lambda tt, x, u, params: np.array([err(tt, x)]),
        inputs=0,
        outputs=1,
        states=size,
        name="example_" + name.replace(".", "_"),
    )
    t_io, io = median_time(
        lambda: control.input_output_response(
            sys,
            t,
            0,
            X0=x0,
            solve_ivp_method="RK45",
            solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12},
        ),
        repeats=1,
    )
    cuts = np.asarray(res.loop.exo.breakpoints(float(t[-1])), dtype=float)
    ref = _reference(rhs, x0, t, cuts)
    e_ref = np.array([err(float(tt), s) for tt, s in zip(t, ref, strict=True)])
    e_io = np.asarray(io.outputs).ravel()
    err_afc = float(np.max(np.abs(np.asarray(res.e) - e_ref)))
    err_io = float(np.max(np.abs(e_io - e_ref)))
    lti: dict[str, Any] | None = None
    block = res.controller
    if isinstance(block, GradientAfc) and block.regressor == "steady_state":
        # Section 4.3: the same loop as the DOB-AFC with L_d = γC_dᵀ, on the exact engine
        dob = block.lti_equivalent()
        t_lti, res_lti = median_time(lambda: afc.simulate(problem, dob), repeats=5)
        lti = {
            "engine": res_lti.engine,
            "t": t_lti,
            "ratio": t_io / t_lti,
            "err": float(np.max(np.abs(np.asarray(res_lti.e) - e_ref))),
        }
    return {
        "name": name,
        "scheme": res.controller.describe(),
        "engine": res.engine,
        "states": size,
        "t_afc": t_afc,
        "t_io": t_io,
        "ratio": t_io / t_afc,
        "err_afc": err_afc,
        "err_io": err_io,
        "rms_e": float(res.rms("e", 70, 100)),
        "met": t_io / t_afc >= 20 and err_afc <= err_io,
        "lti": lti,
    }


def run() -> dict[str, Any]:
    return {"rows": [_case("3.2", _gradient_rhs), _case("3.3", _least_squares_rhs)]}

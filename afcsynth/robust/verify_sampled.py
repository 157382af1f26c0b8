"""verify_sampled(): Monte Carlo verification of a sampled-data (discrete) DOB-AFC design.

The continuous :func:`afcsynth.robust.verify_robustness` judges K_L(s) against Δ(s). A
sampled design runs its controller recursion (:func:`afcsynth.discrete.controller_state_space`)
against the *continuous* uncertain plant P1 + Δ seen through the hold and the delay, so
each member is judged on the sampled loop:

1. members: the nominal (Δ = 0), the constant Δ = ±(1 − ε) of the set's size, seeded random
   stable Δ of the set (:func:`afcsynth.robust.sampling.random_deltas`, rescaled by the
   exact H∞ norm and embedded, as the continuous campaign does), the spec's given Δ,
   extra Δ from the caller, or the members of a plant family (Δ_i = P_i − P̄1);
2. each Δ is sampled with the SAME zero-order hold and delay as the plant
   (:func:`afcsynth.discrete.sampling.van_loan` and ``assemble``): sampling is linear, so
   the member's sampled plant is P̄1(z) + Δ̄(z);
3. the closed loop of the controller recursion with that plant is judged by
   (a) its spectral radius (batched eigenvalues; < 1 is stable),
   (b) the exact solution of the linear recursion e[k] driven by the sampled
   disturbance: a periodic steady state (one solve per harmonic) plus the transient
   A^k x₀ (matrix powers by squaring), RMS over the first and the last period, compared
   with the no-AFC baseline (u ≡ 0: e = the disturbance itself, the same for every member
   because Δ acts on u only) — a stable loop that settles to a larger error has failed
   (:attr:`Verdict.WORSE`, as in :mod:`afcsynth.robust.baseline`), and
   (c) the small-gain index ‖Δ̄K_L‖∞ on the unit circle
   (:func:`afcsynth.norms_discrete.hinf_norm_discrete`) where Δ̄ is stable.

The disturbance is the spec's Fourier d (and r) through P2 (the user's description of the
d-path) at its harmonics, sampled in steady state; without one, d = 1 + Σ_k cos ω_kt on
the model's basis (:func:`afcsynth.robust.verify.default_excitation`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth.errors import RangeError
from afcsynth.robust.sampled_report import SampledMember, SampledRobustnessReport
from afcsynth.robust.sampling import DEFAULT_EPS, DEFAULT_ORDERS, random_deltas
from afcsynth.robust.siso import Siso, as_siso
from afcsynth.robust.uncertainty import UncertaintySet
from afcsynth.robust.verdict import BASELINE_TOLERANCE, Verdict, classify

__all__ = ["sampled_loop", "sampled_members", "verify_sampled", "zoh_delta"]

_Member = tuple[str, str, Siso, float]  # name, kind, Δ (absolute), ‖Δ‖∞ or nan


def zoh_delta(delta: Siso, sample_time: float, delay: float) -> tuple[NDArray[np.float64], ...]:
    """Δ̄(z): Δ sampled by the plant's zero-order hold with input delay τ.

    Parameters
    ----------
    delta : Siso
        The continuous Δ (a constant too).
    sample_time, delay : float
        T_s and τ (s).

    Returns
    -------
    (Phi, Gamma, C, D)
        The sampled state space, with the delay states of
        :func:`afcsynth.discrete.sampling.assemble`.
    """
    from fractions import Fraction

    from afcsynth.discrete.sampling import assemble, split_delay, van_loan

    split = split_delay(sample_time, delay)
    n = delta.order
    a, b, c, d = delta.abcd()
    if n:
        full = van_loan(a, b, sample_time)
        phi, g_full = full[:n, :n], full[:n, n:]
        if split.fraction > 0:
            g0 = van_loan(a, b, float(Fraction(sample_time) - split.fraction))[:n, n:]
            g1 = g_full - g0
        else:
            g0, g1 = g_full, np.zeros((n, 1))
    else:
        phi, g0, g1 = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((0, 1))
    return assemble(phi, g0, g1, c, float(d[0, 0]), split)


def sampled_loop(
    controller: Sequence[NDArray[np.float64]], plant: Sequence[NDArray[np.float64]]
) -> tuple[NDArray[np.float64], ...]:
    """The closed loop of the controller recursion with a sampled plant, r → e.

    e[k] = C_p w[k] + D_p u[k] + r[k] (r: the sampled disturbance at the output),
    u[k] = Hx[k] + Je[k]; state [w; x].

    Parameters
    ----------
    controller : (Phi, Gamma, H, J)
        x[k+1] = Φx + Γe, u = Hx + Je.
    plant : (Phi, Gamma, C, D)
        The member's sampled plant.

    Returns
    -------
    (A, B, C, D)
        The loop x_cl[k+1] = A x_cl + B r, e = C x_cl + D r.

    Raises
    ------
    RangeError
        If the loop is ill-posed (1 − D_pJ = 0).
    """
    phi_c, gam_c, h, j = (np.asarray(x, dtype=float) for x in controller)
    phi_p, gam_p, c_p, d_p = (np.asarray(x, dtype=float) for x in plant)
    dj = float(d_p.reshape(-1)[0]) * float(j.reshape(-1)[0])
    if abs(1.0 - dj) < 1e-12:
        raise RangeError("the sampled loop is ill-posed: 1 - D_p J = 0 (no unique e[k])")
    s = 1.0 / (1.0 - dj)
    dp = float(d_p.reshape(-1)[0])
    jj = float(j.reshape(-1)[0])
    ce = s * np.hstack([c_p, dp * h])
    cu = np.hstack([jj * s * c_p, h + jj * s * dp * h])
    n_p, n_c = phi_p.shape[0], phi_c.shape[0]
    a = np.zeros((n_p + n_c, n_p + n_c))
    a[:n_p, :n_p], a[n_p:, n_p:] = phi_p, phi_c
    a[:n_p] += gam_p @ cu
    a[n_p:] += gam_c @ ce
    b = np.vstack([gam_p * (jj * s), gam_c * s])
    return a, b, ce, np.array([[s]])


def _excitation(problem: Any, model: Any) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """(ω_h, complex amplitudes c_h) of the output disturbance Re Σ c_h e^{jω_ht}."""
    from afcsynth.signals import FourierSignal

    signals: list[tuple[Any, float]] = []
    if problem is not None:
        for sig, sign in ((problem.disturbance, 1.0), (problem.reference, -1.0)):
            if isinstance(sig, FourierSignal):
                signals.append((sig, sign))
    if not signals:  # default_excitation of the continuous verify: 1 + Σ_k cos ω_kt
        b = model.basis
        ones = [1.0] * len(b.harmonics)
        exc = FourierSignal(b.period, dc=1.0 if b.dc else 0.0, cos=ones,
                            sin=[0.0] * len(ones), harmonics=list(b.harmonics))  # fmt: skip
        signals = [(exc, 1.0)]
    plant = model.plant
    amp: dict[float, complex] = {}
    for sig, sign in signals:
        w0 = 2.0 * math.pi / sig.period
        terms = [(0.0, complex(sig.dc))] + [
            (k * w0, complex(c, -s))
            for k, c, s in zip(sig.harmonics, sig.cos, sig.sin, strict=True)
        ]
        for w, c in terms:
            if c == 0:
                continue
            # d enters through P2 (the user's d-path); r is subtracted at the output
            g = complex(plant.source_p2.response([w])[0]) if sign > 0 else 1.0
            amp[w] = amp.get(w, 0j) + sign * g * c
    w = np.array(sorted(amp), dtype=float)
    return w, np.array([amp[x] for x in w], dtype=complex)


def _rms_windows(
    a: NDArray[Any], b: NDArray[Any], c: NDArray[Any], d: NDArray[Any], z: NDArray[Any],
    amp: NDArray[Any], steps: int, window: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """RMS of e over [0, window) and [steps − window, steps) for a stack of loops."""
    g, n, _ = a.shape
    eye = np.eye(n)
    xs = np.zeros((len(z), g, n), dtype=complex)  # steady-state phasors X̂_h
    es = np.zeros((len(z), g), dtype=complex)
    for i, (zh, ch) in enumerate(zip(z, amp, strict=True)):
        xs[i] = np.linalg.solve(zh * eye - a, b * ch)[..., 0]
        es[i] = (c @ xs[i][..., None])[:, 0, 0] + d[:, 0, 0] * ch
    v0 = -np.sum(xs, axis=0).real  # x(0) = 0 = x_ss(0) + transient(0)

    def window_rms(start: int, v: NDArray[np.float64]) -> NDArray[np.float64]:
        acc = np.zeros(g)
        for k in range(start, start + window):
            ph = z**k
            e = (es * ph[:, None]).sum(axis=0).real + (c @ v[..., None])[:, 0, 0]
            acc += e * e
            v = np.einsum("gij,gj->gi", a, v)
        return np.sqrt(acc / window)

    with np.errstate(over="ignore", invalid="ignore"):
        head = window_rms(0, v0)
        start = max(steps - window, 0)
        v_tail = np.einsum("gij,gj->gi", np.linalg.matrix_power(a, start), v0)
        tail = window_rms(start, v_tail)
    return head, np.where(np.isfinite(tail), tail, np.inf)


def sampled_members(
    uset: UncertaintySet | None, *, samples: int, seed: int, band: tuple[float, float],
    eps: float = DEFAULT_EPS, orders: Sequence[int] = DEFAULT_ORDERS,
    given: Sequence[Any] = (), family: Sequence[tuple[str, Siso]] = (),
) -> list[_Member]:  # fmt: skip
    """The members of a sampled campaign (module docstring, item 1), in a fixed order.

    Parameters
    ----------
    uset : UncertaintySet or None
        The set (None: only the nominal, the given and the family members).
    samples : int
        Random members.
    seed : int
        Seed of ``numpy.random.default_rng``.
    band : (float, float)
        Pole magnitudes of the random Δ̃ (rad/s).
    eps : float
        Members have size at most 1 − ε of the set's.
    orders : sequence of int
        Orders of the random Δ̃.
    given : sequence of transfer-function-like
        Δ evaluated as given.
    family : sequence of (name, Siso)
        Additive family errors Δ_i = P_i − P̄1.
    """
    if samples < 0:
        raise RangeError(f"samples must be ≥ 0, got {samples}.")
    out: list[_Member] = [("nominal", "nominal", Siso.static(0.0), 0.0)]
    if uset is not None:
        scale = float(uset.beta) if uset.kind == "norm" and uset.beta is not None else math.nan
        for sign, name in ((1.0, "gain+"), (-1.0, "gain-")):
            out.append((name, "gain", uset.embed(Siso.static(sign * (1 - eps))), (1 - eps) * scale))
        rng = np.random.default_rng(seed)
        for spec in random_deltas(rng, samples, band=band, orders=orders, eps=eps):
            h = spec.system.hinf()[0]
            target = float(spec.target or 0.0)
            tilde = spec.system.scaled(target / h) if h > 0 else spec.system
            out.append((spec.name, spec.kind, uset.embed(tilde), target * scale))
    for i, d in enumerate(given):
        delta = as_siso(d, f"given[{i}]")
        out.append(
            (f"given-{i}", "given", delta, delta.hinf()[0] if delta.is_stable() else math.inf)
        )
    for name, delta in family:
        out.append((name, "family", delta, delta.hinf()[0] if delta.is_stable() else math.inf))
    return out


def _small_gain(kl: Sequence[NDArray[np.float64]], dbar: Sequence[NDArray[np.float64]],
                ts: float) -> float:  # fmt: skip
    """‖Δ̄K_L‖∞ on the unit circle (nan when Δ̄ is not Schur stable)."""
    from afcsynth.norms_discrete import hinf_norm_discrete

    a1, b1, c1, d1 = kl
    a2, b2, c2, d2 = dbar
    if a2.size and np.max(np.abs(np.linalg.eigvals(a2))) >= 1.0:
        return math.nan
    if not np.any(c2) and not np.any(d2):
        return 0.0
    n1, n2 = a1.shape[0], a2.shape[0]
    a = np.block([[a1, np.zeros((n1, n2))], [b2 @ c1, a2]])
    b = np.vstack([b1, b2 @ d1])
    c = np.hstack([d2 @ c1, c2])
    return float(hinf_norm_discrete((a, b, c, d2 @ d1), dt=ts)[0])


def _reason(v: Verdict, rho: float, head: float, tail: float, base: float, sg: float) -> str:
    sgt = "" if math.isnan(sg) else f"; small-gain index ||dK_L||inf = {sg:.3g}"
    if v is Verdict.CONVERGED:
        return f"spectral radius {rho:.6g} < 1, tail RMS {tail:.3g} (no AFC: {base:.3g}){sgt}"
    if v is Verdict.DIVERGED:
        why = (
            f"spectral radius {rho:.6g} >= 1 (unstable loop), tail RMS {tail:.3g} > head {head:.3g}"
        )
        return why + (sgt.replace(";", "; violated:") if sg >= 1 else sgt)
    if v is Verdict.WORSE:
        return (f"stable (spectral radius {rho:.6g}) but tail RMS {tail:.3g} > {base:.3g} "
                f"without AFC{sgt}")  # fmt: skip
    return f"spectral radius {rho:.6g} but head RMS {head:.3g}, tail RMS {tail:.3g}: disagree{sgt}"


def verify_sampled(
    design: Any, *, problem: Any = None, uncertainty: UncertaintySet | None = None,
    samples: int = 200, seed: int = 0, extra: Sequence[Any] = (),
    family: Sequence[tuple[str, Siso]] = (), t_final: float | None = None,
    eps: float = DEFAULT_EPS, orders: Sequence[int] = DEFAULT_ORDERS, progress: bool = False,
    spec_set: bool = True,
) -> SampledRobustnessReport:  # fmt: skip
    """Judge a discrete DOB-AFC design on sampled uncertain plants (module docstring).

    Parameters
    ----------
    design : DiscreteGainDesign
        The sampled design (its model gives P̄1, T_s, τ and the form).
    problem : Problem, optional
        The spec: its signals drive the runs, its ``[uncertainty]`` gives the default set and
        its ``delta`` a given member, its ``[simulation] t_final`` the horizon.
    uncertainty : UncertaintySet, optional
        The set (default: the spec's β or W; none: nominal, given and family members only).
    samples : int
        Random members.
    seed : int
        Seed of the random members.
    extra : sequence of transfer-function-like
        More Δ evaluated as given.
    family : sequence of (name, Siso)
        Additive errors of a plant family.
    t_final : float, optional
        Horizon (s); default the spec's, else 100 periods; at least two periods.
    eps : float
        Members have size at most 1 − ε.
    orders : sequence of int
        Orders of the random Δ̃.
    progress : bool
        Show a tqdm bar over the members.
    spec_set : bool
        Without ``uncertainty``, draw members from the spec's β or W (False: judge only the
        nominal, given and family members — ``verify --family``).

    Returns
    -------
    SampledRobustnessReport
    """
    from afcsynth.discrete.observer import controller_state_space
    from afcsynth.norms_discrete import hinf_norm_discrete

    model = design.model
    ts, tau = model.sample_time, model.delay
    uset = uncertainty
    if uset is None and problem is not None and spec_set:
        unc = problem.uncertainty
        if unc.beta is not None:
            uset = UncertaintySet.norm_bound(unc.beta)
        elif unc.weight is not None:
            uset = UncertaintySet.weighted(unc.weight)
    given = list(extra)
    if problem is not None and problem.uncertainty.delta is not None:
        given.insert(0, problem.uncertainty.delta)
    w_h = [float(w) for w in model.basis.omega]
    mags = [abs(p) for p in np.linalg.eigvals(model.plant.A) if abs(p) > 0]
    ref = [w for w in w_h if w > 0] + mags
    band = (min(ref) / 10.0, max(ref) * 10.0) if ref else (1e-2, 1e2)
    members = sampled_members(uset, samples=samples, seed=seed, band=band, eps=eps,
                              orders=orders, given=given, family=family)  # fmt: skip
    period = model.basis.period
    horizon = t_final if t_final is not None else (
        problem.simulation.t_final if problem is not None else 100.0 * period)  # fmt: skip
    window = max(1, math.ceil(period / ts))
    steps = max(2 * window, round(float(horizon) / ts))
    w_exc, amp = _excitation(problem, model)
    z = np.exp(1j * w_exc * ts)
    # no AFC: u ≡ 0, so e[k] is the sampled disturbance itself (Δ acts on u only)
    ks = np.arange(steps - window, steps)
    base = float(np.sqrt(np.mean(np.square((amp[:, None] * z[:, None] ** ks).sum(axis=0).real))))
    ctrl = controller_state_space(design)
    sp = model.sampled
    kl = model.observer_matrices(design.L)
    loops, dbars = [], []
    for _, _, delta, _ in members:
        db = zoh_delta(delta, ts, tau)
        dbars.append(db)
        na, nd = sp.Phi.shape[0], db[0].shape[0]
        phi = np.zeros((na + nd, na + nd))
        phi[:na, :na], phi[na:, na:] = sp.Phi, db[0]
        plant = (phi, np.vstack([sp.Gamma, db[1]]), np.hstack([sp.C, db[2]]), sp.D + db[3])
        loops.append(sampled_loop(ctrl, plant))
    rho = np.empty(len(members))
    head = np.empty(len(members))
    tail = np.empty(len(members))
    sizes = np.array([lp[0].shape[0] for lp in loops])
    groups = [np.flatnonzero(sizes == n) for n in np.unique(sizes)]
    for idx in groups:
        stack = [np.stack([loops[int(i)][q] for i in idx]) for q in range(4)]
        rho[idx] = np.max(np.abs(np.linalg.eigvals(stack[0])), axis=1)
        head[idx], tail[idx] = _rms_windows(
            stack[0], stack[1], stack[2], stack[3], z, amp, steps, window
        )
    verdicts = classify(np.log(rho), head, tail)
    rows = []
    bar = _bar(progress, len(members))  # the small-gain norms are the per-member cost
    for i, (name, kind, delta, size) in enumerate(members):
        v = verdicts[i]
        if v is Verdict.CONVERGED and tail[i] > (1.0 + BASELINE_TOLERANCE) * base:
            v = Verdict.WORSE
        sg = _small_gain(kl, dbars[i], ts)
        rows.append(SampledMember(
            name, kind, delta, float(size), float(rho[i]), sg, float(head[i]), float(tail[i]),
            base, v, _reason(v, float(rho[i]), float(head[i]), float(tail[i]), base, sg),
        ))  # fmt: skip
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    cert = getattr(design, "certificate", None)
    certified = None if cert is None else bool(design.certified)
    return SampledRobustnessReport(
        members=tuple(rows), uncertainty=uset, method=str(design.method),
        hinf_KL=float(hinf_norm_discrete(kl, dt=ts)[0]), certified=certified,
        sample_time=ts, delay=tau, form=model.form, seed=int(seed),
        random_samples=int(samples), steps=steps, window=window,
    )  # fmt: skip


def _bar(enabled: bool, total: int) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="sampled members", unit="member", leave=False)

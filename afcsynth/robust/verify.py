"""verify_robustness(): Monte Carlo and worst-case Δ for a DOB-AFC gain (Corollary 4.1).

Corollary 4.1 (and Theorem 3.7 for the gradient AFC, L_d = γC_dᵀ) promise convergence of
e for every stable Δ with ‖Δ‖∞ < β once ‖K_L‖∞ < 1/β. This module tests the promise —
and, for a gain that does not meet it, refutes it — on the loop of eq. (4.36):

1. members: structured Δ, the set's family, Δ given by the caller or the spec (e.g.
   Example 3.6's Δ = −0.5/(s+1)·P1), and ``samples`` seeded random Δ
   (:mod:`afcsynth.robust.sampling`);
2. each is judged by its closed-loop eigenvalues and by a time-domain run
   (:mod:`afcsynth.robust.verdict`), in chunks dispatched through Dask
   (:mod:`afcsynth.robust.executor`);
3. the worst case: a constructed destabiliser when β‖K_L‖∞ ≥ 1, otherwise an optimised
   search (:mod:`afcsynth.robust.worst_case`), re-run in the shared simulator
   (:func:`afcsynth.simulate`, exact engine) for its trace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import as_matrix
from afcsynth.controllers.dob_afc import DobAfc
from afcsynth.errors import (
    DimensionError,
    RangeError,
    SimulationError,
    SpecError,
    UnsupportedSystemError,
)
from afcsynth.files import read_text
from afcsynth.lti import frequency_response
from afcsynth.reparam import DisturbanceModel
from afcsynth.robust.baseline import baseline_tail
from afcsynth.robust.batch import LoopData, loop_data
from afcsynth.robust.executor import CHUNK_SIZE, run_chunks
from afcsynth.robust.report import RobustnessReport
from afcsynth.robust.sampling import (
    DEFAULT_EPS,
    DEFAULT_ORDERS,
    DeltaSpec,
    random_deltas,
    structured_deltas,
)
from afcsynth.robust.siso import Siso, as_siso
from afcsynth.robust.uncertainty import UncertaintySet
from afcsynth.robust.worst_case import (
    WorstCase,
    construct_destabilizer,
    nominal_abscissa,
    worst_case_search,
)
from afcsynth.signals import FourierSignal
from afcsynth.simulate import simulate
from afcsynth.simulate.loop import Loop
from afcsynth.simulate.result import SimResult
from afcsynth.spec import Problem, load_spec
from afcsynth.synthesis.result import GainDesign

__all__ = ["default_excitation", "verify_command", "verify_robustness"]


def default_excitation(model: DisturbanceModel) -> FourierSignal:
    """d = 1 + Σ_k cos ω_k t on the model's basis: every modelled harmonic excited.

    Parameters
    ----------
    model : DisturbanceModel
        The model whose basis gives the harmonics (and whether the DC term is there).

    Examples
    --------
    >>> import afcsynth as afc
    >>> d = default_excitation(afc.load_spec("4.3").model())
    >>> float(d.value(0.0)), d.harmonics
    (4.0, (1, 2, 3))
    """
    basis = model.basis
    n = len(basis.harmonics)
    return FourierSignal(
        basis.period,
        dc=1.0 if basis.dc else 0.0,
        cos=[1.0] * n,
        sin=[0.0] * n,
        harmonics=list(basis.harmonics),
    )


def claim_implies(design: GainDesign, uset: UncertaintySet) -> bool:
    """Whether the design's certified claim implies Corollary 4.1 for ``uset``.

    A norm set ‖Δ‖∞ < β needs an unweighted certificate with γ ≤ 1/β. A weight set
    |Δ| ≤ |W| needs a weighted certificate of this W (the same W(jω) to 1e-10 on a grid) with
    γ ≤ 1, or an
    unweighted one with γ·‖W‖∞ ≤ 1 (‖W K_L‖∞ ≤ ‖W‖∞‖K_L‖∞; ‖W‖∞ from the Hamiltonian
    method, with a relative margin of 1e-8 for its tolerance).

    Parameters
    ----------
    design : GainDesign
        A design whose certificate passed the check.
    uset : UncertaintySet
        The uncertainty the problem asks robustness against.
    """
    cert = design.certificate
    if cert is None:
        return False
    if uset.kind == "norm":
        assert uset.beta is not None
        return cert.formulation != "weighted" and cert.gamma * uset.beta <= 1.0
    assert uset.weight is not None
    if cert.formulation == "weighted":
        if cert.weight is None:
            return False
        # the same W in another realisation (synthesis balances the weight's states)
        grid = np.concatenate(([0.0], np.geomspace(1e-3, 1e3, 61) * design.model.basis.fundamental))
        mine = uset.weight.freqresp(grid)
        theirs = frequency_response(tuple(np.asarray(x, dtype=float) for x in cert.weight), grid)
        same = np.allclose(theirs, mine, rtol=1e-10, atol=0.0)
        return cert.gamma <= 1.0 and bool(same)
    w_norm = uset.weight.hinf()[0]
    return cert.gamma * w_norm * (1.0 + 1e-8) <= 1.0


def _resolve_design(
    system: Problem | DisturbanceModel, design: Any
) -> tuple[DisturbanceModel, NDArray[np.float64], str, bool | None]:
    model_given = system.model() if isinstance(system, Problem) else system
    if not isinstance(model_given, DisturbanceModel):
        raise UnsupportedSystemError(
            "verify_robustness needs a Problem (load_spec) or a DisturbanceModel "
            f"(reparameterize), got {type(system).__name__}."
        )
    if isinstance(design, GainDesign):
        model = design.model
        if model.basis != model_given.basis:
            raise DimensionError(
                f"the design was made on {model.basis.describe()}, the problem has "
                f"{model_given.basis.describe()}; design on the problem's basis."
            )
        certified = None if design.certificate is None else design.certified
        return model, as_matrix("L", design.L, (model.size, 1)), str(design.method), certified
    return model_given, as_matrix("L", design, (model_given.size, 1)), "gain", None


def _resolve_set(
    system: Problem | DisturbanceModel,
    uncertainty: UncertaintySet | None,
    beta: float | None,
    weight: Any,
) -> UncertaintySet:
    given = sum(x is not None for x in (uncertainty, beta, weight))
    if given > 1:
        raise RangeError("give at most one of uncertainty, beta and weight.")
    if uncertainty is not None:
        return uncertainty
    if beta is not None:
        return UncertaintySet.norm_bound(beta)
    if weight is not None:
        return UncertaintySet.weighted(weight)
    if isinstance(system, Problem):
        unc = system.uncertainty
        if unc.beta is not None:
            return UncertaintySet.norm_bound(unc.beta)
        if unc.weight is not None:
            return UncertaintySet.weighted(unc.weight)
        if unc.family is not None:
            from afcsynth.robust.family import PlantFamily

            fam = PlantFamily.from_spec(system.stable_plant, unc.family)
            return fam.uncertainty(unc.family.order, focus=system.basis.omega)
    raise RangeError(
        "no uncertainty set: pass beta=..., weight=... or uncertainty=UncertaintySet..., "
        "or give [uncertainty] beta in the spec file."
    )


def _base_loop(system: Problem | DisturbanceModel, model: DisturbanceModel) -> Loop:
    """The nominal loop with the problem's signals, or the default excitation."""
    if isinstance(system, Problem):
        loop = Loop.from_problem(system, delta=None)
        if loop.exo.exact_capable and (loop.disturbance is not None or loop.reference is not None):
            return loop
        return Loop(loop.plant, default_excitation(model), x0=loop.x0)
    return Loop(model.plant, default_excitation(model))


def _members(
    system: Problem | DisturbanceModel,
    data: LoopData,
    model: DisturbanceModel,
    uset: UncertaintySet,
    *,
    samples: int,
    seed: int,
    structured: bool,
    extra: Sequence[Any],
    orders: Sequence[int],
    eps: float,
) -> list[DeltaSpec]:
    specs: list[DeltaSpec] = []
    harmonics = [float(w) for w in model.basis.omega]
    peak = data.peak if math.isfinite(data.peak) and data.peak > 0 else None
    freqs = harmonics + ([peak] if peak is not None else [])
    if structured:
        w = np.asarray(freqs, dtype=float)
        g = data.K_L.freqresp(w) * uset.shaping.freqresp(w)
        specs += structured_deltas(freqs, list(g), harmonics, eps=eps)
    specs += [DeltaSpec(f"family-{i}", "family", d, None) for i, d in enumerate(uset.members)]
    given: list[Any] = list(extra)
    if isinstance(system, Problem) and system.uncertainty.delta is not None:
        given.insert(0, system.uncertainty.delta)
    specs += [
        DeltaSpec(f"given-{i}", "given", as_siso(d, f"extra[{i}]"), None)
        for i, d in enumerate(given)
    ]
    mags = [abs(p) for p in model.plant.poles() if abs(p) > 0]
    ref = freqs + mags
    band = (min(ref) / 10.0, max(ref) * 10.0) if ref else (1e-2, 1e2)
    rng = np.random.default_rng(seed)
    specs += random_deltas(rng, samples, band=band, orders=orders, eps=eps)
    return specs


def _trace(
    loop: Loop,
    model: DisturbanceModel,
    L: NDArray[np.float64],
    delta: Siso,
    abscissa: float,
    t_final: float,
) -> SimResult | None:
    """The simulator's run with Δ (exact engine).

    An unstable loop is run for at most 300/abscissa seconds (e grows by at most e³⁰⁰,
    far from overflow), rounded down to whole periods and at least two periods.
    """
    period = model.basis.period
    horizon = t_final
    if abscissa > 0:
        horizon = min(t_final, max(2.0 * period, 300.0 / abscissa))
        horizon = max(2.0 * period, period * math.floor(horizon / period))
    try:
        return simulate(loop, DobAfc(model, L), delta=delta.to_plant(), t_final=horizon)
    except SimulationError:
        return None


def verify_robustness(
    model_or_problem: Problem | DisturbanceModel,
    design: Any,
    *,
    beta: float | None = None,
    weight: Any = None,
    uncertainty: UncertaintySet | None = None,
    samples: int = 1000,
    seed: int = 0,
    scheduler: Any = None,
    structured: bool = True,
    worst_case: bool = True,
    t_final: float | None = None,
    progress: bool = False,
    extra: Sequence[Any] = (),
    orders: Sequence[int] = DEFAULT_ORDERS,
    chunk_size: int = CHUNK_SIZE,
    eps: float = DEFAULT_EPS,
    search_starts: int = 3,
    search_maxfev: int = 150,
    baseline: bool = True,
) -> RobustnessReport:
    """Test Corollary 4.1 for a DOB-AFC gain on random, structured and worst-case Δ.

    Parameters
    ----------
    model_or_problem : Problem or DisturbanceModel
        A spec (its signals drive the time-domain runs, its ``[uncertainty]`` gives the
        default set and its ``delta`` an extra member) or a nominal model. Without
        signals, or with one the exact engine cannot generate (an angle-driven d), the
        runs use :func:`default_excitation`, entering the plant's disturbance path.
    design : GainDesign or array_like
        The gain L_d (a GainDesign also supplies the model, method and certificate).
    beta : float, optional
        The set ‖Δ‖∞ < β.
    weight : transfer-function-like, optional
        The set |Δ(jω)| ≤ |W(jω)|.
    uncertainty : UncertaintySet, optional
        Any set, e.g. :meth:`UncertaintySet.from_family`.
    samples : int
        Random members (the structured ones come on top).
    seed : int
        Seed of ``numpy.random.default_rng`` for the random members.
    scheduler : None, str, distributed.Client or cluster
        Where to evaluate (:mod:`afcsynth.robust.executor`): in-process by default,
        ``"tcp://…"`` for a Dask cluster.
    structured : bool
        Include the structured members (gains, lags, all-passes, resonances, aligned).
    worst_case : bool
        Construct a destabiliser (β‖K_L‖∞ ≥ 1) or search for the worst Δ, and simulate it.
    t_final : float, optional
        Horizon of the time-domain runs (default: the spec's, else 100 s; ≥ 2 periods).
    progress : bool
        Show a tqdm bar.
    extra : sequence of transfer-function-like
        More Δ to evaluate as given (not rescaled).
    orders : sequence of int
        Orders of the random Δ̃.
    chunk_size : int
        Members per task (:data:`afcsynth.robust.executor.CHUNK_SIZE`, 500, by default);
        the same chunks, and so the same numbers, on every scheduler.
    eps : float
        Members have size at most 1 − ε.
    search_starts, search_maxfev : int
        Effort of the worst-case search.
    baseline : bool
        Also run every member without the AFC and judge a converged member whose tail
        error exceeds that baseline as :attr:`Verdict.WORSE` (failed).

    Returns
    -------
    RobustnessReport

    Raises
    ------
    RangeError
        For no uncertainty set, two sets, or a negative sample count.
    DimensionError
        For a gain of the wrong size, or a design made on another basis.
    UnsupportedSystemError
        For a ``system`` that is neither a Problem nor a DisturbanceModel.
    ExecutorError
        For an unusable scheduler.

    Examples
    --------
    >>> import afcsynth as afc
    >>> from afcsynth.synthesis import hinf_fast
    >>> problem = afc.load_spec("4.3")
    >>> design = hinf_fast(problem.model(), beta=0.5)
    >>> report = verify_robustness(problem, design, samples=20, worst_case=False)
    >>> report.all_converged, report.small_gain < 1
    (True, True)
    """
    model, L, method, certified = _resolve_design(model_or_problem, design)
    uset = _resolve_set(model_or_problem, uncertainty, beta, weight)
    if certified and isinstance(design, GainDesign):
        certified = claim_implies(design, uset)
    if samples < 0:
        raise RangeError(f"samples must be ≥ 0, got {samples}.")
    tf = t_final
    if tf is None:
        tf = model_or_problem.simulation.t_final if isinstance(model_or_problem, Problem) else 100.0
    loop = _base_loop(model_or_problem, model)
    data = loop_data(model, L, uset, loop, t_final=float(tf))
    specs = _members(
        model_or_problem,
        data,
        model,
        uset,
        samples=samples,
        seed=seed,
        structured=structured,
        extra=extra,
        orders=orders,
        eps=eps,
    )
    table, info = run_chunks(
        data, specs, scheduler=scheduler, chunk_size=chunk_size, progress=progress
    )
    if baseline and len(table):
        table = table.judged_against(baseline_tail(data, table.deltas))
    wc: WorstCase | None = None
    if worst_case:
        wc = construct_destabilizer(data, eps=eps)
        if wc is None:
            harmonics = [float(w) for w in model.basis.omega]
            peak = [data.peak] if math.isfinite(data.peak) and data.peak > 0 else []
            wc = worst_case_search(
                data, harmonics + peak, starts=search_starts, maxfev=search_maxfev, eps=eps
            )
        wc = wc.with_trace(_trace(loop, model, L, wc.delta, wc.abscissa, float(tf)))
    kl_norm, kl_peak = data.K_L.hinf()
    return RobustnessReport(
        uncertainty=uset,
        method=method,
        L=L,
        K_L=data.K_L,
        hinf_KL=kl_norm,
        peak_frequency=kl_peak,
        small_gain=data.small_gain,
        certified=certified,
        nominal_abscissa=nominal_abscissa(data),
        table=table,
        worst_case=wc,
        seed=int(seed),
        random_samples=int(samples),
        t_final=float(tf),
        executor=info,
    )


def verify_command(
    spec_path: str | Path,
    design_json_path: str | Path,
    samples: int = 1000,
    seed: int = 0,
    scheduler: Any = None,
    *,
    progress: bool = False,
) -> tuple[RobustnessReport, int]:
    """What ``afcsynth verify SPEC --design D.json --samples N`` runs.

    Parameters
    ----------
    spec_path : str or Path
        A spec file or a built-in example name (``4.3``); its ``[uncertainty]`` gives β
        or W.
    design_json_path : str or Path
        A design written by ``afcsynth design … --out D.json`` (keys ``L``, ``basis``,
        ``method``, ``certificate``).
    samples, seed, scheduler :
        As for :func:`verify_robustness`.
    progress : bool
        Show a tqdm bar.

    Returns
    -------
    (RobustnessReport, int)
        The report and the exit code: 0 when every member (and the worst case)
        converges, 1 otherwise.

    Raises
    ------
    SpecError
        If the spec or the design file cannot be read, the design's basis differs from
        the spec's, or the spec has no ``[uncertainty]``.
    """
    problem = load_spec(spec_path)
    path = Path(design_json_path)
    text = read_text(path)
    try:
        design = GainDesign.from_json(text, model=problem.model())
    except SpecError as exc:
        raise SpecError(str(exc), str(path)) from exc
    unc = problem.uncertainty
    if unc.beta is None and unc.weight is None and unc.family is None:
        raise SpecError(
            "has no beta, weight or family; add [uncertainty] beta = ...", "uncertainty"
        )
    uset = None
    if unc.beta is None and unc.weight is None:  # a family: the W of the design's own fit
        import json

        from afcsynth.robust.spec_weight import family_uncertainty

        rec = json.loads(text).get("weight_fit")
        order = rec.get("order") if isinstance(rec, dict) else None
        uset = family_uncertainty(problem, order if isinstance(order, int) else None)
    try:
        report = verify_robustness(
            problem, design, uncertainty=uset, samples=samples, seed=seed,
            scheduler=scheduler, progress=progress,
        )  # fmt: skip
    except DimensionError as exc:
        raise SpecError(str(exc), str(path)) from exc
    return report, report.exit_code

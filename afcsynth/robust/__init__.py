"""Robustness verification of DOB-AFC gains: Monte Carlo and worst-case Δ (Section 4.4).

Corollary 4.1 (Theorem 3.7 for the gradient AFC) guarantees convergence of e for every
stable additive plant error ‖Δ‖∞ < β once ‖K_L‖∞ < 1/β. :func:`verify_robustness`
tests the guarantee on the loop of eq. (4.36) with thousands of Δ — random, structured,
from a family of plants, or given — judged by closed-loop eigenvalues and a
time-domain run, dispatched through Dask (in-process by default, a cluster given
``scheduler="tcp://…"``), and adds a worst case: a constructed destabiliser when the
small-gain condition fails, an optimised search when it holds.

Modules, in the order of the data flow:

=================  ===================================================================
``siso``           :class:`Siso`, the light realisation of Δ(s) and W(s)
``cover``          rigorous bounds of |G(jω)| between grid points (the weight's proof)
``weight_shape``   the stable, minimum-phase section cascade of a fitted W
``weights``        :func:`fit_weight`: the tightest W of a given order over a family
``family``         :class:`PlantFamily`: plants, samplers, measured responses
``uncertainty``    :class:`UncertaintySet`: ‖Δ‖∞ < β or |Δ| ≤ |W|, from a family
``shapes``         elementary Δ̃: gain, lag, all-pass, resonance, biquad
``sampling``       :class:`DeltaSpec`; seeded random and structured members
``hinf_stack``     ‖Δ_i‖∞ of a stack of members, certified as :func:`afcsynth.hinf_norm`
``batch``          shared :class:`LoopData`; batched closed loops, eigenvalues, margins
``propagation``    the exact runs of a stack: whole RMS windows per batched product
``verdict``        :class:`Verdict`, :class:`SampleTable` (per-member numbers)
``baseline``       the tail error without the AFC, which a member must beat
``evaluate``       :func:`evaluate_chunk`, the unit of work a Dask task runs
``executor``       :func:`run_chunks`: synchronous, threads or a distributed cluster
``worst_case``     :func:`construct_destabilizer`, :func:`worst_case_search`
``report``         :class:`RobustnessReport`
``verify``         :func:`verify_robustness`, :func:`verify_command` (the CLI's)
``family_check``   :func:`verify_family`: every member of a family (``verify --family``)
``spec_weight``    the W a spec's family implies (``design``, ``certify --spec``, studies)
``studies``        :func:`tradeoff`: decay rate against the certified bound, constraints
``plots``          :func:`plot_nyquist`, :func:`plot_rms_histogram`
=================  ===================================================================
"""

from afcsynth.robust.batch import LoopData, loop_data
from afcsynth.robust.evaluate import evaluate_chunk
from afcsynth.robust.executor import ExecutorError, ExecutorInfo, run_chunks
from afcsynth.robust.family import PlantFamily
from afcsynth.robust.family_check import FamilyReport, verify_family
from afcsynth.robust.report import EXIT_NOT_ROBUST, EXIT_ROBUST, RobustnessReport
from afcsynth.robust.sampling import DeltaSpec, random_deltas, structured_deltas
from afcsynth.robust.siso import Siso, as_siso
from afcsynth.robust.uncertainty import UncertaintySet
from afcsynth.robust.verdict import SampleResult, SampleTable, Verdict, classify
from afcsynth.robust.verify import default_excitation, verify_command, verify_robustness
from afcsynth.robust.weights import WeightFit, WeightFitError, fit_weight, fit_weight_response
from afcsynth.robust.worst_case import (
    WorstCase,
    construct_destabilizer,
    nominal_abscissa,
    worst_case_search,
)

__all__ = [
    "EXIT_NOT_ROBUST",
    "EXIT_ROBUST",
    "DeltaSpec",
    "ExecutorError",
    "ExecutorInfo",
    "FamilyReport",
    "LoopData",
    "PlantFamily",
    "RobustnessReport",
    "SampleResult",
    "SampleTable",
    "Siso",
    "UncertaintySet",
    "Verdict",
    "WeightFit",
    "WeightFitError",
    "WorstCase",
    "as_siso",
    "classify",
    "construct_destabilizer",
    "default_excitation",
    "evaluate_chunk",
    "fit_weight",
    "fit_weight_response",
    "loop_data",
    "nominal_abscissa",
    "random_deltas",
    "run_chunks",
    "structured_deltas",
    "verify_command",
    "verify_family",
    "verify_robustness",
    "worst_case_search",
]

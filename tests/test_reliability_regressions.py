"""Campaign cases that once failed (issue 8: failing seeds become regression tests).

Each case is case ``i`` of ``reliability.synthesis.campaign_case(20261213, i)``; the
comment says how it failed before. Every one must now give a design whose certificate
passes ``verify_certificate`` and whose claim an independent norm computation confirms.
"""

from __future__ import annotations

import pytest

import afcsynth as afc
from reliability.synthesis import METHODS, campaign_case

CASES = [
    # the check formed A_L = A_d − L_dC_d first: rounding ~u|P||L_d||C_d| hid the margin
    (8, "hinf_fast"),
    (78, "hinf_fast"),  # ... and even made the floating LMI look indefinite
    (26, "hinf_fast"),  # X_C singular at the largest decay: the decay search now avoids it
    (155, "hinf_fast"),  # margin below the rounding estimate at every decay tried
    (48, "hinf_shifted"),  # SDP point uncertified after two decay back-offs
    (149, "hinf_shifted"),  # SDP failed, then its closed-form fallback was uncertified
    (13, "hinf_unshifted"),  # Clarabel SolverError, no fallback for the unshifted LMI
    (354, "hinf_unshifted"),  # Clarabel reported a feasible LMI infeasible
    (979, "hinf_unshifted"),  # optimal_inaccurate
    (86, "hinf_unshifted"),  # SDP point uncertified (decay LMI below rounding)
]


@pytest.mark.parametrize(("case", "method"), CASES)
def test_once_failing_case_is_now_certified(case: int, method: str) -> None:
    plant, basis, ratio = campaign_case(20261213, case)
    model = afc.reparameterize(plant, basis)
    beta = 1.0 / (ratio * model.interpolation_bound)
    design = METHODS[method](model, beta)
    assert design.certified, design.certificate_report
    cert = design.certificate
    assert cert is not None
    assert cert.gamma < 1.0 / beta
    assert cert.formulation == ("unshifted" if method == "hinf_unshifted" else "shifted")
    value, _ = afc.hinf_norm(design.K_L)
    assert value < cert.gamma  # an independent computation agrees with the claim
    assert design.spectral_abscissa < -cert.alpha

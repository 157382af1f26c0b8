"""Sampled-data DOB-AFC: the plant sampled with hold and delay, discrete synthesis and
certificates (issue 17).

Data flow, in module order::

    sampling     Plant ─ZOH + delay τ─▶ SampledPlant P̄1(z); rotation A_z; Nyquist check
    model        discretize(plant, basis, sample_time=, delay=, form=) ─▶ DiscreteModel
    synthesis    dplace, dkalman, design_discrete(model, method, **options)
    hinf         dhinf: the discrete bounded real lemma with decay radius ρ (cvxpy or Riccati)
    riccati      riccati_infimum, riccati_gain: discrete H∞ by DAREs (no SDP), certificate P
    weighted     prove_weighted: ‖W K_L‖∞ on the unit circle for a discrete weight W(z)
    result       DiscreteGainDesign (to_json / from_json)
    certificate  verify_discrete_certificate (no solver): every stored claim re-proved
    certificate_data  DiscreteCertificate with its optional WeightedClaim and DiskClaim
    proofs       the rigorous LMIs: BRL, weighted cascade, disk (rounding-aware Cholesky)
    bounds       rigorous matrix exponential and P̄1(e^{jω_kT_s}) enclosures
    observer     controller_matrices(design): the implementable e → u recursion

``import afcsynth.discrete`` loads neither cvxpy nor python-control; ``dhinf`` loads cvxpy
on first use.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from afcsynth.discrete.certificate import (
    DiscreteCertificate,
    DiskClaim,
    WeightedClaim,
    verify_discrete_certificate,
)
from afcsynth.discrete.model import FORMS, DiscreteModel, discretize
from afcsynth.discrete.observer import controller_matrices, controller_state_space
from afcsynth.discrete.result import DISCRETE_DESIGN_KIND, DiscreteGainDesign
from afcsynth.discrete.sampling import (
    NyquistWarning,
    SampledPlant,
    check_nyquist,
    sample_plant,
    split_delay,
)
from afcsynth.discrete.synthesis import (
    DISCRETE_METHODS,
    design_discrete,
    discrete_default_poles,
    dkalman,
    dplace,
)
from afcsynth.discrete.verify import verify_discrete_file

if TYPE_CHECKING:
    from afcsynth.discrete.hinf import dhinf, discrete_infimum
    from afcsynth.discrete.riccati import riccati_gain, riccati_infimum
    from afcsynth.discrete.weighted import WeightedDiscreteProof, prove_weighted

__all__ = [
    "DISCRETE_DESIGN_KIND",
    "DISCRETE_METHODS",
    "FORMS",
    "DiscreteCertificate",
    "DiscreteGainDesign",
    "DiscreteModel",
    "DiskClaim",
    "NyquistWarning",
    "SampledPlant",
    "WeightedClaim",
    "WeightedDiscreteProof",
    "check_nyquist",
    "controller_matrices",
    "controller_state_space",
    "design_discrete",
    "dhinf",
    "discrete_default_poles",
    "discrete_infimum",
    "discretize",
    "dkalman",
    "dplace",
    "prove_weighted",
    "riccati_gain",
    "riccati_infimum",
    "sample_plant",
    "split_delay",
    "verify_discrete_certificate",
    "verify_discrete_file",
]

_LAZY = {
    "dhinf": "hinf",
    "discrete_infimum": "hinf",
    "riccati_gain": "riccati",
    "riccati_infimum": "riccati",
    "WeightedDiscreteProof": "weighted",
    "prove_weighted": "weighted",
}


def __getattr__(name: str) -> Any:
    """Load the solver-backed names on first use."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'afcsynth.discrete' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"afcsynth.discrete.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

"""afcsynth — re-parameterised AFC and robust DOB-AFC gain synthesis.

Implements the adaptive feedforward control (AFC) and DOB-AFC of the thesis "A new
Adaptive Approach to the Repetitive Controller Design" (chapters 2–4). The data flow is
Plant + HarmonicBasis → :func:`reparameterize` → DisturbanceModel → gain synthesis →
certificate → simulation (see DESIGN.md).
"""

from afcsynth.errors import (
    AfcsynthError,
    AssumptionA33Error,
    AssumptionA34Error,
    DimensionError,
    HarmonicSetError,
    ImproperSystemError,
    InfeasibleBoundError,
    NonFiniteError,
    SimulationError,
    SpecError,
    SynthesisError,
    UnobservablePairError,
    UnstablePlantError,
    UnsupportedSystemError,
)
from afcsynth.harmonics import HarmonicBasis
from afcsynth.norms import hinf_norm, sigma_max
from afcsynth.plant import OutputInjection, Plant, StabilizedPlant
from afcsynth.reparam import (
    DisturbanceModel,
    EstimatorModel,
    reparameterize,
    reparameterize_estimator,
)
from afcsynth.robust import RobustnessReport, verify_robustness
from afcsynth.signals import AngleProfile, FourierSignal, PiecewiseLinearSignal, project
from afcsynth.simulate import SimResult, simulate
from afcsynth.spec import Problem, load_spec

__version__ = "0.1.0"

__all__ = [
    "AfcsynthError",
    "AngleProfile",
    "AssumptionA33Error",
    "AssumptionA34Error",
    "DimensionError",
    "DisturbanceModel",
    "EstimatorModel",
    "FourierSignal",
    "HarmonicBasis",
    "HarmonicSetError",
    "ImproperSystemError",
    "InfeasibleBoundError",
    "NonFiniteError",
    "OutputInjection",
    "PiecewiseLinearSignal",
    "Plant",
    "Problem",
    "RobustnessReport",
    "SimResult",
    "SimulationError",
    "SpecError",
    "StabilizedPlant",
    "SynthesisError",
    "UnobservablePairError",
    "UnstablePlantError",
    "UnsupportedSystemError",
    "__version__",
    "hinf_norm",
    "load_spec",
    "project",
    "reparameterize",
    "reparameterize_estimator",
    "sigma_max",
    "simulate",
    "verify_robustness",
]

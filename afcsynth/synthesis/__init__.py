"""Synthesis of the DOB-AFC observer gain L_d (thesis eq. 4.28): every method returns a
:class:`GainDesign`.

=================  ====================================================================
``place``          eigenvalue assignment (Example 4.3), default poles −σ ± jkω_1
``uido``           the augmented unknown-input disturbance observer (4.13)–(4.14)
``kalman``         steady-state Kalman gain via the algebraic Riccati equation
``gradient``       L_d = γ C_dᵀ, the gradient AFC (3.34) as a special case
``best_gradient_gamma``  the γ of fastest convergence (Table 3.1, Fig. 3.23)
``hinf``           LMI/H∞ synthesis with cvxpy + Clarabel (shifted, unshifted, weighted)
``hinf_fast``      the shifted LMI optimum in closed form (no SDP), for large N
``refine``         casadi/IPOPT search for a faster gain under the same H∞ bound
=================  ====================================================================
"""

from afcsynth.synthesis.design import Diagnostics, GainDesign, Status
from afcsynth.synthesis.eigen import AugmentedObserverDesign, default_poles, place, uido
from afcsynth.synthesis.fast import hinf_fast, shifted_gramians, shifted_infimum
from afcsynth.synthesis.gradient import best_gradient_gamma, gradient
from afcsynth.synthesis.kalman import kalman
from afcsynth.synthesis.lmi import hinf, lmi_infimum
from afcsynth.synthesis.refine import refine

__all__ = [
    "AugmentedObserverDesign",
    "Diagnostics",
    "GainDesign",
    "Status",
    "best_gradient_gamma",
    "default_poles",
    "gradient",
    "hinf",
    "hinf_fast",
    "kalman",
    "lmi_infimum",
    "place",
    "refine",
    "shifted_gramians",
    "shifted_infimum",
    "uido",
]

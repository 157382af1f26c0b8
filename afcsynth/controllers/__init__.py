"""Controller blocks of the thesis's schemes, one module per family (DESIGN.md, "Simulator").

Every block takes the measured error e_m = e − ξ and returns u; blocks built on the
regression (3.24) carry an internal copy of the NOMINAL P̄1 (eqs. 3.57, 4.29).

========================  =========================  ======  ==========
block                     equations                  LTI     engine
========================  =========================  ======  ==========
:class:`DobAfc`           (4.21)–(4.23), (4.28)      yes     exact
:class:`GradientAfc`      (3.34), (3.38)             no      ODE
:class:`PseudoGradientAfc` (3.27), (3.29)            no      ODE
:class:`LeastSquaresAfc`  (3.41), (3.42)             no      ODE
:class:`LinearController` any K(s), e.g. (3.30)      yes     exact
========================  =========================  ======  ==========

The gradient and LS blocks take ``regressor="steady_state"`` (ψ1 = M1 φ, eq. 3.23) or
``"filtered"`` (ψ1 = P̄1(s)[φ] from rest).
"""

from afcsynth.controllers.base import (
    BlockMatrices,
    Controller,
    Estimates,
    LTIController,
    Window,
    normalize_windows,
)
from afcsynth.controllers.dob_afc import DobAfc, theta_from_observer
from afcsynth.controllers.from_spec import (
    IMPLEMENTED_SCHEMES,
    controller_from_spec,
    dob_afc_from_gain,
)
from afcsynth.controllers.gradient import GradientAfc
from afcsynth.controllers.least_squares import LeastSquaresAfc
from afcsynth.controllers.linear import LinearController
from afcsynth.controllers.nominal import REGRESSOR_FORMS, RegressorForm
from afcsynth.controllers.pseudo_gradient import PseudoGradientAfc
from afcsynth.controllers.regressor import Regressor

__all__ = [
    "IMPLEMENTED_SCHEMES",
    "REGRESSOR_FORMS",
    "BlockMatrices",
    "Controller",
    "DobAfc",
    "Estimates",
    "GradientAfc",
    "LTIController",
    "LeastSquaresAfc",
    "LinearController",
    "PseudoGradientAfc",
    "Regressor",
    "RegressorForm",
    "Window",
    "controller_from_spec",
    "dob_afc_from_gain",
    "normalize_windows",
    "theta_from_observer",
]

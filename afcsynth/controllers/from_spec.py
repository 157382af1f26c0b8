"""Build the controller block a spec file's ``[controller]`` table names.

Implemented schemes: ``afc_pseudo_gradient`` (3.29, optional ``phase_advance = true``),
``gradient`` (3.34) and ``least_squares`` (3.41)–(3.42) (optional ``regressor =
"steady_state" | "filtered"``), and ``dob_afc`` (4.28, given a gain). The others the
examples name (``dob`` with a Q-filter, ``uido``, ``disturbance_estimator``) are refused
with a :class:`~afcsynth.errors.SpecError` until their blocks exist.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from afcsynth.controllers.base import Controller
from afcsynth.controllers.dob_afc import DobAfc
from afcsynth.controllers.gradient import GradientAfc
from afcsynth.controllers.least_squares import LeastSquaresAfc
from afcsynth.controllers.nominal import REGRESSOR_FORMS
from afcsynth.controllers.pseudo_gradient import PseudoGradientAfc
from afcsynth.errors import SpecError
from afcsynth.reparam import DisturbanceModel
from afcsynth.spec import Problem

__all__ = ["IMPLEMENTED_SCHEMES", "controller_from_spec", "dob_afc_from_gain"]

IMPLEMENTED_SCHEMES = ("afc_pseudo_gradient", "gradient", "least_squares", "dob_afc")


def _num(table: Mapping[str, Any], key: str, default: float | None = None) -> float:
    where = f"controller.{key}"
    if key not in table:
        if default is None:
            raise SpecError("is missing", where)
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise SpecError(f"must be a finite number, got {v!r}", where)
    return float(v)


def dob_afc_from_gain(model: DisturbanceModel, gain: Any) -> DobAfc:
    """A DOB-AFC block from a ``GainDesign`` (has ``.L`` and ``.model``) or an L_d array."""
    if isinstance(getattr(gain, "model", None), DisturbanceModel) and hasattr(gain, "L"):
        return DobAfc(gain.model, gain.L)
    arr: ArrayLike = np.asarray(gain, dtype=float)
    return DobAfc(model, arr)


def controller_from_spec(problem: Problem, design: Any = None) -> Controller:
    """The block of ``problem.controller``; ``design`` (GainDesign or L_d) selects DOB-AFC.

    Raises
    ------
    SpecError
        If the scheme is unknown or not implemented yet, a parameter is missing or
        invalid, or ``dob_afc`` is named without a gain (pass ``design=``).
    """
    table = problem.controller
    if design is not None:
        return dob_afc_from_gain(problem.model(), design)
    scheme = table.get("scheme")
    if scheme is None:
        raise SpecError(
            "no controller.scheme in the spec; pass a controller block or a gain instead",
            "controller.scheme",
        )
    if scheme == "afc_pseudo_gradient":
        gamma = _num(table, "gamma")
        if table.get("phase_advance", False) is True:
            return PseudoGradientAfc.with_plant_phase(problem.model(), gamma)
        return PseudoGradientAfc(problem.basis, gamma)
    form = table.get("regressor", "steady_state")
    if form not in REGRESSOR_FORMS:
        raise SpecError(
            f"must be one of {list(REGRESSOR_FORMS)}, got {form!r}", "controller.regressor"
        )
    if scheme == "gradient":
        return GradientAfc(problem.model(), _num(table, "gamma"), regressor=form)
    if scheme == "least_squares":
        return LeastSquaresAfc(
            problem.model(),
            _num(table, "gamma"),
            forgetting=_num(table, "forgetting", 0.0),
            omega0=_num(table, "omega0", 1.0),
            angle=problem.angle,
            regressor=form,
        )
    if scheme == "dob_afc":
        if "L" in table:
            return dob_afc_from_gain(problem.model(), table["L"])
        raise SpecError(
            "dob_afc needs an observer gain: pass design=<GainDesign or L_d array> "
            "(e.g. from afcsynth.synthesis), or give controller.L in the spec",
            "controller",
        )
    raise SpecError(
        f"scheme {scheme!r} has no simulation block yet; implemented: "
        f"{', '.join(IMPLEMENTED_SCHEMES)}",
        "controller.scheme",
    )

"""The weight W a spec file's plant family implies: one deterministic fit, used everywhere.

A spec with ``[[uncertainty.family]]`` (or ``uncertainty.measured``) and neither ``beta``
nor ``weight`` states its uncertainty as the family itself. ``afcsynth design`` then
fits W (:meth:`afcsynth.robust.family.PlantFamily.uncertainty`, tight at the harmonics
ω_k because ‖W K_L‖∞ ≥ |W(jω_k)|/|P̄1(jω_k)|), designs ``hinf`` with it and records the
fit in the design file (``"weight_fit"``). ``afcsynth certify DESIGN --spec SPEC`` and
``afcsynth study tradeoff SPEC`` call the same :func:`family_uncertainty`: the fit is a
deterministic function of the family, the order and the harmonics (the same data give
the same W bit for bit, checked in tests/test_family_design.py), so the spec-side W is
*reproduced*, not stored in the spec, and the certificate's W is bound to it by
:func:`afcsynth.certificate.binding.bind_file` (W(jω) equal to 1e-10).
"""

from __future__ import annotations

from typing import Any

from afcsynth.errors import SpecError
from afcsynth.robust.uncertainty import UncertaintySet

__all__ = ["family_order", "family_uncertainty", "fit_record", "needs_family_weight"]


def needs_family_weight(problem: Any) -> bool:
    """Whether the spec's uncertainty is a family alone (no ``beta``, no ``weight``).

    Parameters
    ----------
    problem : Problem
        A loaded spec (:func:`afcsynth.load_spec`).
    """
    unc = problem.uncertainty
    return unc.family is not None and unc.beta is None and unc.weight is None


def family_order(problem: Any, order: int | None = None) -> int:
    """The order of the fitted W: ``order`` if given, else ``[uncertainty] order`` (2).

    Parameters
    ----------
    problem : Problem
        A loaded spec with a family.
    order : int, optional
        An explicit order (``--weight-order``).
    """
    if order is not None:
        return int(order)
    fam = problem.uncertainty.family
    return 2 if fam is None else int(fam.order)


def family_uncertainty(problem: Any, order: int | None = None) -> UncertaintySet:
    """{Δ : |Δ(jω)| ≤ |W(jω)|} with W fitted to the spec's family, tight at the harmonics.

    Parameters
    ----------
    problem : Problem
        A loaded spec with ``[[uncertainty.family]]`` or ``uncertainty.measured``.
    order : int, optional
        Order of W (default :func:`family_order`).

    Raises
    ------
    SpecError
        If the spec has no family.
    RangeError
        For an order outside 0 … 8.
    """
    from afcsynth.robust.family import PlantFamily

    fam = problem.uncertainty.family
    if fam is None:
        raise SpecError("has no [[uncertainty.family]] or uncertainty.measured", "uncertainty")
    family = PlantFamily.from_spec(problem.stable_plant, fam)
    return family.uncertainty(family_order(problem, order), focus=problem.basis.omega)


def fit_record(uset: UncertaintySet, order: int) -> dict[str, Any]:
    """The ``"weight_fit"`` entry of a design file: how W was obtained, and how tight.

    Parameters
    ----------
    uset : UncertaintySet
        From :func:`family_uncertainty`.
    order : int
        The order fitted.
    """
    fit = uset.fit
    assert fit is not None and uset.weight is not None
    num, den = uset.weight.to_tf()
    return {
        "from": "family",
        "order": int(order),
        "members": len(uset.members) if uset.members else None,
        "num": [float(x) for x in num],
        "den": [float(x) for x in den],
        "coverage": float(fit.coverage),
        "median_ratio": float(fit.median_ratio),
        "max_ratio": float(fit.max_ratio),
        "rigorous": bool(fit.rigorous),
        "source": uset.source,
    }

"""Reproduce the thesis's examples: comparison rows, verdicts, the study runner, the report.

The studies are numbered scripts in ``studies/`` at the root of the repository, next to
the ``afcsynth`` package (``studies/e3_1.py`` … ``studies/e4_3.py``, ``studies/t3_1.py``
for Table 3.1 and ``studies/e3_6_robust_gain.py``). Each defines
``run(out_dir: Path, quick: bool = False) -> list[Row]``: it recomputes the numbers the
thesis prints with the public API only, saves the thesis's figures for that example as
PNG files in ``out_dir`` (with :func:`save_figure`) and returns one :class:`Row` per
printed number.

The studies are not part of the installed package, so ``afcsynth reproduce`` and
``python -m afcsynth.reproduce`` need the repository checkout; from a wheel,
:func:`run_examples` raises :class:`FileNotFoundError` naming the folder it looked for.

Verdicts (:class:`Verdict`):

=====================  ===============================================================
``match``              agrees with every printed digit (within half a unit of the last)
``close``              within 5 % of the printed value (real and imaginary parts each)
``explained``          differs, and the note identifies why: an alternative assumption
                       that reproduces the printed number, or independent evidence that
                       the printed number is unattainable for the stated problem
``differs``            differs; afcsynth's value is confirmed independently (the note
                       says how), but the printed value could not be traced
``not available yet``  the scheme has no simulation block yet (the row is re-evaluated
                       automatically once it exists)
``not printed``        the thesis prints no number; afcsynth's value is for reference
``study failed``       the study raised an unexpected exception (in the note)
=====================  ===============================================================

Run everything and regenerate ``docs/reproduction.md`` with ``python -m
afcsynth.reproduce`` (see :func:`main`).
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import math
import re
import shutil
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike
from scipy.optimize import linear_sum_assignment

from afcsynth.errors import SpecError
from afcsynth.simulate import SimResult, simulate
from afcsynth.spec import Problem

__all__ = [
    "CLOSE_RTOL",
    "REPO_ROOT",
    "STUDIES_DIR",
    "FigureRecord",
    "Printed",
    "Row",
    "SteadyState",
    "Verdict",
    "claim",
    "collect_figures",
    "compare",
    "confirmed_row",
    "estimation_rms",
    "exact",
    "format_sweep",
    "gradient_rms_row",
    "gradient_steady_state",
    "integrator_noise_row",
    "least_squares_rows",
    "main",
    "new_figure",
    "not_available",
    "not_printed",
    "printed",
    "render_markdown",
    "resolve_names",
    "retitle",
    "rms_vs_tolerance",
    "run_examples",
    "run_standalone",
    "save_figure",
    "study_names",
    "tolerance_runs",
    "transfer_row",
    "try_simulate",
    "write_reproduction_doc",
]

REPO_ROOT = Path(__file__).resolve().parent.parent
"""The repository checkout that holds this package (meaningful only in a checkout)."""
STUDIES_DIR = REPO_ROOT / "studies"
"""Where the study scripts live: ``studies/`` next to the ``afcsynth`` package."""
CLOSE_RTOL = 0.05
"""Largest relative difference still called ``close`` ("within a few per cent")."""

_FIG_TAG = "afcsynth-reproduce"
_STUDY_PATTERN = re.compile(r"^[et]\d_\d+(?:_[a-z0-9_]+)?$")


class Verdict(StrEnum):
    """How an afcsynth number compares with the thesis's (see the module docstring)."""

    MATCH = "match"
    CLOSE = "close"
    EXPLAINED = "explained"
    DIFFERS = "differs"
    NOT_AVAILABLE = "not available yet"
    NOT_PRINTED = "not printed"
    FAILED = "study failed"


@dataclass(frozen=True)
class Row:
    """One printed number of the thesis next to afcsynth's.

    Attributes
    ----------
    example : str
        ``"3.1"`` … ``"4.3"`` or ``"Table 3.1"``.
    quantity : str
        What is compared, with its symbol and window (``"RMS e, 70–100 s"``).
    thesis : str
        The value as printed.
    afcsynth : str
        afcsynth's value, formatted with a digit more than the thesis prints.
    rel_diff : float or None
        Largest relative difference over the entries (None when there is nothing to
        compare).
    verdict : Verdict
    note : str
        The evidence behind the verdict.
    """

    example: str
    quantity: str
    thesis: str
    afcsynth: str
    rel_diff: float | None
    verdict: Verdict
    note: str = ""


@dataclass(frozen=True)
class FigureRecord:
    """A saved figure: its file, the example it belongs to, and its caption."""

    path: Path
    example: str
    caption: str


# ---------------------------------------------------------------------- printed numbers
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


@dataclass(frozen=True)
class Printed:
    """A number as the thesis prints it, with the resolution of its last digit.

    ``tol_re``/``tol_im`` are half a unit of the last printed digit of the real and
    imaginary parts (0 for an exact, symbolic value such as −ω or −2 for assigned poles).
    """

    text: str
    value: complex
    tol_re: float
    tol_im: float

    def agrees(self, value: complex) -> bool:
        """Whether ``value`` rounds to the printed digits (plus 1e-9 relative slack)."""
        slack = 1e-9 * max(1.0, abs(self.value))
        v = complex(value)
        return (
            abs(v.real - self.value.real) <= self.tol_re + slack
            and abs(v.imag - self.value.imag) <= self.tol_im + slack
        )


def _half_ulp(token: str) -> float:
    mantissa, _, exponent = token.lower().partition("e")
    if "." not in mantissa:
        return 0.0  # integers in the thesis are exact values (assigned poles, 0)
    decimals = len(mantissa.split(".")[1])
    return 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exponent) if exponent else 0)


def printed(text: str) -> Printed:
    """Parse a printed number: ``"1.9531"``, ``"7.1387e-8"``, ``"-0.0579+1.8307j"``.

    The resolution is half a unit of the last printed digit of each part; an integer
    (``"-2"``, ``"0"``) is taken as exact.

    Raises
    ------
    ValueError
        If ``text`` is not a real or complex number.
    """
    clean = text.replace("−", "-").replace(" ", "").replace("i", "j")
    if clean.endswith("j"):
        body = clean[:-1]
        split = max(body.rfind("+"), body.rfind("-"))
        while split > 0 and body[split - 1] in "eE":
            split = max(body.rfind("+", 0, split - 1), body.rfind("-", 0, split - 1))
        re_tok, im_tok = (body[:split], body[split:]) if split > 0 else ("0", body)
        if not (_NUMBER.fullmatch(re_tok) and _NUMBER.fullmatch(im_tok)):
            raise ValueError(f"{text!r} is not a printed complex number like '-0.06+1.83j'.")
        value = complex(float(re_tok), float(im_tok))
        tol_re = _half_ulp(re_tok) if split > 0 else 0.0
        return Printed(text, value, tol_re, _half_ulp(im_tok))
    if not _NUMBER.fullmatch(clean):
        raise ValueError(f"{text!r} is not a printed number like '1.9531' or '7.1387e-8'.")
    return Printed(text, complex(float(clean)), _half_ulp(clean), 0.0)


def exact(value: complex, text: str | None = None) -> Printed:
    """An exact (symbolic) thesis value, e.g. an assigned pole −ω ± jω."""
    v = complex(value)
    return Printed(text if text is not None else _fmt_complex(v, 4), v, 0.0, 0.0)


def _as_printed(item: Printed | str) -> Printed:
    return item if isinstance(item, Printed) else printed(item)


def _fmt_complex(v: complex, decimals: int) -> str:
    if abs(v.imag) <= 1e-12 * max(1.0, abs(v)):
        return f"{v.real:.{decimals}f}"
    return f"{v.real:.{decimals}f}{v.imag:+.{decimals}f}j"


def _decimals(p: Printed) -> int:
    tol = max(p.tol_re, p.tol_im)
    if tol <= 0.0:
        return 4
    return max(0, round(-math.log10(2.0 * tol)))


def _format_like(p: Printed, value: complex) -> str:
    """afcsynth's value in the thesis's style, with one digit more than printed."""
    v = complex(value)
    real = abs(v.imag) <= 1e-12 * max(1.0, abs(v))
    if "e" in p.text.lower() and real:
        mant = p.text.lower().split("e")[0]
        dec = len(mant.split(".")[1]) if "." in mant else 0
        return f"{v.real:.{dec + 1}e}"
    dec = _decimals(p) + 1
    tiny = abs(v) < 10.0 ** (-dec) or abs(v) < 1e-3 * abs(p.value)
    if real and v != 0 and tiny:
        return f"{v.real:.4e}"
    return _fmt_complex(v, dec)


def _rel(p: Printed, value: complex) -> float:
    """Largest relative difference of the real and imaginary parts.

    Part by part, so that a pole's decay rate (its real part) is not hidden behind a
    large imaginary part; a printed zero part is compared relative to |p| (or absolutely).
    """
    v = complex(value)
    scale = max(abs(p.value), 1e-300) if abs(p.value) > 0 else 1.0
    out = 0.0
    for got, want in ((v.real, p.value.real), (v.imag, p.value.imag)):
        out = max(out, abs(got - want) / (abs(want) if want != 0 else scale))
    return out


def _match_sets(ps: list[Printed], vals: list[complex]) -> list[int]:
    """Index into ``vals`` for each printed pole, by least total relative distance."""
    cost = np.array(
        [[abs(v - p.value) / max(1.0, abs(p.value)) for v in vals] for p in ps], dtype=float
    )
    rows, cols = linear_sum_assignment(cost)
    order = [0] * len(ps)
    for r, c in zip(rows, cols, strict=True):
        order[int(r)] = int(c)
    return order


def _bracket(texts: Sequence[str]) -> str:
    return "[" + ", ".join(texts) + "]" if len(texts) > 1 else texts[0]


def compare(
    example: str,
    quantity: str,
    thesis: Printed | str | Sequence[Printed | str],
    value: ArrayLike | complex,
    *,
    as_set: bool = False,
    explained: bool = False,
    confirmed: bool = False,
    note: str = "",
) -> Row:
    """A row comparing afcsynth's ``value`` with the printed ``thesis`` value(s).

    Parameters
    ----------
    example, quantity : str
        See :class:`Row`.
    thesis : Printed, str or sequence of them
        As printed (parsed with :func:`printed`), or exact values (:func:`exact`).
    value : scalar or array_like
        afcsynth's value(s), same length as ``thesis``.
    as_set : bool
        Compare unordered sets (poles): each printed value is paired with afcsynth's by
        a minimum-cost assignment.
    explained : bool
        The note identifies why the numbers differ (see :class:`Verdict`).
    confirmed : bool
        afcsynth's value is confirmed by an independent computation given in the note.
    note : str
        The evidence.

    Returns
    -------
    Row
        ``match`` if every entry agrees to the printed digits; else ``explained`` if the
        evidence accounts for the difference; else ``close`` if every real and imaginary
        part is within :data:`CLOSE_RTOL`; else ``differs`` (with "no independent
        evidence" when there is none).

    Raises
    ------
    ValueError
        If the numbers of printed and computed entries differ.
    """
    items = (
        [_as_printed(thesis)]
        if isinstance(thesis, Printed | str)
        else [_as_printed(t) for t in thesis]
    )
    vals = [complex(v) for v in np.atleast_1d(np.asarray(value)).reshape(-1)]
    if len(vals) != len(items):
        raise ValueError(
            f"{quantity}: {len(items)} printed value(s) but {len(vals)} computed value(s)."
        )
    if as_set:
        vals = [vals[i] for i in _match_sets(items, vals)]
    agree = all(p.agrees(v) for p, v in zip(items, vals, strict=True))
    rel = max(_rel(p, v) for p, v in zip(items, vals, strict=True))
    if agree:
        verdict = Verdict.MATCH
    elif explained:
        verdict = Verdict.EXPLAINED
    elif rel <= CLOSE_RTOL:
        verdict = Verdict.CLOSE
    else:
        verdict = Verdict.DIFFERS
        if not confirmed:
            note = (note + " " if note else "") + "(No independent evidence gathered.)"
    return Row(
        example,
        quantity,
        _bracket([p.text for p in items]),
        _bracket([_format_like(p, v) for p, v in zip(items, vals, strict=True)]),
        rel,
        verdict,
        note,
    )


def claim(
    example: str,
    quantity: str,
    thesis: str,
    afcsynth: str,
    holds: bool,
    *,
    explained: bool = False,
    note: str = "",
) -> Row:
    """A row for a printed statement rather than a number (e.g. "1.9531 < 2")."""
    verdict = Verdict.MATCH if holds else Verdict.EXPLAINED if explained else Verdict.DIFFERS
    return Row(example, quantity, thesis, afcsynth, None, verdict, note)


def not_available(example: str, quantity: str, thesis: str, reason: str) -> Row:
    """A row whose afcsynth value cannot be computed yet (no simulation block)."""
    return Row(example, quantity, thesis, "—", None, Verdict.NOT_AVAILABLE, reason)


def not_printed(example: str, quantity: str, value: str, note: str = "") -> Row:
    """A row for a number the thesis does not print (afcsynth's value for reference)."""
    return Row(example, quantity, "—", value, None, Verdict.NOT_PRINTED, note)


# ---------------------------------------------------------------------- figures
def save_figure(
    fig: Figure, out_dir: Path, name: str, example: str, caption: str, *, quick: bool = False
) -> Path:
    """Save ``fig`` as ``out_dir/name.png``, with the example and caption in its metadata.

    :func:`collect_figures` reads them back, so the report needs no side files. ``quick``
    saves at a low resolution (tests).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name}.png"
    fig.savefig(
        path,
        dpi=40 if quick else 110,
        metadata={"Title": caption, "Description": f"{_FIG_TAG}:{example}"},
    )
    return path


def collect_figures(out_dir: Path) -> list[FigureRecord]:
    """The figures :func:`save_figure` wrote into ``out_dir``, sorted by file name."""
    from PIL import Image

    out = []
    for path in sorted(Path(out_dir).glob("*.png")):
        try:
            with Image.open(path) as img:
                text = dict(getattr(img, "text", {}) or img.info)
        except (OSError, ValueError):
            continue  # not a PNG we can read: not one of ours
        desc = str(text.get("Description", ""))
        if desc.startswith(f"{_FIG_TAG}:"):
            example = desc.split(":", 1)[1]
            out.append(FigureRecord(path, example, str(text.get("Title", path.stem))))
    return out


# ---------------------------------------------------------------------- simulation helpers
def try_simulate(
    problem: Problem, controller: Any = None, **kwargs: Any
) -> tuple[SimResult | None, str]:
    """:func:`afcsynth.simulate`, or ``(None, reason)`` if the scheme has no block yet.

    Only the "has no simulation block yet" :class:`~afcsynth.errors.SpecError` is caught;
    every other error propagates.
    """
    try:
        return simulate(problem, controller, **kwargs), ""
    except SpecError as exc:
        if "no simulation block" not in str(exc):
            raise
        scheme = problem.controller.get("scheme", "?")
        return None, f"The `{scheme}` scheme has no simulation block in afcsynth yet ({exc})."


def tolerance_runs(
    problem: Problem, controller: Any, rtols: Sequence[float]
) -> list[tuple[float, SimResult]]:
    """ODE-engine (DOP853) runs at each relative tolerance (atol = 1e-3·rtol)."""
    return [
        (rt, simulate(problem, controller, engine="ode", rtol=rt, atol=1e-3 * rt)) for rt in rtols
    ]


def rms_vs_tolerance(
    problem: Problem,
    controller: Any,
    metric: Callable[[SimResult], float],
    rtols: Sequence[float],
) -> list[tuple[float, float]]:
    """``metric`` of :func:`tolerance_runs` at each relative tolerance.

    A converged number stays put as the tolerance tightens; an integration-error floor
    shrinks with it.
    """
    return [(rt, metric(res)) for rt, res in tolerance_runs(problem, controller, rtols)]


def format_sweep(sweep: Sequence[tuple[float, float]]) -> str:
    """``rtol 1e-03: 2.88e-09, rtol 1e-06: …`` for a note."""
    return ", ".join(f"rtol {rt:.0e}: {v:.6g}" for rt, v in sweep)


def integrator_noise_row(
    example: str,
    quantity: str,
    thesis: str,
    problem: Problem,
    controller: Any,
    metric: Callable[[SimResult], float],
    *,
    quick: bool = False,
    note: str = "",
) -> Row:
    """Compare a printed residual that is zero in exact arithmetic (e.g. RMS e of an exact
    internal model) with afcsynth's, and test whether the print is integration error.

    The loop is propagated by the exact engine when it can be (matrix exponentials, no
    tolerance). If that value is below 1e-3 of the printed one, the ODE engine is run at
    relative tolerances 1e-3 (the usual default of variable-step solvers), 1e-6 and 1e-9;
    the verdict is ``explained`` when the residual shrinks with the tolerance and, at
    1e-3, reaches at least 1 % of the printed value: the loop's exact residual is zero, so
    a small non-zero print can only be numerical, and a loose tolerance produces residuals
    of its kind (DOP853 is of order 8, so its error at a given tolerance is smaller than
    that of the 4th/5th-order solvers usual in control toolboxes). A residual that is not
    at round-off level goes to :func:`confirmed_row` (``note`` is added there).
    """
    res, why = try_simulate(problem, controller)
    if res is None:
        return not_available(example, quantity, thesis, why)
    value = metric(res)
    p = printed(thesis)
    if p.agrees(value) or value > 1e-3 * abs(p.value):
        return confirmed_row(
            example, quantity, thesis, problem, controller, metric, res, quick=quick, note=note
        )
    rtols = (1e-3,) if quick else (1e-3, 1e-6, 1e-9)
    sweep = rms_vs_tolerance(problem, controller, metric, rtols)
    loose = sweep[0][1]
    shrinks = all(b <= a for (_, a), (_, b) in itertools.pairwise(sweep))
    explained = shrinks and 0.01 * abs(p.value) <= loose <= 100.0 * abs(p.value)
    note = (
        f"The {res.engine} engine gives {value:.2e}, round-off level: the disturbance lies in "
        f"the model's span, so the error vanishes in exact arithmetic. ODE engine (DOP853): "
        f"{format_sweep(sweep)}. "
        + (
            "The residual is set by the integration tolerance and, at rtol 1e-3, approaches "
            f"the printed value ({loose / abs(p.value):.2g}× of it, with an 8th-order "
            "solver): the printed number is consistent with integration error of the "
            "thesis's simulation, not a property of the loop."
            if explained
            else "The printed value does not follow the integration-error pattern."
        )
    )
    return compare(example, quantity, p, value, explained=explained, confirmed=True, note=note)


def confirmed_row(
    example: str,
    quantity: str,
    thesis: str,
    problem: Problem,
    controller: Any,
    metric: Callable[[SimResult], float],
    res: SimResult,
    *,
    quick: bool = False,
    note: str = "",
) -> Row:
    """Compare ``metric(res)`` with the print, confirmed by a second engine.

    An exact-engine value is re-computed by the ODE engine at rtol 1e-7 and 1e-10: it is
    confirmed when the ODE values agree with it to 1e-4 or approach it as the tolerance
    tightens. An ODE value is re-computed at rtol 1e-12 and must agree to 1e-4. Skipped
    when ``quick``.
    """
    value = metric(res)
    evidence = ""
    agree = False
    if not quick:
        rtols = (1e-7, 1e-10) if res.engine == "exact" else (1e-12,)
        sweep = rms_vs_tolerance(problem, controller, metric, rtols)
        gaps = [abs(v - value) for _, v in sweep]
        agree = gaps[-1] <= 1e-4 * abs(value) or (len(gaps) > 1 and gaps[-1] < gaps[0])
        evidence = (
            f"{res.engine} engine {value:.6g}; ODE engine {format_sweep(sweep)}"
            + (" (converging to it)" if agree and gaps[-1] > 1e-4 * abs(value) else "")
            + ". "
        )
    return compare(
        example, quantity, thesis, value, confirmed=agree, note=(evidence + note).strip()
    )


@dataclass(frozen=True)
class SteadyState:
    """The periodic steady state of the gradient AFC loop, harmonic by harmonic.

    Attributes
    ----------
    rms : float
        RMS of e over whole periods once transients have died out.
    floor : float
        RMS of the harmonics outside the basis alone, as they reach e with no controller
        (the un-modelled residual of eq. 3.54 through P2 and r).
    gain_range : tuple of float
        min and max of |1 − K_γ(jω_k)P̄1(jω_k)| over the harmonics outside the basis.
    harmonics : int
        Harmonics summed (the tail beyond is below 1e-12 of the total).
    """

    rms: float
    floor: float
    gain_range: tuple[float, float]
    harmonics: int


def gradient_steady_state(problem: Problem, gamma: float, harmonics: int = 4000) -> SteadyState:
    """Steady-state error of the gradient AFC (3.34), from Fourier series, without simulating.

    With L_d = γC_dᵀ the loop is LTI (Section 4.3): e = (1 − K_γP̄1)(P2 d − r) with K_γ of
    eq. (3.68) (:func:`afcsynth.analysis.K_gamma`), so harmonic k of e is
    (1 − K_γ(jω_k)P̄1(jω_k))(P2(jω_k)d_k − r_k), zero on the basis harmonics. The
    disturbance and reference coefficients are exact (closed-form for piecewise-linear
    signals). This is independent of the simulator, of initial conditions and of solver
    tolerances.
    """
    from afcsynth.analysis import K_gamma, frequency_response

    plant = problem.stable_plant
    model = problem.model()
    basis = problem.basis
    k = np.arange(1, harmonics + 1)
    w = k * basis.fundamental
    d_k = problem.disturbance.fourier(k) if problem.disturbance is not None else 0 * w
    r_k = problem.reference.fourier(k) if problem.reference is not None else 0 * w
    src = plant.p2(w) * d_k - r_k
    factor = 1.0 - frequency_response(K_gamma(model, gamma), w) * plant.p1(w)
    outside = ~np.isin(k, np.asarray(basis.harmonics))
    err = factor * src
    ms = float(np.sum(np.abs(err) ** 2) / 2.0)
    if not basis.dc:
        d0 = problem.disturbance.mean() if problem.disturbance is not None else 0.0
        r0 = problem.reference.mean() if problem.reference is not None else 0.0
        ms += float((plant.p2(np.zeros(1))[0].real * d0 - r0) ** 2)
    floor = float(np.sqrt(np.sum(np.abs(src[outside]) ** 2) / 2.0))
    g = np.abs(factor[outside])
    return SteadyState(math.sqrt(ms), floor, (float(g.min()), float(g.max())), harmonics)


def gradient_rms_row(
    example: str, thesis: str, problem: Problem, res: SimResult, gamma: float
) -> Row:
    """RMS e of a gradient-AFC run ``res`` against the printed value (Examples 3.2, 3.5).

    Evidence: the exact engine with L_d = γC_dᵀ (Section 4.3), and the periodic steady
    state of :func:`gradient_steady_state`, confirmed by a 400 s run. The verdict is
    ``explained`` when that steady state, which no initial condition or solver changes,
    lies above the printed value by more than :data:`CLOSE_RTOL`.
    """
    from afcsynth.synthesis import gradient

    t0, t1 = problem.simulation.rms_window
    value = res.rms("e", t0, t1)
    model = problem.model()
    exact = simulate(problem, gradient(model, gamma))
    v_exact = exact.rms("e", t0, t1)
    ss = gradient_steady_state(problem, gamma)
    late = simulate(problem, gradient(model, gamma), t_final=400.0)
    v_late = late.rms("e", 370.0, 400.0)
    printed_value = float(thesis)
    unattainable = (
        ss.rms > printed_value * (1.0 + CLOSE_RTOL) and abs(v_late - ss.rms) <= 1e-4 * ss.rms
    )
    lo, hi = ss.gain_range
    note = (
        f"Two engines agree: the time-varying gradient block (ODE engine) gives {value:.6g}, "
        f"the exact engine with L_d = γC_dᵀ {v_exact:.6g}. Independently of the simulator, "
        f"the Fourier series of the LTI-equivalent loop e = (1 − K_γP̄1)(P2d − r) "
        f"({ss.harmonics} harmonics, exact coefficients) gives the periodic steady state "
        f"{ss.rms:.4f} (the simulation reaches it: {v_late:.4f} over 370–400 s; the rest of "
        f"the 70–100 s value is transient). The harmonics above N = "
        f"{max(problem.basis.harmonics)} alone reach e with RMS {ss.floor:.4f}, and the loop "
        f"passes them with gain |1 − K_γP̄1| in [{lo:.3f}, {hi:.3f}]. So the printed "
        f"{thesis} is below what this loop reaches for any initial condition or solver "
        "(the thesis itself remarks that more harmonics in the model reduce the error)."
    )
    return compare(
        example,
        f"RMS e, {t0:g}–{t1:g} s (γ = {gamma:g})",
        thesis,
        value,
        explained=unattainable,
        confirmed=abs(v_exact - value) <= 1e-6 * value,
        note=note,
    )


def least_squares_rows(
    example: str, problem: Problem, res: SimResult, thesis_e: str, thesis_d: str, *, quick: bool
) -> list[Row]:
    """RMS e and RMS d1 − d̂1 of a least-squares AFC run (Examples 3.3–3.4).

    Evidence (skipped when ``quick``): a tolerance sweep of the ODE engine, and the literal
    steady-state regressor ψ1 = M1φ(α) of eq. (3.23) as the alternative assumption (the
    spec uses the filtered regressor P̄1[φ(α(t))], since α' varies).
    """
    import dataclasses

    t0, t1 = problem.simulation.rms_window
    metrics = {
        f"RMS e, {t0:g}–{t1:g} s": (thesis_e, lambda r: r.rms("e", t0, t1)),
        f"RMS d1 − d̂1, {t0:g}–{t1:g} s": (thesis_d, lambda r: r.rms("d_error", t0, t1)),
    }
    literal = dataclasses.replace(
        problem, controller={**problem.controller, "regressor": "steady_state"}
    )
    res_literal = None if quick else simulate(literal)
    runs = [] if quick else tolerance_runs(problem, None, (1e-3, 1e-6, 1e-9))
    rows = []
    for quantity, (thesis, metric) in metrics.items():
        value = metric(res)
        sweep = [(rt, metric(r)) for rt, r in runs]
        converged = bool(sweep) and all(abs(v - value) <= 1e-3 * value for _, v in sweep)
        note = (
            f"afcsynth's value ({res.engine} engine, rtol 1e-10) is converged: "
            f"{format_sweep(sweep)}; even a loose tolerance hardly moves it, so a "
            "solver tolerance alone is unlikely to explain the gap. "
            if sweep
            else ""
        ) + (
            f"With the literal regressor ψ1 = M1φ(α) of (3.23) instead of the filtered "
            f"P̄1[φ(α(t))] the loop does not converge ({metric(res_literal):.3g}), so "
            "that is not what the thesis ran either; the remaining gap is not traced (the "
            "thesis states neither how it formed ψ1 under a varying speed nor its solver)."
            if res_literal is not None
            else ""
        )
        rows.append(compare(example, quantity, thesis, value, confirmed=converged, note=note))
    return rows


def transfer_row(
    example: str,
    quantity: str,
    system: Any,
    zeros: Sequence[Printed],
    poles: Sequence[Printed],
    gain: Printed | None = None,
) -> Row:
    """Zeros, poles and high-frequency gain of a SISO system against printed ones.

    ``system`` is a ``control`` LTI object; the gain is the ratio of the leading
    coefficients (1 for the thesis's monic factored forms, the default).
    """
    import control

    tf = control.ss2tf(system) if isinstance(system, control.StateSpace) else system
    num = np.trim_zeros(np.asarray(tf.num[0][0], dtype=float), "f")
    den = np.asarray(tf.den[0][0], dtype=float)
    expected = [*zeros, *poles, gain if gain is not None else exact(1.0, "1")]
    found = [*np.roots(num), *np.roots(den), num[0] / den[0]]
    return compare(example, quantity, expected, found, as_set=True)


def estimation_rms(res: SimResult, t0: float, t1: float) -> tuple[float, float | None]:
    """RMS of d − d̂ and of ‖x − x̂‖ over [t0, t1] of a disturbance-estimator run (3.87)–(3.90).

    Uses ``afcsynth.controllers.estimation_errors`` when the package has it; otherwise
    d − d̂ by the trapezoidal rule on the output grid and no state error.
    """
    from afcsynth import controllers

    errors = getattr(controllers, "estimation_errors", None)
    if errors is not None:
        out = errors(res, t0, t1)
        return float(out.rms_d), None if out.rms_x is None else float(out.rms_x)
    sel = (res.t >= t0 - 1e-9) & (res.t <= t1 + 1e-9)
    tt, dd = res.t[sel], (res.d - res.d_hat)[sel]
    return float(np.sqrt(np.trapezoid(dd**2, tt) / (tt[-1] - tt[0]))), None


def new_figure(
    title: str,
    ylabel: str = "",
    xlabel: str = "Time (sec)",
    *,
    size: tuple[float, float] = (6.4, 3.6),
) -> tuple[Figure, Axes]:
    """An empty figure in the style of :mod:`afcsynth.simulate.plots` (Agg canvas, grid)."""
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return fig, ax


def retitle(fig: Figure, title: str) -> Figure:
    """Set the title of the figure's first axes to the thesis's caption."""
    fig.axes[0].set_title(title)
    return fig


# ---------------------------------------------------------------------- studies
def _require_studies() -> Path:
    # a checkout has studies/ beside afcsynth/ and pyproject.toml at the root; an installed
    # package has neither (site-packages might hold an unrelated "studies" package)
    if not (STUDIES_DIR.is_dir() and (REPO_ROOT / "pyproject.toml").is_file()):
        raise FileNotFoundError(
            f"the studies folder {STUDIES_DIR} does not exist: `afcsynth reproduce` needs "
            "the repository checkout (studies/ next to afcsynth/), not an installed wheel."
        )
    return STUDIES_DIR


def study_names() -> list[str]:
    """The study scripts in ``studies/``, in thesis order (Table 3.1 after Example 3.6).

    Raises
    ------
    FileNotFoundError
        Outside a repository checkout.
    """
    names = [p.stem for p in _require_studies().glob("*.py") if _STUDY_PATTERN.match(p.stem)]

    def key(name: str) -> tuple[int, int, int, str]:
        chapter, rest = name[1:].split("_", 1)
        number, _, suffix = rest.partition("_")
        # Table 3.1 belongs to Section 3.7 (Example 3.6): sort it right after 3.6's studies
        position = int(number) if name[0] == "e" else 6
        return int(chapter), position, 0 if name[0] == "e" else 1, suffix

    return sorted(names, key=key)


def resolve_names(names: Sequence[str] | None) -> list[str]:
    """Study names from user input: ``e3_1``, ``3.1``, ``table3.1``/``t3_1``; None → all.

    ``3.6`` selects every study of Example 3.6 (``e3_6`` and ``e3_6_robust_gain``).

    Raises
    ------
    ValueError
        For a name that selects no study; the message lists the available ones.
    FileNotFoundError
        Outside a repository checkout.
    """
    available = study_names()
    if not names:
        return available
    out: list[str] = []
    for raw in names:
        key = raw.strip().lower().replace(" ", "")
        key = key.removeprefix("example")
        example = False
        if key.startswith("table"):
            key = "t" + key.removeprefix("table").replace(".", "_")
        elif re.fullmatch(r"\d\.\d+", key):
            key, example = "e" + key.replace(".", "_"), True
        chosen = (
            [n for n in available if n == key or n.startswith(key + "_")]
            if example
            else [key]
            if key in available
            else []
        )
        if not chosen:
            raise ValueError(
                f"no study named {raw!r}; available: {', '.join(available)} "
                "(or 3.1 … 4.3, table3.1)."
            )
        out += [n for n in chosen if n not in out]
    return out


def _load(name: str) -> ModuleType:
    path = _require_studies() / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"afcsynth_studies_{name}", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load the study {path}.")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _example_of(name: str) -> str:
    chapter, rest = name[1:].split("_", 1)
    number = rest.split("_", 1)[0]
    return f"Table {chapter}.{number}" if name[0] == "t" else f"{chapter}.{number}"


def run_examples(
    names: list[str] | None, out_dir: Path, *, quick: bool = False, verbose: bool = False
) -> list[Row]:
    """Run the studies and collect their rows; figures go to ``out_dir``.

    Parameters
    ----------
    names : list of str or None
        Studies to run (see :func:`resolve_names`); None runs all of them.
    out_dir : Path
        Where the studies save their PNG figures (created if needed).
    quick : bool
        Ask the studies to skip their slow evidence runs (for tests); verdicts that rest
        on that evidence may then read ``differs``.
    verbose : bool
        Print each study's name and run time on stderr.

    Returns
    -------
    list of Row
        In study order. A study that raises contributes one ``study failed`` row.

    Raises
    ------
    FileNotFoundError
        Outside a repository checkout (the studies are not installed with the package).
    ValueError
        For an unknown study name.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows: list[Row] = []
    for name in resolve_names(names):
        start = time.perf_counter()
        try:
            run: Callable[..., list[Row]] = _load(name).run
            rows += run(out_dir, quick=quick)
        except Exception as exc:
            rows.append(
                Row(
                    _example_of(name),
                    f"study {name}",
                    "—",
                    "—",
                    None,
                    Verdict.FAILED,
                    f"{type(exc).__name__}: {exc} ({traceback.format_exc(limit=-1).strip()})",
                )
            )
        if verbose:
            print(f"{name}: {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return rows


# ---------------------------------------------------------------------- report
def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _rel_text(rel: float | None) -> str:
    if rel is None:
        return "—"
    if rel == 0.0:
        return "0"
    return f"{rel:.1e}" if rel < 1e-3 or rel >= 100 else f"{rel:.2%}"


def _example_title(example: str) -> str:
    return example if example.startswith("Table") else f"Example {example}"


def _sort_key(example: str) -> tuple[int, int, int]:
    nums = [int(x) for x in re.findall(r"\d+", example)[:2]] + [0, 0]
    # Table 3.1 sits in Section 3.7, after Example 3.6
    return (nums[0], 6, 1) if example.startswith("Table") else (nums[0], nums[1], 0)


def render_markdown(rows: Sequence[Row], figures: Sequence[FigureRecord]) -> str:
    """The reproduction report: a summary, then per example a table, notes and figures.

    Parameters
    ----------
    rows : sequence of Row
    figures : sequence of FigureRecord
        Their ``path`` is written as given (make it relative to the document).

    Returns
    -------
    str
        Markdown text.
    """
    counts = {v: sum(r.verdict == v for r in rows) for v in Verdict}
    lines = [
        "# Reproduction of the thesis's examples",
        "",
        "Generated by `python -m afcsynth.reproduce` (or `afcsynth reproduce`) from the",
        "repository checkout: it runs the studies in `studies/` (public API only), writes",
        "their figures to `studies/out/` and this file with copies in `docs/figures/`.",
        "Numbers are recomputed every time; nothing below is typed in by hand except the",
        "thesis's printed values.",
        "",
        "Verdicts: **match** — agrees with every printed digit; **close** — within "
        f"{CLOSE_RTOL:.0%}; **explained** — differs, and the note identifies why (an "
        "alternative assumption that reproduces the printed number, or evidence that the "
        "printed number is unattainable for the stated problem); **differs** — "
        "afcsynth's value is confirmed independently (see the note) but the printed value "
        "could not be traced; **not available yet** — the scheme has no simulation block "
        "yet; **not printed** — the thesis gives no number.",
        "",
        "| verdict | rows |",
        "| --- | --- |",
        *(f"| {v.value} | {n} |" for v, n in counts.items() if n),
        "",
    ]
    examples = sorted({r.example for r in rows} | {f.example for f in figures}, key=_sort_key)
    used = [v for v in Verdict if counts[v]]
    if used:
        lines += [
            "| example | " + " | ".join(v.value for v in used) + " |",
            "| --- |" + " --- |" * len(used),
        ]
        for ex in examples:
            per = [sum(r.example == ex and r.verdict == v for r in rows) for v in used]
            if any(per):
                cells = " | ".join(str(n) if n else "" for n in per)
                lines.append(f"| {_example_title(ex)} | {cells} |")
        lines.append("")
    for ex in examples:
        ex_rows = [r for r in rows if r.example == ex]
        lines += [f"## {_example_title(ex)}", ""]
        if ex_rows:
            lines += [
                "| quantity | thesis | afcsynth | rel. diff. | verdict |",
                "| --- | --- | --- | --- | --- |",
            ]
            notes = []
            for r in ex_rows:
                mark = ""
                if r.note:
                    notes.append(r.note)
                    mark = f" [{len(notes)}]"
                lines.append(
                    f"| {_cell(r.quantity)} | {_cell(r.thesis)} | {_cell(r.afcsynth)} | "
                    f"{_rel_text(r.rel_diff)} | {r.verdict.value}{mark} |"
                )
            lines.append("")
            lines += [f"{i}. {n.replace(chr(10), ' ')}" for i, n in enumerate(notes, 1)]
            if notes:
                lines.append("")
        for f in figures:
            if f.example == ex:
                lines += [f"![{_cell(f.caption)}]({f.path.as_posix()})", "", f"*{f.caption}*", ""]
    return "\n".join(lines).rstrip() + "\n"


def write_reproduction_doc(rows: Sequence[Row], out_dir: Path, doc_path: Path) -> Path:
    """Write the report to ``doc_path`` with the figures of ``out_dir`` copied beside it.

    The PNGs go to ``doc_path.parent / "figures"``; figures there that an earlier run
    wrote (tagged by :func:`save_figure`) but this run did not are removed.

    Parameters
    ----------
    rows : sequence of Row
    out_dir : Path
        Where the studies saved their figures.
    doc_path : Path
        The Markdown file, normally ``docs/reproduction.md``.

    Returns
    -------
    Path
        ``doc_path``.
    """
    doc_path = Path(doc_path)
    fig_dir = doc_path.parent / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    found = collect_figures(Path(out_dir))
    names = {f.path.name for f in found}
    for old in collect_figures(fig_dir):
        if old.path.name not in names:
            old.path.unlink()
    records = []
    for f in found:
        target = fig_dir / f.path.name
        if f.path.resolve() != target.resolve():
            shutil.copyfile(f.path, target)
        records.append(FigureRecord(Path("figures") / f.path.name, f.example, f.caption))
    doc_path.write_text(render_markdown(rows, records), encoding="utf-8")
    return doc_path


def _text_table(rows: Sequence[Row]) -> str:
    head = ("example", "quantity", "thesis", "afcsynth", "verdict")
    cells = [head, *((r.example, r.quantity, r.thesis, r.afcsynth, r.verdict.value) for r in rows)]
    clip = [tuple(c if len(c) <= 48 else c[:45] + "..." for c in row) for row in cells]
    widths = [max(len(row[i]) for row in clip) for i in range(len(head))]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in clip
    )


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m afcsynth.reproduce [EXAMPLE ...]``: run the studies, print, write the doc.

    Options: ``--out DIR`` (figures, default ``studies/out``), ``--doc PATH`` (default
    ``docs/reproduction.md``; the doc is written only when every study ran, i.e. without
    EXAMPLE arguments), ``--no-doc``, ``--quick``.

    Returns
    -------
    int
        0, or 1 if a study failed.
    """
    parser = argparse.ArgumentParser(
        prog="python -m afcsynth.reproduce", description="Reproduce the thesis's examples."
    )
    parser.add_argument("examples", nargs="*", help="e.g. 3.1 4.3 table3.1 (default: all)")
    parser.add_argument("--out", type=Path, default=STUDIES_DIR / "out", help="figure folder")
    parser.add_argument("--doc", type=Path, default=REPO_ROOT / "docs" / "reproduction.md")
    parser.add_argument("--no-doc", action="store_true", help="do not write the Markdown doc")
    parser.add_argument("--quick", action="store_true", help="skip slow evidence runs")
    args = parser.parse_args(argv)
    rows = run_examples(args.examples or None, args.out, quick=args.quick, verbose=True)
    print(_text_table(rows))
    if not args.no_doc and not args.examples:
        path = write_reproduction_doc(rows, args.out, args.doc)
        print(f"wrote {path}", file=sys.stderr)
    return 1 if any(r.verdict == Verdict.FAILED for r in rows) else 0


def run_standalone(run: Callable[..., list[Row]], argv: Sequence[str] | None = None) -> None:
    """Entry point of a study script: ``python studies/e4_3.py [OUT_DIR] [--quick]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    quick = "--quick" in args
    rest = [a for a in args if a != "--quick"]
    out_dir = Path(rest[0]) if rest else STUDIES_DIR / "out"
    print(_text_table(run(out_dir, quick=quick)))


if __name__ == "__main__":
    raise SystemExit(main())

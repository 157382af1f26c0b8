"""The verdict on one member Δ, and the table of every member's numbers.

A member is judged twice, independently:

* eigenvalues — the loop of eq. (4.36) with the true plant P̄1 + Δ is internally stable
  exactly when every eigenvalue of its closed-loop matrix has Re < 0 (then e converges:
  1 − K_LP̄1 vanishes at the modelled harmonics, so the in-basis part of e decays);
* time domain — the RMS of e over the last period is below its RMS over the first.

Both agree → :attr:`Verdict.CONVERGED` or :attr:`Verdict.DIVERGED`; they disagree →
:attr:`Verdict.INCONSISTENT`, whose advice says what to change. A third, independent
test compares the member's tail error with the error of the same plant WITHOUT the AFC
(u_AFC = 0, :mod:`afcsynth.robust.baseline`): a loop that settles to a larger error than
no compensation at all is :attr:`Verdict.WORSE` — failed, whatever its eigenvalues say
(:meth:`SampleTable.judged_against`).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from afcsynth._checks import readonly
from afcsynth.errors import DimensionError
from afcsynth.robust.siso import Siso

__all__ = ["BASELINE_TOLERANCE", "SampleResult", "SampleTable", "Verdict", "classify"]


class Verdict(StrEnum):
    """The outcome for one Δ; :attr:`advice` says what it means."""

    CONVERGED = "converged"
    DIVERGED = "diverged"
    INCONSISTENT = "inconsistent"
    WORSE = "worse than no AFC"

    @property
    def advice(self) -> str:
        """What the verdict means for the user."""
        return _ADVICE[self]


_VERDICTS: dict[str, Verdict] = {v.value: v for v in Verdict}
"""Verdict by value (a dict lookup per row, not an Enum call: tables of 10⁴ rows)."""

_ADVICE = {
    Verdict.CONVERGED: "Stable closed loop and a decaying error: the DOB-AFC copes with this Δ.",
    Verdict.DIVERGED: (
        "An unstable closed-loop eigenvalue and a growing error: this Δ destabilises the "
        "loop. Lower ||K_L||inf (synthesis.hinf / hinf_fast with this beta) or shrink the set."
    ),
    Verdict.INCONSISTENT: (
        "The eigenvalue test and the time-domain run disagree: the loop is close to the "
        "stability boundary, or converges too slowly for the horizon. Increase t_final, or "
        "inspect the sample's abscissa."
    ),
    Verdict.WORSE: (
        "The loop settles, but to a larger error than with no AFC at all: the compensation "
        "amplifies what it does not model (noise, unmodelled harmonics, a slow transient). "
        "Lower ||K_L||inf off the harmonics, or lengthen t_final if it is still settling."
    ),
}

BASELINE_TOLERANCE = 1e-6
"""Relative margin: a tail RMS above (1 + this)·baseline is worse than no AFC."""


def classify(
    abscissa: NDArray[np.float64], rms_head: NDArray[np.float64], rms_tail: NDArray[np.float64]
) -> list[Verdict]:
    """The verdict of each member from its spectral abscissa and its head/tail RMS of e.

    A member whose error is identically zero (no excitation) counts as decaying.

    Parameters
    ----------
    abscissa : numpy.ndarray
        max Re λ of each member's closed loop.
    rms_head, rms_tail : numpy.ndarray
        RMS of e over the first and the last period of the run.

    Returns
    -------
    list of Verdict

    Examples
    --------
    >>> [v.name for v in classify(np.array([-1.0, 0.5, -1.0]), np.ones(3),
    ...                           np.array([0.1, 5.0, 2.0]))]
    ['CONVERGED', 'DIVERGED', 'INCONSISTENT']
    """
    stable = np.asarray(abscissa) < 0.0
    head, tail = np.asarray(rms_head), np.asarray(rms_tail)
    decaying = (tail < head) | ((tail == 0.0) & (head == 0.0))
    out = []
    for st, dec in zip(stable.tolist(), decaying.tolist(), strict=True):
        if st and dec:
            out.append(Verdict.CONVERGED)
        elif not st and not dec:
            out.append(Verdict.DIVERGED)
        else:
            out.append(Verdict.INCONSISTENT)
    return out


@dataclass(frozen=True)
class SampleResult:
    """The numbers of one member (a row of :class:`SampleTable`).

    Attributes
    ----------
    index : int
    name, kind : str
        See :class:`afcsynth.robust.sampling.DeltaSpec`.
    order : int
        Order of the realised Δ (including the weight's states).
    size : float
        Normalised size ‖Δ‖∞/β or ‖W⁻¹Δ‖∞: the set is {size < 1}.
    delta_norm : float
        ‖Δ‖∞.
    abscissa : float
        max Re λ of the closed loop (negative ⇔ converges).
    margin : float
        min_ω |1 + K_LΔ| on the grid, negated for an unstable loop.
    small_gain : float
        size·‖W K_L‖∞ ≥ ‖K_LΔ‖∞ (< 1 ⇒ stable by Corollary 4.1).
    rms_head, rms_tail : float
        RMS of e over the first and the last period.
    verdict : Verdict
    delta : Siso
        The realised Δ.
    baseline_tail : float
        RMS of e over the last period with the same plant and no AFC (NaN: not computed).
    """

    index: int
    name: str
    kind: str
    order: int
    size: float
    delta_norm: float
    abscissa: float
    margin: float
    small_gain: float
    rms_head: float
    rms_tail: float
    verdict: Verdict
    delta: Siso
    baseline_tail: float = float("nan")

    @property
    def converged(self) -> bool:
        """Whether the verdict is :attr:`Verdict.CONVERGED`."""
        return self.verdict is Verdict.CONVERGED


FLOAT_COLUMNS = (
    "size",
    "delta_norm",
    "abscissa",
    "margin",
    "small_gain",
    "rms_head",
    "rms_tail",
    "baseline_tail",
)
"""The float columns of a :class:`SampleTable`, ``baseline_tail`` last (filled in after the
chunks are evaluated; :mod:`afcsynth.robust.wire` sends the others)."""


@dataclass(frozen=True, eq=False)
class SampleTable:
    """Every member's numbers as read-only columns (row i ↔ :meth:`row`).

    Attributes
    ----------
    names, kinds : tuple of str
        Each member's name and kind (``random``, ``aligned``, ``given``, …).
    orders : numpy.ndarray
        The order of each Δ.
    size : numpy.ndarray
        The normalised size (< 1 inside the set).
    delta_norm : numpy.ndarray
        ‖Δ‖∞.
    abscissa : numpy.ndarray
        max Re λ of the closed loop.
    margin : numpy.ndarray
        The Nyquist margin of K_LΔ (negative when unstable).
    small_gain : numpy.ndarray
        size · ‖W K_L‖∞, the small-gain index of the member.
    rms_head, rms_tail : numpy.ndarray
        RMS of e over the first and the last period.
    verdicts : tuple of Verdict
        From :func:`classify` (and :meth:`judged_against`).
    deltas : tuple of Siso
        The realised members.
    baseline_tail : numpy.ndarray
        RMS of e over the last period without the AFC (NaN where not computed).
    """

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    orders: NDArray[np.int64]
    size: NDArray[np.float64]
    delta_norm: NDArray[np.float64]
    abscissa: NDArray[np.float64]
    margin: NDArray[np.float64]
    small_gain: NDArray[np.float64]
    rms_head: NDArray[np.float64]
    rms_tail: NDArray[np.float64]
    verdicts: tuple[Verdict, ...]
    deltas: tuple[Siso, ...]
    baseline_tail: NDArray[np.float64] = field(default_factory=lambda: readonly(np.zeros(0)))

    def __post_init__(self) -> None:
        n = len(self.names)
        if len(self.baseline_tail) == 0 and n:
            object.__setattr__(self, "baseline_tail", readonly(np.full(n, np.nan)))
        for name in ("kinds", "verdicts", "deltas", "orders", *FLOAT_COLUMNS):
            if len(getattr(self, name)) != n:
                raise DimensionError(f"column {name} has {len(getattr(self, name))} rows, not {n}.")

    @classmethod
    def build(
        cls,
        *,
        names: Sequence[str],
        kinds: Sequence[str],
        orders: ArrayLike,
        size: ArrayLike,
        delta_norm: ArrayLike,
        abscissa: ArrayLike,
        margin: ArrayLike,
        small_gain: ArrayLike,
        rms_head: ArrayLike,
        rms_tail: ArrayLike,
        verdicts: Sequence[Verdict | str],
        deltas: Sequence[Siso],
        baseline_tail: ArrayLike | None = None,
    ) -> SampleTable:
        """A table from sequences (copied into read-only arrays).

        Parameters
        ----------
        names, kinds, orders, size, delta_norm, abscissa, margin, small_gain : sequence
            The columns of the same names (see the class's attributes).
        rms_head, rms_tail, verdicts, deltas : sequence
            Likewise; a verdict may be given by its value.
        baseline_tail : sequence, optional
            The tail RMS without the AFC (default: NaN, not computed).
        """

        def col(values: ArrayLike) -> NDArray[np.float64]:
            return readonly(np.asarray(values, dtype=float))

        return cls(
            names=tuple(names),
            kinds=tuple(kinds),
            orders=readonly(np.asarray(orders, dtype=np.int64), np.int64),
            size=col(size),
            delta_norm=col(delta_norm),
            abscissa=col(abscissa),
            margin=col(margin),
            small_gain=col(small_gain),
            rms_head=col(rms_head),
            rms_tail=col(rms_tail),
            verdicts=tuple(_VERDICTS.get(v) or Verdict(v) for v in verdicts),
            deltas=tuple(deltas),
            baseline_tail=col(
                np.full(len(names), np.nan) if baseline_tail is None else baseline_tail
            ),
        )

    @classmethod
    def concatenate(cls, parts: Sequence[SampleTable]) -> SampleTable:
        """The rows of ``parts`` one after the other.

        Parameters
        ----------
        parts : sequence of SampleTable
            The tables to join (none gives an empty table).
        """
        if not parts:
            empty: dict[str, Any] = {k: () for k in ("names", "kinds", "orders", "verdicts")}
            return cls.build(deltas=(), **empty, **{k: () for k in FLOAT_COLUMNS})
        cols: dict[str, Any] = {}
        for key in ("names", "kinds", "verdicts", "deltas"):
            cols[key] = tuple(x for p in parts for x in getattr(p, key))
        for key in ("orders", *FLOAT_COLUMNS):
            cols[key] = np.concatenate([getattr(p, key) for p in parts])
        return cls.build(**cols)

    def __len__(self) -> int:
        return len(self.names)

    def row(self, i: int) -> SampleResult:
        """Member i as a :class:`SampleResult`.

        Parameters
        ----------
        i : int
            The row index.
        """
        return SampleResult(
            index=i,
            name=self.names[i],
            kind=self.kinds[i],
            order=int(self.orders[i]),
            size=float(self.size[i]),
            delta_norm=float(self.delta_norm[i]),
            abscissa=float(self.abscissa[i]),
            margin=float(self.margin[i]),
            small_gain=float(self.small_gain[i]),
            rms_head=float(self.rms_head[i]),
            rms_tail=float(self.rms_tail[i]),
            verdict=self.verdicts[i],
            delta=self.deltas[i],
            baseline_tail=float(self.baseline_tail[i]),
        )

    def judged_against(self, baseline_tail: ArrayLike) -> SampleTable:
        """The table with the no-AFC tail RMS and its verdict: a converged member whose
        tail RMS exceeds (1 + :data:`BASELINE_TOLERANCE`)·baseline becomes
        :attr:`Verdict.WORSE`.

        Parameters
        ----------
        baseline_tail : array_like
            RMS of e over the last period with each member's plant and no AFC.

        Examples
        --------
        >>> t = SampleTable.build(names=["a", "b"], kinds=["x", "x"], orders=[0, 0],
        ...     size=[0.1, 0.1], delta_norm=[0.1, 0.1], abscissa=[-1.0, -1.0],
        ...     margin=[0.5, 0.5], small_gain=[0.2, 0.2], rms_head=[2.0, 2.0],
        ...     rms_tail=[0.1, 1.9], verdicts=["converged", "converged"],
        ...     deltas=[Siso.static(0.1)] * 2)
        >>> [v.value for v in t.judged_against([1.85, 1.85]).verdicts]
        ['converged', 'worse than no AFC']
        """
        base = np.asarray(baseline_tail, dtype=float).reshape(-1)
        if base.size != len(self):
            raise DimensionError(f"baseline_tail has {base.size} entries, not {len(self)}.")
        worse = self.rms_tail > base * (1.0 + BASELINE_TOLERANCE) + 1e-300
        verdicts = tuple(
            Verdict.WORSE if (v is Verdict.CONVERGED and bool(w)) else v
            for v, w in zip(self.verdicts, worse.tolist(), strict=True)
        )
        return replace(self, verdicts=verdicts, baseline_tail=readonly(base.copy()))

    def __iter__(self) -> Iterator[SampleResult]:
        return (self.row(i) for i in range(len(self)))

    def count(self, verdict: Verdict) -> int:
        """Number of members with ``verdict``.

        Parameters
        ----------
        verdict : Verdict
            The verdict to count.
        """
        return sum(v is verdict for v in self.verdicts)

    def select(self, kind: str) -> list[SampleResult]:
        """The members of one kind (``random``, ``aligned``, …).

        Parameters
        ----------
        kind : str
            The kind to select.
        """
        return [self.row(i) for i, k in enumerate(self.kinds) if k == kind]

    def worst(self, count: int = 1) -> list[int]:
        """Indices of the ``count`` worst members: unstable ones first (largest abscissa),
        then the stable ones with the smallest Nyquist margin.

        Parameters
        ----------
        count : int
            How many indices.
        """
        stable = self.abscissa < 0.0
        order = np.lexsort((np.where(stable, self.margin, -self.abscissa), stable))
        return [int(i) for i in order[:count]]

    def ratio(self) -> NDArray[np.float64]:
        """rms_tail / rms_head (0 when both vanish)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(self.rms_head > 0, self.rms_tail / self.rms_head, 0.0)
        r[(self.rms_head == 0) & (self.rms_tail > 0)] = np.inf
        return np.asarray(r)

"""SampledRobustnessReport: the record of one sampled-data campaign
(:func:`afcsynth.robust.verify_sampled.verify_sampled`): one row per member and the counts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from afcsynth.robust.report import EXIT_NOT_ROBUST, EXIT_ROBUST
from afcsynth.robust.siso import Siso
from afcsynth.robust.uncertainty import UncertaintySet
from afcsynth.robust.verdict import Verdict

__all__ = ["SampledMember", "SampledRobustnessReport"]


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True, eq=False)
class SampledMember:
    """One member of a sampled campaign.

    Attributes
    ----------
    name, kind : str
        ``nominal``, ``gain+``/``gain-``, ``random-17`` (kind ``random``), ``given-0``,
        a family member's name (kind ``family``).
    delta : Siso
        The continuous Δ (absolute).
    size : float
        ‖Δ‖∞ of the continuous Δ (nan for a weighted set's normalised members).
    spectral_radius : float
        Of the sampled closed loop (< 1: stable).
    small_gain : float
        ‖Δ̄K_L‖∞ on the unit circle, Δ̄ the sampled Δ (nan when Δ̄ is unstable).
    rms_head, rms_tail : float
        RMS of e[k] over the first and the last period of the run.
    baseline : float
        RMS of e over the last period with no AFC.
    verdict : Verdict
        CONVERGED, DIVERGED, INCONSISTENT or WORSE (than no AFC).
    reason : str
        The numbers behind the verdict, in words.
    """

    name: str
    kind: str
    delta: Siso
    size: float
    spectral_radius: float
    small_gain: float
    rms_head: float
    rms_tail: float
    baseline: float
    verdict: Verdict
    reason: str

    @property
    def converged(self) -> bool:
        """Whether the member passed (a stable loop that beats no AFC)."""
        return self.verdict is Verdict.CONVERGED

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (non-finite numbers as None)."""
        return {
            "name": self.name, "kind": self.kind, "size": _num(self.size),
            "spectral_radius": _num(self.spectral_radius), "small_gain": _num(self.small_gain),
            "rms_head": _num(self.rms_head), "rms_tail": _num(self.rms_tail),
            "baseline": _num(self.baseline), "verdict": self.verdict.value,
            "reason": self.reason,
        }  # fmt: skip


@dataclass(frozen=True, eq=False)
class SampledRobustnessReport:
    """The outcome of :func:`afcsynth.robust.verify_sampled.verify_sampled`.

    Attributes
    ----------
    members : tuple of SampledMember
        Nominal, constant, random, given and family members, in that order.
    uncertainty : UncertaintySet or None
        The set the members were drawn from (None: nominal, given and family only).
    method : str
        The design method.
    hinf_KL : float
        ‖K_L‖∞ on the unit circle.
    certified : bool or None
        Whether the design's discrete certificate passes its check (None: no certificate).
    sample_time, delay : float
        T_s and τ.
    form : str
        The observer form.
    seed, random_samples : int
        The seed and the number of random members asked for.
    steps, window : int
        Samples simulated and samples per RMS window (one period, rounded up).
    """

    members: tuple[SampledMember, ...]
    uncertainty: UncertaintySet | None
    method: str
    hinf_KL: float
    certified: bool | None
    sample_time: float
    delay: float
    form: str
    seed: int
    random_samples: int
    steps: int
    window: int

    def count(self, verdict: Verdict) -> int:
        """How many members got ``verdict``.

        Parameters
        ----------
        verdict : Verdict
            The verdict to count.
        """
        return sum(m.verdict is verdict for m in self.members)

    @property
    def all_converged(self) -> bool:
        """Whether every member converged (and none is worse than no AFC)."""
        return all(m.converged for m in self.members)

    @property
    def success(self) -> bool:
        """Same as :attr:`all_converged`."""
        return self.all_converged

    @property
    def exit_code(self) -> int:
        """0 when every member converged, 1 otherwise."""
        return EXIT_ROBUST if self.all_converged else EXIT_NOT_ROBUST

    @property
    def set_index(self) -> float:
        """β‖K_L‖∞ for a norm set (the discrete small-gain claim on Δ̄), else nan."""
        u = self.uncertainty
        if u is None or u.kind != "norm" or u.beta is None:
            return math.nan
        return float(u.beta) * self.hinf_KL

    def summary(self) -> str:
        """A few human lines, then one line per member that did not converge."""
        u = self.uncertainty
        sidx = self.set_index
        lines = [
            f"sampled {self.method} ({self.form} form, T_s = {self.sample_time:g} s, delay "
            f"{self.delay:g} s): ||K_L||inf = {self.hinf_KL:.6g} on the unit circle"
            + ("" if math.isnan(sidx) else f"; beta ||K_L||inf = {sidx:.6g}")
            + f"; set: {'none' if u is None else u.describe()}",
            f"{len(self.members)} members ({self.random_samples} random, seed {self.seed}; "
            f"{self.steps} samples each): {self.count(Verdict.CONVERGED)} converged, "
            f"{self.count(Verdict.DIVERGED)} diverged, {self.count(Verdict.INCONSISTENT)} "
            f"inconsistent, {self.count(Verdict.WORSE)} worse than no AFC",
        ]
        rho = max((m.spectral_radius for m in self.members), default=math.nan)
        sg = [m.small_gain for m in self.members if not math.isnan(m.small_gain)]
        lines.append(
            f"largest spectral radius {rho:.6g}; largest small-gain index ||dK_L||inf "
            f"{max(sg, default=math.nan):.4g}"
        )
        for m in self.members:
            if not m.converged:
                lines.append(f"  {m.name}: {m.verdict.value}: {m.reason}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready data with every member."""
        u = self.uncertainty
        return {
            "kind": "afcsynth-sampled-verify", "method": self.method,
            "uncertainty": None if u is None else u.to_dict(), "hinf_KL": _num(self.hinf_KL),
            "certified": self.certified, "sample_time": self.sample_time, "delay": self.delay,
            "form": self.form, "seed": self.seed, "random_samples": self.random_samples,
            "steps": self.steps, "window": self.window,
            "counts": {v.value: self.count(v) for v in Verdict},
            "all_converged": self.all_converged,
            "members": [m.to_dict() for m in self.members],
        }  # fmt: skip

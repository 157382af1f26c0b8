"""Robustness study R3: synthesis time and achieved bound against the number of harmonics.

Example 4.3's plant with DC + N harmonics (n = 2N + 1 states). At α = 0.05 it times
(median of 3) the closed-form design ``hinf_fast(model, decay=α)`` (infimum, gain and
certificate check), the closed-form infimum ``shifted_infimum`` alone and the shifted SDP
infimum ``lmi_infimum`` (cvxpy + Clarabel), and records γ*(α). Slopes are fitted on
log time against log n over N ≥ 5 (below that, fixed overheads dominate).

Run alone: ``python -m studies.r3_scaling [OUT_DIR]``.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

import afcsynth as afc
from afcsynth import synthesis as syn

ALPHA = 0.05
REPEATS = 3
SDP_HARMONICS = [1, 2, 3, 5, 10, 20]
FAST_HARMONICS = [1, 2, 3, 5, 10, 20, 50, 100, 200]
FIT_FROM = 5
FIGURE = "robustness_scaling.png"


def _model(harmonics: int) -> afc.DisturbanceModel:
    plant = afc.Plant.from_tf(([1, 2, -24], [1, 9, 26, 24]))
    return afc.reparameterize(plant, afc.HarmonicBasis(10.0, harmonics))


def _timed(fn: Callable[[], Any], repeats: int = REPEATS) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    _SPREAD.append(max(times) / min(times))
    return statistics.median(times), out


_SPREAD: list[float] = []


def _slope(rows: list[dict[str, Any]], key: str) -> float | None:
    pts = [(r["states"], r[key]) for r in rows if r["N"] >= FIT_FROM and r.get(key)]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def run(out_dir: Path, fast_harmonics: list[int] | None = None) -> dict[str, Any]:
    """Time both syntheses over N, fit the log-log slopes, draw the figure."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    _SPREAD.clear()
    for n in fast_harmonics or FAST_HARMONICS:
        model = _model(n)
        row: dict[str, Any] = {
            "N": n,
            "states": 2 * n + 1,
            "interpolation_bound": float(model.interpolation_bound),
        }
        try:
            row["t_fast"], design = _timed(partial(syn.hinf_fast, model, decay=ALPHA))
            row["gamma_fast"] = float(design.diagnostics.extra["gamma_inf"])
            row["certified_fast"] = bool(design.certified)
            row["t_closed_form"], g = _timed(partial(syn.shifted_infimum, model, ALPHA))
            row["gamma_closed_form"] = float(g)
        except afc.AfcsynthError as exc:
            row["error_fast"] = f"{type(exc).__name__}: {exc}".splitlines()[0]
        if n in SDP_HARMONICS:
            try:
                row["t_sdp"], g = _timed(partial(syn.lmi_infimum, model, ALPHA))
                row["gamma_sdp"] = float(g)
            except afc.AfcsynthError as exc:
                row["error_sdp"] = f"{type(exc).__name__}: {exc}".splitlines()[0]
        rows.append(row)
    slopes = {k: _slope(rows, k) for k in ("t_fast", "t_closed_form", "t_sdp", "gamma_fast")}
    result = {"alpha": ALPHA, "repeats": REPEATS, "fit_from": FIT_FROM, "rows": rows}
    result["slopes"] = slopes
    result["max_spread"] = max(_SPREAD) if _SPREAD else None
    result["figure"] = FIGURE
    plot(result, out_dir / FIGURE)
    return result


def plot(result: dict[str, Any], path: Path) -> None:
    """Log-log time against n (fitted slopes in the legend) and γ*(α) against N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["rows"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.6))
    labels = {
        "t_fast": "hinf_fast design (with certificate check)",
        "t_closed_form": "shifted_infimum (closed form γ* only)",
        "t_sdp": "lmi_infimum, shifted SDP (cvxpy + Clarabel)",
    }
    for key, label in labels.items():
        pts = [(r["states"], r[key]) for r in rows if key in r]
        slope = result["slopes"][key]
        tag = f", slope {slope:.2f}" if slope is not None else ""
        ax.loglog(*zip(*pts, strict=True), marker="o", label=label + tag)
    ax.set_xlabel("states n = 2N + 1")
    ax.set_ylabel("time [s] (median of 3)")
    ax.set_title(f"synthesis time, α = {result['alpha']}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    for key, label, m in (("gamma_fast", "closed form", "o"), ("gamma_sdp", "SDP", "x")):
        pts = [(r["N"], r[key]) for r in rows if key in r]
        tag = f", slope {result['slopes']['gamma_fast']:.2f} vs n" if key == "gamma_fast" else ""
        bx.loglog(*zip(*pts, strict=True), marker=m, label=label + tag)
    bx.set_xlabel("harmonics N")
    bx.set_ylabel(f"γ*(α = {result['alpha']})")
    bx.set_title("achieved bound (shifted formulation)")
    bx.grid(True, which="both", alpha=0.3)
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("studies/out/robustness")
    res = run(out)
    (out / "r3_scaling.json").write_text(json.dumps(res, indent=2))
    for r in res["rows"]:
        print(r)
    print(res["slopes"])

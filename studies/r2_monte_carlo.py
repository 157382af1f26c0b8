"""Robustness study R2: Monte Carlo verification at β = 0.5 of each family's best design.

For every family of R1 the fastest design with ‖K_L‖∞ < 2 is checked by
``verify_robustness(model, design, beta=0.5)``: random members of ‖Δ‖∞ < 0.5 plus the
structured ones, and a worst-case Δ (a constructed destabiliser when the small-gain
condition fails, an optimised search when it holds). The fastest gradient gain
(‖K_γ‖∞ > 2) is not robust by Corollary 4.1 and is verified anyway, to show the
constructed destabiliser.

Run alone: ``python -m studies.r2_monte_carlo [OUT_DIR]``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import afcsynth as afc
from studies import r1_tradeoff

BETA = 0.5
SAMPLES = 500
SEED = 0


def _verify(model: afc.DisturbanceModel, design: Any, samples: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    try:
        rep = afc.verify_robustness(model, design, beta=BETA, samples=samples, seed=SEED)
    except afc.AfcsynthError as exc:
        return {"error": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    d = rep.to_dict()
    wc = d["worst_case"]
    return {
        "samples": d["samples"],
        "random_samples": d["random_samples"],
        "converged": d["converged"],
        "diverged": d["diverged"],
        "inconsistent": d["inconsistent"],
        "worst_margin": d["worst_margin"],
        "worst_abscissa": d["worst_abscissa"],
        "small_gain": d["small_gain"],
        "robust": d["robust"],
        "worst_case": None
        if wc is None
        else {k: wc[k] for k in ("method", "delta_norm", "abscissa", "margin", "verdict")},
        "time": time.perf_counter() - t0,
    }


def run(
    out_dir: Path, tradeoff: dict[str, Any] | None = None, samples: int = SAMPLES
) -> dict[str, Any]:
    """Verify the designs R1 selected (R1 is run when its result is not given)."""
    out_dir = Path(out_dir)
    if tradeoff is None:
        tradeoff = r1_tradeoff.run(out_dir)
    model = r1_tradeoff.example_model(3)
    rows = []
    entries = [
        (fam["label"], fam["parameter"], fam["best"]) for fam in tradeoff["families"].values()
    ]
    fg = tradeoff["fastest_gradient"]
    entries.append(("gradient, fastest", "γ", {**fg, "value": fg["gamma"]}))
    for label, parameter, best in entries:
        if best is None:
            rows.append({"family": label, "error": "no design with ||K_L||inf < 2"})
            continue
        row = {
            "family": label,
            "parameter": parameter,
            "value": best["value"],
            "hinf": best["hinf"],
            "decay": best["decay"],
            "corollary_4_1": best["hinf"] < 1.0 / BETA,
        }
        row.update(_verify(model, best["design"], samples))
        rows.append(row)
    return {"beta": BETA, "samples": samples, "seed": SEED, "rows": rows}


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("studies/out/robustness")
    res = run(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "r2_monte_carlo.json").write_text(json.dumps(res, indent=2))
    for r in res["rows"]:
        print(r)

"""afcsynth.hinf_norm against SLICOT AB13DD (slycot), on the same random systems."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import afcsynth as afc
from reliability.generators import random_stable_ss


def run(cases: int = 300, seed: int = 7) -> dict[str, Any]:
    import slycot

    rng = np.random.default_rng(seed)
    systems = [random_stable_ss(rng) for _ in range(cases)]
    t0 = time.perf_counter()
    ours = [afc.hinf_norm(s)[0] for s in systems]
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = []
    for a, b, c, d in systems:
        n, m, p = a.shape[0], b.shape[1], c.shape[0]
        out = slycot.ab13dd("C", "I", "N", "D", n, m, p, a, np.eye(n), b, c, d, tol=1e-10)
        ref.append(out[0])
    t_ref = time.perf_counter() - t0
    rel = np.abs(np.array(ours) - np.array(ref)) / np.array(ref)
    worst = int(np.argmax(rel))
    # who is right on the worst case: σ_max at afcsynth's peak is an attained value, so a
    # larger afcsynth value proves AB13DD low (and vice versa via a dense grid)
    a, b, c, d = systems[worst]
    val, peak = afc.hinf_norm(systems[worst])
    attained = float(afc.sigma_max(systems[worst], [peak])[0]) if np.isfinite(peak) else val
    grid = float(np.max(afc.sigma_max(systems[worst], np.geomspace(1e-4, 1e4, 200_000))))
    return {
        "worst_ours": ours[worst],
        "worst_ab13dd": ref[worst],
        "worst_attained": attained,
        "worst_grid": grid,
        "cases": cases,
        "t_ours": t_ours,
        "t_ref": t_ref,
        "ratio": t_ref / t_ours,
        "max_rel_diff": float(rel.max()),
        "median_rel_diff": float(np.median(rel)),
    }

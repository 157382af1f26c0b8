"""Time against plant order at a fixed harmonic set (N = 3, 7 observer states).

The plant enters the synthesis only through C_d (P̄1 at the harmonics, eq. 3.23), so
the LMI and the closed form have the same size whatever the order: their time should be
flat. The exact engine's state is plant + internal copy + observer, so its time grows
with the order. Plants are random, stable and well damped (seeded).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import afcsynth as afc
from afcsynth import synthesis as syn
from afcsynth.robust.verify import default_excitation
from benchmarks.common import fit_exponent, median_time

DECAY = 0.05


def random_plant(rng: np.random.Generator, order: int) -> afc.Plant:
    """A stable SISO plant of the given order: poles with |p| in [0.3, 10], ζ ≥ 0.2."""
    a = np.zeros((order, order))
    k = 0
    while k < order:
        mag = 10 ** rng.uniform(math.log10(0.3), 1.0)
        if order - k >= 2 and rng.random() < 0.6:
            zeta = rng.uniform(0.2, 0.9)
            re, im = -zeta * mag, mag * math.sqrt(1 - zeta**2)
            a[k : k + 2, k : k + 2] = [[re, im], [-im, re]]
            k += 2
        else:
            a[k, k] = -mag
            k += 1
    t = rng.normal(size=(order, order)) + 2 * np.eye(order)
    a = np.linalg.solve(t, a @ t)
    return afc.Plant(a, rng.normal(size=(order, 1)), rng.normal(size=(1, order)))


def run(orders: tuple[int, ...] = (2, 5, 10, 20, 40), seed: int = 3) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    basis = afc.HarmonicBasis(10.0, 3)
    rows = []
    warm = True
    for n in orders:
        plant = random_plant(rng, n)
        model = afc.reparameterize(plant, basis)
        t_fast, design = median_time(
            lambda m=model: syn.hinf_fast(m, decay=DECAY, verify=False), repeats=7
        )
        t_sdp, g_sdp = median_time(lambda m=model: syn.lmi_infimum(m, DECAY), repeats=5)
        g_fast = syn.shifted_infimum(model, DECAY)
        d = default_excitation(model)
        if warm:  # first-call costs (imports, caches) are not the engine's
            afc.simulate(plant, design, disturbance=d, t_final=100.0, dt=0.01)
            syn.lmi_infimum(model, DECAY)
            warm = False
        t_sim, res = median_time(
            lambda p=plant, g=design, d=d: afc.simulate(
                p, g, disturbance=d, t_final=100.0, dt=0.01
            ),
            repeats=5,
        )
        rows.append(
            {
                "order": n,
                "states": model.size,
                "loop_states": 2 * n + model.size,
                "t_fast": t_fast,
                "t_sdp": t_sdp,
                "t_sim": t_sim,
                "engine": res.engine,
                "rel_diff": abs(g_fast - g_sdp) / g_sdp,
                "rms_tail": float(res.rms("e", 70, 100)),
            }
        )
    x = [float(r["order"]) for r in rows]
    return {
        "rows": rows,
        "exp_fast": fit_exponent(x, [r["t_fast"] for r in rows]),
        "exp_sdp": fit_exponent(x, [r["t_sdp"] for r in rows]),
        "exp_sim": fit_exponent(x, [r["t_sim"] for r in rows]),
    }

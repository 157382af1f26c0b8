"""`hinf_norm` on block-triangular A: the example plants and random modal forms and cascades.

Every real plant of the examples has an A with several strongly connected components
(modal forms from datasheets are block diagonal, feedback loops and series connections
block triangular); the compiled kernel (`afcsynth/_hinf_small.c`) permutes them to block
upper triangular form as the Python path does. :func:`example_plants` are the plants,
:func:`block_triangular` draws random systems of that structure for the tests, and
``python -m benchmarks.norms_plants`` prints the timing table of docs/performance.md
("H∞ norm on the example plants"): kernel, Python path and AB13DD, CPU µs per call, one
BLAS thread, warmed, least of five passes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg

import afcsynth as afc
from afcsynth import lti
from benchmarks import norms_bench

#: The example specs whose P1 the table times (``afcsynth/examples/<name>.toml``).
EXAMPLES = ("hdd_track_following", "hdd_runout", "grid_lcl_converter", "pmsm_torque_ripple")

#: The cascade of the table: 1 − K_L P̄1 of grid_lcl_converter's `hinf_fast` design.
REJECTION = "grid_lcl_converter: 1 − K_L P̄1"


def example_plants(*, rejection: bool = True) -> dict[str, tuple[np.ndarray, ...]]:
    """``(A, B, C, D)`` of the :data:`EXAMPLES` plants' P1 (and :data:`REJECTION`, the
    map d1 → ũ of a design: K_L of order 14 in series with the plant, if ``rejection``)."""
    out = {name: lti.state_space(afc.load_spec(name).model().plant.P1) for name in EXAMPLES}
    if rejection:
        from afcsynth.analysis import loop_maps

        model = afc.load_spec("grid_lcl_converter").model()
        gain = afc.synthesis.hinf_fast(model, decay=0.05).L
        out[REJECTION] = lti.state_space(loop_maps.rejection(model, gain))
    return out


def _component(rng: np.random.Generator, k: int) -> np.ndarray:
    """One strongly connected k×k block: a real pole (k = 1); a 2×2 mode in companion form,
    in real Jordan form, in a random basis, or with two real poles (k = 2); else a dense
    block of modes (ζ = 10^U(−6, 0)) in a random basis of condition ≤ 10. |p| = 10^U(−3, 3)."""
    mag = 10 ** rng.uniform(-3, 3)
    if k == 1:
        return np.array([[-mag]])
    if k == 2:
        zeta = 10 ** rng.uniform(-6, 0)
        re, im = -zeta * mag, mag * math.sqrt(max(1 - zeta * zeta, 0.0))
        kind = int(rng.integers(0, 4))
        if kind == 0:
            return np.array([[0.0, 1.0], [-mag * mag, -2 * zeta * mag]])
        if kind == 1:
            return np.array([[re, im], [-im, re]])
        t = rng.normal(size=(2, 2))
        if kind == 2:  # two real poles, coupled both ways
            return np.linalg.solve(t, np.diag([-mag, -mag * 10 ** rng.uniform(-2, 2)]) @ t)
        return np.linalg.solve(t, np.array([[re, im], [-im, re]]) @ t)
    blocks, size = [], 0
    while size < k:
        m2 = 10 ** rng.uniform(-3, 3)
        if k - size >= 2 and rng.random() < 0.7:
            z = 10 ** rng.uniform(-6, 0)
            re, im = -z * m2, m2 * math.sqrt(max(1 - z * z, 0.0))
            blocks.append(np.array([[re, im], [-im, re]]))
            size += 2
        else:
            blocks.append(np.array([[-m2]]))
            size += 1
    t = np.linalg.qr(rng.normal(size=(k, k)))[0] @ np.diag(10 ** rng.uniform(-0.5, 0.5, k))
    return np.linalg.solve(t, scipy.linalg.block_diag(*blocks) @ t)


def block_triangular(rng: np.random.Generator, i: int) -> tuple[np.ndarray, ...]:
    """A random stable system whose A has at least two strongly connected components.

    ``i % 4``: 0 a block-diagonal modal form (2×2 modes, one real pole if the order is
    odd), 1 a cascade (each block above the diagonal coupled with probability 1/2), 2 and
    3 mixed component sizes 1, 2, 3, 4, 6, 8 coupled with probability 1/5; kind 3 and every
    fifth system with its states permuted (the components not contiguous). Orders 2–20,
    every eighth 2–64; SISO in 70 %, else up to 3 × 3; a nonzero D in 30 %; B's gain
    10^U(−2, 6).
    """
    kind = i % 4
    n = int(rng.integers(2, 65)) if i % 8 == 7 else int(rng.integers(2, 21))
    sizes: list[int] = []
    while sum(sizes) < n:
        left = n - sum(sizes)
        k = (
            (2 if left >= 2 else 1)
            if kind == 0
            else int(min(left, rng.choice([1, 2, 2, 3, 4, 6, 8])))
        )
        sizes.append(min(k, n - 1) if not sizes else k)  # at least two components
    a = scipy.linalg.block_diag(*[_component(rng, k) for k in sizes])
    if kind:
        at = np.cumsum([0, *sizes])
        for x in range(len(sizes)):
            for y in range(x + 1, len(sizes)):
                if rng.random() < (0.5 if kind == 1 else 0.2):
                    shape = (sizes[x], sizes[y])
                    blk = rng.normal(size=shape) * (rng.random(shape) < 0.6)
                    scale = math.sqrt(abs(a[at[x], at[x]] * a[at[y], at[y]]) + 1e-300)
                    a[at[x] : at[x + 1], at[y] : at[y + 1]] = blk * scale * 10 ** rng.uniform(-2, 1)
    m, p = (1, 1) if rng.random() < 0.7 else (int(rng.integers(1, 4)), int(rng.integers(1, 4)))
    b = rng.normal(size=(n, m)) * 10 ** rng.uniform(-2, 6)
    c = rng.normal(size=(p, n))
    d = rng.normal(size=(p, m)) * (rng.random() < 0.3)
    if kind == 3 or i % 5 == 0:
        perm = rng.permutation(n)
        a, b, c = a[np.ix_(perm, perm)], b[perm], c[:, perm]
    return a, b, c, d


def plant_times(
    plants: dict[str, tuple[np.ndarray, ...]] | None = None, *, calls: int = 100, repeats: int = 5
) -> list[dict[str, Any]]:
    """CPU time per call [s] of ``hinf_norm`` (the kernel), its Python path and AB13DD on
    each plant: one BLAS thread, three untimed calls of each first, the least of
    ``repeats`` passes of ``calls`` calls (a tenth of them for the Python path)."""
    plants = example_plants() if plants is None else plants
    rows = []
    slow = max(1, calls // 10)
    with norms_bench._threads(1):
        for name, s in plants.items():
            for _ in range(3):
                afc.hinf_norm(s)
                norms_bench.ab13dd(*s)
                with norms_bench.python_path():
                    afc.hinf_norm(s)
            ours = norms_bench._best(lambda s=s: [afc.hinf_norm(s) for _ in range(calls)], repeats)
            with norms_bench.python_path():
                py = norms_bench._best(lambda s=s: [afc.hinf_norm(s) for _ in range(slow)], repeats)
            ref = norms_bench._best(
                lambda s=s: [norms_bench.ab13dd(*s) for _ in range(calls)], repeats
            )
            rows.append(
                {
                    "plant": name,
                    "order": int(s[0].shape[0]),
                    "kernel": ours / calls,
                    "python": py / slow,
                    "ab13dd": ref / calls,
                }
            )
    return rows


def main() -> int:
    """``python -m benchmarks.norms_plants``: the table's rows, Markdown."""
    from afcsynth import _norm_start

    print(
        "| plant | order | components | kernel [µs] | Python path [µs] | AB13DD [µs] | kernel ÷ AB13DD |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    plants = example_plants()
    for row in plant_times(plants):
        a, b, c, _ = plants[row["plant"]]
        comps = _norm_start._components(_norm_start._balance(a, b, c)[0] != 0) or []
        sizes = ", ".join(str(x.size) for x in comps)
        print(
            f"| {row['plant']} | {row['order']} | {sizes} | {row['kernel'] * 1e6:.0f} | "
            f"{row['python'] * 1e6:.0f} | {row['ab13dd'] * 1e6:.0f} | "
            f"{row['kernel'] / row['ab13dd']:.2f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""afcsynth.hinf_norm against SLICOT AB13DD (slycot), on the same random systems.

``python -m benchmarks.norms_bench`` rewrites the "H∞ norm" section of docs/performance.md
(between its markers) in place; :func:`run` is the 300-system comparison the full
``python -m benchmarks.run`` uses, :func:`per_order` the sweep over orders 1–200.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

import afcsynth as afc
from reliability.generators import random_stable_ss

DOC = Path(__file__).resolve().parents[1] / "docs" / "performance.md"
ORDERS = (1, 2, 4, 8, 12, 16, 20, 50, 100, 200)
BEGIN = "<!-- norms_bench: begin (python -m benchmarks.norms_bench) -->"
END = "<!-- norms_bench: end -->"


def ab13dd(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    """SLICOT AB13DD's L∞ norm (continuous, E = I, no equilibration, tol 1e−10)."""
    import slycot

    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    jobd = "D" if np.any(d) else "Z"
    out = slycot.ab13dd("C", "I", "N", jobd, n, m, p, a, np.eye(n), b, c, d, tol=1e-10)
    return float(out[0])


def random_order(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """A random stable system of order ``n``, drawn like :func:`random_stable_ss`.

    Poles of modulus 10^U(−2, 2), 60 % in complex pairs with damping 10^U(−4, 0) (one in
    five systems lightly damped, ζ = 10^U(−6, −3)), a random well-conditioned basis;
    SISO in 70 % of the systems, else up to 3 × 3; a nonzero D in 30 %; gain 10^U(−2, 3).
    """
    light = rng.random() < 0.2
    poles: list[complex] = []
    while len(poles) < n:
        mag = 10 ** rng.uniform(-2, 2)
        if n - len(poles) >= 2 and rng.random() < 0.6:
            zeta = 10 ** (rng.uniform(-6, -3) if light else rng.uniform(-4, 0))
            zeta = min(zeta, 0.999)
            re, im = -zeta * mag, mag * math.sqrt(1 - zeta**2)
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(complex(-mag))
    a = np.zeros((n, n))
    i = 0
    while i < n:
        lam = poles[i]
        if lam.imag > 0:
            a[i : i + 2, i : i + 2] = [[lam.real, lam.imag], [-lam.imag, lam.real]]
            i += 2
        else:
            a[i, i] = lam.real
            i += 1
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    t = q @ np.diag(10 ** rng.uniform(-0.5, 0.5, n))
    a = np.linalg.solve(t, a @ t)
    m, p = (1, 1) if rng.random() < 0.7 else (int(rng.integers(1, 4)), int(rng.integers(1, 4)))
    gain = 10 ** rng.uniform(-2, 3)
    b = rng.normal(size=(n, m)) * gain
    c = rng.normal(size=(p, n))
    d = rng.normal(size=(p, m)) * (rng.random() < 0.3)
    return a, b, c, d


def _threads(count: int | None) -> Any:
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=count or (os.cpu_count() or 1), user_api="blas")


def _best(fn: Callable[[], Any], repeats: int) -> float:
    """Least CPU time (``time.process_time``) of ``repeats`` runs: on a shared machine the
    wall time also counts the other jobs' turns."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def _count(order: int) -> int:
    return 40 if order <= 20 else (6 if order <= 50 else (3 if order <= 100 else 2))


def _systems(order: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng([seed, order])
    return [random_order(rng, order) for _ in range(_count(order))]


def order_row(order: int, *, seed: int = 3, repeats: int = 5) -> dict[str, Any]:
    """Mean time per system of hinf_norm and AB13DD at one order, both thread settings."""
    systems = _systems(order, seed)
    reps = repeats if order <= 50 else max(1, repeats // 2)
    ours = [afc.hinf_norm(s)[0] for s in systems]
    ref = [ab13dd(*s) for s in systems]
    rel = np.abs(np.array(ours) - np.array(ref)) / np.array(ref)
    row: dict[str, Any] = {"order": order, "count": len(systems)}
    for label, count in (("single", 1), ("default", None)):
        with _threads(count):
            t_ours = _best(lambda: [afc.hinf_norm(s) for s in systems], reps) / len(systems)
            t_ref = _best(lambda: [ab13dd(*s) for s in systems], reps) / len(systems)
        row[f"t_ours_{label}"] = t_ours
        row[f"t_ref_{label}"] = t_ref
        row[f"ratio_{label}"] = t_ours / t_ref
    row["median_rel"] = float(np.median(rel))
    row["max_rel"] = float(rel.max())
    row["ours_higher"] = bool(ours[int(np.argmax(rel))] >= ref[int(np.argmax(rel))])
    return row


def per_order(orders: tuple[int, ...] = ORDERS, *, seed: int = 3) -> list[dict[str, Any]]:
    """:func:`order_row` for each order."""
    return [order_row(n, seed=seed) for n in orders]


def run(cases: int = 300, seed: int = 7) -> dict[str, Any]:
    """The 300-system comparison (orders 1–10, SISO and MIMO) of ``benchmarks.run``."""
    rng = np.random.default_rng(seed)
    systems = [random_stable_ss(rng) for _ in range(cases)]
    ours = [afc.hinf_norm(s)[0] for s in systems]
    ref = [ab13dd(*s) for s in systems]
    with _threads(1):
        t_ours = _best(lambda: [afc.hinf_norm(s) for s in systems], 3)
        t_ref = _best(lambda: [ab13dd(*s) for s in systems], 3)
    rel = np.abs(np.array(ours) - np.array(ref)) / np.array(ref)
    worst = int(np.argmax(rel))
    # who is right on the worst case: σ_max at afcsynth's peak is an attained value, so a
    # larger afcsynth value proves AB13DD low (and vice versa via a dense grid)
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


def _lines(res: dict[str, Any], rows: list[dict[str, Any]]) -> Iterator[str]:
    yield "## H∞ norm: `afcsynth.hinf_norm` against SLICOT AB13DD (slycot)"
    yield ""
    yield (
        f"{res['cases']} random stable systems (`reliability.generators.random_stable_ss`: "
        "orders 1–10, SISO and MIMO), one BLAS thread, best of 3 passes: afcsynth "
        f"{res['t_ours']:.3f} s, AB13DD {res['t_ref']:.3f} s — afcsynth takes "
        f"{1 / res['ratio']:.2f}× AB13DD's time. Median relative difference "
        f"{res['median_rel_diff']:.1e}; the largest, {res['max_rel_diff']:.1e}: afcsynth "
        f"returns {res['worst_ours']:.10g}, attained (σ_max at its peak = "
        f"{res['worst_attained']:.10g}, a 200 000-point grid gives {res['worst_grid']:.10g}), "
        f"AB13DD {res['worst_ab13dd']:.10g}."
    )
    yield ""
    yield (
        "Per order (`benchmarks.norms_bench.random_order`: the same random systems for both "
        "codes, a fifth of them lightly damped, ζ = 10⁻⁶…10⁻³, gains up to 10³; mean time "
        "per system, best of 5 passes, 2 from order 100). *single*: BLAS limited to one "
        "thread (threadpoolctl); *default*: the pools at one thread per core, afcsynth's "
        "own rule inside its call. Ratio = afcsynth ÷ AB13DD (below 1: afcsynth faster)."
    )
    yield ""
    yield (
        "| order | systems | afcsynth [µs] | AB13DD [µs] | ratio | default: afcsynth [µs] | "
        "AB13DD [µs] | ratio | median rel. diff | max rel. diff |"
    )
    yield "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    for r in rows:
        yield (
            f"| {r['order']} | {r['count']} | {r['t_ours_single'] * 1e6:.0f} | "
            f"{r['t_ref_single'] * 1e6:.0f} | {r['ratio_single']:.2f} | "
            f"{r['t_ours_default'] * 1e6:.0f} | {r['t_ref_default'] * 1e6:.0f} | "
            f"{r['ratio_default']:.2f} | {r['median_rel']:.1e} | {r['max_rel']:.1e} |"
        )
    yield ""


def section(res: dict[str, Any], rows: list[dict[str, Any]], notes: str = "") -> list[str]:
    """The section's lines, between its markers (``notes``: hand-written text after)."""
    return [BEGIN, "", *_lines(res, rows), *([notes, ""] if notes else []), END, ""]


def splice(text: str, block: list[str]) -> str:
    """``text`` with the block between the markers (or the old section) replaced."""
    new = "\n".join(block)
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1].lstrip("\n")
        return head + new + ("\n" + tail if tail else "")
    title = "## H∞ norm: `afcsynth.hinf_norm` against SLICOT AB13DD (slycot)"
    if title in text:
        head, rest = text.split(title, 1)
        nxt = rest.find("\n## ")
        tail = rest[nxt + 1 :] if nxt >= 0 else ""
        return head + new + ("\n" + tail if tail else "")
    return text.rstrip("\n") + "\n\n" + new


def main(argv: list[str] | None = None) -> int:
    """``python -m benchmarks.norms_bench [--orders 1,2,4] [--print]``."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--orders", default=",".join(map(str, ORDERS)))
    ap.add_argument("--print", action="store_true", help="print the rows, do not write")
    ap.add_argument("--out", type=Path, default=DOC)
    args = ap.parse_args(argv)
    orders = tuple(int(x) for x in args.orders.split(","))
    rows = []
    for n in orders:
        rows.append(order_row(n))
        print({k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in rows[-1].items()})
    if args.print:
        return 0
    res = run()
    notes = NOTES_FILE.read_text().strip() if NOTES_FILE.exists() else ""
    old = args.out.read_text() if args.out.exists() else ""
    args.out.write_text(splice(old, section(res, rows, notes)))
    print(f"wrote {args.out}")
    return 0


NOTES_FILE = Path(__file__).with_name("norms_notes.md")

if __name__ == "__main__":
    raise SystemExit(main())

"""afcsynth.hinf_norm against SLICOT AB13DD (slycot), on the same random systems.

``python -m benchmarks.norms_bench`` rewrites the "H∞ norm" section of docs/performance.md
(between its markers) in place; :func:`run` is the 300-system comparison the full
``python -m benchmarks.run`` uses, :func:`per_order` the sweep over orders 1–200.
"""

from __future__ import annotations

import contextlib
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


def lightly_damped_a(rng: np.random.Generator, n: int) -> np.ndarray:
    """A dense n×n A with modal blocks of damping ζ = 10^U(−6, −3) and |p| = 10^U(−2, 2)
    (one real pole if n is odd), in a random basis of condition ≤ 10."""
    import scipy.linalg

    blocks = []
    while sum(x.shape[0] for x in blocks) < n:
        if n - sum(x.shape[0] for x in blocks) >= 2:
            wn, z = 10 ** rng.uniform(-2, 2), 10 ** rng.uniform(-6, -3)
            re, im = -z * wn, wn * math.sqrt(1 - z * z)
            blocks.append(np.array([[re, im], [-im, re]]))
        else:
            blocks.append(np.array([[-(10 ** rng.uniform(-2, 2))]]))
    t = np.linalg.qr(rng.normal(size=(n, n)))[0] @ np.diag(10 ** rng.uniform(-0.5, 0.5, n))
    return np.linalg.solve(t, scipy.linalg.block_diag(*blocks) @ t)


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


@contextlib.contextmanager
def python_path() -> Iterator[None]:
    """``hinf_norm`` without its compiled kernel (what a machine without a C compiler runs)."""
    from afcsynth import norms

    saved = norms.COMPILED
    norms.COMPILED = False
    try:
        yield
    finally:
        norms.COMPILED = saved


def order_row(order: int, *, seed: int = 3, repeats: int = 5) -> dict[str, Any]:
    """Mean time per system of hinf_norm and AB13DD at one order, both thread settings,
    and of hinf_norm's Python path (one thread) where the compiled kernel takes the order."""
    from afcsynth import _norm_compiled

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
    row["t_python"] = math.nan
    if _norm_compiled.AVAILABLE and order <= _norm_compiled.MAX_STATES:
        with _threads(1), python_path():
            row["t_python"] = _best(lambda: [afc.hinf_norm(s) for s in systems], reps) / len(
                systems
            )
    row["median_rel"] = float(np.median(rel))
    row["max_rel"] = float(rel.max())
    row["ours_higher"] = bool(ours[int(np.argmax(rel))] >= ref[int(np.argmax(rel))])
    return row


STAGE_ORDERS = (4, 20, 200)
KERNEL_ORDERS = (2, 4, 8, 20, 50)


def kernel_parts(order: int, *, seed: int = 3, repeats: int = 5) -> dict[str, float]:
    """Mean CPU time per system [s] of the compiled path at ``order``: the whole
    ``hinf_norm`` call, the kernel alone (:func:`afcsynth._norm_compiled.hinf_norm`), and
    LAPACK's dgeev on one 2n × 2n Hamiltonian called from Python (scipy's wrapper, ~2 µs
    of it call overhead), the kernel's one unavoidable eigenvalue problem."""
    from scipy.linalg import lapack

    from afcsynth import _norm_compiled, _norm_start

    systems = _systems(order, seed)
    forms = [_norm_start.prepare(*s) for s in systems]
    hams = []  # the D = 0 form at the level (1 + rtol)·γ: the same size and cost
    for q, s in zip(forms, systems, strict=True):
        g = (1.0 + 1e-8) * afc.hinf_norm(s)[0]
        b, c = q.b / math.sqrt(g), q.c / math.sqrt(g)
        hams.append(np.block([[q.a, b @ b.T], [-(c.T @ c), -q.a.T]]))
    with _threads(1):
        total = _best(lambda: [afc.hinf_norm(s) for s in systems], repeats)
        kern = _best(lambda: [_norm_compiled.hinf_norm(*s, 1e-8) for s in systems], repeats)
        eig = _best(lambda: [lapack.dgeev(h, compute_vl=0, compute_vr=0) for h in hams], repeats)
        ref = _best(lambda: [ab13dd(*s) for s in systems], repeats)
    k = len(systems)
    return {
        "order": order,
        "total": total / k,
        "kernel": kern / k,
        "eig": eig / k,
        "ab13dd": ref / k,
    }


def stages(order: int, *, seed: int = 3, repeats: int = 5) -> dict[str, float]:
    """Mean CPU time per system [s] of the parts of one ``hinf_norm`` call at ``order``.

    *set-up*: validation, balancing, components, Schur forms, poles
    (:func:`afcsynth._norm_start.prepare`); *eigenbasis*: :class:`~afcsynth._norm_start.Modal`;
    *start point*: the seeds, their modal σ_max, the Newton polish and σ_max on the
    Schur form; *level test*: one Hamiltonian eigenvalue problem and its on-axis test;
    *total*: the whole call, the rest being the stability test, the checks of the test
    points and Python glue.
    """
    from afcsynth import _hamiltonian, _norm_start
    from afcsynth import _level_set as ls

    systems = _systems(order, seed)
    reps = repeats if order <= 50 else 1
    with _threads(1), python_path():
        total = _best(lambda: [afc.hinf_norm(s) for s in systems], reps)
        ref = _best(lambda: [ab13dd(*s) for s in systems], reps)
        prep = _best(lambda: [_norm_start.prepare(*s) for s in systems], reps)
        forms = [_norm_start.prepare(*s) for s in systems]
        modal = _best(lambda: [_norm_start.Modal(q) for q in forms], reps)
        modals = [_norm_start.Modal(q) for q in forms]
        seeds = [ls.seed_frequencies(q) for q in forms]

        def start() -> None:
            for q, m, w in zip(forms, modals, seeds, strict=True):
                ls.polished(q, m, w, m.sigma(w), ls.ZERO)

        t_start = _best(start, reps)
        levels = [(1.0 + 1e-8) * afc.hinf_norm(s)[0] for s in systems]
        test = _best(
            lambda: [_hamiltonian.crossings(q, g) for q, g in zip(forms, levels, strict=True)],
            reps,
        )
    k = len(systems)
    return {
        "order": order,
        "total": total / k,
        "ab13dd": ref / k,
        "setup": prep / k,
        "modal": modal / k,
        "start": t_start / k,
        "level": test / k,
    }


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


def _lines(
    res: dict[str, Any],
    rows: list[dict[str, Any]],
    parts: list[dict[str, float]],
    kparts: list[dict[str, float]],
) -> Iterator[str]:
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
        "own rule inside its call. Ratio = afcsynth ÷ AB13DD (below 1: afcsynth faster). "
        "Up to order 64 `hinf_norm` runs its compiled kernel (`afcsynth/_hinf_small.c`); "
        "*Python path* is the same call without it (one thread) — what a machine without a "
        "C compiler gets."
    )
    yield ""
    yield (
        "| order | systems | afcsynth [µs] | AB13DD [µs] | ratio | default: afcsynth [µs] | "
        "AB13DD [µs] | ratio | Python path [µs] (ratio) | median rel. diff | max rel. diff |"
    )
    yield "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    for r in rows:
        py = r.get("t_python", math.nan)
        py_cell = "—" if not math.isfinite(py) else f"{py * 1e6:.0f} ({py / r['t_ref_single']:.1f})"
        yield (
            f"| {r['order']} | {r['count']} | {r['t_ours_single'] * 1e6:.0f} | "
            f"{r['t_ref_single'] * 1e6:.0f} | {r['ratio_single']:.2f} | "
            f"{r['t_ours_default'] * 1e6:.0f} | {r['t_ref_default'] * 1e6:.0f} | "
            f"{r['ratio_default']:.2f} | {py_cell} | {r['median_rel']:.1e} | {r['max_rel']:.1e} |"
        )
    yield ""
    if kparts:
        yield (
            "Where the compiled path's time goes (CPU µs per system, one thread, the same "
            "systems; `benchmarks.norms_bench.kernel_parts`): *kernel* = the C call alone "
            "(set-up, seeds, Newton polish, level test); *glue* = the rest of `hinf_norm` "
            "(the rtol check, the validation of the tuple, the one-state closed form test); "
            "*Hamiltonian* = scipy's dgeev on one 2n × 2n Hamiltonian called from Python "
            "(~2 µs of it wrapper overhead), the one eigenvalue problem the kernel cannot "
            "avoid."
        )
        yield ""
        yield "| order | AB13DD | hinf_norm | kernel | glue | Hamiltonian (dgeev) | kernel ÷ AB13DD |"
        yield "| --- | --- | --- | --- | --- | --- | --- |"
        for k in kparts:
            yield (
                f"| {k['order']} | {k['ab13dd'] * 1e6:.0f} | {k['total'] * 1e6:.0f} | "
                f"{k['kernel'] * 1e6:.0f} | {(k['total'] - k['kernel']) * 1e6:.0f} | "
                f"{k['eig'] * 1e6:.0f} | {k['kernel'] / k['ab13dd']:.2f} |"
            )
        yield ""
    if not parts:
        return
    yield (
        "Where the Python path's time goes (without the kernel; CPU µs per system, one "
        "thread, the same systems; `benchmarks.norms_bench.stages`): *set-up* = balancing, "
        "components, Schur forms "
        "and poles; *eigenbasis* = the eigenvectors of the quasi-triangular T; *start "
        "point* = seeds, their modal σ_max, the Newton polish and σ_max on the Schur form; "
        "*level test* = one Hamiltonian eigenvalue problem; *rest* = the stability test, "
        "the test points the level test flags, validation and Python glue."
    )
    yield ""
    yield "| order | AB13DD | Python path | set-up | eigenbasis | start point | level test | rest |"
    yield "| --- | --- | --- | --- | --- | --- | --- | --- |"
    for p in parts:
        # the parts are timed separately: at 200 states their sum can exceed the call
        rest = max(0.0, p["total"] - p["setup"] - p["modal"] - p["start"] - p["level"])
        yield (
            f"| {p['order']} | {p['ab13dd'] * 1e6:.0f} | {p['total'] * 1e6:.0f} | "
            f"{p['setup'] * 1e6:.0f} | {p['modal'] * 1e6:.0f} | {p['start'] * 1e6:.0f} | "
            f"{p['level'] * 1e6:.0f} | {rest * 1e6:.0f} |"
        )
    yield ""


def section(
    res: dict[str, Any],
    rows: list[dict[str, Any]],
    parts: list[dict[str, float]] | None = None,
    kparts: list[dict[str, float]] | None = None,
) -> list[str]:
    """The section's lines between its markers: :func:`run`'s result, the
    :func:`per_order` rows, the :func:`kernel_parts` and :func:`stages` breakdowns and
    :data:`NOTES`."""
    return [BEGIN, "", *_lines(res, rows, parts or [], kparts or []), NOTES, "", END, ""]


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
    from afcsynth import _norm_compiled

    kparts = [kernel_parts(n) for n in KERNEL_ORDERS] if _norm_compiled.AVAILABLE else []
    parts = [stages(n) for n in STAGE_ORDERS]
    for p in kparts + parts:
        print({k: f"{v:.3g}" for k, v in p.items()})
    res = run()
    old = args.out.read_text() if args.out.exists() else ""
    args.out.write_text(splice(old, section(res, rows, parts, kparts)))
    print(f"wrote {args.out}")
    return 0


NOTES = (
    "How it works. Up to 64 states (and 64 inputs and outputs) `hinf_norm` runs one call "
    "of a C extension, `afcsynth/_hinf_small.c` (loaded by `afcsynth/_norm_compiled.py`; "
    "`afcsynth.norms.COMPILED` says whether it is built). It takes the steps of the Python "
    "path below in the same order and with the same arithmetic: the power-of-two balancing "
    "(dgebal on the same augmented matrix), the strongly connected components of A in the "
    "same order (the same reach sets, most states reached first, ties by the smallest "
    "state), the permutation to block upper triangular form, a real Schur form for each "
    "component of three or more states (dgees, unblocked at these sizes, so it is the one "
    "scipy returns; components of one or two states kept as given) with the blocks beside "
    "it transformed alike, the poles from the diagonal blocks, the stability rule, "
    "the seeds, σ_max by the quasi-triangular back substitution with the 2×2 blocks "
    "through the factored determinant, safeguarded Newton steps on dσ²/dω for the eight "
    "best seeds (exact second derivatives for a vector G, secants of exact slopes from "
    "the leading singular vectors for a MIMO G — on the Schur form itself, where the "
    "Python path steps in the eigenbasis), then the level test at (1 + rtol)·γ with the "
    "explicit Hamiltonian (the even pencil, dggev, when σ_max(D) > γ/2) and the same "
    "imaginary-axis classification, and the flagged frequencies and their midpoints as "
    "test points. LAPACK comes from SciPy's `scipy.linalg.cython_lapack` capsules at "
    "import time, so the extension links against nothing but Python and adds no "
    "dependency. Anything it does not handle — B = 0 or C = 0, a non-finite number, a LAPACK "
    "failure, the iteration limit — returns None, and the Python path runs unchanged. "
    "From 32 states the call runs under afcsynth's BLAS thread rule: with the pools at "
    "one thread per core OpenBLAS threads the small products of LAPACK's multishift QR "
    "(dlaqr0, from 75 rows of the Hamiltonian), and the kernel took 157 ms instead of "
    "2.0 ms at order 50 (29 ms instead of 3.3 at 64); below 32 states the 8 µs the "
    "threadpoolctl context costs would be half the call at order 2.\n\n"
    "Where the time goes now: in the kernel, one Hamiltonian eigenvalue problem (two "
    "fifths of its time at order 8, half at 20, two thirds at 50: the table above, where "
    "scipy's dgeev includes ~2 µs of wrapper), then the Schur form and the Newton steps; "
    "the glue is the Python call "
    "itself, `rtol`'s check and the validation of the tuple (4 µs of numpy sums for the "
    "finiteness test), about 6 µs, which is why orders 1–2 gain least. AB13DD runs the "
    "same kind of level-set iteration in Fortran, so the two codes now differ by what "
    "each does per level test, not by interpreter overhead.\n\n"
    "Why C and not a library: no library computes this. python-control's `norm` returns "
    "wrong values on the cases the module docstring of `afcsynth/norms.py` names, and "
    "slycot's AB13DD — the reference here, an optional test dependency — is less accurate "
    "on lightly damped systems (below); SciPy offers the LAPACK pieces but every call "
    "from Python costs 1–2 µs, and the Python path makes about 300 of them. The C is "
    "plain C99 against the CPython API and the buffer protocol (no NumPy C API, no "
    "Cython), built by `setup.py` as an optional extension.\n\n"
    "The Python path (what runs above 64 states, or everywhere without the extension; "
    "`afcsynth/norms.py`, `_norm_start.py`, `_hamiltonian.py`): the same level-set "
    "algorithm, started at the peak — the seeds evaluated on all frequencies at once "
    "through one eigen-decomposition of the quasi-triangular T, the best moved to local "
    "maxima of σ_max by Newton steps, σ_max there taken on the balanced Schur form; "
    "where the modal and the Schur-form σ_max differ by more than rtol/4 at the peak the "
    "flagged test points are polished by Brent on the Schur form. One state with a vector "
    "G or D = 0 is a closed form on both paths (σ_max is monotone in ω²).\n\n"
    "**Limits.** Without a C compiler at install time (`pip install` still succeeds, "
    "`afcsynth.norms.COMPILED` is False) every norm takes the Python path, whose times "
    "are the *Python path* column: about 29× AB13DD at order 2, 18× at 4, 11× at 8, "
    "4× at 20 and 1.7× at 50. Above 64 states and for more than 64 inputs or outputs the "
    "Python path runs whether the kernel is built or not (a block-triangular A is no longer "
    'a limit: see "H∞ norm on the example plants" below).\n\n'
    "Against the issue's targets: **within 2× of AB13DD below order 50 — met** with the "
    "kernel (the table; `tests/test_norms_performance.py::"
    "test_target_within_two_of_ab13dd_on_small_systems`, a slow test, asserts ≤ 2× at "
    "orders 2–20, measured 0.78–0.97× in this session's runs at load 1–2; "
    "`test_within_two_of_ab13dd_at_50_and_ahead_from_200` ≤ 2× at 50, measured "
    "1.05–1.12×, where the Hamiltonian is two thirds of the kernel). **Ahead of AB13DD from "
    "order 100 — met** on the Python path: 0.87× at 100 and 0.89× at 200 in the table, "
    "0.92–0.93× in four runs of `test_target_ahead_of_ab13dd_from_order_100` (a slow test, "
    "no longer xfail; load ≈ 1.4). Two things moved it from parity (0.95–1.33× in session "
    "5): scipy's `dgeev` wrapper defaulted to the minimal workspace (4·2n), which makes "
    "LAPACK's Hessenberg reduction run unblocked — with the optimal workspace from "
    "`dgeev_lwork` (from 128 rows of the Hamiltonian, below which dgehrd is unblocked "
    "anyway) one eigenvalue problem at order 100 takes 5.0 instead of 5.5 ms; and the ratio "
    "test now warms both codes with one untimed pass, since the first calls of each run "
    "1.5–2.5× slower on fresh heap pages and the least of three passes did not always leave "
    "that behind (it had timed a cold afcsynth against a warm AB13DD).\n\n"
    "A defect found while testing the kernel on block-triangular systems, and fixed on "
    "both paths: a peak narrower than the accuracy of the crossings the level test flags "
    "(a 12-state modal system with a mode at 5.0927647 rad/s and a gain near 7·10⁵; the "
    "crossings at (1 + rtol)·γ came out at 5.092758 and 5.092773, σ_max there and at "
    "their midpoint below the level) had been taken for an artefact, and both paths "
    "returned 4.1e−6 below the norm — outside the rtol the docstring promises (AB13DD is "
    "2.8e−6 low on the same system). Before flagged crossings may be called artefacts, "
    "the Python path now runs Brent's method on the quasi-triangular form between them "
    "(`afcsynth/_level_set.py: narrow_peak`) and the kernel a golden-section search from "
    "the same bracket; a higher point continues the iteration. The same check corrected a "
    "MIMO system with gains near 1e−195 on which the kernel's Newton steps had stopped "
    "9.7e−7 short. Campaign (a) of docs/reliability.md (10⁴ norms against a dense grid, "
    "regenerated by `python -m reliability.report --only norms`) finds no value below the "
    "grid and a worst excess of 1.4e−14. "
    "What the check costs: the kernel's search takes about 20 evaluations of σ_max "
    "whenever the level test flags crossings without a higher test point (the pair of "
    "eigenvalues splitting off the axis at the peak does that often), so order 50 "
    "went from 1.05–1.12× to 1.16× AB13DD (orders 2–20 0.70–0.87×, unchanged within "
    "noise); on the Python path a 129-point grid of the trusted eigenbasis's σ_max "
    "screens the bracket first (0.13 ms at 100 states) and Brent runs only on a point "
    "above the level, so order 100 is 0.95–0.98× (it was 0.92–0.93×).\n\n"
    "Accuracy is unchanged: on 540 random systems (orders 1–64, a third lightly damped, "
    "gains to 10⁴, 45 unstable; `tests/test_norms_compiled.py`) the kernel's values "
    "differ from the Python path's by a median of 2.0e−16 and at most 2.0e−10, are never "
    "below its certified bound, are attained (σ_max at the returned peak reproduces "
    "them to 1e−12), and pass an independent check — the Python Hamiltonian at "
    "(1 + rtol)·value flags no frequency where σ_max exceeds the level — with 1.02 "
    "Hamiltonian eigenproblems per stable system. The Python path in turn agrees with "
    "the older Schur-form level-set iteration (median below 1e−12, at most 2e−8 = "
    "2·rtol: `test_same_values_as_the_schur_form_iteration`). The largest differences "
    "from AB13DD in the per-order table (up to 7e−8 at orders 12–20, lightly damped "
    "modes with gains near 10⁶) are AB13DD high: σ_max in 40-digit arithmetic (mpmath) "
    "at the common peak frequency lies 4.5e−9, 1.9e−8 and 4.9e−9 from afcsynth's value "
    "and 4.0e−8, 5.4e−8 and 4.8e−8 below AB13DD's (orders 12, 16, 20; measured "
    "2026-12-15) — both within the conditioning of those responses, "
    "ε‖A‖κ(V)/ζ ≈ 1e−8, and afcsynth the closer."
)

if __name__ == "__main__":
    raise SystemExit(main())

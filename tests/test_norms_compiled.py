"""The compiled kernel of `hinf_norm` (afcsynth/_hinf_small.c, issue 18 item 6) against the
Python path on the same systems, against an independent Hamiltonian check and AB13DD."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import afcsynth._hamiltonian as ham
from afcsynth import _norm_compiled as kernel
from afcsynth import _norm_start as start
from afcsynth import norms
from afcsynth.norms import hinf_norm, sigma_max
from benchmarks import norms_bench, norms_plants

pytestmark = pytest.mark.skipif(not kernel.AVAILABLE, reason="afcsynth._hinf_small not built")

RTOL = 1e-8


def _campaign(count: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """Orders 1–20 (one in ten 21–64); a third lightly damped, one in five with gains up
    to 1e4, one in twelve unstable; SISO/MIMO and D ≠ 0 as `norms_bench.random_order`."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        n = int(rng.integers(21, 65)) if i % 10 == 9 else int(rng.integers(1, 21))
        a, b, c, d = norms_bench.random_order(rng, n)
        if i % 3 == 0:
            a = norms_bench.lightly_damped_a(rng, n)
        if i % 5 == 1:
            b = b * 10.0 ** rng.uniform(2, 4)
        if i % 12 == 5:  # shift the least stable pole into the right half-plane
            a = a + (0.5 - float(np.max(np.linalg.eigvals(a).real))) * np.eye(n)
        out.append((a, b, c, d))
    return out


def _python_path(monkeypatch: pytest.MonkeyPatch, s: tuple[np.ndarray, ...]) -> tuple:
    with monkeypatch.context() as mp:
        mp.setattr(norms, "COMPILED", False)
        return hinf_norm(s)


def test_compiled_against_the_python_path_on_540_systems(monkeypatch: pytest.MonkeyPatch) -> None:
    systems = _campaign(540, 18)
    diffs, handled, unstable = [], 0, 0
    for i, s in enumerate(systems):
        got = kernel.hinf_norm(*s, RTOL)
        ref = _python_path(monkeypatch, s)
        if got is None:
            continue
        handled += 1
        value, peak = got
        if start.first_order(*s) is None:  # (else the closed form answers first)
            assert (value, peak) == hinf_norm(s)  # the dispatch returns the kernel's answer
        if math.isinf(ref[0]):
            unstable += 1
            assert math.isinf(value), i
            assert peak == pytest.approx(ref[1], rel=1e-12, abs=1e-300), i
            continue
        assert math.isfinite(value), i
        assert value >= ref[0] * (1 - 1e-8), (i, value, ref)  # never below Python's bound
        diffs.append(abs(value - ref[0]) / ref[0])
        at = float(sigma_max(s, [peak])[0])
        assert at == pytest.approx(value, rel=1e-12), (i, at, value)  # attained at the peak
        # certified, independently: Python's Hamiltonian at (1 + rtol)·value flags no
        # frequency (nor midpoint) where σ_max exceeds the level
        level = (1 + RTOL) * value
        ws = ham.crossings(start.prepare(*s), level)
        if ws.size:
            test = np.concatenate([ws, 0.5 * (ws[:-1] + ws[1:])])
            assert float(np.max(sigma_max(s, test))) <= level, i
    assert handled >= 0.9 * len(systems), handled
    assert unstable >= 30, unstable
    assert float(np.median(diffs)) < 1e-12, np.median(diffs)
    assert max(diffs) <= 2e-8, max(diffs)


def test_agrees_with_ab13dd() -> None:
    pytest.importorskip("slycot")
    rel = []
    for s in _campaign(120, 7):
        value, _ = hinf_norm(s)
        if not math.isfinite(value):
            continue
        ref = norms_bench.ab13dd(*s)
        assert value == pytest.approx(ref, rel=1e-6)
        rel.append(abs(value - ref) / ref)
    # 8.7e−11 here, the Python path's too (it agrees with the kernel to 1e−12): these
    # systems are more lightly damped than test_norms_performance's, where AB13DD's own
    # accuracy is the limit (docs/performance.md)
    assert float(np.median(rel)) < 1e-9


def test_closed_forms() -> None:
    # 1/(s² + s + 1): 2/√3 at 1/√2; 1/(s² + 2ζs + 1), ζ = 1e−4: 1/(2ζ√(1 − ζ²)) at √(1 − 2ζ²)
    a = np.array([[0.0, 1.0], [-1.0, -1.0]])
    b, c, d = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))
    value, peak = kernel.hinf_norm(a, b, c, d, RTOL)  # type: ignore[misc]
    assert value == pytest.approx(2 / math.sqrt(3), rel=1e-15)
    assert peak == pytest.approx(1 / math.sqrt(2), rel=1e-7)  # a flat maximum
    z = 1e-4
    a = np.array([[0.0, 1.0], [-1.0, -2 * z]])
    value, peak = kernel.hinf_norm(a, b, c, d, RTOL)  # type: ignore[misc]
    assert value == pytest.approx(1 / (2 * z * math.sqrt(1 - z * z)), rel=1e-12)
    assert peak == pytest.approx(math.sqrt(1 - 2 * z * z), rel=1e-12)
    # the marginally stable 1/(s² + 1): unstable by the documented rule, |Im p| = 1
    assert kernel.hinf_norm(np.array([[0.0, 1.0], [-1.0, 0.0]]), b, c, d, RTOL) == (math.inf, 1.0)


def test_strided_arrays_and_what_the_kernel_leaves_to_python() -> None:
    rng = np.random.default_rng(3)
    a, b, c, d = norms_bench.random_order(rng, 6)
    big = np.zeros((12, 12))
    big[::2, ::2] = a  # a strided view of the same numbers
    assert kernel.hinf_norm(big[::2, ::2], b, c, d, RTOL) == kernel.hinf_norm(a, b, c, d, RTOL)
    # two strongly connected components (block triangular A): taken, the Python path's value
    a2 = scipy.linalg.block_diag(a[:3, :3] - 10 * np.eye(3), a[3:, 3:] - 10 * np.eye(3))
    got = kernel.hinf_norm(a2, b, c, d, RTOL)
    assert got is not None
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(norms, "COMPILED", False)
        assert got[0] == pytest.approx(hinf_norm((a2, b, c, d))[0], rel=1e-12)
    # outside 1..MAX_STATES, non-float64, B = 0: None
    assert kernel.hinf_norm(a.astype(np.float32), b, c, d, RTOL) is None
    assert kernel.hinf_norm(a, 0 * b, c, d, RTOL) is None
    n = kernel.MAX_STATES + 1
    assert kernel.hinf_norm(-np.eye(n), np.ones((n, 1)), np.ones((1, n)), d[:1, :1], RTOL) is None


def test_peak_at_infinity_through_the_pencil(monkeypatch: pytest.MonkeyPatch) -> None:
    # G = 1 − [(sI − A)⁻¹]₁₁ rises from 0.499 at DC to 1 at infinity: σ_max(D) > γ/2, the
    # level test takes the even pencil, and the norm is σ_max(D) = 1 with peak inf
    a = np.array([[-2.0, 0.1], [0.1, -3.0]])
    b, c, d = np.array([[1.0], [0.0]]), np.array([[-1.0, 0.0]]), np.ones((1, 1))
    before = kernel.hamiltonian_count()
    assert kernel.hinf_norm(a, b, c, d, RTOL) == (1.0, math.inf)
    assert kernel.hamiltonian_count() == before + 1  # one pencil, certified at once
    assert _python_path(monkeypatch, (a, b, c, d)) == (1.0, math.inf)
    # a MIMO D ≠ 0 with the peak near σ_max(D): the pencil too, the Python path's value
    rng = np.random.default_rng(9)
    for _ in range(20):
        a, b, c, _ = norms_bench.random_order(rng, int(rng.integers(1, 9)))
        b = 1e-3 * b / np.linalg.norm(b)
        d = rng.normal(size=(c.shape[0], b.shape[1]))
        got = kernel.hinf_norm(a, b, c, d, RTOL)
        assert got is not None
        ref = _python_path(monkeypatch, (a, b, c, d))
        assert got[0] == pytest.approx(ref[0], rel=2e-8) and got[0] >= ref[0] * (1 - 1e-8)
        if math.isfinite(got[1]):
            assert float(sigma_max((a, b, c, d), [got[1]])[0]) == pytest.approx(got[0], rel=1e-12)
        else:
            assert got[0] == pytest.approx(float(np.linalg.norm(d, 2)), rel=1e-14)


def test_odd_inputs_give_none_or_the_python_value(monkeypatch: pytest.MonkeyPatch) -> None:
    """Sparse A (often several components), gains of 1e150 and 1e−200, Fortran-ordered, reversed
    and read-only arrays: the kernel declines (None) or agrees with the Python path."""
    rng = np.random.default_rng(123)
    declined = 0
    for i in range(240):
        a, b, c, d = norms_bench.random_order(rng, int(rng.integers(1, 30)))
        kind = i % 6
        if kind == 1:
            a = a * (rng.random(a.shape) < 0.3)
        elif kind == 2:
            b = b * 1e150
        elif kind == 3:
            c = c * 1e-200
        elif kind == 4:
            a, b = np.asfortranarray(a), np.asfortranarray(b)
        elif kind == 5:
            a = a[::-1, ::-1][::-1, ::-1]
            a.setflags(write=False)
        got = kernel.hinf_norm(a, b, c, d, RTOL)
        if got is None:
            declined += 1
            continue
        ref = _python_path(monkeypatch, (a, b, c, d))
        if math.isinf(ref[0]):
            assert math.isinf(got[0]), i
            continue
        assert got[0] >= ref[0] * (1 - 1e-8) and got[0] == pytest.approx(ref[0], rel=2e-8), i
    # 44 of the 80 with extreme gains (σ_max or an intermediate over- or underflows); the
    # sparse ones (several components) are taken since session 6, none of the rest declines
    assert declined <= 50, declined


def test_fallback_python_path(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the kernel (COMPILED False, or the kernel declining) hinf_norm takes the
    Python path and still returns the norm: the same values to 1e−12 median."""
    systems = _campaign(60, 21)
    with_kernel = [hinf_norm(s) for s in systems]
    before = kernel.hamiltonian_count()
    monkeypatch.setattr(norms, "COMPILED", False)
    without = [hinf_norm(s) for s in systems]
    assert kernel.hamiltonian_count() == before  # the kernel was not called
    monkeypatch.setattr(norms, "COMPILED", True)
    monkeypatch.setattr(kernel, "hinf_norm", lambda *args: None)  # declines everything
    declined = [hinf_norm(s) for s in systems]
    assert declined == without
    pairs = zip(with_kernel, without, strict=True)
    rel = [abs(x[0] - y[0]) / y[0] for x, y in pairs if y[0] < math.inf]
    assert float(np.median(rel)) < 1e-12 and max(rel) <= 2e-8


def test_one_hamiltonian_eigenproblem_per_norm_in_the_kernel() -> None:
    rng = np.random.default_rng(2)
    systems = [norms_bench.random_order(rng, int(rng.integers(2, 21))) for _ in range(60)]
    before = kernel.hamiltonian_count()
    handled = sum(kernel.hinf_norm(*s, RTOL) is not None for s in systems)
    assert handled >= 55
    assert kernel.hamiltonian_count() - before <= 1.15 * handled


def _check(monkeypatch: pytest.MonkeyPatch, s: tuple[np.ndarray, ...], rel: float) -> float:
    """The kernel takes ``s``: its value against the Python path's (within ``rel``, never
    below its bound), attained at the peak, and certified by the Python Hamiltonian at
    (1 + rtol)·value; returns the relative difference (inf for an unstable system)."""
    got = kernel.hinf_norm(*s, RTOL)
    assert got is not None
    value, peak = got
    ref = _python_path(monkeypatch, s)
    if math.isinf(ref[0]):
        assert math.isinf(value) and peak == pytest.approx(ref[1], rel=1e-12, abs=1e-300)
        return math.inf
    assert value == pytest.approx(ref[0], rel=rel) and value >= ref[0] * (1 - 1e-8)
    if math.isfinite(peak):
        assert float(sigma_max(s, [peak])[0]) == pytest.approx(value, rel=1e-12)
    level = (1 + RTOL) * value
    ws = ham.crossings(start.prepare(*s), level)
    if ws.size:
        test = np.concatenate([ws, 0.5 * (ws[:-1] + ws[1:])])
        assert float(np.max(sigma_max(s, test))) <= level
    return abs(value - ref[0]) / ref[0]


def test_the_example_plants(monkeypatch: pytest.MonkeyPatch) -> None:
    """The real plants: every one has several strongly connected components (modal forms,
    loops, cascades); the kernel takes them with the Python path's value to 1e−12 (measured
    0 to 8.3e−16) and AB13DD's to 1e−6."""
    import afcsynth as afc
    from afcsynth import lti
    from afcsynth.analysis import loop_maps

    plants = norms_plants.example_plants()
    for fam in ("hdd_family", "grid_lcl_family"):
        members = afc.load_spec(fam).uncertainty.family.members
        plants.update({f"{fam}[{k}]": lti.state_space(x) for k, x in enumerate(members)})
    model = afc.load_spec("grid_lcl_converter").model()
    plants["K_L"] = lti.state_space(
        loop_maps.K_L(model, afc.synthesis.hinf_fast(model, decay=0.05).L)
    )
    assert len(plants) == 24  # 4 plants, 1 − K_L P̄1, 10 + 8 members, K_L
    for name, s in plants.items():
        comps = start._components(start._balance(*s[:3])[0] != 0)
        assert comps is not None and (len(comps) >= 2) == (name != "K_L"), name
        assert _check(monkeypatch, s, 1e-12) < 1e-12, name
    pytest.importorskip("slycot")
    for name, s in plants.items():
        assert hinf_norm(s)[0] == pytest.approx(norms_bench.ab13dd(*s), rel=1e-6), name


def test_block_triangular_systems(monkeypatch: pytest.MonkeyPatch) -> None:
    """Modal forms (ζ down to 1e−6, |p| over six decades, gains to 1e6), cascades, mixed
    component sizes, permuted states (`norms_plants.block_triangular`), orders 2–64, 2 to
    24 components: the kernel takes every one, with the Python path's value (median
    1.5–1.7e−16 in six seeds, 2900 systems), never below it, attained and certified.

    Measured maxima: 1.6e−12 here (seed 6), 2.6e−11 and 1.2e−9 in two other seeds (the
    kernel the higher: peaks located more precisely by its Newton steps on the Schur form).
    Seed 5, i = 92 had the Python path 4.1e−6 *low*, a peak narrower than the level test's
    crossings (fixed on both paths: tests/test_norms.py::
    test_a_peak_narrower_than_the_level_tests_crossings)."""
    rng = np.random.default_rng(6)
    diffs, comps = [], []
    for i in range(400):
        s = norms_plants.block_triangular(rng, i)
        found = start._components(start._balance(*s[:3])[0] != 0)
        assert found is not None
        comps.append(len(found))
        diffs.append(_check(monkeypatch, s, 2e-10))
    assert min(comps) >= 2 and max(comps) >= 20
    assert max(diffs) < math.inf  # all stable
    assert float(np.median(diffs)) < 1e-14, np.median(diffs)
    assert max(diffs) <= 2e-10, max(diffs)


def _kernel_form(s: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    n, (p, m) = s[0].shape[0], s[3].shape
    out = kernel._hinf_small.form(*s)
    assert out is not None
    t, zb, cz, poles, blocks = out
    return (
        np.array(t).reshape(n, n, order="F"),
        np.array(zb).reshape(n, m, order="F"),
        np.array(cz).reshape(p, n, order="F"),
        np.array(poles),
        tuple(map(tuple, blocks)),
    )


def test_the_kernels_form_is_the_python_paths() -> None:
    """The kernel's set-up (`form`) against `_norm_start.prepare` (block-triangular systems,
    the example plants, dense ones): the same diagonal blocks
    in the same order, bit-identical poles and diagonal blocks of T (the same components,
    permutation and dgees calls), and the off-diagonal blocks, QᵀB and CQ within a few ε
    (products summed in another order than BLAS's: measured 2.1e−16, 3.5e−16, 4.0e−16 of
    the largest entry over 500 systems)."""
    rng = np.random.default_rng(1)
    systems = [norms_plants.block_triangular(rng, i) for i in range(200)]
    systems += list(norms_plants.example_plants().values()) + _campaign(60, 18)  # + dense
    for s in systems:
        t, zb, cz, poles, blocks = _kernel_form(s)
        ref = start.prepare(*s)
        assert blocks == ref.blocks
        assert np.array_equal(poles, ref.poles)
        for begin, size in blocks:
            cut = slice(begin, begin + size)
            assert np.array_equal(t[cut, cut], ref.t[cut, cut])
        assert np.abs(t - ref.t).max() <= 2e-15 * np.abs(ref.t).max()
        assert np.abs(zb - ref.zb).max() <= 2e-15 * np.abs(ref.zb).max()
        assert np.abs(cz - ref.cz).max() <= 2e-15 * np.abs(ref.cz).max()

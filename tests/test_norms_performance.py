"""Issue 18 item 6: `hinf_norm` against SLICOT AB13DD, time and accuracy, same systems.

Times are CPU seconds (``time.process_time``), least of several passes, both codes in the
same run (benchmarks/norms_bench.py). The quick tests hold generous margins so that a
loaded machine does not fail them; the targets are the ``slow`` tests.
"""

from __future__ import annotations

import math
import shutil
import sysconfig

import numpy as np
import pytest

import afcsynth._hamiltonian as ham
from afcsynth import _norm_start as start
from afcsynth import norms
from afcsynth._level_set import level_set
from afcsynth.norms import hinf_norm, sigma_max
from benchmarks import norms_bench, norms_plants

slycot = pytest.importorskip("slycot")


def _ratio(order: int, count: int, repeats: int = 3) -> float:
    rng = np.random.default_rng([11, order])
    systems = [norms_bench.random_order(rng, order) for _ in range(count)]
    with norms_bench._threads(1):
        for s in systems:  # one untimed pass of each: the first calls of both codes run
            hinf_norm(s)  # 1.5-2.5x slower (fresh heap pages), which the least of a few
            norms_bench.ab13dd(*s)  # repeats does not always leave behind
        ours = norms_bench._best(lambda: [hinf_norm(s) for s in systems], repeats)
        ref = norms_bench._best(lambda: [norms_bench.ab13dd(*s) for s in systems], repeats)
    return ours / ref


def test_the_kernel_is_built_where_a_compiler_is() -> None:
    """setup.py's extension is optional, so a failed build would only skip the kernel's
    tests: where the C compiler Python was built with exists, the kernel must be there."""
    cc = (sysconfig.get_config_var("CC") or "").split()
    if not cc or shutil.which(cc[0]) is None:
        pytest.skip("no C compiler: hinf_norm runs its Python path")
    assert norms.COMPILED, (
        "afcsynth._hinf_small is not built although a C compiler exists: run `make test` "
        "(it reinstalls) or `python setup.py build_ext --inplace`"
    )


def test_quick_ratio_against_ab13dd() -> None:
    # with the compiled kernel (afcsynth/_hinf_small.c), measured here (load ≈ 1 on 2
    # cores, three runs each): order 1 1.21–1.22×, order 2 0.84–0.86×, order 20 0.78–0.80×;
    # the Python path alone: 2.7× at order 1 (its MIMO systems with D ≠ 0: the kernel
    # takes those), 28× at 2, 3.3–3.9× at 20 (docs/performance.md)
    if not norms.COMPILED:  # no C compiler at install time: the Python path's margins
        assert _ratio(1, 40) < 6.0
        assert _ratio(20, 12) < 8.0
        return
    assert _ratio(1, 40) < 2.5
    assert _ratio(2, 40) < 1.8
    assert _ratio(20, 12) < 1.6


def test_example_plants_kernel_against_python_path_and_ab13dd() -> None:
    """The example plants (block-triangular A) and one cascade of a design: the kernel
    takes them. Measured (CPU, one thread, warmed; load ≈ 0.2–0.5): kernel ÷ AB13DD 0.60
    (pmsm, 3 states), 0.68 (grid LCL, 4), 0.67 (hdd_runout, 14), 0.84 (hdd track
    following, 18), 1.11 (1 − K_L P̄1, 18 states with a 14-state component); the Python
    path 4.6–27× the kernel (docs/performance.md)."""
    if not norms.COMPILED:
        pytest.skip("the kernel is not built")
    for row in norms_plants.plant_times(calls=20, repeats=3):
        assert row["kernel"] < 2.0 * row["ab13dd"], row
        assert row["python"] > 2.0 * row["kernel"], row


def test_one_hamiltonian_eigenproblem_per_norm(monkeypatch: pytest.MonkeyPatch) -> None:
    """The start point is the peak: the first level test certifies (the time at n ≥ 20).
    On the Python path; tests/test_norms_compiled.py counts the compiled kernel's."""
    monkeypatch.setattr(norms, "COMPILED", False)
    calls = [0]
    real = ham.hamiltonian_eigs

    def counting(*args: object) -> object:
        calls[0] += 1
        return real(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(ham, "hamiltonian_eigs", counting)
    rng = np.random.default_rng(2)
    systems = [norms_bench.random_order(rng, int(rng.integers(2, 21))) for _ in range(60)]
    for s in systems:
        hinf_norm(s)
    assert calls[0] <= 1.15 * len(systems), calls[0]


@pytest.mark.slow
def test_within_two_of_ab13dd_at_50_and_ahead_from_200() -> None:
    # measured (one thread, session 5 after the merge, load ≈ 2): 1.85–1.96× at 50,
    # 0.65–0.69× at 200, where the one Hamiltonian eigenproblem is most of both times;
    # with the compiled kernel 1.05–1.07× at 50 (session 6, load ≈ 1), 1.16× with the
    # narrow-peak search (tests/test_norms.py::test_a_peak_narrower_than_the_level_tests_crossings)
    assert _ratio(50, 6) <= 2.0
    assert _ratio(200, 2, repeats=2) < 1.0


@pytest.mark.slow
def test_target_ahead_of_ab13dd_from_order_100() -> None:
    # measured (session 6, load ≈ 1.4, both codes warmed): 0.92–0.93× in four runs; it was
    # at parity (0.95–1.33×) while dgeev ran with the wrapper's minimal workspace;
    # 0.95–0.98× with the narrow-peak screen of afcsynth._level_set (three runs)
    assert _ratio(100, 3, repeats=3) < 1.0


@pytest.mark.slow
@pytest.mark.parametrize("order", [2, 4, 8, 12, 16, 20])
def test_target_within_two_of_ab13dd_on_small_systems(order: int) -> None:
    # met by the compiled kernel: 0.79–0.91× (load ≈ 1, three runs each); the Python path
    # alone was 27–29× (order 2), 17–19× (4), 9–11× (8), 3.3–3.9× (20): ~300 numpy calls
    if not norms.COMPILED:
        pytest.skip("afcsynth._hinf_small not built: the Python path's times")
    assert _ratio(order, 40, repeats=5) <= 2.0


# --------------------------------------------------------------------------
# accuracy
# --------------------------------------------------------------------------


def _systems(count: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """Orders 1–12; a third lightly damped (ζ = 1e−6…1e−3), gains up to 1e4."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        n = int(rng.integers(1, 13))
        a, b, c, d = norms_bench.random_order(rng, n)
        if i % 3 == 0:  # force light damping: modal blocks with ζ = 10^U(−6, −3)
            a = norms_bench.lightly_damped_a(rng, n)
        if i % 5 == 1:
            b = b * 10.0 ** rng.uniform(2, 4)  # high gain
        out.append((a, b, c, d))
    return out


def test_agrees_with_ab13dd_on_240_random_systems() -> None:
    rel = []
    for i, s in enumerate(_systems(240, 99)):
        value, peak = hinf_norm(s)
        ref = norms_bench.ab13dd(*s)
        assert value == pytest.approx(ref, rel=1e-6), (i, value, ref)
        at = float(sigma_max(s, [peak])[0])
        assert at == pytest.approx(value, rel=1e-12), i  # attained at the peak
        rel.append(abs(value - ref) / ref)
    assert float(np.median(rel)) < 1e-11, np.median(rel)


def test_same_values_as_the_schur_form_iteration() -> None:
    """The modal start changes the cost, not the result: against the level-set iteration
    on the quasi-triangular form alone (seeds, Hamiltonian, Brent), rtol 1e−8 each."""
    diffs = []
    for s in _systems(120, 5):
        value, _ = hinf_norm(s)
        old, _ = level_set(start.prepare(*s), 1e-8)
        assert value >= old * (1 - 1e-8)  # never below the older lower bound
        diffs.append(abs(value - old) / old)
    assert float(np.median(diffs)) < 1e-12
    assert max(diffs) < 2e-8


# --------------------------------------------------------------------------
# the pieces
# --------------------------------------------------------------------------


def test_first_order_closed_form() -> None:
    rng = np.random.default_rng(4)
    grid = np.concatenate([[0.0], np.geomspace(1e-4, 1e4, 4001), [np.inf]])
    for _ in range(30):
        p, m = (1, int(rng.integers(1, 4))) if rng.random() < 0.5 else (int(rng.integers(1, 4)), 1)
        a = np.array([[-(10 ** rng.uniform(-2, 2))]])
        b, c = rng.normal(size=(1, m)), rng.normal(size=(p, 1))
        d = rng.normal(size=(p, m)) * (rng.random() < 0.6)
        value, peak = hinf_norm((a, b, c, d))
        assert value == pytest.approx(float(np.max(sigma_max((a, b, c, d), grid))), rel=1e-12)
        assert peak in (0.0, math.inf)
    assert hinf_norm((np.array([[0.0]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)))) == (
        math.inf,
        0.0,
    )


def test_components_match_scipy_and_triangularise() -> None:
    from afcsynth.lti._triangular import _topological_components

    rng = np.random.default_rng(8)
    for _ in range(50):
        n = int(rng.integers(2, 30))
        nz = rng.random((n, n)) < rng.uniform(0.02, 0.3)
        comps = start._components(nz)
        assert comps is not None
        ref = _topological_components(nz.astype(float))
        assert sorted(map(tuple, comps)) == sorted(map(tuple, ref))
        perm = np.concatenate(comps)
        owner = np.empty(n, dtype=int)
        for k, comp in enumerate(comps):
            owner[comp] = k
        rows, cols = np.nonzero(nz)
        assert np.all(owner[rows] <= owner[cols])  # block upper triangular
        assert sorted(perm.tolist()) == list(range(n))


def test_explicit_hamiltonian_with_feedthrough_matches_the_pencil() -> None:
    rng = np.random.default_rng(6)
    for _ in range(10):
        a, b, c, _ = norms_bench.random_order(rng, 6)
        d = 0.05 * rng.normal(size=(c.shape[0], b.shape[1]))
        sys = start.prepare(a, b, c, d)
        gamma = 0.9 * hinf_norm((a, b, c, d))[0]
        lam, _ = ham.hamiltonian_eigs(sys, gamma)
        lam_p, _ = ham.hamiltonian_eigs(sys, gamma, pencil=True)
        assert lam.size == lam_p.size == 2 * a.shape[0]
        dist = np.min(np.abs(lam[:, None] - lam_p[None, :]), axis=1)
        assert np.max(dist) <= 1e-9 * np.max(np.abs(lam))


def test_repeated_poles_same_as_the_schur_form_iteration() -> None:
    """Nearly defective eigenbases (repeated real or lightly damped poles, a Jordan block)
    do not change the result: against the Schur-form iteration to 1e−12."""
    from afcsynth.lti import state_space

    systems = []
    for k in range(2, 9):
        systems.append(state_space(([1.0, 0.5], np.real(np.poly([-1.0] * k)))))
        systems.append(state_space(([1.0, 0.5], np.real(np.poly([-0.01 + 1j, -0.01 - 1j] * k)))))
    for n in (3, 6, 10):
        a = -np.eye(n) + np.diag(np.ones(n - 1), 1)
        systems.append((a, np.ones((n, 1)), np.ones((1, n)), np.zeros((1, 1))))
    for s in systems:
        value, _ = hinf_norm(s)
        old, _ = level_set(start.prepare(*s), 1e-8)
        assert value == pytest.approx(old, rel=1e-12)

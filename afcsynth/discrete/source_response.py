"""P̄1(e^{jω_kT_s}) of the plant *as the user described it*, sampled by ZOH with delay.

A discrete certificate is proved on the stored realisation (A, B, C, D) of the continuous
plant. To make the claim about the user's own description (tf, zpk, modes, ss, loop:
:class:`afcsynth.lti.source.PlantSource`), the verifier evaluates the sampled plant from
those numbers by a second route that shares nothing with the stored realisation:

1. the source is realised in mpmath (``tf``/``zpk``: controllable companion form of the
   polynomials, expanded from the roots for ``zpk``; ``modes``: one 2×2 block per mode;
   ``ss``: as given; ``loop``: the feedback interconnection G/(1 + CG), and G_d/(1 + CG)
   with a d-path) — every entry from the user's doubles, no reduction;
2. balanced by an exact power-of-two diagonal similarity (a smaller norm for the
   exponential, the same system), the hold-and-delay sampling of
   :mod:`afcsynth.discrete.sampling` is redone on it with mpmath's matrix exponential of
   the augmented matrix [[A, B], [0, 0]] (Van Loan 1978) at T_s and at T_s − τ′
   (τ = mT_s + τ′ split exactly), and

       P̄1(z) = C(zI − Φ)⁻¹(Γ₀z⁻ᵐ + Γ₁z⁻ᵐ⁻¹) + Dz^{−m−[τ′>0]}

   is solved at z_k = e^{j2πkT_s/T} (exact in mpmath);
3. all of it is done at two working precisions (:data:`DIGITS`); their difference is the
   error estimate of the finer one (an estimate, not a rigorous enclosure: mpmath is not
   interval arithmetic — the rigorous part of the claim stays the enclosure of the stored
   realisation, and the difference between the two is then absorbed by the proved LMI
   margin, :func:`afcsynth.discrete.certificate.verify_discrete_certificate`).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import readonly
from afcsynth.discrete.sampling import split_delay
from afcsynth.errors import UnsupportedSystemError
from afcsynth.lti.source import PlantSource

__all__ = ["DIGITS", "SourceResponse", "sampled_source_response"]

DIGITS = (34, 50)
"""The two working precisions (decimal digits) of the mpmath evaluation."""

_Ss = tuple[Any, Any, Any, Any]  # (A, B, C, D) as mpmath matrices and an mpf


@dataclass(frozen=True)
class SourceResponse:
    """P̄1(z_k) of the user's description, from :func:`sampled_source_response`.

    Attributes
    ----------
    values : ndarray of complex
        P̄1(z_k) at the finer precision, rounded to double.
    error : ndarray of float
        |P̄1 at the coarser precision − at the finer| per harmonic (the error estimate),
        plus the rounding to double.
    states : int
        The order of the realisation used (before the delay states).
    """

    values: NDArray[np.complex128]
    error: NDArray[np.float64]
    states: int


def _poly_from_roots(mp: Any, roots: Sequence[complex]) -> list[Any]:
    coeffs = [mp.mpc(1)]
    for r in roots:
        nxt = [mp.mpc(0)] * (len(coeffs) + 1)
        for i, c in enumerate(coeffs):
            nxt[i] += c
            nxt[i + 1] -= c * r
        coeffs = nxt
    return [mp.mpf(c.real) for c in coeffs]


def _companion(mp: Any, num: Sequence[Any], den: Sequence[Any]) -> _Ss:
    num = [mp.mpf(x) for x in num]
    den = [mp.mpf(x) for x in den]
    while len(den) > 1 and den[0] == 0:
        den = den[1:]
    while len(num) > 1 and num[0] == 0:
        num = num[1:]
    n = len(den) - 1
    if den[0] == 0 or len(num) - 1 > n:
        raise UnsupportedSystemError("the plant as given is not proper: it cannot be sampled")
    lead = den[0]
    a = [c / lead for c in den]
    b = [mp.mpf(0)] * (n + 1 - len(num)) + [c / lead for c in num]
    d = b[0]
    c_row = [b[n - i] - d * a[n - i] for i in range(n)]  # coefficient of s^i
    am = mp.zeros(n, n)
    for i in range(n - 1):
        am[i, i + 1] = 1
    for i in range(n):
        am[n - 1, i] = -a[n - i]
    bm = mp.zeros(n, 1)
    if n:
        bm[n - 1, 0] = 1
    cm = mp.zeros(1, n)
    for i in range(n):
        cm[0, i] = c_row[i]
    return am, bm, cm, d


def _cascade(mp: Any, first: _Ss, second: _Ss) -> _Ss:
    """second·first (first's output drives second)."""
    a1, b1, c1, d1 = first
    a2, b2, c2, d2 = second
    n1, n2 = a1.rows, a2.rows
    a = mp.zeros(n1 + n2, n1 + n2)
    b = mp.zeros(n1 + n2, 1)
    c = mp.zeros(1, n1 + n2)
    for i in range(n1):
        for j in range(n1):
            a[i, j] = a1[i, j]
        b[i, 0] = b1[i, 0]
    for i in range(n2):
        for j in range(n1):
            a[n1 + i, j] = b2[i, 0] * c1[0, j]
        for j in range(n2):
            a[n1 + i, n1 + j] = a2[i, j]
        b[n1 + i, 0] = b2[i, 0] * d1
        c[0, n1 + i] = c2[0, i]
    for j in range(n1):
        c[0, j] = d2 * c1[0, j]
    return a, b, c, d2 * d1


def _feedback(mp: Any, fwd: _Ss, back: _Ss) -> _Ss:
    """F/(1 + HF): y = F(u − H y)."""
    af, bf, cf, df = fwd
    ah, bh, ch, dh = back
    nf, nh = af.rows, ah.rows
    s = 1 / (1 + df * dh)
    if not mp.isfinite(s):
        raise UnsupportedSystemError("the loop as given is ill-posed (1 + D_C D_G = 0)")
    # y = s(Cf xf − Df Ch xh + Df u);  u_f = u − Ch xh − Dh y;  xh' = Ah xh + Bh y
    cy = [s * cf[0, j] for j in range(nf)] + [-s * df * ch[0, j] for j in range(nh)]
    dy = s * df
    n = nf + nh
    a = mp.zeros(n, n)
    b = mp.zeros(n, 1)
    c = mp.zeros(1, n)
    for j in range(n):
        c[0, j] = cy[j]
    # u_f as a row on the state and its u coefficient
    uf = [-dh * cy[j] for j in range(n)]
    for j in range(nh):
        uf[nf + j] -= ch[0, j]
    uf_u = 1 - dh * dy
    for i in range(nf):
        for j in range(n):
            a[i, j] = (af[i, j] if j < nf else 0) + bf[i, 0] * uf[j]
        b[i, 0] = bf[i, 0] * uf_u
    for i in range(nh):
        for j in range(n):
            a[nf + i, j] = (ah[i, j - nf] if j >= nf else 0) + bh[i, 0] * cy[j]
        b[nf + i, 0] = bh[i, 0] * dy
    return a, b, c, dy


def _realise(mp: Any, src: PlantSource) -> _Ss:
    d = src.data
    if src.form == "tf":
        return _companion(mp, d["num"], d["den"])
    if src.form == "zpk":
        zeros = [complex(r[0], r[1]) for r in d["zeros"]]
        poles = [complex(r[0], r[1]) for r in d["poles"]]
        num = [mp.mpf(float(d["gain"])) * c for c in _poly_from_roots(mp, zeros)]
        return _companion(mp, num, _poly_from_roots(mp, poles))
    if src.form == "modes":
        k = mp.mpf(float(d.get("scale", 1.0)))
        triples = zip(d["frequencies"], d["damping"], d["gains"], strict=True)
        blocks = [(mp.mpf(float(w)), mp.mpf(float(z)), mp.mpf(float(g))) for w, z, g in triples]
        g0 = mp.mpf(float(d.get("rigid_body", 0.0)))
        if g0:
            blocks.append((mp.mpf(0), mp.mpf(0), g0))
        n = 2 * len(blocks)
        a, b, c = mp.zeros(n, n), mp.zeros(n, 1), mp.zeros(1, n)
        for i, (w, z, g) in enumerate(blocks):
            a[2 * i, 2 * i + 1] = 1
            a[2 * i + 1, 2 * i] = -w * w
            a[2 * i + 1, 2 * i + 1] = -2 * z * w
            b[2 * i + 1, 0] = 1
            c[0, 2 * i] = k * g
        return a, b, c, k * mp.mpf(float(d.get("feedthrough", 0.0)))
    if src.form == "ss":
        a = (
            mp.matrix([[mp.mpf(float(x)) for x in row] for row in d["A"]])
            if d["A"]
            else mp.zeros(0, 0)
        )
        n = a.rows if d["A"] else 0
        b, c = mp.zeros(n, 1), mp.zeros(1, n)
        bb = np.asarray(d["B"], dtype=float).reshape(-1)
        cc = np.asarray(d["C"], dtype=float).reshape(-1)
        for i in range(n):
            b[i, 0], c[0, i] = mp.mpf(float(bb[i])), mp.mpf(float(cc[i]))
        return a, b, c, mp.mpf(float(np.asarray(d.get("D", 0.0), dtype=float).reshape(-1)[0]))
    g = _realise(mp, PlantSource.from_dict(d["G"]))
    ctl = _realise(mp, PlantSource.from_dict(d["C"]))
    if d.get("G_d") is None:
        return _feedback(mp, g, ctl)
    one = (mp.zeros(0, 0), mp.zeros(0, 1), mp.zeros(1, 0), mp.mpf(1))
    sens = _feedback(mp, one, _cascade(mp, g, ctl))  # 1/(1 + CG)
    return _cascade(mp, _realise(mp, PlantSource.from_dict(d["G_d"])), sens)


def _balanced(mp: Any, ss: _Ss) -> _Ss:
    """An exact power-of-two diagonal similarity D⁻¹AD, D⁻¹B, CD (LAPACK's gebal scaling of
    a double copy): the same system, with a smaller ‖A‖ for mpmath's scaling and squaring."""
    import scipy.linalg

    a, b, c, d = ss
    n = a.rows
    if n == 0:
        return ss
    approx = np.array([[float(a[i, j]) for j in range(n)] for i in range(n)])
    if not np.all(np.isfinite(approx)):
        return ss
    _, (scale, _) = scipy.linalg.matrix_balance(approx, permute=False, separate=True)
    exps = [int(np.round(np.log2(x))) for x in scale]
    a2, b2, c2 = mp.matrix(n, n), mp.matrix(n, 1), mp.matrix(1, n)
    for i in range(n):
        for j in range(n):
            a2[i, j] = mp.ldexp(a[i, j], exps[j] - exps[i])
        b2[i, 0] = mp.ldexp(b[i, 0], -exps[i])
        c2[0, i] = mp.ldexp(c[0, i], exps[i])
    return a2, b2, c2, d


def _gamma(mp: Any, a: Any, b: Any, t: Any) -> tuple[Any, Any]:
    """(e^{At}, ∫₀ᵗ e^{As}ds B) from the augmented exponential."""
    n = a.rows
    m = mp.zeros(n + 1, n + 1)
    for i in range(n):
        for j in range(n):
            m[i, j] = a[i, j] * t
        m[i, n] = b[i, 0] * t
    e = mp.expm(m)
    phi = mp.matrix(n, n)
    gam = mp.matrix(n, 1)
    for i in range(n):
        for j in range(n):
            phi[i, j] = e[i, j]
        gam[i, 0] = e[i, n]
    return phi, gam


def _evaluate(src: PlantSource, ts: float, delay: float, period: float,
              orders: Sequence[int], dps: int) -> tuple[list[Any], int]:  # fmt: skip
    import mpmath

    mp = mpmath.mp
    split = split_delay(ts, delay)
    with mpmath.workdps(dps):
        a, b, c, d = _balanced(mp, _realise(mp, src))
        n = a.rows
        t = mp.mpf(ts)
        frac = mp.mpf(split.fraction.numerator) / mp.mpf(split.fraction.denominator)
        if n:
            phi, g_full = _gamma(mp, a, b, t)
            g0 = _gamma(mp, a, b, t - frac)[1] if frac > 0 else g_full
            g1 = g_full - g0 if frac > 0 else mp.zeros(n, 1)
        m, lag = split.whole, split.whole + int(frac > 0)
        out = []
        for k in orders:
            z = mp.expjpi(2 * k * t / mp.mpf(period))
            val = d * z ** (-lag)
            if n:
                lhs = z * mp.eye(n) - phi
                x = mp.lu_solve(lhs, g0 * z ** (-m) + g1 * z ** (-m - 1))
                val += (c * x)[0, 0]
            out.append(+val)
        return out, n


def sampled_source_response(
    source: PlantSource, *, sample_time: float, delay: float, period: float,
    orders: Sequence[int],
) -> SourceResponse:  # fmt: skip
    """P̄1(e^{j2πkT_s/T}) of ``source`` sampled by ZOH with delay (module docstring).

    Parameters
    ----------
    source : PlantSource
        The plant's u → y path as the user described it.
    sample_time, delay : float
        T_s and τ in seconds (the stored doubles).
    period : float
        T of the harmonic basis.
    orders : sequence of int
        The harmonic numbers k (0 for DC).

    Returns
    -------
    SourceResponse

    Examples
    --------
    >>> src = PlantSource("tf", {"num": [1.0], "den": [1.0, 1.0]})  # 1/(s + 1)
    >>> r = sampled_source_response(src, sample_time=0.1, delay=0.0, period=1e300,
    ...                             orders=[0])
    >>> round(float(r.values[0].real), 12), bool(r.error[0] < 1e-15)
    (1.0, True)
    """
    key = json.dumps(source.to_dict(), sort_keys=True)
    vals, err, n = _cached(key, float(sample_time), float(delay), float(period), tuple(orders))
    return SourceResponse(readonly(vals, complex), readonly(err), n)


@functools.lru_cache(maxsize=32)
def _cached(
    key: str, sample_time: float, delay: float, period: float, orders: tuple[int, ...]
) -> tuple[NDArray[np.complex128], NDArray[np.float64], int]:
    """The evaluation, cached: a design's ``certified`` re-runs the check on every access."""
    import mpmath

    source = PlantSource.from_dict(json.loads(key))
    coarse, _ = _evaluate(source, sample_time, delay, period, orders, DIGITS[0])
    fine, n = _evaluate(source, sample_time, delay, period, orders, DIGITS[1])
    vals = np.array([complex(v) for v in fine], dtype=complex)
    with mpmath.workdps(DIGITS[1]):
        diff = [float(abs(f - c)) for f, c in zip(fine, coarse, strict=True)]
    err = np.array(diff, dtype=float) + 2.0**-52 * np.abs(vals)
    return vals, err, n

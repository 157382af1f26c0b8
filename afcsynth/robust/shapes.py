"""Elementary stable shapes for the normalised uncertainty Δ̃ (Δ = W·Δ̃, ‖Δ̃‖∞ < 1).

Each returns a :class:`~afcsynth.robust.siso.Siso`. The gain, the lag and the all-pass
have ‖·‖∞ equal to ``magnitude`` exactly; the resonance peaks at ≈ ``magnitude`` near its
centre and is rescaled by the exact H∞ norm wherever a precise size matters.
"""

from __future__ import annotations

import math

import numpy as np

from afcsynth.robust.siso import Siso

__all__ = ["allpass", "allpass_with_phase", "biquad", "gain", "lag", "resonance"]

_ALLPASS_RANGE = 1e3
"""A first-order all-pass corner outside [ω/1e3, 1e3·ω] is replaced by a constant gain."""


def gain(magnitude: float) -> Siso:
    """The constant Δ̃ = ``magnitude`` (a sign is allowed)."""
    return Siso.static(magnitude)


def lag(corner: float, magnitude: float) -> Siso:
    """``magnitude``·a/(s + a): a first-order lag with corner a (rad/s)."""
    return Siso([[-corner]], [1.0], [magnitude * corner], 0.0)


def allpass(corner: float, magnitude: float) -> Siso:
    """``magnitude``·(a − s)/(a + s): unit magnitude at every ω, phase −2·atan(ω/a)."""
    # (a − s)/(a + s) = −1 + 2a/(s + a)
    return Siso([[-corner]], [1.0], [2.0 * corner * magnitude], -magnitude)


def allpass_with_phase(frequency: float, phase: float, magnitude: float) -> Siso:
    """A first-order all-pass (or a constant) with Δ̃(jω) = ``magnitude``·e^{j·phase} at ω.

    ±(a − s)/(a + s) has phase −2·atan(ω/a) ∈ (−π, 0), or that plus π; the sign and the
    corner a are chosen to hit ``phase`` exactly at ω = ``frequency``. Corners more than
    three decades from ω are replaced by the constant ±``magnitude`` (phase error
    below 2e-3 rad). |Δ̃(jω)| = ``magnitude`` at every frequency, so ‖Δ̃‖∞ = ``magnitude``.
    """
    psi = math.remainder(phase, 2.0 * math.pi)  # (−π, π]
    if psi < 0.0:
        sign, theta = 1.0, -psi  # need 2·atan(ω/a) = θ ∈ (0, π)
    else:
        sign, theta = -1.0, math.pi - psi
    t = math.tan(theta / 2.0)
    if t <= 0.0 or frequency / t > _ALLPASS_RANGE * frequency:
        return gain(sign * magnitude)  # θ ≈ 0: (a − s)/(a + s) → +1
    if frequency / t < frequency / _ALLPASS_RANGE:
        return gain(-sign * magnitude)  # θ ≈ π: (a − s)/(a + s) → −1
    return allpass(frequency / t, sign * magnitude)


def resonance(frequency: float, damping: float, phase: float, magnitude: float = 1.0) -> Siso:
    """A lightly damped band-pass with Δ̃(jω₀) = ``magnitude``·e^{j·phase} at ω₀.

    Δ̃(s) = m·2ζω₀(cos φ·s − sin φ·ω₀)/(s² + 2ζω₀s + ω₀²); at s = jω₀ the denominator is
    j2ζω₀², so Δ̃(jω₀) = m(cos φ + j sin φ).
    """
    w, z = frequency, damping
    a = np.array([[0.0, 1.0], [-(w**2), -2.0 * z * w]])
    n1 = 2.0 * z * w * math.cos(phase) * magnitude
    n0 = -2.0 * z * w**2 * math.sin(phase) * magnitude
    return Siso(a, [0.0, 1.0], [n0, n1], 0.0)


def biquad(decay: float, frequency: float, b2: float, b1: float, b0: float) -> Siso:
    """(b2 s² + b1 ω₀ s + b0 ω₀²)/((s + σ)² + ω²) with ω₀² = σ² + ω² (poles −σ ± jω).

    The numerator is scaled by ω₀ so that the coefficients are of one size (the
    parametrisation of the worst-case search).
    """
    w0sq = decay**2 + frequency**2
    w0 = math.sqrt(w0sq)
    a = np.array([[0.0, 1.0], [-w0sq, -2.0 * decay]])
    # numerator after removing the feedthrough b2: (b1 ω₀ − 2σ b2) s + (b0 − b2) ω₀²
    n1 = b1 * w0 - 2.0 * decay * b2
    n0 = (b0 - b2) * w0sq
    return Siso(a, [0.0, 1.0], [n0, n1], b2)

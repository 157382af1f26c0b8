"""H-infinity norm and peak-gain evaluation of continuous-time LTI systems.

The H-infinity norm of a stable continuous-time system
``G(s) = C (sI - A)^{-1} B + D`` is the peak over frequency of the largest
singular value of its frequency response, ``sup_w sigma_max(G(jw))``.

This module implements it directly on numpy/scipy instead of delegating to
python-control: ``control.norm(sys, "inf")`` (0.10.2) returns ``inf`` for the
stable ``1/(s^2 + 1e-9 s + 1)``, and its ``method="scipy"`` gives 1.1547003
instead of ``2/sqrt(3) = 1.1547005`` for ``1/(s^2 + s + 1)``.

* :func:`hinf_norm` -- the Boyd-Balakrishnan / Bruinsma-Steinbuch
  level-set (Hamiltonian) algorithm, returning the norm and its peak
  frequency.
* :func:`sigma_max` -- accurate evaluation of ``sigma_max(G(jw))`` on an
  array of frequencies.

Both accept any system :func:`afcsynth.lti.state_space` accepts: a
``control.StateSpace``, a ``control.TransferFunction``, a tuple ``(A, B, C, D)`` of real
arrays, a ``(num, den)`` pair or an :class:`afcsynth.Plant`. They are built on the
balanced quasi-triangular form of :mod:`afcsynth.lti._triangular`, which
:func:`afcsynth.lti.frequency_response` shares. From 1 to 64 states :func:`hinf_norm` runs
in C when :data:`COMPILED` (:mod:`afcsynth._norm_compiled`: the kernel, its limits).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from afcsynth import _norm_compiled as _compiled
from afcsynth import _norm_start as _start
from afcsynth._level_set import norm_of_form, sigma_values
from afcsynth._threads import blas_threads
from afcsynth.errors import NonFiniteError, UnsupportedSystemError
from afcsynth.lti import quasi_triangular as _prepare
from afcsynth.lti.convert import state_space

__all__ = ["COMPILED", "UnsupportedSystemError", "hinf_norm", "sigma_max"]

FloatArray = npt.NDArray[np.float64]

_EPS = float(np.finfo(float).eps)

COMPILED: bool = _compiled.AVAILABLE  # the C kernel is built (else: the Python path)


def sigma_max(system_or_ABCD: Any, w: npt.ArrayLike) -> FloatArray:
    """Largest singular value of the frequency response at given frequencies.

    Parameters
    ----------
    system_or_ABCD : system-like
        Continuous-time system: anything :func:`afcsynth.lti.state_space`
        accepts, e.g. a ``control.StateSpace``, a ``(num, den)`` pair or a tuple
        ``(A, B, C, D)`` of real arrays (a 1-D ``B`` is a column, a 1-D ``C`` a
        row, a scalar ``D`` is broadcast).
    w : array_like
        Frequencies in rad/s (any shape).  ``inf`` evaluates ``D``.

    Returns
    -------
    numpy.ndarray
        ``sigma_max(G(1j * w))`` with the shape of ``w``.  Frequencies that
        coincide exactly with an imaginary-axis pole give ``inf``.

    Raises
    ------
    ValueError
        All of the following are ``ValueError`` (and ``AfcsynthError``):
        ``NonFiniteError`` if the system data or ``w`` contain NaN (or the
        data Inf), ``DimensionError`` if the shapes of A, B, C, D are
        inconsistent, ``ImproperSystemError`` for an improper transfer
        function, and :class:`UnsupportedSystemError` for a discrete-time
        system, complex data or an unsupported system type.

    Notes
    -----
    The state space is first balanced (exact power-of-two diagonal scaling)
    and brought once to quasi-triangular form ``A = Q T Q^T``: a permutation
    to block triangular form along the strongly connected components of the
    sparsity graph of ``A``, components of size one or two kept exactly as
    given, larger ones reduced to real Schur form; each frequency then
    costs a block back substitution (``O(n^2)`` per input), vectorized over
    frequencies.  The 2x2 blocks of complex pole pairs are inverted through
    the factored determinant ``(jw - p)(jw - conj(p))``, so the response
    stays accurate next to lightly damped poles.

    References
    ----------
    .. [1] A. J. Laub, "Efficient multivariable frequency response
       computations", IEEE Trans. Automatic Control 26(2):407-408, 1981.
    """
    sys = _prepare(system_or_ABCD)
    w_arr = np.asarray(w, dtype=float)
    if np.any(np.isnan(w_arr)):
        raise NonFiniteError("w contains NaN; pass real frequencies in rad/s (inf is allowed).")
    flat = np.abs(w_arr.reshape(-1))
    return sigma_values(sys, flat).reshape(w_arr.shape)


# --------------------------------------------------------------------------
# H-infinity norm
# --------------------------------------------------------------------------


def _check_rtol(rtol: float) -> float:
    try:
        value = float(rtol)
    except (TypeError, ValueError) as exc:
        raise UnsupportedSystemError(f"rtol={rtol!r} is not a number; pass e.g. 1e-8.") from exc
    if not (math.isfinite(value) and 0.0 < value < 1.0):
        raise UnsupportedSystemError(f"rtol={rtol!r} must satisfy 0 < rtol < 1; pass e.g. 1e-8.")
    return max(value, 4.0 * _EPS)


def hinf_norm(system: Any, *, rtol: float = 1e-8) -> tuple[float, float]:
    """H-infinity norm of an LTI system and its peak frequency.

    A python-control system with a sampling time (``dt`` True or > 0) gets the norm on
    the unit circle, sup_θ σ_max(G(e^{jθ})), from
    :func:`afcsynth.norms_discrete.hinf_norm_discrete` (peak in rad/s).

    Parameters
    ----------
    system : system-like
        Continuous-time system (``dt`` 0 or None), or a discrete python-control system: anything
        :func:`afcsynth.lti.state_space` accepts, e.g. a ``control.StateSpace``,
        a ``(num, den)`` pair or a tuple ``(A, B, C, D)`` of real arrays (a 1-D
        ``B`` is a column, a 1-D ``C`` a row, a scalar ``D`` is broadcast).  A
        SISO transfer function is realized in observer canonical form from its
        coefficients, a MIMO one with ``control.ss``.  No pole-zero cancellation is performed:
        stability is judged on the eigenvalues of the realization's ``A``.
    rtol : float, optional
        Relative accuracy, ``0 < rtol < 1`` (default ``1e-8``).

    Returns
    -------
    value : float
        The norm ``sup_w sigma_max(G(jw))``; ``math.inf`` if the system is not
        strictly stable.  For a stable system it is a lower bound attained at
        ``peak``, certified to satisfy ``value >= norm / (1 + rtol)`` (hence
        ``>= norm * (1 - rtol)``).
    peak : float
        Frequency in rad/s with ``sigma_max(G(j peak)) == value`` (``sigma_max``
        of this module reproduces it).  ``math.inf`` if the supremum is only
        approached as ``w -> inf`` (``value = sigma_max(D)``), ``0.0`` for a
        static or flat response.  For an unstable system, ``|Im p|`` of the
        most unstable pole ``p``.

    Raises
    ------
    ValueError
        All of the following are ``ValueError`` (and ``AfcsynthError``):
        ``NonFiniteError`` if the system data contain NaN or Inf,
        ``DimensionError`` if the shapes of A, B, C, D are inconsistent,
        ``ImproperSystemError`` for an improper transfer function, and
        :class:`UnsupportedSystemError` for complex data, an unsupported system
        type or ``rtol`` outside ``(0, 1)``.

    Notes
    -----
    1. The state space is balanced by an exact power-of-two diagonal state
       scaling of ``[[A, B], [C, 0]]``, permuted to block triangular form
       along the strongly connected components of ``A`` and the components
       larger than 2x2 reduced to real Schur form (see :func:`sigma_max`).
    2. Stability: a pole ``p`` is unstable if
       ``Re p >= -1e-14 * max(|p|, ||A||_1)``, i.e. strictly negative real
       parts are required and poles on the imaginary axis up to rounding
       (relative to the pole and to the size of ``A``) count as unstable.
       ``1/(s^2 + 1e-9 s + 1)`` (``Re p = -5e-10``) is stable,
       ``1/(s^2 + 1)`` is not.  Unstable systems return ``(inf, |Im p|)``.
    3. Lower bound ``gamma_lb`` from ``sigma_max`` at ``w = 0``, ``w = inf``
       (``D``), the Bruinsma-Steinbuch damping-weighted pole frequency and,
       for the least damped poles, ``|p|``, ``|Im p|`` and the second-order
       resonance ``|p| sqrt(1 - 2 zeta^2)``.
    4. Level-set iteration: ``gamma = (1 + rtol) gamma_lb``; the
       imaginary-axis eigenvalues ``jw_i`` of the Hamiltonian of ``G/gamma``
       mark the frequencies where a singular value equals ``gamma``.  An
       eigenvalue counts as imaginary if
       ``|Re lam| <= 1e-6 |lam| + 1e3 eps ||H||_1``: deliberately generous,
       since false positives only add test frequencies.  If there are none
       the bound is certified.  Otherwise ``sigma_max`` is evaluated at the
       ``w_i`` and at the midpoints of consecutive ``w_i`` and ``gamma_lb``
       is raised; if no test point exceeds ``gamma`` the flagged eigenvalues
       were numerical artefacts (or the crossing is narrower than their
       accuracy) and the iteration stops.
    5. The final peak is polished by a Brent search of ``sigma_max`` in
       ``log w`` inside the bracket given by neighbouring test frequencies
       (only ever increasing ``gamma_lb``); if that gains more than ``rtol``
       the level-set iteration is repeated.

    The ``(1 + rtol)`` factor (instead of Bruinsma-Steinbuch's
    ``1 + 2 rtol`` with a midpoint estimate) is used because the returned
    value is the attained lower bound, which must be within ``rtol``.

    References
    ----------
    .. [1] S. Boyd, V. Balakrishnan and P. Kabamba, "A bisection method for
       computing the H-infinity norm of a transfer matrix and related
       problems", Math. Control Signals Systems 2:207-219, 1989.
    .. [2] S. Boyd and V. Balakrishnan, "A regularity result for the singular
       values of a transfer matrix and a quadratically convergent algorithm
       for computing its L-infinity norm", Systems & Control Letters
       15:1-7, 1990.
    .. [3] N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the
       H-infinity norm of a transfer function matrix", Systems & Control
       Letters 14:287-293, 1990.
    .. [4] SLICOT routine AB13DD (L-infinity norm of a state-space system).

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    >>> B = np.array([[0.0], [1.0]])
    >>> C = np.array([[1.0, 0.0]])
    >>> value, peak = hinf_norm((A, B, C, 0.0))
    >>> round(value, 12), round(peak, 6)  # 2/sqrt(3) at 1/sqrt(2) (a flat maximum)
    (1.154700538379, 0.707107)
    >>> hinf_norm((A, B, C, 0.0), rtol=1e-3)[0] >= 2 / 3**0.5 * (1 - 1e-3)
    True
    """
    tol = _check_rtol(rtol)
    if _is_discrete(system):  # the norm on the unit circle (issue 17)
        from afcsynth.norms_discrete import hinf_norm_discrete

        return hinf_norm_discrete(system, rtol=tol)
    abcd = _start.lean_abcd(system)
    if abcd is None:
        abcd = state_space(system)
    closed = _start.first_order(*abcd)
    if closed is not None:
        return closed
    if COMPILED and (found := _compiled.hinf_norm(*abcd, tol)) is not None:
        return found
    with blas_threads(abcd[0].shape[0]):
        return norm_of_form(_start.prepare(*abcd), tol)


def _is_discrete(system: Any) -> bool:
    """A python-control object with a sampling time (``dt`` True or > 0)."""
    dt = getattr(system, "dt", None)
    return dt is not None and not isinstance(dt, str) and bool(dt)

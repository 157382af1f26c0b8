"""A generic LTI block u = K(s) e_m, e.g. the IMP equivalent (3.30) of the conventional AFC.

The LTI views of the thesis's schemes (u/e = −γ s/(s² + ω²) of eq. 3.30, −K_γ(s) of
(3.68), −K_L(s) of (4.33)) are ordinary transfer functions; wrapped here, they run on the
exact engine and serve as independent checks of the time-varying blocks. The estimate
reported for such a block is d̂1 = −u (the control cancels its estimate, eq. 3.38).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from afcsynth._checks import readonly
from afcsynth.controllers.base import (
    BlockMatrices,
    Estimates,
    FreezeSpec,
    LTIController,
    Window,
    normalize_windows,
)
from afcsynth.harmonics import HarmonicBasis
from afcsynth.plant import Plant

__all__ = ["LinearController"]


@dataclass(frozen=True, eq=False)
class LinearController(LTIController):
    """u = K(s) e_m for a proper SISO K.

    Parameters
    ----------
    K : control.TransferFunction, control.StateSpace or (num, den)
        The controller e_m → u, including its sign.
    basis : HarmonicBasis
        The harmonics the loop is designed for (used for d1 of Lemma 3.2 in results).
    freeze : sequence of (t0, t1), optional
        Windows where the block's state is held (ẋ = 0, u = C x + D e_m continues).
    """

    scheme: ClassVar[str] = "linear"

    K: Plant
    _basis: HarmonicBasis
    freeze: tuple[Window, ...]

    def __init__(
        self,
        K: Any,
        basis: HarmonicBasis,
        *,
        freeze: FreezeSpec = None,
    ) -> None:
        object.__setattr__(self, "K", K if isinstance(K, Plant) else Plant.from_tf(K))
        object.__setattr__(self, "_basis", basis)
        object.__setattr__(self, "freeze", normalize_windows(freeze))

    @property
    def basis(self) -> HarmonicBasis:
        return self._basis

    def initial_state(self) -> NDArray[np.float64]:
        return np.zeros(self.K.order)

    def state_space(self, adapting: bool = True) -> BlockMatrices:
        k = self.K
        if adapting:
            return BlockMatrices(k.A, k.B, k.C, k.D)
        return BlockMatrices(readonly(np.zeros_like(k.A)), readonly(np.zeros_like(k.B)), k.C, k.D)

    def estimates(
        self, t: NDArray[np.float64], x: NDArray[np.float64], e_m: NDArray[np.float64]
    ) -> Estimates:
        u = x @ self.K.C[0] + self.K.D * np.asarray(e_m)
        return Estimates(np.asarray(-u), None)

    def describe(self) -> str:
        return f"LTI block of order {self.K.order}"

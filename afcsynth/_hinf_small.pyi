"""Type stub of the C extension afcsynth/_hinf_small.c (the H∞ norm of small systems)."""

from typing import Any

NMAX: int

def hinf(a: Any, b: Any, c: Any, d: Any, rtol: float, /) -> tuple[float, float] | None: ...
def hamiltonian_count() -> int: ...

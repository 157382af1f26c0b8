"""glibc's allocator during a chunk on a Dask worker: no page fault per batched array.

Dask's nanny starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536`` (it hands memory
back to the OS sooner). In glibc an explicit threshold also freezes the mmap threshold at
its 128 KiB default, so each batched array of a chunk (a few hundred KiB to a few MiB) is
a fresh ``mmap`` whose pages fault in on first touch and a ``munmap`` when freed:
measured 45 minor page faults per member of Example 4.3 in such a worker against 24 in a
plain process and none with 64 MiB / 32 MiB thresholds, and 30–50 % more CPU per member
(issue 18, item 4).

:func:`roomy_heap` raises the two thresholds for the duration of a chunk and puts the
nanny's values back afterwards (then trims, as the nanny's setting intends). It acts only
where that is exactly reversible: glibc, ``MALLOC_TRIM_THRESHOLD_`` set in the
environment (the thresholds are fixed already, so setting them changes no adaptive
state) and ``MALLOC_MMAP_THRESHOLD_`` not set (so it is 128 KiB). Anywhere else it does
nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
from collections.abc import Iterator
from typing import Any

__all__ = ["MMAP_THRESHOLD", "TRIM_THRESHOLD", "roomy_heap"]

TRIM_THRESHOLD = 64 << 20
"""Bytes of free heap top kept during a chunk (M_TRIM_THRESHOLD)."""

MMAP_THRESHOLD = 32 << 20
"""Smallest allocation served by mmap during a chunk (M_MMAP_THRESHOLD)."""

_M_TRIM_THRESHOLD = -1  # glibc's malloc.h
_M_MMAP_THRESHOLD = -3
_GLIBC_MMAP_DEFAULT = 128 * 1024


@functools.lru_cache(maxsize=1)
def _libc() -> Any:
    try:
        libc = ctypes.CDLL(None)
        return libc if hasattr(libc, "mallopt") and hasattr(libc, "malloc_trim") else None
    except OSError:  # pragma: no cover - no dynamic C library
        return None


def _restore_values() -> tuple[int, int] | None:
    """(trim, mmap) thresholds to put back, or None where the change is not reversible."""
    trim = os.environ.get("MALLOC_TRIM_THRESHOLD_", "").strip()
    if not trim or os.environ.get("MALLOC_MMAP_THRESHOLD_", "").strip():
        return None
    try:
        value = int(trim)
    except ValueError:
        return None
    return (value, _GLIBC_MMAP_DEFAULT) if value >= 0 and _libc() is not None else None


@contextlib.contextmanager
def roomy_heap() -> Iterator[bool]:
    """Raise glibc's trim and mmap thresholds inside the block (module docstring).

    Yields whether they were raised.
    """
    restore = _restore_values()
    libc = _libc()
    if restore is None or libc is None:
        yield False
        return
    libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)
    libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
    try:
        yield True
    finally:
        libc.mallopt(_M_TRIM_THRESHOLD, restore[0])
        libc.mallopt(_M_MMAP_THRESHOLD, restore[1])
        libc.malloc_trim(0)

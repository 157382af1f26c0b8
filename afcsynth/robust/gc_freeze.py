"""Python's cyclic garbage collector during a campaign: no pass over the objects it found.

A campaign creates tens of thousands of small objects (a realisation, a spec and a row per
member). Every so often they promote Python's cyclic collector to a full collection,
which walks *every* tracked object of the process — with python-control, SciPy and Dask
loaded about 2·10⁵ of them. Measured on the client of a two-worker cluster running
Example 4.3's 10 046-member campaign: a full collection in every other campaign, 75 ms
each, about half of the client's CPU in that campaign and 9 % of the campaign's wall time
on 2 cores (issue 18, item 4).

:func:`objects_frozen` moves the objects that exist when the block starts to the
collector's permanent generation (:func:`gc.freeze`) and back when it ends
(:func:`gc.unfreeze`): the collector stays on for everything the campaign creates (its
cycles are still collected), it only stops walking the pre-existing heap. Both calls are
O(1) (list splices). Where the process froze objects itself (``gc.get_freeze_count() >
0``, e.g. a pre-forking server) the block leaves the collector alone, so it never undoes a
freeze it did not make.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator

__all__ = ["objects_frozen"]


@contextlib.contextmanager
def objects_frozen() -> Iterator[bool]:
    """Keep the collector off the objects that exist on entry (module docstring).

    Yields whether it froze them.
    """
    if gc.get_freeze_count() > 0:
        yield False
        return
    gc.freeze()
    try:
        yield True
    finally:
        gc.unfreeze()

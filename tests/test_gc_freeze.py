"""afcsynth.robust.gc_freeze: the collector skips the pre-existing heap, and only that."""

from __future__ import annotations

import gc

from afcsynth.robust.gc_freeze import objects_frozen


def test_freezes_what_exists_and_puts_it_back() -> None:
    before = gc.get_freeze_count()
    assert before == 0
    with objects_frozen() as froze:
        assert froze
        assert gc.get_freeze_count() > 1000  # the interpreter's own objects at least
        # the collector still runs for new objects: a fresh cycle is collected
        cycle: list[object] = []
        cycle.append(cycle)
        del cycle
        assert gc.collect() >= 1
    assert gc.get_freeze_count() == 0
    assert gc.isenabled()


def test_leaves_a_freeze_it_did_not_make() -> None:
    gc.freeze()
    try:
        count = gc.get_freeze_count()
        with objects_frozen() as froze:
            assert not froze
        assert gc.get_freeze_count() == count  # not undone
    finally:
        gc.unfreeze()


def test_unfreezes_when_the_block_raises() -> None:
    try:
        with objects_frozen():
            raise KeyError("x")
    except KeyError:
        pass
    assert gc.get_freeze_count() == 0

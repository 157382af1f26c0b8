"""The reliability campaigns at CI size: zero silent failures (issue 8)."""

from __future__ import annotations

from pathlib import Path

from reliability.norms import run_norm_campaign
from reliability.synthesis import run_synthesis_campaign


def test_norm_campaign_has_no_silent_failure() -> None:
    r = run_norm_campaign(600, seed=1)
    # every norm was computed and compared with the grid, the near-axis ones included
    assert r.checked == 600 and r.checked_near_axis == 120, r.notes
    assert r.worst_peak_error <= 1e-8
    assert r.below_grid == 0, r.notes
    assert r.peak_mismatch == 0, r.notes
    assert r.untyped_failures == 0 and r.typed_failures == 0
    assert r.worst_grid_excess < 1e-6


def test_synthesis_campaign_has_no_silent_failure() -> None:
    r = run_synthesis_campaign(6, seed=3)
    assert not r.silent_failures, r.silent_failures
    assert not r.unstable
    assert sum(r.certified.values()) >= 10  # most robust designs are certified
    assert r.worst_gain_ratio <= 1.0 + 1e-3


def test_only_norms_rewrites_campaign_a_alone(tmp_path: Path) -> None:
    """``--only norms`` reruns campaign (a) and splices it in, the other sections byte for
    byte; its table carries the campaign's counts and names the norm's path."""
    from afcsynth import norms
    from reliability.report import main

    page = tmp_path / "reliability.md"
    rest = "## Campaign (b): synthesis\n\nkept\n\n## Limitations\nsome\n"
    page.write_text("# Reliability\n\n## Campaign (a): H∞ norms\n\nold\n\n" + rest)
    assert main(["--only", "norms", "--norms", "25", "--out", str(page)]) == 0
    text = page.read_text()
    assert text.endswith(rest) and "old" not in text
    assert (
        "| cases | 25 |" in text and "| below the grid lower bound by > 1e−6 (silent) | 0 |" in text
    )
    path = "compiled kernel" if norms.COMPILED else "Python path"
    assert f"`hinf_norm` on its {path}" in text
    assert "--only norms --norms 25" in text

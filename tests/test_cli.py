"""The ``afcsynth`` command: model output, JSON, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from afcsynth.cli import main


def test_model_json_for_example_4_3(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model", "4.3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["states"] == 7
    assert out["C_d"][1] == pytest.approx(-0.7070, abs=5e-5)
    assert out["interpolation_bound"] == pytest.approx(1.548268, rel=1e-6)
    assert out["required_bound"] == pytest.approx(2.0)
    assert out["theta"] == pytest.approx([0, 6, 0, 1, 0, 0, 0.5], abs=1e-13)


def test_model_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["model", "examples/example_3_2.toml"]) == 0
    out = capsys.readouterr().out
    assert "interpolation bound" in out
    assert "theta (Lemma 3.2)" in out


def test_bad_spec_exits_2_without_traceback(tmp_path: Path) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text(
        "[plant]\nP1 = { num = [1, 0, 0, 1], den = [1, 1] }\n"
        "[disturbance]\nperiod = 1.0\nharmonics = 1\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "afcsynth.cli", "model", str(spec)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "plant" in proc.stderr and "improper" in proc.stderr


def test_examples_listing(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["examples"]) == 0
    assert "example_4_3" in capsys.readouterr().out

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


def test_design_and_certify_round_trip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "d.json"
    assert (
        main(
            ["design", "4.3", "--method", "hinf_fast", "--beta", "0.5", "--out", str(out), "--json"]
        )
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert doc["certified"] is True
    assert doc["hinf_norm"] < 2.0
    assert len(doc["L"]) == 7
    assert main(["certify", str(out)]) == 0
    # tamper: lower the claimed bound by 1 %
    data = json.loads(out.read_text())
    data["certificate"]["gamma"] *= 0.99
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    assert main(["certify", str(bad)]) == 1
    assert "INVALID" in capsys.readouterr().out
    junk = tmp_path / "junk.json"
    junk.write_text("{not json")
    assert main(["certify", str(junk)]) == 2
    assert main(["certify", str(tmp_path / "missing.json")]) == 2


def test_design_place_reports_no_certificate(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["design", "4.3", "--method", "place", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["certified"] is False and doc["certificate"] is None
    assert doc["L"][0] == pytest.approx(-1.7453, abs=5e-5)


def test_design_refuses_impossible_bound(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["design", "4.3", "--method", "hinf", "--beta", "0.7"]) == 2
    assert "interpolation bound" in capsys.readouterr().err
    assert main(["design", "4.3", "--method", "place", "--poles=-1,x"]) == 2


def test_simulate_json_with_a_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    design = tmp_path / "d.json"
    assert main(["design", "4.3", "--method", "place", "--out", str(design)]) == 0
    capsys.readouterr()
    assert main(["simulate", "4.3", "--design", str(design), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["engine"] == "exact"
    assert out["rms_window"] == [70.0, 100.0]
    assert out["rms_e"] < 1e-9  # the thesis's placement gain converges (thesis prints 1.9e-9)
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps({"L": [1.0, 2.0]}))
    assert main(["simulate", "4.3", "--design", str(wrong)]) == 2


def test_verify_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    robust, fragile = tmp_path / "fast.json", tmp_path / "place.json"
    assert main(["design", "4.3", "--method", "hinf_fast", "--out", str(robust)]) == 0
    assert main(["design", "4.3", "--method", "place", "--out", str(fragile)]) == 0
    capsys.readouterr()
    assert main(["verify", "4.3", "--design", str(robust), "--samples", "40", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["samples"] >= 40 and doc["converged"] == doc["samples"]
    # the placement gain has ||K_L|| = 4.1 > 1/beta = 2: a destabilising Delta is constructed
    assert main(["verify", "4.3", "--design", str(fragile), "--samples", "20"]) == 1


def test_deprecated_method_name_fast_warns(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["design", "4.3", "--method", "fast", "--json"]) == 0
    captured = capsys.readouterr()
    assert "--method fast is deprecated; use hinf_fast" in captured.err
    assert len(captured.err.strip().splitlines()) == 1
    doc = json.loads(captured.out)
    assert doc["method"] == "hinf_fast" and doc["certified"] is True


def test_certify_json_uses_the_report_vocabulary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "d.json"
    assert main(["design", "4.3", "--method", "hinf_fast", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["certify", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["success"] is True and doc["failure"] is None
    data = json.loads(out.read_text())
    data["certificate"]["gamma"] *= 0.99
    out.write_text(json.dumps(data))
    assert main(["certify", str(out), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    # the embedded certificate's seal catches the edit first; the mathematics too: ‖K_L‖∞
    # stays below 0.99γ, but the stronger shifted claim sup |K_L(jω − α)| < γ fails
    assert doc["success"] is False and doc["failure"] == "hash_mismatch"
    # (the file's own hash first, then the certificate's)
    assert doc["failure_codes"][:3] == ["hash_mismatch", "hash_mismatch", "shifted_claim"]
    assert "edited after it was written" in doc["failures"][0]
    assert "shifted claim" in doc["failures"][2]


def test_help_loads_no_solver() -> None:
    """The command imports its heavy modules inside the subcommands."""
    import os

    code = (
        "import sys\n"
        "from afcsynth.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "bad = [m for m in ('cvxpy', 'casadi') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "hinf_fast" in proc.stdout or "design" in proc.stdout


@pytest.mark.parametrize(
    "argv",
    [
        ["certify", "{d}"], ["certify", "{d}", "--spec", "4.3"],
        ["simulate", "4.3", "--design", "{d}"],
        ["report", "4.3", "--design", "{d}", "--out", "{o}"], ["verify", "4.3", "--design", "{d}"],
        ["verify", "hdd_sampled", "--design", "{d}"], ["codegen", "{d}", "--out", "{o}"],
        ["study", "montecarlo", "4.3", "--design", "{d}"],
    ],
)  # fmt: skip
def test_a_missing_design_file_is_named_once(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "no_such_design.json"
    args = [a.format(d=missing, o=tmp_path / "out") for a in argv]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"afcsynth: error: {missing}: cannot be read: No such file or directory"

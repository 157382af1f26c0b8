"""Regenerate docs/performance.md: ``python -m benchmarks.run`` (3–5 minutes on 2 cores).

Every speed claim is a ratio measured in the same run on the same machine.
"""

from __future__ import annotations

import argparse
import os
import platform
from datetime import date
from pathlib import Path
from typing import Any

import numpy as np

import afcsynth
from benchmarks import (
    afc_bench,
    limit_bench,
    norms_bench,
    order_bench,
    sim_bench,
    synthesis_bench,
    verify_bench,
)

DOC = Path(__file__).resolve().parents[1] / "docs" / "performance.md"
MC_FULL = 10_000  # the campaign size
# Written by whoever runs the benchmarks: state the machine's conditions, here shared.
CONDITIONS = (
    "Timings were taken under load: the 2-core machine was shared with another worker's "
    "jobs throughout, so absolute times are inflated and noisy (most for the Dask cluster, "
    "whose two workers compete with that load for the two cores); every ratio compares "
    "two measurements of the same run."
)
MC_SAMPLES = MC_FULL


def _versions() -> str:
    import clarabel
    import control
    import cvxpy
    import scipy

    return (
        f"afcsynth {afcsynth.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"python-control {control.__version__}, cvxpy {cvxpy.__version__}, clarabel "
        f"{clarabel.__version__}, Python {platform.python_version()}"
    )


def _load_note(start: float, end: float) -> str:
    cores = os.cpu_count() or 1
    return (
        f"{CONDITIONS} 1-minute load average {start:.2f} before the run and {end:.2f} at its "
        f"end on {cores} cores (this run itself adds about 1)."
    )


def _mc_section(mc: dict[str, Any]) -> list[str]:
    loc, dk = mc["local"], mc["dask"]
    budget_note = ""
    if mc["samples"] < MC_FULL:
        extra = MC_FULL + loc["members"] - mc["samples"]
        budget_note = (
            f" The issue asks for 10⁴ samples per scheduler; at the measured rates that "
            f"would take about {extra / loc['rate']:.0f} s in-process and "
            f"{extra / dk['rate']:.0f} s on the cluster, more than this run's share of its "
            f"8-minute budget on a loaded 2-core machine, so it uses {mc['samples']} "
            f"(`python -m benchmarks.run --samples {MC_FULL}` for the full size)."
        )
    lines = [
        "## Monte Carlo verification throughput (`verify_robustness`)",
        "",
        "Example 4.3's model (N = 3) with the `hinf_fast` gain for β = 0.5: "
        f"`verify_robustness(model, design, beta=0.5, samples={mc['samples']}, seed=0)`, "
        f"i.e. {loc['members']} members ({mc['samples']} random plus the structured ones), each "
        "judged by its closed-loop eigenvalues and a 100 s time-domain run. Throughput is "
        "members per second of executor wall time (`RobustnessReport.samples_per_second`); the "
        "whole call adds the worst-case search." + budget_note,
        "",
        "| scheduler | members | evaluation [s] | whole call [s] | members / s | all converged |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for label, r in (
        ("in-process (`scheduler=None`, synchronous)", loc),
        ("`LocalCluster`, 2 worker processes × 1 thread (`scheduler=client`)", dk),
    ):
        lines.append(
            f"| {label} | {r['members']} | {r['wall']:.1f} | {r['total']:.1f} | "
            f"{r['rate']:.0f} | {r['all_converged']} |"
        )
    lines += [
        "",
        f"Two workers give {mc['speedup']:.2f}× the in-process throughput on 2 cores (the "
        f"cluster's start-up, {mc['startup']:.1f} s, is not included). The verdicts and "
        "abscissae of both runs are "
        + ("identical" if mc["identical"] else "NOT identical")
        + ": the chunks, hence the numbers, do not depend on the scheduler."
        + (
            ""
            if mc["speedup"] >= 1.5
            else " The cluster falls short of the ideal 2× because its two workers share the "
            "two cores with the machine's other load, the scheduler and this process, and "
            "every chunk's results are serialised back."
        ),
        "",
    ]
    return lines


def _afc_section(afcr: dict[str, Any]) -> list[str]:
    lines = [
        "## Adaptive schemes: Examples 3.2 and 3.3 against `input_output_response`",
        "",
        "`afc.simulate(problem)` on the spec files, 100 s, outputs every 0.01 s, against "
        "`control.input_output_response` (RK45, rtol 1e−10, atol 1e−12) on a `control.nlsys` "
        "whose `updfcn` implements the same equations, written out in "
        "`benchmarks/afc_bench.py` from the thesis: Example 3.2 is the gradient AFC "
        "(3.34)/(3.38) in its time-varying form (θ̂, ψ1 = M1 φ(t), triangle/trapezoid d and r); "
        "Example 3.3 is the least-squares AFC (3.41)–(3.42) with φ(α(t)), Ω and the filtered "
        "regressor. The signals are evaluated inside `updfcn` (no input interpolation), the "
        "most favourable set-up for python-control. Errors are the largest |e − e_ref| on the "
        "output grid against `solve_ivp` DOP853 at rtol 1e−13 on the same right-hand side, "
        "restarted at the signals' breakpoints.",
        "",
        "| example | scheme | states | afcsynth [s] | afcsynth error | "
        "`input_output_response` [s] | its error | speed-up |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in afcr["rows"]:
        lines.append(
            f"| {r['name']} | {r['scheme']} ({r['engine']} engine) | {r['states']} | "
            f"{r['t_afc']:.2f} | {r['err_afc']:.1e} | {r['t_io']:.2f} | {r['err_io']:.1e} | "
            f"{r['ratio']:.1f}× |"
        )
        if r["lti"] is not None:
            lt = r["lti"]
            lines.append(
                f"| {r['name']} | its LTI equivalent, DOB-AFC with L_d = γC_dᵀ (Sec. 4.3; "
                f"{lt['engine']} engine) | — | {lt['t']:.3f} | {lt['err']:.1e} | "
                f"{r['t_io']:.2f} | {r['err_io']:.1e} | {lt['ratio']:.0f}× |"
            )
    lines += [
        "",
        "Target (issue 9): afcsynth ≥ 20× faster than `input_output_response` at "
        "equal or better accuracy.",
        "",
    ]
    for r in afcr["rows"]:
        acc = (
            "at equal or better accuracy"
            if r["err_afc"] <= r["err_io"]
            else (f"and less accurate ({r['err_afc']:.1e} against {r['err_io']:.1e})")
        )
        verdict = "met" if r["met"] else "missed"
        text = (
            f"- Example {r['name']}, the spec's scheme on the ODE engine: {r['ratio']:.1f}× "
            f"{acc} — {verdict}."
        )
        if r["lti"] is not None:
            lt = r["lti"]
            ok = lt["ratio"] >= 20 and lt["err"] <= r["err_io"]
            text += (
                f" Its LTI equivalent on the exact engine: {lt['ratio']:.0f}× at error "
                f"{lt['err']:.1e} — " + ("met." if ok else "missed.")
            )
        lines.append(text)
    lines += [
        "",
        "On the time-varying schemes both sides run an explicit Runge–Kutta method through "
        "a Python right-hand side (afcsynth DOP853 restarted at the breakpoints, "
        "python-control RK45), so the gap is per-step overhead and method order, not an "
        "algorithmic advantage. Only the gradient AFC with ψ1 = M1 φ has an LTI equivalent "
        "for the exact engine; the least-squares AFC (Ω, φ(α(t))) has none.",
        "",
    ]
    return lines


def _order_section(order: dict[str, Any]) -> list[str]:
    first, last = order["rows"][0], order["rows"][-1]
    lines = [
        "## Time against plant order (N = 3)",
        "",
        "Random stable, well-damped SISO plants (seeded), harmonic set N = 3 with DC (7 "
        f"observer states), decay α = {order_bench.DECAY}. The LMI has the observer's size "
        "whatever the plant order — the plant enters only through C_d — so the synthesis "
        "time should be flat; the exact engine's loop has 2·order + 7 states (plant, internal "
        "copy of P̄1, observer) and runs the DOB-AFC with the `hinf_fast` gain for 100 s "
        "(outputs every 0.01 s, d exciting every harmonic).",
        "",
        "| plant order | `hinf_fast` [s] | shifted SDP `lmi_infimum` [s] | γ* rel. diff | "
        "loop states | exact engine, 100 s [s] |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in order["rows"]:
        lines.append(
            f"| {r['order']} | {r['t_fast']:.1e} | {r['t_sdp']:.3f} | {r['rel_diff']:.1e} | "
            f"{r['loop_states']} | {r['t_sim']:.3f} |"
        )
    lines += [
        "",
        f"Fitted growth against plant order: `hinf_fast` ∝ order^{order['exp_fast']:.2f}, "
        f"SDP ∝ order^{order['exp_sdp']:.2f}, exact engine ∝ order^{order['exp_sim']:.2f}. "
        f"From order {first['order']} to {last['order']} the `hinf_fast` time changes "
        f"{last['t_fast'] / first['t_fast']:.1f}×, the SDP's {last['t_sdp'] / first['t_sdp']:.1f}× "
        f"and the simulation's {last['t_sim'] / first['t_sim']:.1f}× (sub-millisecond and "
        "10-ms times are dominated by fixed overheads and, under load, by scheduling noise).",
        "",
    ]
    return lines


def render(quick: bool = False, mc_samples: int = MC_SAMPLES) -> str:
    load_start = os.getloadavg()[0]
    synth = synthesis_bench.run(
        sdp_sizes=(3, 10) if quick else (3, 10, 20, 30),
        fast_sizes=(50,) if quick else (50, 100, 200),
    )
    norms = norms_bench.run(100 if quick else 300)
    norms_rows = norms_bench.per_order((1, 4, 20) if quick else norms_bench.ORDERS)
    norms_parts = [norms_bench.stages(n) for n in ((4,) if quick else norms_bench.STAGE_ORDERS)]
    sim = sim_bench.run()
    mc = verify_bench.run(500 if quick else mc_samples)
    afcr = afc_bench.run()
    order = order_bench.run((2, 5, 10) if quick else (2, 5, 10, 20, 40))
    limit = limit_bench.run(quick)
    load_end = os.getloadavg()[0]
    lines = [
        "# Performance",
        "",
        f"Generated by `python -m benchmarks.run` on {date.today().isoformat()}: "
        f"{platform.machine()}, {os.cpu_count()} cores; {_versions()}. Times are medians of "
        "repeated runs; every claim below is a ratio measured in the same run. BLAS threads: "
        f"{os.environ.get('OPENBLAS_NUM_THREADS', 'default')} (see `benchmarks/__init__.py`). "
        + _load_note(load_start, load_end),
        "",
        "## Synthesis: `hinf_fast` against the SDP (`hinf`, cvxpy + Clarabel)",
        "",
        f"Infimum γ*(α) of the shifted formulation at α = {synthesis_bench.DECAY} on Example "
        "4.3's plant with N harmonics (2N + 1 states).",
        "",
        "| N | states | closed form [s] | SDP [s] | SDP / closed form | γ* closed form | γ* SDP | rel. diff |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in synth["rows"]:
        lines.append(
            f"| {r['N']} | {r['states']} | {r['t_fast']:.2e} | {r['t_sdp']:.3g} | "
            f"{r['ratio']:.0f}× | {r['gamma_fast']:.10g} | {r['gamma_sdp']:.10g} | "
            f"{r['rel_diff']:.1e} |"
        )
    lines += [
        "",
        f"Fitted growth: SDP time ∝ n^{synth['sdp_exponent']:.1f} (an interior-point SDP "
        "with an n×n matrix variable costs O(n⁶) per solve in theory); closed form ∝ "
        f"n^{synth['fast_exponent']:.1f} (O(n³) eigen-decompositions).",
        "",
        "| N | states | `hinf_fast` design [s] | `verify_certificate` [s] | valid |",
        "| --- | --- | --- | --- | --- |",
    ]
    for b in synth["big"]:
        lines.append(
            f"| {b['N']} | {b['states']} | {b['t_design']:.3f} | {b['t_verify']:.2f} | {b['valid']} |"
        )
    ratio20 = next((r["ratio"] for r in synth["rows"] if r["N"] == 20), None)
    t200 = next((b for b in synth["big"] if b["N"] == 200), None)
    lines += ["", "Targets (issue 9):", ""]
    if ratio20 is not None:
        lines.append(
            f"- ≥ 1000× faster than the SDP at N = 20: measured {ratio20:.0f}× — "
            + ("met." if ratio20 >= 1000 else "missed.")
        )
    if t200 is not None:
        lines.append(
            f"- N = 200 synthesised in < 0.1 s and verified in < 2 s: measured "
            f"{t200['t_design']:.3f} s and {t200['t_verify']:.2f} s — "
            + (
                "met."
                if t200["t_design"] < 0.1 and t200["t_verify"] < 2
                else "missed (the design includes the dense eigen-decompositions of X_C, P and "
                "cond(P), each O(n³) at n = 401)."
            )
        )
    lines += ["", *norms_bench.section(norms, norms_rows, norms_parts)]
    lines += [
        "## Simulation: exact engine against python-control",
        "",
        "Example 4.3's DOB-AFC loop with the thesis's placement gain, 100 s, outputs every "
        "0.01 s; errors against an independent DOP853 integration at rtol 1e−13.",
        "",
        "| method | time [s] | max error of e |",
        "| --- | --- | --- |",
        f"| afcsynth exact engine (`afc.simulate`) | {sim['t_exact']:.3f} | {sim['errors']['exact']:.1e} |",
        f"| `control.forced_response` | {sim['t_forced']:.3f} | {sim['errors']['forced_response']:.1e} |",
        f"| `control.input_output_response` (rtol 1e−10) | {sim['t_io']:.2f} | {sim['errors']['input_output_response']:.1e} |",
        "",
        f"The exact engine is {sim['ratio_io']:.0f}× faster than `input_output_response` "
        "(target ≥ 20×: " + ("met" if sim["ratio_io"] >= 20 else "missed") + ") and "
        f"{sim['errors']['input_output_response'] / max(sim['errors']['exact'], 1e-300):.0e}× "
        "more accurate. Both python-control routines interpolate the input linearly between "
        "samples, which limits them to about 2.5e−5 here whatever the tolerance; the exact "
        "engine generates the sinusoids with an exosystem. `forced_response` is "
        + (
            f"{1 / sim['ratio_forced']:.1f}× faster"
            if sim["ratio_forced"] < 1
            else f"{sim['ratio_forced']:.1f}× slower"
        )
        + " than the exact engine, at its much lower accuracy.",
        "",
    ]
    lines += _mc_section(mc)
    lines += _afc_section(afcr)
    lines += _order_section(order)
    lines += _limit_block(limit)
    return "\n".join(lines)


LIMIT_BEGIN = "<!-- limit_bench: begin (python -m benchmarks.run --limit) -->"
LIMIT_END = "<!-- limit_bench: end -->"


def _limit_block(limit: dict[str, Any]) -> list[str]:
    return [LIMIT_BEGIN, "", *limit_bench.section(limit), LIMIT_END, ""]


def splice_limit(text: str, limit: dict[str, Any]) -> str:
    """``text`` with its issue-18 section (between the markers) replaced, or appended."""
    block = "\n".join(_limit_block(limit))
    if LIMIT_BEGIN in text and LIMIT_END in text:
        head, rest = text.split(LIMIT_BEGIN, 1)
        tail = rest.split(LIMIT_END, 1)[1].lstrip("\n")
        return head + block + ("\n" + tail if tail else "")
    return text.rstrip("\n") + "\n\n" + block


CARRIED = (
    "## Start-up",
    "## Monte Carlo",
    "## Simulator",
    "## Cost of `hinf`'s SDP before solving",
)
"""Sections of docs/performance.md measured by their own commands (each names it:
``python -m benchmarks.startup_bench``, ``mc_bench``, ``exo_sim_bench``; the SDP cost
from ``afcsynth.synthesis.hinf_design.sdp_cost``), not by :func:`render`: a full run
carries them over verbatim instead of dropping them."""


def carry_sections(new: str, old: str) -> str:
    """``new`` with the :data:`CARRIED` sections of ``old`` inserted before the limit block
    (or appended), each exactly as it was.

    Parameters
    ----------
    new : str
        The freshly rendered page.
    old : str
        The page it replaces.
    """
    lines = old.split("\n")
    kept: list[str] = []
    for i, line in enumerate(lines):
        if line in CARRIED:
            j = next(
                (k for k in range(i + 1, len(lines))
                 if lines[k].startswith("## ") or lines[k] == LIMIT_BEGIN),
                len(lines),
            )  # fmt: skip
            kept += lines[i:j]
    if not kept:
        return new
    block = "\n".join(kept).rstrip("\n") + "\n\n"
    if LIMIT_BEGIN in new:
        head, tail = new.split(LIMIT_BEGIN, 1)
        return head + block + LIMIT_BEGIN + tail
    return new.rstrip("\n") + "\n\n" + block


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    parser.add_argument("--out", type=Path, default=DOC)
    parser.add_argument(
        "--samples", type=int, default=MC_SAMPLES, help="random Δ of the Monte Carlo runs"
    )
    parser.add_argument(
        "--limit",
        action="store_true",
        help="only the certified path at the limit (issue 18): N up to 2000, plant order up "
        "to 100; rewrites that section of --out in place (about 3 minutes on 2 idle cores)",
    )
    args = parser.parse_args(argv)
    if args.limit:
        old = args.out.read_text() if args.out.exists() else ""
        args.out.write_text(splice_limit(old, limit_bench.run(args.quick)))
        print(f"wrote {args.out}")
        return 0
    old = args.out.read_text() if args.out.exists() else ""
    args.out.write_text(carry_sections(render(args.quick, args.samples), old))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

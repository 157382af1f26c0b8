"""The table of docs/synthesis.md "Weighted": what each constraint costs in ‖W K_L‖∞.

Example 4.3 with W = 0.4(s + 1)/(s + 2) and decay α = 0.05,
``hinf(model, weight=W, decay=0.05, <constraint>)``: the weighted descent with the
constraint imposed in every gain step, from a start that meets it. Run:
``python tools/weighted_constraint_table.py`` (public API only; about fifteen seconds).
"""

from __future__ import annotations

import numpy as np

import afcsynth as afc

W = ([0.4, 0.4], [1.0, 2.0])


def _row(model: afc.DisturbanceModel, label: str, **options: float) -> str:
    import control

    d = afc.synthesis.hinf(model, weight=W, decay=0.05, **options)
    cert = d.certificate
    assert cert is not None and d.certified and afc.verify_certificate(cert).success
    poles = np.linalg.eigvals(model.A_d - d.L @ model.C_d)
    pl = model.plant
    p1k = afc.hinf_norm(control.ss(pl.A, pl.B, pl.C, [[pl.D]]) * d.K_L)[0]
    return (
        f"| {label} | {cert.gamma:.4f} | {np.max(np.abs(poles)):.4g} | "
        f"{np.min(-poles.real / np.abs(poles)):.3f} | {p1k:.4f} | {np.linalg.norm(d.L):.4g} | "
        f"{d.diagnostics.extra['start']} |"
    )


def main() -> None:
    """Print the markdown table."""
    m = afc.load_spec("4.3").model()
    from afcsynth.synthesis.hinf_design import weighted_floor

    floor = weighted_floor(m, afc.lti.weight_matrices(W))
    print(f"interpolation floor max_k |W(jω_k)|/|P̄1(jω_k)| = {floor:.4f}\n")
    print(
        "| `hinf(weight=W, decay=0.05, …)` | certified ‖W K_L‖∞ < γ | max \\|λ\\| | "
        "min damping | ‖P̄1 K_L‖∞ | ‖L_d‖ | start |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    print(_row(m, "(none)"))
    for label, options in (
        ("`pole_radius=2`", {"pole_radius": 2.0}),
        ("`pole_radius=1.5`", {"pole_radius": 1.5}),
        ("`pole_radius=1`", {"pole_radius": 1.0}),
        ("`damping=0.3`", {"damping": 0.3}),
        ("`noise_gain=3`", {"noise_gain": 3.0}),
        ("`noise_gain=1.2`", {"noise_gain": 1.2}),
        ("`gain_bound=0.5`", {"gain_bound": 0.5}),
    ):
        print(_row(m, label, **options))


if __name__ == "__main__":
    main()

"""The tables of docs/validation-fe.md, "Design statics": the lumped design
statics (element stresses, stage compliance, load-deflection, range of motion,
buckling) against the beam finite elements of flexnet.checks.fe.sizing,
printed as Markdown with the relative difference lumped/FE - 1.

Run from the checkout: ``python benchmarks/fe_sizing.py`` (about 20 s on 2
shared cores: the buckling factors are also taken with 64 elements per beam
and extrapolated to the mesh limit); ``--smoke`` skips the 64-element runs
(a few seconds).  Every figure uses the FE defaults (32 corotational
elements per beam, 20 steps) unless its row says otherwise.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import flexnet
from flexnet.analysis.buckling import buckling
from flexnet.analysis.range_of_motion import range_of_motion
from flexnet.analysis.stiffness import stage_stiffness
from flexnet.checks.fe import (
    fe_buckling_factor,
    fe_load_deflection,
    fe_range,
    fe_stage_compliance,
    fe_stresses,
)
from flexnet.model.stresses import element_stresses

ROOT = Path(__file__).resolve().parent.parent
FREE = ROOT / "tests" / "data" / "leaf_guide_free.yaml"
FREE_IDEAL = ROOT / "tests" / "data" / "leaf_guide_free_ideal.yaml"
STRENGTH = 600e6  # Pa, the leaf guide's sigma_allow
#: Fy [N] that deflects the ideal twin by ~5 % of L (k = 24 E I/L^3 = 8400 N/m).
IDEAL_FY = 21.0


def _row(*cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _header(*names) -> str:
    return _row(*names) + "\n" + _row(*(["---"] * len(names)))


def _rel(lumped: float, fe: float) -> str:
    return f"{lumped / fe - 1:+.3%}" if fe else "0 (both zero)"


def stresses() -> None:
    print(_header("mechanism", "element", "lumped σ_max [MPa]", "FE σ_max [MPa]", "lumped/FE - 1"))
    cases = [(f"leaf_guide, stroke {s:.0%}", "leaf_guide", {"stroke": s}) for s in (0.01, 0.05, 0.10)]
    cases += [("sr4dof_beams, Y1o 5 %", "sr4dof_beams", {"Y1o": 0.05})]
    cases += [(f"leaf_guide_free_ideal, Fy {IDEAL_FY:g} N", FREE_IDEAL, {"Fy": IDEAL_FY})]
    for label, path, parameters in cases:
        mech = flexnet.load(path, **parameters)
        lumped = element_stresses(mech.assembly, mech.operating_point())
        for name, fe in fe_stresses(mech).items():
            sigma = lumped[name].max_stress_pa
            print(
                _row(
                    label,
                    name,
                    f"{sigma / 1e6:.4f}",
                    f"{fe.max_stress_pa / 1e6:.4f}",
                    _rel(sigma, fe.max_stress_pa),
                )
            )


def compliance() -> None:
    print(_header("mechanism", "operating point", "coordinate", "lumped Φᵢᵢ", "FE Φᵢᵢ", "lumped/FE - 1"))
    cases = [("leaf_guide", "stroke", "stage"), ("sr4dof_beams", "Y1o", "1"), ("sr4dof", "Y1o", "1")]
    for path, parameter, stage in cases:
        for value in (0.0, 0.05, 0.10):
            mech = flexnet.load(path, **{parameter: value})
            lumped = stage_stiffness(mech.linearize(), stage)
            names, fe = fe_stage_compliance(mech, stage)
            for i, c in enumerate(names):
                j = lumped.coordinates.index(c)
                unit = lumped.compliance_unit(j, j)
                a, b = lumped.compliance[j, j], fe[i, i]
                print(_row(path, f"{parameter} {value:.0%}", c, f"{a:.6e} {unit}", f"{b:.6e}", _rel(a, b)))


def load_deflection() -> None:
    print(_header("stroke [% of L]", "lumped F_y [N]", "FE F_y [N]", "lumped/FE - 1"))
    mech = flexnet.load("leaf_guide")
    strokes = (0.0, 0.05, 0.10, 0.15, 0.20)
    for stroke, state in zip(strokes, fe_load_deflection(mech, "stroke", strokes)):
        lumped = mech.with_parameters(stroke=stroke).operating_point().holding_forces["stage.y"]
        fe = state.holding_forces["stage.y"]
        print(_row(f"{stroke:.0%}", f"{lumped:.6f}", f"{fe:.6f}", _rel(lumped, fe)))


def motion_range() -> None:
    print(
        _header("direction", "lumped u [mm]", "FE u [mm]", "lumped/FE - 1", "element", "FE holding force [N]")
    )
    mech = flexnet.load("leaf_guide")
    lumped = range_of_motion(mech, "stage.y", strength=STRENGTH)
    fe = fe_range(mech, "stage.y", STRENGTH)
    for direction in ("positive", "negative"):
        a, b = getattr(lumped, direction), getattr(fe, direction)
        print(
            _row(
                direction,
                f"{a.displacement * 1e3:.5f}",
                f"{b.displacement * 1e3:.5f}",
                _rel(a.displacement, b.displacement),
                b.element,
                f"{b.holding_force:.4f}",
            )
        )


def buckling_factors(smoke: bool) -> None:
    print(
        _header(
            "mechanism",
            "lumped s*",
            "FE s* (32)",
            "lumped/FE(32) - 1",
            "FE s* (64)",
            "FE mesh limit",
            "lumped/limit - 1",
        )
    )
    cases = [
        ("leaf_guide_free, Fx -1 N", FREE, {}),
        ("leaf_guide_free_ideal, Fx -1 N", FREE_IDEAL, {}),
        ("leaf_guide, Fx -10 N, stroke 1 %", "leaf_guide", {"Fx": -10.0, "stroke": 0.01}),
    ]
    for label, path, parameters in cases:
        mech = flexnet.load(path, **parameters)
        lumped = buckling(mech, max_factor=1000)
        fe32 = fe_buckling_factor(mech, 1000)
        a, b = lumped.load_factor, fe32.load_factor
        row = [label, f"{a:.3f} ({lumped.kind})", f"{b:.3f} ({fe32.kind})", _rel(a, b)]
        if smoke:
            row += ["-", "-", "-"]
        else:  # the chord-only geometric stiffness converges as 1/n²: Richardson from 32 and 64
            fe64 = fe_buckling_factor(mech, 1000, tolerance=1e-6, elements_per_beam=64).load_factor
            fine = fe_buckling_factor(mech, 1000, tolerance=1e-6).load_factor
            limit = fe64 + (fe64 - fine) / 3
            row += [f"{fe64:.3f}", f"{limit:.3f}", _rel(a, limit)]
        print(_row(*row))
    euler = 2 * math.pi**2 * 210e9 * (20e-3 * 0.5e-3**3 / 12) / 0.05**2
    print(
        f"\n2π²EI/L² = {euler:.3f} N (the pair's Euler load); 20EI/L² = {20 / (2 * math.pi**2) * euler:.3f} N"
    )


SECTIONS = {
    "stresses": stresses,
    "compliance": compliance,
    "load-deflection": load_deflection,
    "range": motion_range,
}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="skip the 64-element buckling runs")
    args = parser.parse_args(argv)
    for title, section in [*SECTIONS.items(), ("buckling", lambda: buckling_factors(args.smoke))]:
        t0 = time.perf_counter()
        print(f"\n### {title}\n", flush=True)
        section()
        print(f"\n({title}: {time.perf_counter() - t0:.1f} s)", flush=True)


if __name__ == "__main__":
    main()

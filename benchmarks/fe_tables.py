"""Every table of docs/validation-fe.md: the lumped model against the beam
finite elements (flexnet.checks.fe, flexnet.checks.fe.compare), printed as Markdown.

Sections (``--only NAME,...``; all by default, about 3 minutes on 2 shared
cores, each prints its wall time):

  sr4dof        SR4DOF, massless beams, Y1o = 0 … 10 %, dm23 = 0 and 5 %
  xy            XY stage held by its Y actuator
  dpfm          the 3/5 law of a single DPFM
  convergence   FE mesh, axial stiffness and steps (SR4DOF, Y1o = 10 %)
  parts         a rotating stage built from FE parts (16, 32, 64 elements)
  beam-mass     SR4DOF with aluminium beams: FE mesh, lumped against FE, the
                deflection term of the lumped beam mass, zeros
  beam          the beam element against FE: meshes, segments, orientations
  sr4dof-beams  mechanisms/sr4dof_beams.yaml against its FE: 11 modes, quartets
  stiffening    the elastica's stiffening, and the lumped model with its quartic
                energy term (a proposed change, patched in for the measurement)

Run from the checkout: ``python benchmarks/fe_tables.py [--only beam,...]``;
``--smoke`` runs one small case of every section (seconds).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # tests/beam_stage.py: the stage on two beams at any orientation

import flexnet  # noqa: E402
from flexnet.checks.fe.compare import compare_frequencies, compare_zeros, dpfm_axial_shift  # noqa: E402
from tests import beam_stage, guided_beam  # noqa: E402

RHO = 2700.0


def _pct(d: float, digits: int = 3) -> str:
    text = f"{d:+.{digits}%}"
    return text.replace("-0.000%", "0.000%").replace("+0.000%", "0.000%") if digits == 3 else text


def _row(*cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _header(*names) -> str:
    return _row(*names) + "\n" + _row(*(["---"] * len(names)))


@contextmanager
def _section(title: str):
    t0 = time.perf_counter()
    print(f"\n### {title}\n", flush=True)
    yield
    print(f"\n({title}: {time.perf_counter() - t0:.1f} s)", flush=True)


def _comparison_table(name: str, y1os, dm23s, **params) -> None:
    print(_header("Y1o", "dm23", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]", "f4 [Hz]", "largest difference", "min MAC"))
    for dm23 in dm23s:
        for y1o in y1os:
            r = compare_frequencies(flexnet.load(name, Y1o=y1o, dm23=dm23, **params))
            cells = [
                f"{fl:.3f} → {ff:.3f} ({_pct(d)})"
                for fl, ff, d in zip(r.lumped_hz, r.fe_hz, r.relative_difference)
            ]
            largest = f"{abs(r.relative_difference).max():.3%}"
            print(_row(f"{y1o:.1%}", f"{dm23:.0%}", *cells, largest, f"{r.mac.min():.6f}"))
            print("  <!-- FE/lumped - 1: " + ", ".join(f"{d:.4e}" for d in r.relative_difference) + " -->")


def sr4dof(smoke: bool) -> None:
    with _section("SR4DOF, massless beams: lumped → FE (FE/lumped − 1)"):
        _comparison_table("sr4dof", (0.05,) if smoke else (0.0, 0.025, 0.05, 0.075, 0.10), (0.0, 0.05))


def xy(smoke: bool) -> None:
    with _section("XY stage, held by the Y actuator"):
        print(_header("Ymso", "lumped [Hz]", "FE [Hz]", "FE/lumped − 1", "min MAC"))
        for y in (0.05,) if smoke else (0.0, 0.05, 0.10):
            r = compare_frequencies(flexnet.load("xy_stage", Ymso=y))
            print(
                _row(
                    f"{y:.0%}",
                    ", ".join(f"{f:.2f}" for f in r.lumped_hz),
                    ", ".join(f"{f:.2f}" for f in r.fe_hz),
                    ", ".join(_pct(d) for d in r.relative_difference),
                    f"{r.mac.min():.5f}",
                )
            )


def dpfm(smoke: bool) -> None:
    with _section("The 3/5 law in a single DPFM"):
        print(_header("push / L", "t / L", "FE X_S [µm]", "−(3/5)t²/L [µm]", "FE / law − 1"))
        for p in dpfm_axial_shift([0.1] if smoke else [0.02, 0.04, 0.06, 0.08, 0.10, 0.20]):
            print(
                _row(
                    f"{p.push / 0.0475:.2f}",
                    f"{p.transverse / 0.0475:.3f}",
                    f"{p.fe_shift * 1e6:.4f}",
                    f"{p.law_shift * 1e6:.4f}",
                    _pct(p.relative_error),
                )
            )


def convergence(smoke: bool) -> None:
    with _section("Convergence of the FE model (SR4DOF, Y1o = 10 %, dm23 = 0)"):
        mech = flexnet.load("sr4dof", Y1o=0.10)
        print(_header("setting", "f1", "f2", "f3", "f4", "next FE mode [Hz]"))

        def row(label, **kw):
            r = compare_frequencies(mech, **kw)
            cells = [f"{d:+.4%}" for d in r.relative_difference]
            print(_row(label, *cells, f"{r.next_fe_hz:.0f}"))

        for n in (8,) if smoke else (4, 8, 16, 32, 64):
            row(f"{n} elements per beam", elements_per_beam=n)
        for ratio in () if smoke else (1e4, 1e5, 1e6, 1e7, 1e8):
            row(f"EA/L = {ratio:.0e} × 12EI/L³", axial_stiffness_ratio=ratio)
        for steps in () if smoke else (1, 5, 20, 40):
            row(f"{steps} step{'s' if steps > 1 else ''}", steps=steps)


def parts(smoke: bool) -> None:
    from flexnet.checks.fe import solve
    from flexnet.checks.fe.modes import lowest_modes
    from flexnet.model.fe_description import FEBeam, FEChannel, FEParts, FEPrescription, FEStage

    with _section("A stage that rotates, built from FE parts"):
        L, w, T, H, E = 0.0475, 0.020, 0.000625, 0.025, 69e9
        print(
            _header("s.y / L", "elements per beam", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]", "s.x [µm]", "s.θ [µrad]")
        )
        for push in (0.05,) if smoke else (0.0, 0.05, 0.10):
            beams = tuple(
                FEBeam(f"b{k}", "ground", "s", (-L, y), (0.0, y), E * H * T, E * H * T**3 / 12)
                for k, y in enumerate((w / 2, -w / 2))
            )
            hold = FEPrescription("s.y", push * L, FEChannel("s.y", "s", (0.0, 1.0, 0.0)))
            description = FEParts("stage", (FEStage("s", 0.1, 5e-5),), beams, prescriptions=(hold,))
            for n in (16,) if smoke else (16, 32, 64):
                state, lin = solve(description, n)
                hz = np.sqrt(lowest_modes(lin)[0]) / (2 * np.pi)
                u = state.displacements
                cells = [f"{f:.3f}" for f in hz]
                print(_row(f"{push:.0%}", n, *cells, f"{u['s.x'] * 1e6:.3f}", f"{u['s.theta'] * 1e6:.3f}"))


def beam_mass(smoke: bool) -> None:
    import flexnet.model.elements.parallelogram as parallelogram
    from flexnet.analysis import modes

    with _section("SR4DOF with aluminium beams: FE mesh"):
        print(
            _header(
                "Y1o", "elements per beam", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]", "f4 [Hz]", "next FE mode [Hz]"
            )
        )
        for y1o in (0.05,) if smoke else (0.05, 0.10):
            mech = flexnet.load("sr4dof", Y1o=y1o, rho=RHO)
            for n in (20,) if smoke else (20, 32, 64):
                r = compare_frequencies(mech, elements_per_beam=n)
                print(_row(f"{y1o:.0%}", n, *(f"{f:.4f}" for f in r.fe_hz), f"{r.next_fe_hz:.1f}"))
    with _section("SR4DOF with aluminium beams: lumped (with beam mass) → FE (FE/lumped − 1)"):
        _comparison_table(
            "sr4dof", (0.05,) if smoke else (0.0, 0.025, 0.05, 0.075, 0.10), (0.0, 0.05), rho=RHO
        )
    with _section("The deflection term of the lumped beam mass (lumped without it / with it − 1)"):
        print(_header("Y1o", "dm23", "f1", "f2", "f3", "f4"))
        for dm23 in (0.0, 0.05):
            for y1o in (0.10,) if smoke else (0.025, 0.05, 0.075, 0.10):
                full = modes(flexnet.load("sr4dof", Y1o=y1o, dm23=dm23, rho=RHO).linearize()).frequencies_hz
                saved, parallelogram.BEAM_MASS_DEFLECTION = parallelogram.BEAM_MASS_DEFLECTION, 0.0
                try:
                    plain = modes(
                        flexnet.load("sr4dof", Y1o=y1o, dm23=dm23, rho=RHO).linearize()
                    ).frequencies_hz
                finally:
                    parallelogram.BEAM_MASS_DEFLECTION = saved
                print(_row(f"{y1o:.1%}", f"{dm23:.0%}", *(f"{d:+.2e}" for d in plain / full - 1)))
    with _section("Zeros P → X1 at Y1o = 5 %, dm23 = 5 %"):
        print(_header("model", "CNMP quartet [Hz]", "other zeros in the band [Hz]", "band edge [Hz]"))
        for rho in (RHO, 0.0):
            z = compare_zeros(flexnet.load("sr4dof", Y1o=0.05, dm23=0.05, rho=rho), "P", "X1")
            for label, zeros in (("lumped", z.lumped_zeros_hz), ("FE", z.fe.zeros_hz)):
                print(_row(f"{label}, rho = {rho:g}", *_zero_cells(zeros), f"{z.fe.band_edge_hz:.1f}"))


def _zero_cells(zeros: np.ndarray) -> tuple[str, str]:
    upper = sorted((s for s in zeros if s.imag > 0), key=abs)
    quartet = [s for s in upper if s.real > 1e-6]
    others = [s for s in upper if abs(s.real) <= 1e-6]
    q = ", ".join(f"±{abs(s.real):.4f} ± {s.imag:.4f}j" for s in quartet) or "none"
    return q, ", ".join(f"±{s.imag:.4f}j" for s in others) or "none"


def beam(smoke: bool) -> None:
    with _section("The beam element against FE: meshes and segments (beams' frame)"):
        print(_header("s.y / L", "model", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]", "s.x [µm]", "s.θ [µrad]"))
        pushes = (0.10,) if smoke else (0.0, 0.05, 0.10)
        for push in pushes:
            rows = [
                (f"FE, {n} elements per beam", beam_stage.finite_elements(push, elements=n))
                for n in ((16, 32) if smoke else (16, 32, 64, 128))
            ]
            (_, coarse), (_, fine) = rows[-2:]
            ratio = (rows[-1][0].split()[1], rows[-2][0].split()[1])
            limit = _richardson(coarse, fine, int(ratio[0]) / int(ratio[1]))
            rows.append((f"FE, extrapolated ({ratio[1]}, {ratio[0]})", limit))
            for segments in (8,) if smoke else (4, 8, 16, 32):
                rows.append(
                    (f"flexnet beam, {segments} segments", beam_stage.lumped(push, segments=segments))
                )
            for label, s in rows:
                cells = [f"{f:.3f}" for f in s.hz]
                print(_row(f"{push:.0%}", label, *cells, f"{s.x * 1e6:.3f}", f"{s.theta * 1e6:.3f}"))
            default = beam_stage.lumped(push)
            if push:
                errors = [
                    *(default.hz / limit.hz - 1),
                    default.x / limit.x - 1,
                    default.theta / limit.theta - 1,
                ]
                print(
                    "  <!-- flexnet (8 segments) / FE limit - 1: f1 f2 f3 x θ = "
                    + ", ".join(f"{e:+.4e}" for e in errors)
                    + " -->"
                )
    with _section("Orientation: largest change against 0° (frequencies, x, y, θ in the beams' frame)"):
        print(_header("s.y / L", "model", *(f"{d:g}°" for d in beam_stage.ORIENTATIONS[1:])))
        for push in (0.10,) if smoke else (0.05, 0.10):
            for label, solve, options in (
                ("flexnet beam", beam_stage.lumped, {}),
                ("FE, 32 elements", beam_stage.finite_elements, {}),
            ):
                base = solve(push, **options)
                cells = []
                for degrees in beam_stage.ORIENTATIONS[1:]:
                    s = solve(push, degrees, base, **options)
                    cells.append(f"{_largest_change(base, s):.1e}")
                print(_row(f"{push:.0%}", label, *cells))


def _richardson(coarse, fine, ratio: float):
    """The 1/n² extrapolation of two FE meshes, n and ratio·n elements."""
    weight = ratio**2 / (ratio**2 - 1)
    blend = lambda a, b: b * weight + a * (1 - weight)  # noqa: E731
    return beam_stage.Solution(
        blend(coarse.hz, fine.hz), blend(coarse.x, fine.x), fine.y, blend(coarse.theta, fine.theta)
    )


def _largest_change(base, other) -> float:
    changes = [*np.abs(other.hz / base.hz - 1)]
    for a, b in ((base.x, other.x), (base.y, other.y), (base.theta, other.theta)):
        changes.append(abs(b / a - 1) if a else abs(b))
    return float(max(changes))


def sr4dof_beams(smoke: bool) -> None:
    for rho in (0.0, RHO):
        with _section(
            f"sr4dof_beams against its FE, rho = {rho:g}: lumped → FE (FE/lumped − 1, FE mode rank)"
        ):
            print(_header("mode", *(f"Y1o = {y:.0%}" for y in ((0.05,) if smoke else (0.0, 0.05, 0.10)))))
            results = [
                compare_frequencies(flexnet.load("sr4dof_beams", Y1o=y, rho=rho))
                for y in ((0.05,) if smoke else (0.0, 0.05, 0.10))
            ]
            for k in range(len(results[0].lumped_hz)):
                cells = [
                    f"{r.lumped_hz[k]:.2f} → {r.fe_hz[k]:.2f} ({_pct(r.relative_difference[k])}, #{r.fe_rank[k]})"
                    for r in results
                ]
                print(_row(k + 1, *cells))
            print(_row("band edge [Hz]", *(f"{r.band_edge_hz:.1f}" for r in results)))
            print(_row("min MAC", *(f"{r.mac.min():.6f}" for r in results)))
        with _section(f"sr4dof_beams, rho = {rho:g}: zeros P → X1 at dm23 = 5 %"):
            print(
                _header("Y1o", "model", "CNMP quartet [Hz]", "other zeros in the band [Hz]", "band edge [Hz]")
            )
            for y1o in (0.05,) if smoke else (0.05, 0.10):
                z = compare_zeros(flexnet.load("sr4dof_beams", Y1o=y1o, dm23=0.05, rho=rho), "P", "X1")
                for label, zeros in (("lumped", z.lumped_zeros_hz), ("FE", z.fe.zeros_hz)):
                    print(_row(f"{y1o:.0%}", label, *_zero_cells(zeros), f"{z.fe.band_edge_hz:.1f}"))


def stiffening(smoke: bool) -> None:
    with _section("The guided-beam elastica: secant stiffness F/t over 12EI/L³"):
        print(_header("t / L", "F/t / (12EI/L³)", "(ratio − 1) / (t/L)²"))
        for tl in (0.05,) if smoke else (0.01, 0.02, 0.03, 0.05, 0.07, 0.10):
            ratio = guided_beam.secant_stiffness_ratio(tl)
            print(_row(f"{tl:.2f}", f"{ratio:.6f}", f"{(ratio - 1) / tl**2:.4f}"))
    cases = [
        ("sr4dof", {"Y1o": y, "dm23": dm, "rho": rho})
        for rho in (0.0, RHO)
        for dm in (0.0, 0.05)
        for y in (0.05, 0.10)
    ]
    cases += [("xy_stage", {"Ymso": y}) for y in (0.05, 0.10)]
    with _section("Lumped with ½kt² + (9/35)kt⁴/L² → FE (FE/lumped − 1), and the holding force"):
        print(
            _header(
                "mechanism", "parameters", "FE/lumped − 1 per mode", "largest", "holding force FE/lumped − 1"
            )
        )
        for name, params in cases[-1:] if smoke else cases:
            with guided_beam.quartic_parallelogram():
                r = compare_frequencies(flexnet.load(name, **params))
            holder = next(iter(r.lumped_holding))
            hold = r.fe_holding[holder] / r.lumped_holding[holder] - 1
            cells = ", ".join(f"{d:+.4%}" for d in r.relative_difference)
            text = ", ".join(f"{k}={v:g}" for k, v in params.items())
            print(_row(name, text, cells, f"{abs(r.relative_difference).max():.4%}", f"{hold:+.5%}"))
            print("  <!-- FE/lumped - 1: " + ", ".join(f"{d:.4e}" for d in r.relative_difference) + " -->")


SECTIONS = {
    "sr4dof": sr4dof,
    "xy": xy,
    "dpfm": dpfm,
    "convergence": convergence,
    "parts": parts,
    "beam-mass": beam_mass,
    "beam": beam,
    "sr4dof-beams": sr4dof_beams,
    "stiffening": stiffening,
}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", default=",".join(SECTIONS), help="comma-separated sections")
    p.add_argument("--smoke", action="store_true", help="one small case per section")
    args = p.parse_args(argv)
    unknown = set(args.only.split(",")) - set(SECTIONS)
    if unknown:
        p.error(f"unknown sections {sorted(unknown)}; choose from {', '.join(SECTIONS)}")
    t0 = time.perf_counter()
    for name in args.only.split(","):
        SECTIONS[name](args.smoke)
    print(f"\nwall time: {time.perf_counter() - t0:.1f} s", flush=True)
    os.dup2(os.open(os.devnull, os.O_WRONLY), 2)  # OpenSees says "Process 0 Terminating" at exit
    return 0


if __name__ == "__main__":
    sys.exit(main())

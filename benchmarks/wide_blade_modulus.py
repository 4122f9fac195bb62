"""The bending modulus of a blade clamped at both ends, from solid finite elements.

A guided blade (clamped at one end, the other end a rigid face that
translates across the blade without turning) has the stiffness 12 E I/L³ of
beam theory with E replaced by an effective bending modulus
E_eff = F L³/(12 I δ), I = H T³/12.  This script measures E_eff/E with solid
finite elements in OpenSeesPy for a steel blade (E = 210 GPa, ν = 0.3,
L = 50 mm, T = 0.5 mm) of heights H = 0.5 … 40 mm (H/T = 1 … 80), and prints
it beside the plate modulus E/(1 − ν²) (docs/theory.md, "The bending
modulus of wide blades", explains the result).

The model is :mod:`flexnet.checks.fe.solid_blade` (``20NodeBrick`` elements,
half the height by symmetry, the root face clamped and the tip face guided,
one linear static analysis); its docstrings describe the mesh and the
boundary conditions.  This script runs the study:

* the table, on the default mesh :data:`flexnet.checks.fe.solid_blade.MESH`
  (2 elements through T, 80 along L graded 1 : 16 toward both ends, about
  1.25 mm up H/2 graded 1 : 2 toward the free edge);
* mesh refinement (elements through the thickness, along the length and
  across the height doubled one at a time) at H/T = 1, 20, 50 and 80;
* the element cross-check: the 8-node ``SSPbrick`` (enhanced assumed strain)
  on a finer mesh, and ``stdBrick`` (plain trilinear) once, to show the
  shear locking that rules it out;
* the same H/L at other H/T (the transition follows H/L);
* the paper's Table 3 blade;
* the case free of clamps: a strip in pure bending, free to curl
  anticlastically or held from it.

How long it takes: 398 s (about 7 minutes) measured on two shared cores
(``--jobs 2``, the default); it prints its wall time and records it in the
cache.  ``tests/test_wide_blade.py`` checks the cache and reruns a few cheap
cases.  Run from the checkout::

    python benchmarks/wide_blade_modulus.py           # writes flexnet/paper/cached/wide_blade_modulus.json
    python benchmarks/wide_blade_modulus.py --smoke   # a tiny mesh, seconds, writes nothing
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, replace
from multiprocessing import get_context
from pathlib import Path

from flexnet.checks.fe.maps import cache_versions
from flexnet.checks.fe.model import FEUnavailableError, opensees
from flexnet.checks.fe.solid_blade import (
    DELTA_OVER_L,
    MESH,
    PURE_BENDING_MESH,
    Mesh,
    guided_blade_modulus,
    pure_bending_modulus,
)

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / "flexnet" / "paper" / "cached" / "wide_blade_modulus.json"
REGENERATE = "python benchmarks/wide_blade_modulus.py"

#: The steel blade of the study [SI]: Young's modulus, Poisson's ratio, length, thickness.
E, NU, LENGTH, THICKNESS = 210e9, 0.3, 50e-3, 0.5e-3
#: Heights [mm]: H/T = 1 … 80.
HEIGHTS_MM = (0.5, 1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0)
#: The paper's Table 3 blade: aluminium, L × H × T = 47.5 × 25 × 0.625 mm.
TABLE3 = {"E": 69e9, "nu": 0.33, "L": 47.5e-3, "H": 25e-3, "T": 0.625e-3}

#: The table's mesh is MESH (converged to better than 0.04 %, see the refinement study).
#: The independent element: 8-node bricks with enhanced assumed strain, a finer mesh.
SSP_MESH = Mesh(element="SSPbrick", through=4, along=160, across_size=0.78e-3)
#: The plain trilinear brick on the SSPbrick's mesh: what shear locking does.
STD_MESH = replace(SSP_MESH, element="stdBrick")
#: A mesh of seconds for --smoke.
SMOKE_MESH = Mesh(through=1, along=20, along_ratio=4.0, across_size=5e-3, across_ratio=1.0)


def _task(job: tuple) -> tuple:
    """Run one case: (name, kind, keyword arguments) -> (name, result as a dict)."""
    name, kind, kwargs = job
    blade = {"length": LENGTH, "thickness": THICKNESS, "modulus": E, "nu": NU, **kwargs}
    if kind == "guided":
        r = guided_blade_modulus(**blade)
    else:
        r = pure_bending_modulus(**blade)
    return name, {
        "E_eff_over_E": r.ratio,
        "E_eff_over_plate": r.plate_ratio,
        "equilibrium": r.equilibrium,
        "dofs": r.dofs,
        "seconds": r.seconds,
    }


def _jobs(smoke: bool) -> list[tuple]:
    """Every case of the study: (name, kind, keyword arguments of the model)."""
    mm = 1e-3
    if smoke:
        heights = (HEIGHTS_MM[0], HEIGHTS_MM[-1])
        return [(("table", h), "guided", {"height": h * mm, "mesh": SMOKE_MESH}) for h in heights]
    jobs = [(("table", h), "guided", {"height": h * mm, "mesh": MESH}) for h in HEIGHTS_MM]
    for h in (0.5, 10.0, 25.0, 40.0):
        refined = {
            "through": replace(MESH, through=2 * MESH.through),
            "along": replace(MESH, along=2 * MESH.along),
            "across": replace(MESH, across_size=MESH.across_size / 2),
        }
        jobs += [
            (("refine", h, what), "guided", {"height": h * mm, "mesh": m}) for what, m in refined.items()
        ]
    for h in (0.5, 10.0, 25.0):
        jobs.append((("element", h, "SSPbrick"), "guided", {"height": h * mm, "mesh": SSP_MESH}))
    jobs.append((("element", 0.5, "stdBrick"), "guided", {"height": 0.5 * mm, "mesh": STD_MESH}))
    for t in (0.25, 1.0):  # H = 25 mm, L = 50 mm (H/L = 0.5) at H/T = 100 and 25
        along = replace(MESH, along=int(MESH.along * 0.5 / t))  # the same element shape as T = 0.5 mm
        jobs.append((("scaling", t), "guided", {"height": 25 * mm, "mesh": along, "thickness": t * mm}))
    t3 = TABLE3
    table3 = {"height": t3["H"], "length": t3["L"], "thickness": t3["T"], "modulus": t3["E"], "nu": t3["nu"]}
    jobs.append((("table3",), "guided", table3))
    for h in (0.5, 40.0):
        for held in (False, True):
            jobs.append(
                (
                    ("pure", h, held),
                    "pure",
                    {"height": h * mm, "restrain_curl": held, "mesh": PURE_BENDING_MESH},
                )
            )
    return jobs


def _run(jobs: list[tuple], workers: int) -> dict:
    # the largest cases first, so that two workers finish together
    order = sorted(jobs, key=lambda j: -j[2]["height"] * (2 if j[0][0] == "refine" else 1))
    if workers <= 1:
        return dict(map(_task, order))
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        return dict(pool.map(_task, order))


def _summary(results: dict, smoke: bool, mesh: Mesh) -> dict:
    plate = 1 / (1 - NU**2)
    table = []
    for key, r in sorted((k, v) for k, v in results.items() if k[0] == "table"):
        h = key[1]
        table.append(
            {
                "H_mm": h,
                "H_over_T": h * 1e-3 / THICKNESS,
                "H_over_L": h * 1e-3 / LENGTH,
                "E_eff_over_E": r["E_eff_over_E"],
                "E_eff_over_plate": r["E_eff_over_plate"],
                "mesh": mesh.describe(h * 1e-3),
                "dofs": r["dofs"],
                "equilibrium": r["equilibrium"],
            }
        )
    out = {"plate_factor": plate, "table": table}
    if smoke:
        return out
    base = {row["H_mm"]: row["E_eff_over_E"] for row in table}
    refinement = []
    for h in sorted({k[1] for k in results if k[0] == "refine"}):
        changes = {
            what: results[("refine", h, what)]["E_eff_over_E"] / base[h] - 1
            for what in ("through", "along", "across")
        }
        refinement.append(
            {
                "H_over_T": h * 1e-3 / THICKNESS,
                "base": base[h],
                "base_mesh": MESH.describe(h * 1e-3),
                "relative_change": changes,
                "largest": max(abs(c) for c in changes.values()),
            }
        )
    out["refinement"] = refinement
    out["elements"] = [
        {
            "H_over_T": k[1] * 1e-3 / THICKNESS,
            "element": k[2],
            "mesh": (SSP_MESH if k[2] == "SSPbrick" else STD_MESH).describe(k[1] * 1e-3),
            "E_eff_over_E": r["E_eff_over_E"],
            "relative_to_20NodeBrick": r["E_eff_over_E"] / base[k[1]] - 1,
        }
        for k, r in sorted((k, v) for k, v in results.items() if k[0] == "element")
    ]
    scaling = [{"T_mm": THICKNESS * 1e3, "H_over_T": 50.0, "E_eff_over_E": base[25.0]}]
    scaling += [
        {"T_mm": k[1], "H_over_T": 25.0 / k[1], "E_eff_over_E": r["E_eff_over_E"]}
        for k, r in sorted((k, v) for k, v in results.items() if k[0] == "scaling")
    ]
    out["same_H_over_L"] = {"H_mm": 25.0, "L_mm": LENGTH * 1e3, "H_over_L": 0.5, "rows": scaling}
    t3 = TABLE3
    r3 = results[("table3",)]
    e_eff = r3["E_eff_over_E"] * t3["E"]
    inertia = t3["H"] * t3["T"] ** 3 / 12
    out["table3_blade"] = {
        **{k: t3[k] for k in ("E", "nu", "L", "H", "T")},
        "H_over_T": t3["H"] / t3["T"],
        "H_over_L": t3["H"] / t3["L"],
        "E_eff_over_E": r3["E_eff_over_E"],
        "E_eff_over_plate": r3["E_eff_over_E"] * (1 - t3["nu"] ** 2),
        "plate_factor": 1 / (1 - t3["nu"] ** 2),
        "parallelogram_k_N_per_m": {
            "plain": 24 * t3["E"] * inertia / t3["L"] ** 3,
            "solid_fe": 24 * e_eff * inertia / t3["L"] ** 3,
            "plate": 24 * t3["E"] / (1 - t3["nu"] ** 2) * inertia / t3["L"] ** 3,
        },
    }
    out["pure_bending"] = [
        {
            "H_over_T": k[1] * 1e-3 / THICKNESS,
            "curl": "held" if k[2] else "free",
            "E_eff_over_E": r["E_eff_over_E"],
            "exact": plate if k[2] else 1.0,
        }
        for k, r in sorted((k, v) for k, v in results.items() if k[0] == "pure")
    ]
    return out


def _print(summary: dict, smoke: bool, mesh: Mesh) -> None:
    plate = summary["plate_factor"]
    print(f"Clamped-guided steel blade, L = {LENGTH * 1e3:g} mm, T = {THICKNESS * 1e3:g} mm, ν = {NU}")
    print(f"E/(1-ν²) = {plate:.4f} E;  δ = {DELTA_OVER_L:g} L;  linear static, solid FE (OpenSeesPy)")
    print(
        f"mesh: {mesh.element}, {mesh.through} through T, {mesh.along} along L (graded 1:{mesh.along_ratio:g}"
        f" toward both ends), ~{mesh.across_size * 1e3:g} mm across H/2 (graded 1:{mesh.across_ratio:g}),"
        " half the height by symmetry"
    )
    print()
    print("| H/T | H/L | E_eff/E | E_eff/(E/(1-ν²)) | mesh (through x along x across H/2) | DOF |")
    print("|---|---|---|---|---|---|")
    for row in summary["table"]:
        print(
            f"| {row['H_over_T']:g} | {row['H_over_L']:.3f} | {row['E_eff_over_E']:.4f} |"
            f" {row['E_eff_over_plate']:.4f} | {row['mesh']} | {row['dofs']} |"
        )
    if smoke:
        return
    print()
    print("Mesh refinement (relative change of E_eff/E when one direction is doubled):")
    print("| H/T | base mesh | E_eff/E | through ×2 | along ×2 | across ×2 |")
    print("|---|---|---|---|---|---|")
    for row in summary["refinement"]:
        c = row["relative_change"]
        print(
            f"| {row['H_over_T']:g} | {row['base_mesh']} | {row['base']:.4f} | {c['through']:+.4%} |"
            f" {c['along']:+.4%} | {c['across']:+.4%} |"
        )
    print()
    print("Other elements (relative to the 20NodeBrick table):")
    print("| H/T | element | mesh | E_eff/E | difference |")
    print("|---|---|---|---|---|")
    for row in summary["elements"]:
        print(
            f"| {row['H_over_T']:g} | {row['element']} | {row['mesh']} | {row['E_eff_over_E']:.4f} |"
            f" {row['relative_to_20NodeBrick']:+.3%} |"
        )
    s = summary["same_H_over_L"]
    print()
    print(f"The same H/L = {s['H_over_L']:g} (H = {s['H_mm']:g} mm, L = {s['L_mm']:g} mm) at other H/T:")
    print("| T [mm] | H/T | E_eff/E |")
    print("|---|---|---|")
    for row in s["rows"]:
        print(f"| {row['T_mm']:g} | {row['H_over_T']:g} | {row['E_eff_over_E']:.4f} |")
    t3 = summary["table3_blade"]
    k = t3["parallelogram_k_N_per_m"]
    print()
    print(
        f"The paper's Table 3 blade (aluminium, E = {t3['E'] / 1e9:g} GPa, ν = {t3['nu']}, H/T = {t3['H_over_T']:g},"
        f" H/L = {t3['H_over_L']:.3f}): E_eff/E = {t3['E_eff_over_E']:.4f}, E_eff/(E/(1-ν²)) ="
        f" {t3['E_eff_over_plate']:.4f} (1/(1-ν²) = {t3['plate_factor']:.4f});"
        f" k = 24 E I/L³: {k['plain']:.0f} (E), {k['solid_fe']:.0f} (E_eff), {k['plate']:.0f} (E/(1-ν²)) N/m"
    )
    print()
    print("No clamp: a strip in pure bending (exact: E when free to curl, E/(1-ν²) when held):")
    print("| H/T | anticlastic curl | E_eff/E | exact |")
    print("|---|---|---|---|")
    for row in summary["pure_bending"]:
        print(f"| {row['H_over_T']:g} | {row['curl']} | {row['E_eff_over_E']:.6f} | {row['exact']:.6f} |")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--smoke", action="store_true", help="the two extreme heights on a tiny mesh (seconds)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out", default=str(CACHE), help="JSON cache to write (not with --smoke)")
    args = p.parse_args(argv)
    try:
        opensees()
    except FEUnavailableError as exc:  # OpenSeesPy missing or its system libraries
        print(exc, file=sys.stderr)
        return 2
    mesh = SMOKE_MESH if args.smoke else MESH
    t0 = time.perf_counter()
    results = _run(_jobs(args.smoke), args.jobs)
    wall = time.perf_counter() - t0
    summary = _summary(results, args.smoke, mesh)
    _print(summary, args.smoke, mesh)
    print()
    print(
        f"wall time {wall:.1f} s ({args.jobs} worker{'s' if args.jobs != 1 else ''}, {os.cpu_count()} cores)"
    )
    if args.smoke:
        return 0
    record = {
        "description": (
            "Effective bending modulus E_eff = F L^3/(12 I delta) of a clamped-guided blade from solid"
            " finite elements (OpenSeesPy), against H/T; docs/theory.md, 'The bending modulus of wide"
            " blades'."
        ),
        "regenerate": REGENERATE,
        "computed_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "versions": cache_versions(),
        "wall_time_s": wall,
        "workers": args.jobs,
        "settings": {
            "E_Pa": E,
            "nu": NU,
            "L_m": LENGTH,
            "T_m": THICKNESS,
            "delta_over_L": DELTA_OVER_L,
            "analysis": "linear static",
            "boundary": "root face: every node fixed; tip face: every node u_y = delta, u_x = u_z = 0",
            "symmetry": "half the height, u_z = 0 on z = 0",
            "mesh": asdict(MESH),
        },
        **summary,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Table 1 with beam mass beside the beam finite elements: the SR4DOF at the
paper's Table 1 operating point (Y1o = 5 %, dm23 = 0 and 5 %) with
aluminium beams (``rho = 2700``), its four natural frequencies from the beam
FE model with distributed (consistent) beam mass beside the lumped model's.

``flexnet reproduce`` runs without OpenSeesPy, so it reads the FE numbers
from the package data file this script writes,
flexnet/paper/cached/fe_table1_sr4dof.json: the settings, the software versions,
when it was computed and how long it took, and per case the FE frequencies
[Hz], the lumped ones of the same run (so that a stale cache shows), their
mass-weighted MAC and the first FE mode the lumped model lacks.  Every case
is one call of flexnet.checks.fe.compare.compare_frequencies (32 elements per beam,
under a second here).  Run from the checkout::

    python benchmarks/fe_table1.py            # rewrites the cache (about 1 s)
    python benchmarks/fe_table1.py --smoke --out /tmp/table1.json   # one case, 8 elements per beam
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from pathlib import Path

import flexnet
from flexnet.checks.fe import AXIAL_STIFFNESS_RATIO, ELEMENTS_PER_BEAM, LOAD_STEPS
from flexnet.checks.fe.compare import compare_frequencies
from flexnet.checks.fe.maps import cache_versions
from flexnet.paper import published as paper

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / "flexnet" / "paper" / "cached" / "fe_table1_sr4dof.json"
#: Aluminium beams [kg/m³]: with the file's L × H × T, 2 ρ H T L = 4.0 g per parallelogram.
RHO = 2700.0
REGENERATE = "python benchmarks/fe_table1.py"


def _options(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(CACHE), help="JSON cache to write")
    p.add_argument("--elements-per-beam", type=int, default=ELEMENTS_PER_BEAM)
    p.add_argument("--smoke", action="store_true", help="one case at 8 elements per beam (seconds)")
    args = p.parse_args(argv)
    if args.smoke:
        args.elements_per_beam = 8
    return args


def _case(dm23: float, elements_per_beam: int) -> dict:
    mech = flexnet.load("sr4dof", Y1o=paper.TABLE1_Y1O, dm23=dm23, rho=RHO)
    r = compare_frequencies(mech, elements_per_beam=elements_per_beam)
    print(
        f"  dm23 = {dm23:.0%}: FE "
        + ", ".join(f"{f:.4f}" for f in r.fe_hz)
        + " Hz; FE/lumped - 1 "
        + ", ".join(f"{d:+.3%}" for d in r.relative_difference),
        flush=True,
    )
    return {
        "dm23": dm23,
        "fe_hz": r.fe_hz.tolist(),
        "lumped_hz": r.lumped_hz.tolist(),
        "relative_difference": r.relative_difference.tolist(),
        "mac": r.mac.tolist(),
        "next_fe_hz": r.next_fe_hz,
        "beam_mass_total_kg": r.beam_mass,
    }


def main(argv=None) -> int:
    args = _options(argv)
    t0 = time.perf_counter()
    dm23s = (paper.TABLE1[0.05].dm23,) if args.smoke else tuple(paper.TABLE1)
    print(
        f"SR4DOF, Y1o = {paper.TABLE1_Y1O:.0%}, rho = {RHO:g} kg/m^3, {args.elements_per_beam} elements per beam"
    )
    cases = [_case(dm23, args.elements_per_beam) for dm23 in dm23s]
    elapsed = time.perf_counter() - t0
    record = {
        "description": "Table 1 (SR4DOF, Y1o = 5 %) with aluminium beams: natural frequencies [Hz] of the beam "
        "finite-element model with consistent beam mass (flexnet.checks.fe.compare.compare_frequencies) beside the "
        "lumped model with its beam mass, at the paper's Table 1 cases",
        "regenerate": f"{REGENERATE} (wall_time_s is this run's)",
        "computed_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "settings": {
            "mechanism": "mechanisms/sr4dof.yaml",
            "Y1o": paper.TABLE1_Y1O,
            "parameters": {"rho": RHO},
            "elements_per_beam": args.elements_per_beam,
            "axial_stiffness_ratio": AXIAL_STIFFNESS_RATIO,
            "steps": LOAD_STEPS,
            "versions": cache_versions(),
        },
        "cases": cases,
        "wall_time_s": elapsed,
    }
    Path(args.out).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out} in {elapsed:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Is out-of-plane motion negligible?  The XY stage in space against its planar twin.

Runs :func:`flexnet.studies.out_of_plane.out_of_plane_study` on
``mechanisms/xy_stage_3d.yaml`` (32 spatial leaves, 24 sub-elements each, 78
DOF) beside ``xy_stage_beams`` (its planar twin) and ``xy_stage`` (the paper's
ideal model), over the workspace Ymso = 0 … 5 % of L (21 points and the
Table 2 point 4.88 %), for the nominal masses and for the secondary-mass
deviations of the paper's Table 2 row of 360° (``flexnet.paper.published.TABLE2[1]``):

* the first out-of-plane modes (kinetic-energy share in z, rx, ry above 50 %)
  and how they move with the stroke, against the CNMP band of the planar files;
* the zero classes of Fx → Xms and Fy → Yms of the spatial model beside the planar
  twin's (with its own 8 and with 24 sub-elements per beam);
* an actuator tilted 1° toward +z and a sensor 1 mm above the motion stage's
  reference point (rows built from the LinearModel), alone and together: how far the
  zeros move [Hz] and which zeros and classes are new.

It also checks the material choice (``Ep = E``, plain modulus for bending and
G = E/(2(1+ν)), at Ymso = 0 and 5 %), compares ``mechanisms/sr4dof_3d.yaml`` with
``sr4dof_beams`` and classifies the modes of ``leaf_guide_3d`` at rest.

It writes ``flexnet/paper/cached/out_of_plane.json`` (read by ``flexnet reproduce``,
:mod:`flexnet.paper.out_of_plane`) and the figure ``docs/out-of-plane-modes.png``,
and prints what it measured and its wall time: 872 s (about 15 minutes) on two
shared, busy cores, 46 operating points of xy_stage_3d (3-5 s each on an idle
machine, 32 leaves x 24 sub-elements, Newton from the previous point).
``tests/test_out_of_plane.py`` checks the cache against fresh points.  Run from
the checkout::

    python benchmarks/out_of_plane_study.py               # writes the cache and the figure
    python benchmarks/out_of_plane_study.py --smoke       # 2 points, 8 sub-elements, writes nothing
    python benchmarks/out_of_plane_study.py --figure-only # redraws the figure from the cache
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from flexnet import analysis
from flexnet.checks.fe.maps import cache_versions
from flexnet.paper.published import TABLE2
from flexnet.studies.out_of_plane import (
    MATCH_HZ,
    NEAR_HZ,
    case_findings,
    classify_modes,
    load_with_segments,
    out_of_plane_study,
)

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / "flexnet" / "paper" / "cached" / "out_of_plane.json"
FIGURE = ROOT / "docs" / "out-of-plane-modes.png"
REGENERATE = "python benchmarks/out_of_plane_study.py"
SPATIAL = ROOT / "mechanisms" / "xy_stage_3d.yaml"
SR4DOF_3D = ROOT / "mechanisms" / "sr4dof_3d.yaml"
PLANAR, IDEAL = "xy_stage_beams", "xy_stage"
#: The workspace: Ymso = 0 … 5 % of L in 21 points, and the Table 2 row's 4.88 %.
TABLE2_ROW = TABLE2[1]
STROKES = sorted({*np.round(np.linspace(0.0, 0.05, 21), 6).tolist(), TABLE2_ROW.Ymso})
#: The cases: nominal masses, and the secondary-mass deviations of the Table 2 row of 360°.
CASES = {
    "nominal": {},
    "table2": {k: v for k, v in TABLE2_ROW.parameters().items() if k != "Ymso"},
}
#: The material check: plain E for bending, G = E/(2(1+nu)) (`--set Ep=E`).
PLAIN_E = {"Ep": 69e9}
PLAIN_E_STROKES = (0.0, 0.05)
#: Modes of each point kept in the cache (all 78 up to ~25 kHz would triple its size):
#: the first 30, up to about 1.1 kHz, well past the CNMP band and the first out-of-plane modes.
MODES_KEPT = 30


def _jsonable(value: object) -> object:
    """Dataclasses, numpy arrays and complex numbers as JSON ([re, im] for a complex)."""
    if dataclasses.is_dataclass(value):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (complex, np.complexfloating)):
        return [float(value.real), float(value.imag)]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return None if not np.isfinite(value) else float(value)
    return value


def _trim(record: dict) -> dict:
    """The JSON record with each point's modes cut to the first :data:`MODES_KEPT`."""
    for point in record["points"] + record["plain_E"]["points"]:
        point["modes"] = {k: v[:MODES_KEPT] for k, v in point["modes"].items()}
    return record


def _sr4dof(segments: int | None) -> dict:
    """sr4dof_3d's in-plane modes against sr4dof_beams at Y1o = 5 %, and its first out-of-plane ones."""
    started = time.perf_counter()
    spatial = classify_modes(load_with_segments(SR4DOF_3D, segments).linearize())
    same = classify_modes(load_with_segments(SR4DOF_3D, 8).linearize())
    planar = analysis.modes(load_with_segments("sr4dof_beams", None).linearize()).frequencies_hz
    first = spatial.first_out_of_plane(3)
    in_plane = spatial.frequencies_hz[~spatial.out_of_plane][: planar.size]
    in_plane_8 = same.frequencies_hz[~same.out_of_plane][: planar.size]
    return {
        "Y1o": 0.05,
        "planar_hz": planar,
        "spatial_in_plane_hz": in_plane,
        "spatial_8_segments_in_plane_hz": in_plane_8,
        "largest_relative_difference": float(np.max(np.abs(in_plane / planar - 1))),
        "largest_relative_difference_8_segments": float(np.max(np.abs(in_plane_8 / planar - 1))),
        "first_out_of_plane_hz": [float(spatial.frequencies_hz[k]) for k in first],
        "first_out_of_plane_what": [spatial.what_moves[k] for k in first],
        "seconds": time.perf_counter() - started,
    }


def _leaf_guide() -> dict:
    """leaf_guide_3d at rest, classified (modes 2-4 out of plane)."""
    modes = classify_modes(load_with_segments("leaf_guide_3d", None).linearize())
    return {
        "frequencies_hz": modes.frequencies_hz,
        "out_of_plane_share": modes.out_of_plane_share,
        "out_of_plane_modes": [int(k) + 1 for k in np.flatnonzero(modes.out_of_plane)],
    }


def _studies(smoke: bool, progress) -> dict:
    """The study, its plain-E check, sr4dof_3d and leaf_guide_3d."""
    segments = 8 if smoke else None
    strokes = [0.0, 0.05] if smoke else STROKES
    main = out_of_plane_study(
        SPATIAL, PLANAR, strokes, CASES, ideal_path=IDEAL, segments=segments, progress=progress
    )
    plain = out_of_plane_study(
        SPATIAL, PLANAR, PLAIN_E_STROKES, {"plain_E": PLAIN_E}, segments=segments, progress=progress
    )
    return {"main": main, "plain": plain, "sr4dof": _sr4dof(segments), "leaf_guide": _leaf_guide()}


def _figure(record: dict, path: Path) -> None:
    """The first out-of-plane modes against the stroke, the CNMP band shaded and the spatial
    model's CNMP zeros marked, from the JSON record (so ``--figure-only`` redraws it from the cache)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=120)
    low, high = record["band_hz"]
    ax.axhspan(
        low, high, color="tab:red", alpha=0.25, label=f"CNMP band, planar files ({low:.0f}–{high:.0f} Hz)"
    )
    styles = {
        "nominal": ("tab:blue", "-", "nominal masses"),
        "table2": ("tab:green", "--", "Table 2 deviations"),
    }
    for case, (colour, line, label) in styles.items():
        points = [p for p in record["points"] if p["case"] == case]
        x = 100 * np.array([p["stroke"] for p in points])
        f = np.array([p["first_out_of_plane_hz"] for p in points])
        for k in range(f.shape[1]):
            ax.plot(
                x, f[:, k], line, color=colour, label=f"out-of-plane modes 1–3, {label}" if k == 0 else None
            )
        marks = [(xi, z[1]) for xi, p in zip(x, points) for c in p["channels"] for z in c["cnmp_zeros_hz"]]
        none = "" if marks else " (none)"
        ax.plot(
            *(zip(*marks) if marks else ([], [])),
            "x",
            color=colour,
            ms=4,
            label=f"CNMP zeros of xy_stage_3d, {label}{none}",
        )
    ax.set_xlabel("stroke Ymso [% of L]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_ylim(140, 345)
    ax.set_title("xy_stage_3d: first out-of-plane modes against the CNMP band")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _record(results: dict, wall: float) -> dict:
    """The cache: settings, findings, every point, the checks, how to regenerate it."""
    main = results["main"]
    findings = {case: case_findings(main, case) for case in main.cases}
    return {
        "description": (
            "Out-of-plane modes and in-plane zeros of mechanisms/xy_stage_3d.yaml against its planar twin"
            " xy_stage_beams over Ymso = 0-5 % of L; docs/beyond-the-paper.md, 'Is out-of-plane motion"
            " negligible?'."
        ),
        "regenerate": REGENERATE,
        "computed_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "versions": cache_versions(),
        "wall_time_s": wall,
        "settings": {
            "spatial": "mechanisms/xy_stage_3d.yaml",
            "planar": PLANAR,
            "ideal": IDEAL,
            "segments": main.segments,
            "planar_segments": main.planar_segments,
            "strokes": main.strokes,
            "cases": main.cases,
            "tilt_rad": main.tilt_rad,
            "offset_m": main.offset_m,
            "threshold": main.threshold,
            "match_hz": MATCH_HZ,
            "near_hz": NEAR_HZ,
        },
        "band_hz": main.band_hz,
        "band_sources": main.band_sources,
        "findings": findings,
        "points": main.points,
        "plain_E": {
            "findings": case_findings(results["plain"], "plain_E"),
            "points": results["plain"].points,
        },
        "sr4dof_3d": results["sr4dof"],
        "leaf_guide_3d": results["leaf_guide"],
    }


def _e(value: float | None) -> str:
    """A number in e-notation, or a dash."""
    return "–" if value is None else f"{value:.2e}"


def _hz(values) -> str:
    """Frequencies [Hz] to 0.1 Hz."""
    return ", ".join(f"{v:.1f}" for v in values)


def _print_points(study) -> None:
    """One table row per point."""
    print(
        "| case | Ymso [% L] | first out-of-plane modes [Hz] | what moves (mode 1) |"
        " Fx→Xms CNMP 3-D / planar | Fy→Yms CNMP 3-D / planar | s |"
    )
    print("|---|---|---|---|---|---|---|")
    for p in study.points:
        fx, fy = p.channels
        print(
            f"| {p.case} | {100 * p.stroke:.2f} | {_hz(p.first_out_of_plane_hz)} | {p.first_out_of_plane_what[0]} |"
            f" {fx.classes['CNMP']} / {fx.planar_classes['CNMP']} | {fy.classes['CNMP']} / {fy.planar_classes['CNMP']}"
            f" | {p.seconds:.1f} |"
        )


def _print_findings(record: dict) -> None:
    """The findings, a few lines per case."""
    print(
        f"CNMP band of the planar files: {record['band_hz'][0]:.2f}–{record['band_hz'][1]:.2f} Hz "
        f"({record['band_sources']})"
    )
    for case, f in record["findings"].items():
        print(
            f"{case}: first out-of-plane mode {f.first_out_of_plane_hz[0]:.1f} Hz at rest, "
            f"{f.first_out_of_plane_hz[1]:.1f} Hz at the last stroke; lowest {f.lowest_out_of_plane_hz:.1f} Hz at "
            f"Ymso = {100 * f.lowest_at_stroke:.2f} % ({f.what_moves}), {f.band_margin_hz:.1f} Hz above the band"
        )
        print(
            f"  CNMP counts equal to the planar twin's: {f.cnmp_agree} (same sub-elements: "
            f"{f.cnmp_agree_same_segments}); CNMP zeros within {_e(f.largest_cnmp_difference_hz)} Hz; "
            f"largest out-of-plane residue {f.largest_out_of_plane_residue:.1e}"
        )
        for z in f.perturbations.values():
            shift = "(none)" if z.cnmp_shift_hz is None else f"{z.cnmp_shift_hz:.2e} Hz"
            print(
                f"  {z.perturbation}: CNMP zeros move {shift}, zeros below {NEAR_HZ:g} Hz {z.near_shift_hz:.2e} Hz;"
                f" up to {z.new_zeros_near} new zeros below {NEAR_HZ:g} Hz (within {z.new_zero_pole_near_hz:.2e} Hz of"
                f" a pole); new CNMP quartets: {[(i, o, s, f'{h:.2f}') for i, o, s, h in z.new_cnmp] or 'none'};"
                f" class changes {z.class_changes}"
            )
    plain = record["plain_E"]["findings"]
    print(
        f"plain E (Ep = E): first out-of-plane mode {plain.first_out_of_plane_hz[0]:.1f} / "
        f"{plain.first_out_of_plane_hz[1]:.1f} Hz at Ymso = 0 / 5 %, {plain.band_margin_hz:.1f} Hz above its band"
    )
    s = record["sr4dof_3d"]
    print(
        f"sr4dof_3d at Y1o = 5 %: in-plane {_hz(s['spatial_in_plane_hz'][:4])} Hz against sr4dof_beams "
        f"{_hz(s['planar_hz'][:4])} Hz; largest difference {s['largest_relative_difference']:.1e} "
        f"({s['largest_relative_difference_8_segments']:.1e} with 8 sub-elements); first out-of-plane "
        f"{_hz(s['first_out_of_plane_hz'])} Hz ({s['first_out_of_plane_what'][0]})"
    )
    print(f"leaf_guide_3d at rest: out-of-plane modes {record['leaf_guide_3d']['out_of_plane_modes']}")


def main(argv: list[str] | None = None) -> int:
    """Run the study, print it, write the cache and the figure (not with --smoke)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--smoke", action="store_true", help="2 strokes, 8 sub-elements per leaf; writes nothing")
    p.add_argument("--out", default=str(CACHE), help="JSON cache to write (not with --smoke)")
    p.add_argument("--figure", default=str(FIGURE), help="PNG figure to write (not with --smoke)")
    p.add_argument("--quiet", action="store_true", help="no line per point")
    p.add_argument("--figure-only", action="store_true", help="redraw the figure from the cache (seconds)")
    args = p.parse_args(argv)
    if args.figure_only:
        _figure(json.loads(Path(args.out).read_text(encoding="utf-8")), Path(args.figure))
        print(f"wrote {args.figure} from {args.out}")
        return 0
    t0 = time.perf_counter()
    results = _studies(args.smoke, (lambda m: None) if args.quiet else (lambda m: print(m, flush=True)))
    wall = time.perf_counter() - t0
    record = _record(results, wall)
    print()
    _print_points(results["main"])
    print()
    _print_findings(record)
    print()
    points = len(results["main"].points) + len(results["plain"].points)
    print(f"wall time {wall:.1f} s ({points} operating points of xy_stage_3d, {os.cpu_count()} cores)")
    if args.smoke:
        return 0
    record = _trim(_jsonable(record))
    Path(args.out).write_text(json.dumps(record, separators=(",", ":")) + "\n", encoding="utf-8")
    _figure(record, Path(args.figure))
    print(f"wrote {args.out} and {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
